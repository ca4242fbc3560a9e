//! One two-body impact (sphere on a rigid plane, or two identical spheres), for verification.
//!
//! The normal is +z. The moving sphere approaches along −z with `normal_speed_m_s`, slides along +x with
//! `tangential_speed_m_s` and spins about +y with `spin_rad_s`; a target sphere mirrors all three. The time
//! step is a fraction of the Hertz contact time of the elastic impact; there is no gravity.

use glam::{DQuat, DVec3};
use serde::Serialize;

use crate::dem::contact::ContactModel;
use crate::dem::timestep::hertz_contact_time_s;
use crate::dem::walls::{Wall, WallShape};
use crate::dem::{
    BodySpec, ClumpTemplate, DemError, Interaction, Material, PairTable, World, WorldConfig,
};

/// What the sphere hits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ImpactTarget {
    /// A fixed plane of its own material (density is irrelevant).
    Plane {
        /// Young's modulus of the plane, Pa.
        youngs_modulus_pa: f64,
        /// Poisson's ratio of the plane.
        poisson: f64,
    },
    /// An identical sphere moving the opposite way.
    Sphere,
}

/// Input of one impact.
#[derive(Clone, Debug, PartialEq)]
pub struct ImpactSetup {
    /// Sphere radius, m.
    pub radius_m: f64,
    /// Sphere material.
    pub material: Material,
    /// The target.
    pub target: ImpactTarget,
    /// Approach speed of each moving body along the normal, m/s (> 0).
    pub normal_speed_m_s: f64,
    /// Tangential speed of the sphere along +x, m/s.
    pub tangential_speed_m_s: f64,
    /// Spin about +y, rad/s.
    pub spin_rad_s: f64,
    /// Restitution, friction and rolling friction of the pair.
    pub interaction: Interaction,
    /// Time step as a fraction of the elastic Hertz contact time.
    pub dt_fraction: f64,
    /// Contact model.
    pub model: ContactModel,
}

/// Outcome of one impact.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ImpactResult {
    /// Contact duration, s (zero crossings of the overlap, linearly interpolated).
    pub contact_time_s: f64,
    /// Largest normal overlap, m.
    pub max_overlap_m: f64,
    /// Largest normal contact force (with damping), N.
    pub max_normal_force_n: f64,
    /// Normal coefficient of restitution: relative normal speed after / before.
    pub restitution: f64,
    /// Velocity of the moving sphere after the impact, m/s.
    pub rebound_velocity_m_s: [f64; 3],
    /// Angular velocity of the moving sphere after the impact, rad/s.
    pub rebound_angular_velocity_rad_s: [f64; 3],
    /// Time step used, s.
    pub dt_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Elastic Hertz contact time used to set dt, s.
    pub hertz_contact_time_s: f64,
}

impl ImpactSetup {
    /// Checks the inputs; errors name the flag-level field.
    pub fn validate(&self) -> Result<(), DemError> {
        self.material.validate("sphere")?;
        self.interaction.validate("interaction")?;
        let positive =
            |field: &str, v: f64| crate::dem::material::check_range(field, v, "> 0", |v| v > 0.0);
        positive("radius_m", self.radius_m)?;
        positive("normal_speed_m_s", self.normal_speed_m_s)?;
        crate::dem::material::check_range(
            "dt_fraction",
            self.dt_fraction,
            "0 < dt_fraction <= 0.1",
            |v| v > 0.0 && v <= 0.1,
        )?;
        crate::dem::material::check_range(
            "tangential_speed_m_s",
            self.tangential_speed_m_s,
            "finite",
            |_| true,
        )?;
        crate::dem::material::check_range("spin_rad_s", self.spin_rad_s, "finite", |_| true)?;
        if let ImpactTarget::Plane {
            youngs_modulus_pa,
            poisson,
        } = self.target
        {
            positive("target_youngs_modulus_pa", youngs_modulus_pa)?;
            crate::dem::material::check_range(
                "target_poisson",
                poisson,
                "0 <= poisson < 0.5",
                |v| (0.0..0.5).contains(&v),
            )?;
        }
        Ok(())
    }
}

/// Runs one impact to separation.
pub fn run_impact(setup: &ImpactSetup) -> Result<ImpactResult, DemError> {
    setup.validate()?;
    let r = setup.radius_m;
    let mut table = PairTable::default();
    let sphere_mat = table.add_material(setup.material);
    let template = ClumpTemplate::sphere(r);
    let mp = template.mass_properties(1)?;
    let mass = mp.volume_m3 * setup.material.density_kg_m3;
    let (target_mat, m_eff, r_eff, rel_speed) = match setup.target {
        ImpactTarget::Plane {
            youngs_modulus_pa,
            poisson,
        } => {
            let m = table.add_material(Material::from_youngs(youngs_modulus_pa, poisson, 1.0));
            (m, mass, r, setup.normal_speed_m_s)
        }
        ImpactTarget::Sphere => (
            sphere_mat,
            0.5 * mass,
            0.5 * r,
            2.0 * setup.normal_speed_m_s,
        ),
    };
    table.set_interaction(sphere_mat, target_mat, &setup.interaction);
    let e_eff = table
        .get(sphere_mat, target_mat)
        .map(|p| p.e_eff_pa)
        .unwrap_or(0.0);
    let t_hertz = hertz_contact_time_s(m_eff, r_eff, e_eff, rel_speed);
    let dt = setup.dt_fraction * t_hertz;
    let config = WorldConfig {
        dt_s: dt,
        gravity_m_s2: DVec3::ZERO,
        model: setup.model,
        skin_m: 0.1 * r,
        ..Default::default()
    };
    let mut world = World::new(table, config);

    // Start two steps of approach away from touching.
    let gap = 2.0 * setup.normal_speed_m_s * dt;
    let v = DVec3::new(setup.tangential_speed_m_s, 0.0, -setup.normal_speed_m_s);
    let w = DVec3::new(0.0, setup.spin_rad_s, 0.0);
    let radii = [r];
    let spec = |position: DVec3, velocity: DVec3, omega: DVec3| BodySpec {
        mass_properties: &mp,
        radii_m: &radii,
        density_kg_m3: setup.material.density_kg_m3,
        material: sphere_mat,
        position,
        orientation: DQuat::IDENTITY,
        velocity,
        omega,
        tag: 0,
    };
    let upper = world.add_body(&spec(DVec3::new(0.0, 0.0, r + gap), v, w));
    let two_spheres = setup.target == ImpactTarget::Sphere;
    let mut lower = None;
    if two_spheres {
        lower = Some(world.add_body(&spec(DVec3::new(0.0, 0.0, -(r + gap)), -v, -w)));
    } else {
        world.add_wall(Wall::fixed(
            WallShape::Plane {
                point: DVec3::ZERO,
                normal: DVec3::Z,
            },
            target_mat,
        ));
    }

    let upper_pos = |world: &World| world.bodies().pos[world.body_index(upper)];
    let upper_vel = |world: &World| world.bodies().vel[world.body_index(upper)];
    let overlap = |world: &World| -> f64 {
        match lower {
            Some(id) => {
                2.0 * r - (upper_pos(world) - world.bodies().pos[world.body_index(id)]).length()
            }
            None => r - upper_pos(world).z,
        }
    };
    let rel_normal_velocity = |world: &World| -> f64 {
        match lower {
            Some(id) => (upper_vel(world) - world.bodies().vel[world.body_index(id)]).z,
            None => upper_vel(world).z,
        }
    };
    let v_before = -rel_normal_velocity(&world);
    let (mut max_overlap, mut max_force) = (0.0f64, 0.0f64);
    let (mut t_start, mut t_end) = (None, None);
    let mut prev = (world.time_s, overlap(&world));
    let max_steps = (40.0 / setup.dt_fraction) as u64 + 100;
    while world.steps < max_steps {
        world.step();
        let d = overlap(&world);
        max_overlap = max_overlap.max(d);
        if d > 0.0 {
            max_force = max_force.max(world.bodies().force[world.body_index(upper)].z);
        }
        let crossing = |t0: f64, d0: f64, t1: f64, d1: f64| t0 + (t1 - t0) * d0 / (d0 - d1);
        if t_start.is_none() && prev.1 <= 0.0 && d > 0.0 {
            t_start = Some(crossing(prev.0, prev.1, world.time_s, d));
        }
        if t_start.is_some() && prev.1 > 0.0 && d <= 0.0 {
            t_end = Some(crossing(prev.0, prev.1, world.time_s, d));
            // One more step so no contact force acts on the reported velocities.
            world.step();
            break;
        }
        prev = (world.time_s, d);
    }
    let contact_time = match (t_start, t_end) {
        (Some(a), Some(b)) => b - a,
        _ => f64::NAN,
    };
    let vel = upper_vel(&world);
    let omega = world.bodies().omega[world.body_index(upper)];
    Ok(ImpactResult {
        contact_time_s: contact_time,
        max_overlap_m: max_overlap,
        max_normal_force_n: max_force,
        restitution: rel_normal_velocity(&world) / v_before,
        rebound_velocity_m_s: vel.to_array(),
        rebound_angular_velocity_rad_s: omega.to_array(),
        dt_s: dt,
        steps: world.steps,
        hertz_contact_time_s: t_hertz,
    })
}

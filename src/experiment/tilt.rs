//! The inclined-plate test in DEM (the paper's §1.2.1): a clump rests on a plane that tilts slowly; the
//! angle at which it starts to move down the slope is reported, to compare with atan(μs) (Eq. 1).
//!
//! The plane stays fixed and gravity turns about the y axis instead (the same thing in the plane's frame;
//! the centrifugal terms of a real turning plate are negligible at these rates). For the coal–coal test the
//! plane is made of coal: the "large flat coal glued to the plate" of the paper.

use glam::{DQuat, DVec3};
use serde::Serialize;

use crate::dem::contact::ContactModel;
use crate::dem::timestep::rayleigh_time_step_s;
use crate::dem::walls::{Wall, WallShape};
use crate::dem::{
    BodySpec, ClumpTemplate, DemError, Interaction, Material, PairTable, World, WorldConfig,
};
use crate::experiment::preset::{LoadedPreset, PresetError, TemplateFile};

/// Input of one tilt test.
#[derive(Clone, Debug)]
pub struct TiltSetup {
    /// The clump, at its real size.
    pub template: ClumpTemplate,
    /// Its material.
    pub material: Material,
    /// The plane's material.
    pub plane: Material,
    /// The clump–plane interaction.
    pub interaction: Interaction,
    /// Contact model.
    pub model: ContactModel,
    /// Start this far below atan(μs), rad.
    pub start_below_rad: f64,
    /// Give up this far above atan(μs), rad.
    pub stop_above_rad: f64,
    /// Tilt rate, rad/s.
    pub rate_rad_s: f64,
    /// Down-slope speed that marks the onset, m/s.
    pub onset_speed_m_s: f64,
    /// Time step as a fraction of the Rayleigh step of the smallest sphere.
    pub dt_fraction: f64,
    /// Orientation of the clump on the plane.
    pub orientation: DQuat,
}

/// Outcome of one tilt test.
#[derive(Clone, Debug, Serialize)]
pub struct TiltResult {
    /// Plane angle at the onset of motion, degrees (NaN when it never moved).
    pub slide_angle_deg: f64,
    /// tan of that angle.
    pub mu_from_tilt: f64,
    /// atan(μs) of the interaction, degrees.
    pub expected_deg: f64,
    /// How the clump moved at onset: "slide" (contact points slip) or "roll".
    pub motion: &'static str,
    /// Steps taken.
    pub steps: u64,
    /// Time step, s.
    pub dt_s: f64,
}

/// Runs the test.
pub fn run_tilt(s: &TiltSetup) -> Result<TiltResult, DemError> {
    let mp = s.template.mass_properties(100)?;
    let radii: Vec<f64> = s.template.spheres.iter().map(|t| t.radius_m).collect();
    let r_min = radii.iter().copied().fold(f64::INFINITY, f64::min);
    let mut table = PairTable::default();
    let body_mat = table.add_material(s.material);
    let plane_mat = table.add_material(s.plane);
    table.set_interaction(body_mat, plane_mat, &s.interaction);
    table.set_interaction(body_mat, body_mat, &s.interaction);
    let dt = s.dt_fraction * rayleigh_time_step_s(r_min, &s.material);
    let alpha_c = s.interaction.static_friction.atan();
    let gravity_at = |alpha: f64| 9.81 * DVec3::new(alpha.sin(), 0.0, -alpha.cos());
    let mut alpha = (alpha_c - s.start_below_rad).max(0.0);
    let config = WorldConfig {
        dt_s: dt,
        gravity_m_s2: gravity_at(alpha),
        model: s.model,
        skin_m: 0.1 * r_min,
        ..Default::default()
    };
    let mut world = World::new(table, config);
    world.add_wall(Wall::fixed(
        WallShape::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        plane_mat,
    ));
    // Rest the clump's lowest point just on the plane.
    let lowest = s
        .template
        .spheres
        .iter()
        .map(|t| (s.orientation * (t.center_m - mp.center_of_mass_m)).z - t.radius_m)
        .fold(f64::INFINITY, f64::min);
    let lump = world.add_body(&BodySpec {
        mass_properties: &mp,
        radii_m: &radii,
        density_kg_m3: s.material.density_kg_m3,
        material: body_mat,
        position: DVec3::new(0.0, 0.0, -lowest - 1e-6 * r_min),
        orientation: s.orientation,
        velocity: DVec3::ZERO,
        omega: DVec3::ZERO,
        tag: 0,
    });
    for _ in 0..(0.1 / dt) as usize {
        world.step();
    }
    let limit = alpha_c + s.stop_above_rad;
    let vel = |world: &World| world.bodies().vel[world.body_index(lump)];
    while alpha < limit && vel(&world).x < s.onset_speed_m_s {
        alpha += s.rate_rad_s * dt;
        world.set_gravity(gravity_at(alpha));
        world.step();
    }
    let moved = vel(&world).x >= s.onset_speed_m_s;
    // Rolling shows as spin about y comparable to v / (body size); sliding as translation with little spin.
    let size = s.template.bounding_radius_about(mp.center_of_mass_m);
    let omega = world.bodies().omega[world.body_index(lump)];
    let rolling = omega.y.abs() * size > 0.5 * vel(&world).x;
    let angle = if moved { alpha.to_degrees() } else { f64::NAN };
    Ok(TiltResult {
        slide_angle_deg: angle,
        mu_from_tilt: angle.to_radians().tan(),
        expected_deg: alpha_c.to_degrees(),
        motion: if rolling { "roll" } else { "slide" },
        steps: world.steps,
        dt_s: dt,
    })
}

impl TiltSetup {
    /// The defaults for a clump and an interaction: start 3° below atan(μs), stop 10° above, 0.5°/s,
    /// onset at 1 mm/s (reached about 0.15 s, i.e. 0.08°, after the true onset), dt = 0.2 Rayleigh steps.
    pub fn new(
        template: ClumpTemplate,
        material: Material,
        plane: Material,
        interaction: Interaction,
    ) -> Self {
        Self {
            template,
            material,
            plane,
            interaction,
            model: ContactModel::default(),
            start_below_rad: 3f64.to_radians(),
            stop_above_rad: 10f64.to_radians(),
            rate_rad_s: 0.5f64.to_radians(),
            onset_speed_m_s: 1e-3,
            dt_fraction: 0.2,
            orientation: DQuat::IDENTITY,
        }
    }
}

/// Which of the preset's two interactions the plate tests.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TiltPair {
    /// A lump on glued flat coal (`interactions.coal_coal`).
    CoalCoal,
    /// A lump on the stainless steel plate (`interactions.coal_steel`).
    CoalSteel,
}

/// Why a preset's tilt test cannot be set up.
#[derive(Debug, thiserror::Error)]
pub enum TiltSetupError {
    /// The preset's template cannot be found or read.
    #[error(transparent)]
    Template(#[from] PresetError),
    /// The template's mass properties cannot be computed.
    #[error(transparent)]
    Clump(#[from] DemError),
}

impl TiltSetup {
    /// The paper's inclined-plate test (§1.2.1) of the preset's lump: the template at the mean of the
    /// preset's sizes, resting on its flattest side (the principal axis of largest moment vertical), with
    /// the preset's contact model and time step, on a plate of `pair`'s material.
    pub fn of_preset(preset: &LoadedPreset, pair: TiltPair) -> Result<Self, TiltSetupError> {
        let p = &preset.preset;
        let template = TemplateFile::find(&p.particles.template, preset.dir.as_deref())?;
        let size = 0.5 * (p.particles.size_min_m + p.particles.size_max_m);
        let clump = template.clump().scaled(size / template.reference_size_m);
        let (plane, interaction) = match pair {
            TiltPair::CoalCoal => (p.materials.coal, p.interactions.coal_coal),
            TiltPair::CoalSteel => (p.materials.steel, p.interactions.coal_steel),
        };
        let orientation = clump
            .mass_properties(100)?
            .template_from_principal
            .inverse();
        let mut setup = TiltSetup::new(clump, p.materials.coal, plane, interaction);
        setup.model = p.contact_model();
        setup.dt_fraction = p.numerics.dt_fraction_of_rayleigh;
        setup.orientation = orientation;
        Ok(setup)
    }
}

//! The bottomless-cylinder lift (the paper's §1.2.2 3–4): fill, settle, lift, settle, then image the heap.
//!
//! Stop rules (all in the preset's `[stop]` and `[cylinder]`):
//! - fill ends when the factory has made `particles.count` clumps (or `fill_mass_kg`);
//! - settle lasts at least `settle_min_s`, then ends when the mean kinetic energy per clump (translation +
//!   rotation) is below `rest_ke_per_clump_j`, or at `settle_max_s`;
//! - the lift moves the cylinder up at `lift_speed_m_s` until its bottom rim is `clearance_m` above the top of
//!   the highest sphere, or after `lift_max_m`; the cylinder is then removed;
//! - the final settle follows the settle rule with `post_min_s` and `post_max_s`.
//!
//! Clumps whose centre of mass falls 5 cm below the plate (off its edge) are removed and counted.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use super::fill::{Stream, StreamSpec};
use crate::dem::timestep::rayleigh_time_step_s;
use crate::dem::walls::{Wall, WallId, WallShape};
use crate::dem::world::StopWhen;
use crate::dem::{BodySpec, DemError, MassProperties, PairTable, World, WorldConfig};
use crate::experiment::formats::column::{ColumnBody, ColumnError, write_column};
use crate::experiment::formats::recording::{
    Frame, Header, RecordedImaging, RecordingError, RecordingWriter, recorded_template,
};
use crate::experiment::preset::{LoadedPreset, TemplateFile};

/// Errors of an experiment run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Engine set-up refused.
    #[error(transparent)]
    Dem(#[from] DemError),
    /// Recording I/O.
    #[error(transparent)]
    Recording(#[from] RecordingError),
    /// Reading or writing a column.
    #[error(transparent)]
    Column(#[from] ColumnError),
    /// The run was cancelled.
    #[error("cancelled")]
    Cancelled,
    /// The simulation failed (blow-up, no end).
    #[error("simulation failed: {0}")]
    Failed(String),
}

/// Phases of a lift, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The factory fills the cylinder.
    Fill,
    /// The filled column comes to rest.
    Settle,
    /// The cylinder rises.
    Lift,
    /// The heap comes to rest after the cylinder left.
    Post,
}

impl Phase {
    /// The phase of a recording's code (`None` for a code no phase has).
    pub fn from_code(code: u8) -> Option<Self> {
        [Phase::Fill, Phase::Settle, Phase::Lift, Phase::Post]
            .into_iter()
            .find(|p| p.code() == code)
    }

    /// Code used in recordings.
    pub fn code(self) -> u8 {
        match self {
            Phase::Fill => 0,
            Phase::Settle => 1,
            Phase::Lift => 2,
            Phase::Post => 3,
        }
    }

    /// Name for people.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Fill => "fill",
            Phase::Settle => "settle",
            Phase::Lift => "lift",
            Phase::Post => "settle after lift",
        }
    }
}

/// What a progress report carries.
#[derive(Clone, Debug, Serialize)]
pub struct Progress {
    /// Current phase.
    pub phase: Phase,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Steps so far.
    pub steps: u64,
    /// Clumps in the simulation.
    pub clumps: usize,
    /// Clumps removed (fell off the plate).
    pub removed: usize,
    /// Mean kinetic energy per clump, J.
    pub ke_per_clump_j: f64,
    /// Height of the cylinder's bottom rim, m.
    pub rim_z_m: f64,
    /// Rough fraction of the whole run done, 0..1 (for ETA display).
    pub fraction: f64,
}

/// When a phase started.
#[derive(Clone, Debug, Serialize)]
pub struct PhaseMark {
    /// The phase.
    pub phase: Phase,
    /// Simulated time at its start, s.
    pub start_s: f64,
    /// Step at its start.
    pub start_step: u64,
}

/// What a frame sink receives: the header once, then every recorded frame as it is made.
#[derive(Clone, Debug)]
pub enum FrameEvent {
    /// Geometry and templates.
    Header(Header),
    /// One frame.
    Frame(Frame),
}

/// Options of one run beyond the preset.
#[derive(Default)]
pub struct LiftOptions<'a> {
    /// Where to write the recording (none: no recording).
    pub recording: Option<PathBuf>,
    /// Set to stop the run.
    pub cancel: Option<&'a AtomicBool>,
    /// Receives the recording as it is made (the app scrubs it while the run goes on).
    pub frames: Option<&'a mut (dyn FnMut(FrameEvent) + Send)>,
    /// Start from this filled column (at rest) instead of the factory's fill: the run begins with the
    /// settle (the split experiment, `formats/column.rs`).
    pub column: Option<Vec<ColumnBody>>,
    /// Where to write the column as the lift starts (a LIGGGHTS dump, `formats/column.rs`).
    pub column_out: Option<PathBuf>,
}

/// The finished lift.
pub struct LiftOutcome {
    /// Final state.
    pub world: World,
    /// Template scale by body id (`world.body_index(id)` finds the body).
    pub scales: Vec<f32>,
    /// Phase starts.
    pub phases: Vec<PhaseMark>,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// The recording written, if any.
    pub recording: Option<PathBuf>,
    /// Recorded frames.
    pub frames: u64,
    /// The recording's header (written or not).
    pub header: Header,
}

impl LiftOutcome {
    /// The final state as the recording's last frame holds it (single-precision poses): the heap is
    /// measured from this, so that measuring the recording gives the run's angle exactly.
    pub fn final_frame(&self) -> Frame {
        Frame::of_world(&self.world, &self.scales, Phase::Post.code(), None)
    }
}

/// Height of the kill plane below the plate, m.
const KILL_DEPTH_M: f64 = 0.05;
/// Steps between checks of the stop rules.
const CHECK_EVERY: u64 = 50;

/// Runs one lift as the preset describes; `progress` is called at every recorded frame.
pub fn run_lift(
    preset: &LoadedPreset,
    mut options: LiftOptions<'_>,
    progress: &mut dyn FnMut(&Progress),
) -> Result<LiftOutcome, RunError> {
    let started = Instant::now();
    let p = &preset.preset;
    let template = TemplateFile::find(&p.particles.template, preset.dir.as_deref())
        .map_err(|e| RunError::Failed(e.to_string()))?;
    let unit = template.clump().mass_properties(120)?;
    let radii_ref: Vec<f64> = template.spheres.iter().map(|s| s.radius_m).collect();
    let scale_min = p.particles.size_min_m / template.reference_size_m;
    let scale_max = p.particles.size_max_m / template.reference_size_m;
    let r_min = radii_ref.iter().copied().fold(f64::INFINITY, f64::min) * scale_min;

    let mut table = PairTable::default();
    let coal = table.add_material(p.materials.coal);
    let steel = table.add_material(p.materials.steel);
    table.set_interaction(coal, coal, &p.interactions.coal_coal);
    table.set_interaction(coal, steel, &p.interactions.coal_steel);
    let dt = p.numerics.dt_fraction_of_rayleigh * rayleigh_time_step_s(r_min, &p.materials.coal);
    let config = WorldConfig {
        dt_s: dt,
        model: p.contact_model(),
        rolling_limiter: p.rolling_limiter(),
        skin_m: p.numerics.skin_m,
        kill_below_z_m: Some(-KILL_DEPTH_M),
        ..WorldConfig::default()
    };
    let mut world = World::new(table, config);
    world.add_wall(Wall::fixed(
        WallShape::Plate {
            center: DVec3::ZERO,
            size_m: p.plate.size_m,
        },
        steel,
    ));
    let cylinder = world.add_wall(Wall::fixed(
        WallShape::Cylinder {
            base_center: DVec3::ZERO,
            radius_m: 0.5 * p.cylinder.diameter_m,
            height_m: p.cylinder.height_m,
        },
        steel,
    ));

    let header = Header {
        templates: vec![recorded_template(&unit.principal_offsets_m, &radii_ref)],
        dt_s: dt,
        cylinder_radius_m: 0.5 * p.cylinder.diameter_m,
        cylinder_height_m: p.cylinder.height_m,
        plate_size_m: p.plate.size_m,
        imaging: RecordedImaging {
            pixel_m: p.imaging.pixel_m,
            band: p.fit_band(),
            azimuths: p.imaging.azimuths as u32,
        },
    };
    if let Some(sink) = options.frames.as_mut() {
        sink(FrameEvent::Header(header.clone()));
    }
    let mut writer = match &options.recording {
        Some(path) => Some(RecordingWriter::create(path, &header)?),
        None => None,
    };
    let result = simulate(
        &mut world,
        preset,
        &unit,
        &radii_ref,
        (scale_min, scale_max),
        cylinder,
        &mut Recorder {
            writer: &mut writer,
            sink: options.frames.take(),
        },
        options.cancel,
        (options.column.take(), options.column_out.as_deref()),
        progress,
    );
    match (result, writer) {
        (Ok((scales, phases)), writer) => {
            let frames = writer.as_ref().map(RecordingWriter::frames).unwrap_or(0);
            let recording = match writer {
                Some(w) => Some(w.finish()?),
                None => None,
            };
            Ok(LiftOutcome {
                world,
                scales,
                phases,
                wall_time_s: started.elapsed().as_secs_f64(),
                recording,
                frames,
                header,
            })
        }
        (Err(e), writer) => {
            if let Some(w) = writer {
                w.abandon();
            }
            Err(e)
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn simulate(
    world: &mut World,
    preset: &LoadedPreset,
    unit: &MassProperties,
    radii_ref: &[f64],
    (scale_min, scale_max): (f64, f64),
    cylinder: WallId,
    recorder: &mut Recorder<'_, '_>,
    cancel: Option<&AtomicBool>,
    (column, column_out): (Option<Vec<ColumnBody>>, Option<&std::path::Path>),
    progress: &mut dyn FnMut(&Progress),
) -> Result<(Vec<f32>, Vec<PhaseMark>), RunError> {
    let p = &preset.preset;
    let dt = world.config().dt_s;
    let unit_offsets: Vec<DVec3> = unit
        .principal_offsets_m
        .iter()
        .map(|o| unit.template_from_principal * *o)
        .collect();
    let mut stream = Stream::new(StreamSpec {
        seed: p.numerics.seed,
        scale_range: (scale_min, scale_max),
        sphere_offsets_m: unit_offsets,
        sphere_radii_m: radii_ref.to_vec(),
        half_side_m: 0.5 * p.factory.size_m,
        face_z_m: p.cylinder.height_m + p.factory.above_rim_m,
        extrude_m: p.factory.extrude_m,
        rate_per_s: p.factory.rate_per_s,
        insert_speed_m_s: p.factory.insert_speed_m_s,
    });
    let mut scales: Vec<f32> = Vec::new();
    let fill_done = |world: &World, made: usize| {
        if p.particles.fill_mass_kg > 0.0 {
            world.bodies().mass_kg.iter().sum::<f64>() >= p.particles.fill_mass_kg
        } else {
            made >= p.particles.count
        }
    };
    let expected_count = if p.particles.fill_mass_kg > 0.0 {
        let mean_mass = unit.volume_m3
            * (0.5 * (scale_min + scale_max)).powi(3)
            * p.materials.coal.density_kg_m3;
        (p.particles.fill_mass_kg / mean_mass).ceil().max(1.0)
    } else {
        p.particles.count as f64
    };
    // Rough schedule for the fraction-done estimate.
    let t_fill = expected_count / p.factory.rate_per_s + 0.5;
    let t_lift = 0.5 * p.cylinder.height_m / p.cylinder.lift_speed_m_s;
    let t_total = t_fill + p.stop.settle_min_s + t_lift + p.stop.post_min_s + 0.5;
    let t_limit = 3.0 * t_fill
        + 10.0
        + p.stop.settle_max_s
        + p.cylinder.lift_max_m / p.cylinder.lift_speed_m_s
        + p.stop.post_max_s;

    let mut next_insert = stream.next_release_s(0.0);
    let mut made = 0usize;
    let mut phase = Phase::Fill;
    let mut phase_start = 0.0;
    let mut phases = vec![PhaseMark {
        phase,
        start_s: 0.0,
        start_step: 0,
    }];
    if let Some(column) = column {
        // A column given: its clumps at rest where the file has them, and the run goes on as after a fill.
        for body in &column {
            let mp = unit.scaled(body.scale);
            let radii: Vec<f64> = radii_ref.iter().map(|r| r * body.scale).collect();
            world.add_body(&BodySpec {
                mass_properties: &mp,
                radii_m: &radii,
                density_kg_m3: p.materials.coal.density_kg_m3,
                material: 0,
                position: body.position_m,
                orientation: body.orientation,
                velocity: DVec3::ZERO,
                omega: DVec3::ZERO,
                tag: 0,
            });
            scales.push(body.scale as f32);
        }
        phase = Phase::Settle;
        phases = vec![PhaseMark {
            phase,
            start_s: 0.0,
            start_step: 0,
        }];
    }
    let mut lift_start_z = 0.0;
    let mut next_frame = 0.0;
    let mut ke_per_clump = 0.0;
    let mut known_removed = Vec::new();
    let mut post_energy: Option<f64> = None;

    loop {
        let t = world.time_s;
        if phase == Phase::Fill && t >= next_insert {
            let speed = p.factory.insert_speed_m_s;
            let mut held = Vec::new();
            for release in stream.released_by(t) {
                if fill_done(world, made) {
                    break;
                }
                let position = release.position_at(t, speed);
                let mp = unit.scaled(release.scale);
                let radii: Vec<f64> = radii_ref.iter().map(|r| r * release.scale).collect();
                if !place_is_free(world, &mp, &radii, position, release.orientation) {
                    held.push(release);
                    continue;
                }
                world.add_body(&BodySpec {
                    mass_properties: &mp,
                    radii_m: &radii,
                    density_kg_m3: p.materials.coal.density_kg_m3,
                    material: 0,
                    position,
                    orientation: release.orientation,
                    velocity: DVec3::new(0.0, 0.0, -speed),
                    omega: DVec3::ZERO,
                    tag: 0,
                });
                scales.push(release.scale as f32);
                made += 1;
            }
            // Held clumps are tried again at the next step, in their order.
            let retry = !held.is_empty();
            for release in held.into_iter().rev() {
                stream.hold(release);
            }
            next_insert = if retry {
                t + dt
            } else {
                stream.next_release_s(t)
            };
        }

        let removed_before = world.removed_bodies;
        // Up to the next step after which this loop acts, stopping early where it checks every step;
        // run_steps folds each step's last phase into the next step's first (bit-identical to stepping).
        let steps = steps_to_next_event(world, phase == Phase::Fill, next_insert, next_frame);
        world.run_steps_until(
            steps,
            &StopWhen {
                overlap_fraction_above: p.numerics.max_overlap_fraction,
                body_removed: true,
            },
        );
        if world.removed_bodies > removed_before {
            tunnelled(
                world,
                &mut known_removed,
                0.5 * p.plate.size_m,
                p.numerics.dt_fraction_of_rayleigh,
            )?;
        }
        if world.worst_pair_overlap.0 > p.numerics.max_overlap_fraction {
            crate::dem::health::check(
                world,
                p.numerics.dt_fraction_of_rayleigh,
                p.numerics.max_overlap_fraction,
            )
            .map_err(|e| RunError::Failed(e.to_string()))?;
        }

        if world.steps.is_multiple_of(CHECK_EVERY) {
            if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                return Err(RunError::Cancelled);
            }
            crate::dem::health::check(
                world,
                p.numerics.dt_fraction_of_rayleigh,
                p.numerics.max_overlap_fraction,
            )
            .map_err(|e| RunError::Failed(e.to_string()))?;
            let active = world.bodies().active.iter().filter(|a| **a).count().max(1);
            ke_per_clump = world.bodies().kinetic_energy() / active as f64;
            if !ke_per_clump.is_finite() {
                return Err(RunError::Failed(format!(
                    "non-finite kinetic energy at t = {:.4} s (step {}); try a smaller numerics.dt_fraction_of_rayleigh",
                    world.time_s, world.steps
                )));
            }
            let t = world.time_s;
            if phase == Phase::Post {
                // Without the cylinder nothing does work on the heap: kinetic plus potential energy can only
                // fall (contacts dissipate). Growth beyond 1 % of the heap's potential energy is a blow-up.
                let energy = mechanical_energy(world);
                let floor = *post_energy.get_or_insert(energy);
                let scale = potential_energy(world).abs().max(1e-9);
                if energy > floor + 0.01 * scale {
                    return Err(RunError::Failed(format!(
                        "the heap's energy grew from {floor:.4e} J to {energy:.4e} J after the cylinder left (t = {t:.4} s, step {}): the integration is unstable; try numerics.dt_fraction_of_rayleigh = {:.3}",
                        world.steps,
                        0.5 * p.numerics.dt_fraction_of_rayleigh
                    )));
                }
                post_energy = Some(floor.min(energy));
            }
            let at_rest = ke_per_clump < p.stop.rest_ke_per_clump_j;
            let next = match phase {
                Phase::Fill if fill_done(world, made) => Some(Phase::Settle),
                Phase::Settle
                    if t - phase_start >= p.stop.settle_min_s
                        && (at_rest || t - phase_start >= p.stop.settle_max_s) =>
                {
                    if let Some(path) = column_out {
                        write_column(path, world, t)?;
                    }
                    lift_start_z = cylinder_base_z(world, cylinder);
                    world.wall_mut(cylinder).velocity_m_s =
                        DVec3::new(0.0, 0.0, p.cylinder.lift_speed_m_s);
                    Some(Phase::Lift)
                }
                Phase::Lift => {
                    let rim = cylinder_base_z(world, cylinder);
                    let (spheres, bodies) = (world.spheres(), world.bodies());
                    let top = (spheres.pos.iter())
                        .zip(&spheres.radius_m)
                        .zip(&spheres.body)
                        .filter(|((_, _), b)| bodies.active[**b as usize])
                        .map(|((x, r), _)| x.z + r)
                        .fold(0.0, f64::max);
                    if rim > top + p.cylinder.clearance_m
                        || rim - lift_start_z >= p.cylinder.lift_max_m
                    {
                        world.wall_mut(cylinder).velocity_m_s = DVec3::ZERO;
                        world.wall_mut(cylinder).active = false;
                        Some(Phase::Post)
                    } else {
                        None
                    }
                }
                Phase::Post
                    if t - phase_start >= p.stop.post_min_s
                        && (at_rest || t - phase_start >= p.stop.post_max_s) =>
                {
                    recorder.record(world, &scales, phase, cylinder)?;
                    report(world, phase, ke_per_clump, cylinder, 1.0, progress);
                    return Ok((scales, phases));
                }
                _ => None,
            };
            if let Some(next) = next {
                phase = next;
                phase_start = t;
                phases.push(PhaseMark {
                    phase,
                    start_s: t,
                    start_step: world.steps,
                });
            }
            if t > t_limit {
                return Err(RunError::Failed(format!(
                    "the run did not come to rest within {t_limit:.1} s of simulated time"
                )));
            }
        }
        if world.time_s >= next_frame {
            recorder.record(world, &scales, phase, cylinder)?;
            report(
                world,
                phase,
                ke_per_clump,
                cylinder,
                (world.time_s / t_total).min(0.99),
                progress,
            );
            next_frame += p.numerics.record_interval_s;
        }
    }
}

/// Steps until the run loop must look at the world again: the next health check (every
/// [`CHECK_EVERY`] steps), and the first step after which the next frame or, while filling, the next
/// insertion is due. The world's clock is advanced here as the world advances it, so the count is exact.
fn steps_to_next_event(world: &World, filling: bool, next_insert_s: f64, next_frame_s: f64) -> u64 {
    let to_check = CHECK_EVERY - world.steps % CHECK_EVERY;
    let mut t = world.time_s;
    for k in 1..to_check {
        t += world.config().dt_s;
        if t >= next_frame_s || (filling && t >= next_insert_s) {
            return k;
        }
    }
    to_check
}

/// A clump removed below the plate while its centre is well inside the plate's outline went through the
/// plate (a step longer than the contact can resolve), not off its edge: that is a failed run.
fn tunnelled(
    world: &World,
    known: &mut Vec<usize>,
    half_plate_m: f64,
    dt_fraction: f64,
) -> Result<(), RunError> {
    let bodies = world.bodies();
    for b in 0..bodies.len() {
        let id = bodies.id[b].creation_index();
        if bodies.active[b] || known.contains(&id) {
            continue;
        }
        known.push(id);
        let p = bodies.pos[b];
        if p.x.abs() < 0.9 * half_plate_m && p.y.abs() < 0.9 * half_plate_m {
            return Err(RunError::Failed(format!(
                "clump {id} passed through the plate at ({:.3}, {:.3}) m, t = {:.4} s (step {}): the time step is too long for its speed; try numerics.dt_fraction_of_rayleigh = {:.3} or slower clumps",
                p.x,
                p.y,
                world.time_s,
                world.steps,
                0.5 * dt_fraction
            )));
        }
    }
    Ok(())
}

/// True when no sphere of a clump about to be released at `position` overlaps a sphere of the world.
fn place_is_free(
    world: &World,
    mp: &MassProperties,
    radii: &[f64],
    position: DVec3,
    orientation: glam::DQuat,
) -> bool {
    let quat = orientation * mp.template_from_principal;
    let spheres: Vec<(DVec3, f64)> = mp
        .principal_offsets_m
        .iter()
        .zip(radii)
        .map(|(o, r)| (position + quat * *o, *r))
        .collect();
    let reach = spheres
        .iter()
        .map(|(c, r)| (*c - position).length() + r)
        .fold(0.0, f64::max);
    let s = world.spheres();
    (0..s.pos.len()).all(|k| {
        !world.bodies().active[s.body[k] as usize]
            || (s.pos[k] - position).length() >= reach + s.radius_m[k]
            || spheres
                .iter()
                .all(|(c, r)| (s.pos[k] - *c).length() >= r + s.radius_m[k])
    })
}

/// Σ m g z of the active bodies above the plate, J.
fn potential_energy(world: &World) -> f64 {
    let g = -world.config().gravity_m_s2.z;
    let bodies = world.bodies();
    (0..bodies.len())
        .filter(|&b| bodies.active[b])
        .map(|b| bodies.mass_kg[b] * g * bodies.pos[b].z)
        .sum()
}

/// Kinetic plus potential energy of the active bodies, J.
fn mechanical_energy(world: &World) -> f64 {
    world.bodies().kinetic_energy() + potential_energy(world)
}

fn cylinder_base_z(world: &World, cylinder: WallId) -> f64 {
    match world.wall(cylinder).shape {
        WallShape::Cylinder { base_center, .. } => base_center.z,
        _ => 0.0,
    }
}

/// Where frames go: the recording file and the live sink.
struct Recorder<'w, 's> {
    writer: &'w mut Option<RecordingWriter>,
    sink: Option<&'s mut (dyn FnMut(FrameEvent) + Send)>,
}

impl Recorder<'_, '_> {
    fn record(
        &mut self,
        world: &World,
        scales: &[f32],
        phase: Phase,
        cylinder: WallId,
    ) -> Result<(), RunError> {
        let cyl = world
            .wall(cylinder)
            .active
            .then(|| cylinder_base_z(world, cylinder));
        if self.writer.is_none() && self.sink.is_none() {
            return Ok(());
        }
        let frame = Frame::of_world(world, scales, phase.code(), cyl);
        if let Some(w) = self.writer.as_mut() {
            w.frame(&frame)?;
        }
        if let Some(sink) = self.sink.as_mut() {
            sink(FrameEvent::Frame(frame));
        }
        Ok(())
    }
}

fn report(
    world: &World,
    phase: Phase,
    ke: f64,
    cylinder: WallId,
    fraction: f64,
    progress: &mut dyn FnMut(&Progress),
) {
    progress(&Progress {
        phase,
        sim_time_s: world.time_s,
        steps: world.steps,
        clumps: world.bodies().active.iter().filter(|a| **a).count(),
        removed: world.removed_bodies,
        ke_per_clump_j: ke,
        rim_z_m: cylinder_base_z(world, cylinder),
        fraction,
    });
}

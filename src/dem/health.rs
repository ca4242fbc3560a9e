//! A health monitor for runs: non-finite state and excessive overlaps stop a run with a diagnosis instead of
//! producing a silently wrong heap.

use crate::dem::World;

/// What went wrong, with where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HealthError {
    /// A position or velocity is NaN or infinite.
    #[error(
        "body {body} has a non-finite {what} at t = {time_s:.5} s (step {step}); the run diverged: try a time step half as long (numerics.dt_fraction_of_rayleigh = {suggest:.3})"
    )]
    NonFinite {
        /// The body's id (creation index).
        body: usize,
        /// "position" or "velocity".
        what: &'static str,
        /// When.
        time_s: f64,
        /// Step.
        step: u64,
        /// A time-step fraction to try, relative to the current one halved (filled by the caller).
        suggest: f64,
    },
    /// Two spheres overlap by more than the allowed fraction of the smaller radius.
    #[error(
        "spheres {i} (body {body_i}) and {j} (body {body_j}) overlap by {percent:.1} % of the smaller radius (limit {limit:.0} %) at t = {time_s:.5} s (step {step}): the time step is too long for these impacts or the material too soft; try numerics.dt_fraction_of_rayleigh = {suggest:.3}"
    )]
    Overlap {
        /// Sphere id (creation index).
        i: usize,
        /// Sphere id.
        j: usize,
        /// Id of the owner of i.
        body_i: usize,
        /// Id of the owner of j.
        body_j: usize,
        /// Overlap in per cent of the smaller radius.
        percent: f64,
        /// The limit in per cent.
        limit: f64,
        /// When.
        time_s: f64,
        /// Step.
        step: u64,
        /// A time-step fraction to try.
        suggest: f64,
    },
}

/// Checks the world: no non-finite state, no overlap above `max_overlap_fraction` of the smaller radius.
/// `dt_fraction` is the current time step as a fraction of the Rayleigh step, used to suggest a shorter one.
pub fn check(
    world: &World,
    dt_fraction: f64,
    max_overlap_fraction: f64,
) -> Result<(), HealthError> {
    let b = world.bodies();
    let suggest = 0.5 * dt_fraction;
    for k in 0..b.len() {
        if !b.active[k] {
            continue;
        }
        let what = if !b.pos[k].is_finite() {
            Some("position")
        } else if !b.vel[k].is_finite() || !b.ang_mom[k].is_finite() {
            Some("velocity")
        } else {
            None
        };
        if let Some(what) = what {
            return Err(HealthError::NonFinite {
                body: b.id[k].creation_index(),
                what,
                time_s: world.time_s,
                step: world.steps,
                suggest,
            });
        }
    }
    let s = world.spheres();
    // The step pipeline tracks the worst overlap of every evaluation, so this check sees every step's.
    let (frac, k) = world.worst_pair_overlap;
    let worst = (frac > max_overlap_fraction)
        .then(|| {
            world
                .neighbor_pair_list()
                .get(k)
                .map(|p| (frac, p[0] as usize, p[1] as usize))
        })
        .flatten();
    if let Some((frac, i, j)) = worst {
        // Reported by id (creation order), which stays meaningful when a large world renumbers.
        let body_id = |k: usize| b.id[s.body[k] as usize].creation_index();
        return Err(HealthError::Overlap {
            i: s.id[i] as usize,
            j: s.id[j] as usize,
            body_i: body_id(i),
            body_j: body_id(j),
            percent: 100.0 * frac,
            limit: 100.0 * max_overlap_fraction,
            time_s: world.time_s,
            step: world.steps,
            suggest,
        });
    }
    Ok(())
}

//! The grid and tick labels of every plot in the app: marks at 1, 2 or 5 × 10^k, the labelled ones a
//! readable distance apart at any plot size and zoom. egui_plot's default log-10 grid labels only the
//! powers of ten that lie far enough apart, which leaves a small plot over a narrow range (31–34°,
//! 0.005–0.1) with one number on an axis or none.

use egui_plot::{GridInput, GridMark, Plot};

/// Labelled x marks are at least this far apart, points (egui_plot paints an x label only beyond 60
/// points, at full strength from 80).
const X_LABEL_POINTS: f64 = 90.0;

/// Labelled y marks are at least this far apart, points (egui_plot: beyond 20, full from 30).
const Y_LABEL_POINTS: f64 = 36.0;

/// A shorter axis takes closer marks, down to this fraction of the spacing above, to show at least
/// [`MIN_LABELS`] numbers (still beyond egui_plot's own limits of 60 and 20 points).
const CLOSEST_FRACTION: f64 = 0.65;

/// Numbers an axis shows when its length allows.
const MIN_LABELS: usize = 3;

/// Unlabelled grid lines between two labelled marks.
const MINOR_PER_MAJOR: i64 = 5;

/// egui_plot's `grid_spacing` minimum, points: `GridInput::base_step_size` is the value span of this
/// many points, so it is set here explicitly rather than left to the default it must match.
const GRID_MIN_POINTS: f32 = 8.0;

/// `plot` with the app's readable axes.
pub fn readable(plot: Plot<'_>) -> Plot<'_> {
    plot.grid_spacing(GRID_MIN_POINTS..=300.0)
        .x_grid_spacer(spacer(X_LABEL_POINTS))
        .y_grid_spacer(spacer(Y_LABEL_POINTS))
        .x_axis_formatter(|mark, _| label(mark))
        .y_axis_formatter(|mark, _| label(mark))
}

/// The grid of one axis: labelled marks at the smallest 1-2-5 step at least `points` apart.
fn spacer(points: f64) -> impl Fn(GridInput) -> Vec<GridMark> {
    move |input| {
        let per_point = input.base_step_size / f64::from(GRID_MIN_POINTS);
        let (lo, hi) = input.bounds;
        let mut major = nice_step(per_point * points);
        if !(major.is_finite() && major > 0.0 && lo.is_finite() && hi.is_finite()) {
            return Vec::new();
        }
        let marks_in =
            |step: f64| ((hi / step).floor() - (lo / step).ceil() + 1.0).max(0.0) as usize;
        loop {
            let closer = smaller_nice_step(major);
            if marks_in(major) >= MIN_LABELS || closer < CLOSEST_FRACTION * points * per_point {
                break;
            }
            major = closer;
        }
        let minor = major / MINOR_PER_MAJOR as f64;
        let first = (lo / minor).ceil() as i64;
        let last = (hi / minor).floor() as i64;
        if last - first > 10_000 {
            return Vec::new();
        }
        (first..=last)
            .map(|k| GridMark {
                value: k as f64 * minor,
                step_size: if k % MINOR_PER_MAJOR == 0 {
                    major
                } else {
                    minor
                },
            })
            .collect()
    }
}

/// The smallest of 1, 2, 5 × 10^k that is at least `x` (> 0).
pub(super) fn nice_step(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|s| *s >= x * (1.0 - 1e-12))
        .unwrap_or(10.0 * p)
}

/// The 1-2-5 step below `step` (itself a 1-2-5 step).
fn smaller_nice_step(step: f64) -> f64 {
    let p = 10f64.powf(step.log10().floor());
    let m = (step / p).round();
    if m >= 5.0 {
        2.0 * p
    } else if m >= 2.0 {
        p
    } else {
        0.5 * p
    }
}

/// A mark's number with as many decimals as its step needs (0.05 steps: 2; egui_plot's default rounds
/// the step's logarithm, so 0.05 steps would print one decimal and 0.055 as 0.1).
fn label(mark: GridMark) -> String {
    let decimals = (-mark.step_size.log10().floor()).max(0.0) as usize;
    format!("{:.*}", decimals, mark.value)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The labels egui_plot paints on an axis of `points` length over `bounds`, from `spacer`: the marks
    /// inside the bounds whose step is more than `min_points` apart.
    fn labelled(
        spacer: &dyn Fn(GridInput) -> Vec<GridMark>,
        bounds: (f64, f64),
        points: f64,
        min_points: f64,
    ) -> Vec<String> {
        let per_point = (bounds.1 - bounds.0) / points;
        let input = GridInput {
            bounds,
            base_step_size: per_point * f64::from(GRID_MIN_POINTS),
        };
        spacer(input)
            .into_iter()
            .filter(|m| m.step_size / per_point > min_points)
            .map(label)
            .collect()
    }

    /// The axes the app's plots had without numbers (a 100-point angle axis over 22–29°, the Calibrate
    /// view's 0.005–0.1 over 300 points, a heap profile's 0–0.09 m over 110 points) get at least three
    /// numbers with this grid, where egui_plot's default log-10 grid gives them at most one.
    #[test]
    fn small_plots_over_narrow_ranges_get_numbers() {
        let default = egui_plot::log_grid_spacer(10);
        for (bounds, points, min_points, ours) in [
            ((22.0, 29.0), 100.0, 20.0, spacer(Y_LABEL_POINTS)),
            ((0.005, 0.1), 300.0, 60.0, spacer(X_LABEL_POINTS)),
            ((0.0, 0.09), 110.0, 20.0, spacer(Y_LABEL_POINTS)),
        ] {
            let with_default = labelled(&default, bounds, points, min_points);
            let with_ours = labelled(&ours, bounds, points, min_points);
            assert!(with_default.len() <= 1, "{bounds:?}: {with_default:?}");
            assert!(
                (3..=8).contains(&with_ours.len()),
                "{bounds:?}: {with_ours:?}"
            );
        }
        // The numbers say what they are: 0.05-steps keep two decimals.
        let marks = labelled(&spacer(X_LABEL_POINTS), (0.0, 0.2), 400.0, 60.0);
        assert_eq!(marks, ["0.00", "0.05", "0.10", "0.15", "0.20"]);
    }

    #[test]
    fn nice_steps_are_1_2_5() {
        assert_eq!(nice_step(0.013), 0.02);
        assert_eq!(nice_step(3.0), 5.0);
        assert_eq!(nice_step(7.0), 10.0);
        assert_eq!(nice_step(1.0), 1.0);
        assert_eq!(smaller_nice_step(5.0), 2.0);
        assert_eq!(smaller_nice_step(0.2), 0.1);
        assert_eq!(smaller_nice_step(10.0), 5.0);
    }
}

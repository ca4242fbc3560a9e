//! The fit-band rule: which part of each flank the least-squares line is fitted to.
//!
//! One rule for every heap Repose measures (a run, a recording re-measured, a campaign, a photograph, every
//! view of the app), so the same heap always gives the same angle. The band runs from
//! max(low_fraction · H, floor) to high_fraction · H above the base (H: the heap's height). The floor
//! leaves out single lumps lying on the plate around the heap; on a heap so low that the floor would
//! reach 90 % of the upper edge, only the fraction rule applies.

use serde::{Deserialize, Serialize};

use super::Band;

/// The fit-band rule. Lengths are in the units of the image's frame (m for simulated heaps, pixels for
/// photographs, where the floor is normally 0).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitBand {
    /// Lower edge as a fraction of the heap height.
    pub low_fraction: f64,
    /// Lowest lower edge, in the frame's length unit (0: none).
    pub floor: f64,
    /// Upper edge as a fraction of the heap height.
    pub high_fraction: f64,
}

impl Default for FitBand {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The floor of the lump rule in sizes of the largest lump: a band starting 1.2 × size_max above the
/// plate leaves out single lumps lying on it.
pub const LUMP_FLOOR_SIZES: f64 = 1.2;

impl FitBand {
    /// 0.1 H to 0.85 H, no floor: the default of every band (a preset's `[imaging]`, a photograph, a
    /// particle file, a version 1 recording).
    pub const DEFAULT: FitBand = FitBand {
        low_fraction: 0.1,
        floor: 0.0,
        high_fraction: 0.85,
    };

    /// The default fractions with the lump rule's floor, [`LUMP_FLOOR_SIZES`] × `size_max` (the
    /// largest lump's size, in the frame's length unit).
    pub fn above_lumps(size_max: f64) -> Self {
        Self {
            floor: LUMP_FLOOR_SIZES * size_max,
            ..Self::default()
        }
    }

    /// The band of a heap of height `height`.
    pub fn band(&self, height: f64) -> Band {
        let by_fraction = self.low_fraction * height;
        let high = self.high_fraction * height;
        let low = if self.floor < 0.9 * high {
            by_fraction.max(self.floor)
        } else {
            by_fraction
        };
        Band { low, high }
    }

    /// Checks the rule: 0 <= low < high <= 1, floor >= 0; the message names the offending part.
    pub fn check(&self) -> Result<(), String> {
        if !(self.low_fraction >= 0.0 && self.low_fraction < 1.0) {
            return Err(format!(
                "band low fraction = {} (allowed: 0 <= low < 1)",
                self.low_fraction
            ));
        }
        if !(self.high_fraction > self.low_fraction && self.high_fraction <= 1.0) {
            return Err(format!(
                "band high fraction = {} (allowed: low fraction {} < high <= 1)",
                self.high_fraction, self.low_fraction
            ));
        }
        if !(self.floor >= 0.0 && self.floor.is_finite()) {
            return Err(format!("band floor = {} (allowed: >= 0)", self.floor));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_applies_unless_it_reaches_the_top() {
        let rule = FitBand {
            low_fraction: 0.1,
            floor: 0.03,
            high_fraction: 0.85,
        };
        let tall = rule.band(0.2);
        assert_eq!(tall.low, 0.03);
        assert!((tall.high - 0.17).abs() < 1e-15);
        let very_tall = rule.band(1.0);
        assert!((very_tall.low - 0.1).abs() < 1e-15);
        // 0.9 * 0.85 * 0.035 = 0.0268 < floor: the fraction rule alone.
        let low = rule.band(0.035);
        assert!((low.low - 0.0035).abs() < 1e-15);
        assert!(rule.check().is_ok());
        assert!(
            FitBand {
                high_fraction: 0.05,
                ..rule
            }
            .check()
            .is_err()
        );
    }
}

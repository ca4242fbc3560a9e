//! The per-contact memory carried between steps (the tangential spring, the EPSD rolling spring): one
//! contact's record, its storage by columns aligned with the neighbour list, and its SIMD lanes.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::lanes::{Batch, LANES, Vec3};

/// Per-contact memory carried between steps, as the stages read and write it; stored by columns
/// ([`HistoryColumns`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactHistory {
    /// Mindlin tangential spring displacement s, m.
    pub shear_m: DVec3,
    /// EPSD rolling spring torque, N·m.
    pub roll_torque_nm: DVec3,
}

/// The histories of a list of contacts, one column per spring. The rolling spring's column is empty
/// unless the model has that spring ([`super::RollingModel::has_spring`]), so that the other models neither
/// read nor write its memory: with both springs side by side in one record, the default model's pair
/// phase would stream twice the bytes it uses (without the rolling column it is 2.5–3.7 ns per
/// sphere-step faster in the bench).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HistoryColumns {
    /// Mindlin tangential spring displacement of each contact, m.
    pub shear_m: Vec<DVec3>,
    /// EPSD rolling spring torque of each contact, N·m (empty for models without the spring).
    pub roll_torque_nm: Vec<DVec3>,
}

impl HistoryColumns {
    /// Contact `k`'s history (a zero rolling spring without its column).
    pub fn get(&self, k: usize) -> ContactHistory {
        ContactHistory {
            shear_m: self.shear_m[k],
            roll_torque_nm: self.roll_torque_nm.get(k).copied().unwrap_or_default(),
        }
    }

    /// `n` contacts, new ones with zero springs (the rolling column too, where there is one).
    pub fn resize(&mut self, n: usize) {
        self.shear_m.resize(n, DVec3::ZERO);
        if !self.roll_torque_nm.is_empty() {
            self.roll_torque_nm.resize(n, DVec3::ZERO);
        }
    }

    /// Gives the rolling spring a column (zero springs) when `spring`, and drops it otherwise: a model
    /// switched to one with the spring starts it from zero, as a contact that has just begun.
    pub fn keep_spring(&mut self, spring: bool) {
        if !spring {
            self.roll_torque_nm = Vec::new();
        } else if self.roll_torque_nm.len() != self.shear_m.len() {
            self.roll_torque_nm.resize(self.shear_m.len(), DVec3::ZERO);
        }
    }
}

/// A run of [`HistoryColumns`], borrowed for writing (the rolling column empty without the spring).
#[derive(Debug)]
pub struct HistoryRows<'a> {
    /// Tangential spring displacements, m.
    pub shear_m: &'a mut [DVec3],
    /// EPSD rolling spring torques, N·m (empty for models without the spring).
    pub roll_torque_nm: &'a mut [DVec3],
}

impl HistoryRows<'_> {
    /// Sets contact `k`'s history (its rolling spring only where there is a column).
    #[inline(always)]
    pub fn set(&mut self, k: usize, h: ContactHistory) {
        self.shear_m[k] = h.shear_m;
        if let Some(r) = self.roll_torque_nm.get_mut(k) {
            *r = h.roll_torque_nm;
        }
    }
}

/// A contact's history in the stages' number type.
#[derive(Clone, Copy, Debug, Default)]
pub struct HistoryLanes<T = f64> {
    /// Mindlin tangential spring displacement s, m.
    pub shear_m: Vec3<T>,
    /// EPSD rolling spring torque, N·m.
    pub roll_torque_nm: Vec3<T>,
}

impl From<ContactHistory> for HistoryLanes<f64> {
    #[inline(always)]
    fn from(h: ContactHistory) -> Self {
        Self {
            shear_m: h.shear_m.into(),
            roll_torque_nm: h.roll_torque_nm.into(),
        }
    }
}

impl From<HistoryLanes<f64>> for ContactHistory {
    #[inline(always)]
    fn from(h: HistoryLanes<f64>) -> Self {
        Self {
            shear_m: h.shear_m.into(),
            roll_torque_nm: h.roll_torque_nm.into(),
        }
    }
}

impl HistoryLanes<Batch> {
    /// Each lane's history, packed.
    #[inline(always)]
    pub fn gather(h: [ContactHistory; LANES]) -> Self {
        Self {
            shear_m: Vec3::gather(h.map(|c| c.shear_m)),
            roll_torque_nm: Vec3::gather(h.map(|c| c.roll_torque_nm)),
        }
    }

    /// Lane `l`'s history.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> ContactHistory {
        ContactHistory {
            shear_m: self.shear_m.lane(l),
            roll_torque_nm: self.roll_torque_nm.lane(l),
        }
    }
}

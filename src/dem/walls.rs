//! Analytic walls: infinite plane, finite square plate, finite open cylinder shell moving along its axis.
//!
//! A wall touches a sphere at the point of its surface closest to the sphere centre; a contact exists
//! when that distance is below the radius. Edges and rims come for free: past a plate's edge or below a
//! cylinder's rim the closest point is on the edge, so spheres tip over it and roll under it.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::dem::mixing::MaterialId;

/// Shape and motion of one wall.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum WallShape {
    /// One-sided infinite plane through `point` with unit `normal` pointing into the particle side.
    Plane {
        /// A point on the plane, m.
        point: DVec3,
        /// Unit normal towards the particles.
        normal: DVec3,
    },
    /// Horizontal square plate (normal +z) of side `size_m` centred at `center`; both faces and its edges touch.
    Plate {
        /// Centre of the plate, m.
        center: DVec3,
        /// Side length, m.
        size_m: f64,
    },
    /// Vertical open cylinder shell (axis +z) of zero thickness: both faces and both rims touch.
    Cylinder {
        /// Centre of the bottom rim, m.
        base_center: DVec3,
        /// Shell radius (the inner radius of the real tube), m.
        radius_m: f64,
        /// Height, m.
        height_m: f64,
    },
}

/// A wall of a world: its place in the order the walls were added ([`crate::dem::World::add_wall`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct WallId(pub u32);

/// A wall: shape, material and a prescribed translation velocity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    /// Geometry.
    pub shape: WallShape,
    /// Material of the wall surface.
    pub material: MaterialId,
    /// Prescribed velocity, m/s (the lift of the bottomless cylinder).
    pub velocity_m_s: DVec3,
    /// False once removed from the simulation (it no longer touches anything).
    pub active: bool,
}

/// Where a sphere touches a wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WallTouch {
    /// Overlap with a one-sided plane: unit normal and overlap δn (m).
    Plane(DVec3, f64),
    /// Closest surface point of a two-sided wall.
    Point(DVec3),
}

impl Wall {
    /// A fixed wall.
    pub fn fixed(shape: WallShape, material: MaterialId) -> Self {
        Self {
            shape,
            material,
            velocity_m_s: DVec3::ZERO,
            active: true,
        }
    }

    /// Advances the prescribed motion by `dt_s`.
    pub fn advance(&mut self, dt_s: f64) {
        let d = self.velocity_m_s * dt_s;
        match &mut self.shape {
            WallShape::Plane { point, .. } => *point += d,
            WallShape::Plate { center, .. } => *center += d,
            WallShape::Cylinder { base_center, .. } => *base_center += d,
        }
    }

    /// A point that moves with the wall (for the neighbour list's rebuild rule), m.
    pub fn reference_point(&self) -> DVec3 {
        match self.shape {
            WallShape::Plane { point, .. } => point,
            WallShape::Plate { center, .. } => center,
            WallShape::Cylinder { base_center, .. } => base_center,
        }
    }

    /// True when a sphere centre `x` is closer than `reach` to the wall surface, active or not (the
    /// neighbour list keeps such spheres as wall candidates).
    pub fn within_reach(&self, x: DVec3, reach: f64) -> bool {
        match self.geometry(x, reach) {
            Some(WallTouch::Plane(..)) => true,
            Some(WallTouch::Point(p)) => (x - p).length_squared() < reach * reach,
            None => false,
        }
    }

    /// The contact geometry of a sphere (centre `x`, radius `r`), or `None` when it cannot touch.
    // Always inlined: the wall stage calls it per candidate, and with `geometry` out of line gather and
    // walls are about 1.2 ns per sphere-step slower.
    #[inline(always)]
    pub fn touch(&self, x: DVec3, r: f64) -> Option<WallTouch> {
        if !self.active {
            return None;
        }
        self.geometry(x, r)
    }

    #[inline(always)]
    fn geometry(&self, x: DVec3, r: f64) -> Option<WallTouch> {
        match self.shape {
            WallShape::Plane { point, normal } => {
                let dist = (x - point).dot(normal);
                (dist < r && dist > -r).then_some(WallTouch::Plane(normal, r - dist))
            }
            WallShape::Plate { center, size_m } => {
                let h = 0.5 * size_m;
                if (x.z - center.z).abs() >= r {
                    return None;
                }
                let p = DVec3::new(
                    x.x.clamp(center.x - h, center.x + h),
                    x.y.clamp(center.y - h, center.y + h),
                    center.z,
                );
                Some(WallTouch::Point(p))
            }
            WallShape::Cylinder {
                base_center,
                radius_m,
                height_m,
            } => {
                let dz_lo = base_center.z - x.z;
                let dz_hi = x.z - (base_center.z + height_m);
                if dz_lo >= r || dz_hi >= r {
                    return None;
                }
                let radial = DVec3::new(x.x - base_center.x, x.y - base_center.y, 0.0);
                let rho = radial.length();
                if (rho - radius_m).abs() >= r || rho == 0.0 {
                    return None;
                }
                let on_shell = base_center + radial * (radius_m / rho);
                let z = x.z.clamp(base_center.z, base_center.z + height_m);
                Some(WallTouch::Point(DVec3::new(on_shell.x, on_shell.y, z)))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cylinder_rim_is_a_contact_edge() {
        let w = Wall::fixed(
            WallShape::Cylinder {
                base_center: DVec3::new(0.0, 0.0, 0.1),
                radius_m: 0.065,
                height_m: 0.39,
            },
            0,
        );
        // Just below the rim on the shell line: the closest point is on the rim.
        match w.touch(DVec3::new(0.065, 0.0, 0.095), 0.01) {
            Some(WallTouch::Point(p)) => {
                assert!((p - DVec3::new(0.065, 0.0, 0.1)).length() < 1e-12)
            }
            other => panic!("expected a rim contact, got {other:?}"),
        }
        // Well inside the tube: no contact.
        assert!(w.touch(DVec3::new(0.0, 0.01, 0.2), 0.01).is_none());
    }

    #[test]
    fn plate_edge_lets_spheres_tip_over() {
        let w = Wall::fixed(
            WallShape::Plate {
                center: DVec3::ZERO,
                size_m: 0.6,
            },
            0,
        );
        match w.touch(DVec3::new(0.305, 0.0, 0.004), 0.01) {
            Some(WallTouch::Point(p)) => assert!((p - DVec3::new(0.3, 0.0, 0.0)).length() < 1e-12),
            other => panic!("expected an edge contact, got {other:?}"),
        }
        // Past the edge by more than a radius: the closest point is out of reach.
        let far = DVec3::new(0.32, 0.0, 0.004);
        match w.touch(far, 0.01) {
            Some(WallTouch::Point(p)) => assert!((far - p).length() > 0.01),
            None => {}
            Some(other) => panic!("unexpected {other:?}"),
        }
    }
}

//! A filled column as a particle file: the state a lift starts from after its fill, written by one code
//! and read by the other, so that the fill's part and the lift's part of a difference between Repose and
//! LIGGGHTS can be measured apart (the split experiment of `docs/physics.md` §6).
//!
//! The file is a LIGGGHTS text dump (`id type x y z radius`, z up, the plate at z = 0, metres): LIGGGHTS'
//! own `post/filled.dump` from an exported deck, or the `column.dump` that `repose run --out` writes when
//! its lift starts. A clump's spheres have consecutive ids in the template's sphere order, as LIGGGHTS
//! creates them; each body is rebuilt from its spheres: its scale from their radii, its orientation by
//! the least-squares rotation of the template onto them (Kabsch), its centre of mass from both.

use std::io::Write as _;
use std::path::Path;

use glam::{DMat3, DQuat, DVec3};

use crate::dem::{ClumpTemplate, MassProperties, World};
use crate::experiment::formats::particle_file::{ParticleFileError, read_dump_atoms};
use crate::experiment::preset::{LoadedPreset, TemplateFile};
use crate::fsutil::atomic_write;

/// Errors reading or writing a column.
#[derive(Debug, thiserror::Error)]
pub enum ColumnError {
    /// The file cannot be read as a dump.
    #[error(transparent)]
    File(#[from] ParticleFileError),
    /// The dump has no `id` column.
    #[error(
        "{file}: the ATOMS header lacks the column 'id' (a column needs each sphere's id to group spheres into clumps)"
    )]
    NoIds {
        /// The file.
        file: String,
    },
    /// The number of spheres is not a whole number of clumps.
    #[error("{file}: {spheres} spheres are not a whole number of {per_body}-sphere clumps")]
    Count {
        /// The file.
        file: String,
        /// Spheres read.
        spheres: usize,
        /// Spheres per clump of the template.
        per_body: usize,
    },
    /// A group of spheres is not the template.
    #[error(
        "{file}: spheres with ids {first_id}..{last_id} are not the template {template}: {why}"
    )]
    NotTemplate {
        /// The file.
        file: String,
        /// First id of the group.
        first_id: u64,
        /// Last id of the group.
        last_id: u64,
        /// The template's name.
        template: String,
        /// What does not match.
        why: String,
    },
    /// The preset's template cannot be loaded.
    #[error("{0}")]
    Template(String),
    /// Writing the file.
    #[error("writing {file}: {source}")]
    Write {
        /// The file.
        file: String,
        /// Why.
        source: std::io::Error,
    },
}

/// One clump of a column.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColumnBody {
    /// Template scale.
    pub scale: f64,
    /// Centre of mass, m.
    pub position_m: DVec3,
    /// Orientation of the template frame.
    pub orientation: DQuat,
}

/// Largest distance, relative to the clump's size, between a sphere and the rebuilt clump's sphere, and
/// largest relative spread of the radii's scale: LIGGGHTS' default dump format keeps six digits.
const RIGID_TOLERANCE: f64 = 1e-4;

/// Reads a column of the preset's clumps.
pub fn read_preset_column(
    preset: &LoadedPreset,
    path: &Path,
) -> Result<Vec<ColumnBody>, ColumnError> {
    let template = TemplateFile::find(&preset.preset.particles.template, preset.dir.as_deref())
        .map_err(|e| ColumnError::Template(e.to_string()))?
        .clump();
    let unit = template
        .mass_properties(120)
        .map_err(|e| ColumnError::Template(e.to_string()))?;
    read_column(path, &template, &unit)
}

/// Reads a column from a dump of `template`'s clumps (`unit`: its mass properties at scale 1).
pub fn read_column(
    path: &Path,
    template: &ClumpTemplate,
    unit: &MassProperties,
) -> Result<Vec<ColumnBody>, ColumnError> {
    let file = path.display().to_string();
    let reader = std::fs::File::open(path).map_err(|e| ParticleFileError::Io {
        file: file.clone(),
        message: e.to_string(),
    })?;
    let mut atoms = read_dump_atoms(std::io::BufReader::new(reader), &file)?;
    if atoms.iter().any(|a| a.id.is_none()) {
        return Err(ColumnError::NoIds { file });
    }
    atoms.sort_by_key(|a| a.id);
    let n = template.spheres.len();
    if n == 0 || atoms.len() % n != 0 {
        return Err(ColumnError::Count {
            file,
            spheres: atoms.len(),
            per_body: n,
        });
    }
    let ref_mean = template.spheres.iter().map(|s| s.center_m).sum::<DVec3>() / n as f64;
    let size = template
        .spheres
        .iter()
        .map(|s| (s.center_m - ref_mean).length() + s.radius_m)
        .fold(0.0, f64::max);
    atoms
        .chunks(n)
        .map(|group| {
            let not = |why: String| ColumnError::NotTemplate {
                file: file.clone(),
                first_id: group[0].id.unwrap_or(0),
                last_id: group[n - 1].id.unwrap_or(0),
                template: template.name.clone(),
                why,
            };
            let scale = group[0].radius / template.spheres[0].radius_m;
            for (a, s) in group.iter().zip(&template.spheres) {
                let ratio = a.radius / s.radius_m;
                if ((ratio - scale) / scale).abs() > RIGID_TOLERANCE {
                    return Err(not(format!(
                        "the radii are not one scale of the template's ({ratio} against {scale})"
                    )));
                }
            }
            let centres: Vec<DVec3> = group.iter().map(|a| DVec3::from_array(a.centre)).collect();
            let mean = centres.iter().copied().sum::<DVec3>() / n as f64;
            let from: Vec<DVec3> = template
                .spheres
                .iter()
                .map(|s| (s.center_m - ref_mean) * scale)
                .collect();
            let to: Vec<DVec3> = centres.iter().map(|c| *c - mean).collect();
            let orientation = best_rotation(&from, &to);
            let worst = from
                .iter()
                .zip(&to)
                .map(|(f, t)| (orientation * *f - *t).length())
                .fold(0.0, f64::max);
            if worst > RIGID_TOLERANCE * size * scale {
                return Err(not(format!(
                    "the spheres are {worst:.3e} m from the rigid template's places"
                )));
            }
            Ok(ColumnBody {
                scale,
                position_m: mean + orientation * ((unit.center_of_mass_m - ref_mean) * scale),
                orientation,
            })
        })
        .collect()
}

/// The rotation that takes the points `from` onto `to` in the least-squares sense (Kabsch), both centred.
fn best_rotation(from: &[DVec3], to: &[DVec3]) -> DQuat {
    let mut h = nalgebra::Matrix3::<f64>::zeros();
    for (f, t) in from.iter().zip(to) {
        h += nalgebra::Vector3::new(t.x, t.y, t.z)
            * nalgebra::Vector3::new(f.x, f.y, f.z).transpose();
    }
    let svd = h.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return DQuat::IDENTITY;
    };
    let mut d = nalgebra::Matrix3::<f64>::identity();
    if (u * v_t).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = u * d * v_t;
    let m = DMat3::from_cols_array(&[
        r[(0, 0)],
        r[(1, 0)],
        r[(2, 0)],
        r[(0, 1)],
        r[(1, 1)],
        r[(2, 1)],
        r[(0, 2)],
        r[(1, 2)],
        r[(2, 2)],
    ]);
    DQuat::from_mat3(&m).normalize()
}

/// Writes the world's active clumps as a column dump: ids 1, 2, … in body-id order and, within a body, in
/// the template's sphere order; atom type 1; LIGGGHTS' `filled.dump` columns.
pub fn write_column(path: &Path, world: &World, time_s: f64) -> Result<(), ColumnError> {
    let mut rows = Vec::new();
    let mut id = 0u64;
    let b = world.bodies();
    for body in world.body_ids() {
        let k = world.body_index(body);
        if !b.active[k] {
            continue;
        }
        let first = b.first_sphere[k] as usize;
        for s in first..first + b.sphere_count[k] as usize {
            id += 1;
            // From the body's pose, so the sphere is where the body is now, whatever the engine cached.
            let p = b.pos[k] + b.quat[k] * world.spheres().offset[s];
            rows.push(format!(
                "{id} 1 {:.12e} {:.12e} {:.12e} {:.12e}",
                p.x,
                p.y,
                p.z,
                world.spheres().radius_m[s]
            ));
        }
    }
    let mut text = Vec::new();
    let _ = writeln!(text, "ITEM: TIMESTEP\n{}", world.steps);
    let _ = writeln!(text, "ITEM: TIME\n{time_s:.9}");
    let _ = writeln!(text, "ITEM: NUMBER OF ATOMS\n{}", rows.len());
    let _ = writeln!(text, "ITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n-1 1");
    let _ = writeln!(text, "ITEM: ATOMS id type x y z radius");
    for r in rows {
        let _ = writeln!(text, "{r}");
    }
    atomic_write(path, &text).map_err(|source| ColumnError::Write {
        file: path.display().to_string(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_best_rotation_recovers_a_rotation() {
        let q = DQuat::from_axis_angle(DVec3::new(0.3, -0.5, 0.8).normalize(), 2.1);
        let from = [
            DVec3::new(1.0, 0.0, 0.2),
            DVec3::new(-0.4, 0.7, 0.0),
            DVec3::new(0.1, -0.3, 0.9),
            DVec3::new(-0.7, -0.4, -1.1),
        ];
        let to: Vec<DVec3> = from.iter().map(|f| q * *f).collect();
        let fit = best_rotation(&from, &to);
        assert!(fit.dot(q).abs() > 1.0 - 1e-12, "{fit:?} against {q:?}");
    }
}

//! A preset's bottomless-cylinder lift as a LIGGGHTS-PUBLIC 3.8 input deck, so a lab can run the calibrated
//! case in the engine it already has. `liggghts -in in.lift`, run in the deck's folder, writes the final
//! heap to `post/final.dump`, which `repose measure` reads like a simulated heap.
//!
//! What maps one to one: the materials (E = 2G(1 + ν)), restitution, static and rolling friction per pair,
//! Hertz–Mindlin with history, the clump template as a `multisphere` type, the plate, the cylinder (a
//! generated STL mesh moved at the lift speed), the factory's face, rate, speed and extrusion (LIGGGHTS'
//! `insert/stream`, which Repose's factory follows), the time step, and the phases with Repose's rules:
//! the fill ends when every clump has crossed the face, each settle lasts its minimum and then until the
//! kinetic energy per clump, translation and rotation (`ke/multisphere` + `erotate/multisphere`; thermo's
//! `ke` is translation only), is below the preset's threshold, the lift runs until the rim clears the heap.
//! With a column (`--column`), the deck creates that column's clumps at rest instead of filling.
//!
//! What does not: LIGGGHTS' `rolling_friction cdt` takes the *relative* angular velocity of the pair, the
//! elastic normal force k_n δ_n and the lever arm R* (half a sphere's radius for two equal spheres; the
//! sphere's own radius against a wall), while Repose's EDEM default takes each body's own ω̂, |F_n| and the
//! element's radius. The deck passes the preset's μr unchanged, so between two coal spheres LIGGGHTS
//! applies about half Repose's rolling torque and none to a pair rolling together; with the preset's
//! lever arm the contact-to-centre-of-mass distance (the paper preset's), Repose's torque on a clump is
//! larger again, by that distance over R*. The deck's header states the preset's lever arm. Sizes are drawn from
//! five equal-number bins across [size_min, size_max] (LIGGGHTS takes a discrete distribution), and
//! LIGGGHTS' insertion uses its own random numbers: the same seed is not the same fill. The cylinder mesh
//! counts a sphere touching two facets across their edge twice (`docs/physics.md` §6.3). A preset's rolling
//! limiter or EPSD model have no counterpart in LIGGGHTS' cdt: the deck refuses them.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::dem::timestep::rayleigh_time_step_s;
use crate::experiment::formats::column::ColumnBody;
use crate::experiment::preset::fields::RollingChoice;
use crate::experiment::preset::{LoadedPreset, TemplateFile};
use crate::fsutil::atomic_write;

/// Errors exporting a deck.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The preset asks for something the deck cannot express.
    #[error("{0}")]
    Unsupported(String),
    /// Writing a file.
    #[error("writing {file}: {source}")]
    Write {
        /// The file.
        file: String,
        /// Why.
        source: std::io::Error,
    },
}

/// Size bins of the exported distribution.
const SIZE_BINS: usize = 5;
/// The deck's faceted cylinder: facets around and rows of them up. The default, 72 × 6, is the deck's
/// usual mesh; other divisions measure what the facets' edges do to the heap (`docs/physics.md` §6.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CylinderMesh {
    /// Facet pairs around the circumference.
    pub segments: usize,
    /// Rows of them up the height.
    pub rows: usize,
}

impl Default for CylinderMesh {
    fn default() -> Self {
        Self {
            segments: 72,
            rows: 6,
        }
    }
}

impl CylinderMesh {
    /// The allowed divisions: 8 to 2000 around, 1 to 200 up.
    pub const ALLOWED: &'static str = "segments 8..=2000, rows 1..=200";

    /// Whether the division is allowed.
    pub fn is_allowed(&self) -> bool {
        (8..=2000).contains(&self.segments) && (1..=200).contains(&self.rows)
    }
}

/// An ASCII STL facet.
fn facet(out: &mut String, a: [f64; 3], b: [f64; 3], c: [f64; 3]) {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
        .sqrt()
        .max(f64::MIN_POSITIVE);
    let _ = writeln!(
        out,
        "  facet normal {:e} {:e} {:e}",
        n[0] / len,
        n[1] / len,
        n[2] / len
    );
    out.push_str("    outer loop\n");
    for p in [a, b, c] {
        let _ = writeln!(out, "      vertex {:e} {:e} {:e}", p[0], p[1], p[2]);
    }
    out.push_str("    endloop\n  endfacet\n");
}

/// The open cylinder (axis z, bottom rim at z = 0) as an ASCII STL.
fn cylinder_stl(radius_m: f64, height_m: f64, mesh: CylinderMesh) -> String {
    let mut out = String::from("solid cylinder\n");
    for k in 0..mesh.rows {
        let (z0, z1) = (
            height_m * k as f64 / mesh.rows as f64,
            height_m * (k + 1) as f64 / mesh.rows as f64,
        );
        for i in 0..mesh.segments {
            let angle = |j: usize| std::f64::consts::TAU * j as f64 / mesh.segments as f64;
            let (a0, a1) = (angle(i), angle(i + 1));
            let p = |a: f64, z: f64| [radius_m * a.cos(), radius_m * a.sin(), z];
            facet(&mut out, p(a0, z0), p(a0, z1), p(a1, z0));
            facet(&mut out, p(a1, z0), p(a0, z1), p(a1, z1));
        }
    }
    out.push_str("endsolid cylinder\n");
    out
}

/// A horizontal square of side `side_m` centred on the axis at height `z_m`, as an ASCII STL.
fn square_stl(name: &str, side_m: f64, z_m: f64) -> String {
    let h = 0.5 * side_m;
    let (a, b, c, d) = ([-h, -h, z_m], [h, -h, z_m], [h, h, z_m], [-h, h, z_m]);
    let mut out = format!("solid {name}\n");
    facet(&mut out, a, b, c);
    facet(&mut out, a, c, d);
    let _ = writeln!(out, "endsolid {name}");
    out
}

/// The files of a deck: name and content; with `column`, the deck starts from that filled column instead
/// of filling (the split experiment, `formats/column.rs`).
pub fn deck(
    preset: &LoadedPreset,
    seed: u64,
    column: Option<&[ColumnBody]>,
    mesh: CylinderMesh,
) -> Result<Vec<(PathBuf, String)>, ExportError> {
    let p = &preset.preset;
    let unsupported =
        |what: &str| Err(ExportError::Unsupported(format!("{}: {what}", preset.file)));
    if p.contact.rolling != RollingChoice::Cdt {
        return unsupported(
            "only contact.rolling = \"cdt\" can be exported (LIGGGHTS' epsd has other parameters)",
        );
    }
    if p.contact.rolling_limiter {
        return unsupported("contact.rolling_limiter has no LIGGGHTS counterpart");
    }
    if p.particles.fill_mass_kg > 0.0 {
        return unsupported("particles.fill_mass_kg: the deck fills by count (particles.count)");
    }
    let template = TemplateFile::find(&p.particles.template, preset.dir.as_deref())
        .map_err(|e| ExportError::Unsupported(e.to_string()))?;
    let r_min_ref = template
        .spheres
        .iter()
        .map(|s| s.radius_m)
        .fold(f64::INFINITY, f64::min);
    let scale_min = p.particles.size_min_m / template.reference_size_m;
    let dt = p.numerics.dt_fraction_of_rayleigh
        * rayleigh_time_step_s(r_min_ref * scale_min, &p.materials.coal);
    let youngs = |m: &crate::dem::Material| 2.0 * m.shear_modulus_pa * (1.0 + m.poisson);
    let (coal, steel) = (&p.materials.coal, &p.materials.steel);
    let (cc, cs) = (&p.interactions.coal_coal, &p.interactions.coal_steel);

    let mut multisphere = String::new();
    for s in &template.spheres {
        let c = s.center_m;
        let _ = writeln!(
            multisphere,
            "{:e} {:e} {:e} {:e}",
            c[0], c[1], c[2], s.radius_m
        );
    }

    let mut particles = String::from(
        "# The clump template as a multisphere type, scaled into five equal-number size bins.\n",
    );
    let mut dist = format!(
        "fix pdd all particledistribution/discrete/numberbased {} {SIZE_BINS}",
        prime(seed, 0)
    );
    for k in 0..SIZE_BINS {
        // Bin centres of the uniform size distribution.
        let size = p.particles.size_min_m
            + (p.particles.size_max_m - p.particles.size_min_m) * (k as f64 + 0.5)
                / SIZE_BINS as f64;
        let scale = size / template.reference_size_m;
        let _ = writeln!(
            particles,
            "fix pts{k} all particletemplate/multisphere {} atom_type 1 density constant {} nspheres {} ntry 1000000 spheres file clump.multisphere scale {scale} type {}",
            prime(seed, k as u64 + 1),
            coal.density_kg_m3,
            template.spheres.len(),
            k + 1
        );
        let _ = write!(dist, " pts{k} {}", 1.0 / SIZE_BINS as f64);
    }
    particles.push_str(&dist);
    particles.push('\n');

    let materials = format!(
        "# Materials and contacts: type 1 coal, type 2 steel; E = 2 G (1 + nu).\n\
         hard_particles yes\n\
         fix m1 all property/global youngsModulus peratomtype {e_coal:e} {e_steel:e}\n\
         fix m2 all property/global poissonsRatio peratomtype {nu_coal} {nu_steel}\n\
         fix m3 all property/global coefficientRestitution peratomtypepair 2 {e_cc} {e_cs} {e_cs} {e_cs}\n\
         fix m4 all property/global coefficientFriction peratomtypepair 2 {f_cc} {f_cs} {f_cs} {f_cs}\n\
         fix m5 all property/global coefficientRollingFriction peratomtypepair 2 {r_cc} {r_cs} {r_cs} {r_cs}\n\
         pair_style gran model hertz tangential history rolling_friction cdt\n\
         pair_coeff * *\n\
         fix grav all gravity {g} vector 0.0 0.0 -1.0\n",
        e_coal = youngs(coal),
        e_steel = youngs(steel),
        nu_coal = coal.poisson,
        nu_steel = steel.poisson,
        e_cc = cc.restitution,
        e_cs = cs.restitution,
        f_cc = cc.static_friction,
        f_cs = cs.static_friction,
        r_cc = cc.rolling_friction,
        r_cs = cs.rolling_friction,
        g = 9.81,
    );

    let half_plate = 0.5 * p.plate.size_m;
    let face_z = p.cylinder.height_m + p.factory.above_rim_m;
    let top = face_z + p.factory.extrude_m + 0.1;
    let count = p.particles.count;
    let st = &p.stop;
    let main = format!(
        r#"# The bottomless-cylinder lift of {preset_file}, written by `repose export liggghts`.
# Run it in this folder: liggghts -in in.lift   (the final heap: post/final.dump; measure it with
# `repose measure post/final.dump`). -var seed P (a prime above 10000) changes the insertion's random
# numbers.
# The rolling friction passes unchanged into LIGGGHTS' cdt, which uses the relative angular velocity,
# the elastic normal force and R*; the preset's CDT lever arm is "{lever_arm}" (see Repose's
# src/experiment/interop/export_liggghts.rs for what differs). The phases follow Repose's rules; what cannot be
# made equal (Monte Carlo clump mass properties, the faceted cylinder's edges, five size bins, an infinite
# floor) is in Repose's docs/physics.md section 6.3.
variable seed index {insert_seed}
atom_style granular
atom_modify map array sort 0 0
boundary f f f
newton off
communicate single vel yes
units si
# Bodies whose centre leaves |x|, |y| < {half_plate} m fall off the plate and leave the box.
region box block -{half_plate} {half_plate} -{half_plate} {half_plate} -0.01 {top} units box
create_box 2 box
neighbor {skin} bin
neigh_modify delay 0

include materials.inc
{insertion}timestep {dt:e}

fix plate all wall/gran model hertz tangential history rolling_friction cdt primitive type 2 zplane 0.0
fix cyl all mesh/surface file meshes/cylinder.stl type 2
{face}fix cylwall all wall/gran model hertz tangential history rolling_friction cdt mesh n_meshes 1 meshes cyl
{stream}fix integr all multisphere allow_group_and_set yes
variable zmax equal bound(all,zmax)
# The rest tests count translation and rotation of the bodies, as Repose's do (thermo's ke is translation only).
compute ketr all ke/multisphere
compute kerot all erotate/multisphere
variable nbody equal atoms/{nspheres}
variable kepc equal (c_ketr+c_kerot)/(v_nbody+1e-30)
thermo_style custom step time atoms ke v_kepc v_zmax
thermo {thermo}
thermo_modify lost ignore norm no

{fill}
# Settle: at least {settle_min} s, then until the kinetic energy per clump is below {rest} J, at most {settle_max} s.
variable t0 equal $(time)
variable ts equal time-v_t0
label settle
run {chunk_steps}
if "${{ts}} < {settle_min}" then "jump SELF settle"
if "${{kepc}} > {rest} && ${{ts}} < {settle_max}" then "jump SELF settle"

# Lift at {lift} m/s until the rim is {clearance} m above the highest sphere's top, at most {lift_max} m.
write_dump all custom post/filled.dump id type x y z radius modify format "%d %d %.12e %.12e %.12e %.12e"
variable tl equal $(time)
variable rim equal {lift}*(time-v_tl)
variable clear equal v_zmax+{top_margin}+{clearance}
fix lift all move/mesh mesh cyl linear 0. 0. {lift}
label lifting
run {lift_chunk_steps}
if "${{rim}} < ${{clear}} && ${{rim}} < {lift_max}" then "jump SELF lifting"
unfix lift
unfix cylwall

# Settle again: at least {post_min} s, then until at rest, at most {post_max} s.
variable tp equal $(time)
variable tq equal time-v_tp
label post
run {chunk_steps}
if "${{tq}} < {post_min}" then "jump SELF post"
if "${{kepc}} > {rest} && ${{tq}} < {post_max}" then "jump SELF post"
write_dump all custom post/final.dump id type x y z radius modify format "%d %d %.12e %.12e %.12e %.12e"
print "FINAL atoms=$(atoms) zmax=$(v_zmax) ke=$(ke) time=$(time)"
"#,
        preset_file = preset.file,
        insertion = match column {
            Some(_) => "include column.inc\n".to_string(),
            None => "include particles.inc\n".to_string(),
        },
        face = match column {
            Some(_) => "",
            None => "fix face all mesh/surface/planar file meshes/face.stl type 1\n",
        },
        stream = match column {
            Some(_) => String::new(),
            None => format!(
                "fix ins all insert/stream seed ${{seed}} distributiontemplate pdd nparticles {count} particlerate {rate} &\n    \
                 vel constant 0. 0. -{speed} overlapcheck yes all_in yes orientation random insertion_face face extrude_length {extrude}\n",
                rate = p.factory.rate_per_s,
                speed = p.factory.insert_speed_m_s,
                extrude = p.factory.extrude_m,
            ),
        },
        fill = match column {
            Some(bodies) => format!(
                "# Fill: none; the {n} clumps of Repose's column are created at rest at step 1 (column.inc).\n\
                 run 1\n\
                 include column-unfix.inc\n\
                 write_dump all custom post/column.dump id type x y z radius modify format \"%d %d %.12e %.12e %.12e %.12e\"\n",
                n = bodies.len()
            ),
            None => format!(
                "# Fill: until every clump is inserted, then until the last one has crossed the face (Repose's fill\n\
                 # ends when the last clump is released there).\n\
                 label filling\n\
                 run {chunk_steps}\n\
                 if \"$(atoms) < {all_spheres} && $(time) < {fill_max}\" then \"jump SELF filling\"\n\
                 run {cross_steps}\n\
                 unfix ins\n",
                chunk_steps = ((0.01 / dt).round() as u64).max(1),
                all_spheres = count * template.spheres.len(),
                fill_max = 3.0 * count as f64 / p.factory.rate_per_s + 10.0,
                cross_steps =
                    ((p.factory.extrude_m / p.factory.insert_speed_m_s / dt).ceil() as u64).max(1),
            ),
        },
        insert_seed = prime(seed, 99),
        lever_arm = p.contact.lever_arm,
        skin = p.numerics.skin_m,
        thermo = ((0.1 / dt).round() as u64).max(1),
        nspheres = template.spheres.len(),
        chunk_steps = ((0.01 / dt).round() as u64).max(1),
        lift_chunk_steps = ((0.002 / p.cylinder.lift_speed_m_s / dt).round() as u64).max(1),
        settle_min = st.settle_min_s,
        settle_max = st.settle_max_s,
        post_min = st.post_min_s,
        post_max = st.post_max_s,
        rest = format_args!("{:.12}", st.rest_ke_per_clump_j),
        lift = p.cylinder.lift_speed_m_s,
        lift_max = p.cylinder.lift_max_m,
        clearance = p.cylinder.clearance_m,
        // zmax is the highest atom centre: add the largest sphere's radius to reach its top.
        top_margin = format_args!(
            "{:.6}",
            template
                .spheres
                .iter()
                .map(|s| s.radius_m)
                .fold(0.0, f64::max)
                * p.particles.size_max_m
                / template.reference_size_m
        ),
    );
    let mut files = vec![
        (PathBuf::from("in.lift"), main),
        (PathBuf::from("materials.inc"), materials),
        (PathBuf::from("particles.inc"), particles),
        (PathBuf::from("clump.multisphere"), multisphere),
        (
            PathBuf::from("meshes/cylinder.stl"),
            cylinder_stl(0.5 * p.cylinder.diameter_m, p.cylinder.height_m, mesh),
        ),
        (
            PathBuf::from("meshes/face.stl"),
            square_stl("face", p.factory.size_m, face_z),
        ),
    ];
    if let Some(bodies) = column {
        files.extend(column_files(bodies, &template, coal.density_kg_m3, seed));
    }
    Ok(files)
}

/// The files that create a column's clumps in LIGGGHTS: one multisphere template per clump holding its
/// spheres where they are relative to its centre of mass (so the template's own frame is the world's and
/// LIGGGHTS inserts it unrotated, which places the spheres exactly; a rotated insertion turns LIGGGHTS'
/// Monte Carlo principal axes instead), inserted at rest into a box region 2e-7 m wide about that centre.
fn column_files(
    bodies: &[ColumnBody],
    template: &TemplateFile,
    density_kg_m3: f64,
    seed: u64,
) -> Vec<(PathBuf, String)> {
    let clump = template.clump();
    let com = clump
        .mass_properties(120)
        .map(|m| m.center_of_mass_m)
        .unwrap_or_default();
    let mut files = Vec::new();
    let mut inc = String::from(
        "# Repose's column: one template, distribution and insertion per clump (written by `repose export liggghts --column`).\n",
    );
    let mut unfix = String::new();
    for (k, b) in bodies.iter().enumerate() {
        let mut spheres = String::new();
        for s in &clump.spheres {
            let c = b.orientation * ((s.center_m - com) * b.scale);
            let _ = writeln!(
                spheres,
                "{:.12e} {:.12e} {:.12e} {:.12e}",
                c.x,
                c.y,
                c.z,
                s.radius_m * b.scale
            );
        }
        files.push((PathBuf::from(format!("column/{k}.multisphere")), spheres));
        let x = b.position_m;
        let (k3, h) = (3 * k as u64, 1e-7);
        let _ = writeln!(
            inc,
            "fix ct{k} all particletemplate/multisphere {} atom_type 1 density constant {density_kg_m3} nspheres {} ntry 200000 spheres file column/{k}.multisphere scale 1.0 type {}\n\
             fix cd{k} all particledistribution/discrete/numberbased {} 1 ct{k} 1.0\n\
             region cr{k} block {} {} {} {} {} {} units box volume_limit 1e-30\n\
             fix ci{k} all insert/pack seed {} distributiontemplate cd{k} insert_every once overlapcheck no all_in no vel constant 0. 0. 0. orientation constant 1. 0. 0. 0. region cr{k} particles_in_region 1",
            prime(seed, 2000 + k3),
            clump.spheres.len(),
            k + 1,
            prime(seed, 2001 + k3),
            x.x - h,
            x.x + h,
            x.y - h,
            x.y + h,
            x.z - h,
            x.z + h,
            prime(seed, 2002 + k3),
        );
        // Once the clumps exist their templates only cost time (about a third of every step here).
        let _ = writeln!(unfix, "unfix ci{k}\nunfix cd{k}\nunfix ct{k}");
    }
    files.push((PathBuf::from("column.inc"), inc));
    files.push((PathBuf::from("column-unfix.inc"), unfix));
    files
}

/// LIGGGHTS wants large primes as seeds; these are the k-th prime above 10 000 000 offset by the seed.
fn prime(seed: u64, k: u64) -> u64 {
    let is_prime = |n: u64| {
        n >= 2
            && (2..)
                .take_while(|d| d * d <= n)
                .all(|d| !n.is_multiple_of(d))
    };
    let mut n = 10_000_000 + (seed % 1_000_000) * 97 + k * 1_000;
    while !is_prime(n) {
        n += 1;
    }
    n
}

/// Writes the deck into `out` (and `out/post/` for its dumps).
pub fn write_deck(
    preset: &LoadedPreset,
    seed: u64,
    column: Option<&[ColumnBody]>,
    mesh: CylinderMesh,
    out: &Path,
) -> Result<Vec<PathBuf>, ExportError> {
    let files = deck(preset, seed, column, mesh)?;
    let mkdir = |d: &Path| {
        std::fs::create_dir_all(d).map_err(|source| ExportError::Write {
            file: d.display().to_string(),
            source,
        })
    };
    mkdir(&out.join("meshes"))?;
    if column.is_some() {
        mkdir(&out.join("column"))?;
    }
    mkdir(&out.join("post"))?;
    let mut written = Vec::new();
    for (name, text) in files {
        let path = out.join(&name);
        atomic_write(&path, text.as_bytes()).map_err(|source| ExportError::Write {
            file: path.display().to_string(),
            source,
        })?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_primes_and_differ() {
        let a = prime(1, 0);
        assert!(
            (2..)
                .take_while(|d| d * d <= a)
                .all(|d| !a.is_multiple_of(d))
        );
        assert_ne!(prime(1, 0), prime(2, 0));
        assert_ne!(prime(1, 0), prime(1, 1));
    }
}

//! The preset's fields in one table: every number a preset holds, with its dotted key, the paper's
//! symbol, its unit, a line of help and its allowed range. The table drives the range checks and their
//! error messages ([`crate::experiment::preset::Preset::validate`]) and the app's parameter rows, so a
//! field's rule is written once. The preset's word choices are enums ([`ContactVariant`],
//! [`RollingChoice`], [`LeverArmChoice`]), checked by the TOML reader itself.

use serde::{Deserialize, Serialize};

use crate::experiment::heap::ImagingLimit;
use crate::experiment::preset::Preset;

/// The heading a field is shown under.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Section {
    /// `[materials]` (the paper's Table 1).
    Materials,
    /// `[interactions]`.
    Interactions,
    /// `[particles]`.
    Particles,
    /// `[cylinder]` and `[plate]`.
    CylinderAndPlate,
    /// `[factory]`.
    Factory,
    /// `[numerics]`.
    Numerics,
    /// The numbers of `[contact]`.
    Contact,
    /// `[stop]`.
    Stop,
    /// `[imaging]`.
    Imaging,
}

impl Section {
    /// Every section, in the order the app shows them.
    pub const ALL: [Section; 9] = [
        Section::Materials,
        Section::Interactions,
        Section::Particles,
        Section::CylinderAndPlate,
        Section::Factory,
        Section::Numerics,
        Section::Contact,
        Section::Stop,
        Section::Imaging,
    ];

    /// The heading.
    pub fn title(self) -> &'static str {
        match self {
            Section::Materials => "Materials (Table 1)",
            Section::Interactions => "Interactions",
            Section::Particles => "Particles",
            Section::CylinderAndPlate => "Cylinder and plate",
            Section::Factory => "Particle factory",
            Section::Numerics => "Numerics",
            Section::Contact => "Contact model",
            Section::Stop => "When phases end",
            Section::Imaging => "Imaging",
        }
    }
}

/// Whether a field holds any real number or a whole number.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A real number.
    Real,
    /// A whole number (stored as an unsigned integer).
    Whole,
}

/// One number of a preset.
#[derive(Clone, Copy)]
pub struct Field {
    /// Where the app shows it.
    pub section: Section,
    /// Dotted key, as in the TOML file and `--set`.
    pub key: &'static str,
    /// The paper's symbol where it has one, else a short name.
    pub symbol: &'static str,
    /// SI unit ("–" for none).
    pub unit: &'static str,
    /// What it is, in a line.
    pub help: &'static str,
    /// The allowed values, in words (the error message's "allowed").
    pub allowed: &'static str,
    /// Real or whole.
    pub kind: Kind,
    get: fn(&Preset) -> f64,
    set: fn(&mut Preset, f64),
    ok: fn(&Preset, f64) -> bool,
}

impl Field {
    /// The field's value in `preset`.
    pub fn value(&self, preset: &Preset) -> f64 {
        (self.get)(preset)
    }

    /// Sets the field (a whole number is rounded down and kept at 0 or more).
    pub fn set(&self, preset: &mut Preset, value: f64) {
        (self.set)(preset, value)
    }

    /// Whether the field's value in `preset` is allowed (finite and within its range, which may name
    /// other fields).
    pub fn is_allowed(&self, preset: &Preset) -> bool {
        let v = self.value(preset);
        v.is_finite() && (self.ok)(preset, v)
    }

    /// The field of a dotted key.
    pub fn named(key: &str) -> Option<&'static Field> {
        FIELDS.iter().find(|f| f.key == key)
    }
}

/// A field of `$section` at the place `$place` of preset `$p`, allowed when `$ok` holds of value `$v`.
macro_rules! field {
    ($kind:ident, $section:ident, $key:literal, $symbol:literal, $unit:literal, $help:literal,
     $allowed:literal, |$p:ident| $place:expr, |$q:ident, $v:ident| $ok:expr) => {
        Field {
            section: Section::$section,
            key: $key,
            symbol: $symbol,
            unit: $unit,
            help: $help,
            allowed: $allowed,
            kind: Kind::$kind,
            get: |$p: &Preset| $place as f64,
            set: |$p: &mut Preset, v: f64| $place = v as _,
            ok: |$q: &Preset, $v: f64| $ok,
        }
    };
}

/// Every number of a preset, in the order they are checked and shown.
#[rustfmt::skip]
pub static FIELDS: &[Field] = &[
    field!(Real, Materials, "materials.coal.poisson", "ν_coal", "–",
        "Poisson's ratio of coal", "0 <= poisson < 0.5",
        |p| p.materials.coal.poisson, |_p, v| (0.0..0.5).contains(&v)),
    field!(Real, Materials, "materials.coal.shear_modulus_pa", "G_coal", "Pa",
        "shear modulus of coal (E = 2G(1+ν))", "> 0",
        |p| p.materials.coal.shear_modulus_pa, |_p, v| v > 0.0),
    field!(Real, Materials, "materials.coal.density_kg_m3", "ρ_coal", "kg/m³",
        "solid density of coal", "> 0",
        |p| p.materials.coal.density_kg_m3, |_p, v| v > 0.0),
    field!(Real, Materials, "materials.steel.poisson", "ν_steel", "–",
        "Poisson's ratio of the stainless steel", "0 <= poisson < 0.5",
        |p| p.materials.steel.poisson, |_p, v| (0.0..0.5).contains(&v)),
    field!(Real, Materials, "materials.steel.shear_modulus_pa", "G_steel", "Pa",
        "shear modulus of the steel (the paper prints 8e8 Pa)", "> 0",
        |p| p.materials.steel.shear_modulus_pa, |_p, v| v > 0.0),
    field!(Real, Materials, "materials.steel.density_kg_m3", "ρ_steel", "kg/m³",
        "density of the steel", "> 0",
        |p| p.materials.steel.density_kg_m3, |_p, v| v > 0.0),
    field!(Real, Interactions, "interactions.coal_coal.restitution", "e_cc", "–",
        "coal–coal coefficient of restitution", "0 < restitution <= 1",
        |p| p.interactions.coal_coal.restitution, |_p, v| v > 0.0 && v <= 1.0),
    field!(Real, Interactions, "interactions.coal_coal.static_friction", "μs_cc", "–",
        "coal–coal static friction, Eq. 1: μ = tan α", ">= 0",
        |p| p.interactions.coal_coal.static_friction, |_p, v| v >= 0.0),
    field!(Real, Interactions, "interactions.coal_coal.rolling_friction", "μr_cc (A)", "–",
        "coal–coal rolling friction, factor A of Table 2", ">= 0",
        |p| p.interactions.coal_coal.rolling_friction, |_p, v| v >= 0.0),
    field!(Real, Interactions, "interactions.coal_steel.restitution", "e_cs", "–",
        "coal–steel coefficient of restitution", "0 < restitution <= 1",
        |p| p.interactions.coal_steel.restitution, |_p, v| v > 0.0 && v <= 1.0),
    field!(Real, Interactions, "interactions.coal_steel.static_friction", "μs_cs", "–",
        "coal–steel static friction", ">= 0",
        |p| p.interactions.coal_steel.static_friction, |_p, v| v >= 0.0),
    field!(Real, Interactions, "interactions.coal_steel.rolling_friction", "μr_cs (B)", "–",
        "coal–steel rolling friction, factor B of Table 2", ">= 0",
        |p| p.interactions.coal_steel.rolling_friction, |_p, v| v >= 0.0),
    field!(Real, Particles, "particles.size_min_m", "d_min", "m",
        "smallest lump size (intermediate bounding-box dimension)", "> 0",
        |p| p.particles.size_min_m, |_p, v| v > 0.0),
    field!(Real, Particles, "particles.size_max_m", "d_max", "m",
        "largest lump size; sizes are uniform between the two",
        ">= particles.size_min_m and < cylinder.diameter_m / 2",
        |p| p.particles.size_max_m,
        |p, v| v >= p.particles.size_min_m && v < 0.5 * p.cylinder.diameter_m),
    field!(Whole, Particles, "particles.count", "N clumps", "–",
        "clumps the factory makes (when particles.fill_mass_kg is 0)",
        "1..=100000 (0 only with particles.fill_mass_kg > 0)",
        |p| p.particles.count,
        |p, v| v <= 100_000.0 && (v >= 1.0 || p.particles.fill_mass_kg > 0.0)),
    field!(Real, Particles, "particles.fill_mass_kg", "m_fill", "kg",
        "fill by mass instead of count (0: use the count)", ">= 0",
        |p| p.particles.fill_mass_kg, |_p, v| v >= 0.0),
    field!(Real, CylinderAndPlate, "cylinder.diameter_m", "D", "m",
        "inner diameter of the bottomless cylinder (paper: 0.130)", "> 0 and < plate.size_m",
        |p| p.cylinder.diameter_m, |p, v| v > 0.0 && v < p.plate.size_m),
    field!(Real, CylinderAndPlate, "cylinder.height_m", "H_cyl", "m",
        "height of the cylinder (paper: 0.390)", "> 0",
        |p| p.cylinder.height_m, |_p, v| v > 0.0),
    field!(Real, CylinderAndPlate, "cylinder.lift_speed_m_s", "v_lift", "m/s",
        "lift speed (paper: 0.01)", "> 0 and <= 10",
        |p| p.cylinder.lift_speed_m_s, |_p, v| v > 0.0 && v <= 10.0),
    field!(Real, CylinderAndPlate, "cylinder.lift_max_m", "h_lift", "m",
        "stop lifting after this distance at most", "> 0",
        |p| p.cylinder.lift_max_m, |_p, v| v > 0.0),
    field!(Real, CylinderAndPlate, "cylinder.clearance_m", "h_clear", "m",
        "stop lifting once the rim is this far above the heap", ">= 0",
        |p| p.cylinder.clearance_m, |_p, v| v >= 0.0),
    field!(Real, CylinderAndPlate, "plate.size_m", "L_plate", "m",
        "side of the square steel plate (paper: 0.6)", "> 0",
        |p| p.plate.size_m, |_p, v| v > 0.0),
    field!(Real, Factory, "factory.size_m", "L_factory", "m",
        "side of the square insertion plane (paper: 0.09)",
        "> particles.size_max_m and <= cylinder.diameter_m / sqrt(2)",
        |p| p.factory.size_m,
        |p, v| v > p.particles.size_max_m
            && v <= p.cylinder.diameter_m / std::f64::consts::SQRT_2 + 1e-12),
    field!(Real, Factory, "factory.above_rim_m", "h_factory", "m",
        "height of the insertion plane above the cylinder's rim", ">= 0",
        |p| p.factory.above_rim_m, |_p, v| v >= 0.0),
    field!(Real, Factory, "factory.extrude_m", "d_extrude", "m",
        "depth of the slab above the plane that each batch of new clumps fills", ">= particles.size_max_m",
        |p| p.factory.extrude_m, |p, v| v >= p.particles.size_max_m),
    field!(Real, Factory, "factory.rate_per_s", "rate", "1/s",
        "clumps made per second", "> 0",
        |p| p.factory.rate_per_s, |_p, v| v > 0.0),
    field!(Real, Factory, "factory.insert_speed_m_s", "v_insert", "m/s",
        "downward speed of new clumps (a batch every extrude / speed seconds)", "> 0",
        |p| p.factory.insert_speed_m_s, |_p, v| v > 0.0),
    field!(Real, Numerics, "numerics.dt_fraction_of_rayleigh", "Δt/Δt_R", "–",
        "time step as a fraction of the Rayleigh step (EDEM: 0.1–0.4)", "0 < f <= 0.5",
        |p| p.numerics.dt_fraction_of_rayleigh, |_p, v| v > 0.0 && v <= 0.5),
    field!(Whole, Numerics, "numerics.seed", "seed", "–",
        "seed of sizes, orientations and insertion places", "any whole number >= 0",
        |p| p.numerics.seed, |_p, v| v >= 0.0),
    field!(Real, Numerics, "numerics.skin_m", "skin", "m",
        "Verlet skin of the neighbour lists", "> 0 and <= particles.size_min_m",
        |p| p.numerics.skin_m, |p, v| v > 0.0 && v <= p.particles.size_min_m),
    field!(Real, Numerics, "numerics.max_overlap_fraction", "δ_max/R", "–",
        "stop a run whose spheres overlap by more than this fraction of the smaller radius",
        "0 < f <= 1",
        |p| p.numerics.max_overlap_fraction, |_p, v| v > 0.0 && v <= 1.0),
    field!(Real, Numerics, "numerics.record_interval_s", "Δt_rec", "s",
        "simulated time between recorded frames", "> 0 and <= 0.02",
        |p| p.numerics.record_interval_s, |_p, v| v > 0.0 && v <= 0.02),
    field!(Real, Contact, "contact.epsd_damping_ratio", "η_r", "–",
        "viscous damping ratio of the EPSD rolling model", ">= 0",
        |p| p.contact.epsd_damping_ratio, |_p, v| v >= 0.0),
    field!(Real, Contact, "contact.rolling_dead_band_rad_s", "ω_dead", "rad/s",
        "with the limiter, bodies spinning slower than this get no rolling torque", ">= 0",
        |p| p.contact.rolling_dead_band_rad_s, |_p, v| v >= 0.0),
    field!(Real, Stop, "stop.rest_ke_per_clump_j", "KE_rest", "J",
        "a phase is at rest when the mean kinetic energy per clump falls below this", "> 0",
        |p| p.stop.rest_ke_per_clump_j, |_p, v| v > 0.0),
    field!(Real, Stop, "stop.settle_min_s", "t_settle,min", "s",
        "settling after the fill lasts at least this long", ">= 0",
        |p| p.stop.settle_min_s, |_p, v| v >= 0.0),
    field!(Real, Stop, "stop.settle_max_s", "t_settle,max", "s",
        "… and at most this long", ">= stop.settle_min_s",
        |p| p.stop.settle_max_s, |p, v| v >= p.stop.settle_min_s),
    field!(Real, Stop, "stop.post_min_s", "t_post,min", "s",
        "settling after the lift lasts at least this long", ">= 0",
        |p| p.stop.post_min_s, |_p, v| v >= 0.0),
    field!(Real, Stop, "stop.post_max_s", "t_post,max", "s",
        "… and at most this long", ">= stop.post_min_s",
        |p| p.stop.post_max_s, |p, v| v >= p.stop.post_min_s),
    field!(Real, Imaging, "imaging.pixel_m", "pixel", "m",
        "pixel size of the silhouettes", "> 0, <= 0.01 and <= particles.size_min_m / 4",
        |p| p.imaging.pixel_m, |p, v| ImagingLimit::pixel_allowed(v) && v <= 0.25 * p.particles.size_min_m),
    field!(Real, Imaging, "imaging.band_low_fraction", "band_low", "–",
        "the fit band starts at this fraction of the heap height (or band_low_m, the higher)",
        "0 <= f < imaging.band_high_fraction",
        |p| p.imaging.band_low_fraction,
        |p, v| v >= 0.0 && v < p.imaging.band_high_fraction),
    field!(Real, Imaging, "imaging.band_low_m", "band_floor", "m",
        "the band's lowest start above the plate (0: 1.2 × particles.size_max_m)", ">= 0",
        |p| p.imaging.band_low_m, |_p, v| v >= 0.0),
    field!(Real, Imaging, "imaging.band_high_fraction", "band_high", "–",
        "the fit band ends at this fraction of the heap height", "<= 1",
        |p| p.imaging.band_high_fraction, |_p, v| v <= 1.0),
    field!(Whole, Imaging, "imaging.azimuths", "azimuths", "–",
        "views of the heap over 180°, two flanks each; the angle is the mean of all", "1..=90 views",
        |p| p.imaging.azimuths, |_p, v| ImagingLimit::azimuths_allowed(v as usize)),
];

/// A word choice of the preset: its TOML names and, for the app, a list of them.
pub trait Choice: Copy + PartialEq + 'static {
    /// Every value.
    const ALL: &'static [Self];
    /// The name in a preset file.
    fn name(self) -> &'static str;
}

/// `contact.variant`: whose documented behaviour the contact model follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactVariant {
    /// EDEM's documented Hertz–Mindlin with CDT rolling friction.
    Edem,
    /// LIGGGHTS' variant (relative ω, elastic normal force, R*).
    Liggghts,
}

impl Choice for ContactVariant {
    const ALL: &'static [Self] = &[ContactVariant::Edem, ContactVariant::Liggghts];
    fn name(self) -> &'static str {
        match self {
            ContactVariant::Edem => "edem",
            ContactVariant::Liggghts => "liggghts",
        }
    }
}

/// `contact.rolling`: the rolling resistance model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RollingChoice {
    /// Constant directional torque (the paper's).
    Cdt,
    /// Elastic–plastic spring–dashpot (type C), for comparison.
    Epsd,
    /// No rolling resistance.
    None,
}

impl Choice for RollingChoice {
    const ALL: &'static [Self] = &[RollingChoice::Cdt, RollingChoice::Epsd, RollingChoice::None];
    fn name(self) -> &'static str {
        match self {
            RollingChoice::Cdt => "cdt",
            RollingChoice::Epsd => "epsd",
            RollingChoice::None => "none",
        }
    }
}

/// `contact.lever_arm`: the CDT torque's lever arm R_i of Eq. 10.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LeverArmChoice {
    /// The variant's own: the element radius for "edem", R* for "liggghts".
    Auto,
    /// The sphere element's radius.
    ElementRadius,
    /// The distance from the contact point to the clump's centre of mass (the paper's wording).
    ContactToCom,
    /// The pair's effective radius R*.
    EffectiveRadius,
}

impl Choice for LeverArmChoice {
    const ALL: &'static [Self] = &[
        LeverArmChoice::Auto,
        LeverArmChoice::ElementRadius,
        LeverArmChoice::ContactToCom,
        LeverArmChoice::EffectiveRadius,
    ];
    fn name(self) -> &'static str {
        match self {
            LeverArmChoice::Auto => "auto",
            LeverArmChoice::ElementRadius => "element_radius",
            LeverArmChoice::ContactToCom => "contact_to_com",
            LeverArmChoice::EffectiveRadius => "effective_radius",
        }
    }
}

impl std::fmt::Display for LeverArmChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::{Interaction, Material};

    const PAPER: &str = include_str!("../../../presets/paper-anthracite.toml");

    fn paper() -> Preset {
        Preset::parse(PAPER, "paper-anthracite.toml", &[]).unwrap()
    }

    /// The value at a dotted key of the preset written as TOML (defaults included).
    fn toml_value(p: &Preset, key: &str) -> f64 {
        let table = toml::Table::try_from(p).unwrap();
        let mut v = &toml::Value::Table(table);
        for part in key.split('.') {
            v = v
                .get(part)
                .unwrap_or_else(|| panic!("{key}: no such key in a preset"));
        }
        v.as_float()
            .or_else(|| v.as_integer().map(|i| i as f64))
            .unwrap_or_else(|| panic!("{key} is not a number"))
    }

    #[test]
    fn every_field_reads_and_writes_its_own_key() {
        let p = paper();
        let mut keys = std::collections::HashSet::new();
        for f in FIELDS {
            assert!(keys.insert(f.key), "{} listed twice", f.key);
            assert_eq!(f.value(&p), toml_value(&p, f.key), "{}", f.key);
            assert!(f.is_allowed(&p), "the paper preset's {} is refused", f.key);
            let mut q = p.clone();
            let new = f.value(&p) + 1.0;
            f.set(&mut q, new);
            assert_eq!(toml_value(&q, f.key), new, "{} writes another key", f.key);
            for other in FIELDS.iter().filter(|o| o.key != f.key) {
                assert_eq!(
                    other.value(&q),
                    other.value(&p),
                    "{} changed {}",
                    f.key,
                    other.key
                );
            }
        }
    }

    #[test]
    fn every_real_field_refuses_not_a_number() {
        for f in FIELDS.iter().filter(|f| f.kind == Kind::Real) {
            let mut p = paper();
            f.set(&mut p, f64::NAN);
            assert!(!f.is_allowed(&p), "{} takes NaN", f.key);
        }
    }

    /// The table's rules for materials and interactions are the engine's own (`Material::validate`,
    /// `Interaction::validate`), checked at and around each boundary.
    #[test]
    fn material_rules_agree_with_the_engine() {
        let probes = [
            -1.0, -1e-9, 0.0, 1e-9, 0.3, 0.4999, 0.5, 0.9, 1.0, 1.0001, 8e8,
        ];
        for f in FIELDS
            .iter()
            .filter(|f| matches!(f.section, Section::Materials | Section::Interactions))
        {
            for v in probes {
                let mut p = paper();
                f.set(&mut p, v);
                let engine = if f.section == Section::Materials {
                    let m: &Material = if f.key.contains("coal") {
                        &p.materials.coal
                    } else {
                        &p.materials.steel
                    };
                    m.validate("m").is_ok()
                } else {
                    let i: &Interaction = if f.key.contains("coal_coal") {
                        &p.interactions.coal_coal
                    } else {
                        &p.interactions.coal_steel
                    };
                    i.validate("i").is_ok()
                };
                assert_eq!(f.is_allowed(&p), engine, "{} = {v}", f.key);
            }
        }
    }

    #[test]
    fn a_word_choice_outside_its_list_is_refused_with_the_key_and_the_choices() {
        for (key, names) in [
            (
                "variant",
                ContactVariant::ALL
                    .iter()
                    .map(|c| c.name())
                    .collect::<Vec<_>>(),
            ),
            (
                "rolling",
                RollingChoice::ALL.iter().map(|c| c.name()).collect(),
            ),
            (
                "lever_arm",
                LeverArmChoice::ALL.iter().map(|c| c.name()).collect(),
            ),
        ] {
            let prefix = format!("{key} = ");
            let text: String = PAPER
                .lines()
                .map(|l| {
                    if l.starts_with(&prefix) {
                        format!("{key} = \"sideways\"")
                    } else {
                        l.to_string()
                    }
                })
                .collect::<Vec<_>>()
                .join("\n");
            assert!(
                text.contains("sideways"),
                "the paper preset sets no contact.{key}"
            );
            let e = Preset::parse(&text, "p.toml", &[]).unwrap_err().to_string();
            assert!(
                e.contains("p.toml") && e.contains(key) && e.contains("sideways"),
                "{e}"
            );
            for n in &names {
                assert!(e.contains(n), "{e} does not list {n}");
            }
            let set = format!("contact.{key}=\"sideways\"");
            let e = Preset::parse(PAPER, "p.toml", &[set])
                .unwrap_err()
                .to_string();
            assert!(e.contains(key) && e.contains("sideways"), "{e}");
        }
    }
}

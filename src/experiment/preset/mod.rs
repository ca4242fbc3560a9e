//! Presets: the TOML description of one bottomless-cylinder lift, with `--set` overrides and range checks.
//!
//! Keys the interface contract names (docs/interfaces.md) are required in every preset; the sections
//! `[factory]`, `[stop]`, `[imaging]` and `[contact]` and some keys have documented defaults. Unknown keys,
//! malformed TOML and out-of-range values are refused with the file, the key, the value and the allowed range.

pub mod fields;
pub mod text;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::dem::contact::{CdtOptions, ContactModel, EpsdOptions, LeverArm, RollingModel};
use crate::dem::world::RollingLimiter;
use crate::dem::{ClumpTemplate, Interaction, Material, TemplateSphere};
use crate::experiment::heap::{DEFAULT_AZIMUTHS, DEFAULT_PIXEL_M};
use crate::experiment::preset::fields::{ContactVariant, FIELDS, LeverArmChoice, RollingChoice};
use crate::imaging::FitBand;

/// A refusal of a preset, a template or an override.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PresetError {
    /// The file cannot be read.
    #[error("{file}: cannot read: {message}")]
    Unreadable {
        /// The file.
        file: String,
        /// Why.
        message: String,
    },
    /// Malformed TOML, an unknown key or a value of the wrong type.
    #[error("{file}: {message}")]
    Malformed {
        /// The file.
        file: String,
        /// What is wrong, with the key.
        message: String,
    },
    /// A value outside its allowed range.
    #[error("{file}: {key} = {value} is out of range (allowed: {allowed})")]
    OutOfRange {
        /// The file.
        file: String,
        /// Dotted key.
        key: String,
        /// The value given.
        value: String,
        /// The allowed range.
        allowed: String,
    },
    /// A `--set` override that names no key of the preset or is not `KEY=VALUE`.
    #[error("--set {set}: {message}")]
    BadOverride {
        /// The override as given.
        set: String,
        /// What is wrong.
        message: String,
    },
}

/// `[materials]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Materials {
    /// The bulk material.
    pub coal: Material,
    /// The cylinder and plate.
    pub steel: Material,
}

/// `[interactions]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Interactions {
    /// Particle–particle.
    pub coal_coal: Interaction,
    /// Particle–wall.
    pub coal_steel: Interaction,
}

/// `[particles]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Particles {
    /// Clump template name (a `.toml` in the preset's folder, its `templates/`, `assets/templates/`, or built in).
    pub template: String,
    /// Smallest particle size (intermediate bounding-box dimension), m.
    pub size_min_m: f64,
    /// Largest particle size, m; sizes are uniform in [min, max].
    pub size_max_m: f64,
    /// Number of clumps the factory makes (used when `fill_mass_kg` is 0).
    #[serde(default = "default_count")]
    pub count: usize,
    /// Mass to fill instead of a count, kg (0: use `count`).
    #[serde(default)]
    pub fill_mass_kg: f64,
}

fn default_count() -> usize {
    330
}

/// `[cylinder]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cylinder {
    /// Inner diameter, m.
    pub diameter_m: f64,
    /// Height, m.
    pub height_m: f64,
    /// Lift speed, m/s.
    pub lift_speed_m_s: f64,
    /// Stop lifting after this distance at most, m.
    #[serde(default = "default_lift_max")]
    pub lift_max_m: f64,
    /// Stop lifting once the rim is this far above the top of the highest sphere, m.
    #[serde(default = "default_clearance")]
    pub clearance_m: f64,
}

fn default_lift_max() -> f64 {
    0.40
}
fn default_clearance() -> f64 {
    0.02
}

/// `[plate]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plate {
    /// Side of the square plate, m.
    pub size_m: f64,
}

/// `[factory]`: the virtual insertion plane above the cylinder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Factory {
    /// Side of the square factory plane, m (the paper: 90 mm).
    pub size_m: f64,
    /// Height of the plane above the cylinder's top rim, m.
    pub above_rim_m: f64,
    /// Depth of the insertion volume above the plane, m.
    pub extrude_m: f64,
    /// Clumps generated per second.
    pub rate_per_s: f64,
    /// Downward speed of new clumps, m/s.
    pub insert_speed_m_s: f64,
}

impl Default for Factory {
    fn default() -> Self {
        Self {
            size_m: 0.09,
            above_rim_m: 0.01,
            extrude_m: 0.06,
            rate_per_s: 150.0,
            insert_speed_m_s: 1.0,
        }
    }
}

/// `[numerics]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    /// Time step as a fraction of the Rayleigh step of the smallest sphere element.
    pub dt_fraction_of_rayleigh: f64,
    /// Seed of sizes, orientations and insertion places.
    pub seed: u64,
    /// Verlet skin, m.
    #[serde(default = "default_skin")]
    pub skin_m: f64,
    /// Simulated time between recorded frames, s.
    #[serde(default = "default_record_interval")]
    pub record_interval_s: f64,
    /// The health monitor stops a run when two spheres overlap by more than this fraction of the smaller
    /// radius (a diverging run, or a time step too long for the impacts).
    #[serde(default = "default_max_overlap")]
    pub max_overlap_fraction: f64,
}

fn default_max_overlap() -> f64 {
    0.2
}

fn default_skin() -> f64 {
    0.002
}
fn default_record_interval() -> f64 {
    0.02
}

/// `[contact]`: which model variant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Contact {
    /// Whose documented behaviour the model follows.
    pub variant: ContactVariant,
    /// The rolling resistance model.
    pub rolling: RollingChoice,
    /// EPSD viscous damping ratio.
    pub epsd_damping_ratio: f64,
    /// The CDT lever arm.
    pub lever_arm: LeverArmChoice,
    /// The no-overshoot limiter of the rolling torque: it never reverses a body's spin within one step.
    pub rolling_limiter: bool,
    /// With the limiter, bodies spinning slower than this get no rolling torque, rad/s.
    pub rolling_dead_band_rad_s: f64,
}

impl Default for Contact {
    fn default() -> Self {
        Self {
            variant: ContactVariant::Edem,
            rolling: RollingChoice::Cdt,
            epsd_damping_ratio: 0.3,
            lever_arm: LeverArmChoice::Auto,
            rolling_limiter: false,
            rolling_dead_band_rad_s: 0.0,
        }
    }
}

/// `[stop]`: when each phase ends.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Stop {
    /// A phase at rest: mean kinetic energy (translation + rotation) per clump below this, J.
    pub rest_ke_per_clump_j: f64,
    /// Settling after the fill lasts at least this long, s.
    pub settle_min_s: f64,
    /// … and at most this long, s.
    pub settle_max_s: f64,
    /// Settling after the lift lasts at least this long, s.
    pub post_min_s: f64,
    /// … and at most this long, s.
    pub post_max_s: f64,
}

impl Default for Stop {
    fn default() -> Self {
        Self {
            rest_ke_per_clump_j: 1e-6,
            settle_min_s: 0.3,
            settle_max_s: 2.0,
            post_min_s: 0.5,
            post_max_s: 3.0,
        }
    }
}

/// `[imaging]`: silhouettes and the fit band.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Imaging {
    /// Pixel size of the silhouettes, m.
    pub pixel_m: f64,
    /// The fit band starts at max(band_low_fraction · H, band_low_m) above the plate …
    pub band_low_fraction: f64,
    /// … (m; 0 means 1.2 × size_max_m, which excludes single lumps lying on the plate).
    pub band_low_m: f64,
    /// … and ends at band_high_fraction · H (H: heap height).
    pub band_high_fraction: f64,
    /// Views of the simulated heap, evenly spaced in azimuth over 180° (two flanks each); the headline
    /// angle is the mean of all their flanks. The paper's two views (+X, +Z) are measured as well.
    pub azimuths: usize,
}

impl Default for Imaging {
    fn default() -> Self {
        Self {
            pixel_m: DEFAULT_PIXEL_M,
            band_low_fraction: FitBand::DEFAULT.low_fraction,
            band_low_m: 0.0,
            band_high_fraction: FitBand::DEFAULT.high_fraction,
            azimuths: DEFAULT_AZIMUTHS,
        }
    }
}

/// A whole preset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Preset {
    /// Materials.
    pub materials: Materials,
    /// Pair interactions.
    pub interactions: Interactions,
    /// Particles.
    pub particles: Particles,
    /// The bottomless cylinder.
    pub cylinder: Cylinder,
    /// The base plate.
    pub plate: Plate,
    /// Particle factory.
    #[serde(default)]
    pub factory: Factory,
    /// Numerics.
    pub numerics: Numerics,
    /// Contact-model variant.
    #[serde(default)]
    pub contact: Contact,
    /// Stop rules.
    #[serde(default)]
    pub stop: Stop,
    /// Imaging.
    #[serde(default)]
    pub imaging: Imaging,
}

/// A preset with the folder it came from (templates are looked up there first).
#[derive(Clone, Debug)]
pub struct LoadedPreset {
    /// The values.
    pub preset: Preset,
    /// The file, for messages.
    pub file: String,
    /// Its folder; `None` for a preset with no file (built in, or typed into the app), whose templates
    /// come from the built-ins only, never from the working directory.
    pub dir: Option<PathBuf>,
}

impl LoadedPreset {
    /// A preset held in memory (the app's), with the file it was read from if any.
    pub fn in_memory(preset: Preset, path: Option<&Path>) -> Self {
        Self {
            preset,
            file: path.map_or_else(
                || "preset (not saved)".to_string(),
                |p| p.display().to_string(),
            ),
            dir: path.map(|p| p.parent().map(Path::to_path_buf).unwrap_or_default()),
        }
    }
}

impl Preset {
    /// Parses TOML text with overrides `KEY=VALUE`, then validates; `file` names the source in errors.
    pub fn parse(text: &str, file: &str, overrides: &[String]) -> Result<Self, PresetError> {
        let preset = Self::read_unchecked(text, file, overrides)?;
        preset.validate(file)?;
        Ok(preset)
    }

    /// As [`Preset::parse`] without the range checks: the values a readable text holds, in range or not
    /// (the app shows them, flagging the refused one; nothing runs what `validate` refuses).
    pub fn read_unchecked(
        text: &str,
        file: &str,
        overrides: &[String],
    ) -> Result<Self, PresetError> {
        let malformed = |message: String| PresetError::Malformed {
            file: file.to_string(),
            message,
        };
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| malformed(e.to_string()))?;
        let preset: Preset = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| malformed(e.to_string()))?;
        let preset = if overrides.is_empty() {
            preset
        } else {
            // Overrides apply to the complete table, defaults included, so every documented key can be set.
            let mut full = toml::Table::try_from(&preset).map_err(|e| malformed(e.to_string()))?;
            for set in overrides {
                apply_override(&mut full, set)?;
            }
            toml::Value::Table(full)
                .try_into()
                .map_err(|e: toml::de::Error| malformed(e.to_string()))?
        };
        Ok(preset)
    }

    /// Reads and parses a preset file.
    pub fn load(path: &Path, overrides: &[String]) -> Result<LoadedPreset, PresetError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| PresetError::Unreadable {
            file: file.clone(),
            message: e.to_string(),
        })?;
        let preset = Self::parse(&text, &file, overrides)?;
        let dir = Some(path.parent().map(Path::to_path_buf).unwrap_or_default());
        Ok(LoadedPreset { preset, file, dir })
    }

    /// Checks every value against its physical range: the first value out of range, if any.
    pub fn validate(&self, file: &str) -> Result<(), PresetError> {
        match self.problems(file).into_iter().next() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Every value out of its physical range, in the table's order (the app flags them all at once).
    pub fn problems(&self, file: &str) -> Vec<PresetError> {
        FIELDS
            .iter()
            .filter(|field| !field.is_allowed(self))
            .map(|field| PresetError::OutOfRange {
                file: file.to_string(),
                key: field.key.to_string(),
                value: field.value(self).to_string(),
                allowed: field.allowed.to_string(),
            })
            .collect()
    }

    /// The contact model this preset asks for.
    pub fn contact_model(&self) -> ContactModel {
        let mut model = match self.contact.variant {
            ContactVariant::Liggghts => ContactModel::liggghts(),
            ContactVariant::Edem => ContactModel::default(),
        };
        model.rolling = match self.contact.rolling {
            RollingChoice::None => RollingModel::None,
            RollingChoice::Epsd => RollingModel::Epsd(EpsdOptions {
                viscous_damping_ratio: self.contact.epsd_damping_ratio,
            }),
            RollingChoice::Cdt => {
                let mut options = match model.rolling {
                    RollingModel::Cdt(o) => o,
                    _ => CdtOptions::default(),
                };
                options.lever_arm = match self.contact.lever_arm {
                    LeverArmChoice::Auto => options.lever_arm,
                    LeverArmChoice::ElementRadius => LeverArm::ElementRadius,
                    LeverArmChoice::ContactToCom => LeverArm::ContactToCom,
                    LeverArmChoice::EffectiveRadius => LeverArm::EffectiveRadius,
                };
                RollingModel::Cdt(options)
            }
        };
        model
    }

    /// The rolling limiter this preset asks for, if any.
    pub fn rolling_limiter(&self) -> Option<RollingLimiter> {
        self.contact.rolling_limiter.then_some(RollingLimiter {
            omega_dead_band_rad_s: self.contact.rolling_dead_band_rad_s,
        })
    }

    /// The fit-band rule of `[imaging]`, m: a `band_low_m` of 0 means a floor of 1.2 × size_max_m, which
    /// leaves out single lumps lying on the plate.
    pub fn fit_band(&self) -> FitBand {
        let lumps = FitBand::above_lumps(self.particles.size_max_m);
        FitBand {
            low_fraction: self.imaging.band_low_fraction,
            floor: if self.imaging.band_low_m > 0.0 {
                self.imaging.band_low_m
            } else {
                lumps.floor
            },
            high_fraction: self.imaging.band_high_fraction,
        }
    }
}

/// Sets `KEY=VALUE` in `table`; the key must already exist (defaults included) and keep its type.
fn apply_override(table: &mut toml::Table, set: &str) -> Result<(), PresetError> {
    let bad = |message: &str| PresetError::BadOverride {
        set: set.to_string(),
        message: message.to_string(),
    };
    let (key, raw) = set
        .split_once('=')
        .ok_or_else(|| bad("expected KEY=VALUE"))?;
    let key = key.trim().trim_matches('"');
    let raw = raw.trim();
    let path: Vec<&str> = key.split('.').collect();
    let (last, parents) = path.split_last().ok_or_else(|| bad("empty key"))?;
    let mut here = table;
    for part in parents {
        here = here
            .get_mut(*part)
            .and_then(toml::Value::as_table_mut)
            .ok_or_else(|| bad(&format!("no section '{part}' in the preset")))?;
    }
    let old = here
        .get(*last)
        .ok_or_else(|| bad(&format!("unknown key '{key}'")))?;
    let parsed: toml::Value = format!("v = {raw}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    let value = match (old, parsed) {
        (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
        (toml::Value::Integer(_), toml::Value::Float(f)) if f.fract() == 0.0 => {
            toml::Value::Integer(f as i64)
        }
        (o, p) if o.type_str() == p.type_str() => p,
        (o, p) => {
            return Err(bad(&format!(
                "'{key}' takes a value of type {}, got {}",
                o.type_str(),
                p.type_str()
            )));
        }
    };
    here.insert((*last).to_string(), value);
    Ok(())
}

/// A clump template file: `name`, `reference_size_m` and `[[spheres]]` with `center_m` and `radius_m`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TemplateFile {
    /// Template name.
    pub name: String,
    /// The size (intermediate bounding-box dimension) at scale 1, m.
    pub reference_size_m: f64,
    /// Member spheres, m.
    pub spheres: Vec<TemplateSphere>,
}

/// The templates compiled into the binary, usable from any folder.
const BUILT_IN_TEMPLATES: &[(&str, &str)] = &[(
    "coal-10-ball",
    include_str!("../../../assets/templates/coal-10-ball.toml"),
)];

impl TemplateFile {
    /// Parses a template file's text.
    pub fn parse(text: &str, file: &str) -> Result<Self, PresetError> {
        let t: TemplateFile = toml::from_str(text).map_err(|e| PresetError::Malformed {
            file: file.to_string(),
            message: e.to_string(),
        })?;
        if !(t.reference_size_m.is_finite() && t.reference_size_m > 0.0) {
            return Err(PresetError::OutOfRange {
                file: file.into(),
                key: "reference_size_m".into(),
                value: t.reference_size_m.to_string(),
                allowed: "> 0".into(),
            });
        }
        t.clump().validate().map_err(|e| PresetError::Malformed {
            file: file.to_string(),
            message: e.to_string(),
        })?;
        Ok(t)
    }

    /// The file that holds template `name` for a preset in `preset_dir`: beside the preset, in its
    /// `templates/`, or in `../assets/templates/` (the repository's layout). `None` when no file does
    /// (a built-in may still).
    pub fn locate(name: &str, preset_dir: Option<&Path>) -> Option<PathBuf> {
        let dir = preset_dir?;
        let file_name = format!("{name}.toml");
        [
            dir.join(&file_name),
            dir.join("templates").join(&file_name),
            dir.join("..")
                .join("assets")
                .join("templates")
                .join(&file_name),
        ]
        .into_iter()
        .find(|p| p.is_file())
    }

    /// Finds `name` as [`TemplateFile::locate`] does, else among the built-ins.
    pub fn find(name: &str, preset_dir: Option<&Path>) -> Result<Self, PresetError> {
        if let Some(path) = Self::locate(name, preset_dir) {
            let text = std::fs::read_to_string(&path).map_err(|e| PresetError::Unreadable {
                file: path.display().to_string(),
                message: e.to_string(),
            })?;
            return Self::parse(&text, &path.display().to_string());
        }
        match BUILT_IN_TEMPLATES.iter().find(|(n, _)| *n == name) {
            Some((n, text)) => Self::parse(text, &format!("built-in template {n}")),
            None => Err(PresetError::OutOfRange {
                file: preset_dir.map_or_else(|| "preset".to_string(), |d| d.display().to_string()),
                key: "particles.template".into(),
                value: name.into(),
                allowed: "a template file <name>.toml beside the preset, in templates/ or assets/templates/, or coal-10-ball".into(),
            }),
        }
    }

    /// The template at its reference size.
    pub fn clump(&self) -> ClumpTemplate {
        ClumpTemplate {
            name: self.name.clone(),
            spheres: self.spheres.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
[materials.coal]
poisson = 0.3
shear_modulus_pa = 2e8
density_kg_m3 = 1500
[materials.steel]
poisson = 0.29
shear_modulus_pa = 8e8
density_kg_m3 = 7800
[interactions.coal_coal]
restitution = 0.64
static_friction = 0.53
rolling_friction = 0.048
[interactions.coal_steel]
restitution = 0.65
static_friction = 0.38
rolling_friction = 0.03
[particles]
template = "coal-10-ball"
size_min_m = 0.024
size_max_m = 0.026
[cylinder]
diameter_m = 0.130
height_m = 0.390
lift_speed_m_s = 0.01
[plate]
size_m = 0.6
[numerics]
dt_fraction_of_rayleigh = 0.2
seed = 1
"#;

    #[test]
    fn minimal_preset_parses_with_defaults() {
        let p = Preset::parse(MINIMAL, "t.toml", &[]).unwrap();
        assert_eq!(p.particles.count, 330);
        assert_eq!(p.factory.size_m, 0.09);
    }

    #[test]
    fn overrides_reach_defaults_and_keep_types() {
        let p = Preset::parse(
            MINIMAL,
            "t.toml",
            &[
                "interactions.coal_coal.rolling_friction=0.03".into(),
                "factory.rate_per_s=300".into(),
                "contact.rolling=epsd".into(),
            ],
        )
        .unwrap();
        assert_eq!(p.interactions.coal_coal.rolling_friction, 0.03);
        assert_eq!(p.factory.rate_per_s, 300.0);
        assert!(matches!(p.contact_model().rolling, RollingModel::Epsd(_)));
        let e = Preset::parse(MINIMAL, "t.toml", &["cylinder.colour=3".into()]).unwrap_err();
        assert!(
            e.to_string().contains("unknown key 'cylinder.colour'"),
            "{e}"
        );
        let e = Preset::parse(MINIMAL, "t.toml", &["particles.template=3".into()]).unwrap_err();
        assert!(
            e.to_string().contains("takes a value of type string"),
            "{e}"
        );
    }

    #[test]
    fn refusals_name_file_key_value_and_range() {
        let e = Preset::parse(
            &MINIMAL.replace("poisson = 0.3", "poisson = 0.5"),
            "p.toml",
            &[],
        )
        .unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("p.toml")
                && msg.contains("materials.coal.poisson")
                && msg.contains("0.5")
                && msg.contains("< 0.5"),
            "{msg}"
        );
        let e = Preset::parse(
            &MINIMAL.replace("shear_modulus_pa = 8e8", "shear_modulus_pa = -8e8"),
            "p.toml",
            &[],
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("materials.steel.shear_modulus_pa"),
            "{e}"
        );
        let e = Preset::parse(
            &MINIMAL.replace("[plate]", "[plate]\ncolour = 1"),
            "p.toml",
            &[],
        )
        .unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
        let e = Preset::parse("[materials", "p.toml", &[]).unwrap_err();
        assert!(matches!(e, PresetError::Malformed { .. }));
        let e = Preset::parse(
            &MINIMAL.replace("size_max_m = 0.026", "size_max_m = 0.07"),
            "p.toml",
            &[],
        )
        .unwrap_err();
        assert!(e.to_string().contains("particles.size_max_m"), "{e}");
    }

    #[test]
    fn built_in_template_has_the_documented_size() {
        let t = TemplateFile::find("coal-10-ball", Some(Path::new("/nonexistent"))).unwrap();
        let (lo, hi) = t.clump().bounds();
        let mut dims = (hi - lo).to_array();
        dims.sort_by(f64::total_cmp);
        assert!(
            (dims[1] - t.reference_size_m).abs() < 1e-6,
            "intermediate dimension {dims:?}"
        );
        assert_eq!(t.spheres.len(), 10);
    }
}

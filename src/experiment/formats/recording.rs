//! The recording of a run: clump poses at fixed intervals, enough to redraw any frame exactly.
//!
//! Binary, little-endian, version 2:
//!
//! ```text
//! header  b"REPOSREC" · u32 version · u32 n_templates
//!         per template: u32 n_spheres · per sphere: f32 x, y, z (principal frame, reference size, m) · f32 r (m)
//!         f64 dt_s · f64 cylinder_radius_m · f64 cylinder_height_m · f64 plate_size_m
//!         f64 pixel_m · f64 band low_fraction · f64 band floor (m) · f64 band high_fraction · u32 azimuths
//! frame   u8 1 · f64 time_s · u8 phase · f64 cylinder_base_z_m · u8 cylinder_present · u32 n_bodies
//!         per body: u16 template · u8 active · f32 scale · f32 x, y, z (m) · f32 qx, qy, qz, qw
//! end     u8 0xFF · u64 n_frames
//! ```
//! A body's sphere s is at pos + q · (scale · offset_s) with radius scale · r_s. Phases: 0 fill, 1 settle,
//! 2 lift, 3 post-lift settle. The file is written under a temporary name and renamed when complete.
//! The imaging block holds the run's own imaging settings, so that measuring a recording with no flags
//! gives exactly the angle the run reported. Version 1 files (without it) are read with
//! [`Header::V1_IMAGING`].

use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use glam::{DVec3, Quat, Vec3};

use crate::dem::World;
use crate::experiment::heap::{DEFAULT_AZIMUTHS, DEFAULT_PIXEL_M, check_limits};
use crate::fsutil::temp_path;
use crate::imaging::FitBand;

const MAGIC: &[u8; 8] = b"REPOSREC";
const VERSION: u32 = 2;
/// Bytes per body in a frame.
const BODY_BYTES: usize = 2 + 1 + 4 + 12 + 16;
/// Refuse recordings with more than this many frames or bodies (bounded memory for hostile files).
const MAX_FRAMES: usize = 1_000_000;
const MAX_BODIES: usize = 10_000_000;

/// Errors reading or writing a recording.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// I/O failure.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Not a recording, a newer version, truncated or inconsistent.
    #[error("{file}: not a valid recording: {message}")]
    Invalid {
        /// The file.
        file: String,
        /// What is wrong.
        message: String,
    },
}

/// A template as recorded.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedTemplate {
    /// (offset in the principal frame, radius) at reference size.
    pub spheres: Vec<(Vec3, f32)>,
}

/// One body in one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordedBody {
    /// Template index.
    pub template: u16,
    /// Still in the simulation.
    pub active: bool,
    /// Uniform scale of the template.
    pub scale: f32,
    /// Centre of mass, m.
    pub pos: Vec3,
    /// Orientation (world from principal frame).
    pub quat: Quat,
}

/// One frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Simulated time, s.
    pub time_s: f64,
    /// Phase code (0 fill, 1 settle, 2 lift, 3 post).
    pub phase: u8,
    /// Height of the cylinder's bottom rim, m.
    pub cylinder_base_z_m: f64,
    /// Whether the cylinder is still there.
    pub cylinder_present: bool,
    /// Bodies.
    pub bodies: Vec<RecordedBody>,
}

/// Geometry and templates shared by all frames.
#[derive(Clone, Debug, PartialEq)]
pub struct Header {
    /// Templates.
    pub templates: Vec<RecordedTemplate>,
    /// Time step, s.
    pub dt_s: f64,
    /// Cylinder radius, m.
    pub cylinder_radius_m: f64,
    /// Cylinder height, m.
    pub cylinder_height_m: f64,
    /// Plate side, m.
    pub plate_size_m: f64,
    /// How the run imaged its heap.
    pub imaging: RecordedImaging,
}

/// The imaging settings of the run that wrote a recording.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordedImaging {
    /// Silhouette pixel size, m.
    pub pixel_m: f64,
    /// The fit-band rule, m.
    pub band: FitBand,
    /// Evenly spaced azimuths.
    pub azimuths: u32,
}

impl Header {
    /// The imaging assumed for a version 1 recording, which did not store it: the default pixel, the plain
    /// 0.1 H – 0.85 H band (no floor) and 8 azimuths.
    pub const V1_IMAGING: RecordedImaging = RecordedImaging {
        pixel_m: DEFAULT_PIXEL_M,
        band: FitBand::DEFAULT,
        azimuths: DEFAULT_AZIMUTHS as u32,
    };
}

/// A whole recording in memory.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// Header.
    pub header: Header,
    /// Frames in time order.
    pub frames: Vec<Frame>,
}

impl Frame {
    /// The current state of `world`: body tags are template indices, `scales` the template scales by body id,
    /// `cylinder` the height of the cylinder's rim when it is still there.
    pub fn of_world(world: &World, scales: &[f32], phase: u8, cylinder: Option<f64>) -> Self {
        let b = world.bodies();
        // In id order, so body k of every frame is the same body when the world renumbers its bodies.
        let bodies = world
            .body_ids()
            .map(|id| {
                let i = world.body_index(id);
                RecordedBody {
                    template: b.tag[i] as u16,
                    active: b.active[i],
                    scale: scales.get(id.creation_index()).copied().unwrap_or(1.0),
                    pos: b.pos[i].as_vec3(),
                    quat: b.quat[i].as_quat(),
                }
            })
            .collect();
        Self {
            time_s: world.time_s,
            phase,
            cylinder_base_z_m: cylinder.unwrap_or(0.0),
            cylinder_present: cylinder.is_some(),
            bodies,
        }
    }

    /// World positions and radii of every sphere of the active bodies.
    pub fn spheres(&self, header: &Header) -> Vec<(Vec3, f32)> {
        let mut out = Vec::new();
        for b in self.bodies.iter().filter(|b| b.active) {
            if let Some(t) = header.templates.get(b.template as usize) {
                for (offset, r) in &t.spheres {
                    out.push((b.pos + b.quat * (*offset * b.scale), r * b.scale));
                }
            }
        }
        out
    }
}

/// Streams frames to a temporary file; `finish` renames it into place.
pub struct RecordingWriter {
    out: BufWriter<std::fs::File>,
    tmp: PathBuf,
    path: PathBuf,
    frames: u64,
}

fn io(file: &Path) -> impl Fn(std::io::Error) -> RecordingError + '_ {
    move |source| RecordingError::Io {
        file: file.display().to_string(),
        source,
    }
}

impl RecordingWriter {
    /// Starts a recording at `path` (written as a temporary file until `finish`).
    pub fn create(path: &Path, header: &Header) -> Result<Self, RecordingError> {
        let tmp = temp_path(path);
        let file = std::fs::File::create(&tmp).map_err(io(&tmp))?;
        let mut w = Self {
            out: BufWriter::new(file),
            tmp,
            path: path.to_path_buf(),
            frames: 0,
        };
        let mut buf = Vec::new();
        buf.extend_from_slice(MAGIC);
        buf.extend_from_slice(&VERSION.to_le_bytes());
        buf.extend_from_slice(&(header.templates.len() as u32).to_le_bytes());
        for t in &header.templates {
            buf.extend_from_slice(&(t.spheres.len() as u32).to_le_bytes());
            for (o, r) in &t.spheres {
                for v in [o.x, o.y, o.z, *r] {
                    buf.extend_from_slice(&v.to_le_bytes());
                }
            }
        }
        for v in [
            header.dt_s,
            header.cylinder_radius_m,
            header.cylinder_height_m,
            header.plate_size_m,
            header.imaging.pixel_m,
            header.imaging.band.low_fraction,
            header.imaging.band.floor,
            header.imaging.band.high_fraction,
        ] {
            buf.extend_from_slice(&v.to_le_bytes());
        }
        buf.extend_from_slice(&header.imaging.azimuths.to_le_bytes());
        w.out.write_all(&buf).map_err(io(&w.tmp))?;
        Ok(w)
    }

    /// Appends one frame.
    pub fn frame(&mut self, frame: &Frame) -> Result<(), RecordingError> {
        let mut buf = Vec::with_capacity(32 + frame.bodies.len() * BODY_BYTES);
        buf.push(1u8);
        buf.extend_from_slice(&frame.time_s.to_le_bytes());
        buf.push(frame.phase);
        buf.extend_from_slice(&frame.cylinder_base_z_m.to_le_bytes());
        buf.push(u8::from(frame.cylinder_present));
        buf.extend_from_slice(&(frame.bodies.len() as u32).to_le_bytes());
        for b in &frame.bodies {
            buf.extend_from_slice(&b.template.to_le_bytes());
            buf.push(u8::from(b.active));
            buf.extend_from_slice(&b.scale.to_le_bytes());
            for v in [
                b.pos.x, b.pos.y, b.pos.z, b.quat.x, b.quat.y, b.quat.z, b.quat.w,
            ] {
                buf.extend_from_slice(&v.to_le_bytes());
            }
        }
        self.out.write_all(&buf).map_err(io(&self.tmp))?;
        self.frames += 1;
        Ok(())
    }

    /// Number of frames written.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Writes the end marker, syncs, and renames the file into place.
    pub fn finish(mut self) -> Result<PathBuf, RecordingError> {
        let mut end = vec![0xFFu8];
        end.extend_from_slice(&self.frames.to_le_bytes());
        self.out.write_all(&end).map_err(io(&self.tmp))?;
        let file = self.out.into_inner().map_err(|e| RecordingError::Io {
            file: self.tmp.display().to_string(),
            source: e.into_error(),
        })?;
        file.sync_all().map_err(io(&self.tmp))?;
        std::fs::rename(&self.tmp, &self.path).map_err(io(&self.path))?;
        Ok(self.path)
    }

    /// Drops the unfinished file.
    pub fn abandon(self) {
        let tmp = self.tmp.clone();
        drop(self.out);
        let _ = std::fs::remove_file(tmp);
    }
}

/// A bounds-checked little-endian reader over the file's bytes.
struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
    file: &'a str,
}

impl Cursor<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], RecordingError> {
        if self.bytes.len() - self.at < n {
            return Err(RecordingError::Invalid {
                file: self.file.into(),
                message: format!("truncated at byte {}", self.at),
            });
        }
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8, RecordingError> {
        Ok(self.take(1)?[0])
    }
    fn u16(&mut self) -> Result<u16, RecordingError> {
        Ok(u16::from_le_bytes(
            self.take(2)?.try_into().unwrap_or_default(),
        ))
    }
    fn u32(&mut self) -> Result<u32, RecordingError> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().unwrap_or_default(),
        ))
    }
    fn u64(&mut self) -> Result<u64, RecordingError> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().unwrap_or_default(),
        ))
    }
    fn f32(&mut self) -> Result<f32, RecordingError> {
        Ok(f32::from_le_bytes(
            self.take(4)?.try_into().unwrap_or_default(),
        ))
    }
    fn f64(&mut self) -> Result<f64, RecordingError> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().unwrap_or_default(),
        ))
    }
    fn remaining(&self) -> usize {
        self.bytes.len() - self.at
    }
}

impl Recording {
    /// Reads a whole recording; truncated, oversized or inconsistent files are refused.
    pub fn read(path: &Path) -> Result<Self, RecordingError> {
        let name = path.display().to_string();
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|mut f| f.read_to_end(&mut bytes))
            .map_err(io(path))?;
        Self::parse(&bytes, &name)
    }

    /// Parses recording bytes.
    pub fn parse(bytes: &[u8], file: &str) -> Result<Self, RecordingError> {
        let invalid = |message: String| RecordingError::Invalid {
            file: file.into(),
            message,
        };
        let mut c = Cursor { bytes, at: 0, file };
        if c.take(8)? != MAGIC {
            return Err(invalid("wrong magic bytes".into()));
        }
        let version = c.u32()?;
        if version != VERSION && version != 1 {
            return Err(invalid(format!(
                "version {version} (this build reads 1 and {VERSION})"
            )));
        }
        let n_templates = c.u32()? as usize;
        if n_templates > c.remaining() / 4 {
            return Err(invalid(format!(
                "{n_templates} templates cannot fit in the file"
            )));
        }
        let mut templates = Vec::with_capacity(n_templates);
        for _ in 0..n_templates {
            let n = c.u32()? as usize;
            if n > c.remaining() / 16 {
                return Err(invalid(format!(
                    "template with {n} spheres cannot fit in the file"
                )));
            }
            let mut spheres = Vec::with_capacity(n);
            for _ in 0..n {
                let (x, y, z, r) = (c.f32()?, c.f32()?, c.f32()?, c.f32()?);
                spheres.push((Vec3::new(x, y, z), r));
            }
            templates.push(RecordedTemplate { spheres });
        }
        let (dt_s, cylinder_radius_m, cylinder_height_m, plate_size_m) =
            (c.f64()?, c.f64()?, c.f64()?, c.f64()?);
        let imaging = if version == 1 {
            Header::V1_IMAGING
        } else {
            let (pixel_m, low_fraction, floor, high_fraction) =
                (c.f64()?, c.f64()?, c.f64()?, c.f64()?);
            let imaging = RecordedImaging {
                pixel_m,
                band: FitBand {
                    low_fraction,
                    floor,
                    high_fraction,
                },
                azimuths: c.u32()?,
            };
            check_limits(pixel_m, imaging.azimuths as usize, &imaging.band)
                .map_err(|e| invalid(format!("imaging settings: {e}")))?;
            imaging
        };
        let header = Header {
            templates,
            dt_s,
            cylinder_radius_m,
            cylinder_height_m,
            plate_size_m,
            imaging,
        };
        let mut frames = Vec::new();
        loop {
            match c.u8()? {
                1 => {
                    let time_s = c.f64()?;
                    let phase = c.u8()?;
                    let cylinder_base_z_m = c.f64()?;
                    let cylinder_present = c.u8()? != 0;
                    let n = c.u32()? as usize;
                    if n > MAX_BODIES || n > c.remaining() / BODY_BYTES {
                        return Err(invalid(format!(
                            "frame {} claims {n} bodies, more than the file holds",
                            frames.len()
                        )));
                    }
                    let mut bodies = Vec::with_capacity(n);
                    for _ in 0..n {
                        let template = c.u16()?;
                        let active = c.u8()? != 0;
                        let scale = c.f32()?;
                        let pos = Vec3::new(c.f32()?, c.f32()?, c.f32()?);
                        let quat = Quat::from_xyzw(c.f32()?, c.f32()?, c.f32()?, c.f32()?);
                        bodies.push(RecordedBody {
                            template,
                            active,
                            scale,
                            pos,
                            quat,
                        });
                    }
                    frames.push(Frame {
                        time_s,
                        phase,
                        cylinder_base_z_m,
                        cylinder_present,
                        bodies,
                    });
                    if frames.len() > MAX_FRAMES {
                        return Err(invalid(format!("more than {MAX_FRAMES} frames")));
                    }
                }
                0xFF => {
                    let n = c.u64()?;
                    if n != frames.len() as u64 {
                        return Err(invalid(format!(
                            "end marker says {n} frames, found {}",
                            frames.len()
                        )));
                    }
                    break;
                }
                tag => {
                    return Err(invalid(format!(
                        "unknown record tag {tag} at byte {}",
                        c.at - 1
                    )));
                }
            }
        }
        Ok(Self { header, frames })
    }
}

/// A template's spheres in its principal frame, for the header.
pub fn recorded_template(offsets: &[DVec3], radii: &[f64]) -> RecordedTemplate {
    RecordedTemplate {
        spheres: offsets
            .iter()
            .zip(radii)
            .map(|(o, r)| (o.as_vec3(), *r as f32))
            .collect(),
    }
}

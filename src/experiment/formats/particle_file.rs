//! Heaps from other codes' particle files: a LIGGGHTS/LAMMPS text dump (`ITEM: ATOMS` with x, y, z and
//! radius in any column order) or a CSV of sphere centres and radii (EDEM's and Yade's exports are of
//! this kind). The spheres are turned into Repose's frame (vertical +z, the plate at z = 0, metres) and
//! then imaged and measured exactly as a simulated heap.
//!
//! Files are read line by line: only the spheres of the snapshot being read are held, a count claimed in
//! a header is never used to reserve memory, and every refusal names the line (1-based) and the column.

use std::io::BufRead;

use glam::DVec3;

/// Errors reading a particle file.
#[derive(Debug, thiserror::Error)]
pub enum ParticleFileError {
    /// The file cannot be opened or read.
    #[error("{file}: {message}")]
    Io {
        /// The file.
        file: String,
        /// Why.
        message: String,
    },
    /// The content is not what the format needs.
    #[error("{file}: line {line}: {message}")]
    Bad {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// What is wrong, with the column where one is at fault.
        message: String,
    },
}

/// The file's vertical axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Up {
    /// x up.
    X,
    /// y up (EDEM's convention).
    Y,
    /// z up (LIGGGHTS' and Repose's).
    Z,
}

impl Up {
    /// Parses "x", "y" or "z".
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "x" => Some(Self::X),
            "y" => Some(Self::Y),
            "z" => Some(Self::Z),
            _ => None,
        }
    }
}

/// How the file's numbers map to Repose's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FileFrame {
    /// The vertical axis.
    pub up: Up,
    /// Metres per file unit (1 for m, 0.001 for mm).
    pub metres_per_unit: f64,
    /// Height of the plate's top along `up`, in file units.
    pub plate_height: f64,
}

impl FileFrame {
    /// A sphere at file coordinates `p` with file radius `r`, in Repose's frame: a right-handed turn of
    /// the axes that puts `up` on +z (y up: (x, y, z) → (z, x, y)), shifted so the plate is at z = 0.
    pub fn sphere(&self, p: [f64; 3], r: f64) -> (DVec3, f64) {
        let [x, y, z] = p;
        let (a, b, up) = match self.up {
            Up::Z => (x, y, z),
            Up::Y => (z, x, y),
            Up::X => (y, z, x),
        };
        let s = self.metres_per_unit;
        (
            DVec3::new(a * s, b * s, (up - self.plate_height) * s),
            r * s,
        )
    }
}

/// Column names of a CSV particle file.
#[derive(Clone, Debug, PartialEq)]
pub struct CsvColumns {
    /// Centre coordinates.
    pub xyz: [String; 3],
    /// The radius column, or …
    pub radius: Option<String>,
    /// … the diameter column.
    pub diameter: Option<String>,
}

impl Default for CsvColumns {
    fn default() -> Self {
        Self {
            xyz: ["x".into(), "y".into(), "z".into()],
            radius: Some("radius".into()),
            diameter: None,
        }
    }
}

/// More spheres than this in one snapshot are refused (bounded memory for hostile files).
pub const MAX_SPHERES: usize = 20_000_000;

fn bad(file: &str, line: usize, message: String) -> ParticleFileError {
    ParticleFileError::Bad {
        file: file.into(),
        line,
        message,
    }
}

fn number(
    file: &str,
    line: usize,
    column: usize,
    name: &str,
    cell: &str,
) -> Result<f64, ParticleFileError> {
    cell.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| {
            bad(
                file,
                line,
                format!(
                    "column {column} ('{name}'): '{}' is not a finite number",
                    cell.trim()
                ),
            )
        })
}

/// Lines of a reader with their 1-based numbers; read errors name the line.
fn numbered_lines<'f, R: BufRead + 'f>(
    reader: R,
    file: &'f str,
) -> impl Iterator<Item = Result<(usize, String), ParticleFileError>> + 'f {
    reader.lines().enumerate().map(move |(k, l)| {
        l.map(|text| (k + 1, text))
            .map_err(|e| ParticleFileError::Io {
                file: file.into(),
                message: format!("line {}: {e}", k + 1),
            })
    })
}

/// Reads the last snapshot of a LAMMPS/LIGGGHTS text dump: (centre, radius) in file units.
pub fn read_dump<R: BufRead>(
    reader: R,
    file: &str,
) -> Result<Vec<([f64; 3], f64)>, ParticleFileError> {
    Ok(read_dump_atoms(reader, file)?
        .into_iter()
        .map(|a| (a.centre, a.radius))
        .collect())
}

/// One atom of a dump.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DumpAtom {
    /// The `id` column, when the dump has one.
    pub id: Option<u64>,
    /// Centre, file units.
    pub centre: [f64; 3],
    /// Radius, file units.
    pub radius: f64,
}

/// Reads the last snapshot of a LAMMPS/LIGGGHTS text dump, with the atoms' ids where the dump has them.
pub fn read_dump_atoms<R: BufRead>(
    reader: R,
    file: &str,
) -> Result<Vec<DumpAtom>, ParticleFileError> {
    let mut lines = numbered_lines(reader, file);
    let mut last: Option<Vec<DumpAtom>> = None;
    let mut line_no = 0;
    // Values follow an ITEM line (the timestep, the box bounds); right after an ATOMS block only
    // another ITEM line may follow.
    let mut values_allowed = false;
    while let Some(item) = lines.next() {
        let (n, text) = item?;
        line_no = n;
        let t = text.trim();
        if t.is_empty() {
            continue;
        }
        if !t.starts_with("ITEM:") {
            if values_allowed {
                continue;
            }
            return Err(bad(
                file,
                n,
                if last.is_some() {
                    format!(
                        "'{t}': more atoms than 'ITEM: NUMBER OF ATOMS' claims, or an 'ITEM:' line missing"
                    )
                } else {
                    format!("expected an 'ITEM:' line, found '{t}'")
                },
            ));
        }
        values_allowed = true;
        let what = t["ITEM:".len()..].trim();
        if what.starts_with("NUMBER OF ATOMS") {
            // Read and checked below against the ATOMS block; never used to reserve memory.
            let (m, count) = lines.next().ok_or_else(|| {
                bad(
                    file,
                    n + 1,
                    "the file ends after 'ITEM: NUMBER OF ATOMS'".into(),
                )
            })??;
            line_no = m;
            let claimed: usize = count.trim().parse().map_err(|_| {
                bad(
                    file,
                    m,
                    format!("column 1: '{}' is not a count of atoms", count.trim()),
                )
            })?;
            if claimed > MAX_SPHERES {
                return Err(bad(
                    file,
                    m,
                    format!("{claimed} atoms claimed (allowed: at most {MAX_SPHERES})"),
                ));
            }
            let (a, header) = lines
                .find_map(|r| match r {
                    Ok((k, h)) if h.trim().starts_with("ITEM: ATOMS") => Some(Ok((k, h))),
                    Ok(_) => None,
                    Err(e) => Some(Err(e)),
                })
                .ok_or_else(|| bad(file, m + 1, "no 'ITEM: ATOMS' line follows".into()))??;
            let names: Vec<&str> = header.trim()["ITEM: ATOMS".len()..]
                .split_whitespace()
                .collect();
            let col = |want: &str| names.iter().position(|c| *c == want);
            let (cx, cy, cz) = (col("x"), col("y"), col("z"));
            let cr = col("radius");
            let cid = col("id");
            let (Some(cx), Some(cy), Some(cz), Some(cr)) = (cx, cy, cz, cr) else {
                let missing: Vec<&str> = ["x", "y", "z", "radius"]
                    .into_iter()
                    .filter(|c| col(c).is_none())
                    .collect();
                return Err(bad(
                    file,
                    a,
                    format!(
                        "the ATOMS header lacks the column(s) {}",
                        missing.join(", ")
                    ),
                ));
            };
            let mut spheres = Vec::with_capacity(claimed.min(1 << 16));
            for k in 0..claimed {
                let (r, row) = lines.next().ok_or_else(|| {
                    bad(
                        file,
                        a + k + 1,
                        format!("the file ends after {k} of the {claimed} atoms its header claims"),
                    )
                })??;
                let cells: Vec<&str> = row.split_whitespace().collect();
                if cells.len() < names.len() {
                    return Err(bad(
                        file,
                        r,
                        format!(
                            "{} columns, the ATOMS header names {}",
                            cells.len(),
                            names.len()
                        ),
                    ));
                }
                let v = |c: usize| number(file, r, c + 1, names[c], cells[c]);
                let radius = v(cr)?;
                if radius <= 0.0 {
                    return Err(bad(
                        file,
                        r,
                        format!("column {} ('radius'): {radius} (allowed: > 0)", cr + 1),
                    ));
                }
                let id = match cid {
                    Some(c) => Some(cells[c].trim().parse::<u64>().map_err(|_| {
                        bad(
                            file,
                            r,
                            format!(
                                "column {} ('id'): '{}' is not an atom id",
                                c + 1,
                                cells[c].trim()
                            ),
                        )
                    })?),
                    None => None,
                };
                spheres.push(DumpAtom {
                    id,
                    centre: [v(cx)?, v(cy)?, v(cz)?],
                    radius,
                });
            }
            last = Some(spheres);
            values_allowed = false;
        } else if what.starts_with("ATOMS") {
            return Err(bad(
                file,
                n,
                "'ITEM: ATOMS' before 'ITEM: NUMBER OF ATOMS'".into(),
            ));
        }
    }
    last.ok_or_else(|| {
        bad(
            file,
            line_no.max(1),
            "no snapshot ('ITEM: NUMBER OF ATOMS') in the file".into(),
        )
    })
}

/// Reads a CSV of spheres with a header row: (centre, radius) in file units.
pub fn read_csv<R: std::io::Read>(
    reader: R,
    file: &str,
    columns: &CsvColumns,
) -> Result<Vec<([f64; 3], f64)>, ParticleFileError> {
    let mut csv = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(reader);
    let headers: Vec<String> = csv
        .headers()
        .map_err(|e| bad(file, 1, e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    let col = |name: &str| {
        headers.iter().position(|h| h == name).ok_or_else(|| {
            bad(
                file,
                1,
                format!("no column '{name}' (columns: {})", headers.join(", ")),
            )
        })
    };
    let xyz = [
        col(&columns.xyz[0])?,
        col(&columns.xyz[1])?,
        col(&columns.xyz[2])?,
    ];
    let (size, is_diameter) = match (&columns.radius, &columns.diameter) {
        (_, Some(d)) => (col(d)?, true),
        (Some(r), None) => (col(r)?, false),
        (None, None) => {
            return Err(bad(
                file,
                1,
                "a radius or a diameter column is needed".into(),
            ));
        }
    };
    let mut spheres = Vec::new();
    for (k, rec) in csv.records().enumerate() {
        let line = k + 2;
        let rec = rec.map_err(|e| bad(file, line, e.to_string()))?;
        if spheres.len() >= MAX_SPHERES {
            return Err(bad(file, line, format!("more than {MAX_SPHERES} spheres")));
        }
        let v = |c: usize| {
            let cell = rec.get(c).ok_or_else(|| {
                bad(
                    file,
                    line,
                    format!("column {} ('{}') is missing", c + 1, headers[c]),
                )
            })?;
            number(file, line, c + 1, &headers[c], cell)
        };
        let s = v(size)?;
        if s <= 0.0 {
            return Err(bad(
                file,
                line,
                format!(
                    "column {} ('{}'): {s} (allowed: > 0)",
                    size + 1,
                    headers[size]
                ),
            ));
        }
        spheres.push((
            [v(xyz[0])?, v(xyz[1])?, v(xyz[2])?],
            if is_diameter { 0.5 * s } else { s },
        ));
    }
    if spheres.is_empty() {
        return Err(bad(file, 2, "no spheres after the header".into()));
    }
    Ok(spheres)
}

/// Whether text that starts like `head` is a LAMMPS/LIGGGHTS dump.
pub fn looks_like_dump(head: &[u8]) -> bool {
    head.starts_with(b"ITEM:")
}

/// The spheres of a particle file in Repose's frame, keeping only those whose centre is above the plate.
pub fn spheres_in_frame(spheres: &[([f64; 3], f64)], frame: &FileFrame) -> Vec<(DVec3, f64)> {
    spheres
        .iter()
        .map(|(p, r)| frame.sphere(*p, *r))
        .filter(|(c, _)| c.z > 0.0)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn y_up_turns_onto_z_and_the_plate_moves_to_zero() {
        let frame = FileFrame {
            up: Up::Y,
            metres_per_unit: 0.001,
            plate_height: 10.0,
        };
        let (c, r) = frame.sphere([1.0, 30.0, 2.0], 5.0);
        assert_eq!(c, DVec3::new(0.002, 0.001, 0.02));
        assert_eq!(r, 0.005);
    }
}

//! The results tables: a campaign's `runs.csv` and a calibration's `runs.csv`/`validation.csv`. Each
//! row is a run's own columns (its labels and factor values) followed by the same block of lift
//! columns, [`LIFT_COLUMNS`]; this file reads and writes that block, and reads a table whole, with
//! errors that name the file, the row and the column.

use std::path::Path;

use crate::experiment::run::HeapSummary;
use crate::fsutil::atomic_write;

/// The lift's columns of every results table, in order: the heap ([`HeapSummary`]: its angle, flank
/// SD, paper-view angle, the four paper flanks) with the run's seed and final mean |ω|.
pub const LIFT_COLUMNS: [&str; 9] = [
    "angle_deg",
    "flank_sd_deg",
    "paper_views_angle_deg",
    "angle_x_left",
    "angle_x_right",
    "angle_z_left",
    "angle_z_right",
    "seed",
    "final_mean_omega_rad_s",
];

/// Why a results table cannot be read or written.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// The file cannot be read, written or parsed as CSV.
    #[error("{file}: {message}")]
    Io {
        /// The file.
        file: String,
        /// Why.
        message: String,
    },
    /// Its header is not the one expected.
    #[error("{file}: its columns {found:?} are not {what}'s {expected:?}")]
    Columns {
        /// The file.
        file: String,
        /// The header found.
        found: Vec<String>,
        /// The header expected.
        expected: Vec<String>,
        /// What the expected header belongs to ("this design", "a calibration of X").
        what: String,
    },
    /// A cell that is missing or not what its column holds.
    #[error("{file}: row {row}, column {column}: {what}")]
    Cell {
        /// The file.
        file: String,
        /// Row number as a spreadsheet shows it (the header is row 1).
        row: usize,
        /// The column's name.
        column: String,
        /// What is wrong.
        what: String,
    },
}

/// One row being read: its cells by column index, errors naming the row and the column.
pub struct Cells<'a> {
    file: &'a str,
    header: &'a [String],
    record: &'a csv::StringRecord,
    row: usize,
}

impl Cells<'_> {
    fn error(&self, i: usize, what: &str) -> TableError {
        TableError::Cell {
            file: self.file.to_string(),
            row: self.row,
            column: self.header.get(i).cloned().unwrap_or_else(|| i.to_string()),
            what: what.to_string(),
        }
    }

    fn text(&self, i: usize) -> Result<&str, TableError> {
        self.record.get(i).ok_or_else(|| self.error(i, "missing"))
    }

    /// A finite number.
    pub fn number(&self, i: usize) -> Result<f64, TableError> {
        self.text(i)?
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.error(i, "not a number"))
    }

    /// A number, or NaN where the table writes NaN for a value not measured.
    pub fn number_or_nan(&self, i: usize) -> Result<f64, TableError> {
        self.text(i)?
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| !v.is_infinite())
            .ok_or_else(|| self.error(i, "not a number (NaN for a value not measured)"))
    }

    /// A whole number.
    pub fn whole(&self, i: usize) -> Result<u64, TableError> {
        self.text(i)?
            .trim()
            .parse::<u64>()
            .map_err(|_| self.error(i, "not a whole number"))
    }

    /// The block of [`LIFT_COLUMNS`] from column `first`: the heap and the seed. The paper flanks may
    /// be NaN (a view whose flank was too short to fit); the other numbers must be finite.
    pub fn lift(&self, first: usize) -> Result<(HeapSummary, u64), TableError> {
        let heap = HeapSummary {
            angle_deg: self.number(first)?,
            flank_sd_deg: self.number(first + 1)?,
            paper_views_angle_deg: self.number_or_nan(first + 2)?,
            paper_flanks_deg: (first + 3..first + 7)
                .map(|i| self.number_or_nan(i))
                .collect::<Result<_, _>>()?,
            final_mean_omega_rad_s: self.number(first + 8)?,
        };
        Ok((heap, self.whole(first + 7)?))
    }
}

/// The cells of [`LIFT_COLUMNS`] for a heap and its seed (a missing paper flank written as NaN).
pub fn lift_cells(heap: &HeapSummary, seed: u64) -> Vec<String> {
    let mut cells = vec![
        heap.angle_deg.to_string(),
        heap.flank_sd_deg.to_string(),
        heap.paper_views_angle_deg.to_string(),
    ];
    cells.extend((0..4).map(|i| {
        heap.paper_flanks_deg
            .get(i)
            .copied()
            .unwrap_or(f64::NAN)
            .to_string()
    }));
    cells.push(seed.to_string());
    cells.push(heap.final_mean_omega_rad_s.to_string());
    cells
}

/// Reads a results table whose header must be `expected` (`what` names whose header it is); a missing
/// file has no rows. `row` turns each row's cells into a value.
pub fn read_table<T>(
    path: &Path,
    expected: &[String],
    what: &str,
    row: impl Fn(&Cells<'_>) -> Result<T, TableError>,
) -> Result<Vec<T>, TableError> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let file = path.display().to_string();
    let io = |e: csv::Error| TableError::Io {
        file: file.clone(),
        message: e.to_string(),
    };
    let mut reader = csv::Reader::from_path(path).map_err(io)?;
    let header: Vec<String> = reader
        .headers()
        .map_err(io)?
        .iter()
        .map(str::to_string)
        .collect();
    if header != expected {
        return Err(TableError::Columns {
            file,
            found: header,
            expected: expected.to_vec(),
            what: what.to_string(),
        });
    }
    let mut rows = Vec::new();
    for (k, record) in reader.records().enumerate() {
        let record = record.map_err(io)?;
        rows.push(row(&Cells {
            file: &file,
            header: &header,
            record: &record,
            row: k + 2,
        })?);
    }
    Ok(rows)
}

/// Writes a results table atomically (a reader sees the old file or the new one, never half of one).
pub fn write_table(
    path: &Path,
    header: &[String],
    rows: impl IntoIterator<Item = Vec<String>>,
) -> Result<(), TableError> {
    let io = |message: String| TableError::Io {
        file: path.display().to_string(),
        message,
    };
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header).map_err(|e| io(e.to_string()))?;
    for r in rows {
        w.write_record(&r).map_err(|e| io(e.to_string()))?;
    }
    let bytes = w.into_inner().map_err(|e| io(e.to_string()))?;
    atomic_write(path, &bytes).map_err(|e| io(e.to_string()))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// A fresh folder for one test.
    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("repose-table-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn header() -> Vec<String> {
        let mut h = vec!["run".to_string()];
        h.extend(LIFT_COLUMNS.map(String::from));
        h
    }

    fn heap() -> HeapSummary {
        HeapSummary {
            angle_deg: 31.5,
            flank_sd_deg: 2.25,
            paper_views_angle_deg: 30.0,
            paper_flanks_deg: vec![29.0, f64::NAN, 31.0, 30.0],
            final_mean_omega_rad_s: 1e-3,
        }
    }

    #[test]
    fn a_row_reads_back_what_was_written_nan_flank_and_all() {
        let dir = scratch("roundtrip");
        let path = dir.join("runs.csv");
        let mut cells = vec!["7".to_string()];
        cells.extend(lift_cells(&heap(), 42));
        write_table(&path, &header(), [cells]).unwrap();
        let rows = read_table(&path, &header(), "a test", |c| {
            Ok((c.whole(0)?, c.lift(1)?))
        })
        .unwrap();
        let (run, (back, seed)) = &rows[0];
        assert_eq!((*run, *seed), (7, 42));
        assert_eq!(back.angle_deg, 31.5);
        assert!(back.paper_flanks_deg[1].is_nan());
        assert_eq!(back.paper_flanks_deg[2], 31.0);
    }

    #[test]
    fn a_bad_cell_is_named_by_row_and_column_and_a_bad_header_by_both_lists() {
        let dir = scratch("bad");
        let path = dir.join("runs.csv");
        let mut cells = vec!["1".to_string()];
        cells.extend(lift_cells(&heap(), 1));
        cells[2] = "abc".into();
        write_table(&path, &header(), [cells]).unwrap();
        let e = read_table(&path, &header(), "a test", |c| c.lift(1)).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "{}: row 2, column flank_sd_deg: not a number",
                path.display()
            )
        );
        let other = vec!["run".to_string()];
        let e = read_table(&path, &other, "this design", |c| c.whole(0)).unwrap_err();
        assert!(e.to_string().contains("are not this design's"), "{e}");
        assert!(
            read_table(&dir.join("none.csv"), &other, "x", |c| c.whole(0))
                .unwrap()
                .is_empty()
        );
    }
}

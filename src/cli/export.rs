//! `repose export liggghts`: a preset's lift as a LIGGGHTS-PUBLIC input deck.

use std::path::PathBuf;

use clap::{Args, Subcommand};

use super::{BadInput, print_json};
use repose::experiment::formats::column::read_preset_column;
use repose::experiment::interop::export_liggghts::{CylinderMesh, ExportError, write_deck};
use repose::experiment::preset::Preset;

/// What to export.
#[derive(Debug, Subcommand)]
pub enum ExportCommand {
    /// The lift as a LIGGGHTS-PUBLIC 3.8 deck (`DIR/in.lift` and what it includes).
    Liggghts(LiggghtsArgs),
}

/// Flags of `repose export liggghts`.
#[derive(Debug, Args)]
pub struct LiggghtsArgs {
    /// The preset.
    #[arg(long)]
    preset: PathBuf,
    /// Override a preset key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// The deck's folder.
    #[arg(long)]
    out: PathBuf,
    /// Seed of the deck's random numbers (default: the preset's).
    #[arg(long)]
    seed: Option<u64>,
    /// Start the deck's lift from this filled column instead of its own fill: a dump of the preset's
    /// clumps (`id x y z radius`, the `column.dump` that `repose run --out` writes when its lift starts).
    #[arg(long)]
    column: Option<PathBuf>,
    /// Facet pairs around the deck's cylinder mesh (8..=2000).
    #[arg(long, default_value_t = CylinderMesh::default().segments)]
    cylinder_segments: usize,
    /// Rows of facets up the deck's cylinder mesh (1..=200).
    #[arg(long, default_value_t = CylinderMesh::default().rows)]
    cylinder_rows: usize,
    /// Print one JSON document on stdout.
    #[arg(long)]
    json: bool,
}

/// Flags of `repose export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The format.
    #[command(subcommand)]
    what: ExportCommand,
}

/// Runs the subcommand.
pub fn run(a: ExportArgs) -> anyhow::Result<i32> {
    let ExportCommand::Liggghts(a) = a.what;
    let preset = Preset::load(&a.preset, &a.sets).map_err(|e| BadInput(e.to_string()))?;
    let seed = a.seed.unwrap_or(preset.preset.numerics.seed);
    let column = match &a.column {
        Some(path) => Some(read_preset_column(&preset, path).map_err(|e| BadInput(e.to_string()))?),
        None => None,
    };
    let mesh = CylinderMesh {
        segments: a.cylinder_segments,
        rows: a.cylinder_rows,
    };
    if !mesh.is_allowed() {
        return Err(BadInput(format!(
            "--cylinder-segments {} --cylinder-rows {}: allowed {}",
            mesh.segments,
            mesh.rows,
            CylinderMesh::ALLOWED
        ))
        .into());
    }
    let files =
        write_deck(&preset, seed, column.as_deref(), mesh, &a.out).map_err(|e| match e {
            ExportError::Unsupported(m) => anyhow::Error::new(BadInput(m)),
            other => other.into(),
        })?;
    if a.json {
        print_json(&files)?;
    } else {
        for f in &files {
            println!("wrote {}", f.display());
        }
        println!(
            "run it with: cd {} && liggghts -in in.lift",
            a.out.display()
        );
    }
    Ok(0)
}

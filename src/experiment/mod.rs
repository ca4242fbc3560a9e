//! Experiments built on the engine: the cylinder lift, impacts, the verification suite, the benchmark bed.

pub mod bench;
pub mod calibration;
pub mod campaign;
pub mod column;
pub mod events;
pub mod export_liggghts;
pub mod fill;
pub mod frame_series;
pub mod heap;
pub mod impact;
pub mod lift;
pub mod particle_file;
pub mod preset;
pub mod preset_fields;
pub mod preset_text;
pub mod recording;
pub mod replicates;
pub mod run;
pub mod slurm;
pub mod tilt;
pub mod verify;
mod workers;

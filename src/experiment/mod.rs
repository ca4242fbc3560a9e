//! Experiments built on the engine. At this level the workflows: the cylinder lift and its measurement,
//! impacts, the tilt test, replicates, campaigns, the calibration, the verification suite, the benchmark
//! bed. In folders of their own: the preset schema (`preset/`: the types, the field table, editing the
//! text), the file formats (`formats/`) and other codes' interfaces (`interop/`).

pub mod bench;
pub mod calibration;
pub mod campaign;
pub mod events;
pub mod fill;
pub mod formats;
pub mod frame_series;
pub mod heap;
pub mod impact;
pub mod interop;
pub mod lift;
pub mod preset;
pub mod replicates;
pub mod run;
pub mod tilt;
pub mod validation;
pub mod verify;
mod workers;

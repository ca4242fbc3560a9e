//! Experiments built on the engine: impacts, the verification suite, the benchmark bed.

pub mod bench;
pub mod impact;
pub mod verify;

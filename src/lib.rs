//! Repose: calibrating DEM contact parameters of bulk materials from angle-of-repose tests.
//!
//! The library holds everything; the `repose` binary's CLI (and the app) are thin shells over it.
#![deny(missing_docs)]

pub mod dem;
pub mod doe;
pub mod experiment;
pub mod fsutil;
#[cfg(feature = "gui")]
pub mod gui;
pub mod imaging;
pub mod rng;

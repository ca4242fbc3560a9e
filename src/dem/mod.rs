//! The DEM engine: multi-sphere clumps, Hertz–Mindlin (no slip) contacts with rolling friction, analytic
//! walls, a Verlet-list neighbour search and a deterministic parallel step.
#![doc = include_str!("README.md")]

mod balance;
pub mod bodies;
mod body_load;
pub mod clump;
pub mod contact;
pub mod health;
pub mod integrate;
pub mod material;
pub mod mixing;
pub(crate) mod neighbor;
mod pair_kernel;
pub(crate) mod renumber;
mod richardson_lanes;
pub(crate) mod team;
pub mod timestep;
mod wall_stage;
pub mod walls;
pub mod world;

pub use bodies::{Bodies, BodyId, BodySpec, Spheres};
pub use clump::{ClumpTemplate, MassProperties, TemplateSphere};
pub use material::{Interaction, Material};
pub use mixing::{MaterialId, PairParams, PairTable};
pub use walls::{Wall, WallId, WallShape};
pub use world::{World, WorldConfig};

/// Errors of the engine.
#[derive(Debug, thiserror::Error)]
pub enum DemError {
    /// A parameter outside its physical range.
    #[error("{field} = {value} is out of range (allowed: {allowed})")]
    OutOfRange {
        /// Dotted name of the field.
        field: String,
        /// The value given.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// A clump template that cannot be used.
    #[error("invalid clump template: {0}")]
    InvalidTemplate(String),
}

//! Other codes' interfaces: the LIGGGHTS deck of a lift, and a design's campaign as a Slurm job array.

pub mod export_liggghts;
pub mod slurm;

//! The files Repose writes and reads back: the recording of a lift, particle files of other codes'
//! dumps, the filled column a lift can start from, and the results tables of campaigns and
//! calibrations.

pub mod column;
pub mod particle_file;
pub mod recording;
pub mod results_table;

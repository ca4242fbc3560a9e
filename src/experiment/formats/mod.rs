//! The files Repose writes and reads back: the recording of a lift, particle files of other codes'
//! dumps, and the filled column a lift can start from.

pub mod column;
pub mod particle_file;
pub mod recording;

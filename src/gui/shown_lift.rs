//! The lift on show: a recording's header and frames (received from a running lift or read from a
//! file) and the frame selected. Run fills and scrubs it; Silhouettes measures the selected frame and
//! may move the selection; neither reaches into the other.

use crate::experiment::formats::recording::{Frame, Header};

/// The lift the Run and Silhouettes views show.
#[derive(Clone, Debug)]
pub struct ShownLift {
    /// Recording header (None until a lift sends it or a recording is opened).
    pub header: Option<Header>,
    /// Frames received or loaded.
    pub frames: Vec<Frame>,
    /// The frame shown.
    pub frame: usize,
    /// Follow the newest frame while a lift runs.
    pub follow: bool,
}

impl Default for ShownLift {
    fn default() -> Self {
        Self {
            header: None,
            frames: Vec::new(),
            frame: 0,
            follow: true,
        }
    }
}

impl ShownLift {
    /// Empties it for a lift about to start (following its newest frame).
    pub fn clear(&mut self) {
        *self = Self::default();
    }

    /// Shows a whole recording at its last frame.
    pub fn load(&mut self, header: Header, frames: Vec<Frame>) {
        self.header = Some(header);
        self.frames = frames;
        self.select_last_frame();
        self.follow = false;
    }

    /// Adds a frame of a running lift (selected when following).
    pub fn push(&mut self, frame: Frame) {
        self.frames.push(frame);
        if self.follow {
            self.frame = self.frames.len() - 1;
        }
    }

    /// Selects the last frame.
    pub fn select_last_frame(&mut self) {
        self.frame = self.frames.len().saturating_sub(1);
    }

    /// The header and the selected frame, when there is one.
    pub fn shown(&self) -> Option<(&Header, &Frame)> {
        Some((self.header.as_ref()?, self.frames.get(self.frame)?))
    }
}

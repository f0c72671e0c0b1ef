//! Playing an analysed line ([`Track`]) against the audio clock.

use crate::error::{Error, Result};
use crate::lipsync::Frame;
use kuchipaku_analysis::Track;
use std::path::Path;

/// Reads a track written by `kuchipaku analyze` (JSON).
pub fn load_track(path: &Path) -> Result<Track> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    Track::from_json(&text).map_err(|source| Error::Track {
        path: path.to_path_buf(),
        source,
    })
}

/// One line of dialogue on one face, ready to write weights every frame.
#[derive(Debug, Clone)]
pub struct TrackPlayer {
    frame: Frame,
    track: Track,
}

impl TrackPlayer {
    pub(crate) fn new(frame: Frame, track: Track) -> Self {
        Self { frame, track }
    }

    /// Writes the face's morph-target weights at `t` seconds of the line's audio clock (the
    /// position of the sound being heard: the track's visual lead is already in it) into
    /// `out[..target_count()]`. The frame shown is the one whose interval holds `t`, as in the
    /// viewer and `kuchipaku render`; before the line the first, after it the last. Allocates
    /// nothing.
    pub fn write(&mut self, t: f64, out: &mut [f32]) -> Result<()> {
        let alpha = match self.track.weights.get(self.track.frame_at(t)) {
            Some(row) => row.as_slice(),
            None => &[],
        };
        self.frame.write(alpha, t, out)
    }

    /// How many weights [`write`](Self::write) fills.
    pub fn target_count(&self) -> usize {
        self.frame.target_count()
    }

    /// Length of the line in seconds.
    pub fn duration(&self) -> f64 {
        self.track.duration_s
    }

    pub fn track(&self) -> &Track {
        &self.track
    }
}

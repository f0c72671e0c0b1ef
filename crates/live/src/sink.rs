//! Where finished frames go: JSON lines here, VMC in [`super::vmc`].

use super::LiveError;
use kuchipaku_analysis::stream::FrameWeights;
use std::io::Write;

/// A consumer of finished frames.
pub trait Sink {
    /// One finished frame; `heard_s` is the input time (s) at which it came out.
    fn frame(&mut self, frame: &FrameWeights, heard_s: f64) -> Result<(), LiveError>;
    /// The input ended.
    fn end(&mut self) -> Result<(), LiveError> {
        Ok(())
    }
}

/// One line of [`JsonLines`]: the frame and its weights by shape name.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrameLine {
    pub frame: usize,
    /// Frame centre (s).
    pub time: f64,
    pub a: f32,
    pub i: f32,
    pub u: f32,
    pub e: f32,
    pub o: f32,
    pub m_b_p: f32,
    pub loudness_db: f32,
}

impl FrameLine {
    /// The weights in the track's shape order (`a i u e o m_b_p`).
    pub fn weights(&self) -> [f32; 6] {
        [self.a, self.i, self.u, self.e, self.o, self.m_b_p]
    }
}

impl From<&FrameWeights> for FrameLine {
    fn from(f: &FrameWeights) -> Self {
        let [a, i, u, e, o, m_b_p] = f.weights;
        Self {
            frame: f.frame,
            time: f.time,
            a,
            i,
            u,
            e,
            o,
            m_b_p,
            loudness_db: f.loudness_db,
        }
    }
}

/// Writes each frame as one JSON object per line ([`FrameLine`]), flushed at once so a reader
/// on a pipe sees it without delay.
pub struct JsonLines<W: Write> {
    out: W,
}

impl<W: Write> JsonLines<W> {
    pub fn new(out: W) -> Self {
        Self { out }
    }

    pub fn into_inner(self) -> W {
        self.out
    }
}

impl<W: Write> Sink for JsonLines<W> {
    fn frame(&mut self, frame: &FrameWeights, _heard_s: f64) -> Result<(), LiveError> {
        let line = serde_json::to_string(&FrameLine::from(frame))
            .map_err(|e| LiveError::Output(e.into()))?;
        writeln!(self.out, "{line}")
            .and_then(|()| self.out.flush())
            .map_err(LiveError::Output)
    }

    fn end(&mut self) -> Result<(), LiveError> {
        self.out.flush().map_err(LiveError::Output)
    }
}

//! Live input (a microphone, a voice chat, synthesised speech): the streaming analyser's latest
//! frame, composed every game frame.

use crate::error::Result;
use crate::lipsync::Frame;
use kuchipaku_analysis::stream::{FrameWeights, StreamAnalyzer};

/// A face driven by audio as it arrives.
pub struct LivePlayer {
    frame: Frame,
    analyzer: StreamAnalyzer,
    latest: Option<FrameWeights>,
}

impl LivePlayer {
    pub(crate) fn new(frame: Frame, analyzer: StreamAnalyzer) -> Self {
        Self {
            frame,
            analyzer,
            latest: None,
        }
    }

    /// Feeds mono audio at the analyser's rate; returns how many animation frames became final.
    /// The analysis allocates its output here; [`write`](Self::write) does not.
    pub fn push(&mut self, samples: &[f32]) -> usize {
        let frames = self.analyzer.push(samples);
        if let Some(last) = frames.last() {
            self.latest = Some(*last);
        }
        frames.len()
    }

    /// Writes the weights of the latest analysed frame, with the artist's curves at `t`
    /// seconds, into `out[..target_count()]` (a neutral mouth before the first frame).
    /// Allocates nothing.
    pub fn write(&mut self, t: f64, out: &mut [f32]) -> Result<()> {
        let alpha = self.latest.as_ref().map_or(&[][..], |f| &f.weights[..]);
        self.frame.write(alpha, t, out)
    }

    /// The latest final frame, if any.
    pub fn latest(&self) -> Option<&FrameWeights> {
        self.latest.as_ref()
    }

    /// How far the face lags the voice (s): the analyser's look-ahead and window.
    pub fn latency_s(&self) -> f64 {
        self.analyzer.latency_s()
    }

    /// How many weights [`write`](Self::write) fills.
    pub fn target_count(&self) -> usize {
        self.frame.target_count()
    }
}

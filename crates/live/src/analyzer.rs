//! Interleaved blocks at any rate and channel count → finished frames.

use super::LiveError;
use kuchipaku_analysis::acoustic::AcousticOptions;
use kuchipaku_analysis::stream::{FrameWeights, StreamAnalyzer};

/// The streaming analyser behind a downmix: takes blocks as a device delivers them.
pub struct LiveAnalyzer {
    inner: StreamAnalyzer,
    rate: u32,
    channels: usize,
    mono: Vec<f32>,
    frames_in: u64,
}

impl LiveAnalyzer {
    /// An analyser for interleaved audio of `channels` at `rate` Hz.
    pub fn new(rate: u32, channels: usize, opts: AcousticOptions) -> Result<Self, LiveError> {
        if channels == 0 {
            return Err(LiveError::NoChannels);
        }
        Ok(Self {
            inner: StreamAnalyzer::new(rate, opts)?,
            rate,
            channels,
            mono: Vec::new(),
            frames_in: 0,
        })
    }

    /// Feeds one interleaved block (a partial last frame is dropped); returns the frames that
    /// became final. The channels are averaged, as the file readers do.
    pub fn push(&mut self, block: &[f32]) -> Vec<FrameWeights> {
        let n = block.len() / self.channels;
        self.frames_in += n as u64;
        if self.channels == 1 {
            return self.inner.push(block);
        }
        let c = self.channels as f32;
        self.mono.clear();
        self.mono.extend(
            block
                .chunks_exact(self.channels)
                .map(|f| f.iter().sum::<f32>() / c),
        );
        self.inner.push(&self.mono)
    }

    /// Ends the input: the remaining frames, so the total is `ceil(duration · fps)`.
    pub fn finish(self) -> Vec<FrameWeights> {
        self.inner.finish()
    }

    /// Sample frames pushed so far.
    pub fn frames_in(&self) -> u64 {
        self.frames_in
    }

    /// Seconds of input pushed so far.
    pub fn seconds_in(&self) -> f64 {
        self.frames_in as f64 / f64::from(self.rate)
    }

    /// The analyser's algorithmic latency from a frame's centre (s), see
    /// [`StreamAnalyzer::latency_s`].
    pub fn latency_s(&self) -> f64 {
        self.inner.latency_s()
    }
}

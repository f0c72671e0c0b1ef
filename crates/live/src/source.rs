//! Where blocks come from: a capture device, a file played as if live, or samples in memory.

use super::LiveError;
use kuchipaku_analysis::audio::AudioReader;
use kuchipaku_audio::{Capture, CaptureConfig};
use std::path::Path;
use std::time::{Duration, Instant};

/// Interleaved `f32` blocks at a fixed rate and channel count.
pub trait Source {
    /// Sample rate (Hz).
    fn rate(&self) -> u32;
    /// Channels per frame of a block.
    fn channels(&self) -> usize;
    /// Puts the next block in `block` (interleaved, −1..1); `false` at the end of the input.
    fn read(&mut self, block: &mut Vec<f32>) -> Result<bool, LiveError>;
}

/// A capture device (see `kuchipaku_audio::Capture`): never ends by itself.
pub struct DeviceSource(Capture);

impl DeviceSource {
    /// Opens `config.device` of the ALSA library `library`.
    pub fn open(library: &str, config: &CaptureConfig) -> Result<Self, LiveError> {
        Ok(Self(Capture::open(library, config)?))
    }

    /// Frames per block the device hands out.
    pub fn block_frames(&self) -> usize {
        self.0.block_frames()
    }
}

impl Source for DeviceSource {
    fn rate(&self) -> u32 {
        self.0.rate()
    }
    fn channels(&self) -> usize {
        self.0.channels()
    }
    fn read(&mut self, block: &mut Vec<f32>) -> Result<bool, LiveError> {
        self.0.read(block)?;
        Ok(true)
    }
}

/// How a file is fed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pace {
    /// Each block is handed out when a microphone would have finished capturing it.
    RealTime,
    /// As fast as the analysis goes.
    Fast,
}

/// A file read block by block as if it were captured live (mono, at the file's rate: the same
/// decoding and downmix as the offline analysis).
pub struct FileSource {
    reader: AudioReader,
    block: usize,
    pending: Vec<f32>,
    pace: Pace,
    start: Option<Instant>,
    sent: u64,
    done: bool,
}

impl FileSource {
    /// Opens `path`; blocks of `block_s` seconds.
    pub fn open(path: &Path, block_s: f64, pace: Pace) -> Result<Self, LiveError> {
        let reader = AudioReader::open(path)?;
        let block = ((f64::from(reader.sample_rate()) * block_s).round() as usize).max(1);
        Ok(Self {
            reader,
            block,
            pending: Vec::new(),
            pace,
            start: None,
            sent: 0,
            done: false,
        })
    }

    /// Frames per block.
    pub fn block_frames(&self) -> usize {
        self.block
    }
}

impl Source for FileSource {
    fn rate(&self) -> u32 {
        self.reader.sample_rate()
    }
    fn channels(&self) -> usize {
        1
    }
    fn read(&mut self, block: &mut Vec<f32>) -> Result<bool, LiveError> {
        while !self.done && self.pending.len() < self.block {
            match self.reader.next_block(self.block)? {
                Some(b) => self.pending.extend_from_slice(&b),
                None => self.done = true,
            }
        }
        if self.pending.is_empty() {
            return Ok(false);
        }
        let n = self.block.min(self.pending.len());
        block.clear();
        block.extend(self.pending.drain(..n));
        self.sent += n as u64;
        if self.pace == Pace::RealTime {
            let start = *self.start.get_or_insert_with(Instant::now);
            let due = start + Duration::from_secs_f64(self.sent as f64 / f64::from(self.rate()));
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
        Ok(true)
    }
}

/// Samples in memory, handed out in blocks as a device would (tests, the latency measurement).
pub struct SignalSource {
    samples: Vec<f32>,
    rate: u32,
    channels: usize,
    block: usize,
    at: usize,
}

impl SignalSource {
    /// `samples` interleaved with `channels` at `rate`, in blocks of `block_frames`.
    pub fn new(samples: Vec<f32>, rate: u32, channels: usize, block_frames: usize) -> Self {
        Self {
            samples,
            rate,
            channels: channels.max(1),
            block: block_frames.max(1),
            at: 0,
        }
    }
}

impl Source for SignalSource {
    fn rate(&self) -> u32 {
        self.rate
    }
    fn channels(&self) -> usize {
        self.channels
    }
    fn read(&mut self, block: &mut Vec<f32>) -> Result<bool, LiveError> {
        if self.at >= self.samples.len() {
            return Ok(false);
        }
        let end = (self.at + self.block * self.channels).min(self.samples.len());
        block.clear();
        block.extend_from_slice(&self.samples[self.at..end]);
        self.at = end;
        Ok(true)
    }
}

//! Audio → [`Track`] without an alignment: vowel weights from the calibrated spectral envelope,
//! closed lips from the level envelope and the murmur spectrum. See [`crate::stream`] for the
//! framing (window and step follow the fps) and the latency.

use crate::Result;
use crate::audio::{Audio, AudioReader};
use crate::calibration::Calibration;
use crate::closure::ClosureOptions;
use crate::frame::frame_count;
use crate::stream::StreamAnalyzer;
use crate::track::{TRACK_VERSION, Track, TrackSource, default_shapes};

/// Settings of [`analyze_acoustic`].
#[derive(Debug, Clone, PartialEq)]
pub struct AcousticOptions {
    /// Animation frames per second (1..=1000).
    pub fps: f64,
    /// The speaker's calibration; `None` uses a built-in default voice (a female Japanese TTS
    /// voice, so vowels of other voices are told apart less well).
    pub calibration: Option<Calibration>,
    /// Openness / closure decision.
    pub closure: ClosureOptions,
}

impl Default for AcousticOptions {
    fn default() -> Self {
        Self {
            fps: 60.0,
            calibration: None,
            closure: ClosureOptions::default(),
        }
    }
}

/// Analyses a whole signal into a track with columns `a i u e o m_b_p`, frame `n` centred at
/// `(n + 0.5)/fps`, weights in 0..=1 (never NaN) and loudness per frame.
pub fn analyze_acoustic(audio: &Audio, opts: &AcousticOptions) -> Result<Track> {
    let mut an = AcousticBuilder::new(audio.sample_rate, opts)?;
    // In blocks, as a file is read: the analyser's buffers stay a block long, not the audio's
    // length (the same frames either way).
    for block in audio.samples.chunks(BLOCK) {
        an.push(block);
    }
    Ok(an.finish())
}

/// [`analyze_acoustic`] fed block by block (any block size, the same frames): what a caller
/// that reads a file in passes uses.
pub struct AcousticBuilder {
    an: StreamAnalyzer,
    frames: Vec<crate::stream::FrameWeights>,
    samples: u64,
    rate: u32,
    opts: AcousticOptions,
}

impl AcousticBuilder {
    pub fn new(sample_rate: u32, opts: &AcousticOptions) -> Result<Self> {
        Ok(Self {
            an: StreamAnalyzer::new(sample_rate, opts.clone())?,
            frames: Vec::new(),
            samples: 0,
            rate: sample_rate,
            opts: opts.clone(),
        })
    }

    /// The next samples (mono, at the rate given).
    pub fn push(&mut self, block: &[f32]) {
        self.samples += block.len() as u64;
        self.frames.extend(self.an.push(block));
    }

    /// The track of everything pushed.
    pub fn finish(mut self) -> Track {
        self.frames.extend(self.an.finish());
        let duration = self.samples as f64 / f64::from(self.rate);
        track_of(self.frames, duration, &self.opts)
    }
}

/// [`analyze_acoustic`] on a file, read block by block: memory stays bounded by the track (a
/// few bytes per frame), not the audio, so a 3-hour recording is no problem. The same numbers as
/// reading the file whole.
pub fn analyze_acoustic_file(path: &std::path::Path, opts: &AcousticOptions) -> Result<Track> {
    let mut reader = AudioReader::open(path)?;
    let mut an = AcousticBuilder::new(reader.sample_rate(), opts)?;
    while let Some(block) = reader.next_block(BLOCK)? {
        an.push(&block);
    }
    if an.samples == 0 {
        return Err(crate::audio::audio_err(path, "contains no audio samples"));
    }
    Ok(an.finish())
}

/// Samples pushed into the analyser at a time.
const BLOCK: usize = 1 << 16;

fn track_of(
    mut frames: Vec<crate::stream::FrameWeights>,
    duration_s: f64,
    opts: &AcousticOptions,
) -> Track {
    let n = frame_count(duration_s, 1.0 / opts.fps);
    frames.truncate(n);
    Track {
        version: TRACK_VERSION,
        fps: opts.fps,
        duration_s,
        lead_ms: 0.0,
        shapes: default_shapes(),
        weights: frames.iter().map(|f| f.weights.to_vec()).collect(),
        loudness_db: frames.iter().map(|f| f.loudness_db).collect(),
        keys: None,
        source: TrackSource::default(),
    }
}

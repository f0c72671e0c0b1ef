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
    let mut an = StreamAnalyzer::new(audio.sample_rate, opts.clone())?;
    // In blocks, as a file is read: the analyser's buffers stay a block long, not the audio's
    // length (the same frames either way).
    let mut frames = Vec::new();
    for block in audio.samples.chunks(BLOCK) {
        frames.extend(an.push(block));
    }
    frames.extend(an.finish());
    Ok(track_of(frames, audio.duration_s(), opts))
}

/// [`analyze_acoustic`] on a file, read block by block: memory stays bounded by the track (a
/// few bytes per frame), not the audio, so a 3-hour recording is no problem. The same numbers as
/// reading the file whole.
pub fn analyze_acoustic_file(path: &std::path::Path, opts: &AcousticOptions) -> Result<Track> {
    let mut reader = AudioReader::open(path)?;
    let rate = reader.sample_rate();
    let mut an = StreamAnalyzer::new(rate, opts.clone())?;
    let mut frames = Vec::new();
    let mut samples = 0u64;
    while let Some(block) = reader.next_block(BLOCK)? {
        samples += block.len() as u64;
        frames.extend(an.push(&block));
    }
    if samples == 0 {
        return Err(crate::audio::audio_err(path, "contains no audio samples"));
    }
    frames.extend(an.finish());
    Ok(track_of(frames, samples as f64 / f64::from(rate), opts))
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

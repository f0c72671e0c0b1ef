//! End-to-end latency of live input, measured: a signal with sudden vowel onsets (silence →
//! vowel) and releases (vowel → silence) goes through the same loop as a microphone's blocks
//! ([`super::run`] over a [`SignalSource`]), and each event's latency is the input time at which
//! the first frame past half-way came out, minus the event's time. That counts the wait for the
//! block to fill, the resampler, the analysis window and look-ahead and the frame assembly; it
//! does not count the sound server's and the hardware's own buffering before the block reaches
//! kuchipaku, nor the compute time (microseconds per block, see `examples/live_bench.rs`).
//!
//! The vowel is the bundled speaker's /a/ (`assets/sample/calib/spk1_vowel_a.wav`), its steady
//! middle looped in pitch-synchronous crossfades so it lasts long enough to settle.

use super::{LiveAnalyzer, LiveError, SignalSource, Sink};
use kuchipaku_analysis::acoustic::AcousticOptions;
use kuchipaku_analysis::audio::{Audio, resample};
use kuchipaku_analysis::stream::FrameWeights;

/// One live configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setting {
    pub fps: f64,
    /// Device rate (Hz).
    pub rate: u32,
    /// Device channels (the vowel is on all of them).
    pub channels: usize,
    /// Block length (s): the capture's buffer handed over at once.
    pub block_s: f64,
}

impl Default for Setting {
    /// `kuchipaku live`'s defaults: 100 fps, 10 ms blocks, the device asked for 16 kHz mono
    /// (the analysis rate, so no resampler of kuchipaku's in the path).
    fn default() -> Self {
        Self {
            fps: 100.0,
            rate: 16_000,
            channels: 1,
            block_s: 0.010,
        }
    }
}

/// The latencies (s) of every event of one setting.
#[derive(Debug, Clone, PartialEq)]
pub struct Figures {
    pub setting: Setting,
    /// Silence → vowel: the mouth opens past half its steady opening.
    pub onset_s: Vec<f64>,
    /// Vowel → silence: the mouth closes past half.
    pub release_s: Vec<f64>,
    /// The analyser's stated latency from a frame's centre ([`LiveAnalyzer::latency_s`]).
    pub algorithmic_s: f64,
}

impl Figures {
    /// The largest latency of all events.
    pub fn worst_s(&self) -> f64 {
        self.onset_s
            .iter()
            .chain(&self.release_s)
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Mean of `v`.
    pub fn mean(v: &[f64]) -> f64 {
        v.iter().sum::<f64>() / v.len().max(1) as f64
    }
}

/// Events per setting; each falls at another phase of the frame and block grids.
pub const EVENTS: usize = 8;
const SILENCE_S: f64 = 0.6;
const VOWEL_S: f64 = 0.5;
/// The noise floor between vowels (dBFS), about a quiet room through a cheap microphone.
const FLOOR_DB: f64 = -70.0;

/// Measures `setting` with `vowel` (a recording of a steady vowel; its loudest 80 ms are
/// looped). `opts.fps` is taken from the setting.
pub fn measure(
    setting: &Setting,
    vowel: &Audio,
    opts: &AcousticOptions,
) -> Result<Figures, LiveError> {
    let (signal, events) = signal(setting, vowel)?;
    let c = setting.channels.max(1);
    let interleaved: Vec<f32> = signal
        .iter()
        .flat_map(|&s| std::iter::repeat_n(s, c))
        .collect();
    let block = ((f64::from(setting.rate) * setting.block_s).round() as usize).max(1);
    let mut source = SignalSource::new(interleaved, setting.rate, c, block);
    let opts = AcousticOptions {
        fps: setting.fps,
        ..opts.clone()
    };
    let analyzer = LiveAnalyzer::new(setting.rate, c, opts)?;
    let algorithmic_s = analyzer.latency_s();
    let mut rec = Recorder::default();
    super::run(&mut source, analyzer, &mut [&mut rec], None)?;
    let open = |f: &FrameWeights| f.weights[..5].iter().copied().fold(0.0f32, f32::max);
    let mut onset_s = Vec::new();
    let mut release_s = Vec::new();
    for (on, off) in events {
        // Steady opening: the median over the vowel's settled middle.
        let mut steady: Vec<f32> = rec
            .frames
            .iter()
            .filter(|(f, _)| f.time > on + 0.15 && f.time < off - 0.05)
            .map(|(f, _)| open(f))
            .collect();
        steady.sort_by(f32::total_cmp);
        let Some(&level) = steady.get(steady.len() / 2) else {
            return Err(LiveError::LatencySignalTooShort);
        };
        let half = level / 2.0;
        let first = |t: f64, rising: bool| {
            rec.frames
                .iter()
                .find(|(f, heard)| {
                    *heard >= t
                        && if rising {
                            open(f) >= half
                        } else {
                            open(f) <= half
                        }
                })
                .map(|(_, heard)| heard - t)
        };
        let (Some(a), Some(b)) = (first(on, true), first(off, false)) else {
            return Err(LiveError::LatencyNoResponse { half, at_s: on });
        };
        onset_s.push(a);
        release_s.push(b);
    }
    Ok(Figures {
        setting: *setting,
        onset_s,
        release_s,
        algorithmic_s,
    })
}

/// Frames with the input time they came out at.
#[derive(Default)]
struct Recorder {
    frames: Vec<(FrameWeights, f64)>,
}

impl Sink for Recorder {
    fn frame(&mut self, frame: &FrameWeights, heard_s: f64) -> Result<(), LiveError> {
        self.frames.push((*frame, heard_s));
        Ok(())
    }
}

/// A vowel's onset and release times (s).
type Event = (f64, f64);

/// The test signal at the setting's rate (mono) and its events.
fn signal(setting: &Setting, vowel: &Audio) -> Result<(Vec<f32>, Vec<Event>), LiveError> {
    let rate = setting.rate;
    let v = resample(&vowel.samples, vowel.sample_rate, rate)?;
    let seg = loudest(&v, (0.08 * f64::from(rate)) as usize);
    let fs = f64::from(rate);
    let sec = |s: f64| (s * fs).round() as usize;
    let mut noise = Lcg(0x2545_f491);
    let floor = 10f64.powf(FLOOR_DB / 20.0) as f32 * 3f32.sqrt();
    let mut out = Vec::new();
    let mut events = Vec::new();
    for j in 0..EVENTS {
        // Phases spread over the frame and block grids: 1.37 ms apart, plus whole blocks.
        let gap = SILENCE_S + j as f64 * 0.001_37 + (j % 3) as f64 * setting.block_s;
        let on = out.len() + sec(gap);
        out.resize(on, 0.0);
        let looped = looped(&seg, sec(VOWEL_S), rate);
        let off = on + looped.len();
        out.extend_from_slice(&looped);
        events.push((on as f64 / fs, off as f64 / fs));
    }
    out.resize(out.len() + sec(SILENCE_S), 0.0);
    for s in &mut out {
        *s += floor * noise.next();
    }
    Ok((out, events))
}

/// The loudest `len` samples of `v` (by RMS over hops of `len / 8`).
fn loudest(v: &[f32], len: usize) -> Vec<f32> {
    let len = len.min(v.len()).max(1);
    let hop = (len / 8).max(1);
    let energy = |s: &[f32]| s.iter().map(|x| x * x).sum::<f32>();
    let best = (0..=(v.len() - len) / hop)
        .max_by(|&a, &b| {
            energy(&v[a * hop..a * hop + len]).total_cmp(&energy(&v[b * hop..b * hop + len]))
        })
        .unwrap_or(0);
    v[best * hop..best * hop + len].to_vec()
}

/// `seg` repeated to `len` samples: copies one pitch period multiple apart, overlapped with
/// raised-cosine crossfades, so the spectrum stays the vowel's; 2 ms ramps at both ends.
fn looped(seg: &[f32], len: usize, rate: u32) -> Vec<f32> {
    let period = pitch_period(seg, rate);
    let n = seg.len();
    let hop = ((n / 2) / period).max(1) * period;
    let mut out = vec![0f32; len + n];
    let mut weight = vec![0f32; len + n];
    let mut start = 0;
    while start < len {
        for (k, &s) in seg.iter().enumerate() {
            let w = (std::f32::consts::PI * (k as f32 + 0.5) / n as f32)
                .sin()
                .powi(2);
            out[start + k] += w * s;
            weight[start + k] += w;
        }
        start += hop;
    }
    out.truncate(len);
    let ramp = (rate as usize / 500).max(1);
    for (i, s) in out.iter_mut().enumerate() {
        let w = weight[i].max(1e-3);
        let edge = (i.min(len - 1 - i) as f32 / ramp as f32).min(1.0);
        *s = *s / w * edge;
    }
    out
}

/// The pitch period (samples) of a voiced segment: the autocorrelation peak between 60 and
/// 500 Hz.
fn pitch_period(seg: &[f32], rate: u32) -> usize {
    let lo = (rate / 500) as usize;
    let hi = ((rate / 60) as usize).min(seg.len() / 2).max(lo + 1);
    (lo..hi)
        .max_by(|&a, &b| {
            let r = |lag: usize| seg.iter().zip(&seg[lag..]).map(|(x, y)| x * y).sum::<f32>();
            r(a).total_cmp(&r(b))
        })
        .unwrap_or(lo)
}

/// A small deterministic noise source, uniform in −1..1.
struct Lcg(u32);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (self.0 >> 8) as f32 / (1u32 << 23) as f32 - 1.0
    }
}

//! The acoustic model's front end: Julius's MFCC analysis (`libsent/src/wav2mfcc/`), whole
//! utterance ([`Frontend::batch`], Julius's `-input file` behaviour) and frame by frame
//! ([`FrontendStream`], Julius's on-the-fly path with MAP-CMN).
//!
//! For the segmentation kit's model (`MFCC_E_N_D_Z`, Julius's defaults, which its binhmm header
//! and Julius's log confirm) one frame is computed as follows:
//!
//! 1. samples on the 16-bit scale (our `f32` × 32768), frame `i` = samples
//!    `[i·shift, i·shift + window)` (400 and 160 at 16 kHz);
//! 2. log energy? not raw: it is taken after pre-emphasis and the window (`RAWENERGY=F`);
//! 3. pre-emphasis inside the frame, `x[n] −= 0.97·x[n−1]` from the end, the first sample
//!    scaled by `1 − 0.97` (it has no predecessor: frames do not share filter state);
//! 4. Hamming window `0.54 − 0.46 cos(2πn/(N−1))`;
//! 5. FFT of 512 points (the smallest power of two ≥ the window), zero-padded;
//! 6. 24 triangular mel channels (mel = 1127 ln(1 + f/700)) evenly spaced from 0 to Nyquist,
//!    over bins 1..255 (no DC, no Nyquist bin), on the *magnitude* spectrum (`USEPOWER=F`);
//! 7. ln of each channel floored at 1 (on the 16-bit scale: this is the level-dependent step);
//! 8. DCT: `c_i = sqrt(2/24) Σ_j m_j cos(πi(j − ½)/24)`, i = 1..12, then the lifter
//!    `1 + 11 sin(πi/22)`.
//!
//! The static vector is `[c1..c12, E]`. Over the utterance: regression deltas with half-window 2
//! (`Σθ θ(x[t+θ] − x[t−θ]) / (2·Σθ²)`, first and last frames replicated), then the cepstral
//! mean of c1..c12 over the utterance is subtracted (after the deltas, so the deltas are those of
//! the raw cepstra; energy and deltas are never mean-normalised), and `_N` drops E:
//! `[c1..c12, Δc1..Δc12, ΔE]`, 25 values. `_A` appends accelerations (deltas of the deltas, E's
//! included, half-window `accel_window`); `_0` puts c0 after the cepstra (and CMN covers it);
//! `ENORMALISE` normalises E to the utterance's maximum (batch only, as in Julius).
//!
//! Frames: `(n − window) / shift + 1` for `n ≥ window`, else none (Julius reads past the end of
//! its buffer for 241..399 samples and gives 1 frame; this gives 0). Frame `i` is centred at
//! `(i·shift + window/2) / rate` seconds: `i·10 ms + 12.5 ms` for the kit (see
//! [`Frontend::frame_centre_s`]).
//!
//! One deliberate difference: Julius takes ln of the raw energy sum with no floor, so an all-zero
//! frame gives −∞ (then NaN deltas and a failed search); here the sum is floored at 1 like the
//! filterbank, and every output is finite for any finite input.

mod core;
mod stream;

pub use stream::{DEFAULT_CMN_WEIGHT, FrontendStream};

use self::core::{Analyzer, Layout, Scratch, normalise_log_energy, regression};
use super::model::{AnalysisConditions, ParamKind};
use crate::audio::Audio;
use crate::formant::span::Window;
use crate::{Error, Result};

/// Feature vectors of `dim` values each, frame after frame, in one flat buffer.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Features {
    pub dim: usize,
    pub data: Vec<f32>,
}

impl Features {
    /// No frames yet.
    pub fn new(dim: usize) -> Self {
        Self {
            dim,
            data: Vec::new(),
        }
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.data.len().checked_div(self.dim).unwrap_or(0)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Frame `i` (panics when `i >= len()`, like slice indexing; see [`Features::get`]).
    pub fn frame(&self, i: usize) -> &[f32] {
        &self.data[i * self.dim..(i + 1) * self.dim]
    }

    /// Frame `i`, or `None` past the end.
    pub fn get(&self, i: usize) -> Option<&[f32]> {
        (i < self.len()).then(|| self.frame(i))
    }

    /// All frames in order.
    pub fn frames(&self) -> impl ExactSizeIterator<Item = &[f32]> + '_ {
        self.data.chunks_exact(self.dim.max(1))
    }

    /// Appends the frames of `other` (same `dim`).
    pub fn append(&mut self, other: &Features) {
        debug_assert_eq!(self.dim, other.dim);
        self.data.extend_from_slice(&other.data);
    }

    /// Mean of each dimension over all frames (zeros when empty).
    pub fn mean(&self) -> Vec<f32> {
        let mut sum = vec![0f64; self.dim];
        for f in self.frames() {
            for (s, v) in sum.iter_mut().zip(f) {
                *s += f64::from(*v);
            }
        }
        let n = self.len().max(1) as f64;
        sum.into_iter().map(|s| (s / n) as f32).collect()
    }
}

/// Julius's front end for one set of analysis conditions. Cheap to clone (the FFT plan is
/// shared); `batch` takes `&self`, so one instance can serve several threads.
#[derive(Clone)]
pub struct Frontend {
    cond: AnalysisConditions,
    layout: Layout,
    analyzer: Analyzer,
}

impl std::fmt::Debug for Frontend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Frontend")
            .field("cond", &self.cond)
            .finish_non_exhaustive()
    }
}

impl Frontend {
    /// Checks the conditions and builds the tables. Only the MFCC base kind is supported
    /// (FBANK / MELSPEC give [`Error::Parameter`]); `_E _N _D _A _Z _0`, ENORMALISE, RAWENERGY,
    /// ZMEANSOURCE, USEPOWER and the cut-offs are. `vec_size` must match the kind.
    pub fn new(cond: &AnalysisConditions) -> Result<Self> {
        let k = &cond.kind;
        if k.base != ParamKind::MFCC {
            return Err(Error::Parameter(format!(
                "MFCC front end: parameter kind base {} is not MFCC ({})",
                k.base,
                ParamKind::MFCC
            )));
        }
        if k.accel && !k.delta {
            return Err(Error::Parameter(
                "MFCC front end: accelerations (_A) without deltas (_D)".into(),
            ));
        }
        if cond.cepstra == 0 {
            return Err(Error::Parameter("MFCC front end: 0 cepstra".into()));
        }
        if (k.delta && cond.delta_window == 0) || (k.accel && cond.accel_window == 0) {
            return Err(Error::Parameter(
                "MFCC front end: delta or acceleration window of 0 frames".into(),
            ));
        }
        if cond.enormal && !(cond.sil_floor.is_finite() && cond.escale.is_finite()) {
            return Err(Error::Parameter(format!(
                "MFCC front end: silence floor {} dB, energy scale {}",
                cond.sil_floor, cond.escale
            )));
        }
        let layout = Layout::new(k, cond.cepstra);
        if layout.veclen != cond.vec_size {
            return Err(Error::Parameter(format!(
                "MFCC front end: the parameter kind and {} cepstra give {} values per frame, the \
                 model says {}",
                cond.cepstra, layout.veclen, cond.vec_size
            )));
        }
        Ok(Self {
            cond: cond.clone(),
            layout,
            analyzer: Analyzer::new(cond)?,
        })
    }

    /// The same front end with vocal-tract-length normalisation by `warp` (the voice's formants
    /// relative to the model's average; 1 = none, see [`crate::am::vtln`]).
    pub fn with_warp(mut self, warp: f64) -> Result<Self> {
        self.analyzer = Analyzer::warped(&self.cond, warp)?;
        Ok(self)
    }

    pub fn conditions(&self) -> &AnalysisConditions {
        &self.cond
    }

    /// Values per output frame (`vec_size`).
    pub fn dim(&self) -> usize {
        self.layout.veclen
    }

    /// Frames Julius makes from `n` samples: `(n − window) / shift + 1`, none below a window.
    pub fn frame_count(&self, n: usize) -> usize {
        if n < self.cond.window {
            0
        } else {
            (n - self.cond.window) / self.cond.shift + 1
        }
    }

    /// Centre of frame `i` in seconds: frame `i` covers samples `[i·shift, i·shift + window)`.
    pub fn frame_centre_s(&self, i: usize) -> f64 {
        (i as f64 * self.cond.shift as f64 + self.cond.window as f64 / 2.0)
            / f64::from(self.cond.sample_rate)
    }

    /// Frame period in seconds.
    pub fn frame_period_s(&self) -> f64 {
        self.cond.shift as f64 / f64::from(self.cond.sample_rate)
    }

    /// The static vectors (`[c1..cN, c0?, E?]`, before energy normalisation, deltas and CMN).
    pub fn statics(&self, samples: &[f32]) -> Features {
        let b = self.layout.baselen;
        let frames = self.frame_count(samples.len());
        let mut out = Features {
            dim: b,
            data: vec![0.0; frames * b],
        };
        let mut s = self.analyzer.scratch();
        for (t, o) in out.data.chunks_exact_mut(b).enumerate() {
            let start = t * self.cond.shift;
            self.analyzer
                .compute(&samples[start..start + self.cond.window], o, &mut s);
        }
        out
    }

    /// The utterance's cepstral mean (c1..cN and c0 where present), the value batch CMN
    /// subtracts: a prior for [`FrontendStream::with_cmn_prior`] from a calibration recording.
    pub fn cepstral_mean(&self, samples: &[f32]) -> Vec<f32> {
        let mut m = self.statics(samples).mean();
        m.truncate(self.layout.cmn_dims());
        m
    }

    /// The whole utterance as Julius computes it for file input (`Wav2MFCC`): samples at the
    /// model's rate, nominally in [-1, 1]; non-finite samples count as 0. Fewer samples than one
    /// window give no frames.
    pub fn batch(&self, samples: &[f32]) -> Features {
        self.finish(self.statics(samples))
    }

    /// Static vectors fed block by block ([`StaticsBuilder::push`]): the same frames as
    /// [`statics`](Self::statics) of the whole signal, holding only a window of samples.
    pub fn statics_builder(&self) -> StaticsBuilder<'_> {
        StaticsBuilder {
            fe: self,
            held: Window::default(),
            out: Features::new(self.layout.baselen),
            scratch: self.analyzer.scratch(),
        }
    }

    /// The utterance steps of [`batch`](Self::batch) on its static vectors: energy
    /// normalisation, deltas and accelerations, assembly and cepstral mean normalisation.
    pub fn finish(&self, mut st: Features) -> Features {
        let l = self.layout;
        let b = l.baselen;
        let frames = st.len();
        if self.cond.enormal && l.energy && frames > 0 {
            let mut e: Vec<f32> = st.frames().map(|f| f[b - 1]).collect();
            normalise_log_energy(&mut e, self.cond.sil_floor, self.cond.escale);
            for (f, v) in st.data.chunks_exact_mut(b).zip(e) {
                f[b - 1] = v;
            }
        }
        let mut delta = Features {
            dim: b,
            data: vec![0.0; if l.delta { frames * b } else { 0 }],
        };
        if l.delta {
            for (t, o) in delta.data.chunks_exact_mut(b).enumerate() {
                regression(|i| st.frame(i), t, frames - 1, self.cond.delta_window, o);
            }
        }
        let mut accel = Features {
            dim: b,
            data: vec![0.0; if l.accel { frames * b } else { 0 }],
        };
        if l.accel {
            for (t, o) in accel.data.chunks_exact_mut(b).enumerate() {
                regression(|i| delta.frame(i), t, frames - 1, self.cond.accel_window, o);
            }
        }
        let mut out = Features {
            dim: l.veclen,
            data: Vec::with_capacity(frames * l.veclen),
        };
        for t in 0..frames {
            assemble(&l, st.frame(t), delta.get(t), accel.get(t), &mut out.data);
        }
        if l.cmn && frames > 0 {
            let mean = out.mean();
            let c = l.cmn_dims();
            for f in out.data.chunks_exact_mut(l.veclen) {
                for (v, m) in f[..c].iter_mut().zip(&mean) {
                    *v -= m;
                }
            }
        }
        out
    }

    /// A streaming twin with Julius's MAP-CMN (see [`FrontendStream`]).
    pub fn stream(&self) -> FrontendStream {
        FrontendStream::new(self.clone())
    }
}

/// Appends one output vector: statics (less the absolute power under `_N`), deltas, accelerations.
fn assemble(
    l: &Layout,
    st: &[f32],
    delta: Option<&[f32]>,
    accel: Option<&[f32]>,
    out: &mut Vec<f32>,
) {
    let keep = l.baselen - usize::from(l.absesup);
    out.extend_from_slice(&st[..keep]);
    if let Some(d) = delta {
        out.extend_from_slice(d);
    }
    if let Some(a) = accel {
        out.extend_from_slice(a);
    }
}

/// The model's features for `audio`: resampled to `cond.sample_rate` when the rates differ, then
/// [`Frontend::batch`].
pub fn features(cond: &AnalysisConditions, audio: &Audio) -> Result<Features> {
    let fe = Frontend::new(cond)?;
    if audio.sample_rate == cond.sample_rate {
        Ok(fe.batch(&audio.samples))
    } else {
        Ok(fe.batch(&audio.resampled(cond.sample_rate)?.samples))
    }
}

/// [`Frontend::statics`] block by block: each frame is computed once its window has arrived,
/// and samples no later frame reads are let go.
pub struct StaticsBuilder<'a> {
    fe: &'a Frontend,
    held: Window,
    out: Features,
    scratch: Scratch,
}

impl StaticsBuilder<'_> {
    /// Appends the next samples of the signal (any block size).
    pub fn push(&mut self, block: &[f32]) {
        let (window, shift) = (self.fe.cond.window, self.fe.cond.shift);
        let b = self.fe.layout.baselen;
        self.held.push(block);
        let held = self.held.span(self.held.end());
        while let Some(frame) = held.slice((self.out.len() * shift) as isize, window) {
            let n = self.out.data.len();
            self.out.data.resize(n + b, 0.0);
            self.fe
                .analyzer
                .compute(frame, &mut self.out.data[n..], &mut self.scratch);
        }
        self.held.forget_before(self.out.len() * shift);
    }

    /// The static vectors of everything pushed.
    pub fn finish(self) -> Features {
        self.out
    }
}

/// Frame levels for [`level_gain`], fed block by block: the RMS of every 400-sample frame
/// every 160 samples (one frame of everything when the signal is no longer than a frame).
#[derive(Default)]
pub struct LevelMeter {
    held: Window,
    /// Start of the next frame.
    next: usize,
    levels: Vec<f64>,
}

const LEVEL_WIN: usize = 400;
const LEVEL_HOP: usize = 160;

fn frame_rms(s: &[f32]) -> f64 {
    let e: f64 = s
        .iter()
        .filter(|v| v.is_finite())
        .map(|v| f64::from(*v) * f64::from(*v))
        .sum();
    (e / s.len().max(1) as f64).sqrt()
}

impl LevelMeter {
    /// Appends the next samples.
    pub fn push(&mut self, block: &[f32]) {
        self.held.push(block);
        let held = self.held.span(self.held.end());
        while let Some(frame) = held.slice(self.next as isize, LEVEL_WIN) {
            self.levels.push(frame_rms(frame));
            self.next += LEVEL_HOP;
        }
        // Until a first frame is complete nothing is let go: a signal no longer than a frame
        // is measured whole.
        self.held.forget_before(self.next);
    }

    /// The gain that brings the 95th-percentile frame to [`STANDARD_LEVEL_DBFS`] (1 for
    /// silent or empty input).
    pub fn gain(self) -> f32 {
        let end = self.held.end();
        let mut levels = if end <= LEVEL_WIN {
            vec![frame_rms(self.held.span(end).slice(0, end).unwrap_or(&[]))]
        } else {
            self.levels
        };
        levels.sort_by(f64::total_cmp);
        let p95 = levels[((levels.len() - 1) as f64 * 0.95).round() as usize];
        if p95.is_nan() || p95 <= 1e-9 {
            return 1.0;
        }
        let target = 10f64.powf(f64::from(STANDARD_LEVEL_DBFS) / 20.0);
        (target / p95) as f32
    }
}

/// The level [`level_gain`] brings loud frames to: −20 dBFS RMS.
pub const STANDARD_LEVEL_DBFS: f32 = -20.0;

/// A gain that brings the 95th-percentile frame RMS of `samples` (400-sample frames every 160
/// samples, or one frame when shorter) to [`STANDARD_LEVEL_DBFS`]. 1 for silent or empty input.
///
/// The front end is level-independent except where the filterbank's floor (ln 1 on the 16-bit
/// scale) bites, i.e. in very quiet frames; bringing the speech to a standard level first makes
/// that floor sit at the same place relative to the speech for every recording.
pub fn level_gain(samples: &[f32]) -> f32 {
    let mut m = LevelMeter::default();
    m.push(samples);
    m.gain()
}

#[cfg(test)]
mod tests;

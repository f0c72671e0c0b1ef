//! Formants per frame: LPC poles → candidates (frequency, bandwidth) → F1–F3 by the
//! [tracker](crate::tracker), plus loudness. The `formants` CSV.
//!
//! The analysis follows Praat's `Sound: To Formant (burg)` (see `shared/reference/praat-formant.md`):
//! resample to twice the ceiling, pre-emphasis from 50 Hz, a Gaussian window twice the effective
//! length, Burg LPC of order `2·n_formants`, polynomial roots with Newton polishing, roots outside
//! the unit circle reflected in, `F = |arg z|·fs/2π`, `B = −ln|z|·fs/π` (|z|, not Praat's
//! `norm(z)` = |z|²), and poles within 50 Hz of 0 or of the ceiling dropped. Unlike Praat, poles
//! wider than [`FormantOptions::max_bandwidth_hz`] are dropped too, the F1–F3 numbering comes from
//! a Viterbi tracker with a "missing" choice, and with [`FormantOptions::auto_ceiling`] the
//! ceiling is chosen per file from several candidates (FormantPath-style), the one whose tracks
//! are smoothest and narrowest.

use crate::audio::Audio;
use crate::frame::{extract, frame_centre, frame_count, gaussian_window, pre_emphasize};
use crate::lpc;
use crate::roots::roots_from;
use crate::tracker::{Candidate, TrackerOptions, track};
use crate::{Error, Result};
use realfft::num_complex::Complex64;
use std::io::{self, Write};

/// Which LPC method estimates the all-pole model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LpcMethod {
    /// Burg's method (Praat's).
    Burg,
    /// Autocorrelation + Levinson–Durbin: the default. With Praat's Gaussian window (side lobes
    /// below −120 dB) it gives the same coefficients as Burg to about 1e-5 (measured on the
    /// synthetic vowels; the formant medians agree to the hertz), at a fifth of the cost.
    #[default]
    Autocorrelation,
}

/// Settings of [`analyze_formants`]. `Default` is Praat's: 10 ms step, 25 ms window, 5500 Hz.
#[derive(Debug, Clone, PartialEq)]
pub struct FormantOptions {
    /// Time step between frames (s); frame `n` is centred at `(n + 0.5)·step_s`.
    pub step_s: f64,
    /// Effective window length (s); the Gaussian window is twice as long, as in Praat.
    pub window_s: f64,
    /// Formant ceiling (Hz): the audio is resampled to twice this. With `auto_ceiling` it is the
    /// middle of the candidates.
    pub max_formant_hz: f64,
    /// Number of formants below the ceiling; LPC order = round(2·n).
    pub n_formants: f64,
    /// Pre-emphasis corner (Hz).
    pub pre_emphasis_hz: f64,
    pub method: LpcMethod,
    /// Poles wider than this are not formant candidates (they model spectral tilt).
    pub max_bandwidth_hz: f64,
    /// Gaussian lag window (Hz) of the autocorrelation method (0 = none); see
    /// [`lpc::autocorrelation_lpc_lag`].
    pub lag_window_hz: f64,
    /// Frames quieter than this (dB below the file's loudest frame) have no formants.
    pub silence_db: f32,
    /// Choose the ceiling per file among `max_formant_hz·{0.82 … 1.18}`.
    pub auto_ceiling: bool,
    /// Costs of the F1–F3 tracker.
    pub tracker: TrackerOptions,
}

impl Default for FormantOptions {
    fn default() -> Self {
        Self {
            step_s: 0.01,
            window_s: 0.025,
            max_formant_hz: 5500.0,
            n_formants: 5.0,
            pre_emphasis_hz: 50.0,
            method: LpcMethod::Autocorrelation,
            max_bandwidth_hz: 1500.0,
            lag_window_hz: 0.0,
            silence_db: 45.0,
            auto_ceiling: false,
            tracker: TrackerOptions::default(),
        }
    }
}

impl FormantOptions {
    fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(Error::Parameter(m));
        if !(self.step_s.is_finite() && self.step_s >= 1e-4 && self.step_s <= 1.0) {
            return bad(format!(
                "formant step {} s is outside 0.0001..=1 s",
                self.step_s
            ));
        }
        if !(self.window_s.is_finite() && self.window_s >= 0.002 && self.window_s <= 0.5) {
            return bad(format!(
                "formant window {} s is outside 0.002..=0.5 s",
                self.window_s
            ));
        }
        if !(self.max_formant_hz.is_finite() && (1000.0..=20000.0).contains(&self.max_formant_hz)) {
            return bad(format!(
                "formant ceiling {} Hz is outside 1000..=20000 Hz",
                self.max_formant_hz
            ));
        }
        if !(self.n_formants.is_finite() && (1.0..=15.0).contains(&self.n_formants)) {
            return bad(format!(
                "number of formants {} is outside 1..=15",
                self.n_formants
            ));
        }
        Ok(())
    }

    fn order(&self) -> usize {
        (2.0 * self.n_formants).round() as usize
    }
}

/// F1–F3 of one frame (Hz) with their bandwidths, `None` where there is no estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FormantFrame {
    /// Frame centre (s).
    pub time: f64,
    pub f: [Option<f32>; 3],
    pub b: [Option<f32>; 3],
    /// RMS level of the window in dB re full scale (−120 for digital silence).
    pub loudness_db: f32,
}

/// Per-frame raw analysis at one ceiling: candidates and loudness.
pub(crate) struct RawFrames {
    pub candidates: Vec<Vec<Candidate>>,
    pub loudness_db: Vec<f32>,
}

/// Reusable LPC → candidates analyser for one sample rate and settings.
pub(crate) struct CandidateAnalyser {
    fs: f64,
    order: usize,
    method: LpcMethod,
    window: Vec<f64>,
    pre_emph_hz: f64,
    max_bw: f64,
    lag_window_hz: f64,
    ceiling: f64,
    buf: Vec<f64>,
    /// The previous frame's roots: the start of the next search.
    last_roots: Vec<Complex64>,
}

impl CandidateAnalyser {
    pub fn new(fs: f64, opts: &FormantOptions) -> Self {
        let order = opts.order();
        let n = ((2.0 * opts.window_s * fs).round() as usize).max(order + 2);
        Self {
            fs,
            order,
            method: opts.method,
            window: gaussian_window(n),
            pre_emph_hz: opts.pre_emphasis_hz,
            max_bw: opts.max_bandwidth_hz,
            lag_window_hz: opts.lag_window_hz,
            ceiling: fs / 2.0,
            buf: vec![0.0; n],
            last_roots: Vec::new(),
        }
    }

    /// Candidates of the frame centred at sample `centre` of `x` (sorted by frequency).
    pub fn candidates(&mut self, x: &[f32], centre: isize, out: &mut Vec<Candidate>) {
        out.clear();
        let n = self.window.len();
        let start = centre - (n / 2) as isize;
        extract(x, start, &mut self.buf);
        let prev = if start > 0 {
            f64::from(x[(start - 1) as usize])
        } else {
            0.0
        };
        pre_emphasize(&mut self.buf, prev, self.pre_emph_hz, self.fs);
        for (v, w) in self.buf.iter_mut().zip(&self.window) {
            *v *= w;
        }
        let model = match self.method {
            LpcMethod::Burg => lpc::burg(&self.buf, self.order),
            LpcMethod::Autocorrelation => {
                lpc::autocorrelation_lpc_lag(&self.buf, self.order, self.lag_window_hz, self.fs)
            }
        };
        let Some(model) = model else { return };
        let init = (!self.last_roots.is_empty()).then_some(self.last_roots.as_slice());
        let z = roots_from(&model.a, init);
        poles_to_candidates(&z, self.fs, 50.0, self.ceiling - 50.0, self.max_bw, out);
        self.last_roots = z;
    }
}

/// Formant candidates from the roots of an inverse filter at rate `fs`.
pub(crate) fn poles_to_candidates(
    roots: &[Complex64],
    fs: f64,
    fmin: f64,
    fmax: f64,
    max_bw: f64,
    out: &mut Vec<Candidate>,
) {
    for &z0 in roots {
        let mut z = z0;
        if z.im <= 0.0 {
            continue;
        }
        let r = z.norm();
        if r > 1.0 {
            z /= r * r; // 1/conj(z): same angle, radius 1/r
        }
        let f = z.im.atan2(z.re).abs() * fs / (2.0 * std::f64::consts::PI);
        let b = -z.norm().ln() * fs / std::f64::consts::PI;
        if f >= fmin && f <= fmax && b <= max_bw && b.is_finite() {
            out.push(Candidate { f, b });
        }
    }
    out.sort_by(|p, q| p.f.total_cmp(&q.f));
}

/// RMS level in dB of `len` samples centred at `centre`.
pub(crate) fn loudness_db(x: &[f32], centre: isize, len: usize) -> f32 {
    let start = (centre - (len / 2) as isize).max(0) as usize;
    let end = ((centre + (len - len / 2) as isize).max(0) as usize).min(x.len());
    if end <= start {
        return -120.0;
    }
    let ms: f64 = x[start..end]
        .iter()
        .map(|v| f64::from(*v).powi(2))
        .sum::<f64>()
        / len as f64;
    (10.0 * ms.max(1e-12).log10()).max(-120.0) as f32
}

fn raw_frames(audio: &Audio, opts: &FormantOptions, ceiling: f64) -> Result<RawFrames> {
    let fs_out = (2.0 * ceiling).round() as u32;
    let x = audio.resampled(fs_out)?;
    let fs = f64::from(fs_out);
    let n = frame_count(audio.duration_s(), opts.step_s);
    let mut an = CandidateAnalyser::new(fs, opts);
    let eff = ((opts.window_s * fs).round() as usize).max(1);
    let centre = |i: usize| (frame_centre(i, opts.step_s) * fs).round() as isize;
    let loud: Vec<f32> = (0..n)
        .map(|i| loudness_db(&x.samples, centre(i), eff))
        .collect();
    // The silence gate comes before the LPC, so silent frames cost nothing but their loudness.
    let max = loud.iter().copied().fold(-120.0f32, f32::max);
    let candidates = loud
        .iter()
        .enumerate()
        .map(|(i, &l)| {
            let mut cands = Vec::new();
            if !silent(l, max, opts.silence_db) {
                an.candidates(&x.samples, centre(i), &mut cands);
            }
            cands
        })
        .collect();
    Ok(RawFrames {
        candidates,
        loudness_db: loud,
    })
}

/// Whether a frame of loudness `l` is silence in a file whose loudest frame is `max` (dB).
fn silent(l: f32, max: f32, silence_db: f32) -> bool {
    l < max - silence_db || l <= -100.0
}

/// How unsteady and wide the tracks are at one ceiling (lower is better), over `frames`.
fn path_stress(tracks: &[[Option<Candidate>; 3]], voiced: &[bool]) -> f64 {
    let mut sum = 0.0;
    let mut n = 0.0;
    for t in 1..tracks.len() {
        if !(voiced[t] && voiced[t - 1]) {
            continue;
        }
        for (prev, cur) in tracks[t - 1].iter().zip(&tracks[t]) {
            match (prev, cur) {
                (Some(a), Some(b)) => {
                    sum += (b.f / a.f).log2().abs() * 10.0 + b.b / b.f;
                }
                _ => sum += 1.0,
            }
        }
        n += 1.0;
    }
    if n == 0.0 { f64::INFINITY } else { sum / n }
}

/// Stress, raw frames, tracks and ceiling of the best ceiling so far.
type Best = (f64, RawFrames, Vec<[Option<Candidate>; 3]>, f64);

/// Formant analysis of a whole signal: F1–F3 and bandwidths per frame, plus loudness.
///
/// Frames are centred at `(n + 0.5)·step_s`. Silent frames (see [`FormantOptions::silence_db`])
/// and frames without usable poles have empty formants; the function never fails on content
/// (all zeros, DC, clipping), only on invalid options.
pub fn analyze_formants(audio: &Audio, opts: &FormantOptions) -> Result<Vec<FormantFrame>> {
    analyze_formants_ceiling(audio, opts).map(|(f, _)| f)
}

/// [`analyze_formants`], also returning the ceiling used (the chosen one with `auto_ceiling`).
pub fn analyze_formants_ceiling(
    audio: &Audio,
    opts: &FormantOptions,
) -> Result<(Vec<FormantFrame>, f64)> {
    opts.validate()?;
    let ceilings: Vec<f64> = if opts.auto_ceiling {
        [0.82, 0.91, 1.0, 1.09, 1.18]
            .iter()
            .map(|k| (opts.max_formant_hz * k / 250.0).round() * 250.0)
            .collect()
    } else {
        vec![opts.max_formant_hz]
    };
    let mut best: Option<Best> = None;
    for &c in &ceilings {
        let raw = raw_frames(audio, opts, c)?;
        let tracks = track(&raw.candidates, &opts.tracker);
        let voiced: Vec<bool> = raw.candidates.iter().map(|c| !c.is_empty()).collect();
        let stress = if ceilings.len() > 1 {
            path_stress(&tracks, &voiced)
        } else {
            0.0
        };
        log::debug!("ceiling {c} Hz: stress {stress:.4}");
        if best.as_ref().is_none_or(|b| stress < b.0) {
            best = Some((stress, raw, tracks, c));
        }
    }
    let Some((_, raw, tracks, ceiling)) = best else {
        return Ok((Vec::new(), opts.max_formant_hz));
    };
    let frames = tracks
        .iter()
        .enumerate()
        .map(|(i, tr)| FormantFrame {
            time: frame_centre(i, opts.step_s),
            f: tr.map(|c| c.map(|c| c.f as f32)),
            b: tr.map(|c| c.map(|c| c.b as f32)),
            loudness_db: raw.loudness_db[i],
        })
        .collect();
    Ok((frames, ceiling))
}

/// Writes `time,f1,f2,f3,b1,b2,b3,loudness_db`, empty cells where there is no estimate.
pub fn write_formants_csv<W: Write>(frames: &[FormantFrame], mut w: W) -> io::Result<()> {
    writeln!(w, "time,f1,f2,f3,b1,b2,b3,loudness_db")?;
    for fr in frames {
        write!(w, "{:.6}", fr.time)?;
        for v in fr.f.iter().chain(fr.b.iter()) {
            match v {
                Some(x) => write!(w, ",{x:.1}")?,
                None => write!(w, ",")?,
            }
        }
        writeln!(w, ",{:.2}", fr.loudness_db)?;
    }
    Ok(())
}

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
//!
//! Speed (the `formants` command must be ≥ 20× Praat): the loudness and the silence gate come
//! first, on the input signal, so silent frames skip everything else; the resampling is a short
//! polyphase filter run only around the frames that pass the gate (`formant/polyphase.rs`); the
//! window's outer parts below 1e-3 are left out; the roots come from Bairstow's method
//! warm-started from the previous frame's quadratic factors ([`roots_warm`]); the tracker prunes
//! its Viterbi step exactly. Optional: [`FormantOptions::periodic_fit`] (DAP at the harmonics,
//! `formant/harmonic.rs`), which costs a pitch search per frame.

mod harmonic;
mod polyphase;

use crate::audio::Audio;
use crate::frame::{extract, frame_centre, frame_count, gaussian_window, pre_emphasize};
use crate::lpc;
use crate::roots::roots_warm;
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
    /// Resample with a short polyphase filter, only around the frames above the silence gate
    /// (see `formant/polyphase.rs`), instead of the general FFT resampler on the whole file.
    pub fast_resample: bool,
    /// Fit the all-pole model to the spectral envelope under the voice's harmonics rather than
    /// to the harmonics themselves (see `formant/harmonic.rs`): the period is measured per
    /// frame and the autocorrelation corrected for it. Autocorrelation method only.
    pub periodic_fit: bool,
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
            fast_resample: true,
            periodic_fit: false,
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
    /// RMS level of the effective window (`window_s`) of the input signal, in dB re full scale
    /// (−120 for digital silence).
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
    /// The kept part of the window (see [`WINDOW_FLOOR`]).
    window: Vec<f64>,
    /// Where `window` starts in the full window of `full_len` points.
    offset: usize,
    full_len: usize,
    pre_emph_hz: f64,
    max_bw: f64,
    lag_window_hz: f64,
    ceiling: f64,
    buf: Vec<f64>,
    /// The previous frame's quadratic factors: the start of the next root search.
    quads: Vec<(f64, f64)>,
    periodic: bool,
    /// The window's autocorrelation, normalised at lag 0, up to the longest period.
    window_acf: Vec<f64>,
    lag_range: (usize, usize),
}

impl CandidateAnalyser {
    pub fn new(fs: f64, opts: &FormantOptions) -> Self {
        let order = opts.order();
        let n = ((2.0 * opts.window_s * fs).round() as usize).max(order + 2);
        let full = gaussian_window(n);
        // Praat's window is 0 at its ends and below 1e-3 in its outer quarter: samples there
        // weigh less than 1e-6 in the autocorrelation, so they are left out (a quarter of the
        // work). `offset` is where the kept part starts in the full window.
        let keep_from = full
            .iter()
            .position(|w| *w >= WINDOW_FLOOR)
            .unwrap_or(0)
            .min(n.saturating_sub(order + 2) / 2);
        let window = full[keep_from..n - keep_from].to_vec();
        let n = window.len();
        Self {
            fs,
            order,
            method: opts.method,
            offset: keep_from,
            full_len: full.len(),
            window,
            pre_emph_hz: opts.pre_emphasis_hz,
            max_bw: opts.max_bandwidth_hz,
            lag_window_hz: opts.lag_window_hz,
            ceiling: fs / 2.0,
            buf: vec![0.0; n],
            quads: Vec::new(),
            periodic: opts.periodic_fit && opts.method == LpcMethod::Autocorrelation,
            window_acf: Vec::new(),
            lag_range: (
                ((fs / MAX_F0_HZ).floor() as usize).max(2),
                (fs / MIN_F0_HZ).ceil() as usize,
            ),
        }
        .with_window_acf()
    }

    fn with_window_acf(mut self) -> Self {
        if self.periodic {
            let w = &self.window;
            let r0: f64 = w.iter().map(|v| v * v).sum();
            self.window_acf = (0..=self.lag_range.1 + 2)
                .map(|k| {
                    if k >= w.len() {
                        return 0.0;
                    }
                    w[..w.len() - k]
                        .iter()
                        .zip(&w[k..])
                        .map(|(a, b)| a * b)
                        .sum::<f64>()
                        / r0
                })
                .collect();
        }
        self
    }

    /// The samples a frame centred at 0 reads: `lo..hi`.
    fn span(&self) -> (isize, isize) {
        let lo = self.offset as isize - (self.full_len / 2) as isize;
        (lo, lo + self.window.len() as isize)
    }

    /// Candidates of the frame centred at sample `centre` of `x` (sorted by frequency).
    pub fn candidates(&mut self, x: &[f32], centre: isize, out: &mut Vec<Candidate>) {
        out.clear();
        let start = centre - (self.full_len / 2) as isize + self.offset as isize;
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
            LpcMethod::Autocorrelation if self.periodic => {
                let mut r = lpc::autocorrelation(&self.buf, self.order);
                r[0] *= 1.0 + 1e-9;
                let (lo, hi) = self.lag_range;
                // The period from the prediction residual: whitened, its peaks stand out from
                // the formant ringing.
                let first = lpc::levinson(&r);
                let res: Vec<f64> = match &first {
                    Some(m) => (0..self.buf.len())
                        .map(|i| {
                            let mut e = self.buf[i];
                            for j in 1..m.a.len().min(i + 1) {
                                e += m.a[j] * self.buf[i - j];
                            }
                            e
                        })
                        .collect(),
                    None => self.buf.clone(),
                };
                match harmonic::period(&res, &self.window_acf, lo, hi) {
                    Some(t0) => harmonic::periodic_lpc(&r, t0, PERIODIC_ITERATIONS),
                    None => lpc::levinson(&r),
                }
            }
            LpcMethod::Autocorrelation => {
                lpc::autocorrelation_lpc_lag(&self.buf, self.order, self.lag_window_hz, self.fs)
            }
        };
        let Some(model) = model else { return };
        let z = roots_warm(&model.a, &mut self.quads);
        poles_to_candidates(&z, self.fs, 50.0, self.ceiling - 50.0, self.max_bw, out);
    }
}

/// Window values below this (relative to its peak of 1) are left out of the analysis.
const WINDOW_FLOOR: f64 = 1e-3;

/// Voice range searched for the period of a frame (Hz).
const MIN_F0_HZ: f64 = 70.0;
const MAX_F0_HZ: f64 = 500.0;
/// DAP iterations: the error hardly changes after five (measured on the synthetic vowels).
const PERIODIC_ITERATIONS: usize = 5;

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
    out.sort_unstable_by(|p, q| p.f.total_cmp(&q.f));
}

/// RMS levels in dB of `len` samples centred at each of `centres`.
pub(crate) fn loudness_db(x: &[f32], centres: impl Iterator<Item = isize>, len: usize) -> Vec<f32> {
    centres
        .map(|c| {
            let start = (c - (len / 2) as isize).clamp(0, x.len() as isize) as usize;
            let end = (c + (len - len / 2) as isize).clamp(0, x.len() as isize) as usize;
            if end <= start {
                return -120.0;
            }
            // Eight partial sums in f32 (fine for a level in dB), so it vectorises.
            let mut acc = [0.0f32; 8];
            let chunks = x[start..end].chunks_exact(8);
            let tail: f32 = chunks.remainder().iter().map(|v| v * v).sum();
            for ch in chunks {
                for l in 0..8 {
                    acc[l] += ch[l] * ch[l];
                }
            }
            let ms = f64::from(acc.iter().sum::<f32>() + tail) / len as f64;
            (10.0 * ms.max(1e-12).log10()).max(-120.0) as f32
        })
        .collect()
}

fn raw_frames(audio: &Audio, opts: &FormantOptions, ceiling: f64) -> Result<RawFrames> {
    let fs_out = (2.0 * ceiling).round() as u32;
    let fs = f64::from(fs_out);
    let fs_in = f64::from(audio.sample_rate);
    let n = frame_count(audio.duration_s(), opts.step_s);
    // Loudness on the input signal: it does not need the resampled one, so the gate can come
    // first and silent frames cost nothing but their loudness.
    let eff_in = ((opts.window_s * fs_in).round() as usize).max(1);
    let loud = loudness_db(
        &audio.samples,
        (0..n).map(|i| (frame_centre(i, opts.step_s) * fs_in).round() as isize),
        eff_in,
    );
    let max = loud.iter().copied().fold(-120.0f32, f32::max);
    let mut an = CandidateAnalyser::new(fs, opts);
    let centre = |i: usize| (frame_centre(i, opts.step_s) * fs).round() as isize;
    let poly = if opts.fast_resample && audio.sample_rate != fs_out {
        polyphase::Polyphase::new(audio.sample_rate, fs_out, audio.samples.len())
    } else {
        None
    };
    let mut candidates = Vec::with_capacity(n);
    if let Some(poly) = poly {
        let mut x = polyphase::LazyResampled::new(poly, &audio.samples);
        let (lo, hi) = an.span();
        for (i, &l) in loud.iter().enumerate() {
            let mut cands = Vec::new();
            if !silent(l, max, opts.silence_db) {
                let c = centre(i);
                x.ensure(c + lo - 1, c + hi + 1);
                an.candidates(&x.samples, c, &mut cands);
            }
            candidates.push(cands);
        }
    } else {
        let x = audio.resampled(fs_out)?;
        for (i, &l) in loud.iter().enumerate() {
            let mut cands = Vec::new();
            if !silent(l, max, opts.silence_db) {
                an.candidates(&x.samples, centre(i), &mut cands);
            }
            candidates.push(cands);
        }
    }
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

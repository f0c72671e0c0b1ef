//! Formants per frame: LPC poles → candidates (frequency, bandwidth) → F1–F3 by the
//! [tracker](crate::tracker), plus loudness. The `formants` CSV.
//!
//! The frame analysis follows Praat's `Sound: To Formant (burg)` (see
//! `shared/reference/praat-formant.md`) except for the fit itself: resample to twice the ceiling,
//! pre-emphasis from 50 Hz, LPC of order `2·n_formants`, polynomial roots, roots outside the unit
//! circle reflected in, `F = |arg z|·fs/2π`, `B = −ln|z|·fs/π` (|z|, not Praat's `norm(z)` =
//! |z|²), and poles within 50 Hz of 0 or of the ceiling dropped. The default fit is closed-phase
//! weighted prediction ([`LpcMethod::QuasiClosedPhase`], `formant/qcp.rs`): it leaves the voice
//! source out of the fit, which is what bends Praat's F1 at high f0 (measured on the synthetic
//! vowels, median |error| F1 / F2: Praat 18.0 / 23.1 Hz, this 0.2 / 0.3 Hz). Praat's Burg on a
//! Gaussian window, and autocorrelation LPC, remain as [`LpcMethod`]s. Unlike Praat, poles wider
//! than [`FormantOptions::max_bandwidth_hz`] are dropped, the F1–F3 numbering comes from a
//! Viterbi tracker with a "missing" choice, and with [`FormantOptions::auto_ceiling`] the ceiling
//! is chosen per file from several candidates (FormantPath-style), the one whose tracks are
//! smoothest and narrowest.
//!
//! Defaults: 5 formants below 5000 Hz. With the source out of the fit the ceiling no longer
//! needs Praat's headroom for women's voices (5500 Hz): on the synthetic vowels (male and female
//! tables, scale 0.85–1.2) 5000 Hz is as accurate and a tenth cheaper.
//!
//! Speed (the `formants` command must be ≥ 20× Praat): the loudness and the silence gate come
//! first, on the input signal, so silent frames skip everything else (`formant/gate.rs`); the
//! resampling is a short polyphase filter run only around the frames that pass the gate
//! (`formant/polyphase.rs`, driven by `formant/frames.rs`); the roots come from Bairstow's
//! method warm-started from the previous frame's quadratic factors ([`roots_warm`]); the tracker
//! runs a beam-pruned Viterbi step.
//!
//! Memory: the analysis reads its signal through a `Span` (`formant/span.rs`), the whole of it for
//! audio in memory or a sliding stretch of it, so [`analyze_formants_file`] reads a file block
//! by block, twice (the gate needs the loudest frame before any frame is analysed), holding a
//! few frames of audio whatever the file's length: 300 s of 16 kHz speech take 11 MB where
//! reading the file whole took 37 MB. Both give the same frames, bit for bit
//! (`tests/formants_file.rs`).

mod frames;
mod gate;
mod polyphase;
mod qcp;
pub(crate) mod span;

use crate::audio::{Audio, AudioReader, audio_err};
use crate::frame::{frame_centre, gaussian_window, pre_emphasize};
use crate::lpc;
use crate::roots::roots_warm;
use crate::tracker::{Candidate, TrackerOptions, track};
use crate::{Error, Result};
use frames::{CeilingFrames, analysis_rate};
use gate::{Gate, GateBuilder};
use realfft::num_complex::Complex64;
use span::{Span, Window};
use std::io::{self, Write};
use std::path::Path;

/// Which LPC method estimates the all-pole model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LpcMethod {
    /// Burg's method (Praat's).
    Burg,
    /// Autocorrelation + Levinson–Durbin. With Praat's Gaussian window (side lobes below
    /// −120 dB) it gives the same coefficients as Burg to about 1e-5 (measured on the synthetic
    /// vowels; the formant medians agree to the hertz), at a fifth of the cost.
    Autocorrelation,
    /// Closed-phase weighted prediction (`formant/qcp.rs`): the default. The prediction error
    /// only counts where the tract rings freely after each glottal closure, so the source
    /// (tilt, harmonics) hardly bends the formants. Rectangular frames of `window_s` (not
    /// doubled); frames without glottal pulses fall back to autocorrelation LPC.
    #[default]
    QuasiClosedPhase,
}

/// Settings of [`analyze_formants`]. `Default`: 10 ms step, 25 ms window and 50 Hz
/// pre-emphasis (Praat's), 5 formants below 5000 Hz, closed-phase weighted prediction.
#[derive(Debug, Clone, PartialEq)]
pub struct FormantOptions {
    /// Time step between frames (s); frame `n` is centred at `(n + 0.5)·step_s`.
    pub step_s: f64,
    /// Effective window length (s). Burg and autocorrelation use Praat's Gaussian window, twice
    /// as long; the closed-phase method a rectangular frame of this length.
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
}

impl Default for FormantOptions {
    fn default() -> Self {
        Self {
            step_s: 0.01,
            window_s: 0.025,
            max_formant_hz: 5000.0,
            n_formants: 5.0,
            pre_emphasis_hz: 50.0,
            method: LpcMethod::QuasiClosedPhase,
            max_bandwidth_hz: 1500.0,
            lag_window_hz: 0.0,
            silence_db: 45.0,
            auto_ceiling: false,
            tracker: TrackerOptions::default(),
            fast_resample: true,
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

/// Reusable LPC → candidates analyser for one sample rate and settings.
pub(crate) struct CandidateAnalyser {
    fs: f64,
    pub(super) order: usize,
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
    /// Samples before the window the method reads (the QCP covariance's history).
    history: usize,
    /// The signal's mean, taken out before the closed-phase fit (see [`Self::with_dc`]).
    dc: f32,
    /// The pre-emphasis filter's coefficient, `exp(−2π·pre_emph_hz/fs)`.
    pre_emph_alpha: f64,
    qcp: Option<qcp::Qcp>,
    buf: Vec<f64>,
    /// The previous frame's quadratic factors: the start of the next root search.
    quads: Vec<(f64, f64)>,
}

impl CandidateAnalyser {
    pub fn new(fs: f64, opts: &FormantOptions) -> Self {
        let order = opts.order();
        let qcp = opts.method == LpcMethod::QuasiClosedPhase;
        let (window, offset, full_len, history) = if qcp {
            // Rectangular frames of the effective length, `order` samples of history before.
            let n = ((opts.window_s * fs).round() as usize).max(order + 2);
            (vec![1.0; n], 0, n, order)
        } else {
            let n = ((2.0 * opts.window_s * fs).round() as usize).max(order + 2);
            let full = gaussian_window(n);
            // Praat's window is 0 at its ends and below 1e-3 in its outer quarter: samples
            // there weigh less than 1e-6 in the autocorrelation, so they are left out (a
            // quarter of the work). `offset` is where the kept part starts in the full window.
            let keep_from = full
                .iter()
                .position(|w| *w >= WINDOW_FLOOR)
                .unwrap_or(0)
                .min(n.saturating_sub(order + 2) / 2);
            (full[keep_from..n - keep_from].to_vec(), keep_from, n, 0)
        };
        let n = window.len();
        Self {
            fs,
            order,
            method: opts.method,
            offset,
            full_len,
            window,
            history,
            dc: 0.0,
            pre_emph_alpha: (-2.0 * std::f64::consts::PI * opts.pre_emphasis_hz / fs).exp(),
            qcp: qcp.then(|| qcp::Qcp::new(fs, n, order)),
            pre_emph_hz: opts.pre_emphasis_hz,
            max_bw: opts.max_bandwidth_hz,
            lag_window_hz: opts.lag_window_hz,
            ceiling: fs / 2.0,
            buf: vec![0.0; n + history],
            quads: Vec::new(),
        }
    }

    /// Takes `dc` (the signal's mean) out of the samples before the closed-phase fit. The fit
    /// runs on short stretches of each cycle, where a constant offset acts like a strong
    /// low-frequency component: a DC offset of 0.4 moved F1 of a synthetic /u/ by 20–50 Hz.
    /// (The Burg and autocorrelation paths keep Praat's behaviour: pre-emphasis only.)
    pub fn with_dc(mut self, dc: f32) -> Self {
        self.dc = dc;
        self
    }

    /// The samples a frame centred at 0 reads: `lo..hi`.
    pub(super) fn span(&self) -> (isize, isize) {
        let lo = self.offset as isize - (self.full_len / 2) as isize - self.history as isize;
        (lo, lo + self.buf.len() as isize)
    }

    /// Candidates of the frame centred at sample `centre` of `x` (sorted by frequency).
    pub fn candidates(&mut self, x: Span, centre: isize, out: &mut Vec<Candidate>) {
        out.clear();
        let start =
            centre - (self.full_len / 2) as isize + self.offset as isize - self.history as isize;
        let z = if let Some(q) = self.qcp.as_mut() {
            // The closed-phase analyser keeps the pre-emphasised signal itself.
            let Some(a) = q.lpc(x, start, self.pre_emph_alpha, self.dc) else {
                return;
            };
            roots_warm(a, &mut self.quads)
        } else {
            x.extract(start, &mut self.buf);
            let prev = f64::from(x.at(start - 1));
            pre_emphasize(&mut self.buf, prev, self.pre_emph_hz, self.fs);
            let Some(model) = self.windowed_lpc() else {
                return;
            };
            roots_warm(&model.a, &mut self.quads)
        };
        poles_to_candidates(&z, self.fs, 50.0, self.ceiling - 50.0, self.max_bw, out);
    }

    /// Burg or autocorrelation LPC of the frame in `buf`, windowed here.
    fn windowed_lpc(&mut self) -> Option<lpc::Lpc> {
        for (v, w) in self.buf.iter_mut().zip(&self.window) {
            *v *= w;
        }
        match self.method {
            LpcMethod::Burg => lpc::burg(&self.buf, self.order),
            LpcMethod::Autocorrelation | LpcMethod::QuasiClosedPhase => {
                lpc::autocorrelation_lpc_lag(&self.buf, self.order, self.lag_window_hz, self.fs)
            }
        }
    }
}

/// Window values below this (relative to its peak of 1) are left out of the analysis.
const WINDOW_FLOOR: f64 = 1e-3;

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
        let mut r2 = z.norm_sqr();
        if r2 > 1.0 {
            z /= r2; // 1/conj(z): same angle, radius 1/r
            r2 = z.norm_sqr();
        }
        let f = z.im.atan2(z.re).abs() * fs / (2.0 * std::f64::consts::PI);
        // ln|z| = ½·ln|z|², without the square root.
        let b = -0.5 * r2.ln() * fs / std::f64::consts::PI;
        if f >= fmin && f <= fmax && b <= max_bw && b.is_finite() {
            out.push(Candidate { f, b });
        }
    }
    out.sort_unstable_by(|p, q| p.f.total_cmp(&q.f));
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
type Best = (f64, Vec<[Option<Candidate>; 3]>, f64);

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
    let x = Span::whole(&audio.samples);
    let mut gate = GateBuilder::new(audio.sample_rate, opts);
    gate.advance(x, true);
    let gate = gate.finish();
    let mut runs = Vec::new();
    for c in ceilings(opts) {
        let run = match CeilingFrames::new(audio.sample_rate, x.len, opts, &gate, c) {
            Some(mut run) => {
                run.advance(x, &gate, true);
                run
            }
            None => {
                let y = audio.resampled(analysis_rate(c))?;
                let mut run = CeilingFrames::over_resampled(y.samples.len(), opts, &gate, c);
                run.advance(Span::whole(&y.samples), &gate, true);
                run
            }
        };
        runs.push(run);
    }
    Ok(best_ceiling(runs, &gate, opts))
}

/// [`analyze_formants`] of an audio file, read block by block: once for the gate, once for
/// the analysis, so memory stays a few frames of audio (plus the frames' results) whatever the
/// file's length. The frames are those of [`read_audio`](crate::audio::read_audio) and
/// [`analyze_formants`], bit for bit. (Rates the polyphase filter does not take are read whole
/// and resampled at once, as [`analyze_formants`] does.)
pub fn analyze_formants_file(path: &Path, opts: &FormantOptions) -> Result<Vec<FormantFrame>> {
    opts.validate()?;
    let mut reader = AudioReader::open(path)?;
    let rate = reader.sample_rate();
    let mut gate = GateBuilder::new(rate, opts);
    let mut x = Window::default();
    while x.append_with(|buf| reader.read_into(BLOCK, buf))? > 0 {
        gate.advance(x.span(x.end()), false);
        x.forget_before(gate.needs_from());
    }
    let len = x.end();
    if len == 0 {
        return Err(audio_err(path, "contains no audio samples"));
    }
    gate.advance(x.span(len), true);
    let gate = gate.finish();
    let runs: Option<Vec<_>> = ceilings(opts)
        .into_iter()
        .map(|c| CeilingFrames::new(rate, len, opts, &gate, c))
        .collect();
    let Some(mut runs) = runs else {
        return analyze_formants(&crate::audio::read_audio(path)?, opts);
    };
    let mut reader = AudioReader::open(path)?;
    let mut x = Window::default();
    while x.append_with(|buf| reader.read_into(BLOCK, buf))? > 0 {
        if x.end() > len {
            break;
        }
        for run in &mut runs {
            run.advance(x.span(len), &gate, false);
        }
        x.forget_before(
            runs.iter()
                .map(CeilingFrames::needs_from)
                .min()
                .unwrap_or(0),
        );
    }
    if x.end() != len {
        return Err(audio_err(
            path,
            "changed while it was being read (its length differs between two reads)",
        ));
    }
    for run in &mut runs {
        run.advance(x.span(len), &gate, true);
    }
    Ok(best_ceiling(runs, &gate, opts).0)
}

/// Samples per block read from a file.
const BLOCK: usize = 1 << 13;

/// The ceilings tried: the one set, or `max_formant_hz·{0.82 … 1.18}` with `auto_ceiling`.
fn ceilings(opts: &FormantOptions) -> Vec<f64> {
    if opts.auto_ceiling {
        [0.82, 0.91, 1.0, 1.09, 1.18]
            .iter()
            .map(|k| (opts.max_formant_hz * k / 250.0).round() * 250.0)
            .collect()
    } else {
        vec![opts.max_formant_hz]
    }
}

/// Tracks each ceiling's candidates and keeps the steadiest tracks: the frames and the ceiling.
fn best_ceiling(
    runs: Vec<CeilingFrames>,
    gate: &Gate,
    opts: &FormantOptions,
) -> (Vec<FormantFrame>, f64) {
    let several = runs.len() > 1;
    let mut best: Option<Best> = None;
    for run in runs {
        let tracks = track(&run.candidates, &opts.tracker);
        let voiced: Vec<bool> = run
            .candidates
            .iter()
            .map(|c| !c.as_ref().is_empty())
            .collect();
        let stress = if several {
            path_stress(&tracks, &voiced)
        } else {
            0.0
        };
        log::debug!("ceiling {} Hz: stress {stress:.4}", run.ceiling);
        if best.as_ref().is_none_or(|b| stress < b.0) {
            best = Some((stress, tracks, run.ceiling));
        }
    }
    let Some((_, tracks, ceiling)) = best else {
        return (Vec::new(), opts.max_formant_hz);
    };
    let frames = tracks
        .iter()
        .enumerate()
        .map(|(i, tr)| FormantFrame {
            time: frame_centre(i, opts.step_s),
            f: tr.map(|c| c.map(|c| c.f as f32)),
            b: tr.map(|c| c.map(|c| c.b as f32)),
            loudness_db: gate.loudness_db[i],
        })
        .collect();
    (frames, ceiling)
}

/// Writes `time,f1,f2,f3,b1,b2,b3,loudness_db`, empty cells where there is no estimate.
pub fn write_formants_csv<W: Write>(frames: &[FormantFrame], mut w: W) -> io::Result<()> {
    writeln!(w, "time,f1,f2,f3,b1,b2,b3,loudness_db")?;
    // One line at a time into a buffer, with the fixed-point formatter below: float
    // formatting was a third of the `formants` command's time.
    let mut line = Vec::with_capacity(80);
    for fr in frames {
        line.clear();
        push_fixed(&mut line, fr.time, 6);
        for v in fr.f.iter().chain(fr.b.iter()) {
            line.push(b',');
            if let Some(x) = v {
                push_fixed(&mut line, f64::from(*x), 1);
            }
        }
        line.push(b',');
        push_fixed(&mut line, f64::from(fr.loudness_db), 2);
        line.push(b'\n');
        w.write_all(&line)?;
    }
    Ok(())
}

/// Appends `x` with `decimals` digits after the point, rounded half to even like `{:.N}`
/// (exactly so for `f32` values at 1 or 2 decimals: `x·10ⁿ` is exact in `f64`).
fn push_fixed(out: &mut Vec<u8>, x: f64, decimals: u32) {
    /// 2⁵²: below it, adding it and taking it away again leaves the nearest integer, ties to
    /// even (IEEE round to nearest), without a call to `rint`.
    const TWO_52: f64 = 4_503_599_627_370_496.0;
    let scale = 10u64.pow(decimals);
    let a = (x * scale as f64).abs();
    if a.is_nan() || a >= TWO_52 {
        let _ = write!(out, "{x:.prec$}", prec = decimals as usize);
        return;
    }
    let v = ((a + TWO_52) - TWO_52) as u64;
    // Digits by hand, from the right (`write!` with floats was a third of the CSV's time).
    let (mut int, mut frac) = (v / scale, v % scale);
    let mut digits = [0u8; 24];
    let mut k = digits.len();
    for _ in 0..decimals {
        k -= 1;
        digits[k] = b'0' + (frac % 10) as u8;
        frac /= 10;
    }
    if decimals > 0 {
        k -= 1;
        digits[k] = b'.';
    }
    loop {
        k -= 1;
        digits[k] = b'0' + (int % 10) as u8;
        int /= 10;
        if int == 0 {
            break;
        }
    }
    if x.is_sign_negative() {
        k -= 1;
        digits[k] = b'-';
    }
    out.extend_from_slice(&digits[k..]);
}

#[cfg(test)]
mod tests {
    use super::push_fixed;

    #[test]
    fn fixed_point_text_is_what_format_writes() {
        // What the CSV holds: f32 formants, bandwidths and levels at 1 and 2 decimals, frame
        // centres (seconds, f64) at 6.
        let mut cells: Vec<f64> = [0.0f32, -0.0, 0.004, -0.004, 0.5, 1.25, 12345.678, -98.765]
            .map(f64::from)
            .to_vec();
        let mut x = 0.123_456_7f64;
        for _ in 0..20_000 {
            x = (x * 9301.0 + 49297.0) % 233_280.0;
            cells.push(f64::from((x / 233_280.0 * 8000.0 - 120.0) as f32));
        }
        let times = (0..100_000).map(|i| (i as f64 + 0.5) * 0.01);
        let cases = cells
            .iter()
            .flat_map(|&v| [(v, 0), (v, 1), (v, 2)])
            .chain(times.map(|t| (t, 6)));
        for (v, decimals) in cases {
            let mut out = Vec::new();
            push_fixed(&mut out, v, decimals);
            let want = format!("{v:.prec$}", prec = decimals as usize);
            assert_eq!(
                String::from_utf8(out).as_deref(),
                Ok(want.as_str()),
                "{v} at {decimals}"
            );
        }
    }
}

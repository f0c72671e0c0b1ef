//! Late reverberation taken out before the acoustic model's front end: weighted prediction
//! error (WPE; Nakatani, Yoshioka, Kinoshita, Miyoshi & Juang 2010), one iteration, in the
//! short-time Fourier domain.
//!
//! In a room, each frequency bin of a frame holds the direct sound plus a decaying sum of what
//! came before. WPE predicts that late part from the frames [`DELAY`] to
//! `DELAY + TAPS − 1` back (32–96 ms: past the speech's own short-term correlation) with one
//! complex filter per bin, fitted over the whole recording to the least squares of the
//! prediction error weighted by the inverse power of the frame (so that the loud direct sound
//! does not dominate the fit and the error comes out sparse, speech-like), and subtracts the
//! prediction. Early reflections (within [`DELAY`] frames) are left: like the microphone's
//! response, cepstral mean normalisation takes them.
//!
//! Two passes, each streaming: [`Estimator`] accumulates per bin the weighted correlations and
//! solves the filters ([`Filters`]); [`Dereverberator`] applies them frame by frame and
//! resynthesises by overlap-add (square-root Hann windows at half overlap, so unchanged spectra
//! give back the input, to rounding). Memory is a few frames whatever the length, and the
//! output, fed block by block, is that of the whole signal at once, to the bit.
//!
//! Measured (`scripts/degrade.py`, phone loop, no calibration; the closing notes of issue 10):
//! a tail of 50 ms time constant 10 dB under the direct sound takes the corpus's closures from
//! 92 % to 70 % and a real man's (pdaa) from 95 % to 79 %; this brings them back to 76 % and
//! 85 % (5 dB under: 64 → 64 % and 63 → 71 %). On dry recordings the closures gain 1–3 points
//! but the right vowels move by up to 0.3 points (1.7 on three crowd recordings), and a line
//! 20 dB quieter moves 1.1 points from the line as recorded against 0.6 without: off by
//! default ([`crate::pipeline::AnalyzeOptions`]'s `dereverb`, `--dereverb`).

use realfft::num_complex::Complex64;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use std::collections::VecDeque;
use std::sync::Arc;

/// Frame length (s), rounded up to a power of two in samples (512 at 16 kHz); the hop is half.
const FRAME_S: f64 = 0.032;
/// The nearest past frame the prediction uses (frames of hop, 16 ms each at 16 kHz).
pub const DELAY: usize = 2;
/// Past frames per prediction.
pub const TAPS: usize = 5;
/// Least power (per bin, on the −1..1 scale of the levelled signal, whose loud frames sit at
/// −20 dBFS: about 2.6 per bin) a frame's weight divides by: 64 dB under the speech, near the
/// front end's own floor (one 16-bit step). Lower, the frames where speech gives way to a
/// faint pause weigh as much as the whole rest together, and how faint depends on the
/// recording's level and noise (1e-10: a line peaking at −40 dBFS loses 2.1 points of right
/// vowels against 1.7 here); from 1e-4 up the fit leans on the loud frames and the corpus's
/// right vowels fall (1e-3: −1 point).
const POWER_FLOOR: f64 = 1e-6;

/// The short-time spectra of a signal pushed block by block: frames of `n` samples every
/// `n / 2`, the first starting half a frame before the signal (so every sample lies in two).
struct Stft {
    n: usize,
    window: Vec<f64>,
    fft: Arc<dyn RealToComplex<f64>>,
    /// Samples from the start of the next frame on (the first half frame: zeros).
    held: Vec<f32>,
    frame: Vec<f64>,
    spectrum: Vec<Complex64>,
    scratch: Vec<Complex64>,
}

impl Stft {
    fn new(rate: u32) -> Self {
        Self::with_len(
            ((FRAME_S * f64::from(rate)).ceil() as usize)
                .next_power_of_two()
                .max(16),
        )
    }

    fn with_len(n: usize) -> Self {
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
        // Square-root periodic Hann: its square, at half overlap, sums to one.
        let window = (0..n)
            .map(|i| (0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos()).sqrt())
            .collect();
        Self {
            n,
            window,
            held: vec![0.0; n / 2],
            frame: vec![0.0; n],
            spectrum: fft.make_output_vec(),
            scratch: fft.make_scratch_vec(),
            fft,
        }
    }

    fn hop(&self) -> usize {
        self.n / 2
    }

    /// Appends `x` and calls `each` with the spectrum of every frame it completes.
    fn push(&mut self, x: &[f32], mut each: impl FnMut(&[Complex64])) {
        self.held.extend_from_slice(x);
        let hop = self.hop();
        let mut start = 0;
        while start + self.n <= self.held.len() {
            for ((d, s), w) in self
                .frame
                .iter_mut()
                .zip(&self.held[start..start + self.n])
                .zip(&self.window)
            {
                *d = if s.is_finite() {
                    f64::from(*s) * w
                } else {
                    0.0
                };
            }
            // Buffers from this plan: the transform cannot fail.
            let _ = self.fft.process_with_scratch(
                &mut self.frame,
                &mut self.spectrum,
                &mut self.scratch,
            );
            each(&self.spectrum);
            start += hop;
        }
        self.held.drain(..start);
    }

    /// The frames still to come, the signal padded with zeros: every sample then lies in two.
    fn finish(&mut self, each: impl FnMut(&[Complex64])) {
        let pad = vec![0.0; self.n];
        self.push(&pad, each);
    }
}

/// The observed spectra of the last `DELAY + TAPS − 1` frames, newest first (zeros before the
/// signal), and the taps of the current frame's prediction.
struct History {
    past: VecDeque<Vec<Complex64>>,
}

impl History {
    fn new(bins: usize) -> Self {
        Self {
            past: (0..DELAY + TAPS - 1)
                .map(|_| vec![Complex64::default(); bins])
                .collect(),
        }
    }

    /// Tap `k` of bin `f`: the spectrum `DELAY + k` frames back.
    fn tap(&self, k: usize, f: usize) -> Complex64 {
        self.past[DELAY + k - 1][f]
    }

    fn push(&mut self, spectrum: &[Complex64]) {
        if let Some(mut oldest) = self.past.pop_back() {
            oldest.copy_from_slice(spectrum);
            self.past.push_front(oldest);
        }
    }
}

/// First pass: the weighted correlations of every bin, then the filters.
pub struct Estimator {
    stft: Stft,
    history: History,
    /// Per bin, `R[i][j] = Σ conj(a_i)·a_j / λ` (row-major `TAPS × TAPS`) and
    /// `p[i] = Σ conj(a_i)·x / λ`: `a` the taps, `x` the frame's value, `λ` its power.
    r: Vec<[Complex64; TAPS * TAPS]>,
    p: Vec<[Complex64; TAPS]>,
}

impl Estimator {
    /// For a signal at `rate` Hz.
    pub fn new(rate: u32) -> Self {
        let stft = Stft::new(rate);
        let bins = stft.n / 2 + 1;
        Self {
            history: History::new(bins),
            stft,
            r: vec![[Complex64::default(); TAPS * TAPS]; bins],
            p: vec![[Complex64::default(); TAPS]; bins],
        }
    }

    /// The next block of the signal.
    pub fn push(&mut self, x: &[f32]) {
        let Self {
            stft,
            history,
            r,
            p,
        } = self;
        stft.push(x, |s| accumulate(history, r, p, s));
    }

    /// The filters that predict each bin's late reverberation from its past frames.
    pub fn finish(self) -> Filters {
        let Self {
            mut stft,
            mut history,
            mut r,
            mut p,
        } = self;
        stft.finish(|s| accumulate(&mut history, &mut r, &mut p, s));
        let g = r
            .iter()
            .zip(&p)
            .map(|(r, p)| solve(r, p).unwrap_or([Complex64::default(); TAPS]))
            .collect();
        Filters { n: stft.n, g }
    }
}

fn accumulate(
    history: &mut History,
    r: &mut [[Complex64; TAPS * TAPS]],
    p: &mut [[Complex64; TAPS]],
    s: &[Complex64],
) {
    for (f, (x, (rf, pf))) in s.iter().zip(r.iter_mut().zip(p.iter_mut())).enumerate() {
        let w = 1.0 / x.norm_sqr().max(POWER_FLOOR);
        let a: [Complex64; TAPS] = std::array::from_fn(|k| history.tap(k, f));
        if a.iter().all(|v| *v == Complex64::default()) {
            continue;
        }
        for i in 0..TAPS {
            let ci = a[i].conj() * w;
            pf[i] += ci * x;
            for j in 0..TAPS {
                rf[i * TAPS + j] += ci * a[j];
            }
        }
    }
    history.push(s);
}

/// `(R + εI)·g = p` by Gaussian elimination with partial pivoting (`ε` a millionth of the
/// mean diagonal); `None` when `R` is empty or the result is not finite.
fn solve(r: &[Complex64; TAPS * TAPS], p: &[Complex64; TAPS]) -> Option<[Complex64; TAPS]> {
    let trace: f64 = (0..TAPS).map(|i| r[i * TAPS + i].re).sum();
    if !(trace.is_finite() && trace > 0.0) {
        return None;
    }
    let mut m = *r;
    let mut b = *p;
    for i in 0..TAPS {
        m[i * TAPS + i] += 1e-6 * trace / TAPS as f64;
    }
    for c in 0..TAPS {
        let pivot =
            (c..TAPS).max_by(|&x, &y| m[x * TAPS + c].norm().total_cmp(&m[y * TAPS + c].norm()))?;
        if m[pivot * TAPS + c].norm() == 0.0 {
            return None;
        }
        if pivot != c {
            for j in 0..TAPS {
                m.swap(pivot * TAPS + j, c * TAPS + j);
            }
            b.swap(pivot, c);
        }
        let d = m[c * TAPS + c];
        for row in c + 1..TAPS {
            let k = m[row * TAPS + c] / d;
            for j in c..TAPS {
                let v = m[c * TAPS + j];
                m[row * TAPS + j] -= k * v;
            }
            let v = b[c];
            b[row] -= k * v;
        }
    }
    let mut g = [Complex64::default(); TAPS];
    for c in (0..TAPS).rev() {
        let mut acc = b[c];
        for j in c + 1..TAPS {
            acc -= m[c * TAPS + j] * g[j];
        }
        g[c] = acc / m[c * TAPS + c];
    }
    g.iter().all(|v| v.is_finite()).then_some(g)
}

/// Both passes over a signal at `rate` Hz held whole: what [`Estimator`] and
/// [`Filters::stream`] give block by block.
pub fn dereverberate(x: &[f32], rate: u32) -> Vec<f32> {
    let mut room = Estimator::new(rate);
    room.push(x);
    room.finish().apply(x)
}

/// One complex filter of [`TAPS`] per frequency bin, for frames of `n` samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Filters {
    n: usize,
    g: Vec<[Complex64; TAPS]>,
}

impl Filters {
    /// A dereverberator for the same signal (or one like it), fed block by block.
    pub fn stream(&self) -> Dereverberator<'_> {
        let stft = Stft::with_len(self.n);
        let bins = self.n / 2 + 1;
        let inverse = RealFftPlanner::<f64>::new().plan_fft_inverse(self.n);
        Dereverberator {
            filters: self,
            history: History::new(bins),
            out: vec![0.0; self.n],
            corrected: inverse.make_input_vec(),
            time: inverse.make_output_vec(),
            scratch: inverse.make_scratch_vec(),
            inverse,
            stft,
            skip: self.n / 2,
            pushed: 0,
            emitted: 0,
        }
    }

    /// The whole signal at once (what [`Self::stream`] gives block by block).
    pub fn apply(&self, x: &[f32]) -> Vec<f32> {
        let mut d = self.stream();
        let mut y = d.push(x);
        y.extend(d.finish());
        y
    }
}

/// Second pass: each frame less its predicted late part, overlap-added back to samples.
pub struct Dereverberator<'a> {
    filters: &'a Filters,
    stft: Stft,
    history: History,
    inverse: Arc<dyn ComplexToReal<f64>>,
    corrected: Vec<Complex64>,
    time: Vec<f64>,
    scratch: Vec<Complex64>,
    /// Overlap-add accumulator for the current frame's span.
    out: Vec<f64>,
    /// Samples of the padding still to drop from the front of the output.
    skip: usize,
    pushed: usize,
    emitted: usize,
}

impl Dereverberator<'_> {
    /// The next block in; out, the samples that are complete (the output lags the input by
    /// less than a frame).
    pub fn push(&mut self, x: &[f32]) -> Vec<f32> {
        self.pushed += x.len();
        let y = self.run(x);
        self.keep(y)
    }

    /// The rest, up to the length of the input.
    pub fn finish(mut self) -> Vec<f32> {
        let pad = vec![0.0f32; self.stft.n];
        let y = self.run(&pad);
        self.keep(y)
    }

    /// Frames completed by `x`, their samples out.
    fn run(&mut self, x: &[f32]) -> Vec<f32> {
        let mut y = Vec::with_capacity(x.len() + self.stft.n);
        let Self {
            filters,
            stft,
            history,
            inverse,
            corrected,
            time,
            scratch,
            out,
            skip,
            ..
        } = self;
        let n = stft.n;
        let hop = n / 2;
        let window = stft.window.clone();
        stft.push(x, |s| {
            for (f, (c, x)) in corrected.iter_mut().zip(s).enumerate() {
                let g = &filters.g[f];
                let mut pred = Complex64::default();
                for (k, gk) in g.iter().enumerate() {
                    pred += history.tap(k, f) * gk;
                }
                *c = x - pred;
            }
            // A real signal's spectrum: the DC and Nyquist bins are real.
            corrected[0].im = 0.0;
            corrected[n / 2].im = 0.0;
            history.push(s);
            let _ = inverse.process_with_scratch(corrected, time, scratch);
            for ((o, t), w) in out.iter_mut().zip(time.iter()).zip(&window) {
                *o += t * w / n as f64;
            }
            let drop = (*skip).min(hop);
            *skip -= drop;
            y.extend(out[drop..hop].iter().map(|v| *v as f32));
            out.copy_within(hop.., 0);
            out[n - hop..].fill(0.0);
        });
        y
    }

    /// Counts what goes out and never lets more out than came in.
    fn keep(&mut self, mut y: Vec<f32>) -> Vec<f32> {
        y.truncate(self.pushed.saturating_sub(self.emitted));
        self.emitted += y.len();
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RATE: u32 = 16_000;

    /// Bursts of a buzzy vowel (0.3 s on, 0.3 s off) from a 64-bit LCG's pitch jitter:
    /// reproducible, with silent gaps where a room's tail shows.
    fn dry(seconds: f64) -> Vec<f32> {
        let n = (seconds * f64::from(RATE)) as usize;
        let mut y = vec![0.0f64; n];
        let (mut phase, mut s) = (0.0f64, 7u64);
        for (i, v) in y.iter_mut().enumerate() {
            let t = i as f64 / f64::from(RATE);
            if t % 0.6 >= 0.3 {
                continue;
            }
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let f0 = 120.0 + 20.0 * (t * 3.0).sin() + ((s >> 40) as f64 / (1u64 << 24) as f64);
            phase += f0 / f64::from(RATE);
            if phase >= 1.0 {
                phase -= 1.0;
                *v = 1.0;
            }
        }
        // Two resonances (700 and 1200 Hz) make it a vowel.
        for (f, b) in [(700.0, 90.0), (1200.0, 110.0)] {
            let r = (-std::f64::consts::PI * b / f64::from(RATE)).exp();
            let th = 2.0 * std::f64::consts::PI * f / f64::from(RATE);
            let (a1, a2) = (-2.0 * r * th.cos(), r * r);
            let (mut y1, mut y2) = (0.0, 0.0);
            for v in y.iter_mut() {
                let o = *v - a1 * y1 - a2 * y2;
                (y2, y1) = (y1, o);
                *v = o;
            }
        }
        let peak = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        y.iter().map(|v| (0.3 * v / peak) as f32).collect()
    }

    /// `x` in a room: the direct sound plus a noise tail decaying with time constant `tau_s`,
    /// `drr_db` under it in energy.
    fn reverberant(x: &[f32], tau_s: f64, drr_db: f64) -> Vec<f32> {
        room(x, tau_s, drr_db, usize::MAX)
    }

    /// [`reverberant`] with the tail cut after `keep` samples (the early part alone).
    fn room(x: &[f32], tau_s: f64, drr_db: f64, keep: usize) -> Vec<f32> {
        let len = (6.0 * tau_s * f64::from(RATE)) as usize;
        let mut s = 99u64;
        let mut h: Vec<f64> = (0..len)
            .map(|i| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let u = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                u * (-(i as f64) / f64::from(RATE) / tau_s).exp()
            })
            .collect();
        h[0] = 0.0;
        let e: f64 = h.iter().map(|v| v * v).sum();
        let g = (10f64.powf(-drr_db / 10.0) / e).sqrt();
        h.iter_mut().for_each(|v| *v *= g);
        h[0] = 1.0;
        h.truncate(keep.max(1));
        (0..x.len())
            .map(|i| {
                let mut acc = 0.0;
                for (k, hk) in h.iter().enumerate().take(i + 1) {
                    acc += hk * f64::from(x[i - k]);
                }
                acc as f32
            })
            .collect()
    }

    fn filters_of(x: &[f32]) -> Filters {
        let mut e = Estimator::new(RATE);
        e.push(x);
        e.finish()
    }

    #[test]
    fn unchanged_spectra_give_back_the_input() {
        let x = dry(1.3);
        let zero = Filters {
            n: 512,
            g: vec![[Complex64::default(); TAPS]; 257],
        };
        let y = zero.apply(&x);
        assert_eq!(y.len(), x.len());
        let err = x
            .iter()
            .zip(&y)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(err < 1e-6, "max error {err}");
        assert!(zero.apply(&[]).is_empty());
        assert_eq!(zero.apply(&[0.5; 3]).len(), 3);
    }

    /// The bundled corpus's first line, in a room (a tail of 50 ms time constant, 10 dB under
    /// the direct sound): what is left of the tail past the first 32 ms (the part the filters
    /// predict; the early part stays, for cepstral mean normalisation) falls by more than a dB
    /// (measured 1.7 dB; 1.0 at 5 dB, 0.6 at 0 dB), and the dry line changes by less than a
    /// twentieth of its energy.
    #[test]
    fn takes_out_a_rooms_late_tail_and_leaves_a_dry_line_nearly_alone() {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/corpus/wav/spk0_s01.wav");
        let x = crate::audio::read_audio(&p).expect("corpus line").samples;
        let wet = reverberant(&x, 0.05, 10.0);
        let early = room(&x, 0.05, 10.0, 512);
        let out = filters_of(&wet).apply(&wet);
        let off = |v: &[f32]| {
            let e: f64 = early
                .iter()
                .zip(v)
                .map(|(a, b)| f64::from(a - b).powi(2))
                .sum();
            10.0 * e.log10()
        };
        let (before, after) = (off(&wet), off(&out));
        assert!(
            after < before - 1.0,
            "late tail {before:.1} dB → {after:.1} dB"
        );
        let same = filters_of(&x).apply(&x);
        let (e, d): (f64, f64) = x.iter().zip(&same).fold((0.0, 0.0), |(e, d), (a, b)| {
            (e + f64::from(*a).powi(2), d + f64::from(a - b).powi(2))
        });
        assert!(d < 0.05 * e, "changed by {:.3} of its energy", d / e);
    }

    #[test]
    fn block_by_block_is_the_whole_signal_to_the_bit() {
        let wet = reverberant(&dry(2.0), 0.04, 3.0);
        let whole = filters_of(&wet);
        let mut e = Estimator::new(RATE);
        for b in wet.chunks(777) {
            e.push(b);
        }
        let blocks = e.finish();
        assert_eq!(whole, blocks);
        let all = whole.apply(&wet);
        let mut d = whole.stream();
        let mut y = Vec::new();
        for b in wet.chunks(1001) {
            y.extend(d.push(b));
        }
        y.extend(d.finish());
        assert_eq!(y.len(), all.len());
        assert!(y.iter().zip(&all).all(|(a, b)| a.to_bits() == b.to_bits()));
    }

    #[test]
    fn silence_and_bad_samples_stay_finite() {
        let zeros = vec![0.0f32; 20_000];
        let f = filters_of(&zeros);
        assert!(f.apply(&zeros).iter().all(|v| *v == 0.0));
        let mut x = dry(1.0);
        x[5000] = f32::NAN;
        x[6000] = f32::INFINITY;
        let y = filters_of(&x).apply(&x);
        assert!(y.iter().all(|v| v.is_finite()));
        assert!(filters_of(&[]).apply(&[]).is_empty());
    }
}

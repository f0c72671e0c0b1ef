//! One frame of Julius's MFCC analysis (`libsent/src/wav2mfcc/mfcc-core.c`, `WMP_calc`):
//! optional zero-mean, log energy (raw or windowed), frame-local pre-emphasis, Hamming window,
//! zero-padded FFT, triangular mel filterbank on the magnitude (or power) spectrum, log with a
//! floor of 1, DCT scaled by sqrt(2/N), sine liftering, c0, and the per-utterance steps that
//! follow it (energy normalisation, regression deltas).
//!
//! Arithmetic is `f64` inside a frame (Julius mixes `float` and `double`); outputs are `f32`
//! like Julius's. The numbers agree with Julius's to float precision, not bit for bit.

use super::super::model::{AnalysisConditions, ParamKind};
use crate::{Error, Result};
use realfft::num_complex::Complex64;
use realfft::{RealFftPlanner, RealToComplex};
use std::sync::Arc;

/// Julius's samples are 16-bit integers; ours are `f32` in [-1, 1].
pub(super) const INT16_SCALE: f64 = 32768.0;

/// Where each value sits in the vectors (Julius's `Value`: `mfcc_dim`, `baselen`, `veclen`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Layout {
    /// Cepstra c1..cN (or filterbank channels for FBANK-like kinds; not supported here).
    pub mfcc_dim: usize,
    pub c0: bool,
    pub energy: bool,
    /// `_N`: drop the absolute energy (needs `_D` and `_E` or `_0`, as in Julius).
    pub absesup: bool,
    pub delta: bool,
    pub accel: bool,
    pub cmn: bool,
    /// Static part: cepstra, then c0, then energy.
    pub baselen: usize,
    /// Final vector length.
    pub veclen: usize,
}

impl Layout {
    pub(super) fn new(kind: &ParamKind, cepstra: usize) -> Self {
        let baselen = cepstra + usize::from(kind.c0) + usize::from(kind.energy);
        let blocks = 1 + usize::from(kind.delta) + usize::from(kind.accel);
        // Julius drops the absolute power only where there is one and deltas exist.
        let absesup = kind.no_abs_energy && kind.delta && (kind.energy || kind.c0);
        Self {
            mfcc_dim: cepstra,
            c0: kind.c0,
            energy: kind.energy,
            absesup,
            delta: kind.delta,
            accel: kind.accel,
            cmn: kind.cmn,
            baselen,
            veclen: baselen * blocks - usize::from(absesup),
        }
    }

    /// Dimensions that cepstral mean normalisation touches: the cepstra and c0, not energy
    /// (Julius's `CMN(…, mfcc_dim + c0)`). They come first in every layout.
    pub(super) fn cmn_dims(&self) -> usize {
        self.mfcc_dim + usize::from(self.c0)
    }
}

/// Julius's `Value.smp_period`: the sample period in 100 ns units, an integer.
fn sample_period(rate: u32) -> f64 {
    f64::from(10_000_000 / rate.max(1))
}

/// Tables and the FFT plan for one set of conditions.
#[derive(Clone)]
pub(super) struct Analyzer {
    window: usize,
    fft_n: usize,
    preemph: f64,
    hamming: Vec<f64>,
    zmean: bool,
    raw_energy: bool,
    energy: bool,
    c0: bool,
    use_power: bool,
    /// Lowest and highest FFT bin used (Julius's 1-based `klo`, `khi`).
    klo: usize,
    khi: usize,
    /// Per 1-based bin k: the channel below it (0 = none) and that channel's weight.
    lo_chan: Vec<usize>,
    lo_wt: Vec<f64>,
    fbank_num: usize,
    mfcc_dim: usize,
    /// DCT table, `mfcc_dim` rows of `fbank_num`.
    dct: Vec<f64>,
    lifter: Vec<f64>,
    sqrt2var: f64,
    fft: Arc<dyn RealToComplex<f64>>,
}

/// Per-caller work buffers for [`Analyzer::compute`].
pub(super) struct Scratch {
    frame: Vec<f64>,
    spectrum: Vec<Complex64>,
    fft_scratch: Vec<Complex64>,
    fbank: Vec<f64>,
}

fn param(message: String) -> Error {
    Error::Parameter(message)
}

impl Analyzer {
    pub(super) fn new(cond: &AnalysisConditions) -> Result<Self> {
        Self::warped(cond, 1.0)
    }

    /// With vocal-tract-length normalisation: the spectrum's frequencies are scaled by
    /// `1/warp` before the mel filterbank (a voice whose formants sit `warp` times higher than
    /// the model's average looks average), piecewise linear so that the band's top stays put:
    /// `f/warp` up to a knee at 80 % of the band (of its image for warp < 1), then a straight
    /// line to the top. `warp = 1` is Julius's filterbank exactly.
    pub(super) fn warped(cond: &AnalysisConditions, warp: f64) -> Result<Self> {
        if !(warp.is_finite() && (0.5..=2.0).contains(&warp)) {
            return Err(param(format!("MFCC: warp factor {warp} outside 0.5..=2")));
        }
        if cond.sample_rate == 0 {
            return Err(param("MFCC: sample rate is 0".into()));
        }
        if cond.window < 2 {
            return Err(param(format!("MFCC: window of {} samples", cond.window)));
        }
        if cond.shift == 0 {
            return Err(param("MFCC: frame shift of 0 samples".into()));
        }
        if cond.fbank == 0 {
            return Err(param("MFCC: 0 filterbank channels".into()));
        }
        if !cond.preemph.is_finite() {
            return Err(param(format!("MFCC: pre-emphasis {}", cond.preemph)));
        }
        // FFT size: the smallest power of two, at least 2, not below the window.
        let mut fft_n = 2usize;
        while cond.window > fft_n {
            fft_n *= 2;
        }
        let nv2 = fft_n / 2;
        let period = sample_period(cond.sample_rate);
        let fres = 1.0e7 / (period * fft_n as f64 * 700.0);
        let mel = |k: usize| 1127.0 * (1.0 + (k as f64 - 1.0) * fres).ln();
        // The warped mel of bin k (frequencies in units of 700 Hz, as `fres`).
        let top = nv2 as f64 * fres;
        let knee = 0.8 * top * warp.min(1.0);
        let melw = |k: usize| {
            if warp == 1.0 {
                return mel(k);
            }
            let f = (k as f64 - 1.0) * fres;
            let g = if f <= knee {
                f / warp
            } else {
                let at_knee = knee / warp;
                at_knee + (f - knee) * (top - at_knee) / (top - knee)
            };
            1127.0 * (1.0 + g).ln()
        };
        let max_chan = cond.fbank + 1;
        let mut klo = 2usize;
        let mut khi = nv2;
        let mut mlo = 0.0;
        let mut mhi = mel(nv2 + 1);
        // Julius keeps the cut-offs as integer Hz.
        if let Some(lo) = cond.lopass {
            let lo = lo.trunc() as f64;
            if !(0.0..1.0e6).contains(&lo) {
                return Err(param(format!("MFCC: low cut-off {lo} Hz")));
            }
            mlo = 1127.0 * (1.0 + lo / 700.0).ln();
            klo = ((lo * period * 1.0e-7 * fft_n as f64) + 2.5) as usize;
            klo = klo.max(2);
        }
        if let Some(hi) = cond.hipass {
            let hi = hi.trunc() as f64;
            if !(0.0..1.0e6).contains(&hi) {
                return Err(param(format!("MFCC: high cut-off {hi} Hz")));
            }
            mhi = 1127.0 * (1.0 + hi / 700.0).ln();
            khi = ((hi * period * 1.0e-7 * fft_n as f64) + 0.5) as usize;
            khi = khi.min(nv2);
        }
        if mhi <= mlo {
            return Err(param(format!(
                "MFCC: filterbank range is empty (mel {mlo:.1}..{mhi:.1})"
            )));
        }
        // Centre frequencies (mel) of channels 1..=max_chan; index 0 unused.
        let ms = mhi - mlo;
        let cf: Vec<f64> = (0..=max_chan)
            .map(|chan| chan as f64 / max_chan as f64 * ms + mlo)
            .collect();
        let mut lo_chan = vec![0usize; nv2 + 1];
        let mut lo_wt = vec![0.0f64; nv2 + 1];
        let mut chan = 1usize;
        for (k, lo) in lo_chan.iter_mut().enumerate().skip(1) {
            if k < klo || k > khi {
                continue;
            }
            let melk = melw(k);
            while chan <= max_chan && cf[chan] < melk {
                chan += 1;
            }
            *lo = chan - 1;
        }
        for k in 1..=nv2 {
            if k < klo || k > khi {
                continue;
            }
            let c = lo_chan[k];
            let c1 = (c + 1).min(max_chan);
            lo_wt[k] = if c > 0 {
                (cf[c1] - melw(k)) / (cf[c1] - cf[c])
            } else {
                (cf[1] - melw(k)) / (cf[1] - mlo)
            };
        }
        let n = cond.window;
        let a = 2.0 * std::f64::consts::PI / (n as f64 - 1.0);
        let hamming = (0..n).map(|i| 0.54 - 0.46 * (a * i as f64).cos()).collect();
        let b = std::f64::consts::PI / cond.fbank as f64;
        let mut dct = Vec::with_capacity(cond.cepstra * cond.fbank);
        for i in 1..=cond.cepstra {
            for j in 1..=cond.fbank {
                dct.push((i as f64 * b * (j as f64 - 0.5)).cos());
            }
        }
        let lifter = (0..cond.cepstra)
            .map(|i| {
                if cond.lifter > 0 {
                    let l = f64::from(cond.lifter);
                    1.0 + l / 2.0 * ((i + 1) as f64 * std::f64::consts::PI / l).sin()
                } else {
                    1.0
                }
            })
            .collect();
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(fft_n);
        Ok(Self {
            window: n,
            fft_n,
            preemph: f64::from(cond.preemph),
            hamming,
            zmean: cond.zmean_frame,
            raw_energy: cond.raw_energy,
            energy: cond.kind.energy,
            c0: cond.kind.c0,
            use_power: cond.use_power,
            klo,
            khi,
            lo_chan,
            lo_wt,
            fbank_num: cond.fbank,
            mfcc_dim: cond.cepstra,
            dct,
            lifter,
            sqrt2var: (2.0 / cond.fbank as f64).sqrt(),
            fft,
        })
    }

    pub(super) fn scratch(&self) -> Scratch {
        Scratch {
            frame: vec![0.0; self.fft_n],
            spectrum: self.fft.make_output_vec(),
            fft_scratch: self.fft.make_scratch_vec(),
            fbank: vec![0.0; self.fbank_num + 1],
        }
    }

    /// The static vector of one frame: `window` samples in, `[c1..cN, c0?, E?]` out.
    /// Non-finite samples count as 0.
    pub(super) fn compute(&self, samples: &[f32], out: &mut [f32], s: &mut Scratch) {
        let n = self.window;
        let x = &mut s.frame;
        for (d, v) in x.iter_mut().zip(samples.iter().take(n)) {
            *d = if v.is_finite() {
                f64::from(*v) * INT16_SCALE
            } else {
                0.0
            };
        }
        x[n..].fill(0.0);
        if self.zmean {
            let mean = x[..n].iter().sum::<f64>() / n as f64;
            x[..n].iter_mut().for_each(|v| *v -= mean);
        }
        let mut energy = 0.0;
        if self.energy && self.raw_energy {
            energy = log_energy(&x[..n]);
        }
        // Pre-emphasis within the frame: the first sample has no predecessor and is scaled
        // by (1 - k), as Julius's PreEmphasise does.
        for i in (1..n).rev() {
            x[i] -= x[i - 1] * self.preemph;
        }
        x[0] *= 1.0 - self.preemph;
        for (v, w) in x[..n].iter_mut().zip(&self.hamming) {
            *v *= w;
        }
        if self.energy && !self.raw_energy {
            energy = log_energy(&x[..n]);
        }
        // The FFT cannot fail with buffers made by this plan; were it to, the spectrum would
        // stay as it was and the frame would still be finite.
        let _ = self
            .fft
            .process_with_scratch(x, &mut s.spectrum, &mut s.fft_scratch);
        let fb = &mut s.fbank;
        fb.fill(0.0);
        for k in self.klo..=self.khi {
            let z = s.spectrum[k - 1];
            let p = z.re * z.re + z.im * z.im;
            let a = if self.use_power { p } else { p.sqrt() };
            let bin = self.lo_chan[k];
            let lo = self.lo_wt[k] * a;
            if bin > 0 {
                fb[bin] += lo;
            }
            if bin < self.fbank_num {
                fb[bin + 1] += a - lo;
            }
        }
        for v in fb[1..].iter_mut() {
            *v = v.max(1.0).ln();
        }
        for (i, o) in out[..self.mfcc_dim].iter_mut().enumerate() {
            let row = &self.dct[i * self.fbank_num..(i + 1) * self.fbank_num];
            let c: f64 = row.iter().zip(&fb[1..]).map(|(c, f)| c * f).sum();
            *o = (c * self.sqrt2var * self.lifter[i]) as f32;
        }
        let mut p = self.mfcc_dim;
        if self.c0 {
            out[p] = (fb[1..].iter().sum::<f64>() * self.sqrt2var) as f32;
            p += 1;
        }
        if self.energy {
            out[p] = energy as f32;
        }
    }
}

/// ln Σ x². Julius has no floor here (an all-zero frame gives −∞, and its search then fails);
/// this floors the sum at 1, like the filterbank, so digital silence gives 0.
fn log_energy(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().max(1.0).ln()
}

/// Julius's `NormaliseLogE` (ENORMALISE): energy relative to the utterance's maximum, floored
/// `silfloor` dB below it, scaled by `escale`, plus 1. `energy` is the energy column.
pub(super) fn normalise_log_energy(energy: &mut [f32], sil_floor: f32, escale: f32) {
    let Some(max) = energy.iter().copied().reduce(f32::max) else {
        return;
    };
    let min = max - sil_floor * std::f32::consts::LN_10 / 10.0;
    for e in energy.iter_mut() {
        *e = 1.0 - (max - e.max(min)) * escale;
    }
}

/// One regression (delta) vector at frame `t` over `frames` (`get(i)` = the source values of
/// frame i, all of one length), replicating the first and last frames at the edges:
/// Σθ θ·(x[t+θ] − x[t−θ]) / (2 Σθ θ²), θ = 1..=win. `last` is the index of the last frame.
/// Batch and streaming both use this, so their deltas are identical.
pub(super) fn regression<'a>(
    get: impl Fn(usize) -> &'a [f32],
    t: usize,
    last: usize,
    win: usize,
    out: &mut [f32],
) {
    let b: usize = (1..=win).map(|th| th * th).sum();
    let denom = (2 * b) as f32;
    for (n, o) in out.iter_mut().enumerate() {
        let mut sum = 0f32;
        for th in 1..=win {
            let a1 = get(t.saturating_sub(th))[n];
            let a2 = get((t + th).min(last))[n];
            sum += th as f32 * (a2 - a1);
        }
        *o = if denom > 0.0 { sum / denom } else { 0.0 };
    }
}

//! All-pole fitting for high voices: Discrete All-Pole modelling (El-Jaroudi & Makhoul 1991).
//!
//! A voiced frame's spectrum is a line spectrum at the harmonics of f0. Ordinary LPC fits the
//! all-pole envelope to the whole spectrum, lines and gaps, so at high f0 (few, widely spaced
//! harmonics) a pole sits on a harmonic instead of between two (F1 pulled to h1 or h2). DAP fits
//! the envelope to the harmonic samples only (Itakura–Saito distance at the harmonics). The
//! period comes from the frame's prediction residual, whose autocorrelation peaks stand out from
//! the formant ringing.
//!
//! Measured on the 100 synthetic vowels (median |error| F1 / F2, Hz): plain LPC 17.7 / 19.3,
//! DAP 15.5 / 18.5 at the default 5 formants, 13.1 / 9.1 with 6 formants (the extra pole pair
//! takes the glottal tilt that otherwise bends F1). At 170–300 Hz f0, F1 goes from 39 to 21–28
//! Hz. It is off by default: the per-frame pitch search (a full autocorrelation over 70–500 Hz
//! lags) costs several times the rest of the analysis.

use crate::lpc::{Lpc, levinson};

/// The period (in samples, fractional) of a windowed frame `x` between `min_lag` and
/// `max_lag`, or `None` when the frame is not clearly periodic. `wr` is the window's own
/// autocorrelation (normalised to 1 at lag 0), which divides out the window's taper.
pub(crate) fn period(x: &[f64], wr: &[f64], min_lag: usize, max_lag: usize) -> Option<f64> {
    let n = x.len();
    let max_lag = max_lag.min(n / 2).min(wr.len().saturating_sub(2));
    if min_lag < 2 || max_lag <= min_lag + 2 {
        return None;
    }
    let r0: f64 = x.iter().map(|v| v * v).sum();
    if !(r0 > 1e-20 && r0.is_finite()) {
        return None;
    }
    let score: Vec<f64> = (min_lag - 1..=max_lag + 1)
        .map(|k| {
            let r: f64 = x[..n - k].iter().zip(&x[k..]).map(|(a, b)| a * b).sum();
            r / (r0 * wr[k].max(1e-3))
        })
        .collect();
    let best = score[1..score.len() - 1]
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    if best < 0.5 {
        return None;
    }
    // The first clear peak, not the highest: multiples of the period score as high.
    for i in 1..score.len() - 1 {
        let (a, b, c) = (score[i - 1], score[i], score[i + 1]);
        if b >= a && b >= c && b >= 0.85 * best {
            let den = a - 2.0 * b + c;
            let off = if den < 0.0 { 0.5 * (a - c) / den } else { 0.0 };
            return Some((min_lag - 1 + i) as f64 + off.clamp(-0.5, 0.5));
        }
    }
    None
}

/// LPC of order `r.len() − 1` fitted to the harmonic samples of the spectrum under a voice of
/// period `t0` samples: Discrete All-Pole modelling (El-Jaroudi & Makhoul 1991). It minimises
/// the Itakura–Saito distance at the harmonics only, through the fixed point `R·a = ĥ(a)`,
/// where `R` is the measured autocorrelation (that of the harmonic line spectrum) and
/// `ĥ(−i) = (1/N)·Σₘ e^{−jωₘi} / A(e^{jωₘ})` the model's impulse response aliased by the
/// harmonic sampling. Started from ordinary LPC; `None` when even that fails.
pub(crate) fn periodic_lpc(r: &[f64], t0: f64, iterations: usize) -> Option<Lpc> {
    let p = r.len() - 1;
    let mut model = levinson(r)?;
    if !(t0.is_finite() && t0 > 2.0) || iterations == 0 {
        return Some(model);
    }
    let Some(chol) = cholesky_toeplitz(r) else {
        return Some(model);
    };
    let w0 = 2.0 * std::f64::consts::PI / t0;
    let harmonics = (t0 / 2.0).floor() as usize;
    if harmonics < 1 {
        return Some(model);
    }
    let mut h = vec![0.0; p + 1];
    let mut a = model.a.clone();
    for _ in 0..iterations {
        h.iter_mut().for_each(|v| *v = 0.0);
        for m in 1..=harmonics {
            let w = w0 * m as f64;
            // A(e^{jw}) = Σ a_k e^{−jwk}
            let (mut re, mut im) = (0.0, 0.0);
            let (c, s) = (w.cos(), w.sin());
            let (mut cr, mut ci) = (1.0, 0.0); // e^{−jwk}
            for ak in &a {
                re += ak * cr;
                im += ak * ci;
                let nr = cr * c + ci * s;
                ci = ci * c - cr * s;
                cr = nr;
            }
            let den = re * re + im * im;
            if den.is_nan() || den <= 1e-300 {
                continue;
            }
            // 1/A = conj(A)/|A|²; times e^{−jwi}, real part (the −m harmonic adds the conjugate).
            let (ir, ii) = (re / den, -im / den);
            let (mut er, mut ei) = (1.0, 0.0);
            for hv in h.iter_mut() {
                *hv += ir * er - ii * ei;
                let nr = er * c + ei * s;
                ei = ei * c - er * s;
                er = nr;
            }
        }
        let mut next = chol.solve(&h);
        let lead = next[0];
        if !(lead.is_finite() && lead.abs() > 1e-300) {
            break;
        }
        next.iter_mut().for_each(|v| *v /= lead);
        if next.iter().any(|v| !v.is_finite()) {
            break;
        }
        a = next;
    }
    model.a = a;
    Some(model)
}

/// Cholesky factor of the symmetric Toeplitz matrix of `r`.
struct Cholesky {
    n: usize,
    l: Vec<f64>,
}

fn cholesky_toeplitz(r: &[f64]) -> Option<Cholesky> {
    let n = r.len();
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let mut s = r[i - j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            if i == j {
                if s.is_nan() || s <= 0.0 {
                    return None;
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    Some(Cholesky { n, l })
}

impl Cholesky {
    fn solve(&self, b: &[f64]) -> Vec<f64> {
        let n = self.n;
        let l = &self.l;
        let mut y = b.to_vec();
        for i in 0..n {
            for k in 0..i {
                y[i] -= l[i * n + k] * y[k];
            }
            y[i] /= l[i * n + i];
        }
        for i in (0..n).rev() {
            for k in i + 1..n {
                y[i] -= l[k * n + i] * y[k];
            }
            y[i] /= l[i * n + i];
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::gaussian_window;
    use crate::lpc::autocorrelation;

    /// A pulse train of period `t0` through one resonance, Gaussian-windowed.
    fn voiced(t0: f64, f_norm: f64, n: usize) -> Vec<f64> {
        let (r, th) = (0.97f64, 2.0 * std::f64::consts::PI * f_norm);
        let (a1, a2) = (-2.0 * r * th.cos(), r * r);
        let mut y = vec![0.0; n];
        let mut next = 0.0;
        for i in 0..n {
            let e = if i as f64 >= next {
                next += t0;
                1.0
            } else {
                0.0
            };
            let y1 = if i > 0 { y[i - 1] } else { 0.0 };
            let y2 = if i > 1 { y[i - 2] } else { 0.0 };
            y[i] = e - a1 * y1 - a2 * y2;
        }
        let w = gaussian_window(n);
        y.iter().zip(&w).map(|(a, b)| a * b).collect()
    }

    fn window_acf(n: usize, lags: usize) -> Vec<f64> {
        let w = gaussian_window(n);
        let r0: f64 = w.iter().map(|v| v * v).sum();
        (0..=lags)
            .map(|k| {
                w[..n - k]
                    .iter()
                    .zip(&w[k..])
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
                    / r0
            })
            .collect()
    }

    #[test]
    fn finds_the_period_not_its_multiple() {
        let x = voiced(36.6, 0.04, 550);
        let t0 = period(&x, &window_acf(550, 160), 22, 157).expect("voiced");
        assert!((t0 - 36.6).abs() < 0.6, "{t0}");
        assert!(period(&[0.0; 550], &window_acf(550, 160), 22, 157).is_none());
    }

    #[test]
    fn dap_is_lpc_when_harmonics_are_dense_and_stays_finite() {
        let x = voiced(200.0, 0.04, 550);
        let r = autocorrelation(&x, 4);
        let lpc = levinson(&r).expect("lpc");
        let dap = periodic_lpc(&r, 200.0, 5).expect("dap");
        for (a, b) in lpc.a.iter().zip(&dap.a) {
            assert!((a - b).abs() < 0.05, "{:?} vs {:?}", lpc.a, dap.a);
        }
        let x = voiced(30.0, 0.04, 550);
        let r = autocorrelation(&x, 10);
        let dap = periodic_lpc(&r, 30.0, 5).expect("dap");
        assert!(dap.a.iter().all(|v| v.is_finite()));
        assert_eq!(dap.a[0], 1.0);
    }
}

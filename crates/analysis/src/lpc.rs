//! Linear prediction: Burg (the reference, as Praat's `VECburg`) and autocorrelation +
//! Levinson–Durbin (the cheap path).
//!
//! Both return the inverse filter `A(z) = 1 + a₁z⁻¹ + … + a_p z⁻ᵖ` as `[1, a₁, …, a_p]`, so the
//! signal model is `x[n] ≈ −Σ a_k x[n−k]`. Multiplied by `zᵖ` the same vector is the polynomial
//! (highest power first) whose roots are the poles.

/// LPC result: inverse-filter coefficients and the prediction-error power per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Lpc {
    /// `[1, a₁, …, a_p]`.
    pub a: Vec<f64>,
    /// Mean squared prediction error (the gain² of the all-pole model).
    pub error: f64,
}

/// Burg's method (Childers 1978 / Numerical Recipes `memcof`, as Praat's `VECburg`).
///
/// Returns `None` when the frame has no energy (Burg cannot stand all zeros) or is shorter than
/// `order + 1` samples.
pub fn burg(x: &[f64], order: usize) -> Option<Lpc> {
    let n = x.len();
    if order == 0 || n <= order {
        return None;
    }
    let energy: f64 = x.iter().map(|v| v * v).sum();
    if !(energy > 1e-30 && energy.is_finite()) {
        return None;
    }
    let mut xms = energy / n as f64;
    let mut d = vec![0.0; order + 1];
    let mut wkm = vec![0.0; order + 1];
    let mut wk1: Vec<f64> = x[..n - 1].to_vec();
    let mut wk2: Vec<f64> = x[1..].to_vec();
    let mut tmp = vec![0.0; n];
    for k in 1..=order {
        let len = n - k;
        let (num, den) = dot_and_energy(&wk1[..len], &wk2[..len]);
        if den <= 0.0 {
            return None;
        }
        d[k] = 2.0 * num / den;
        xms *= 1.0 - d[k] * d[k];
        for i in 1..k {
            d[i] = wkm[i] - d[k] * wkm[k - i];
        }
        if k == order {
            break;
        }
        wkm[1..=k].copy_from_slice(&d[1..=k]);
        let c = wkm[k];
        // memcof's in-place update, split in two vectorisable passes: the new wk2[j] needs the
        // old wk1[j+1] and wk2[j+1], the new wk1[j] the old wk2[j].
        let m = len - 1;
        for ((t, a), b) in tmp[..m].iter_mut().zip(&wk2[1..=m]).zip(&wk1[1..=m]) {
            *t = a - c * b;
        }
        for (a, b) in wk1[..m].iter_mut().zip(&wk2[..m]) {
            *a -= c * b;
        }
        std::mem::swap(&mut wk2, &mut tmp);
    }
    let mut a = Vec::with_capacity(order + 1);
    a.push(1.0);
    a.extend(d[1..].iter().map(|v| -v));
    Some(Lpc {
        a,
        error: xms.max(0.0),
    })
}

/// `(Σ a·b, Σ a² + b²)` with four partial sums, so the compiler can use SIMD lanes.
fn dot_and_energy(a: &[f64], b: &[f64]) -> (f64, f64) {
    let mut num = [0.0f64; 4];
    let mut den = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            num[l] += x[l] * y[l];
            den[l] += x[l] * x[l] + y[l] * y[l];
        }
    }
    let mut n = num.iter().sum::<f64>();
    let mut d = den.iter().sum::<f64>();
    for (x, y) in ra.iter().zip(rb) {
        n += x * y;
        d += x * x + y * y;
    }
    (n, d)
}

/// `Σ a·b` with four partial sums.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    acc.iter().sum::<f64>() + tail
}

/// Autocorrelation `r[0..=order]` of a (windowed) frame.
pub fn autocorrelation(x: &[f64], order: usize) -> Vec<f64> {
    (0..=order)
        .map(|k| {
            if k < x.len() {
                dot(&x[..x.len() - k], &x[k..])
            } else {
                0.0
            }
        })
        .collect()
}

/// Levinson–Durbin recursion on an autocorrelation sequence. `None` for a zero or non-positive
/// definite sequence.
pub fn levinson(r: &[f64]) -> Option<Lpc> {
    let order = r.len().checked_sub(1)?;
    if !(r[0] > 1e-30 && r[0].is_finite()) {
        return None;
    }
    let mut a = vec![0.0; order + 1];
    a[0] = 1.0;
    let mut e = r[0];
    let mut prev = a.clone();
    for i in 1..=order {
        let acc: f64 = r[i] + (1..i).map(|j| prev[j] * r[i - j]).sum::<f64>();
        let k = -acc / e;
        if !k.is_finite() || k.abs() >= 1.0 {
            return None;
        }
        a[i] = k;
        for j in 1..i {
            a[j] = prev[j] + k * prev[i - j];
        }
        e *= 1.0 - k * k;
        prev[..=i].copy_from_slice(&a[..=i]);
    }
    Some(Lpc {
        a,
        error: e / r.len() as f64,
    })
}

/// Autocorrelation-method LPC of a windowed frame.
pub fn autocorrelation_lpc(x: &[f64], order: usize) -> Option<Lpc> {
    if x.len() <= order {
        return None;
    }
    let mut r = autocorrelation(x, order);
    // A tiny white-noise floor keeps the recursion well conditioned on near-digital-silence.
    r[0] *= 1.0 + 1e-9;
    levinson(&r)
}

/// Autocorrelation-method LPC with a Gaussian lag window: `r[k]·exp(−½(2π·width·k/fs)²)`,
/// which convolves the power spectrum with a Gaussian of `width_hz` standard deviation. That
/// smears the harmonics of the voice, so poles no longer lock onto single harmonics (the F1
/// bias of high voices), at the price of slightly wider bandwidths.
pub fn autocorrelation_lpc_lag(x: &[f64], order: usize, width_hz: f64, fs: f64) -> Option<Lpc> {
    if x.len() <= order {
        return None;
    }
    let mut r = autocorrelation(x, order);
    r[0] *= 1.0 + 1e-9;
    if width_hz > 0.0 {
        let c = 2.0 * std::f64::consts::PI * width_hz / fs;
        for (k, v) in r.iter_mut().enumerate().skip(1) {
            *v *= (-0.5 * (c * k as f64).powi(2)).exp();
        }
    }
    levinson(&r)
}

/// `|1 / A(e^{jω})|²` at `freq_hz` (the LPC spectral envelope, without the gain).
pub fn envelope_power(a: &[f64], freq_hz: f64, sample_rate: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * freq_hz / sample_rate;
    let (mut re, mut im) = (0.0, 0.0);
    for (k, c) in a.iter().enumerate() {
        let ph = w * k as f64;
        re += c * ph.cos();
        im -= c * ph.sin();
    }
    1.0 / (re * re + im * im).max(1e-300)
}

//! Framing: window shapes and the frame grid.
//!
//! Frame `n` of a grid with step `h` is centred at `(n + 0.5)·h` seconds, the convention of
//! [`Track`](crate::Track) (frame `n` covers `[n·h, (n+1)·h)`). A signal of duration `d` has
//! `ceil(d / h)` frames; windows reaching past either end read zeros.

/// Number of frames of step `step_s` covering `duration_s`.
pub fn frame_count(duration_s: f64, step_s: f64) -> usize {
    if !(duration_s > 0.0 && step_s > 0.0) {
        return 0;
    }
    // The small tolerance keeps 1.0 s / 0.01 s at 100 frames despite rounding.
    (duration_s / step_s - 1e-9).ceil().max(0.0) as usize
}

/// Centre of frame `n` in seconds.
pub fn frame_centre(n: usize, step_s: f64) -> f64 {
    (n as f64 + 0.5) * step_s
}

/// Praat's Gaussian window of `n` points: `(exp(−48(i−mid)²/(n+1)²) − e⁻¹²) / (1 − e⁻¹²)`.
/// Its effective length is half the physical length.
pub fn gaussian_window(n: usize) -> Vec<f64> {
    let e12 = (-12.0f64).exp();
    let mid = 0.5 * (n as f64 + 1.0);
    let nn = (n as f64 + 1.0).powi(2);
    (1..=n)
        .map(|i| {
            let d = i as f64 - mid;
            ((-48.0 * d * d / nn).exp() - e12) / (1.0 - e12)
        })
        .collect()
}

/// Hann window of `n` points (periodic form, so frames overlap-add evenly).
pub fn hann_window(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos())
        .collect()
}

/// First-order pre-emphasis `y[n] = x[n] − α·x[n−1]`, `α = exp(−2π·from_hz/fs)`, in place.
/// `prev` is the sample before the frame (0 at the start of a signal).
pub fn pre_emphasize(x: &mut [f64], prev: f64, from_hz: f64, fs: f64) {
    let alpha = (-2.0 * std::f64::consts::PI * from_hz / fs).exp();
    let mut last = prev;
    for v in x.iter_mut() {
        let cur = *v;
        *v = cur - alpha * last;
        last = cur;
    }
}

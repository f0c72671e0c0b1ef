//! A short polyphase FIR resampler for the formant path, computed on demand.
//!
//! The formant analysis only needs the band below the ceiling and only around the frames that
//! pass the silence gate, so it resamples lazily, span by span, with a 24-tap Kaiser-windowed
//! sinc (per output sample, at 16 → 11 kHz). That is a fraction of the cost of the general FFT
//! resampler on the whole file, and its transition band (≈ 2 kHz wide, −6 dB at the new
//! Nyquist) only touches the top 15 % below the ceiling, where the analysis drops poles anyway;
//! the synthetic-vowel errors are no worse than with the FFT resampler (measured).
//! Output sample `k` sits at time `k / rate_out`, like the input's sample `k` at `k / rate_in`.

use super::span::Span;

/// Input taps per output sample at most (longer filters: the general resampler is cheaper).
const MAX_TAPS: usize = 160;
/// Largest interpolation factor (number of filter phases) kept in the table.
const MAX_PHASES: usize = 1024;
/// Half the filter length in samples of the lower of the two rates.
const HALF_WIDTH: f64 = 8.0;
/// Kaiser β: about 50 dB stop-band rejection.
const KAISER_BETA: f64 = 4.5;

/// Rational-rate resampler `rate_in → rate_in·up/down`.
pub(crate) struct Polyphase {
    up: usize,
    down: usize,
    /// Taps per phase.
    taps: usize,
    /// Input index of tap 0 relative to the integer part of the output position.
    offset: isize,
    /// `up × taps` coefficients, phase-major.
    coefs: Vec<f32>,
    len_out: usize,
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// Modified Bessel function I₀ (power series; converges fast for the β used here).
fn bessel_i0(x: f64) -> f64 {
    let mut sum = 1.0;
    let mut term = 1.0;
    let q = 0.25 * x * x;
    for k in 1..50 {
        term *= q / (k * k) as f64;
        sum += term;
        if term < 1e-17 * sum {
            break;
        }
    }
    sum
}

impl Polyphase {
    /// A resampler for `len_in` samples, or `None` when the rate pair needs too long a table or
    /// filter (the caller then uses the general resampler).
    pub fn new(rate_in: u32, rate_out: u32, len_in: usize) -> Option<Self> {
        let (ri, ro) = (rate_in as usize, rate_out as usize);
        let g = gcd(ri, ro).max(1);
        let (up, down) = (ro / g, ri / g);
        if up == 0 || up > MAX_PHASES {
            return None;
        }
        // The cut-off is the lower Nyquist; the filter is HALF_WIDTH samples of that rate long
        // on each side, i.e. `ratio` times as many input samples when downsampling.
        let ratio = (ri as f64 / ro as f64).max(1.0);
        let half = (HALF_WIDTH * ratio).ceil() as usize;
        let taps = 2 * half;
        if taps > MAX_TAPS {
            return None;
        }
        let cut = 1.0 / ratio; // cut-off as a fraction of the input Nyquist
        let i0b = bessel_i0(KAISER_BETA);
        let mut coefs = Vec::with_capacity(up * taps);
        let offset = 1 - half as isize;
        for p in 0..up {
            let frac = p as f64 / up as f64;
            let mut row: Vec<f64> = (0..taps)
                .map(|j| {
                    // Distance (input samples) from the output position to this tap.
                    let tau = frac - (j as f64 + offset as f64);
                    let arg = std::f64::consts::PI * cut * tau;
                    let sinc = if arg.abs() < 1e-12 {
                        1.0
                    } else {
                        arg.sin() / arg
                    };
                    let r = tau / half as f64;
                    let w = if r.abs() >= 1.0 {
                        0.0
                    } else {
                        bessel_i0(KAISER_BETA * (1.0 - r * r).sqrt()) / i0b
                    };
                    cut * sinc * w
                })
                .collect();
            // Unit DC gain per phase, so levels (and the loudness gate) are kept.
            let sum: f64 = row.iter().sum();
            if sum.abs() > 1e-12 {
                row.iter_mut().for_each(|v| *v /= sum);
            }
            coefs.extend(row.iter().map(|v| *v as f32));
        }
        let len_out = (len_in * up).div_ceil(down);
        Some(Self {
            up,
            down,
            taps,
            offset,
            coefs,
            len_out,
        })
    }

    /// Number of output samples.
    pub fn len_out(&self) -> usize {
        self.len_out
    }

    /// The first input sample output `k` reads (0 where its taps start before the signal).
    pub fn input_start(&self, k: usize) -> usize {
        ((k * self.down / self.up) as isize + self.offset).max(0) as usize
    }

    /// One past the last input sample outputs `..k` read.
    pub fn input_end(&self, k: usize) -> usize {
        match k {
            0 => 0,
            k => ((k - 1) * self.down / self.up) as isize + self.offset + self.taps as isize,
        }
        .max(0) as usize
    }

    /// Writes output samples `from..from + out.len()` of input `x`.
    pub fn fill(&self, x: Span, from: usize, out: &mut [f32]) {
        let pos = from * self.down;
        let (mut i0, mut p) = (pos / self.up, pos % self.up);
        let (step_i, step_p) = (self.down / self.up, self.down % self.up);
        // Taps within `lo..hi` read the held samples directly.
        let (lo, hi) = (
            x.base as isize,
            (x.base + x.samples.len()).min(x.len) as isize,
        );
        let taps = self.taps as isize;
        for o in out.iter_mut() {
            let h = &self.coefs[p * self.taps..(p + 1) * self.taps];
            let start = i0 as isize + self.offset;
            *o = if start >= lo && start + taps <= hi {
                let k = (start - lo) as usize;
                dot32(h, &x.samples[k..k + self.taps])
            } else {
                h.iter()
                    .enumerate()
                    .map(|(j, c)| c * x.at(start + j as isize))
                    .sum()
            };
            i0 += step_i;
            p += step_p;
            if p >= self.up {
                p -= self.up;
                i0 += 1;
            }
        }
    }
}

/// `Σ a·b` in eight lanes, so the compiler vectorises it.
fn dot32(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f32 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for l in 0..8 {
            acc[l] += x[l] * y[l];
        }
    }
    acc.iter().sum::<f32>() + tail
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formant::span::Window;

    fn tone(hz: f64, rate: f64, n: usize) -> Vec<f32> {
        (0..n)
            .map(|i| (0.5 * (2.0 * std::f64::consts::PI * hz * i as f64 / rate).sin()) as f32)
            .collect()
    }

    /// Resampled in two spans, as the frames ask for it, from input arriving in blocks.
    fn resample(x: &[f32], from: u32, to: u32) -> Vec<f32> {
        let rs = Polyphase::new(from, to, x.len()).expect("supported");
        let n = rs.len_out();
        let mut input = Window::default();
        let mut y = vec![0.0; n];
        let mut done = 0;
        for block in x.chunks(1000) {
            input.push(block);
            let mut e = done;
            while e < n && rs.input_end(e + 1).min(x.len()) <= input.end() {
                e += 1;
            }
            // Two spans: up to a third, then the rest.
            let e = if done < n / 3 { e.min(n / 3) } else { e };
            rs.fill(input.span(x.len()), done, &mut y[done..e]);
            done = e;
            input.forget_before(rs.input_start(done));
        }
        rs.fill(input.span(x.len()), done, &mut y[done..]);
        y
    }

    #[test]
    fn passes_the_band_in_time_and_stops_what_would_alias() {
        let x = tone(1000.0, 16000.0, 16000);
        let y = resample(&x, 16000, 11000);
        assert_eq!(y.len(), 11000);
        let want = tone(1000.0, 11000.0, 11000);
        let err = y[200..10800]
            .iter()
            .zip(&want[200..10800])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(err < 0.01, "max error {err}");
        // 7 kHz is above the new Nyquist (5.5 kHz): it must not come back as a 4 kHz alias.
        let y = resample(&tone(7000.0, 16000.0, 16000), 16000, 11000);
        let rms = (y[200..10800].iter().map(|v| v * v).sum::<f32>() / 10600.0).sqrt();
        assert!(rms < 0.005, "alias rms {rms}");
    }

    #[test]
    fn upsampling_and_unsupported_rates() {
        let y = resample(&tone(500.0, 8000.0, 8000), 8000, 11000);
        let want = tone(500.0, 11000.0, 11000);
        let err = y[200..10800]
            .iter()
            .zip(&want[200..10800])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(err < 0.01, "max error {err}");
        // 192 kHz → 11 kHz would need a filter longer than MAX_TAPS.
        assert!(Polyphase::new(192_000, 11_000, 100).is_none());
        assert!(Polyphase::new(16_000, 11_000, 0).is_some_and(|p| p.len_out() == 0));
    }
}

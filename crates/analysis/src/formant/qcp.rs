//! Closed-phase weighted linear prediction, after quasi-closed-phase analysis (QCP;
//! Airaksinen, Raitio, Story & Alku 2014) and closed-phase covariance LPC (Wong, Markel &
//! Gray 1979).
//!
//! Ordinary LPC fits the all-pole model to every sample, including those where the glottis
//! excites the tract: the source's spectrum (its tilt, its zeros, and at high f0 its harmonics)
//! bends the formants, F1 most. Between a glottal closure and the next opening the tract rings
//! freely, so a prediction fitted there sees the tract alone. The prediction error is weighted
//! 1 from just after each glottal closure instant (GCI) over the first 30 % of the period (the
//! closed phase of modal voice is 30–50 %), 0 elsewhere. The GCIs are the largest peaks of the
//! residual of the previous frame's model; the period is the distance between two of them.
//! Frames without two clear peaks (unvoiced, silence) get ordinary autocorrelation LPC. The
//! weights take the window's place: a frame is a rectangle of `window_s` (weighting the cycles
//! by a Hann or Tukey taper as well changed the synthetic errors by 0.1 Hz and made the tracks of
//! real speech a little less smooth, measured).
//!
//! Binary weights make the weighted covariance a sum of plain covariances over runs of
//! samples: the first row from one pass over the runs, the rest from the shift recursion
//! `C[i+1][j+1] = C[i][j] + h_i·h_j − t_i·t_j` (`h`, `t`: the samples just before a run's start
//! and end), so a frame costs about an autocorrelation, not `N·p²`. The residual is kept per
//! sample over a stretch of consecutive frames and computed once.
//!
//! Measured (median |error| of F1 / F2 over 100 synthetic vowels, f0 90–380 Hz, Hz): Praat
//! `To Formant (burg)` 18.0 / 23.1, ordinary autocorrelation LPC 17.7 / 19.3, this 0.2 / 0.3
//! (0.6 / 0.9 and 0.3 / 0.4 on two held-out sets made the same way with other seeds). Real
//! voices have less clean closed phases; on them it degrades towards ordinary LPC, not below.

use super::span::Span;
use crate::lpc::{Lpc, autocorrelation_lpc};

/// Highest LPC order the method takes (2 × the 15 formants options allow).
const MAX_ORDER: usize = 30;
/// Where the weight starts after a GCI: a fraction of the period, and at least `MIN_SKIP_S`
/// (the closure's excitation spreads over a few samples, and a GCI is only known to a sample).
const POSITION_QUOTIENT: f64 = 0.05;
const MIN_SKIP_S: f64 = 0.0003;
/// How long the weight lasts: a fraction of the period (the closed phase is 30–50 % of it in
/// modal voice), at least `MIN_RUN_S` and at most `MAX_RUN_QUOTIENT` of the period. Short
/// runs of a high voice otherwise leave a low F1 (below f0) undetermined.
const DURATION_QUOTIENT: f64 = 0.3;
const MIN_RUN_S: f64 = 0.001;
const MAX_RUN_QUOTIENT: f64 = 0.8;
/// Two GCIs are at least this far apart (s): f0 ≤ 450 Hz.
const MIN_GCI_DISTANCE_S: f64 = 0.0022;
/// A residual peak below this fraction of the frame's largest is not a GCI.
const PEAK_THRESHOLD: f64 = 0.3;

/// QCP analyser for one sample rate, frame length and order.
///
/// Frames arrive in time order, overlapping. What does not depend on the frame, the
/// pre-emphasised signal and its residual, is kept per sample over the current stretch of
/// consecutive frames and computed once; a frame only picks its GCIs, builds its runs and
/// solves.
pub(crate) struct Qcp {
    order: usize,
    n: usize,
    min_distance: usize,
    /// `MIN_SKIP_S` and `MIN_RUN_S` in samples.
    min_skip: f64,
    min_run: f64,
    taper: Vec<f64>,
    tapered: Vec<f64>,
    /// Absolute index (in the resampled signal) of `y[0]`.
    origin: isize,
    /// Pre-emphasised signal from `origin`.
    y: Vec<f64>,
    /// Residual, same indexing; its first `order` values are 0 (no history).
    res: Vec<f64>,
    /// The last frame's inverse filter `[1, a₁, …, a_p]` (empty before the first): also the
    /// filter for the residual of the next samples.
    model: Vec<f64>,
    peaks: Vec<(usize, f64)>,
    /// Samples of the frame within `min_distance` of a GCI taken so far.
    blocked: Vec<bool>,
    gcis: Vec<usize>,
    runs: Vec<(usize, usize)>,
    cov: Vec<f64>,
    corr: Vec<f64>,
    chol: Vec<f64>,
}

impl Qcp {
    /// For frames of `n` analysed samples at rate `fs`, LPC order `order` (≤ [`MAX_ORDER`]).
    pub fn new(fs: f64, n: usize, order: usize) -> Self {
        let m = order + 1;
        Self {
            order,
            n,
            min_distance: ((MIN_GCI_DISTANCE_S * fs).round() as usize).max(2),
            min_skip: MIN_SKIP_S * fs,
            min_run: MIN_RUN_S * fs,
            taper: crate::frame::hann_window(n),
            tapered: vec![0.0; n],
            origin: 0,
            y: Vec::new(),
            res: Vec::new(),
            model: Vec::new(),
            peaks: Vec::new(),
            blocked: Vec::new(),
            gcis: Vec::new(),
            runs: Vec::new(),
            cov: vec![0.0; m * m],
            corr: vec![0.0; m * m],
            chol: vec![0.0; order * order],
        }
    }

    /// The model (`[1, a₁, …, a_p]`) of the frame of `x` (the resampled signal) that starts at
    /// sample `start` with `order` samples of history, then the `n` analysed samples;
    /// `alpha` is the pre-emphasis coefficient, `dc` taken out of every sample first. `None`
    /// when even ordinary LPC fails (silence).
    pub fn lpc(&mut self, x: Span, start: isize, alpha: f64, dc: f32) -> Option<&[f64]> {
        let (p, n) = (self.order, self.n);
        if p > MAX_ORDER {
            return None;
        }
        let end = start + (n + p) as isize;
        let have = self.origin + self.y.len() as isize;
        if self.y.is_empty() || start < self.origin || start > have {
            // Not overlapping what is kept: a new stretch.
            self.reset(start);
        }
        self.extend_signal(x, end, alpha, dc);
        self.trim(start);
        let b0 = (start - self.origin) as usize + p;
        if self.model.is_empty() {
            self.model = self.ordinary(b0)?.a;
        }
        self.extend_residual();
        let solved = self.find_gcis(b0)
            && {
                self.weight_runs();
                self.covariance(b0)
            }
            && solve(&self.cov, p, &mut self.chol, &mut self.model);
        if !solved {
            self.model = self.ordinary(b0)?.a;
        }
        Some(&self.model)
    }

    fn reset(&mut self, start: isize) {
        self.origin = start;
        self.y.clear();
        self.res.clear();
        self.model.clear();
    }

    /// Autocorrelation LPC of the analysed part (from `b0` in the kept signal) under a Hann
    /// taper.
    fn ordinary(&mut self, b0: usize) -> Option<Lpc> {
        let body = &self.y[b0..b0 + self.n];
        for ((t, v), w) in self.tapered.iter_mut().zip(body).zip(&self.taper) {
            *t = v * w;
        }
        autocorrelation_lpc(&self.tapered, self.order)
    }

    /// Appends the pre-emphasised samples (less `dc`) up to absolute `end` (zeros outside `x`).
    fn extend_signal(&mut self, x: Span, end: isize, alpha: f64, dc: f32) {
        let from = self.origin + self.y.len() as isize;
        let at = |t: isize| {
            if t >= 0 && (t as usize) < x.len {
                f64::from(x.at(t) - dc)
            } else {
                0.0
            }
        };
        let mut last = at(from - 1);
        let n = (end - from).max(0) as usize;
        self.y.reserve(n);
        match x.slice(from, n) {
            // Every sample in the signal and held: no test per sample.
            Some(held) => {
                for &v in held {
                    let v = f64::from(v - dc);
                    self.y.push(v - alpha * last);
                    last = v;
                }
            }
            None => {
                for t in from..end {
                    let v = at(t);
                    self.y.push(v - alpha * last);
                    last = v;
                }
            }
        }
    }

    /// The residual of the samples appended since the last call, under the current model.
    fn extend_residual(&mut self) {
        let p = self.order;
        let len = self.y.len();
        let first = self.res.len();
        self.res.resize(len, 0.0);
        // The first `p` samples of a stretch have no history: residual 0.
        let first = first.max(p);
        if first >= len {
            return;
        }
        let (y, a) = (&self.y, &self.model);
        let r = &mut self.res[first..len];
        r.copy_from_slice(&y[first..len]);
        // One slice update per coefficient, so it vectorises.
        for (k, ak) in a.iter().enumerate().skip(1).take(p) {
            for (e, v) in r.iter_mut().zip(&y[first - k..len - k]) {
                *e += ak * v;
            }
        }
    }

    /// Drops what lies before `start` (no later frame reads it) once that is a few frames' worth.
    fn trim(&mut self, start: isize) {
        let drop = (start - self.origin) as usize;
        if drop < 4 * self.n {
            return;
        }
        self.y.drain(..drop);
        self.res.drain(..drop);
        self.origin = start;
    }

    /// GCIs of the frame whose analysed part starts at `b0` in the kept arrays: the largest residual peaks of the dominant polarity, at least `min_distance`
    /// apart. The glottal pulse is skewed, so its closing peak is the larger extreme; taking the
    /// larger one per frame makes the result independent of the recording's polarity.
    fn find_gcis(&mut self, b0: usize) -> bool {
        let n = self.n;
        let e = &self.res[b0..b0 + n];
        // Four lanes each, so the comparisons don't wait on one another.
        let (mut lo4, mut hi4) = ([0.0f64; 4], [0.0f64; 4]);
        let chunks = e.chunks_exact(4);
        for &v in chunks.remainder() {
            lo4[0] = if v < lo4[0] { v } else { lo4[0] };
            hi4[0] = if v > hi4[0] { v } else { hi4[0] };
        }
        for ch in chunks {
            for l in 0..4 {
                lo4[l] = if ch[l] < lo4[l] { ch[l] } else { lo4[l] };
                hi4[l] = if ch[l] > hi4[l] { ch[l] } else { hi4[l] };
            }
        }
        let lo = lo4.iter().fold(0.0f64, |a, &b| if b < a { b } else { a });
        let hi = hi4.iter().fold(0.0f64, |a, &b| if b > a { b } else { a });
        let top = (-lo).max(hi);
        if !(top.is_finite() && top > 0.0) {
            return false;
        }
        let thr = PEAK_THRESHOLD * top;
        self.peaks.clear();
        // The threshold test comes first: it is rarely passed, so the branch predicts well.
        // One loop per polarity, so the samples need no sign flip.
        if -lo >= hi {
            for (i, w) in e.windows(3).enumerate() {
                if w[1] <= -thr && w[1] <= w[0] && w[1] < w[2] {
                    self.peaks.push((i + 1, -w[1]));
                }
            }
        } else {
            for (i, w) in e.windows(3).enumerate() {
                if w[1] >= thr && w[1] >= w[0] && w[1] > w[2] {
                    self.peaks.push((i + 1, w[1]));
                }
            }
        }
        self.peaks.sort_unstable_by(|a, b| b.1.total_cmp(&a.1));
        self.gcis.clear();
        // A peak is taken unless one taken before lies within `min_distance` of it: each taken
        // one blocks its neighbourhood, so the test is one lookup.
        let md = self.min_distance;
        self.blocked.clear();
        self.blocked.resize(n, false);
        for &(i, _) in &self.peaks {
            if !self.blocked[i] {
                self.gcis.push(i);
                let (a, b) = (i.saturating_sub(md), (i + md + 1).min(n));
                self.blocked[a..b].fill(true);
            }
        }
        self.gcis.sort_unstable();
        self.gcis.len() >= 2
    }

    /// The runs of weight 1 (frame coordinates): after each GCI, from `PQ·T` for `DQ·T`
    /// samples, `T` the distance to the next GCI (the previous one for the last); plus the run
    /// after the GCI one period before the first.
    fn weight_runs(&mut self) {
        self.runs.clear();
        let n = self.n as isize;
        let g = &self.gcis;
        let (skip, min_run) = (self.min_skip, self.min_run);
        let run = |k: isize, t: f64| {
            // Positive lengths: `+ 0.5` and truncation round as `round` does, without libm.
            let a = k + ((POSITION_QUOTIENT * t).max(skip) + 0.5) as isize;
            let len = (DURATION_QUOTIENT * t)
                .max(min_run)
                .min(MAX_RUN_QUOTIENT * t);
            let b = a + (len + 0.5) as isize;
            (a.clamp(0, n) as usize, b.clamp(0, n) as usize)
        };
        let first_t = (g[1] - g[0]) as f64;
        let mut push = |r: (usize, usize)| {
            // Runs never overlap (GCIs are ordered, PQ + DQ < 1), but clamping can empty them.
            if r.1 > r.0 {
                self.runs.push(r);
            }
        };
        push(run(g[0] as isize - (first_t + 0.5) as isize, first_t));
        for i in 0..g.len() {
            let t = if i + 1 < g.len() {
                g[i + 1] - g[i]
            } else {
                g[i] - g[i - 1]
            };
            push(run(g[i] as isize, t as f64));
        }
    }

    /// `cov[i][j] = Σ over the runs of y[k−i]·y[k−j]`, the frame's analysed part starting at
    /// `b0` in the kept arrays. The first row comes from the running sums; the rest from the
    /// shift recursion `C[i+1][j+1] = C[i][j] + Σ_runs (h_i·h_j − t_i·t_j)`, with `h`, `t` the
    /// samples just before a run's start and end. False when the runs hold too few samples to
    /// determine the model.
    fn covariance(&mut self, b0: usize) -> bool {
        let p = self.order;
        let m = p + 1;
        let total: usize = self.runs.iter().map(|(a, b)| b - a).sum();
        if total < 2 * m {
            return false;
        }
        let (c, d, y) = (&mut self.cov, &mut self.corr, &self.y);
        c.iter_mut().for_each(|v| *v = 0.0);
        d.iter_mut().for_each(|v| *v = 0.0);
        let (mut head, mut tail) = ([0.0f64; MAX_ORDER], [0.0f64; MAX_ORDER]);
        match m {
            9 => first_row::<9>(y, &self.runs, b0, c),
            11 => first_row::<11>(y, &self.runs, b0, c),
            13 => first_row::<13>(y, &self.runs, b0, c),
            _ => first_row_any(y, &self.runs, b0, m, c),
        }
        for &(a, b) in &self.runs {
            let (a, b) = (a + b0, b + b0);
            for i in 0..p {
                head[i] = y[a - 1 - i];
                tail[i] = y[b - 1 - i];
            }
            for i in 0..p {
                let (hi, ti) = (head[i], tail[i]);
                let row = &mut d[i * m + i..i * m + p];
                for (dj, (hj, tj)) in row.iter_mut().zip(head[i..p].iter().zip(&tail[i..p])) {
                    *dj += hi * hj - ti * tj;
                }
            }
        }
        for i in 0..p {
            for j in i..p {
                c[(i + 1) * m + j + 1] = c[i * m + j] + d[i * m + j];
            }
        }
        for i in 0..m {
            for j in 0..i {
                c[i * m + j] = c[j * m + i];
            }
        }
        c.iter().all(|v| v.is_finite()) && c[0] > 1e-30
    }
}

/// `row[j] = Σ over the runs (offset by `b0`) of y[k]·y[k−j]`, `j < M`: one pass over the
/// samples with `M` accumulators (in registers when `M` is known), rather than `M` short dot
/// products per run.
fn first_row<const M: usize>(y: &[f64], runs: &[(usize, usize)], b0: usize, row: &mut [f64]) {
    let mut acc = [0.0f64; M];
    for &(a, b) in runs {
        for k in a + b0..b + b0 {
            let v = y[k];
            let past = &y[k + 1 - M..=k];
            for j in 0..M {
                acc[j] += v * past[M - 1 - j];
            }
        }
    }
    row[..M].copy_from_slice(&acc);
}

/// [`first_row`] for any `m`.
fn first_row_any(y: &[f64], runs: &[(usize, usize)], b0: usize, m: usize, row: &mut [f64]) {
    for &(a, b) in runs {
        for k in a + b0..b + b0 {
            let v = y[k];
            for (j, r) in row.iter_mut().enumerate().take(m) {
                *r += v * y[k - j];
            }
        }
    }
}

/// [`solve`] for a fixed order: the matrix on the stack, the loops unrolled (3 % of the whole
/// formant analysis faster than the general one at order 10, measured; the same numbers).
fn solve_fixed<const P: usize>(cov: &[f64], out: &mut Vec<f64>) -> bool {
    let m = P + 1;
    let mut l = [[0.0f64; P]; P];
    let mut y = [0.0f64; P];
    let mut trace = 0.0;
    for i in 0..P {
        l[i].copy_from_slice(&cov[(i + 1) * m + 1..(i + 1) * m + m]);
        y[i] = -cov[(i + 1) * m];
        trace += l[i][i];
    }
    let ridge = 1e-9 * trace;
    for (i, row) in l.iter_mut().enumerate() {
        row[i] += ridge;
    }
    for k in 0..P {
        let d = l[k][k];
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        l[k][k] = d;
        let inv = 1.0 / d;
        y[k] *= inv;
        let yk = y[k];
        // Column k below the diagonal, scaled: the trailing update reads it by row.
        let mut col = [0.0f64; P];
        for i in k + 1..P {
            l[i][k] *= inv;
            col[i] = l[i][k];
        }
        for i in k + 1..P {
            let lik = col[i];
            y[i] -= lik * yk;
            for (lij, cj) in l[i][k + 1..=i].iter_mut().zip(&col[k + 1..=i]) {
                *lij -= lik * cj;
            }
        }
    }
    for i in (0..P).rev() {
        let mut acc = y[i];
        for k in i + 1..P {
            acc -= l[k][i] * y[k];
        }
        y[i] = acc / l[i][i];
    }
    if !y.iter().all(|v| v.is_finite()) {
        return false;
    }
    out.clear();
    out.push(1.0);
    out.extend_from_slice(&y);
    true
}

/// Solves `C[1..,1..]·a = −C[1..,0]` (Cholesky, with a tiny ridge) for `[1, a₁, …, a_p]` into
/// `out`; false (and `out` untouched) when `C` is not positive definite.
/// Right-looking: each column updates the trailing block with independent multiply-adds (no
/// long chains of dependent sums).
fn solve(cov: &[f64], p: usize, l: &mut [f64], out: &mut Vec<f64>) -> bool {
    match p {
        8 => return solve_fixed::<8>(cov, out),
        10 => return solve_fixed::<10>(cov, out),
        12 => return solve_fixed::<12>(cov, out),
        _ => {}
    }
    let m = p + 1;
    let trace: f64 = (1..m).map(|i| cov[i * m + i]).sum();
    let ridge = 1e-9 * trace;
    // Row-major p×p copy of C[1..,1..] (lower triangle used), factored in place.
    for i in 0..p {
        l[i * p..i * p + p].copy_from_slice(&cov[(i + 1) * m + 1..(i + 1) * m + m]);
        l[i * p + i] += ridge;
    }
    let mut y = [0.0f64; MAX_ORDER];
    for (i, v) in y.iter_mut().enumerate().take(p) {
        *v = -cov[(i + 1) * m];
    }
    for k in 0..p {
        let d = l[k * p + k];
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        l[k * p + k] = d;
        let inv = 1.0 / d;
        for i in k + 1..p {
            l[i * p + k] *= inv;
        }
        // Forward substitution rides along: y_k is final once column k is.
        y[k] *= inv;
        let yk = y[k];
        for i in k + 1..p {
            let lik = l[i * p + k];
            y[i] -= lik * yk;
            for j in k + 1..=i {
                l[i * p + j] -= lik * l[j * p + k];
            }
        }
    }
    for i in (0..p).rev() {
        let mut acc = y[i];
        for k in i + 1..p {
            acc -= l[k * p + i] * y[k];
        }
        y[i] = acc / l[i * p + i];
    }
    if !y[..p].iter().all(|v| v.is_finite()) {
        return false;
    }
    out.clear();
    out.push(1.0);
    out.extend_from_slice(&y[..p]);
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::roots::roots;

    const FS: f64 = 10_000.0;

    /// A voice at `f0` through resonances `(Hz, bandwidth Hz)`: Rosenberg glottal pulses (an
    /// opening over 40 % of the period, a closing over 16 % that ends abruptly, then a closed
    /// phase where the tract rings freely); the excitation is the flow derivative, as in voice.
    fn voice(f0: f64, formants: &[(f64, f64)], n: usize, sign: f64) -> Vec<f64> {
        use std::f64::consts::PI;
        let t0 = FS / f0;
        let (tp, tn) = (0.4 * t0, 0.16 * t0);
        let src: Vec<f64> = (0..n)
            .map(|i| {
                let t = (i as f64) % t0;
                if t < tp {
                    PI / (2.0 * tp) * (PI * t / tp).sin()
                } else if t < tp + tn {
                    -PI / (2.0 * tn) * (PI * (t - tp) / (2.0 * tn)).sin()
                } else {
                    0.0
                }
            })
            .collect();
        let mut y = src;
        for &(f, b) in formants {
            let r = (-std::f64::consts::PI * b / FS).exp();
            let th = 2.0 * std::f64::consts::PI * f / FS;
            let (a1, a2) = (-2.0 * r * th.cos(), r * r);
            let mut out = vec![0.0; n];
            for i in 0..n {
                let y1 = if i > 0 { out[i - 1] } else { 0.0 };
                let y2 = if i > 1 { out[i - 2] } else { 0.0 };
                out[i] = y[i] - a1 * y1 - a2 * y2;
            }
            y = out;
        }
        y.iter().map(|v| sign * v).collect()
    }

    /// `n` uniform values in −0.5..0.5 from a 64-bit LCG (reproducible, no dependency).
    fn noise(seed: u64, n: usize) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect()
    }

    /// Frequencies of the model's resonances narrower than 500 Hz, ascending.
    fn formants_of(a: &[f64]) -> Vec<f64> {
        let mut f: Vec<f64> = roots(a)
            .iter()
            .filter(|z| z.im > 0.0 && -z.norm().ln() * FS / std::f64::consts::PI < 500.0)
            .map(|z| z.im.atan2(z.re) * FS / (2.0 * std::f64::consts::PI))
            .collect();
        f.sort_by(f64::total_cmp);
        f
    }

    /// Runs the analyser over consecutive frames of `y` (no pre-emphasis) and returns the last
    /// frame's model.
    fn analyse(y: &[f64], q: &mut Qcp) -> Option<Vec<f64>> {
        let (n, p) = (q.n, q.order);
        let x: Vec<f32> = y.iter().map(|v| *v as f32).collect();
        let mut last = None;
        let mut start = 0;
        while start + n + p <= y.len() {
            last = q
                .lpc(Span::whole(&x), start as isize, 0.0, 0.0)
                .map(<[f64]>::to_vec);
            start += 100;
        }
        last
    }

    #[test]
    fn finds_the_resonances_of_a_high_voice_where_plain_lpc_is_pulled() {
        let truth = [(400.0, 60.0), (2000.0, 100.0), (2900.0, 150.0)];
        let y = voice(300.0, &truth, 2000, 1.0);
        // The model order of the tract (noise-free free decay leaves spare poles arbitrary).
        let mut q = Qcp::new(FS, 250, 6);
        let model = analyse(&y, &mut q).expect("voiced");
        let f = formants_of(&model);
        assert_eq!(f.len(), 3, "{f:?}");
        for (got, (want, _)) in f.iter().zip(truth) {
            assert!((got - want).abs() < 0.01 * want, "{f:?}");
        }
        // Ordinary LPC of the same frame is bent by the source.
        let last = (y.len() - 256) / 100 * 100;
        let b0 = (last as isize - q.origin) as usize + 6;
        let plain = q.ordinary(b0).expect("lpc");
        let g = formants_of(&plain.a);
        let err = |v: &[f64]| (v[0] - truth[0].0).abs();
        assert!(g.is_empty() || err(&g) > 5.0 * err(&f), "{g:?} vs {f:?}");
    }

    #[test]
    fn the_recording_polarity_does_not_matter() {
        let truth = [(600.0, 80.0), (1100.0, 90.0), (2600.0, 150.0)];
        let up = analyse(&voice(140.0, &truth, 3000, 1.0), &mut Qcp::new(FS, 250, 8));
        let down = analyse(&voice(140.0, &truth, 3000, -1.0), &mut Qcp::new(FS, 250, 8));
        let (up, down) = (up.expect("voiced"), down.expect("voiced"));
        for (a, b) in up.iter().zip(&down) {
            assert!((a - b).abs() < 1e-9, "{up:?} vs {down:?}");
        }
    }

    #[test]
    fn covariance_over_runs_is_the_weighted_sum() {
        // Pseudo-random signal; runs set by hand.
        let y = noise(12345, 400);
        let (n, p) = (250, 8);
        let mut q = Qcp::new(FS, n, p);
        q.y = y.clone();
        q.runs = vec![(0, 17), (40, 91), (120, 121), (200, 250)];
        let b0 = 30;
        assert!(q.covariance(b0));
        let m = p + 1;
        for i in 0..m {
            for j in 0..m {
                let want: f64 = q
                    .runs
                    .iter()
                    .flat_map(|&(a, b)| a + b0..b + b0)
                    .map(|k| y[k - i] * y[k - j])
                    .sum();
                assert!((q.cov[i * m + j] - want).abs() < 1e-12, "{i},{j}");
            }
        }
    }

    #[test]
    fn unvoiced_and_silent_frames() {
        // Noise has no two clear pulses: ordinary LPC, finite.
        let mut q = Qcp::new(FS, 250, 8);
        let model = analyse(&noise(99, 1500), &mut q).expect("noise has a model");
        assert!(model.iter().all(|v| v.is_finite()) && model[0] == 1.0);
        // Digital silence has none, and a gap starts a new stretch.
        let mut q = Qcp::new(FS, 250, 8);
        let mut x = vec![0.0f32; 10_258];
        assert!(q.lpc(Span::whole(&x), 0, 0.97, 0.0).is_none());
        let v = voice(200.0, &[(700.0, 80.0), (1200.0, 90.0)], 258, 1.0);
        for (d, s) in x[10_000..].iter_mut().zip(&v) {
            *d = *s as f32;
        }
        assert!(q.lpc(Span::whole(&x), 10_000, 0.97, 0.0).is_some());
        assert_eq!(q.origin, 10_000);
    }
}

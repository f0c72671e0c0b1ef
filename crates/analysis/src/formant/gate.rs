//! What the analysis at every ceiling shares, measured on the input signal as it arrives: each
//! frame's loudness (it does not need the resampled signal, so the gate comes first and silent
//! frames cost nothing but their loudness), the loudest frame, and the signal's mean.

use super::span::Span;
use super::{FormantOptions, LpcMethod};
use crate::frame::{frame_centre, frame_count};

/// The gate of a whole signal.
pub(super) struct Gate {
    pub loudness_db: Vec<f32>,
    pub max_db: f32,
    /// The signal's mean (0 unless the closed-phase method takes it out).
    pub dc: f32,
}

impl Gate {
    /// Whether frame `i` is silence.
    pub fn silent(&self, i: usize, silence_db: f32) -> bool {
        let l = self.loudness_db[i];
        l < self.max_db - silence_db || l <= -100.0
    }
}

/// Builds the [`Gate`] block by block: each frame is measured once its window has arrived.
pub(super) struct GateBuilder {
    fs: f64,
    step_s: f64,
    /// The effective window in input samples.
    len: usize,
    loudness_db: Vec<f32>,
    wants_dc: bool,
    /// The mean's eight partial sums (sample `k` in lane `k % 8`, the last incomplete group of
    /// eight added apart), in the order a whole-signal sum in eight lanes adds them.
    lanes: [f64; 8],
    /// Samples not yet in `lanes`: the last incomplete group of eight.
    pending: [f32; 8],
    /// Samples taken into the mean so far.
    seen: usize,
}

impl GateBuilder {
    pub fn new(sample_rate: u32, opts: &FormantOptions) -> Self {
        let fs = f64::from(sample_rate);
        Self {
            fs,
            step_s: opts.step_s,
            len: ((opts.window_s * fs).round() as usize).max(1),
            loudness_db: Vec::new(),
            wants_dc: opts.method == LpcMethod::QuasiClosedPhase,
            lanes: [0.0; 8],
            pending: [0.0; 8],
            seen: 0,
        }
    }

    /// The window `(start, end)` of frame `i`, unclamped.
    fn window(&self, i: usize) -> (isize, isize) {
        let c = (frame_centre(i, self.step_s) * self.fs).round() as isize;
        (
            c - (self.len / 2) as isize,
            c + (self.len - self.len / 2) as isize,
        )
    }

    /// Takes in what `x` holds past what came before, and measures the frames whose windows
    /// it holds; at `eof` (`x.len` is then the signal's length) every remaining frame.
    pub fn advance(&mut self, x: Span, eof: bool) {
        let held = x.base + x.samples.len();
        if held > self.seen {
            self.add_to_mean(&x.samples[self.seen - x.base..]);
        }
        let n = if eof {
            frame_count(x.len as f64 / self.fs, self.step_s)
        } else {
            usize::MAX
        };
        while self.loudness_db.len() < n {
            let (start, end) = self.window(self.loudness_db.len());
            if !eof && end > held as isize {
                break;
            }
            let clamp = |v: isize| v.clamp(0, x.len as isize) as usize;
            let (start, end) = (clamp(start), clamp(end));
            let db = match x.slice(start as isize, end - start) {
                Some(s) if end > start => level_db(s, self.len),
                _ => -120.0,
            };
            self.loudness_db.push(db);
        }
        if eof {
            self.loudness_db.truncate(n);
        }
    }

    /// Adds the samples after the `seen` ones to the mean's lanes.
    fn add_to_mean(&mut self, mut x: &[f32]) {
        // Complete the pending group first, then whole groups of eight at once.
        while !self.seen.is_multiple_of(8) && !x.is_empty() {
            self.push_pending(x[0]);
            x = &x[1..];
        }
        let groups = x.chunks_exact(8);
        let rest = groups.remainder();
        for g in groups {
            for (l, v) in self.lanes.iter_mut().zip(g) {
                *l += f64::from(*v);
            }
        }
        self.seen += x.len() - rest.len();
        for &v in rest {
            self.push_pending(v);
        }
    }

    fn push_pending(&mut self, v: f32) {
        let slot = self.seen % 8;
        self.pending[slot] = v;
        self.seen += 1;
        if slot == 7 {
            for (l, v) in self.lanes.iter_mut().zip(&self.pending) {
                *l += f64::from(*v);
            }
        }
    }

    /// The first sample a frame still to be measured reads.
    pub fn needs_from(&self) -> usize {
        self.window(self.loudness_db.len()).0.max(0) as usize
    }

    pub fn finish(self) -> Gate {
        let max_db = self.loudness_db.iter().copied().fold(-120.0f32, f32::max);
        let dc = if self.wants_dc && self.seen > 0 {
            let tail: f64 = self.pending[..self.seen % 8]
                .iter()
                .map(|v| f64::from(*v))
                .sum();
            ((self.lanes.iter().sum::<f64>() + tail) / self.seen as f64) as f32
        } else {
            0.0
        };
        Gate {
            loudness_db: self.loudness_db,
            max_db,
            dc,
        }
    }
}

/// RMS level in dB of `x` as part of a window of `len` samples (eight partial sums in `f32`,
/// fine for a level in dB, so it vectorises).
fn level_db(x: &[f32], len: usize) -> f32 {
    let mut acc = [0.0f32; 8];
    let chunks = x.chunks_exact(8);
    let tail: f32 = chunks.remainder().iter().map(|v| v * v).sum();
    for ch in chunks {
        for l in 0..8 {
            acc[l] += ch[l] * ch[l];
        }
    }
    let ms = f64::from(acc.iter().sum::<f32>() + tail) / len as f64;
    (10.0 * ms.max(1e-12).log10()).max(-120.0) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formant::span::Window;

    /// Mean of a signal in eight partial sums: what the gate's running lanes must equal.
    fn mean(x: &[f32]) -> f32 {
        let mut acc = [0.0f64; 8];
        let chunks = x.chunks_exact(8);
        let tail: f64 = chunks.remainder().iter().map(|v| f64::from(*v)).sum();
        for ch in chunks {
            for l in 0..8 {
                acc[l] += f64::from(ch[l]);
            }
        }
        ((acc.iter().sum::<f64>() + tail) / x.len() as f64) as f32
    }

    #[test]
    fn block_by_block_is_the_whole_signal_at_once() {
        let mut s = 7u64;
        let x: Vec<f32> = (0..48_013)
            .map(|i| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
                let noise = (s >> 40) as f32 / (1u64 << 24) as f32 - 0.5;
                noise * if (i / 4000) % 3 == 0 { 0.0001 } else { 0.3 } + 0.0001
            })
            .collect();
        let opts = FormantOptions::default();
        let mut whole = GateBuilder::new(16_000, &opts);
        whole.advance(Span::whole(&x), true);
        let whole = whole.finish();
        for block in [1, 7, 8, 1000, 4096] {
            let mut g = GateBuilder::new(16_000, &opts);
            let mut w = Window::default();
            for b in x.chunks(block) {
                w.push(b);
                g.advance(w.span(w.end()), false);
                w.forget_before(g.needs_from());
            }
            g.advance(w.span(x.len()), true);
            let g = g.finish();
            assert_eq!(g.loudness_db, whole.loudness_db, "blocks of {block}");
            assert_eq!(
                (g.max_db, g.dc),
                (whole.max_db, whole.dc),
                "blocks of {block}"
            );
        }
        assert_eq!(whole.dc, mean(&x));
        assert_eq!(whole.loudness_db.len(), 301);
        // Loud and quiet stretches are told apart.
        assert!(whole.silent(10, 30.0) && !whole.silent(30, 30.0));
    }
}

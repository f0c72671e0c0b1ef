//! The part of a signal the formant analysis holds: the whole of it for audio in memory, a
//! sliding stretch of it when a file is read block by block.

/// Samples `base..base + samples.len()` of a signal of `len` samples. Reads outside `0..len`
/// are zeros (windows reaching past either end), as are reads past what is held: the lazily
/// resampled signal is zero where no frame asked for it.
#[derive(Clone, Copy)]
pub(crate) struct Span<'a> {
    pub samples: &'a [f32],
    pub base: usize,
    pub len: usize,
}

impl<'a> Span<'a> {
    /// A whole signal.
    pub fn whole(samples: &'a [f32]) -> Self {
        Self {
            samples,
            base: 0,
            len: samples.len(),
        }
    }

    /// Sample `t`. Samples before `base` are gone: reading one is a bug.
    #[inline]
    pub fn at(&self, t: isize) -> f32 {
        if t < 0 || t as usize >= self.len {
            return 0.0;
        }
        let k = t as usize;
        debug_assert!(
            k >= self.base,
            "sample {k} was forgotten (held from {})",
            self.base
        );
        self.samples
            .get(k.wrapping_sub(self.base))
            .copied()
            .unwrap_or(0.0)
    }

    /// Copies samples `start..start + out.len()` into `out` (zeros outside the signal).
    pub fn extract(&self, start: isize, out: &mut [f64]) {
        match self.slice(start, out.len()) {
            Some(v) => {
                for (o, v) in out.iter_mut().zip(v) {
                    *o = f64::from(*v);
                }
            }
            None => {
                for (k, o) in out.iter_mut().enumerate() {
                    *o = f64::from(self.at(start + k as isize));
                }
            }
        }
    }

    /// Samples `start..start + n` as a slice, where they all lie in the signal and are held.
    #[inline]
    pub fn slice(&self, start: isize, n: usize) -> Option<&'a [f32]> {
        if start < self.base as isize || start as usize + n > self.len {
            return None;
        }
        let k = start as usize - self.base;
        self.samples.get(k..k + n)
    }
}

/// A sliding stretch of a signal: samples are appended at the end and forgotten at the front.
#[derive(Default)]
pub(crate) struct Window {
    base: usize,
    buf: Vec<f32>,
}

/// Samples forgotten at once at least (so the front is not moved for every block).
const FORGET_AT_ONCE: usize = 1 << 14;

impl Window {
    /// One past the last sample held.
    pub fn end(&self) -> usize {
        self.base + self.buf.len()
    }

    /// Appends samples at the end.
    pub fn push(&mut self, samples: &[f32]) {
        self.buf.extend_from_slice(samples);
    }

    /// Appends what `read` pushes onto the held samples, and returns what it returns.
    pub fn append_with<T>(&mut self, read: impl FnOnce(&mut Vec<f32>) -> T) -> T {
        read(&mut self.buf)
    }

    /// Appends zeros up to sample `end`.
    pub fn pad_to(&mut self, end: usize) {
        if end > self.end() {
            self.buf.resize(end - self.base, 0.0);
        }
    }

    /// Room for the samples from the end up to `end`, zeroed, to be written in place.
    pub fn grow_to(&mut self, end: usize) -> &mut [f32] {
        let from = self.buf.len();
        self.pad_to(end);
        &mut self.buf[from..]
    }

    /// No sample before `t` will be read again.
    pub fn forget_before(&mut self, t: usize) {
        let drop = t.saturating_sub(self.base).min(self.buf.len());
        if drop >= FORGET_AT_ONCE.max(self.buf.len() / 2) {
            self.buf.drain(..drop);
            self.base += drop;
        }
    }

    /// What is held, in a signal of `len` samples.
    pub fn span(&self, len: usize) -> Span<'_> {
        Span {
            samples: &self.buf,
            base: self.base,
            len,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_window_reads_like_the_whole_signal_where_it_holds_it() {
        let x: Vec<f32> = (0..100_000).map(|i| (i % 977) as f32).collect();
        let whole = Span::whole(&x);
        let mut w = Window::default();
        for block in x.chunks(3000) {
            w.push(block);
            let from = w.end().saturating_sub(5000);
            let s = w.span(x.len());
            for t in [from as isize - 1, from as isize, w.end() as isize - 1] {
                if t >= s.base as isize {
                    assert_eq!(s.at(t), whole.at(t), "{t}");
                }
            }
            assert_eq!(s.slice(from as isize, 100), whole.slice(from as isize, 100));
            let (mut a, mut b) = ([0.0; 64], [0.0; 64]);
            s.extract(w.end() as isize - 64, &mut a);
            whole.extract(w.end() as isize - 64, &mut b);
            assert_eq!(a, b);
            w.forget_before(from);
            assert!(w.span(x.len()).base <= from);
        }
        // Something was forgotten, and reads past either end are zeros.
        let s = w.span(x.len());
        assert!(s.base > 0);
        assert_eq!((s.at(-1), s.at(x.len() as isize)), (0.0, 0.0));
        let mut edge = [1.0; 4];
        whole.extract(-2, &mut edge);
        assert_eq!(edge, [0.0, 0.0, 0.0, 1.0]);
        assert!(s.slice(x.len() as isize - 10, 11).is_none());
        assert!(s.slice(s.base as isize - 1, 2).is_none());
    }
}

//! Sample-rate conversion with rubato, in a streaming form whose output does not depend on how the
//! input is split into blocks (so offline and streaming analysis agree exactly).
//!
//! Rational rate pairs with a small common period (16 k ↔ 11.025 k, 44.1 k, 48 k, 8 k, 192 k…) use
//! rubato's FFT resampler; others fall back to its windowed-sinc resampler. The resampler's own
//! delay is removed, so output sample `k` sits at time `k / rate_out` like the input's.

use crate::{Error, Result};
use rubato::{
    FftFixedIn, SincFixedIn, SincInterpolationParameters, SincInterpolationType, VecResampler,
    WindowFunction,
};

/// Largest input period (samples) for which the FFT resampler is used.
const MAX_FFT_PERIOD: usize = 2048;

/// Block-size-independent streaming resampler for mono `f32`.
pub struct StreamResampler {
    inner: Option<Box<dyn VecResampler<f32>>>,
    rate_in: u32,
    rate_out: u32,
    chunk: usize,
    buf_in: Vec<f32>,
    /// Output samples still to drop (the resampler's delay).
    skip: usize,
    consumed: u64,
    produced: u64,
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 { a } else { gcd(b, a % b) }
}

fn rs_err(e: impl std::fmt::Display) -> Error {
    Error::Parameter(format!("resampler: {e}"))
}

impl StreamResampler {
    /// A resampler from `rate_in` to `rate_out` (identity when they are equal).
    pub fn new(rate_in: u32, rate_out: u32) -> Result<Self> {
        Self::with_chunk(rate_in, rate_out, 0.01)
    }

    /// Like [`new`](Self::new) with about `chunk_s` of input per internal block: longer blocks
    /// are faster (offline), shorter ones add less latency (streaming).
    pub fn with_chunk(rate_in: u32, rate_out: u32, chunk_s: f64) -> Result<Self> {
        let chunk_in = ((f64::from(rate_in) * chunk_s.clamp(0.001, 10.0)) as usize).max(1);
        super::check_rate(rate_in).map_err(Error::Parameter)?;
        super::check_rate(rate_out).map_err(Error::Parameter)?;
        let (inner, chunk): (Option<Box<dyn VecResampler<f32>>>, usize) = if rate_in == rate_out {
            (None, 0)
        } else {
            let (ri, ro) = (rate_in as usize, rate_out as usize);
            let period = ri / gcd(ri, ro);
            if period <= MAX_FFT_PERIOD {
                // About 10 ms of input per chunk keeps the added streaming latency small.
                let chunk = period * (chunk_in / period).max(1);
                let r = FftFixedIn::<f32>::new(ri, ro, chunk, 1, 1).map_err(rs_err)?;
                (Some(Box::new(r)), chunk)
            } else {
                let params = SincInterpolationParameters {
                    sinc_len: 128,
                    f_cutoff: 0.92,
                    oversampling_factor: 128,
                    interpolation: SincInterpolationType::Linear,
                    window: WindowFunction::BlackmanHarris2,
                };
                let chunk = chunk_in.max(64);
                let r = SincFixedIn::<f32>::new(ro as f64 / ri as f64, 1.0, params, chunk, 1)
                    .map_err(rs_err)?;
                (Some(Box::new(r)), chunk)
            }
        };
        let skip = inner.as_ref().map_or(0, |r| r.output_delay());
        Ok(Self {
            inner,
            rate_in,
            rate_out,
            chunk,
            buf_in: Vec::new(),
            skip,
            consumed: 0,
            produced: 0,
        })
    }

    /// Output rate.
    pub fn rate_out(&self) -> u32 {
        self.rate_out
    }

    /// Added latency in seconds (input that must be buffered before output appears).
    pub fn latency_s(&self) -> f64 {
        if self.inner.is_none() {
            return 0.0;
        }
        self.chunk as f64 / f64::from(self.rate_in) + self.skip as f64 / f64::from(self.rate_out)
    }

    /// Feeds samples, returns the output that is final.
    pub fn push(&mut self, samples: &[f32]) -> Result<Vec<f32>> {
        self.consumed += samples.len() as u64;
        let Some(r) = self.inner.as_mut() else {
            self.produced += samples.len() as u64;
            return Ok(samples.to_vec());
        };
        self.buf_in.extend_from_slice(samples);
        let mut out = Vec::new();
        let mut start = 0;
        while self.buf_in.len() - start >= r.input_frames_next() {
            let need = r.input_frames_next();
            let block = vec![self.buf_in[start..start + need].to_vec()];
            let res = r.process(&block, None).map_err(rs_err)?;
            start += need;
            Self::take(&mut self.skip, &mut out, &res[0]);
        }
        self.buf_in.drain(..start);
        self.produced += out.len() as u64;
        Ok(out)
    }

    fn take(skip: &mut usize, out: &mut Vec<f32>, res: &[f32]) {
        let drop = (*skip).min(res.len());
        *skip -= drop;
        out.extend_from_slice(&res[drop..]);
    }

    /// Flushes: returns the rest, so the total is `round(n_in · rate_out / rate_in)` samples.
    pub fn finish(mut self) -> Result<Vec<f32>> {
        let total = (self.consumed as f64 * f64::from(self.rate_out) / f64::from(self.rate_in))
            .round() as u64;
        let Some(r) = self.inner.as_mut() else {
            return Ok(Vec::new());
        };
        let mut out = Vec::new();
        let mut pending = std::mem::take(&mut self.buf_in);
        let mut guard = 0;
        while self.produced + (out.len() as u64) < total && guard < 64 {
            guard += 1;
            let need = r.input_frames_next();
            let mut block = vec![0.0f32; need];
            let n = pending.len().min(need);
            block[..n].copy_from_slice(&pending[..n]);
            pending.drain(..n);
            let res = r.process(&[block], None).map_err(rs_err)?;
            Self::take(&mut self.skip, &mut out, &res[0]);
        }
        out.truncate(total.saturating_sub(self.produced) as usize);
        Ok(out)
    }
}

/// Resamples a whole signal (identity when the rates match).
pub fn resample(samples: &[f32], rate_in: u32, rate_out: u32) -> Result<Vec<f32>> {
    if rate_in == rate_out {
        return Ok(samples.to_vec());
    }
    let mut r = StreamResampler::with_chunk(rate_in, rate_out, 0.02)?;
    let mut out = r.push(samples)?;
    out.extend(r.finish()?);
    Ok(out)
}

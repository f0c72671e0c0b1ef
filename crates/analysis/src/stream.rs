//! Streaming analysis for games: push audio blocks as they arrive, get mouth-shape weights for
//! each animation frame as soon as it is final.
//!
//! # Framing and latency
//!
//! Audio is resampled to 16 kHz. Each animation frame of length `1/fps` is split into
//! `k = ceil(100 / fps)` sub-frames (so the analysis step `h = 1/(k·fps)` is at most 10 ms: 10 ms
//! at 100 fps, 8.3 ms at 60, 30 and 24 fps…). Every sub-frame is analysed with a 25 ms Hann window
//! centred on it; its openness is the median of itself and its two neighbours (one sub-frame of
//! look-ahead), its vowel posterior their mean. A frame's weights are the mean of its sub-frames.
//!
//! Frame `n` (centre `(n + 0.5)/fps`) is therefore final once the audio reaches
//! `(n + 1)/fps + h/2 + 12.5 ms`: the **algorithmic latency from the frame centre is
//! `1/(2·fps) + h/2 + 12.5 ms`**, i.e. 25 ms at 60 fps, 22.5 ms at 100 fps, 33.3 ms at 30 fps
//! (plus the resampler's, [`StreamAnalyzer::latency_s`], about 10–20 ms when the input is not 16 kHz).
//! All state is causal apart from that look-ahead, so offline analysis
//! ([`analyze_acoustic`](crate::acoustic::analyze_acoustic)) is this analyser fed in one block,
//! and any block sizes give the same numbers.

use crate::acoustic::AcousticOptions;
use crate::audio::StreamResampler;
use crate::calibration::Calibration;
use crate::closure::{LevelTracker, NoiseFloor, openness};
use crate::features::{ANALYSIS_RATE, FeatureExtractor, WINDOW_S, window_len};
use crate::frame::frame_count;
use crate::vowel::VowelModel;
use crate::{Error, Result};
use std::collections::VecDeque;

/// Weights of one animation frame: `a i u e o m_b_p`, each in 0..=1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameWeights {
    pub frame: usize,
    /// Frame centre (s).
    pub time: f64,
    pub weights: [f32; 6],
    /// Mean RMS level of the frame's sub-frames (dBFS).
    pub loudness_db: f32,
}

#[derive(Debug, Clone, Copy)]
struct Sub {
    posterior: [f32; 5],
    open: f32,
    loudness_db: f32,
    level_db: f32,
}

/// Incremental analyser (see the module docs for framing and latency).
pub struct StreamAnalyzer {
    opts: AcousticOptions,
    resampler: StreamResampler,
    rate_in: u32,
    samples_in: u64,
    /// 16 kHz samples; `buf[0]` is absolute sample `buf_start`.
    buf: Vec<f32>,
    buf_start: usize,
    total16: usize,
    k: usize,
    sub_step: f64,
    next_sub: usize,
    extractor: FeatureExtractor,
    model: VowelModel,
    level: LevelTracker,
    noise: NoiseFloor,
    /// The calibrated vowels' lowest high-band share (dB).
    high_ref: f32,
    /// Analysed sub-frames not yet final (waiting for their right neighbour).
    window: VecDeque<Sub>,
    prev: Option<Sub>,
    /// Final sub-frames of the frame being assembled.
    acc: Vec<[f32; 7]>,
    next_frame: usize,
    scratch: Vec<f32>,
}

impl StreamAnalyzer {
    /// An analyser for audio at `sample_rate`.
    pub fn new(sample_rate: u32, opts: AcousticOptions) -> Result<Self> {
        opts.validate()?;
        let cal = match &opts.calibration {
            Some(c) => c.clone(),
            None => Calibration::default_speaker()?,
        };
        let model = VowelModel::from_calibration(&cal)?;
        let k = (100.0 / opts.fps).ceil().max(1.0) as usize;
        let sub_step = 1.0 / (opts.fps * k as f64);
        let level = LevelTracker::new(
            Some(cal.level_db),
            opts.closure.level_decay_db_per_s,
            sub_step,
        );
        Ok(Self {
            resampler: StreamResampler::new(sample_rate, ANALYSIS_RATE)?,
            rate_in: sample_rate,
            samples_in: 0,
            buf: Vec::new(),
            buf_start: 0,
            total16: 0,
            k,
            sub_step,
            next_sub: 0,
            extractor: FeatureExtractor::with_split(cal.high_split_hz),
            model,
            level,
            noise: NoiseFloor::new(sub_step),
            high_ref: cal.min_high_ratio_db(),
            window: VecDeque::new(),
            prev: None,
            acc: Vec::with_capacity(k),
            next_frame: 0,
            scratch: vec![0.0; window_len()],
            opts,
        })
    }

    /// Algorithmic latency (s) from a frame's centre to the moment it is returned.
    pub fn latency_s(&self) -> f64 {
        0.5 / self.opts.fps + 0.5 * self.sub_step + 0.5 * WINDOW_S + self.resampler.latency_s()
    }

    /// Feeds audio (mono, at the rate given to [`new`](Self::new)); returns the frames that
    /// became final. Non-finite samples are taken as 0, and magnitudes above
    /// [`MAX_SAMPLE`](crate::audio::MAX_SAMPLE) are clipped to it (a game must not crash on a
    /// bad buffer).
    pub fn push(&mut self, samples: &[f32]) -> Vec<FrameWeights> {
        use crate::audio::MAX_SAMPLE;
        self.samples_in += samples.len() as u64;
        let clean: Vec<f32> = samples
            .iter()
            .map(|v| {
                if v.is_finite() {
                    v.clamp(-MAX_SAMPLE, MAX_SAMPLE)
                } else {
                    0.0
                }
            })
            .collect();
        // The resampler only fails on construction-time errors, which `new` has ruled out.
        let y = self.resampler.push(&clean).unwrap_or_default();
        self.total16 += y.len();
        self.buf.extend_from_slice(&y);
        let mut out = Vec::new();
        self.run(false, usize::MAX, &mut out);
        out
    }

    /// Ends the stream: returns the remaining frames, so the total is `ceil(duration·fps)`.
    pub fn finish(mut self) -> Vec<FrameWeights> {
        let rest = std::mem::replace(
            &mut self.resampler,
            match StreamResampler::new(ANALYSIS_RATE, ANALYSIS_RATE) {
                Ok(r) => r,
                Err(_) => return Vec::new(),
            },
        );
        let y = rest.finish().unwrap_or_default();
        self.total16 += y.len();
        self.buf.extend_from_slice(&y);
        let duration = self.samples_in as f64 / f64::from(self.rate_in);
        let frames = frame_count(duration, 1.0 / self.opts.fps);
        let mut out = Vec::new();
        self.run(true, frames * self.k, &mut out);
        out
    }

    fn run(&mut self, end: bool, total_subs: usize, out: &mut Vec<FrameWeights>) {
        let n = window_len();
        let fs = f64::from(ANALYSIS_RATE);
        loop {
            if self.next_sub >= total_subs {
                break;
            }
            let centre = ((self.next_sub as f64 + 0.5) * self.sub_step * fs).round() as isize;
            let start = centre - (n / 2) as isize;
            if !end && start + n as isize > self.total16 as isize {
                break;
            }
            for (j, s) in self.scratch.iter_mut().enumerate() {
                let i = start + j as isize;
                *s = if i >= self.buf_start as isize
                    && ((i as usize) - self.buf_start) < self.buf.len()
                {
                    self.buf[i as usize - self.buf_start]
                } else {
                    0.0
                };
            }
            let f = self.extractor.features(&self.scratch);
            let scores = self.model.scores(&f.mfcc);
            let level = self.level.update(f.loudness_db);
            let floor = self.noise.update(f.loudness_db);
            // A frame that does not stand out of the background (a steady hiss) is no speech.
            let open = NoiseFloor::gate(f.loudness_db, floor)
                * openness(
                    &self.opts.closure,
                    f.loudness_db,
                    level,
                    scores.nearest_d2,
                    f.high_ratio_db - self.high_ref,
                );
            self.window.push_back(Sub {
                posterior: scores.posterior,
                open,
                loudness_db: f.loudness_db,
                level_db: level,
            });
            self.next_sub += 1;
            if self.window.len() >= 2 {
                self.finalise_one(out);
            }
        }
        // Keep only the samples the next window still needs (once per call: draining per
        // sub-frame would be quadratic in a long block).
        let keep_from =
            ((self.next_sub as f64 + 0.5) * self.sub_step * fs).round() as isize - (n / 2) as isize;
        if keep_from > self.buf_start as isize {
            let drop = ((keep_from as usize) - self.buf_start).min(self.buf.len());
            self.buf.drain(..drop);
            self.buf_start += drop;
        }
        if end {
            while !self.window.is_empty() {
                self.finalise_one(out);
            }
        }
    }

    /// Finalises the oldest pending sub-frame (its right neighbour, if any, is `window[1]`).
    fn finalise_one(&mut self, out: &mut Vec<FrameWeights>) {
        let Some(cur) = self.window.pop_front() else {
            return;
        };
        let prev = self.prev.unwrap_or(cur);
        let next = self.window.front().copied().unwrap_or(cur);
        let mut o = [prev.open, cur.open, next.open];
        o.sort_by(f32::total_cmp);
        let open = o[1];
        let mut post = [0f32; 5];
        for (v, p) in post.iter_mut().enumerate() {
            *p = (prev.posterior[v] + cur.posterior[v] + next.posterior[v]) / 3.0;
        }
        let pmax = post.iter().copied().fold(0.0f32, f32::max).max(1e-6);
        let mut w = [0f32; 7];
        let mut sum = 0.0;
        for v in 0..5 {
            w[v] = open * post[v] / pmax;
            sum += w[v];
        }
        if sum > 1.0 {
            for x in &mut w[..5] {
                *x /= sum;
            }
        }
        // Closed lips inside speech; at rest (far below the speech level) no shape at all.
        let in_speech = 1.0 / (1.0 + (-(cur.loudness_db - cur.level_db + 45.0) / 4.0).exp());
        w[5] = ((1.0 - open) * in_speech).clamp(0.0, 1.0);
        w[6] = cur.loudness_db;
        self.prev = Some(cur);
        self.acc.push(w);
        if self.acc.len() == self.k {
            let k = self.acc.len() as f32;
            let mut weights = [0f32; 6];
            for (s, wt) in weights.iter_mut().enumerate() {
                let v = self.acc.iter().map(|a| a[s]).sum::<f32>() / k;
                *wt = if v.is_finite() {
                    v.clamp(0.0, 1.0)
                } else {
                    0.0
                };
            }
            let loud = self.acc.iter().map(|a| a[6]).sum::<f32>() / k;
            out.push(FrameWeights {
                frame: self.next_frame,
                time: (self.next_frame as f64 + 0.5) / self.opts.fps,
                weights,
                loudness_db: if loud.is_finite() { loud } else { -120.0 },
            });
            self.next_frame += 1;
            self.acc.clear();
        }
    }
}

impl AcousticOptions {
    pub(crate) fn validate(&self) -> Result<()> {
        if !(self.fps.is_finite() && (1.0..=1000.0).contains(&self.fps)) {
            return Err(Error::Parameter(format!(
                "fps {} is outside 1..=1000",
                self.fps
            )));
        }
        Ok(())
    }
}

//! The front end frame by frame (Julius's `RealTimeMFCC`, `WMP_deltabuf_*`, `CMN_realtime`).
//!
//! Statics, deltas and accelerations are exactly the batch ones (same code, same edge
//! replication once [`FrontendStream::finish`] says where the utterance ends). Only CMN differs:
//! batch subtracts the mean over the whole utterance, which a stream cannot know, so each frame
//! has the MAP estimate `(Σ_{s≤t} c_s + w·prior) / (t + 1 + w)` subtracted (Julius's MAP-CMN,
//! weight `w` = 100 frames by default). After each utterance the prior becomes the mean of the
//! latest utterances covering at least 500 frames (Julius's `CMN_realtime_update`), unless
//! updating is switched off. With no prior at all (Julius's first utterance without `-cmnload`)
//! the running mean of the frames so far is used.
//!
//! Julius starts its first utterance with no prior; here the kit's conditions start from a
//! built-in prior (the development corpus's cepstral mean), so the first frames are not pulled
//! to zero. On the corpus (fresh stream per file) the cepstra differ from batch by a mean |Δ| of
//! 1.8 in the first second, 1.0 in the second, 0.5 in the fourth, 0.25 after six; the frame
//! classification with the model is the same as batch's to 0.2 points.
//!
//! Frames: like batch, frame `i` needs samples up to `i·shift + window` (Julius's on-the-fly
//! path waits for one more sample than that, so it can end one frame short of its batch mode).

use super::core::{Analyzer, Layout, Scratch, regression};
use super::{Features, Frontend, assemble};
use std::collections::VecDeque;

/// Julius's default MAP-CMN weight of the prior, in frames (`-cmnmapweight`).
pub const DEFAULT_CMN_WEIGHT: f32 = 100.0;

/// Julius's `CPMAX`: frames of past utterances the updated prior is averaged over (at least).
const CMN_HISTORY_FRAMES: usize = 500;

/// Cepstral mean of c1..c12 (before CMN) over the 64 sentences of the development corpus
/// (Open JTalk "Mei", four simulated speakers, 261 s), brought to −20 dBFS by
/// [`super::level_gain`] first; used as the MAP-CMN prior for the kit's conditions (Julius's
/// defaults) until an utterance has been seen. Over the 64 files each value varies with a
/// standard deviation of 1.1 to 4.3.
pub(super) const KIT_CMN_PRIOR: [f32; 12] = [
    -10.232, -3.056, -5.638, -7.863, -6.070, -4.668, -6.038, -2.973, -4.893, -1.499, -1.900, -0.065,
];

/// Streaming twin of [`Frontend::batch`]: push samples as they come, get feature frames with a
/// delay of `delta_window` (+ `accel_window`) frames plus one window; [`FrontendStream::finish`]
/// flushes the last frames.
pub struct FrontendStream {
    fe: Frontend,
    scratch: Scratch,
    /// Samples not yet consumed; `pending[0]` is the first sample of the next frame.
    pending: Vec<f32>,
    /// Samples still to skip before the next frame (only when the shift exceeds the window).
    skip: usize,
    /// Frames whose statics have been computed.
    n_static: usize,
    /// Statics (and, with `_A`, deltas) of recent frames; front = frame `base`.
    statics: VecDeque<Vec<f32>>,
    deltas: VecDeque<Vec<f32>>,
    static_base: usize,
    delta_base: usize,
    /// Frames whose deltas / accelerations / outputs are done.
    n_delta: usize,
    n_out: usize,
    cmn: Cmn,
}

struct Cmn {
    dims: usize,
    sum: Vec<f64>,
    count: usize,
    prior: Option<Vec<f32>>,
    weight: f32,
    update: bool,
    /// Past utterances, newest first: cepstral sums and frame counts.
    history: VecDeque<(Vec<f64>, usize)>,
}

impl Cmn {
    fn apply(&mut self, v: &mut [f32]) {
        self.count += 1;
        for d in 0..self.dims {
            self.sum[d] += f64::from(v[d]);
            let mean = match &self.prior {
                Some(p) => {
                    (self.sum[d] + f64::from(self.weight) * f64::from(p[d]))
                        / (self.count as f64 + f64::from(self.weight))
                }
                None => self.sum[d] / self.count as f64,
            };
            v[d] = (f64::from(v[d]) - mean) as f32;
        }
    }

    /// End of an utterance: the prior becomes the mean of this and earlier utterances, the
    /// newest first, until they cover `CMN_HISTORY_FRAMES`.
    fn end_utterance(&mut self) {
        if self.count == 0 {
            return;
        }
        let cur = (
            std::mem::replace(&mut self.sum, vec![0.0; self.dims]),
            self.count,
        );
        self.count = 0;
        if !self.update {
            return;
        }
        self.history.push_front(cur);
        let mut total = vec![0f64; self.dims];
        let mut frames = 0usize;
        let mut used = 0usize;
        for (s, n) in &self.history {
            for (t, v) in total.iter_mut().zip(s) {
                *t += v;
            }
            frames += n;
            used += 1;
            if frames >= CMN_HISTORY_FRAMES {
                break;
            }
        }
        self.history.truncate(used);
        self.prior = Some(total.iter().map(|t| (t / frames as f64) as f32).collect());
    }
}

impl FrontendStream {
    /// A stream for `fe`'s conditions. The CMN prior is the corpus mean (weight
    /// [`DEFAULT_CMN_WEIGHT`]) for the kit's conditions, none otherwise.
    pub fn new(fe: Frontend) -> Self {
        let l = fe.layout;
        let dims = l.cmn_dims();
        let prior = (is_kit(&fe) && dims == KIT_CMN_PRIOR.len()).then(|| KIT_CMN_PRIOR.to_vec());
        let scratch = fe.analyzer.scratch();
        Self {
            fe,
            scratch,
            pending: Vec::new(),
            skip: 0,
            n_static: 0,
            statics: VecDeque::new(),
            deltas: VecDeque::new(),
            static_base: 0,
            delta_base: 0,
            n_delta: 0,
            n_out: 0,
            cmn: Cmn {
                dims,
                sum: vec![0.0; dims],
                count: 0,
                prior,
                weight: DEFAULT_CMN_WEIGHT,
                update: true,
                history: VecDeque::new(),
            },
        }
    }

    /// Sets the MAP-CMN prior (c1..cN and c0 where present, e.g. from
    /// [`Frontend::cepstral_mean`] of a calibration recording) and its weight in frames; `None`
    /// for Julius's no-prior behaviour (running mean). A prior of the wrong length is ignored.
    pub fn with_cmn_prior(mut self, prior: Option<Vec<f32>>, weight: f32) -> Self {
        self.cmn.prior = prior.filter(|p| p.len() == self.cmn.dims);
        self.cmn.weight = if weight.is_finite() {
            weight.max(0.0)
        } else {
            0.0
        };
        self
    }

    /// Whether [`FrontendStream::finish`] replaces the prior by the mean of the latest
    /// utterances (Julius's default; `-cmnnoupdate` switches it off).
    pub fn with_cmn_update(mut self, update: bool) -> Self {
        self.cmn.update = update;
        self
    }

    /// The current CMN prior.
    pub fn cmn_prior(&self) -> Option<&[f32]> {
        self.cmn.prior.as_deref()
    }

    pub fn frontend(&self) -> &Frontend {
        &self.fe
    }

    /// Frames output so far in this utterance (the index of the next frame).
    pub fn frames_out(&self) -> usize {
        self.n_out
    }

    /// Feeds samples (at the model's rate, nominally in [-1, 1]) and returns the frames that
    /// became ready, in order.
    pub fn push(&mut self, samples: &[f32]) -> Features {
        let skip = self.skip.min(samples.len());
        self.skip -= skip;
        self.pending.extend_from_slice(&samples[skip..]);
        let (w, sh) = (self.fe.cond.window, self.fe.cond.shift);
        let mut used = 0;
        while self.pending.len() - used >= w {
            let mut v = vec![0f32; self.fe.layout.baselen];
            let an: &Analyzer = &self.fe.analyzer;
            an.compute(&self.pending[used..used + w], &mut v, &mut self.scratch);
            self.statics.push_back(v);
            self.n_static += 1;
            used += sh;
        }
        if used > self.pending.len() {
            self.skip = used - self.pending.len();
            self.pending.clear();
        } else {
            self.pending.drain(..used);
        }
        let mut out = Features::new(self.fe.layout.veclen);
        self.emit(false, &mut out);
        out
    }

    /// Ends the utterance: returns the remaining frames (the last ones computed with the edge
    /// replicated, as batch does), updates the CMN prior, and makes the stream ready for the
    /// next utterance.
    pub fn finish(&mut self) -> Features {
        let mut out = Features::new(self.fe.layout.veclen);
        self.emit(true, &mut out);
        self.cmn.end_utterance();
        self.pending.clear();
        self.skip = 0;
        self.statics.clear();
        self.deltas.clear();
        self.n_static = 0;
        self.static_base = 0;
        self.delta_base = 0;
        self.n_delta = 0;
        self.n_out = 0;
        out
    }

    fn emit(&mut self, last: bool, out: &mut Features) {
        let l: Layout = self.fe.layout;
        let (dw, aw) = (self.fe.cond.delta_window, self.fe.cond.accel_window);
        if self.n_static == 0 {
            return;
        }
        let final_static = self.n_static - 1;
        loop {
            let t = self.n_out;
            if t >= self.n_static {
                break;
            }
            // Deltas up to frame t (+ aw with accelerations) must be known.
            let need_delta = if l.accel { t + aw } else { t };
            while l.delta && self.n_delta <= need_delta.min(final_static) {
                let d = self.n_delta;
                if !last && d + dw > final_static {
                    break;
                }
                let mut v = vec![0f32; l.baselen];
                let (sb, st) = (self.static_base, &self.statics);
                regression(|i| &st[i - sb], d, final_static, dw, &mut v);
                self.deltas.push_back(v);
                self.n_delta += 1;
            }
            if l.delta && self.n_delta <= t {
                break;
            }
            if l.accel && !last && self.n_delta <= t + aw {
                break;
            }
            let mut acc = None;
            if l.accel {
                let mut v = vec![0f32; l.baselen];
                let (db, dl) = (self.delta_base, &self.deltas);
                regression(|i| &dl[i - db], t, final_static, aw, &mut v);
                acc = Some(v);
            }
            let mut vec = Vec::with_capacity(l.veclen);
            let st = &self.statics[t - self.static_base];
            let d = l.delta.then(|| self.deltas[t - self.delta_base].as_slice());
            assemble(&l, st, d, acc.as_deref(), &mut vec);
            if l.cmn {
                self.cmn.apply(&mut vec);
            }
            out.data.extend_from_slice(&vec);
            self.n_out += 1;
            self.trim();
        }
    }

    /// Drops statics and deltas no later frame needs.
    fn trim(&mut self) {
        let l = self.fe.layout;
        let (dw, aw) = (self.fe.cond.delta_window, self.fe.cond.accel_window);
        let t = self.n_out;
        // The next delta to compute is n_delta; it reaches back dw frames (never below 0).
        let keep_static = if l.delta {
            self.n_delta.min(t).saturating_sub(dw)
        } else {
            t
        };
        while self.static_base < keep_static && !self.statics.is_empty() {
            self.statics.pop_front();
            self.static_base += 1;
        }
        let keep_delta = if l.accel { t.saturating_sub(aw) } else { t };
        while self.delta_base < keep_delta && !self.deltas.is_empty() {
            self.deltas.pop_front();
            self.delta_base += 1;
        }
    }
}

/// The kit's conditions (Julius's defaults) apart from the kind's qualifiers.
fn is_kit(fe: &Frontend) -> bool {
    let c = &fe.cond;
    let d = super::super::model::AnalysisConditions::default();
    c.sample_rate == d.sample_rate
        && c.window == d.window
        && c.shift == d.shift
        && c.preemph == d.preemph
        && c.lifter == d.lifter
        && c.fbank == d.fbank
        && c.cepstra == d.cepstra
        && c.hipass.is_none()
        && c.lopass.is_none()
        && !c.use_power
        && !c.zmean_frame
        && !c.kind.c0
}

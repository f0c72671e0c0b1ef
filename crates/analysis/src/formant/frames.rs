//! The formant candidates of every frame at one ceiling, as the input signal arrives: the
//! signal is resampled to twice the ceiling span by span, only around the frames that pass the
//! gate, and forgotten behind the frames, so a file's analysis holds a few frames of it.

use super::gate::Gate;
use super::polyphase::Polyphase;
use super::span::{Span, Window};
use super::{CandidateAnalyser, FormantOptions};
use crate::frame::frame_centre;
use crate::tracker::{Candidate, Lowest};

/// How frames at the analysis rate get their samples.
enum Source {
    /// They read the input (its rate is already twice the ceiling, or it was resampled whole).
    Input,
    /// The polyphase resampler fills `out`, samples `..done` so far (zeros where no frame
    /// asked for them).
    Resampled {
        rs: Polyphase,
        out: Window,
        done: usize,
    },
}

pub(super) struct CeilingFrames {
    pub ceiling: f64,
    fs: f64,
    step_s: f64,
    silence_db: f32,
    source: Source,
    /// Length of the signal at the analysis rate.
    len: usize,
    /// Length of the input.
    len_in: usize,
    an: CandidateAnalyser,
    /// The samples a frame centred at 0 reads, `lo..hi`.
    span: (isize, isize),
    /// Per frame, the candidates the tracker reads.
    pub candidates: Vec<Lowest>,
    /// One frame's candidates, all of them, before the tracker's share is kept.
    scratch: Vec<Candidate>,
}

impl CeilingFrames {
    /// Frames at `ceiling` over an input of `len_in` samples at `rate_in`; `None` when the input
    /// must first be resampled whole ([`Self::over_resampled`]): the polyphase filter does not
    /// take this pair of rates, or `fast_resample` is off.
    pub fn new(
        rate_in: u32,
        len_in: usize,
        opts: &FormantOptions,
        gate: &Gate,
        ceiling: f64,
    ) -> Option<Self> {
        let fs_out = analysis_rate(ceiling);
        if rate_in == fs_out {
            return Some(Self::over_resampled(len_in, opts, gate, ceiling));
        }
        if !opts.fast_resample {
            return None;
        }
        let rs = Polyphase::new(rate_in, fs_out, len_in)?;
        let len = rs.len_out();
        let source = Source::Resampled {
            rs,
            out: Window::default(),
            done: 0,
        };
        Some(Self::with_source(source, len, len_in, opts, gate, ceiling))
    }

    /// Frames that read an input already at the analysis rate, `len` samples long.
    pub fn over_resampled(len: usize, opts: &FormantOptions, gate: &Gate, ceiling: f64) -> Self {
        Self::with_source(Source::Input, len, len, opts, gate, ceiling)
    }

    fn with_source(
        source: Source,
        len: usize,
        len_in: usize,
        opts: &FormantOptions,
        gate: &Gate,
        ceiling: f64,
    ) -> Self {
        let fs = f64::from(analysis_rate(ceiling));
        let an = CandidateAnalyser::new(fs, opts).with_dc(gate.dc);
        Self {
            ceiling,
            fs,
            step_s: opts.step_s,
            silence_db: opts.silence_db,
            source,
            len,
            len_in,
            span: an.span(),
            an,
            candidates: Vec::with_capacity(gate.loudness_db.len()),
            scratch: Vec::new(),
        }
    }

    fn centre(&self, i: usize) -> isize {
        (frame_centre(i, self.step_s) * self.fs).round() as isize
    }

    /// The analysis-rate samples frame `i` asks for (a sample more on each side than it reads).
    fn wants(&self, i: usize) -> (isize, isize) {
        let c = self.centre(i);
        (c + self.span.0 - 1, c + self.span.1 + 1)
    }

    /// Analyses the frames whose samples the input `x` holds (`x.len` is the input's length);
    /// at `eof`, all of them.
    pub fn advance(&mut self, x: Span, gate: &Gate, eof: bool) {
        let held = (x.base + x.samples.len()) as isize;
        while self.candidates.len() < gate.loudness_db.len() {
            let i = self.candidates.len();
            self.scratch.clear();
            if !gate.silent(i, self.silence_db) {
                let (lo, hi) = self.wants(i);
                let c = self.centre(i);
                let cands = &mut self.scratch;
                match &mut self.source {
                    Source::Input => {
                        if !eof && hi.min(self.len as isize) > held {
                            break;
                        }
                        self.an.candidates(x, c, cands);
                    }
                    Source::Resampled { rs, out, done } => {
                        let s = (lo.max(0) as usize).max(*done).min(self.len);
                        let e = (hi.max(0) as usize).min(self.len);
                        if e > s {
                            if !eof && rs.input_end(e).min(self.len_in) as isize > held {
                                break;
                            }
                            out.pad_to(s);
                            rs.fill(x, s, out.grow_to(e));
                            *done = e;
                        }
                        self.an.candidates(out.span(self.len), c, cands);
                    }
                }
            }
            self.candidates.push(Lowest::of(&self.scratch));
            let next = self.wants(i + 1).0.max(0) as usize;
            if let Source::Resampled { out, .. } = &mut self.source {
                out.forget_before(next);
            }
        }
    }

    /// The first input sample a frame still to come reads.
    pub fn needs_from(&self) -> usize {
        let next = self.wants(self.candidates.len()).0.max(0) as usize;
        match &self.source {
            Source::Input => next,
            Source::Resampled { rs, done, .. } => rs.input_start(next.max(*done)),
        }
    }
}

/// The analysis rate of a ceiling: twice it.
pub(super) fn analysis_rate(ceiling: f64) -> u32 {
    (2.0 * ceiling).round() as u32
}

//! A second opinion on the phone loop's vowels from context-dependent models.
//!
//! The loop's monophones score a vowel the same whatever surrounds it; real speech colours every
//! vowel by its neighbours (an /a/ after /k/ is not an /a/ before /m/). [`relabel_vowels`] keeps
//! the loop's segmentation and, left to right, gives each vowel the candidate (every vowel, short
//! and long) whose triphone in its context, together with the neighbours' triphones in the
//! contexts that candidate gives them, best explains the frames of the three phones (the loop's
//! own choice keeps a small head start, [`LOOP_PRIOR`]). It costs a
//! few Viterbi passes over short spans per vowel, against a triphone loop's search over every
//! phone in every context.
//!
//! Only vowels are re-chosen: consonants, and with them the closures, stay the loop's (where they
//! were re-chosen too, the development sets' closure figures moved by up to 6 points, either way).

use super::model::AcousticModel;
use super::packed::PackedModel;
use super::phoneloop::{Kind, kind};
use super::triphone::ContextModel;
use rustc_hash::FxHashMap;

/// The log-likelihood (natural log) a candidate must beat the loop's own vowel by to replace it:
/// the loop's choice counts as evidence too, and a near tie leaves it alone, so that a small
/// change in the signal (20 dB more quantisation noise) does not flip vowels either way. Chosen
/// among 0, 2, 5 and 10 on the development sets (corpus, realvoice): 5 kept the gains and the
/// level test within a point.
pub const LOOP_PRIOR: f32 = 5.0;

/// One decoded phone: its name and its frames `start..end`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Segment {
    pub phone: String,
    pub start: usize,
    pub end: usize,
}

/// The phone as a neighbour's context: pauses and the utterance's edges are none.
fn context(phone: &str) -> Option<&str> {
    (!matches!(kind(phone), Kind::Begin | Kind::End | Kind::Pause)).then_some(phone)
}

/// Re-chooses each vowel of `segs` (frames of `frames`, `dim` values each, the context model's
/// front end) by the context model, keeping every boundary.
pub fn relabel_vowels(ctx: &ContextModel, frames: &[f32], dim: usize, segs: &mut [Segment]) {
    let model = &ctx.model;
    let vowels: Vec<&str> = model
        .hmms
        .iter()
        .map(|h| h.name.as_str())
        .filter(|n| kind(n) == Kind::Vowel)
        .collect();
    let packed = PackedModel::new(model);
    let mut scores = Scores::new(&packed, frames, dim);
    for i in 0..segs.len() {
        if kind(&segs[i].phone) != Kind::Vowel {
            continue;
        }
        // Nothing before the left neighbour is read again.
        scores.forget_before(i.checked_sub(1).map_or(0, |j| segs[j].start));
        let near = |j: Option<usize>| j.and_then(|j| segs.get(j)).and_then(|s| context(&s.phone));
        let (ll, l) = (near(i.checked_sub(2)), near(i.checked_sub(1)));
        let (r, rr) = (near(Some(i + 1)), near(Some(i + 2)));
        let mut best: Option<(f32, &str)> = None;
        for &v in &vowels {
            let Some(own) = ctx.list.resolve(l, v, r) else {
                continue;
            };
            let mut total = scores.span(model, own, segs[i].start, segs[i].end);
            // The neighbours in the context this candidate gives them.
            if let Some(h) = l.and_then(|lp| ctx.list.resolve(ll, lp, Some(v))) {
                total += scores.span(model, h, segs[i - 1].start, segs[i - 1].end);
            }
            if let Some(h) = r.and_then(|rp| ctx.list.resolve(Some(v), rp, rr)) {
                total += scores.span(model, h, segs[i + 1].start, segs[i + 1].end);
            }
            if v == segs[i].phone {
                total += LOOP_PRIOR;
            }
            if total > best.map_or(f32::NEG_INFINITY, |b| b.0) {
                best = Some((total, v));
            }
        }
        if let Some((_, v)) = best.filter(|b| b.1 != segs[i].phone) {
            segs[i].phone = v.to_string();
        }
    }
}

/// State scores on frames and best paths through HMMs over spans of frames, each computed once.
/// States sharing a set of Gaussians (a tied-mixture codebook) share its densities per frame. A
/// state scores by its best mixture component (the Viterbi approximation of the mixture sum:
/// no exponentials, and on the development sets within 0.8 points of the full sum either way).
struct Scores<'a> {
    packed: &'a PackedModel,
    frames: &'a [f32],
    dim: usize,
    /// ln b(state, frame), by the best component.
    states: FxHashMap<(u32, u32), f32>,
    /// A Gaussian set's densities at a frame.
    sets: FxHashMap<(u32, u32), Box<[f32]>>,
    /// The best path through an HMM over frames `start..end`.
    spans: FxHashMap<(u32, u32, u32), f32>,
    /// Entries kept after the last clean-up: the next one waits until the tables have doubled.
    kept: usize,
}

impl<'a> Scores<'a> {
    fn new(packed: &'a PackedModel, frames: &'a [f32], dim: usize) -> Self {
        Self {
            packed,
            frames,
            dim,
            states: FxHashMap::default(),
            sets: FxHashMap::default(),
            spans: FxHashMap::default(),
            kept: 0,
        }
    }

    /// Drops what was computed for frames before `t` once the tables have grown enough to be
    /// worth the sweep: memory stays flat in the length of the audio.
    fn forget_before(&mut self, t: usize) {
        let size = self.states.len() + self.sets.len() + self.spans.len();
        if size < (1 << 14).max(2 * self.kept) {
            return;
        }
        let t = t as u32;
        self.states.retain(|k, _| k.0 >= t);
        self.sets.retain(|k, _| k.0 >= t);
        self.spans.retain(|k, _| k.1 >= t);
        self.kept = self.states.len() + self.sets.len() + self.spans.len();
    }

    fn state(&mut self, t: usize, state: usize) -> f32 {
        let key = (t as u32, state as u32);
        if let Some(v) = self.states.get(&key) {
            return *v;
        }
        let (set, len) = self.packed.set_of(state);
        let x = &self.frames[t * self.dim..(t + 1) * self.dim];
        let packed = self.packed;
        let dens = self.sets.entry((t as u32, set as u32)).or_insert_with(|| {
            let mut d = vec![0f32; len].into_boxed_slice();
            packed.set_densities(set, x, &mut d);
            d
        });
        let v = self.packed.best_term(state, dens);
        self.states.insert(key, v);
        v
    }

    /// The best path through HMM `h` over frames `start..end`, entered at the first frame and
    /// left after the last (−inf where the HMM cannot span them).
    fn span(&mut self, model: &AcousticModel, h: usize, start: usize, end: usize) -> f32 {
        let key = (h as u32, start as u32, end as u32);
        if let Some(v) = self.spans.get(&key) {
            return *v;
        }
        let hmm = &model.hmms[h];
        let n = hmm.states.len();
        let ninf = f32::NEG_INFINITY;
        let mut dp = vec![ninf; n];
        let mut next = vec![ninf; n];
        for (j, d) in dp.iter_mut().enumerate() {
            let a = hmm.trans.get(0, j + 1);
            if a > ninf && start < end {
                *d = a + self.state(start, hmm.states[j]);
            }
        }
        for t in start + 1..end {
            for (j, nx) in next.iter_mut().enumerate() {
                let best = (0..n)
                    .map(|i| dp[i] + hmm.trans.get(i + 1, j + 1))
                    .fold(ninf, f32::max);
                *nx = if best > ninf {
                    best + self.state(t, hmm.states[j])
                } else {
                    ninf
                };
            }
            std::mem::swap(&mut dp, &mut next);
        }
        let v = (0..n)
            .map(|j| dp[j] + hmm.trans.get(j + 1, hmm.trans.n - 1))
            .fold(ninf, f32::max);
        self.spans.insert(key, v);
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::am::decode::tests::toy;
    use crate::am::triphone::HmmList;
    use std::path::Path;

    /// Toy phones "x" (1-D mean 0) and "y" (mean 10) as the only "vowels" is not possible (the
    /// phone kinds are Japanese), so the toy renames them `a` and `i`.
    fn vowels() -> ContextModel {
        let mut model = toy();
        model.hmms[0].name = "a".into();
        model.hmms[1].name = "i".into();
        let list = HmmList::parse("", &model, Path::new("list")).unwrap();
        ContextModel { model, list }
    }

    #[test]
    fn a_vowel_takes_the_model_that_fits_its_frames() {
        let ctx = vowels();
        // Frames near 10 ("i"), labelled "a" by a first pass; then frames near 0 labelled "a".
        let frames = [9.5, 10.2, 10.1, 0.1, -0.2, 0.3];
        let mut segs = vec![
            Segment {
                phone: "a".into(),
                start: 0,
                end: 3,
            },
            Segment {
                phone: "a".into(),
                start: 3,
                end: 6,
            },
        ];
        relabel_vowels(&ctx, &frames, 1, &mut segs);
        assert_eq!(segs[0].phone, "i");
        assert_eq!(segs[1].phone, "a");
        assert_eq!((segs[0].start, segs[0].end, segs[1].end), (0, 3, 6));
    }

    #[test]
    fn the_score_tables_are_swept_without_changing_a_score() {
        let ctx = vowels();
        let packed = PackedModel::new(&ctx.model);
        let frames: Vec<f32> = (0..40_000).map(|t| (t % 7) as f32).collect();
        let mut s = Scores::new(&packed, &frames, 1);
        let first = s.span(&ctx.model, 0, 10, 20);
        for t in (0..39_000).step_by(3) {
            s.span(&ctx.model, 1, t, t + 3);
            s.forget_before(t);
        }
        assert!(s.states.len() + s.sets.len() + s.spans.len() < 1 << 16);
        assert!(!s.spans.contains_key(&(0, 10, 20)));
        assert_eq!(s.span(&ctx.model, 0, 10, 20), first);
    }
}

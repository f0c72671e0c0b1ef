//! A second opinion on the phone loop's vowels and lip closures from context-dependent models.
//!
//! The loop's monophones score a phone the same whatever surrounds it; real speech colours every
//! phone by its neighbours (an /a/ after /k/ is not an /a/ before /m/, and where the lips or the
//! tongue close shows mostly in the neighbouring vowels' transitions). [`relabel`] keeps the
//! loop's segmentation and, left to right, gives each phone it re-examines the candidate whose
//! triphone in its context, together with the neighbours' triphones in the contexts that
//! candidate gives them, best explains the frames of the three phones (the loop's own vowel
//! keeps a small head start, [`LOOP_PRIOR`]; its consonant none against the twin,
//! [`TWIN_PRIOR`]). It costs a few Viterbi passes over short spans per
//! phone, against a triphone loop's search over every phone in every context.
//!
//! Re-examined: every vowel (candidates: every vowel, short and long), and every consonant that
//! has a lip-closing twin of the same manner ([`closing_twin`]: `n` or `m`, `t`/`k` or `p`,
//! `d`/`g`/`r`/`w`/`z` or `b`), the place being what the monophones confuse and the context
//! tells. Other consonants, and the closures the loop found, stay. On the development sets,
//! re-choosing every consonant among all of them moved the closure figures by up to 6 points
//! either way (commonvoice lost a `my` to `n`), and letting any consonant become a closure put
//! one speaker's vowel frames closed over 4 %; the twins alone gained closures (corpus 90.3 →
//! 91.9 %, pdaa 90.0 → 95.3 %) with vowel frames closed unchanged (corpus) or +0.1 (pdaa).

use super::model::AcousticModel;
use super::packed::PackedModel;
use super::phoneloop::{Kind, kind};
use super::triphone::ContextModel;
use rustc_hash::FxHashMap;

/// The log-likelihood (natural log) a vowel must beat the loop's own vowel by to replace it:
/// the loop's choice counts as evidence too, and a near tie leaves it alone, so that a small
/// change in the signal (20 dB more quantisation noise) does not flip phones either way. Chosen
/// among 0, 2, 5 and 10 on the development sets (corpus, realvoice): 5 kept the gains and the
/// level test within a point.
pub const LOOP_PRIOR: f32 = 5.0;

/// The head start of the loop's own consonant against its lip-closing twin: none. Where the lips
/// or the tongue closed is what the monophones cannot tell (the reason for asking the triphones),
/// so the loop's pick carries no evidence, and a head start only passed its flips under a small
/// change of the signal on. Chosen among 0, 2, 5 and 10 on the development sets: 0 gained
/// closures (corpus 91.9 → 92.2 %) and brought the 20 dB-quieter corpus's closures within a
/// point (1.6 → 0.6 points off), every other figure within 0.1.
pub const TWIN_PRIOR: f32 = 0.0;

/// One decoded phone: its name and its frames `start..end`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Segment {
    pub phone: String,
    pub start: usize,
    pub end: usize,
}

/// Consonants that do not close the lips, each with the lip closure of the same manner: what the
/// loop may have heard in its place.
const TWINS: [[&str; 2]; 12] = [
    ["n", "m"],
    ["ny", "my"],
    ["t", "p"],
    ["k", "p"],
    ["ky", "py"],
    ["d", "b"],
    ["g", "b"],
    ["r", "b"],
    ["w", "b"],
    ["z", "b"],
    ["gy", "by"],
    ["ry", "by"],
];

/// The consonant and its lip-closing twin ([`TWINS`]), `None` for a phone without one.
fn twins(consonant: &str) -> Option<&'static [&'static str; 2]> {
    TWINS.iter().find(|t| t[0] == consonant)
}

/// The lip closure of the same manner as a consonant that does not close the lips: what the
/// loop may have heard in its place.
pub fn closing_twin(consonant: &str) -> Option<&'static str> {
    twins(consonant).map(|t| t[1])
}

/// The phone as a neighbour's context: pauses and the utterance's edges are none.
fn context(phone: &str) -> Option<&str> {
    (!matches!(kind(phone), Kind::Begin | Kind::End | Kind::Pause)).then_some(phone)
}

/// Re-chooses each vowel of `segs`, and each consonant that has a [`closing_twin`] (frames of
/// `frames`, `dim` values each, the context model's front end), by the context model, keeping
/// every boundary.
pub fn relabel(ctx: &ContextModel, frames: &[f32], dim: usize, segs: &mut [Segment]) {
    let (model, list) = (ctx.model(), ctx.list());
    let vowels: Vec<&str> = model
        .hmms
        .iter()
        .map(|h| h.name.as_str())
        .filter(|n| kind(n) == Kind::Vowel)
        .collect();
    let mut scores = Scores::new(ctx.packed(), frames, dim);
    for i in 0..segs.len() {
        let (candidates, prior): (&[&str], f32) = if kind(&segs[i].phone) == Kind::Vowel {
            (&vowels, LOOP_PRIOR)
        } else {
            match twins(&segs[i].phone) {
                Some(pair) => (pair, TWIN_PRIOR),
                None => continue,
            }
        };
        // Nothing before the left neighbour is read again.
        scores.forget_before(i.checked_sub(1).map_or(0, |j| segs[j].start));
        let near = |j: Option<usize>| j.and_then(|j| segs.get(j)).and_then(|s| context(&s.phone));
        let (ll, l) = (near(i.checked_sub(2)), near(i.checked_sub(1)));
        let (r, rr) = (near(Some(i + 1)), near(Some(i + 2)));
        let mut best: Option<(f32, &str)> = None;
        for &v in candidates {
            let Some(own) = list.resolve(l, v, r) else {
                continue;
            };
            let mut total = scores.span(model, own, segs[i].start, segs[i].end);
            // The neighbours in the context this candidate gives them.
            if let Some(h) = l.and_then(|lp| list.resolve(ll, lp, Some(v))) {
                total += scores.span(model, h, segs[i - 1].start, segs[i - 1].end);
            }
            if let Some(h) = r.and_then(|rp| list.resolve(Some(v), rp, rr)) {
                total += scores.span(model, h, segs[i + 1].start, segs[i + 1].end);
            }
            if v == segs[i].phone {
                total += prior;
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

    /// The toy model's phones "x" (1-D mean 0) and "y" (mean 10) under Japanese names (the
    /// phone kinds are Japanese), with a list of those names.
    fn toy_as(x: &str, y: &str) -> ContextModel {
        let mut model = toy();
        model.hmms[0].name = x.into();
        model.hmms[1].name = y.into();
        let list = HmmList::parse("", &model, Path::new("list")).unwrap();
        ContextModel::new(model, list)
    }

    #[test]
    fn a_vowel_takes_the_model_that_fits_its_frames() {
        let ctx = toy_as("a", "i");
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
        relabel(&ctx, &frames, 1, &mut segs);
        assert_eq!(segs[0].phone, "i");
        assert_eq!(segs[1].phone, "a");
        assert_eq!((segs[0].start, segs[0].end, segs[1].end), (0, 3, 6));
    }

    #[test]
    fn a_consonant_may_become_its_closing_twin_and_a_closure_stays() {
        let ctx = toy_as("n", "m");
        // Frames near 10 ("m") decoded as "n", then frames near 0 ("n") decoded as "m".
        let frames = [9.5, 10.2, 10.1, 0.1, -0.2, 0.3];
        let mut segs = vec![
            Segment {
                phone: "n".into(),
                start: 0,
                end: 3,
            },
            Segment {
                phone: "m".into(),
                start: 3,
                end: 6,
            },
        ];
        relabel(&ctx, &frames, 1, &mut segs);
        assert_eq!(segs[0].phone, "m");
        assert_eq!(segs[1].phone, "m", "a closure the loop found stays");
        assert_eq!(closing_twin("k"), Some("p"));
        assert_eq!(closing_twin("gy"), Some("by"));
        assert_eq!(closing_twin("s"), None);
        assert_eq!(closing_twin("m"), None);
    }

    #[test]
    fn the_score_tables_are_swept_without_changing_a_score() {
        let ctx = toy_as("a", "i");
        let packed = ctx.packed();
        let frames: Vec<f32> = (0..40_000).map(|t| (t % 7) as f32).collect();
        let mut s = Scores::new(packed, &frames, 1);
        let first = s.span(ctx.model(), 0, 10, 20);
        for t in (0..39_000).step_by(3) {
            s.span(ctx.model(), 1, t, t + 3);
            s.forget_before(t);
        }
        assert!(s.states.len() + s.sets.len() + s.spans.len() < 1 << 16);
        assert!(!s.spans.contains_key(&(0, 10, 20)));
        assert_eq!(s.span(ctx.model(), 0, 10, 20), first);
    }
}

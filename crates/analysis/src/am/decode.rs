//! Viterbi decoding over a network of phone HMMs, with a score beam: the one search behind both
//! forced alignment (a chain of the transcript's phones, optional pauses between words) and the
//! phone loop (every phone, Japanese syllable rules as arcs).
//!
//! Token passing: every active HMM state holds its best path score and a pointer into a history of
//! phone entries (which node, at which frame). Observation log-likelihoods are computed once per
//! frame for each model state that an active path needs. Non-emitting "tee" models (an HMM whose
//! entry goes straight to its exit, such as a skippable short pause) are passed through within a
//! frame.

use super::model::{AcousticModel, Hmm};
use super::packed::{LikelihoodCache, PackedModel};

/// One phone instance in a decoding network.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Index into [`AcousticModel::hmms`].
    pub hmm: usize,
    /// Successors with a log penalty (≤ 0; an insertion penalty or a grammar weight).
    pub next: Vec<(usize, f32)>,
}

/// A network: nodes, where paths start (with a log penalty) and which nodes may end them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Network {
    pub nodes: Vec<Node>,
    pub starts: Vec<(usize, f32)>,
    pub finals: Vec<usize>,
}

/// Search settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchOptions {
    /// States scoring more than this below the frame's best are dropped (natural log).
    pub beam: f32,
}

impl Default for SearchOptions {
    fn default() -> Self {
        Self { beam: 400.0 }
    }
}

/// One phone on the best path: frames `start..end` (end exclusive; empty for a tee pass-through).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathSegment {
    pub node: usize,
    pub start: usize,
    pub end: usize,
    /// Path score gained inside this phone (observations + transitions), natural log.
    pub score: f32,
}

/// The best path.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    pub segments: Vec<PathSegment>,
    pub score: f32,
}

#[derive(Debug, Clone, Copy)]
struct Hist {
    node: u32,
    start: u32,
    prev: u32,
    score: f32,
}

const NO_HIST: u32 = u32::MAX;

/// Decodes `frames` (row-major, `dim` values each) through `net`. `None` when no path reaches a
/// final node (the beam pruned every one, or the network cannot cover this many frames).
pub fn viterbi(
    model: &AcousticModel,
    net: &Network,
    frames: &[f32],
    dim: usize,
    opts: SearchOptions,
) -> Option<Path> {
    search(model, net, frames, dim, opts, HISTORY_KEPT_AT_LEAST)
}

/// The history is compacted once it holds this many records and twice as many as the last
/// compaction kept: memory follows the paths still alive (their common past is the decoded
/// phones so far, a few records a second), not every phone entry of the file (one per
/// reachable node per frame: 40 a frame in the phone loop, 64 KB a second of audio).
const HISTORY_KEPT_AT_LEAST: usize = 1 << 16;

/// [`viterbi`], compacting the history from `gc_from` records on.
fn search(
    model: &AcousticModel,
    net: &Network,
    frames: &[f32],
    dim: usize,
    opts: SearchOptions,
    gc_from: usize,
) -> Option<Path> {
    let t_len = frames.len().checked_div(dim).unwrap_or(0);
    if t_len == 0 || net.nodes.is_empty() {
        return None;
    }
    let hmms: Vec<&Hmm> = net.nodes.iter().map(|n| &model.hmms[n.hmm]).collect();
    let mut offset = Vec::with_capacity(net.nodes.len() + 1);
    let mut total = 0usize;
    for h in &hmms {
        offset.push(total);
        total += h.states.len();
    }
    offset.push(total);
    let tee: Vec<f32> = hmms.iter().map(|h| h.trans.get(0, h.trans.n - 1)).collect();

    let ninf = f32::NEG_INFINITY;
    let mut prev = vec![ninf; total];
    let mut prev_h = vec![NO_HIST; total];
    let mut cur = vec![ninf; total];
    let mut cur_h = vec![NO_HIST; total];
    let mut entry = vec![ninf; net.nodes.len()];
    let mut entry_h = vec![NO_HIST; net.nodes.len()];
    let mut exit = vec![ninf; net.nodes.len()];
    let mut exit_h = vec![NO_HIST; net.nodes.len()];
    let mut active: Vec<usize> = Vec::new();
    let mut is_active = vec![false; net.nodes.len()];
    let mut hist: Vec<Hist> = Vec::new();
    let packed = PackedModel::new(model);
    let mut cache = LikelihoodCache::new(&packed);
    let mut touched: Vec<usize> = Vec::new();
    let mut gc_at = gc_from;

    for t in 0..t_len {
        let x = &frames[t * dim..(t + 1) * dim];
        cache.next_frame(t);
        // Entries at frame t: from the exits of frame t − 1, or the network's starts at 0.
        touched.clear();
        if t == 0 {
            for &(n, pen) in &net.starts {
                if pen > entry[n] {
                    if entry[n] == ninf {
                        touched.push(n);
                    }
                    entry[n] = pen;
                    entry_h[n] = NO_HIST;
                }
            }
        } else {
            for &p in &active {
                let e = exit[p];
                if e == ninf {
                    continue;
                }
                for &(q, pen) in &net.nodes[p].next {
                    let s = e + pen;
                    if s > entry[q] {
                        if entry[q] == ninf {
                            touched.push(q);
                        }
                        entry[q] = s;
                        entry_h[q] = exit_h[p];
                    }
                }
            }
        }
        // Record the entries in the history; tee models pass straight through (twice is
        // enough for the networks built here: at most one skippable model between two others).
        let mut k = 0;
        let mut rounds = 0;
        while k < touched.len() {
            let q = touched[k];
            k += 1;
            let h = hist.len() as u32;
            hist.push(Hist {
                node: q as u32,
                start: t as u32,
                prev: entry_h[q],
                score: entry[q],
            });
            entry_h[q] = h;
            if tee[q] > ninf && rounds < 2 * net.nodes.len() {
                rounds += 1;
                let through = entry[q] + tee[q];
                // The pass-through ends at frame t: its successor's history starts at t too.
                let th = hist.len() as u32;
                hist.push(Hist {
                    node: u32::MAX,
                    start: t as u32,
                    prev: h,
                    score: through,
                });
                for &(r, pen) in &net.nodes[q].next {
                    let s = through + pen;
                    if s > entry[r] {
                        if entry[r] == ninf {
                            touched.push(r);
                        } else if touched[..k].contains(&r) {
                            // Already recorded with a worse score: record it again.
                            touched.push(r);
                        }
                        entry[r] = s;
                        entry_h[r] = th;
                    }
                }
            }
        }
        for &q in &touched {
            if !is_active[q] {
                is_active[q] = true;
                active.push(q);
            }
        }

        // Emitting states.
        let mut best = ninf;
        for &k in &active {
            let h = hmms[k];
            let s_n = h.states.len();
            let o = offset[k];
            for j in 0..s_n {
                let mut s = entry[k] + h.trans.get(0, j + 1);
                let mut sh = entry_h[k];
                for i in 0..s_n {
                    let p = prev[o + i];
                    if p == ninf {
                        continue;
                    }
                    let c = p + h.trans.get(i + 1, j + 1);
                    if c > s {
                        s = c;
                        sh = prev_h[o + i];
                    }
                }
                if s > ninf {
                    s += cache.get(h.states[j], x);
                }
                cur[o + j] = s;
                cur_h[o + j] = sh;
                best = best.max(s);
            }
        }
        if best == ninf {
            return None;
        }
        // Beam, exits, and the next frame's active list.
        let floor = best - opts.beam;
        let mut next_active = Vec::with_capacity(active.len());
        for &k in &active {
            let h = hmms[k];
            let s_n = h.states.len();
            let o = offset[k];
            let mut alive = false;
            let mut ex = ninf;
            let mut exh = NO_HIST;
            for j in 0..s_n {
                if cur[o + j] < floor {
                    cur[o + j] = ninf;
                } else {
                    alive = true;
                    let c = cur[o + j] + h.trans.get(j + 1, h.trans.n - 1);
                    if c > ex {
                        ex = c;
                        exh = cur_h[o + j];
                    }
                }
                prev[o + j] = cur[o + j];
                prev_h[o + j] = cur_h[o + j];
                cur[o + j] = ninf;
            }
            exit[k] = ex;
            exit_h[k] = exh;
            entry[k] = ninf;
            if alive {
                next_active.push(k);
            } else {
                is_active[k] = false;
            }
        }
        for &q in &touched {
            entry[q] = ninf;
        }
        active = next_active;
        if hist.len() >= gc_at {
            // Only what the next frames read survives: the active models' live states and exits.
            let kept = compact(
                &mut hist,
                &active,
                &offset,
                &prev,
                &mut prev_h,
                &exit,
                &mut exit_h,
            );
            gc_at = gc_from.max(2 * kept);
        }
    }

    // The best final node's exit after the last frame.
    let mut best = ninf;
    let mut best_h = NO_HIST;
    for &f in &net.finals {
        if is_active[f] && exit[f] > best {
            best = exit[f];
            best_h = exit_h[f];
        }
    }
    if best == ninf {
        return None;
    }
    // Trace back.
    let mut chain = Vec::new();
    let mut h = best_h;
    while h != NO_HIST {
        chain.push(hist[h as usize]);
        h = hist[h as usize].prev;
    }
    chain.reverse();
    let mut segments = Vec::new();
    let mut i = 0;
    while i < chain.len() {
        let c = chain[i];
        if c.node == u32::MAX {
            i += 1;
            continue;
        }
        let (end, end_score) = match chain.get(i + 1) {
            Some(n) => (n.start as usize, n.score),
            None => (t_len, best),
        };
        // A tee pass-through record follows its model's entry directly: the phone is empty.
        segments.push(PathSegment {
            node: c.node as usize,
            start: c.start as usize,
            end,
            score: end_score - c.score,
        });
        i += 1;
    }
    Some(Path {
        segments,
        score: best,
    })
}

/// Drops the history records no live path leads back to and renumbers the rest (in order, so
/// a record's `prev` stays before it); the live pointers, `prev_h` of the active models' live
/// states and `exit_h` of their exits, are renumbered with them. Returns the records kept.
fn compact(
    hist: &mut Vec<Hist>,
    active: &[usize],
    offset: &[usize],
    prev: &[f32],
    prev_h: &mut [u32],
    exit: &[f32],
    exit_h: &mut [u32],
) -> usize {
    let mut keep = vec![false; hist.len()];
    let mut mark = |mut h: u32| {
        while h != NO_HIST && !keep[h as usize] {
            keep[h as usize] = true;
            h = hist[h as usize].prev;
        }
    };
    for &k in active {
        for i in offset[k]..offset[k + 1] {
            if prev[i] > f32::NEG_INFINITY {
                mark(prev_h[i]);
            }
        }
        if exit[k] > f32::NEG_INFINITY {
            mark(exit_h[k]);
        }
    }
    let mut new_index = vec![NO_HIST; hist.len()];
    let mut n = 0;
    for i in 0..hist.len() {
        if keep[i] {
            let mut r = hist[i];
            if r.prev != NO_HIST {
                r.prev = new_index[r.prev as usize];
            }
            hist[n] = r;
            new_index[i] = n as u32;
            n += 1;
        }
    }
    hist.truncate(n);
    let renumber = |h: &mut u32| {
        if *h != NO_HIST {
            *h = new_index[*h as usize];
        }
    };
    for &k in active {
        for i in offset[k]..offset[k + 1] {
            if prev[i] > f32::NEG_INFINITY {
                renumber(&mut prev_h[i]);
            }
        }
        if exit[k] > f32::NEG_INFINITY {
            renumber(&mut exit_h[k]);
        }
    }
    n
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::am::model::{AnalysisConditions, Gaussian, State, Transitions};

    /// A toy model: phones "x" and "y" of one state each (1-D Gaussians at 0 and 10), and a
    /// tee model "sp" that may be skipped.
    pub(crate) fn toy() -> AcousticModel {
        let g = |m: f32| Gaussian {
            mean: vec![m],
            inv_var: vec![1.0],
            gconst: -0.5 * (2.0 * std::f32::consts::PI).ln(),
        };
        let st = |m: f32| State {
            name: None,
            log_weights: vec![0.0],
            mixtures: vec![g(m)].into(),
        };
        let ninf = f32::NEG_INFINITY;
        let one = |stay: f32| Transitions {
            name: None,
            n: 3,
            log_a: vec![
                ninf,
                0.0,
                ninf,
                ninf,
                stay.ln(),
                (1.0 - stay).ln(),
                ninf,
                ninf,
                ninf,
            ],
        };
        let mut tee = one(0.5);
        tee.log_a[1] = 0.5f32.ln();
        tee.log_a[2] = 0.5f32.ln();
        AcousticModel {
            conditions: AnalysisConditions {
                vec_size: 1,
                ..AnalysisConditions::default()
            },
            hmms: vec![
                Hmm {
                    name: "x".into(),
                    states: vec![0],
                    trans: one(0.8),
                },
                Hmm {
                    name: "y".into(),
                    states: vec![1],
                    trans: one(0.8),
                },
                Hmm {
                    name: "sp".into(),
                    states: vec![2],
                    trans: tee,
                },
            ],
            states: vec![st(0.0), st(10.0), st(-10.0)],
        }
    }

    fn chain(model: &AcousticModel, names: &[&str]) -> Network {
        let nodes: Vec<Node> = names
            .iter()
            .enumerate()
            .map(|(i, n)| Node {
                hmm: model.hmm_index(n).unwrap(),
                next: if i + 1 < names.len() {
                    vec![(i + 1, 0.0)]
                } else {
                    vec![]
                },
            })
            .collect();
        Network {
            starts: vec![(0, 0.0)],
            finals: vec![nodes.len() - 1],
            nodes,
        }
    }

    #[test]
    fn a_chain_finds_the_boundaries() {
        let m = toy();
        let frames: Vec<f32> = [0.0; 4]
            .iter()
            .chain(&[10.0; 6])
            .chain(&[0.0; 3])
            .copied()
            .collect();
        let p = viterbi(
            &m,
            &chain(&m, &["x", "y", "x"]),
            &frames,
            1,
            SearchOptions::default(),
        )
        .unwrap();
        let b: Vec<(usize, usize)> = p.segments.iter().map(|s| (s.start, s.end)).collect();
        assert_eq!(b, vec![(0, 4), (4, 10), (10, 13)]);
        let total: f32 = p.segments.iter().map(|s| s.score).sum();
        assert!((total - p.score).abs() < 1e-3);
    }

    #[test]
    fn a_tee_model_is_skipped_or_used() {
        let m = toy();
        let mut net = chain(&m, &["x", "sp", "y"]);
        // x may go straight to y too.
        net.nodes[0].next.push((2, 0.0));
        let with_pause: Vec<f32> = [0.0, 0.0, -10.0, -10.0, 10.0, 10.0].to_vec();
        let p = viterbi(&m, &net, &with_pause, 1, SearchOptions::default()).unwrap();
        let seq: Vec<(usize, usize, usize)> = p
            .segments
            .iter()
            .map(|s| (s.node, s.start, s.end))
            .collect();
        assert_eq!(seq, vec![(0, 0, 2), (1, 2, 4), (2, 4, 6)]);
        let no_pause: Vec<f32> = [0.0, 0.0, 0.0, 10.0, 10.0].to_vec();
        let p = viterbi(&m, &net, &no_pause, 1, SearchOptions::default()).unwrap();
        let nodes: Vec<usize> = p
            .segments
            .iter()
            .filter(|s| s.end > s.start)
            .map(|s| s.node)
            .collect();
        assert_eq!(nodes, vec![0, 2]);
    }

    #[test]
    fn compacting_the_history_changes_no_path() {
        // A loop over x, y and the skippable sp, on 600 frames that wander between the three.
        let m = toy();
        let all: Vec<(usize, f32)> = (0..3).map(|n| (n, -1.0)).collect();
        let net = Network {
            nodes: (0..3)
                .map(|hmm| Node {
                    hmm,
                    next: all.clone(),
                })
                .collect(),
            starts: all.clone(),
            finals: vec![0, 1, 2],
        };
        let mut s = 1u64;
        let frames: Vec<f32> = (0..600)
            .map(|t| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
                let noise = (s >> 40) as f32 / (1u64 << 24) as f32 * 8.0 - 4.0;
                [0.0, 10.0, -10.0][(t / 7 + t / 13) % 3] + noise
            })
            .collect();
        let opts = SearchOptions { beam: 30.0 };
        let whole = search(&m, &net, &frames, 1, opts, usize::MAX).expect("a path");
        assert!(whole.segments.len() > 50, "{}", whole.segments.len());
        for gc_from in [1, 7, 100] {
            let p = search(&m, &net, &frames, 1, opts, gc_from).expect("a path");
            assert_eq!(p, whole, "compacting from {gc_from} records");
        }
    }

    #[test]
    fn too_few_frames_for_the_chain_is_none() {
        let m = toy();
        let p = viterbi(
            &m,
            &chain(&m, &["x", "y", "x"]),
            &[0.0, 10.0],
            1,
            SearchOptions::default(),
        );
        assert!(p.is_none());
    }
}

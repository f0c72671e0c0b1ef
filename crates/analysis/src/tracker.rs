//! Formant tracking over time: a Viterbi search that assigns F1–F3 to each frame's candidates,
//! with an explicit "missing" choice per track, so frames without formants (silence, unvoiced
//! consonants, all-zero input) never break the search (unlike Praat's `Formant: Track`, which
//! requires every frame to hold at least as many candidates as tracks).

/// One formant candidate: frequency and bandwidth in Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    pub f: f64,
    pub b: f64,
}

/// Costs of the tracker (Praat's `Formant: Track` costs, plus the missing and skip costs).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackerOptions {
    /// Reference frequencies of F1, F2, F3 (Hz).
    pub reference_hz: [f64; 3],
    /// Cost per kHz of distance from the reference.
    pub frequency_cost: f64,
    /// Cost per unit of B/F.
    pub bandwidth_cost: f64,
    /// Cost per octave of change between frames.
    pub transition_cost: f64,
    /// Cost of leaving a track empty in a frame that has candidates.
    pub missing_cost: f64,
    /// Cost of a track switching between present and missing.
    pub onoff_cost: f64,
    /// Cost of leaving out a narrow candidate below the highest assigned one (wrong numbering).
    pub skip_cost: f64,
}

impl Default for TrackerOptions {
    fn default() -> Self {
        Self {
            reference_hz: [550.0, 1650.0, 2750.0],
            frequency_cost: 1.0,
            bandwidth_cost: 1.0,
            transition_cost: 1.0,
            missing_cost: 4.0,
            onoff_cost: 0.3,
            skip_cost: 1.5,
        }
    }
}

const MISSING: u8 = u8::MAX;
/// At most this many candidates per frame take part (the lowest ones: F1–F3 and one spare,
/// 35 states; with five, 56 states changed 7 of 18 000 cells of the bench speech).
const MAX_CANDS: usize = 4;

/// What the tracker reads of a frame's candidates (sorted by frequency): the lowest
/// [`MAX_CANDS`], kept inline, so a long file's frames need no allocation each.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Lowest {
    c: [Candidate; MAX_CANDS],
    n: u8,
}

impl Lowest {
    pub fn of(c: &[Candidate]) -> Self {
        let mut l = Self {
            c: [Candidate { f: 0.0, b: 0.0 }; MAX_CANDS],
            n: c.len().min(MAX_CANDS) as u8,
        };
        l.c[..usize::from(l.n)].copy_from_slice(&c[..usize::from(l.n)]);
        l
    }
}

impl AsRef<[Candidate]> for Lowest {
    fn as_ref(&self) -> &[Candidate] {
        &self.c[..usize::from(self.n)]
    }
}

/// The states of a frame with `k` candidates (`k ≤ MAX_CANDS`), and what the search needs of
/// each, worked out once rather than per frame.
struct Table {
    states: Vec<[u8; 3]>,
    /// Per state, each track's index into a transition row: the candidate, or `k` for missing.
    idx: Vec<[usize; 3]>,
    /// Per state, the candidates left out below its highest assigned one (bit `i`: candidate
    /// `i`), which cost `skip_cost`.
    skipped: Vec<u8>,
    /// `same[k']`: per state, the index of the same assignment among the states of a frame
    /// with `k'` candidates, or `NONE`.
    same: Vec<Vec<u8>>,
}

impl Table {
    fn all() -> Vec<Table> {
        let states: Vec<Vec<[u8; 3]>> = (0..=MAX_CANDS).map(states_for).collect();
        states
            .iter()
            .enumerate()
            .map(|(k, sts)| Table {
                idx: sts
                    .iter()
                    .map(|st| st.map(|s| if s == MISSING { k } else { usize::from(s) }))
                    .collect(),
                skipped: sts
                    .iter()
                    .map(|st| {
                        let top = st.iter().filter(|&&s| s != MISSING).max().copied();
                        let below = top.map_or(0, |t| (1u8 << t) - 1);
                        st.iter()
                            .filter(|&&s| s != MISSING)
                            .fold(below, |m, &s| m & !(1u8 << s))
                    })
                    .collect(),
                same: states
                    .iter()
                    .map(|other| {
                        sts.iter()
                            .map(|st| other.iter().position(|o| o == st).map_or(NONE, |i| i as u8))
                            .collect()
                    })
                    .collect(),
                states: sts.clone(),
            })
            .collect()
    }
}

/// Tracks F1–F3 over frames of candidates (each sorted by frequency). Returns, per frame, the
/// chosen candidate for each track or `None`.
pub fn track<C: AsRef<[Candidate]>>(
    frames: &[C],
    opts: &TrackerOptions,
) -> Vec<[Option<Candidate>; 3]> {
    let frames: Vec<&[Candidate]> = frames.iter().map(AsRef::as_ref).collect();
    let n = frames.len();
    if n == 0 {
        return Vec::new();
    }
    let tables = Table::all();
    let table = |t: usize| &tables[frames[t].len().min(MAX_CANDS)];
    // Back pointers of all frames in one buffer (at most 26 states per frame fit a u8).
    let mut offsets = Vec::with_capacity(n + 1);
    let mut back: Vec<u8> = Vec::with_capacity(n * 8);
    let mut cost: Vec<f64> = Vec::new();
    let mut local: Vec<f64> = Vec::new();
    local_costs(frames[0], table(0), opts, &mut cost);
    offsets.push(0);
    back.resize(cost.len(), 0);
    let mut new_cost = Vec::new();
    let mut prev_idx: Vec<[usize; 3]> = Vec::new();
    let mut order: Vec<u8> = Vec::new();
    let mut trans = [0.0; (MAX_CANDS + 1) * (MAX_CANDS + 1)];
    let mut log_prev = [0.0; MAX_CANDS];
    let mut log_cur = [0.0; MAX_CANDS];
    for (l, c) in log_prev.iter_mut().zip(frames[0]) {
        *l = c.f.log2();
    }
    for t in 1..n {
        let (cp, cc) = (frames[t - 1], frames[t]);
        let kp = cp.len().min(MAX_CANDS) + 1;
        let kc = cc.len().min(MAX_CANDS) + 1;
        for (l, c) in log_cur.iter_mut().zip(cc) {
            *l = c.f.log2();
        }
        // Per-track transition costs between (candidate or missing) of t−1 and t; index kp−1
        // (kc−1) is "missing".
        for i in 0..kp {
            for j in 0..kc {
                trans[i * kc + j] = match (i < kp - 1, j < kc - 1) {
                    (true, true) => opts.transition_cost * (log_cur[j] - log_prev[i]).abs(),
                    (false, false) => 0.0,
                    _ => opts.onoff_cost,
                };
            }
        }
        let (prev, cur) = (table(t - 1), table(t));
        prev_idx.clear();
        prev_idx.extend(prev.idx.iter().map(|pi| pi.map(|i| i * kc)));
        // Beam: only previous states within BEAM of the best one are continued (a path that
        // much worse would have to win back more than the cost of leaving a track empty).
        // They are taken cheapest first: transition costs are never negative, so once a
        // state's own cost reaches the best total so far, no costlier one can win.
        let floor = cost.iter().copied().fold(f64::INFINITY, f64::min);
        order.clear();
        order
            .extend((0..prev.states.len() as u8).filter(|&i| cost[usize::from(i)] <= floor + BEAM));
        order.sort_unstable_by(|a, b| cost[usize::from(*a)].total_cmp(&cost[usize::from(*b)]));
        local_costs(cc, cur, opts, &mut local);
        new_cost.clear();
        let same = &cur.same[kp - 1];
        for (si, ci) in cur.idx.iter().enumerate() {
            // The same assignment in the previous frame usually costs least to move from: it
            // gives the first bound.
            let (mut best, mut arg) = match same[si] {
                NONE => (f64::INFINITY, 0u8),
                same => {
                    let p = usize::from(same);
                    let pj = &prev_idx[p];
                    (
                        cost[p]
                            + trans[pj[0] + ci[0]]
                            + trans[pj[1] + ci[1]]
                            + trans[pj[2] + ci[2]],
                        same,
                    )
                }
            };
            for &pi in &order {
                let p = usize::from(pi);
                let base = cost[p];
                if base >= best {
                    break;
                }
                let pj = &prev_idx[p];
                let c = base + trans[pj[0] + ci[0]] + trans[pj[1] + ci[1]] + trans[pj[2] + ci[2]];
                if c < best {
                    best = c;
                    arg = pi;
                }
            }
            if !best.is_finite() {
                // The same state was outside the beam and no beam state could reach this
                // one: it stays unreachable.
                arg = order.first().copied().unwrap_or(0);
            }
            new_cost.push(best + local[si]);
            back.push(arg);
        }
        offsets.push(back.len() - new_cost.len());
        std::mem::swap(&mut cost, &mut new_cost);
        std::mem::swap(&mut log_prev, &mut log_cur);
    }
    let mut s = cost
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0, |(i, _)| i);
    let mut out = vec![[None; 3]; n];
    for t in (0..n).rev() {
        let st = table(t).states[s];
        for k in 0..3 {
            out[t][k] = (st[k] != MISSING).then(|| frames[t][usize::from(st[k])]);
        }
        s = usize::from(back[offsets[t] + s]);
    }
    out
}

const NONE: u8 = u8::MAX;
/// Previous states costlier than the best by more than this are not continued (the default
/// cost of one empty track; on the bench speech the tracks are the same as with no beam).
const BEAM: f64 = 4.0;

/// All assignments of increasing candidate indices (or missing) to three tracks.
fn states_for(k: usize) -> Vec<[u8; 3]> {
    let mut v = Vec::new();
    let opts: Vec<u8> = (0..k as u8).chain(std::iter::once(MISSING)).collect();
    for &a in &opts {
        for &b in &opts {
            for &c in &opts {
                let present: Vec<u8> = [a, b, c].into_iter().filter(|x| *x != MISSING).collect();
                if present.windows(2).all(|w| w[0] < w[1]) {
                    v.push([a, b, c]);
                }
            }
        }
    }
    v
}

/// Local costs of every state of a frame, from per-candidate terms computed once.
fn local_costs(c: &[Candidate], table: &Table, o: &TrackerOptions, out: &mut Vec<f64>) {
    let k = c.len().min(MAX_CANDS);
    let mut term = [[0.0; MAX_CANDS]; 3];
    let mut skip = [0.0; MAX_CANDS];
    for (i, cand) in c.iter().take(k).enumerate() {
        for (t, r) in term.iter_mut().zip(&o.reference_hz) {
            t[i] =
                o.frequency_cost * (cand.f - r).abs() / 1000.0 + o.bandwidth_cost * cand.b / cand.f;
        }
        skip[i] = o.skip_cost * (1.0 - cand.b / 500.0).max(0.0);
    }
    let missing = if c.is_empty() { 0.0 } else { o.missing_cost };
    out.clear();
    for (st, &skipped) in table.states.iter().zip(&table.skipped) {
        let mut cost = 0.0;
        for (t, &s) in st.iter().enumerate() {
            if s == MISSING {
                cost += missing;
            } else {
                cost += term[t][usize::from(s)];
            }
        }
        // Narrow candidates left out below the highest assigned one (wrong numbering).
        let mut m = skipped;
        while m != 0 {
            cost += skip[m.trailing_zeros() as usize];
            m &= m - 1;
        }
        out.push(cost);
    }
}

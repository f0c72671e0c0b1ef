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
/// At most this many candidates per frame take part (the lowest ones).
const MAX_CANDS: usize = 5;

/// Tracks F1–F3 over frames of candidates (each sorted by frequency). Returns, per frame, the
/// chosen candidate for each track or `None`.
pub fn track(frames: &[Vec<Candidate>], opts: &TrackerOptions) -> Vec<[Option<Candidate>; 3]> {
    let n = frames.len();
    if n == 0 {
        return Vec::new();
    }
    let states: Vec<Vec<[u8; 3]>> = frames
        .iter()
        .map(|c| states_for(c.len().min(MAX_CANDS)))
        .collect();
    let local: Vec<Vec<f64>> = frames
        .iter()
        .zip(&states)
        .map(|(c, s)| s.iter().map(|st| local_cost(c, st, opts)).collect())
        .collect();
    let mut cost = local[0].clone();
    let mut back: Vec<Vec<u16>> = Vec::with_capacity(n);
    back.push(vec![0; states[0].len()]);
    for t in 1..n {
        // Per-track transition costs between (candidate or missing) of t−1 and t.
        let (cp, cc) = (&frames[t - 1], &frames[t]);
        let kp = cp.len().min(MAX_CANDS) + 1;
        let kc = cc.len().min(MAX_CANDS) + 1;
        let mut trans = vec![0.0; kp * kc];
        for i in 0..kp {
            for j in 0..kc {
                let a = (i < kp - 1).then(|| cp[i].f);
                let b = (j < kc - 1).then(|| cc[j].f);
                trans[i * kc + j] = match (a, b) {
                    (Some(x), Some(y)) => opts.transition_cost * (y / x).log2().abs(),
                    (None, None) => 0.0,
                    _ => opts.onoff_cost,
                };
            }
        }
        let idx = |s: u8, k: usize| if s == MISSING { k - 1 } else { usize::from(s) };
        let mut new_cost = Vec::with_capacity(states[t].len());
        let mut new_back = Vec::with_capacity(states[t].len());
        for (si, st) in states[t].iter().enumerate() {
            let cur = [idx(st[0], kc), idx(st[1], kc), idx(st[2], kc)];
            let mut best = f64::INFINITY;
            let mut arg = 0u16;
            for (pi, ps) in states[t - 1].iter().enumerate() {
                let c = cost[pi]
                    + trans[idx(ps[0], kp) * kc + cur[0]]
                    + trans[idx(ps[1], kp) * kc + cur[1]]
                    + trans[idx(ps[2], kp) * kc + cur[2]];
                if c < best {
                    best = c;
                    arg = pi as u16;
                }
            }
            new_cost.push(best + local[t][si]);
            new_back.push(arg);
        }
        cost = new_cost;
        back.push(new_back);
    }
    let mut s = cost
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0, |(i, _)| i);
    let mut out = vec![[None; 3]; n];
    for t in (0..n).rev() {
        let st = states[t][s];
        for k in 0..3 {
            out[t][k] = (st[k] != MISSING).then(|| frames[t][usize::from(st[k])]);
        }
        s = usize::from(back[t][s]);
    }
    out
}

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

fn local_cost(c: &[Candidate], st: &[u8; 3], o: &TrackerOptions) -> f64 {
    let mut cost = 0.0;
    let mut top = None;
    for k in 0..3 {
        if st[k] == MISSING {
            if !c.is_empty() {
                cost += o.missing_cost;
            }
        } else {
            let cand = c[usize::from(st[k])];
            cost += o.frequency_cost * (cand.f - o.reference_hz[k]).abs() / 1000.0
                + o.bandwidth_cost * cand.b / cand.f;
            top = Some(usize::from(st[k]));
        }
    }
    if let Some(top) = top {
        for (i, cand) in c.iter().enumerate().take(top) {
            if !st.contains(&(i as u8)) {
                cost += o.skip_cost * (1.0 - cand.b / 500.0).max(0.0);
            }
        }
    }
    cost
}

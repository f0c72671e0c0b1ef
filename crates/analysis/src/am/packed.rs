//! The model's Gaussians laid out for speed: per set of Gaussians, dimension-major with the
//! mixtures side by side, so one pass over the feature vector updates sixteen mixture distances at
//! once (the compiler turns the inner loop into vector instructions). A state whose Gaussians are
//! its own has its weights folded into them; states that share a set (a tied-mixture model's
//! codebook) share its densities, computed once per frame by [`LikelihoodCache`]. Same numbers as
//! [`super::model::State::log_likelihood`] up to float rounding.

use super::model::{AcousticModel, Gaussian};
use std::collections::HashMap;

/// Mixtures are processed in groups of this many (padded with components that never win).
const GROUP: usize = 16;

/// A set of Gaussians, packed.
#[derive(Debug, Clone)]
struct PackedSet {
    groups: usize,
    /// `[group][dim][GROUP]` means and `½·inverse variances`.
    mean: Vec<f32>,
    half_iv: Vec<f32>,
    /// `[group][GROUP]`: gconst, plus the ln weight for a set of one state (−inf for padding).
    cst: Vec<f32>,
    /// Where this set's densities start in a [`LikelihoodCache`].
    at: usize,
    /// The states that use it.
    members: Vec<usize>,
}

#[derive(Debug, Clone)]
struct PackedState {
    set: usize,
    /// The ln weights per component (padded with −inf), `None` where the set holds them.
    log_w: Option<Vec<f32>>,
}

/// Every state of a model, packed.
#[derive(Debug, Clone)]
pub struct PackedModel {
    dim: usize,
    sets: Vec<PackedSet>,
    states: Vec<PackedState>,
    /// Padded components over all sets.
    components: usize,
}

impl PackedModel {
    pub fn new(model: &AcousticModel) -> Self {
        let dim = model.conditions.vec_size;
        // States sharing one set of Gaussians (the same allocation).
        let mut users: HashMap<*const Gaussian, usize> = HashMap::new();
        for s in &model.states {
            *users.entry(s.mixtures.as_ptr()).or_default() += 1;
        }
        let mut set_of: HashMap<*const Gaussian, usize> = HashMap::new();
        let mut sets: Vec<PackedSet> = Vec::new();
        let mut components = 0;
        let states = model
            .states
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let shared = users[&s.mixtures.as_ptr()] > 1;
                let groups = s.mixtures.len().div_ceil(GROUP).max(1);
                let set = *set_of.entry(s.mixtures.as_ptr()).or_insert_with(|| {
                    let mut mean = vec![0f32; groups * dim * GROUP];
                    let mut half_iv = vec![0f32; groups * dim * GROUP];
                    let mut cst = vec![f32::NEG_INFINITY; groups * GROUP];
                    for (k, g) in s.mixtures.iter().enumerate() {
                        let (gi, lane) = (k / GROUP, k % GROUP);
                        cst[gi * GROUP + lane] = if shared {
                            g.gconst
                        } else {
                            s.log_weights[k] + g.gconst
                        };
                        for d in 0..dim.min(g.mean.len()).min(g.inv_var.len()) {
                            let at = (gi * dim + d) * GROUP + lane;
                            mean[at] = g.mean[d];
                            half_iv[at] = 0.5 * g.inv_var[d];
                        }
                    }
                    sets.push(PackedSet {
                        groups,
                        mean,
                        half_iv,
                        cst,
                        at: components,
                        members: Vec::new(),
                    });
                    components += groups * GROUP;
                    sets.len() - 1
                });
                sets[set].members.push(i);
                let log_w = shared.then(|| {
                    let mut w = vec![f32::NEG_INFINITY; groups * GROUP];
                    w[..s.log_weights.len()].copy_from_slice(&s.log_weights);
                    w
                });
                PackedState { set, log_w }
            })
            .collect();
        Self {
            dim,
            sets,
            states,
            components,
        }
    }

    /// Per-component log densities of group `group` of `set` for `x` (ln N, plus ln w for a set
    /// of one state), written to `out`.
    #[inline]
    fn group_densities(&self, set: usize, x: &[f32], out: &mut [f32], group: usize) {
        let s = &self.sets[set];
        let dim = self.dim;
        let mut acc = [0f32; GROUP];
        acc.copy_from_slice(&s.cst[group * GROUP..group * GROUP + GROUP]);
        let base = group * dim * GROUP;
        for (d, &xd) in x.iter().enumerate().take(dim) {
            let m = &s.mean[base + d * GROUP..base + d * GROUP + GROUP];
            let v = &s.half_iv[base + d * GROUP..base + d * GROUP + GROUP];
            for k in 0..GROUP {
                let e = xd - m[k];
                acc[k] -= e * e * v[k];
            }
        }
        out[..GROUP].copy_from_slice(&acc);
    }

    /// The set of Gaussians `state` uses, and its padded length.
    pub(crate) fn set_of(&self, state: usize) -> (usize, usize) {
        let set = self.states[state].set;
        (set, self.sets[set].groups * GROUP)
    }

    /// Every padded component's log density of `set` for `x`, into `out`.
    pub(crate) fn set_densities(&self, set: usize, x: &[f32], out: &mut [f32]) {
        for g in 0..self.sets[set].groups {
            self.group_densities(set, x, &mut out[g * GROUP..], g);
        }
    }

    /// The state's per-component terms (ln w + ln N) from its set's densities.
    fn terms<'a>(&'a self, state: usize, dens: &'a [f32]) -> impl Iterator<Item = f32> + 'a {
        let st = &self.states[state];
        let w = st.log_w.as_deref();
        dens.iter()
            .enumerate()
            .map(move |(k, d)| w.map_or(*d, |w| d + w[k]))
    }

    /// The best single component from the state's set's densities.
    pub(crate) fn best_term(&self, state: usize, dens: &[f32]) -> f32 {
        self.terms(state, dens).fold(f32::NEG_INFINITY, f32::max)
    }

    /// ln p(x | state) from its set's densities: log-sum-exp over the mixture.
    fn combine(&self, state: usize, dens: &[f32]) -> f32 {
        let best = self.best_term(state, dens);
        if !best.is_finite() {
            return best;
        }
        let sum: f32 = self
            .terms(state, dens)
            .map(|l| l - best)
            // e^-18 is below f32's resolution next to the best term's 1.
            .filter(|d| *d > -18.0)
            .map(f32::exp)
            .sum();
        best + sum.ln()
    }

    /// `f` of the densities of `set` for `x`, in a buffer on the stack when they fit.
    fn with_densities<T>(&self, set: usize, x: &[f32], f: impl FnOnce(&[f32]) -> T) -> T {
        let mut dens = [0f32; 4 * GROUP];
        let mut spill = Vec::new();
        let n = self.sets[set].groups * GROUP;
        let buf: &mut [f32] = if n <= dens.len() {
            &mut dens[..n]
        } else {
            spill.resize(n, 0.0);
            &mut spill
        };
        self.set_densities(set, x, buf);
        f(buf)
    }

    /// ln p(x | state): log-sum-exp over the mixture.
    pub fn log_likelihood(&self, state: usize, x: &[f32]) -> f32 {
        let set = self.states[state].set;
        self.with_densities(set, x, |d| self.combine(state, d))
    }

    /// The best single component of `state` for `x`, max_k (ln w_k + ln N_k(x)).
    pub fn best_component(&self, state: usize, x: &[f32]) -> f32 {
        let set = self.states[state].set;
        self.with_densities(set, x, |d| self.best_term(state, d))
    }

    /// The best state of any for `x` by its best component (within ln(mixtures) of the best
    /// state's likelihood).
    pub fn best_any(&self, x: &[f32]) -> (usize, f32) {
        let mut best = (0, f32::NEG_INFINITY);
        for (i, set) in self.sets.iter().enumerate() {
            self.with_densities(i, x, |dens| {
                for &s in &set.members {
                    let l = self.best_term(s, dens);
                    if l > best.1 {
                        best = (s, l);
                    }
                }
            });
        }
        best
    }

    pub fn len(&self) -> usize {
        self.states.len()
    }

    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }
}

/// Per-frame cache of state log-likelihoods and of the densities of the Gaussian sets behind
/// them: a set shared by many states is evaluated once per frame.
pub struct LikelihoodCache<'m> {
    model: &'m PackedModel,
    values: Vec<f32>,
    stamp: Vec<u32>,
    dens: Vec<f32>,
    set_stamp: Vec<u32>,
    frame: u32,
}

impl<'m> LikelihoodCache<'m> {
    pub fn new(model: &'m PackedModel) -> Self {
        Self {
            model,
            values: vec![0.0; model.len()],
            stamp: vec![u32::MAX; model.len()],
            dens: vec![0.0; model.components],
            set_stamp: vec![u32::MAX; model.sets.len()],
            frame: 0,
        }
    }

    /// Starts a new frame (values computed for the previous one are forgotten).
    pub fn next_frame(&mut self, t: usize) {
        self.frame = t as u32;
    }

    /// The densities of `state`'s set for this frame's `x`.
    fn densities(&mut self, state: usize, x: &[f32]) -> std::ops::Range<usize> {
        let (set, len) = self.model.set_of(state);
        let at = self.model.sets[set].at;
        let range = at..at + len;
        if self.set_stamp[set] != self.frame {
            self.model
                .set_densities(set, x, &mut self.dens[range.clone()]);
            self.set_stamp[set] = self.frame;
        }
        range
    }

    /// ln b_state(x) for this frame's `x`.
    pub fn get(&mut self, state: usize, x: &[f32]) -> f32 {
        if self.stamp[state] != self.frame {
            let r = self.densities(state, x);
            self.values[state] = self.model.combine(state, &self.dens[r]);
            self.stamp[state] = self.frame;
        }
        self.values[state]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_packed_model_gives_the_same_likelihoods() {
        let model = crate::am::binhmm::bundled().expect("bundled model");
        let packed = PackedModel::new(model);
        let mut seed = 12345u32;
        let mut rnd = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 8) as f32 / (1u32 << 24) as f32 - 0.5
        };
        for _ in 0..20 {
            let x: Vec<f32> = (0..model.conditions.vec_size)
                .map(|_| 4.0 * rnd())
                .collect();
            for (i, s) in model.states.iter().enumerate() {
                let a = s.log_likelihood(&x);
                let b = packed.log_likelihood(i, &x);
                assert!(
                    (a - b).abs() <= 1e-3 * a.abs().max(1.0),
                    "state {i}: {a} vs {b}"
                );
                let c = s.best_component(&x, f32::NEG_INFINITY);
                let d = packed.best_component(i, &x);
                assert!((c - d).abs() <= 1e-3 * c.abs().max(1.0));
                assert!(d <= b + 1e-3 && b <= d + (s.mixtures.len() as f32).ln() + 1e-3);
            }
        }
    }

    /// A tied-mixture model: states share their codebook's densities (computed once a frame by
    /// the cache) and keep their own weights.
    #[test]
    fn shared_codebooks_give_each_state_its_own_likelihood() {
        let model = crate::am::triphone::bundled()
            .expect("bundled triphones")
            .model();
        let packed = PackedModel::new(model);
        assert!(packed.sets.len() < model.states.len() / 10);
        let mut cache = LikelihoodCache::new(&packed);
        let x: Vec<f32> = (0..model.conditions.vec_size)
            .map(|d| ((d * 7 % 5) as f32 - 2.0) * 0.7)
            .collect();
        cache.next_frame(0);
        for (i, s) in model.states.iter().enumerate().step_by(17) {
            let a = s.log_likelihood(&x);
            let b = packed.log_likelihood(i, &x);
            let c = cache.get(i, &x);
            assert!(
                (a - b).abs() <= 1e-3 * a.abs().max(1.0),
                "state {i}: {a} vs {b}"
            );
            assert_eq!(b, c, "state {i}");
            let best = s.best_component(&x, f32::NEG_INFINITY);
            assert!((best - packed.best_component(i, &x)).abs() <= 1e-3 * best.abs().max(1.0));
        }
    }
}

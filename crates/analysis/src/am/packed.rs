//! The model's Gaussians laid out for speed: per state, dimension-major with the mixtures side by
//! side, so one pass over the feature vector updates sixteen mixture distances at once (the
//! compiler turns the inner loop into vector instructions). Same numbers as
//! [`super::model::State::log_likelihood`] up to float rounding.

use super::model::AcousticModel;

/// Mixtures are processed in groups of this many (padded with components that never win).
const GROUP: usize = 16;

#[derive(Debug, Clone)]
struct PackedState {
    groups: usize,
    /// `[group][dim][GROUP]` means and `½·inverse variances`.
    mean: Vec<f32>,
    half_iv: Vec<f32>,
    /// `[group][GROUP]`: ln weight + gconst (−inf for padding).
    cst: Vec<f32>,
}

/// Every state of a model, packed.
#[derive(Debug, Clone)]
pub struct PackedModel {
    dim: usize,
    states: Vec<PackedState>,
}

impl PackedModel {
    pub fn new(model: &AcousticModel) -> Self {
        let dim = model.conditions.vec_size;
        let states = model
            .states
            .iter()
            .map(|s| {
                let groups = s.mixtures.len().div_ceil(GROUP).max(1);
                let mut mean = vec![0f32; groups * dim * GROUP];
                let mut half_iv = vec![0f32; groups * dim * GROUP];
                let mut cst = vec![f32::NEG_INFINITY; groups * GROUP];
                for (k, (g, lw)) in s.mixtures.iter().zip(&s.log_weights).enumerate() {
                    let (gi, lane) = (k / GROUP, k % GROUP);
                    cst[gi * GROUP + lane] = lw + g.gconst;
                    for d in 0..dim.min(g.mean.len()).min(g.inv_var.len()) {
                        let at = (gi * dim + d) * GROUP + lane;
                        mean[at] = g.mean[d];
                        half_iv[at] = 0.5 * g.inv_var[d];
                    }
                }
                PackedState {
                    groups,
                    mean,
                    half_iv,
                    cst,
                }
            })
            .collect();
        Self { dim, states }
    }

    /// Per-component log densities of `state` for `x` (ln w + ln N), written to `out`.
    #[inline]
    fn components(&self, state: usize, x: &[f32], out: &mut [f32; GROUP], group: usize) {
        let s = &self.states[state];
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
        *out = acc;
    }

    /// ln p(x | state): log-sum-exp over the mixture.
    pub fn log_likelihood(&self, state: usize, x: &[f32]) -> f32 {
        let mut best = f32::NEG_INFINITY;
        let mut parts = [[0f32; GROUP]; 4];
        let groups = self.states[state].groups;
        let mut spill: Vec<[f32; GROUP]> = Vec::new();
        for g in 0..groups {
            let mut c = [0f32; GROUP];
            self.components(state, x, &mut c, g);
            best = c.iter().copied().fold(best, f32::max);
            if g < parts.len() {
                parts[g] = c;
            } else {
                spill.push(c);
            }
        }
        if !best.is_finite() {
            return best;
        }
        let sum: f32 = parts[..groups.min(parts.len())]
            .iter()
            .chain(spill.iter())
            .flat_map(|c| c.iter())
            .map(|l| (l - best).exp())
            .sum();
        best + sum.ln()
    }

    /// The best single component of `state` for `x`, max_k (ln w_k + ln N_k(x)).
    pub fn best_component(&self, state: usize, x: &[f32]) -> f32 {
        let mut best = f32::NEG_INFINITY;
        for g in 0..self.states[state].groups {
            let mut c = [0f32; GROUP];
            self.components(state, x, &mut c, g);
            best = c.iter().copied().fold(best, f32::max);
        }
        best
    }

    /// The best state of any for `x` by its best component (within ln(mixtures) of the best
    /// state's likelihood).
    pub fn best_any(&self, x: &[f32]) -> (usize, f32) {
        let mut best = (0, f32::NEG_INFINITY);
        for s in 0..self.states.len() {
            let l = self.best_component(s, x);
            if l > best.1 {
                best = (s, l);
            }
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
            let x: Vec<f32> = (0..model.conditions.vec_size).map(|_| 4.0 * rnd()).collect();
            for (i, s) in model.states.iter().enumerate() {
                let a = s.log_likelihood(&x);
                let b = packed.log_likelihood(i, &x);
                assert!((a - b).abs() <= 1e-3 * a.abs().max(1.0), "state {i}: {a} vs {b}");
                let c = s.best_component(&x, f32::NEG_INFINITY);
                let d = packed.best_component(i, &x);
                assert!((c - d).abs() <= 1e-3 * c.abs().max(1.0));
                assert!(d <= b + 1e-3 && b <= d + (s.mixtures.len() as f32).ln() + 1e-3);
            }
        }
    }
}

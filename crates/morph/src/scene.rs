//! What the artist adds on top of the analysis: γ(t), β_j(t) and ΔM(t).

use crate::curve::Curve;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The artist's curves for one line of dialogue.
///
/// Composition per frame at time `t` (see `compose`):
/// `ΔC(t) = γ(t)·Σ α_i(t)·ΔP_i + Σ β_j(t)·ΔE_j + ΔM(t)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// γ(t): mouth-opening gain for the scene (1 = as analysed).
    pub gamma: Curve,
    /// β_j(t) per emotion name (`joy`, `anger`, …), 0 when absent.
    #[serde(default)]
    pub emotions: BTreeMap<String, Curve>,
    /// ΔM(t) as offsets on the model's morph-target weights, by target name.
    #[serde(default)]
    pub target_tweaks: BTreeMap<String, Curve>,
    /// ΔM(t) as control-point offsets (x, y, z curves per control point index), for the
    /// control-point deformation.
    #[serde(default)]
    pub control_tweaks: BTreeMap<u32, [Curve; 3]>,
}

impl Default for Scene {
    fn default() -> Self {
        Self {
            gamma: Curve::constant(1.0),
            emotions: BTreeMap::new(),
            target_tweaks: BTreeMap::new(),
            control_tweaks: BTreeMap::new(),
        }
    }
}

impl Scene {
    /// β_j(t) for every emotion with a curve.
    pub fn emotions_at(&self, t: f64) -> Vec<(&str, f32)> {
        self.emotions
            .iter()
            .map(|(k, c)| (k.as_str(), c.eval(t)))
            .collect()
    }
}

//! The method's composition in target-weight space:
//! `w_k = γ·Σ_i α_i·m_ik + Σ_j β_j·e_jk + Δm_k`.
//!
//! Conflict rules, applied in this order:
//! 1. **VRM override.** An emotion whose `overrideMouth` is `block` zeroes the viseme part while
//!    its β > 0; `blend` scales the viseme part by `1 − saturate(Σ β of blending emotions)`.
//! 2. **Emotion mouth vs viseme mouth.** An emotion's contribution to targets that any mouth
//!    shape uses is scaled by `1 − s·(1 − g)`, where `s = saturate(γ·Σ α_i)` is how much the
//!    mouth is speaking and `g` is [`Character::emotion_mouth_gain`]: full strength in silence,
//!    `g` at full speech. Brows, eyes and cheeks are never scaled.
//! 3. **Binary** shapes/emotions (VRM `isBinary`) snap to 0/1 at 0.5 before use.
//! 4. Tweaks Δm_k are added by target name (or by an alias such as ARKit camelCase).
//! 5. Every weight is clamped to [0, 1] after the sum.
//! 6. ARKit faces: `mouthClose ≤ jawOpen` (mouthClose closes the lips of an open jaw; alone it
//!    pushes the lips through each other).

use crate::character::Character;
use crate::face::{Face, Override};
use crate::scene::Scene;
use std::collections::BTreeMap;

fn binary(character: &Character, name: &str, v: f32) -> f32 {
    if character.binary.contains(name) {
        if v > 0.5 { 1.0 } else { 0.0 }
    } else {
        v
    }
}

/// Target weights for one frame. `shapes[i]` names α_i (shapes the character does not know are
/// ignored; extra entries of the longer of `shapes`/`alpha` are ignored). Emotions and tweaks
/// naming nothing in the face are ignored. The result has one weight per `target_names` entry,
/// each in [0, 1]. Non-finite inputs count as 0.
pub fn target_weights(
    character: &Character,
    target_names: &[String],
    shapes: &[String],
    alpha: &[f32],
    gamma: f32,
    emotions: &[(&str, f32)],
    tweaks: &BTreeMap<String, f32>,
) -> Vec<f32> {
    let finite = |x: f32| if x.is_finite() { x } else { 0.0 };
    let gamma = finite(gamma);
    let index: BTreeMap<&str, usize> = target_names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.as_str(), i))
        .collect();
    let n = target_names.len();

    // Rule 1: VRM overrides.
    let mut block = false;
    let mut blend_sum = 0.0f32;
    for &(name, beta) in emotions {
        let beta = binary(character, name, finite(beta)).clamp(0.0, 1.0);
        match character.mouth_override.get(name) {
            Some(Override::Block) if beta > 0.0 => block = true,
            Some(Override::Blend) => blend_sum += beta,
            _ => {}
        }
    }
    let mouth_factor = if block {
        0.0
    } else {
        1.0 - blend_sum.clamp(0.0, 1.0)
    };

    let mut viseme = vec![0.0f32; n];
    let mut speaking = 0.0f32;
    for (shape, &a) in shapes.iter().zip(alpha) {
        let Some(set) = character.mouth_shapes.get(shape) else {
            continue;
        };
        let a = binary(character, shape, finite(a));
        speaking += a;
        for (target, &m) in set {
            if let Some(&k) = index.get(target.as_str()) {
                viseme[k] += gamma * a * m;
            }
        }
    }
    let speaking = (gamma * speaking * mouth_factor).clamp(0.0, 1.0);

    // Rule 2: emotions yield on the mouth targets while speaking.
    let mouth_targets = character.mouth_targets();
    let yield_gain = 1.0 - speaking * (1.0 - character.emotion_mouth_gain.clamp(0.0, 1.0));
    let mut w: Vec<f32> = viseme.iter().map(|v| v * mouth_factor).collect();
    for &(name, beta) in emotions {
        let Some(set) = character.emotions.get(name) else {
            continue;
        };
        let beta = binary(character, name, finite(beta));
        for (target, &e) in set {
            if let Some(&k) = index.get(target.as_str()) {
                let g = if mouth_targets.contains(target.as_str()) {
                    yield_gain
                } else {
                    1.0
                };
                w[k] += beta * e * g;
            }
        }
    }

    // Rule 4: tweaks, by name or alias.
    for (name, &dm) in tweaks {
        let dm = finite(dm);
        if let Some(&k) = index.get(name.as_str()) {
            w[k] += dm;
        } else if let Some(set) = character.target_aliases.get(name) {
            for (target, &f) in set {
                if let Some(&k) = index.get(target.as_str()) {
                    w[k] += dm * f;
                }
            }
        }
    }

    // Rule 5 and 6.
    for x in &mut w {
        *x = finite(*x).clamp(0.0, 1.0);
    }
    if let (Some(&close), Some(&jaw)) = (index.get("mouthClose"), index.get("jawOpen")) {
        w[close] = w[close].min(w[jaw]);
    }
    w
}

/// [`target_weights`] with γ, β and Δm taken from the artist's [`Scene`] at time `t` seconds.
pub fn frame_weights(
    character: &Character,
    face: &Face,
    shapes: &[String],
    alpha: &[f32],
    scene: &Scene,
    t: f64,
) -> Vec<f32> {
    let emotions = scene.emotions_at(t);
    let tweaks: BTreeMap<String, f32> = scene
        .target_tweaks
        .iter()
        .map(|(k, c)| (k.clone(), c.eval(t)))
        .collect();
    target_weights(
        character,
        face.target_names(),
        shapes,
        alpha,
        scene.gamma.eval(t),
        &emotions,
        &tweaks,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::character::TargetSet;

    fn set(pairs: &[(&str, f32)]) -> TargetSet {
        pairs.iter().map(|&(k, v)| (k.to_owned(), v)).collect()
    }

    fn character() -> Character {
        let mut c = Character::default();
        c.mouth_shapes.insert(
            "a".into(),
            set(&[("jawOpen", 0.6), ("mouthLowerDown", 0.3)]),
        );
        c.mouth_shapes.insert(
            "m_b_p".into(),
            set(&[("mouthClose", 0.5), ("jawOpen", 0.1)]),
        );
        c.emotions
            .insert("joy".into(), set(&[("mouthSmile", 0.8), ("browUp", 0.5)]));
        c
    }

    fn names() -> Vec<String> {
        [
            "jawOpen",
            "mouthLowerDown",
            "mouthClose",
            "mouthSmile",
            "browUp",
        ]
        .map(String::from)
        .to_vec()
    }

    fn shapes() -> Vec<String> {
        vec!["a".into(), "m_b_p".into()]
    }

    #[test]
    fn sums_gamma_alpha_beta_and_tweaks() {
        let c = character();
        let w = target_weights(
            &c,
            &names(),
            &shapes(),
            &[0.5, 0.0],
            0.8,
            &[],
            &BTreeMap::new(),
        );
        assert!((w[0] - 0.8 * 0.5 * 0.6).abs() < 1e-6);
        assert!((w[1] - 0.8 * 0.5 * 0.3).abs() < 1e-6);
        let tweaks = BTreeMap::from([("browUp".to_owned(), 0.25f32)]);
        let w = target_weights(
            &c,
            &names(),
            &shapes(),
            &[0.0, 0.0],
            1.0,
            &[("joy", 1.0)],
            &tweaks,
        );
        assert!((w[3] - 0.8).abs() < 1e-6, "silent: full smile");
        assert!((w[4] - 0.75).abs() < 1e-6);
    }

    #[test]
    fn emotion_mouth_yields_while_speaking_but_brows_do_not() {
        let c = character();
        let w = target_weights(
            &c,
            &names(),
            &shapes(),
            &[1.0, 0.0],
            1.0,
            &[("joy", 1.0)],
            &BTreeMap::new(),
        );
        // mouthSmile is not a viseme target here, so it does not yield; make it one.
        assert!((w[3] - 0.8).abs() < 1e-6);
        let mut c2 = c.clone();
        c2.mouth_shapes
            .get_mut("a")
            .unwrap()
            .insert("mouthSmile".into(), 0.0);
        let w = target_weights(
            &c2,
            &names(),
            &shapes(),
            &[1.0, 0.0],
            1.0,
            &[("joy", 1.0)],
            &BTreeMap::new(),
        );
        assert!((w[3] - 0.8 * DEFAULT_GAIN).abs() < 1e-6, "{}", w[3]);
        assert!((w[4] - 0.5).abs() < 1e-6);
    }
    const DEFAULT_GAIN: f32 = crate::character::DEFAULT_EMOTION_MOUTH_GAIN;

    #[test]
    fn clamps_and_keeps_mouth_close_under_jaw_open() {
        let c = character();
        let w = target_weights(
            &c,
            &names(),
            &shapes(),
            &[3.0, 0.0],
            1.0,
            &[],
            &BTreeMap::new(),
        );
        assert_eq!(w[0], 1.0);
        let w = target_weights(
            &c,
            &names(),
            &shapes(),
            &[0.0, 1.0],
            1.0,
            &[],
            &BTreeMap::new(),
        );
        assert!((w[0] - 0.1).abs() < 1e-6);
        assert!(
            (w[2] - 0.1).abs() < 1e-6,
            "mouthClose capped at jawOpen: {}",
            w[2]
        );
        let w = target_weights(
            &c,
            &names(),
            &shapes(),
            &[f32::NAN, 0.0],
            f32::INFINITY,
            &[],
            &BTreeMap::new(),
        );
        assert!(w.iter().all(|x| *x == 0.0));
    }

    #[test]
    fn vrm_block_and_blend_override_the_mouth() {
        let mut c = character();
        c.mouth_override.insert("joy".into(), Override::Block);
        let w = target_weights(
            &c,
            &names(),
            &shapes(),
            &[1.0, 0.0],
            1.0,
            &[("joy", 0.1)],
            &BTreeMap::new(),
        );
        assert_eq!(w[0], 0.0);
        c.mouth_override.insert("joy".into(), Override::Blend);
        let w = target_weights(
            &c,
            &names(),
            &shapes(),
            &[1.0, 0.0],
            1.0,
            &[("joy", 0.25)],
            &BTreeMap::new(),
        );
        assert!((w[0] - 0.6 * 0.75).abs() < 1e-6);
        c.binary.insert("joy".into());
        let w = target_weights(
            &c,
            &names(),
            &shapes(),
            &[1.0, 0.0],
            1.0,
            &[("joy", 0.4)],
            &BTreeMap::new(),
        );
        assert!((w[0] - 0.6).abs() < 1e-6, "binary 0.4 → 0, no override");
    }
}

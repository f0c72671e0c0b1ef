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
use crate::error::{Error, Result};
use crate::face::{Face, Override};
use crate::scene::Scene;
use std::collections::BTreeMap;

/// One α column: the targets its shape moves, resolved to indices.
#[derive(Debug, Clone, Default, PartialEq)]
struct ShapeSlot {
    /// The character knows this shape (unknown shapes neither move targets nor count as speech).
    known: bool,
    binary: bool,
    targets: Vec<(usize, f32)>,
}

/// One β entry: its targets (with whether a mouth shape also uses each) and its VRM rules.
#[derive(Debug, Clone, Default, PartialEq)]
struct EmotionSlot {
    binary: bool,
    mouth_override: Option<Override>,
    targets: Vec<(usize, f32, bool)>,
}

/// The composition with every name resolved to an index once, so that composing a frame is
/// arithmetic on slices: no lookups, no allocation. [`target_weights`] and [`frame_weights`]
/// build one per call; a game builds one when the line starts (`kuchipaku-runtime` does).
///
/// The three name lists fix the order of the inputs of [`compose`](Self::compose): `alpha[i]`
/// is the weight of `shapes[i]` (a track's columns), `beta[j]` of `emotions[j]`, `tweaks[t]`
/// the offset on target (or alias) `tweaks[t]`. Names the character or the face does not know
/// are kept as slots that do nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct Composition {
    targets: usize,
    shapes: Vec<ShapeSlot>,
    emotions: Vec<EmotionSlot>,
    tweaks: Vec<Vec<(usize, f32)>>,
    /// `(mouthClose, jawOpen)` on an ARKit face (rule 6).
    close_under_jaw: Option<(usize, usize)>,
    emotion_mouth_gain: f32,
}

impl Composition {
    /// Resolves `character`'s mapping against a face whose morph targets are `target_names`
    /// (in the face's order; a repeated name means its last index).
    pub fn new<T, S, E, W>(
        character: &Character,
        target_names: &[T],
        shapes: &[S],
        emotions: &[E],
        tweaks: &[W],
    ) -> Self
    where
        T: AsRef<str>,
        S: AsRef<str>,
        E: AsRef<str>,
        W: AsRef<str>,
    {
        let index: BTreeMap<&str, usize> = target_names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.as_ref(), i))
            .collect();
        let resolve = |set: &crate::character::TargetSet| -> Vec<(usize, f32)> {
            set.iter()
                .filter_map(|(t, &m)| index.get(t.as_str()).map(|&k| (k, m)))
                .collect()
        };
        let shapes = shapes
            .iter()
            .map(|name| {
                let name = name.as_ref();
                let set = character.mouth_shapes.get(name);
                ShapeSlot {
                    known: set.is_some(),
                    binary: character.binary.contains(name),
                    targets: set.map(resolve).unwrap_or_default(),
                }
            })
            .collect();
        let mouth_targets = character.mouth_targets();
        let emotions = emotions
            .iter()
            .map(|name| {
                let name = name.as_ref();
                EmotionSlot {
                    binary: character.binary.contains(name),
                    mouth_override: character.mouth_override.get(name).copied(),
                    targets: character
                        .emotions
                        .get(name)
                        .into_iter()
                        .flatten()
                        .filter_map(|(t, &e)| {
                            let &k = index.get(t.as_str())?;
                            Some((k, e, mouth_targets.contains(t.as_str())))
                        })
                        .collect(),
                }
            })
            .collect();
        let tweaks = tweaks
            .iter()
            .map(|name| {
                let name = name.as_ref();
                match index.get(name) {
                    Some(&k) => vec![(k, 1.0)],
                    None => character
                        .target_aliases
                        .get(name)
                        .map(resolve)
                        .unwrap_or_default(),
                }
            })
            .collect();
        let close_under_jaw = index
            .get("mouthClose")
            .copied()
            .zip(index.get("jawOpen").copied());
        Self {
            targets: target_names.len(),
            shapes,
            emotions,
            tweaks,
            close_under_jaw,
            emotion_mouth_gain: character.emotion_mouth_gain.clamp(0.0, 1.0),
        }
    }

    /// How many weights [`compose`](Self::compose) writes: one per target of the face.
    pub fn target_count(&self) -> usize {
        self.targets
    }

    /// How many morph targets any mouth shape, emotion or tweak of this composition moves.
    pub fn driven_target_count(&self) -> usize {
        let mut driven = vec![false; self.targets];
        let shapes = self
            .shapes
            .iter()
            .flat_map(|s| s.targets.iter().map(|t| t.0));
        let emotions = self
            .emotions
            .iter()
            .flat_map(|e| e.targets.iter().map(|t| t.0));
        let tweaks = self.tweaks.iter().flat_map(|t| t.iter().map(|t| t.0));
        for k in shapes.chain(emotions).chain(tweaks) {
            driven[k] = true;
        }
        driven.iter().filter(|&&d| d).count()
    }

    /// Writes the target weights of one frame into `out[..target_count()]`, each in [0, 1].
    /// `alpha`, `beta` and `tweaks` follow the name lists given to [`new`](Self::new) (missing
    /// trailing entries count as absent, extra ones are ignored); non-finite inputs count as 0.
    /// Allocates nothing.
    pub fn compose(
        &self,
        alpha: &[f32],
        gamma: f32,
        beta: &[f32],
        tweaks: &[f32],
        out: &mut [f32],
    ) -> Result<()> {
        let have = out.len();
        let w = out.get_mut(..self.targets).ok_or(Error::BufferTooSmall {
            need: self.targets,
            have,
        })?;
        let finite = |x: f32| if x.is_finite() { x } else { 0.0 };
        let snap = |binary: bool, v: f32| {
            if !binary {
                v
            } else if v > 0.5 {
                1.0
            } else {
                0.0
            }
        };
        let gamma = finite(gamma);

        // Rule 1: VRM overrides.
        let mut block = false;
        let mut blend_sum = 0.0f32;
        for (e, &b) in self.emotions.iter().zip(beta) {
            let b = snap(e.binary, finite(b)).clamp(0.0, 1.0);
            match e.mouth_override {
                Some(Override::Block) if b > 0.0 => block = true,
                Some(Override::Blend) => blend_sum += b,
                _ => {}
            }
        }
        let mouth_factor = if block {
            0.0
        } else {
            1.0 - blend_sum.clamp(0.0, 1.0)
        };

        w.fill(0.0);
        let mut speaking = 0.0f32;
        for (shape, &a) in self.shapes.iter().zip(alpha) {
            if !shape.known {
                continue;
            }
            let a = snap(shape.binary, finite(a));
            speaking += a;
            for &(k, m) in &shape.targets {
                w[k] += gamma * a * m;
            }
        }
        let speaking = (gamma * speaking * mouth_factor).clamp(0.0, 1.0);

        // Rule 2: emotions yield on the mouth targets while speaking.
        let yield_gain = 1.0 - speaking * (1.0 - self.emotion_mouth_gain);
        for x in w.iter_mut() {
            *x *= mouth_factor;
        }
        for (e, &b) in self.emotions.iter().zip(beta) {
            let b = snap(e.binary, finite(b));
            for &(k, weight, mouth) in &e.targets {
                let g = if mouth { yield_gain } else { 1.0 };
                w[k] += b * weight * g;
            }
        }

        // Rule 4: tweaks, by name or alias.
        for (set, &dm) in self.tweaks.iter().zip(tweaks) {
            let dm = finite(dm);
            for &(k, f) in set {
                w[k] += dm * f;
            }
        }

        // Rule 5 and 6.
        for x in w.iter_mut() {
            *x = finite(*x).clamp(0.0, 1.0);
        }
        if let Some((close, jaw)) = self.close_under_jaw {
            w[close] = w[close].min(w[jaw]);
        }
        Ok(())
    }
}

/// Target weights for one frame. `shapes[i]` names α_i (shapes the character does not know are
/// ignored; extra entries of the longer of `shapes`/`alpha` are ignored). Emotions and tweaks
/// naming nothing in the face are ignored. The result has one weight per `target_names` entry,
/// each in [0, 1]. Non-finite inputs count as 0.
///
/// This resolves every name on each call; per frame in a game, build a [`Composition`] once.
pub fn target_weights(
    character: &Character,
    target_names: &[String],
    shapes: &[String],
    alpha: &[f32],
    gamma: f32,
    emotions: &[(&str, f32)],
    tweaks: &BTreeMap<String, f32>,
) -> Vec<f32> {
    let emotion_names: Vec<&str> = emotions.iter().map(|e| e.0).collect();
    let beta: Vec<f32> = emotions.iter().map(|e| e.1).collect();
    let tweak_names: Vec<&String> = tweaks.keys().collect();
    let dm: Vec<f32> = tweaks.values().copied().collect();
    let composition = Composition::new(
        character,
        target_names,
        shapes,
        &emotion_names,
        &tweak_names,
    );
    let mut w = vec![0.0; target_names.len()];
    // `w` has exactly one entry per target, so the only error cannot happen.
    let _ = composition.compose(alpha, gamma, &beta, &dm, &mut w);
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
    fn one_composition_serves_every_frame_as_target_weights_does() {
        let mut c = character();
        c.mouth_override.insert("joy".into(), Override::Blend);
        let tweak_names = ["browUp"];
        let comp = Composition::new(&c, &names(), &shapes(), &["joy"], &tweak_names);
        assert_eq!(comp.target_count(), 5);
        assert_eq!(comp.driven_target_count(), 5);
        let mut out = [9.0f32; 6];
        for f in 0..50u8 {
            let x = f32::from(f) / 50.0;
            let alpha = [x, 1.0 - x];
            let (gamma, beta, dm) = (0.5 + x, 0.8 * x, 0.3 - x);
            comp.compose(&alpha, gamma, &[beta], &[dm], &mut out)
                .expect("fits");
            let tweaks = BTreeMap::from([("browUp".to_owned(), dm)]);
            let w = target_weights(
                &c,
                &names(),
                &shapes(),
                &alpha,
                gamma,
                &[("joy", beta)],
                &tweaks,
            );
            assert_eq!(&out[..5], w.as_slice(), "frame {f}");
            assert_eq!(out[5], 9.0, "past the targets is left alone");
        }
    }

    #[test]
    fn a_short_output_is_buffer_too_small() {
        let comp = Composition::new(&character(), &names(), &shapes(), &[""; 0], &[""; 0]);
        let err = comp
            .compose(&[1.0, 0.0], 1.0, &[], &[], &mut [0.0; 4])
            .expect_err("4 < 5");
        assert!(
            matches!(err, Error::BufferTooSmall { need: 5, have: 4 }),
            "{err}"
        );
    }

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

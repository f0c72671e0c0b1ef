//! A character's mapping: each mouth shape (`a i u e o m_b_p …`) and each emotion
//! (`joy anger sorrow surprise …`) as a weighted set of the model's morph targets.

use crate::error::{Error, Result};
use crate::face::{Face, Override};
use serde::Deserialize;
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Target name → weight.
pub type TargetSet = BTreeMap<String, f32>;

/// How a face's targets form kuchipaku's mouth shapes and emotions.
#[derive(Debug, Clone, PartialEq)]
pub struct Character {
    /// Mouth shape (ΔP_i) → targets (m_ik).
    pub mouth_shapes: BTreeMap<String, TargetSet>,
    /// Emotion (ΔE_j) → targets (e_jk).
    pub emotions: BTreeMap<String, TargetSet>,
    /// Gain on an emotion's *mouth* targets while the mouth is fully speaking (1 = no yield).
    /// Between silence and full speech it ramps linearly, so a smile narrows while talking
    /// instead of fighting the visemes.
    pub emotion_mouth_gain: f32,
    /// VRM `overrideMouth` of each emotion (absent = none).
    pub mouth_override: BTreeMap<String, Override>,
    /// Shapes and emotions whose value snaps to 0/1 at 0.5 (VRM `isBinary`).
    pub binary: BTreeSet<String>,
    /// Alternative names for targets (e.g. camelCase ARKit `mouthSmileLeft` → `mouthSmile_L`),
    /// used for target tweaks.
    pub target_aliases: BTreeMap<String, TargetSet>,
}

impl Default for Character {
    fn default() -> Self {
        Self {
            mouth_shapes: BTreeMap::new(),
            emotions: BTreeMap::new(),
            emotion_mouth_gain: DEFAULT_EMOTION_MOUTH_GAIN,
            mouth_override: BTreeMap::new(),
            binary: BTreeSet::new(),
            target_aliases: BTreeMap::new(),
        }
    }
}

/// The mapping notes suggest 0.5–0.7 for emotions on top of speech.
pub const DEFAULT_EMOTION_MOUTH_GAIN: f32 = 0.6;

/// The kuchipaku mouth shapes, in track order.
pub const MOUTH_SHAPES: [&str; 6] = ["a", "i", "u", "e", "o", "m_b_p"];

#[derive(Deserialize)]
struct MappingFile {
    #[serde(default, alias = "mouth_shapes")]
    visemes_ja: BTreeMap<String, TargetSet>,
    #[serde(default)]
    emotions: BTreeMap<String, TargetSet>,
    #[serde(default)]
    arkit52_to_ict: BTreeMap<String, TargetSet>,
    emotion_mouth_gain: Option<f32>,
}

impl Character {
    /// Reads a mapping file (`assets/face/*.mapping.json`: `visemes_ja`, `emotions`,
    /// optionally `arkit52_to_ict` and `emotion_mouth_gain`).
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        let file: MappingFile = serde_json::from_slice(&text).map_err(|source| Error::Json {
            path: path.to_path_buf(),
            source,
        })?;
        let gain = file
            .emotion_mouth_gain
            .unwrap_or(DEFAULT_EMOTION_MOUTH_GAIN);
        let all = file
            .visemes_ja
            .iter()
            .chain(&file.emotions)
            .chain(&file.arkit52_to_ict);
        for (name, set) in all {
            if let Some((t, w)) = set.iter().find(|(_, w)| !w.is_finite()) {
                return Err(Error::invalid(
                    path,
                    format!("{name}: weight of {t} is {w}"),
                ));
            }
        }
        if !gain.is_finite() || !(0.0..=1.0).contains(&gain) {
            return Err(Error::invalid(
                path,
                format!("emotion_mouth_gain {gain} is not in [0, 1]"),
            ));
        }
        Ok(Self {
            mouth_shapes: file.visemes_ja,
            emotions: file.emotions,
            emotion_mouth_gain: gain,
            target_aliases: file.arkit52_to_ict,
            ..Self::default()
        })
    }

    /// Builds the mapping from a VRM model's expressions: `aa ih ou ee oh` → `a i u e o`,
    /// `happy angry sad surprised relaxed` → `joy anger sorrow surprise fun`, with their
    /// `overrideMouth` and `isBinary`. `None` when the face has no VRM expressions.
    pub fn from_vrm(face: &Face) -> Option<Self> {
        if face.vrm_expressions.is_empty() {
            return None;
        }
        let names = face.target_names();
        let mut c = Self::default();
        for e in &face.vrm_expressions {
            let set: TargetSet = e
                .binds
                .iter()
                .filter_map(|&(k, w)| names.get(k).map(|n| (n.clone(), w)))
                .fold(TargetSet::new(), |mut s, (n, w)| {
                    *s.entry(n).or_insert(0.0) += w;
                    s
                });
            let (ours, mouth) = match e.name.as_str() {
                "aa" => ("a", true),
                "ih" => ("i", true),
                "ou" => ("u", true),
                "ee" => ("e", true),
                "oh" => ("o", true),
                "happy" => ("joy", false),
                "angry" => ("anger", false),
                "sad" => ("sorrow", false),
                "surprised" => ("surprise", false),
                "relaxed" => ("fun", false),
                other => (other, false),
            };
            if e.is_binary {
                c.binary.insert(ours.to_owned());
            }
            if mouth {
                c.mouth_shapes.insert(ours.to_owned(), set);
            } else {
                if e.override_mouth != Override::None {
                    c.mouth_override.insert(ours.to_owned(), e.override_mouth);
                }
                c.emotions.insert(ours.to_owned(), set);
            }
        }
        Some(c)
    }

    /// Names used by the mapping that the face does not have (a typo or the wrong model).
    pub fn missing_targets(&self, target_names: &[String]) -> Vec<String> {
        let have: BTreeSet<&str> = target_names.iter().map(String::as_str).collect();
        let used: BTreeSet<&String> = self
            .mouth_shapes
            .values()
            .chain(self.emotions.values())
            .flat_map(|s| s.keys())
            .collect();
        used.into_iter()
            .filter(|n| !have.contains(n.as_str()))
            .cloned()
            .collect()
    }

    /// Every target any mouth shape uses.
    pub fn mouth_targets(&self) -> BTreeSet<&str> {
        self.mouth_shapes
            .values()
            .flat_map(|s| s.keys().map(String::as_str))
            .collect()
    }
}

/// Parses a character from a JSON value (used by tests and tools that embed a mapping).
pub fn from_json(value: &Value) -> Result<Character> {
    let file: MappingFile = serde_json::from_value(value.clone()).map_err(Error::MappingJson)?;
    Ok(Character {
        mouth_shapes: file.visemes_ja,
        emotions: file.emotions,
        emotion_mouth_gain: file
            .emotion_mouth_gain
            .unwrap_or(DEFAULT_EMOTION_MOUTH_GAIN),
        target_aliases: file.arkit52_to_ict,
        ..Character::default()
    })
}

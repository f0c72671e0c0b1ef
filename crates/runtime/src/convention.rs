//! Ready-made character mappings for the target names engines and avatar formats use, so a
//! game whose face follows one needs no mapping file:
//!
//! | convention | mouth shapes `a i u e o` | emotions `joy anger sorrow surprise fun` |
//! |---|---|---|
//! | VRM 1.0 expressions | `aa ih ou ee oh` | `happy angry sad surprised relaxed` |
//! | VRM 0.x blend shape presets | `A I U E O` (any case) | `Joy Angry Sorrow` — `Fun` |
//! | ARKit blend shapes (52, camelCase) | the bundled face's mapping, renamed | the same |
//! | ICT-FaceKit (the bundled face) | `assets/face/ict_face_arkit.mapping.json` | the same |
//!
//! VRM has no closed-lips expression: `m_b_p` moves nothing there (the mouth closes by the
//! vowels letting go). ARKit names come from the bundled mapping's `arkit52_to_ict` table read
//! backwards (`mouthSmile_L` → `mouthSmileLeft`; `browInnerUp` drives both ICT halves, so it
//! takes their mean).

use crate::error::{Error, Result};
use kuchipaku_morph::Character;
use kuchipaku_morph::character::TargetSet;
use std::collections::BTreeMap;

/// The bundled face's mapping, the source of the ARKit and ICT conventions.
const ICT_MAPPING: &str = include_str!("../../../assets/face/ict_face_arkit.mapping.json");

/// A family of morph-target (or expression) names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Convention {
    /// VRM 1.0 preset expressions (`aa ih ou ee oh`, `happy` …).
    Vrm1,
    /// VRM 0.x blend shape presets (`A I U E O`, `Joy` …).
    Vrm0,
    /// Apple ARKit's 52 blend shapes (`jawOpen`, `mouthSmileLeft` …).
    Arkit,
    /// ICT-FaceKit's names (`jawOpen`, `mouthSmile_L` …), the bundled face.
    Ict,
}

const VRM1: [(&str, &str); 10] = [
    ("a", "aa"),
    ("i", "ih"),
    ("u", "ou"),
    ("e", "ee"),
    ("o", "oh"),
    ("joy", "happy"),
    ("anger", "angry"),
    ("sorrow", "sad"),
    ("surprise", "surprised"),
    ("fun", "relaxed"),
];

const VRM0: [(&str, &str); 9] = [
    ("a", "a"),
    ("i", "i"),
    ("u", "u"),
    ("e", "e"),
    ("o", "o"),
    ("joy", "joy"),
    ("anger", "angry"),
    ("sorrow", "sorrow"),
    ("fun", "fun"),
];

const VOWELS: [&str; 5] = ["a", "i", "u", "e", "o"];

impl Convention {
    /// Which convention a face's target names follow, looked for in the order VRM 1, VRM 0,
    /// ICT, ARKit (an ICT face also has ARKit's `jawOpen`).
    pub fn detect<S: AsRef<str>>(target_names: &[S]) -> Option<Self> {
        let has = |n: &str| target_names.iter().any(|t| t.as_ref() == n);
        let has_ci = |n: &str| {
            target_names
                .iter()
                .any(|t| t.as_ref().eq_ignore_ascii_case(n))
        };
        if VRM1[..5].iter().all(|(_, v)| has(v)) {
            Some(Self::Vrm1)
        } else if VRM0[..5].iter().all(|(_, v)| has_ci(v)) {
            Some(Self::Vrm0)
        } else if has("jawOpen") && has("mouthSmile_L") {
            Some(Self::Ict)
        } else if has("jawOpen") && has("mouthSmileLeft") {
            Some(Self::Arkit)
        } else {
            None
        }
    }

    /// The character mapping of this convention, spelled as `target_names` spell it (VRM 0
    /// names are matched without regard to case).
    pub fn character<S: AsRef<str>>(self, target_names: &[S]) -> Character {
        match self {
            Self::Vrm1 => vrm(target_names, &VRM1, false),
            Self::Vrm0 => vrm(target_names, &VRM0, true),
            Self::Ict => ict(),
            Self::Arkit => arkit(&ict()),
        }
    }
}

/// [`Convention::detect`] then [`Convention::character`]: the mapping for a face that follows a
/// known convention.
pub fn character_for<S: AsRef<str>>(target_names: &[S]) -> Result<(Convention, Character)> {
    let convention = Convention::detect(target_names).ok_or(Error::UnknownConvention {
        targets: target_names.len(),
    })?;
    Ok((convention, convention.character(target_names)))
}

fn vrm<S: AsRef<str>>(target_names: &[S], table: &[(&str, &str)], any_case: bool) -> Character {
    let find = |want: &str| {
        target_names
            .iter()
            .map(AsRef::as_ref)
            .find(|t| {
                if any_case {
                    t.eq_ignore_ascii_case(want)
                } else {
                    *t == want
                }
            })
            .map(str::to_owned)
    };
    let mut c = Character::default();
    for &(ours, theirs) in table {
        let Some(target) = find(theirs) else {
            continue;
        };
        let set = TargetSet::from([(target, 1.0)]);
        if VOWELS.contains(&ours) {
            c.mouth_shapes.insert(ours.to_owned(), set);
        } else {
            c.emotions.insert(ours.to_owned(), set);
        }
    }
    c
}

fn ict() -> Character {
    // The file is part of this crate's source (include_str!), checked by a test: it parses.
    serde_json::from_str(ICT_MAPPING)
        .ok()
        .and_then(|v| kuchipaku_morph::character::from_json(&v).ok())
        .unwrap_or_default()
}

/// The ICT mapping with every target renamed to ARKit's camelCase name.
fn arkit(ict: &Character) -> Character {
    // ICT target → (ARKit name, factor, how many ICT targets that ARKit name drives).
    let mut back: BTreeMap<&str, (&str, f32, f32)> = BTreeMap::new();
    for (arkit, set) in &ict.target_aliases {
        for (target, &f) in set {
            if f != 0.0 {
                back.insert(target, (arkit, f, set.len() as f32));
            }
        }
    }
    let rename = |set: &TargetSet| -> TargetSet {
        let mut out = TargetSet::new();
        for (target, &w) in set {
            let (name, w) = match back.get(target.as_str()) {
                Some(&(arkit, f, n)) => (arkit.to_owned(), w / f / n),
                None => (target.clone(), w),
            };
            *out.entry(name).or_insert(0.0) += w;
        }
        out
    };
    let rename_all = |m: &BTreeMap<String, TargetSet>| -> BTreeMap<String, TargetSet> {
        m.iter().map(|(k, s)| (k.clone(), rename(s))).collect()
    };
    Character {
        mouth_shapes: rename_all(&ict.mouth_shapes),
        emotions: rename_all(&ict.emotions),
        emotion_mouth_gain: ict.emotion_mouth_gain,
        mouth_override: ict.mouth_override.clone(),
        binary: ict.binary.clone(),
        target_aliases: BTreeMap::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bundled_mapping_parses() {
        let c = ict();
        assert_eq!(c.mouth_shapes.len(), 6, "a i u e o m_b_p");
        assert!(c.emotions.contains_key("joy"));
        assert_eq!(c.target_aliases.len(), 52, "the ARKit table");
    }

    #[test]
    fn detects_each_convention() {
        let vrm1 = ["aa", "ih", "ou", "ee", "oh", "happy", "blink"];
        assert_eq!(Convention::detect(&vrm1), Some(Convention::Vrm1));
        let vrm0 = ["A", "I", "U", "E", "O", "Joy", "Blink"];
        assert_eq!(Convention::detect(&vrm0), Some(Convention::Vrm0));
        let arkit = ["jawOpen", "mouthSmileLeft", "mouthClose"];
        assert_eq!(Convention::detect(&arkit), Some(Convention::Arkit));
        let ict = ["jawOpen", "mouthSmile_L", "mouthClose"];
        assert_eq!(Convention::detect(&ict), Some(Convention::Ict));
        assert_eq!(Convention::detect(&["Key 1", "Key 2"]), None);
        let e = character_for(&["Key 1"]).expect_err("unknown").to_string();
        assert!(
            e.contains("1 morph targets") && e.contains("mapping file"),
            "{e}"
        );
    }

    #[test]
    fn vrm_presets_use_the_face_spelling() {
        let vrm0 = ["A", "I", "U", "E", "O", "Joy", "Angry"];
        let c = Convention::Vrm0.character(&vrm0);
        assert_eq!(c.mouth_shapes["a"], TargetSet::from([("A".into(), 1.0)]));
        assert_eq!(
            c.emotions["anger"],
            TargetSet::from([("Angry".into(), 1.0)])
        );
        assert!(!c.mouth_shapes.contains_key("m_b_p"));
        let c = Convention::Vrm1.character(&["aa", "ih", "ou", "ee", "oh", "surprised"]);
        assert_eq!(c.mouth_shapes["o"], TargetSet::from([("oh".into(), 1.0)]));
        assert_eq!(
            c.emotions["surprise"],
            TargetSet::from([("surprised".into(), 1.0)])
        );
        assert!(!c.emotions.contains_key("joy"), "no happy on this face");
    }

    #[test]
    fn arkit_renames_the_ict_mapping() {
        let ict = ict();
        let c = arkit(&ict);
        let a = &c.mouth_shapes["a"];
        assert_eq!(a["jawOpen"], ict.mouth_shapes["a"]["jawOpen"]);
        assert_eq!(
            a["mouthLowerDownLeft"],
            ict.mouth_shapes["a"]["mouthLowerDown_L"]
        );
        assert!(!a.contains_key("mouthLowerDown_L"));
        // browInnerUp drives both ICT halves: the mean of the two.
        let joy = &ict.emotions["joy"];
        let both = (joy["browInnerUp_L"] + joy["browInnerUp_R"]) / 2.0;
        assert!((c.emotions["joy"]["browInnerUp"] - both).abs() < 1e-6);
    }
}

//! Phone → mouth shape: the data in `assets/phonemap.json`, its lookup rules and user overrides.
//!
//! Each phone has a class (what the timing model does with it), an optional target shape (weights
//! of `a i u e o m_b_p`) and an optional dominance (how strongly it resists its neighbours). The
//! built-in table covers the Julius segmentation-kit's Japanese phones (plus Open JTalk's raw
//! `sil pau cl` and devoiced `A I U E O`), ARPAbet (CMU/MFA/Rhubarb inputs) and common IPA
//! (MFA's english_mfa), and Rhubarb's mouth shapes `A`…`H`, `X` in a table of their own.
//!
//! Lookup of a label, first hit wins: as written; with ARPAbet stress digits (`AY1`) and Kaldi
//! position tags (`dh_B`) removed; that in upper case, then lower case (so Gentle's `aa` finds
//! `AA`); then with IPA length marks and modifiers (`ː ʰ ʷ ʲ`, combining marks) removed. Case
//! matters before the fallbacks: Julius `N` (moraic nasal) and `n` are different phones.
//!
//! **Overrides per character.** A character's mapping file may hold a `phonemap.json` of the same
//! form with only the entries it changes, e.g. `{"phones": {"w": {"class": "vowel", "shape":
//! {"u": 1}}}}`; [`PhoneMap::with_overrides`] lays it over the built-in table.

use crate::{Error, Result, track::CLOSED, track::VOWELS};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::Path;

const BUILTIN: &str = include_str!("../../../assets/phonemap.json");

/// What the timing model does with a phone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PhoneClass {
    Vowel,
    /// Lips closed (m, b, p and palatalised forms).
    Closure,
    /// Takes its shape mostly from its neighbours.
    Consonant,
    /// Moraic nasal: closed before a closure, else a consonant.
    Nasal,
    /// Geminate `q`/`cl`: closed before a closure, else holds the previous vowel half-closed.
    Geminate,
    /// Neutral mouth.
    Silence,
}

/// The timing model's view of one phone.
#[derive(Debug, Clone, PartialEq)]
pub struct PhoneInfo {
    pub class: PhoneClass,
    /// Target weights in [`crate::track::default_shapes`] order (`a i u e o m_b_p`).
    pub target: [f32; 6],
    /// Resistance to coarticulation, relative to a vowel's 1.
    pub dominance: f32,
}

#[derive(Debug, Clone, Deserialize)]
struct Entry {
    class: PhoneClass,
    #[serde(default)]
    shape: HashMap<String, f32>,
    dominance: Option<f32>,
}

#[derive(Debug, Clone, Default, Deserialize)]
struct File {
    #[serde(default)]
    phones: HashMap<String, Entry>,
    #[serde(default)]
    rhubarb: HashMap<String, Entry>,
}

/// The phone table in use.
#[derive(Debug, Clone)]
pub struct PhoneMap {
    phones: HashMap<String, PhoneInfo>,
    rhubarb: HashMap<String, PhoneInfo>,
}

impl Default for PhoneMap {
    fn default() -> Self {
        Self::builtin()
    }
}

/// Default dominance per class (a vowel is 1).
pub fn class_dominance(class: PhoneClass) -> f32 {
    match class {
        PhoneClass::Vowel => 1.0,
        // High: lips closed resist the vowels around them.
        PhoneClass::Closure => 4.0,
        PhoneClass::Consonant => 0.3,
        PhoneClass::Nasal => 0.4,
        PhoneClass::Geminate => 0.5,
        PhoneClass::Silence => 1.0,
    }
}

fn convert(map: HashMap<String, Entry>, origin: &str) -> Result<HashMap<String, PhoneInfo>> {
    let mut out = HashMap::with_capacity(map.len());
    for (name, e) in map {
        let mut target = [0.0f32; 6];
        for (shape, w) in &e.shape {
            let idx = VOWELS
                .iter()
                .chain(std::iter::once(&CLOSED))
                .position(|s| s == shape)
                .ok_or_else(|| {
                    Error::Parameter(format!(
                        "{origin}: phone `{name}`: unknown shape `{shape}` (use a i u e o m_b_p)"
                    ))
                })?;
            if !(w.is_finite() && (0.0..=1.0).contains(w)) {
                return Err(Error::Parameter(format!(
                    "{origin}: phone `{name}`: weight {w} for `{shape}` is outside 0..1"
                )));
            }
            target[idx] = *w;
        }
        if e.class == PhoneClass::Closure {
            target = [0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        }
        let dominance = e.dominance.unwrap_or_else(|| class_dominance(e.class));
        if !(dominance.is_finite() && dominance > 0.0) {
            return Err(Error::Parameter(format!(
                "{origin}: phone `{name}`: dominance {dominance} must be positive"
            )));
        }
        out.insert(
            name,
            PhoneInfo {
                class: e.class,
                target,
                dominance,
            },
        );
    }
    Ok(out)
}

fn parse(text: &str, origin: &str) -> Result<File> {
    serde_json::from_str(text)
        .map_err(|e| Error::Parameter(format!("{origin}:{}: invalid phone map: {e}", e.line())))
}

impl PhoneMap {
    /// The table shipped in `assets/phonemap.json`.
    pub fn builtin() -> Self {
        // The asset is tested to parse; an empty table (every phone neutral) is the only sane
        // fallback if someone breaks it in a build without tests.
        parse(BUILTIN, "assets/phonemap.json")
            .and_then(|f| {
                Ok(Self {
                    phones: convert(f.phones, "assets/phonemap.json")?,
                    rhubarb: convert(f.rhubarb, "assets/phonemap.json")?,
                })
            })
            .unwrap_or_else(|e| {
                log::error!("{e}");
                Self {
                    phones: HashMap::new(),
                    rhubarb: HashMap::new(),
                }
            })
    }

    /// The built-in table with the entries of a user file laid over it.
    pub fn with_overrides(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let origin = path.display().to_string();
        let f = parse(&text, &origin)?;
        let mut map = Self::builtin();
        map.phones.extend(convert(f.phones, &origin)?);
        map.rhubarb.extend(convert(f.rhubarb, &origin)?);
        Ok(map)
    }

    /// Looks a phone label up (see the module docs for the fallbacks).
    pub fn lookup(&self, label: &str) -> Option<&PhoneInfo> {
        let t = label.trim();
        if let Some(p) = self.phones.get(t) {
            return Some(p);
        }
        let base = strip_tags(t);
        for cand in [base.to_owned(), base.to_uppercase(), base.to_lowercase()] {
            if let Some(p) = self.phones.get(&cand) {
                return Some(p);
            }
        }
        let plain = strip_ipa_modifiers(base);
        if plain != base {
            return self.lookup_plain(&plain);
        }
        None
    }

    fn lookup_plain(&self, s: &str) -> Option<&PhoneInfo> {
        self.phones.get(s)
    }

    /// Looks a Rhubarb mouth shape (`A`…`H`, `X`) up.
    pub fn rhubarb(&self, shape: &str) -> Option<&PhoneInfo> {
        self.rhubarb.get(shape.trim())
    }
}

/// `AY1` → `AY`, `dh_B` → `dh`.
fn strip_tags(s: &str) -> &str {
    let s = match s.rsplit_once('_') {
        Some((a, "B" | "I" | "E" | "S")) if !a.is_empty() => a,
        _ => s,
    };
    let t = s.trim_end_matches(['0', '1', '2']);
    if t.is_empty() { s } else { t }
}

fn strip_ipa_modifiers(s: &str) -> String {
    s.chars()
        .filter(|c| {
            !matches!(
                c,
                'ː' | 'ˑ' | 'ʰ' | 'ʷ' | 'ʲ' | 'ˠ' | 'ˤ' | '\'' | 'ˈ' | 'ˌ'
            ) && !('\u{0300}'..='\u{036f}').contains(c)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_parses_and_covers_the_kit() {
        let f = parse(BUILTIN, "builtin").expect("asset parses");
        convert(f.phones, "b").expect("entries valid");
        let m = PhoneMap::builtin();
        let kit = "N a a: b by ch d dy e e: f g gy h hy i i: j k ky m my n ny o o: p py q r ry s sh \
                   silB silE sp t ts u u: w y z";
        for p in kit.split_whitespace() {
            assert!(m.lookup(p).is_some(), "kit phone {p}");
        }
        assert_eq!(m.lookup("m").map(|p| p.class), Some(PhoneClass::Closure));
        assert_eq!(m.lookup("N").map(|p| p.class), Some(PhoneClass::Nasal));
        assert_eq!(m.lookup("n").map(|p| p.class), Some(PhoneClass::Consonant));
        assert_eq!(m.lookup("o:").map(|p| p.target[4]), Some(1.0));
    }

    #[test]
    fn arpabet_ipa_and_fallbacks() {
        let m = PhoneMap::builtin();
        assert_eq!(m.lookup("AY1").map(|p| p.target[0]), Some(1.0));
        assert_eq!(m.lookup("aa_B").map(|p| p.target[0]), Some(1.0));
        assert_eq!(
            m.lookup("dh_I").map(|p| p.class),
            Some(PhoneClass::Consonant)
        );
        assert_eq!(m.lookup("B").map(|p| p.class), Some(PhoneClass::Closure));
        assert_eq!(m.lookup("pʰ").map(|p| p.class), Some(PhoneClass::Closure));
        assert_eq!(m.lookup("iː").map(|p| p.target[1]), Some(1.0));
        assert_eq!(m.lookup("tʲ").map(|p| p.class), Some(PhoneClass::Consonant));
        assert_eq!(m.lookup("").map(|p| p.class), Some(PhoneClass::Silence));
        assert!(m.lookup("zzz").is_none());
        assert_eq!(m.rhubarb("A").map(|p| p.class), Some(PhoneClass::Closure));
        assert_eq!(m.rhubarb("D").map(|p| p.target[0]), Some(1.0));
    }

    #[test]
    fn overrides_replace_entries_and_reject_bad_shapes() {
        let dir = tempfile::tempdir().expect("tmp");
        let p = dir.path().join("map.json");
        std::fs::write(
            &p,
            r#"{"phones": {"w": {"class": "vowel", "shape": {"u": 1}}}}"#,
        )
        .expect("write");
        let m = PhoneMap::with_overrides(&p).expect("override");
        assert_eq!(m.lookup("w").map(|p| p.class), Some(PhoneClass::Vowel));
        assert_eq!(m.lookup("a").map(|p| p.class), Some(PhoneClass::Vowel));
        std::fs::write(
            &p,
            r#"{"phones": {"w": {"class": "vowel", "shape": {"q": 1}}}}"#,
        )
        .expect("write");
        let e = PhoneMap::with_overrides(&p)
            .expect_err("bad shape")
            .to_string();
        assert!(e.contains("map.json") && e.contains("`q`"), "{e}");
    }
}

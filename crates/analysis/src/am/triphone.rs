//! Context-dependent models: a triphone HMM set with the list that maps every logical model
//! (`a-k+i`: `k` after `a`, before `i`) to the physical HMM that stands for it (Julius's
//! `logicalTri`, HTK's HMM list), and the bundled one, the segmentation kit's phonetic
//! tied-mixture triphones.

use super::binhmm;
use super::model::AcousticModel;
use super::packed::PackedModel;
use crate::{Error, Result};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Logical model names (`a-k+i`, `k+i`, `a-k`, `k`) mapped to a model set's physical HMMs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HmmList {
    map: HashMap<String, usize>,
}

impl HmmList {
    /// Parses a list: one logical name per line, optionally followed by the physical name it
    /// stands for (itself when absent); blank lines are skipped. A physical name that is not a
    /// model in `model`, or a line of more than two names, is an error naming `path` and the
    /// line. Every physical model also stands for itself.
    pub fn parse(text: &str, model: &AcousticModel, path: &Path) -> Result<Self> {
        let index: HashMap<&str, usize> = model
            .hmms
            .iter()
            .enumerate()
            .map(|(i, h)| (h.name.as_str(), i))
            .collect();
        let err = |line: usize, message: String| Error::Model {
            path: path.to_path_buf(),
            message: format!("line {line}: {message}"),
        };
        let mut map = HashMap::with_capacity(index.len() + text.len() / 12);
        for (n, line) in text.lines().enumerate() {
            let names: Vec<&str> = line.split_whitespace().collect();
            let (logical, physical) = match names[..] {
                [] => continue,
                [one] => (one, one),
                [logical, physical] => (logical, physical),
                _ => {
                    return Err(err(
                        n + 1,
                        format!("{} names, expected one or two", names.len()),
                    ));
                }
            };
            let Some(&h) = index.get(physical) else {
                return Err(err(
                    n + 1,
                    format!("{physical} is not a model in the HMM set"),
                ));
            };
            map.insert(logical.to_string(), h);
        }
        for (name, &h) in &index {
            map.entry((*name).to_string()).or_insert(h);
        }
        Ok(Self { map })
    }

    /// The physical HMM named by a logical name.
    pub fn get(&self, logical: &str) -> Option<usize> {
        self.map.get(logical).copied()
    }

    /// The physical HMM for phone `c` between `l` and `r` (`None`: a pause or the utterance's
    /// edge). Where the triphone is not listed, the biphones and then the monophone stand in,
    /// as in Julius.
    pub fn resolve(&self, l: Option<&str>, c: &str, r: Option<&str>) -> Option<usize> {
        let mut name = String::with_capacity(16);
        let mut try_name = |l: Option<&str>, r: Option<&str>| {
            name.clear();
            if let Some(l) = l {
                name.push_str(l);
                name.push('-');
            }
            name.push_str(c);
            if let Some(r) = r {
                name.push('+');
                name.push_str(r);
            }
            self.get(&name)
        };
        match (l, r) {
            (Some(_), Some(_)) => try_name(l, r)
                .or_else(|| try_name(l, None))
                .or_else(|| try_name(None, r)),
            _ => try_name(l, r),
        }
        .or_else(|| self.get(c))
    }

    /// How many logical names the list holds.
    pub fn len(&self) -> usize {
        self.map.len()
    }

    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }
}

/// A context-dependent model set and its logical → physical list, with its Gaussians packed
/// once for scoring ([`super::relabel`] runs on every file).
#[derive(Debug, Clone)]
pub struct ContextModel {
    model: AcousticModel,
    list: HmmList,
    packed: PackedModel,
}

impl PartialEq for ContextModel {
    /// The same models and list (the packing follows from the model).
    fn eq(&self, other: &Self) -> bool {
        self.model == other.model && self.list == other.list
    }
}

impl ContextModel {
    pub fn new(model: AcousticModel, list: HmmList) -> Self {
        let packed = PackedModel::new(&model);
        Self {
            model,
            list,
            packed,
        }
    }

    pub fn model(&self) -> &AcousticModel {
        &self.model
    }

    pub fn list(&self) -> &HmmList {
        &self.list
    }

    pub fn packed(&self) -> &PackedModel {
        &self.packed
    }

    /// Reads a Julius binary HMM file and its HMM list.
    pub fn load(hmms: &Path, list: &Path) -> Result<Self> {
        let model = binhmm::load(hmms)?;
        let text = std::fs::read_to_string(list).map_err(|source| Error::Io {
            path: list.to_path_buf(),
            source,
        })?;
        let list = HmmList::parse(&text, &model, list)?;
        Ok(Self::new(model, list))
    }
}

/// The bundled triphones: the segmentation kit's phonetic tied-mixture model (MIT, see
/// `assets/models/License.md`).
static BUNDLED_HMMS: &[u8] = include_bytes!("../../../../assets/models/hmmdefs_ptm_gid.binhmm");
static BUNDLED_LIST: &str = include_str!("../../../../assets/models/logicalTri");
const BUNDLED_NAME: &str = "assets/models/hmmdefs_ptm_gid.binhmm (bundled)";
const BUNDLED_LIST_NAME: &str = "assets/models/logicalTri (bundled)";

/// The bundled triphone model, parsed once on first use and kept for the life of the process.
pub fn bundled() -> Result<&'static ContextModel> {
    static MODEL: OnceLock<std::result::Result<ContextModel, (PathBuf, String)>> = OnceLock::new();
    let parsed = MODEL.get_or_init(|| {
        let split = |e: Error| match e {
            Error::Model { path, message } => (path, message),
            other => (PathBuf::from(BUNDLED_NAME), other.to_string()),
        };
        let model = binhmm::read_binhmm(BUNDLED_HMMS, Path::new(BUNDLED_NAME)).map_err(split)?;
        let list =
            HmmList::parse(BUNDLED_LIST, &model, Path::new(BUNDLED_LIST_NAME)).map_err(split)?;
        Ok(ContextModel::new(model, list))
    });
    match parsed {
        Ok(model) => Ok(model),
        Err((path, message)) => Err(Error::Model {
            path: path.clone(),
            message: message.clone(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toy() -> AcousticModel {
        let mut m = crate::am::decode::tests::toy();
        let x = m.hmms[0].clone();
        for name in ["a-x+b", "x+b"] {
            let mut h = x.clone();
            h.name = name.into();
            m.hmms.push(h);
        }
        m
    }

    #[test]
    fn names_fall_back_from_triphone_to_biphone_to_monophone() {
        let m = toy();
        let list = HmmList::parse("c-x+d a-x+b\nx+q\tx+b\n\ny\n", &m, Path::new("list")).unwrap();
        let tri = m.hmm_index("a-x+b").unwrap();
        let bi = m.hmm_index("x+b").unwrap();
        let mono = m.hmm_index("x").unwrap();
        assert_eq!(list.resolve(Some("c"), "x", Some("d")), Some(tri));
        assert_eq!(list.resolve(Some("a"), "x", Some("b")), Some(tri));
        // Not listed: the right biphone, then the monophone.
        assert_eq!(list.resolve(Some("z"), "x", Some("b")), Some(bi));
        assert_eq!(list.resolve(None, "x", Some("q")), Some(bi));
        assert_eq!(list.resolve(Some("z"), "x", Some("z")), Some(mono));
        assert_eq!(list.resolve(None, "x", None), Some(mono));
        assert_eq!(list.resolve(None, "w", None), None);
    }

    #[test]
    fn a_bad_list_names_the_file_and_line() {
        let m = toy();
        for (text, needle) in [
            ("x\na-x+c a-x+z\n", "line 2: a-x+z is not a model"),
            ("x y z\n", "line 1: 3 names"),
        ] {
            let e = HmmList::parse(text, &m, Path::new("dir/logicalTri"))
                .unwrap_err()
                .to_string();
            assert!(e.contains("dir/logicalTri") && e.contains(needle), "{e}");
        }
    }

    #[test]
    fn the_bundled_triphones_cover_every_context_of_the_monophones() {
        let ctx = bundled().expect("bundled triphones");
        let mono = binhmm::bundled().expect("bundled monophones");
        assert_eq!(ctx.model.conditions, mono.conditions);
        assert!(ctx.list.len() > 20_000, "{}", ctx.list.len());
        // A tied-mixture model: states share their codebooks' Gaussians.
        let first = &ctx.model.states[0].mixtures;
        let sharing = ctx
            .model
            .states
            .iter()
            .filter(|s| std::sync::Arc::ptr_eq(&s.mixtures, first))
            .count();
        assert!(sharing > 1);
        let phones: Vec<&str> = ["a", "i", "u", "e", "o", "k", "m", "N"].into();
        for l in &phones {
            for c in &phones {
                for r in &phones {
                    assert!(
                        ctx.list.resolve(Some(l), c, Some(r)).is_some(),
                        "{l}-{c}+{r}"
                    );
                }
            }
        }
        let h = ctx.list.resolve(Some("k"), "a", Some("m")).unwrap();
        assert_eq!(ctx.model.hmms[h].states.len(), 3);
    }
}

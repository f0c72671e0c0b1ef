//! The recent projects list, kept in the user's config directory.

use std::path::{Path, PathBuf};

const MAX_RECENT: usize = 10;
const FILE: &str = "recent.json";

/// The user's config directory for kuchipaku (`$KUCHIPAKU_CONFIG_DIR`, else
/// `$XDG_CONFIG_HOME/kuchipaku`, else `~/.config/kuchipaku`, else a temp folder).
pub fn config_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("KUCHIPAKU_CONFIG_DIR") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CONFIG_HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(d).join("kuchipaku");
    }
    if let Some(h) = std::env::var_os("HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(h).join(".config").join("kuchipaku");
    }
    std::env::temp_dir().join("kuchipaku")
}

/// Most recent first.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recent {
    pub paths: Vec<PathBuf>,
}

impl Recent {
    /// Reads the list; a missing or unreadable file is an empty list.
    pub fn load(dir: &Path) -> Self {
        let paths = std::fs::read_to_string(dir.join(FILE))
            .ok()
            .and_then(|t| serde_json::from_str::<Vec<PathBuf>>(&t).ok())
            .unwrap_or_default();
        Self { paths }
    }

    /// Puts `path` first and writes the list (failures only log: the list is a convenience).
    pub fn add(&mut self, dir: &Path, path: &Path) {
        let path = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        self.paths.retain(|p| p != &path);
        self.paths.insert(0, path);
        self.paths.truncate(MAX_RECENT);
        let json = serde_json::to_string_pretty(&self.paths).unwrap_or_default();
        let write = std::fs::create_dir_all(dir)
            .map_err(|e| crate::ViewerError::io(dir, e))
            .and_then(|()| crate::project::write_atomic(&dir.join(FILE), json.as_bytes()));
        if let Err(e) = write {
            log::warn!("recent projects: {e}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn most_recent_first_without_duplicates() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let mut r = Recent::load(tmp.path());
        assert!(r.paths.is_empty());
        for p in [
            "/a.kuchipaku.json",
            "/b.kuchipaku.json",
            "/a.kuchipaku.json",
        ] {
            r.add(tmp.path(), Path::new(p));
        }
        let back = Recent::load(tmp.path());
        assert_eq!(
            back.paths,
            [
                PathBuf::from("/a.kuchipaku.json"),
                PathBuf::from("/b.kuchipaku.json")
            ]
        );
    }
}

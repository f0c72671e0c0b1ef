//! The viewer's project file. Its format (paths relative to the project, the artist's scene,
//! the editing settings, versioning, atomic saves and the recovery file) lives in
//! `kuchipaku-runtime`, so a game reads the same file without the viewer: see
//! [`kuchipaku_runtime::project`].

use crate::error::Result;
use std::path::Path;

pub use kuchipaku_runtime::project::{
    InputKind, PROJECT_EXTENSION, PROJECT_FORMAT, PROJECT_VERSION, PhonesFrom, Project, Settings,
    is_project_path, pending_recovery, recovery_path,
};

/// [`kuchipaku_runtime::write_atomic`] with the viewer's error type.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    Ok(kuchipaku_runtime::write_atomic(path, bytes)?)
}

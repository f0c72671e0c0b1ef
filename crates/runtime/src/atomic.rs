//! Saves that a crash cannot tear: [`kuchipaku_atomic`] with the data forced to disk, and the
//! runtime's error naming the file.

use crate::error::{Error, Result};
use kuchipaku_atomic::Durability;
use std::path::Path;

/// Writes `bytes` to `path` so that a crash or a power cut leaves the old or the new content,
/// never a mix (an artist's project: [`Durability::Synced`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    kuchipaku_atomic::write_bytes(path, bytes, Durability::Synced).map_err(|e| Error::io(path, e))
}

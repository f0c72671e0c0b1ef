//! Writing result files so that a failure never leaves a partial file behind.

use kuchipaku_atomic::Durability;
use std::io::{self, Write};
use std::path::Path;

/// Writes `path` atomically ([`kuchipaku_atomic::write`]): a hidden file beside it, then a
/// rename; on error `path` is untouched.
///
/// The CLI's outputs (tracks, CSVs, alignments, PNGs) are made again by running the command, so
/// the data is not forced to disk before the rename ([`Durability::Renamed`]: `fsync` was a
/// quarter of `formants`' file-to-file time); the viewer's project saves, which hold an artist's
/// work, do force it.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> io::Result<()> {
    kuchipaku_atomic::write(path, Durability::Renamed, write)
}

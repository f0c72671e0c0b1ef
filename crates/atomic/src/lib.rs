//! # kuchipaku-atomic
//!
//! The one way kuchipaku writes a file: the bytes go to a hidden sibling (`dir/.name.tmp-PID`),
//! which is then renamed over the target. A reader, a crash or an error mid-write sees the old
//! file or the whole new one, never a part; on error the sibling is removed and the target is
//! untouched. A link to a file replaces the file and keeps the link; something that is not a
//! regular file (`-o /dev/stdout`, a named pipe) is written into directly, since there is nothing
//! to rename over.
//!
//! How hard to insist that the new bytes reach the disk is the caller's choice
//! ([`Durability`]): an artist's project is forced to disk before the rename; a result file
//! that the command makes again (a track, a CSV, a PNG) is not, because `fsync` was a quarter
//! of `kuchipaku formants`' file-to-file time.
//!
//! ```
//! use kuchipaku_atomic::{Durability, write_bytes};
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("line.kuchipaku.json");
//! write_bytes(&path, b"{}", Durability::Synced)?;
//! assert_eq!(std::fs::read(&path)?, b"{}");
//! # Ok::<(), std::io::Error>(())
//! ```

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Whether the data is forced to disk before the rename.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Durability {
    /// `fsync` the file before the rename and the directory after it: after a power cut the
    /// path holds the old or the new content. For work that cannot be made again.
    Synced,
    /// Rename only: atomic for readers and for a crash of the program, not for a power cut.
    /// For outputs that running the command again regenerates.
    Renamed,
}

/// Writes `path` atomically with what `write` puts into a buffered writer.
///
/// Errors are the I/O error as it came (the caller names the path in its own error type).
pub fn write(
    path: &Path,
    durability: Durability,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> io::Result<()> {
    let resolved;
    let path = match fs::metadata(path) {
        // `-o /dev/stdout`, a named pipe, a device: nothing to rename over (renaming would
        // replace the device's name with a plain file), so the bytes go straight in.
        Ok(meta) if !meta.is_file() => return write_in_place(path, write),
        // A link to a file: the file is replaced, the link stays.
        Ok(_) if fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()) => {
            resolved = fs::canonicalize(path)?;
            resolved.as_path()
        }
        _ => path,
    };
    let tmp = temp_path(path);
    let result = (|| {
        let mut out = BufWriter::new(File::create(&tmp)?);
        write(&mut out)?;
        let file = out.into_inner().map_err(io::IntoInnerError::into_error)?;
        if durability == Durability::Synced {
            file.sync_all()?;
        }
        drop(file);
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
        return result;
    }
    if durability == Durability::Synced {
        // The rename is durable once the directory entry is on disk. Not every platform lets a
        // directory be opened for syncing; the rename itself is atomic either way.
        if let Ok(dir) = File::open(parent(path)) {
            let _ = dir.sync_all();
        }
    }
    Ok(())
}

/// Writes into something that is not a regular file (a pipe, a terminal, `/dev/null`).
fn write_in_place(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> io::Result<()> {
    let mut out = BufWriter::new(fs::OpenOptions::new().write(true).open(path)?);
    write(&mut out)?;
    out.flush()
}

/// [`write`] for bytes already in memory.
pub fn write_bytes(path: &Path, bytes: &[u8], durability: Durability) -> io::Result<()> {
    write(path, durability, |w| w.write_all(bytes))
}

/// The folder a relative or bare file name lives in (`.` for `line.json`).
fn parent(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// The hidden sibling used while writing: `dir/.name.tmp-PID`.
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    parent(path).join(format!(".{name}.tmp-{}", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(dir)
            .expect("read dir")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_sibling() {
        for durability in [Durability::Synced, Durability::Renamed] {
            let dir = tempfile::tempdir().expect("tempdir");
            let p = dir.path().join("x.csv");
            fs::write(&p, b"old").expect("seed");
            let err = write(&p, durability, |w| {
                w.write_all(b"partial")?;
                Err(io::Error::other("boom"))
            });
            assert_eq!(err.expect_err("the closure failed").to_string(), "boom");
            assert_eq!(fs::read(&p).expect("read"), b"old", "{durability:?}");
            assert_eq!(entries(dir.path()), ["x.csv"], "{durability:?}");
        }
    }

    #[test]
    fn a_write_replaces_the_file_whole() {
        for durability in [Durability::Synced, Durability::Renamed] {
            let dir = tempfile::tempdir().expect("tempdir");
            let p = dir.path().join("x.json");
            fs::write(&p, b"a much longer old content").expect("seed");
            write_bytes(&p, b"new", durability).expect("write");
            assert_eq!(fs::read(&p).expect("read"), b"new");
            assert_eq!(entries(dir.path()), ["x.json"]);
        }
    }

    #[test]
    fn a_missing_folder_is_an_error_and_creates_nothing() {
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("no/such/x.json");
        let err = write_bytes(&p, b"x", Durability::Synced).expect_err("no folder");
        assert_eq!(err.kind(), io::ErrorKind::NotFound);
        assert!(entries(dir.path()).is_empty());
    }

    #[cfg(unix)]
    #[test]
    fn a_device_or_a_link_keeps_its_name() {
        // `-o /dev/null` (or /dev/stdout): written into, never renamed over.
        write_bytes(Path::new("/dev/null"), b"x", Durability::Synced).expect("/dev/null");
        let meta = fs::symlink_metadata("/dev/null").expect("/dev/null is still there");
        assert!(!meta.is_file(), "/dev/null was replaced by a file");

        let dir = tempfile::tempdir().expect("tempdir");
        let file = dir.path().join("real.csv");
        let link = dir.path().join("link.csv");
        fs::write(&file, b"old").expect("seed");
        std::os::unix::fs::symlink(&file, &link).expect("symlink");
        write_bytes(&link, b"new", Durability::Renamed).expect("through the link");
        assert!(
            fs::symlink_metadata(&link)
                .expect("link")
                .file_type()
                .is_symlink()
        );
        assert_eq!(fs::read(&file).expect("read"), b"new");
        assert_eq!(entries(dir.path()), ["link.csv", "real.csv"]);
    }

    #[test]
    fn the_sibling_is_hidden_beside_the_target() {
        assert_eq!(
            temp_path(Path::new("out/x.png")),
            PathBuf::from(format!("out/.x.png.tmp-{}", std::process::id()))
        );
        assert_eq!(
            temp_path(Path::new("x.png")),
            PathBuf::from(format!("./.x.png.tmp-{}", std::process::id()))
        );
    }
}

//! Writing result files so that a failure never leaves a partial file behind.

use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Writes `path` atomically: the bytes go to a hidden file beside it, then are renamed over
/// `path`. On error the temporary file is removed and `path` is untouched, so a reader sees the
/// old file or the whole new one, never a partial one.
///
/// The CLI's outputs (tracks, CSVs, alignments, PNGs) are made again by running the command, so
/// the data is not forced to disk before the rename (no `fsync`: it was a quarter of `formants`'
/// file-to-file time); the viewer's project saves, which hold an artist's work, do force it.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> io::Result<()> {
    let tmp = temp_path(path);
    let result = (|| {
        let mut file = io::BufWriter::new(File::create(&tmp)?);
        write(&mut file)?;
        file.into_inner().map_err(io::IntoInnerError::into_error)?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// The hidden sibling used by [`write_atomic`]: `dir/.name.tmp-PID`.
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_write_leaves_nothing() {
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("x.csv");
        let err = write_atomic(&p, |w: &mut dyn Write| {
            w.write_all(b"partial")?;
            Err(io::Error::other("boom"))
        });
        assert!(err.is_err());
        assert_eq!(fs::read_dir(dir.path()).expect("read dir").count(), 0);
        write_atomic(&p, |w: &mut dyn Write| w.write_all(b"ok")).expect("write");
        assert_eq!(fs::read(&p).expect("read"), b"ok");
    }
}

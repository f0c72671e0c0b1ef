//! The crate's one error type.

use std::path::PathBuf;

/// Result alias for this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong loading a line or a project, or writing a frame. Messages name
/// the file and the problem in one line.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The output slice passed to `write` is shorter than the face's list of morph targets.
    #[error("output buffer holds {have} weights, {need} are needed (one per morph target)")]
    BufferTooSmall { need: usize, have: usize },
    /// The character mapping moves none of the face's morph targets: the wrong mapping for
    /// this face, or target names the mapping does not use.
    #[error(
        "the character mapping moves none of the face's {targets} morph targets \
         (mouth shapes name e.g. {example:?}): wrong mapping for this face?"
    )]
    NothingMapped { targets: usize, example: String },
    /// No mapping convention (VRM 1, VRM 0, ARKit, ICT) fits the face's target names.
    #[error(
        "no known target names among the face's {targets} morph targets (looked for VRM \
         `aa ih ou ee oh`, VRM 0 `A I U E O`, ARKit `jawOpen mouthSmileLeft …`): pass a mapping file"
    )]
    UnknownConvention { targets: usize },
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {source}")]
    Track {
        path: PathBuf,
        #[source]
        source: kuchipaku_analysis::TrackError,
    },
    /// The project file is not valid JSON or not a kuchipaku project.
    #[error("{path}: not a valid kuchipaku project: {message}")]
    ProjectFormat { path: PathBuf, message: String },
    /// The project was written by a newer kuchipaku; it is never overwritten.
    #[error(
        "{path}: project version {found} is newer than this kuchipaku understands (up to {supported}); \
         it was opened read-only and will not be overwritten"
    )]
    FutureVersion {
        path: PathBuf,
        found: u32,
        supported: u32,
    },
    /// The project on disk must not be written (future version, or opened read-only).
    #[error("{path}: refusing to overwrite a project this kuchipaku cannot read")]
    ReadOnly { path: PathBuf },
    #[error(transparent)]
    Morph(#[from] kuchipaku_morph::Error),
    #[error(transparent)]
    Analysis(#[from] kuchipaku_analysis::Error),
}

impl Error {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}

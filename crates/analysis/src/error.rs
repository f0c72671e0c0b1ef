//! The analysis crate's error type.

use std::path::PathBuf;

/// Result alias for the analysis crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong while analysing speech or reading user files.
///
/// Messages name the file (where there is one) and the problem, in one line, so the command line
/// can print them as they are.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The audio could not be decoded or is unusable (empty, NaN, absurd rate, …).
    #[error("{path}: {message}")]
    Audio { path: PathBuf, message: String },
    /// A calibration file or calibration recording is unusable.
    #[error("{path}: {message}")]
    Calibration { path: PathBuf, message: String },
    /// An alignment file is malformed; `line` is 1-based, 0 when not tied to a line.
    #[error("{path}:{line}: {message}")]
    Alignment {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// An acoustic model file (Julius `.binhmm`, HTK MMF) is malformed or unsupported.
    #[error("{path}: {message}")]
    Model { path: PathBuf, message: String },
    /// A transcript cannot be turned into phones; `position` is the 1-based character index.
    #[error("{source_name}: character {position} `{character}`: {message}")]
    Transcript {
        source_name: String,
        position: usize,
        character: String,
        message: String,
    },
    /// The transcript does not fit the audio (forced alignment failed or fits badly).
    #[error("{source_name}: {message}")]
    Mismatch {
        source_name: String,
        message: String,
    },
    /// A parameter is out of range (fps, step, ceiling, …).
    #[error("invalid parameter: {0}")]
    Parameter(String),
    #[error(transparent)]
    Track(#[from] crate::track::TrackError),
}

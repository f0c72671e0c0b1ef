//! The viewer's error type.

use std::path::PathBuf;

/// Result alias for the viewer crate.
pub type Result<T, E = ViewerError> = std::result::Result<T, E>;

/// Everything that can go wrong in the viewer. Messages name the file and the problem in one line,
/// so the UI can show them as they are.
#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The project file: unreadable, not a project, from a newer kuchipaku, or read-only.
    #[error(transparent)]
    Project(#[from] kuchipaku_runtime::Error),
    /// Audio could not be read, decoded or analysed (the message names the file).
    #[error("cannot use audio: {0}")]
    Audio(#[source] kuchipaku_analysis::Error),
    /// An alignment or calibration file is unusable (the message names the file).
    #[error(transparent)]
    Analysis(kuchipaku_analysis::Error),
    /// A calibration folder's five vowels could not be made into a calibration.
    #[error("{dir}: calibrating from the vowels: {source}")]
    Calibration {
        dir: PathBuf,
        #[source]
        source: kuchipaku_analysis::Error,
    },
    /// A character mapping is unusable (the message names the file).
    #[error(transparent)]
    Mapping(kuchipaku_morph::Error),
    /// A calibration folder without exactly one recording of each vowel.
    #[error("{dir}: {problem}")]
    Vowels { dir: PathBuf, problem: String },
    /// The transcript cannot be aligned: a character that is not kana or romaji (named, with
    /// its position), an empty text, or a text the audio cannot hold.
    #[error("{}", transcript_message(.0))]
    Transcript(#[source] kuchipaku_analysis::Error),
    /// The window or GPU could not be started (no display, no adapter).
    #[error("cannot start the viewer window: {0}")]
    Window(#[source] eframe::Error),
    /// Live input: a take that cannot be encoded as WAV.
    #[error("live take: cannot encode the take: {0}")]
    TakeWav(#[source] hound::Error),
    /// Export failed.
    #[error("export to {path}: {source}")]
    Export {
        path: PathBuf,
        #[source]
        source: crate::export::ExportError,
    },
}

impl ViewerError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}

/// The analysis crate's transcript messages, with an empty transcript said plainly (it has no
/// character to point at).
fn transcript_message(e: &kuchipaku_analysis::Error) -> String {
    match e {
        kuchipaku_analysis::Error::Transcript {
            source_name,
            position: 0,
            message,
            ..
        } => format!("{source_name}: {message}: type what the line says, in kana or romaji"),
        e => e.to_string(),
    }
}

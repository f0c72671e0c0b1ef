//! The command line's error: one line naming the file and the problem.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Analysis(#[from] kuchipaku::analysis::Error),
    #[error(transparent)]
    Morph(#[from] kuchipaku::morph::Error),
    #[error(transparent)]
    Runtime(#[from] kuchipaku::runtime::Error),
    #[error(transparent)]
    Viewer(#[from] kuchipaku::viewer::ViewerError),
    #[error(transparent)]
    Live(#[from] kuchipaku::live::LiveError),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Usage(String),
    #[error("{failed} of {total} files failed (see the messages above)")]
    Batch { failed: usize, total: usize },
}

impl CliError {
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| Self::Io { path, source }
    }
}

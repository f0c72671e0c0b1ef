//! The crate's one error type.

use std::path::PathBuf;

/// Result alias for this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong loading, blending, rendering or exporting a face.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not valid glTF JSON: {source}")]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    /// The file is structurally broken (bad GLB header, index out of range, data outside a buffer…).
    #[error("{path}: {what}")]
    Invalid { path: PathBuf, what: String },
    /// Valid glTF that uses something this crate does not read.
    #[error("{path}: unsupported: {what}")]
    Unsupported { path: PathBuf, what: String },
    #[error("{path}: no mesh with morph targets")]
    NoMorphTargets { path: PathBuf },
    #[error("weight vector has {got} entries but the face has {expected} morph targets")]
    WeightCount { expected: usize, got: usize },
    #[error("weight {index} is {value}, weights must be finite")]
    BadWeight { index: usize, value: f32 },
    /// An output slice shorter than the weights to write into it.
    #[error("output buffer holds {have} weights, {need} are needed (one per morph target)")]
    BufferTooSmall { need: usize, have: usize },
    #[error("{0}")]
    Mapping(String),
    #[cfg(feature = "gpu")]
    #[error(
        "no GPU adapter found ({0}). For headless/CI use install lavapipe: `apt-get install mesa-vulkan-drivers libvulkan1` and run with WGPU_BACKEND=vulkan"
    )]
    NoAdapter(String),
    #[cfg(feature = "gpu")]
    #[error("GPU device request failed: {0}")]
    Device(#[from] wgpu::RequestDeviceError),
    #[cfg(feature = "gpu")]
    #[error("GPU error: {0}")]
    Gpu(String),
    #[cfg(feature = "gpu")]
    #[error("{path}: image: {source}")]
    Image {
        path: PathBuf,
        #[source]
        source: image::ImageError,
    },
    #[error("{0}")]
    Input(String),
}

impl Error {
    pub(crate) fn invalid(path: &std::path::Path, what: impl Into<String>) -> Self {
        Self::Invalid {
            path: path.to_path_buf(),
            what: what.into(),
        }
    }
    pub(crate) fn unsupported(path: &std::path::Path, what: impl Into<String>) -> Self {
        Self::Unsupported {
            path: path.to_path_buf(),
            what: what.into(),
        }
    }
    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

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
    #[error("mapping JSON: {0}")]
    MappingJson(#[source] serde_json::Error),
    #[error("no morph target {index}")]
    NoTarget { index: usize },
    #[error("the mapping names no mouth targets of this face")]
    NoMouthTargets,
    #[error("the mouth targets move no vertices")]
    NoMovingVertices,
    /// Two inputs that must have the same length do not.
    #[error("{got} {what} for {expected} {per}")]
    CountMismatch {
        what: &'static str,
        got: usize,
        per: &'static str,
        expected: usize,
    },
    #[error("non-finite {what}")]
    NonFinite { what: &'static str },
    /// Something made for one face given with another.
    #[error("{what} belong to different faces")]
    OtherFace { what: &'static str },
    #[error("fps {fps} must be positive")]
    BadFps { fps: f64 },
    #[error("no frames to export")]
    NoFrames,
    #[error("key frame list is empty")]
    NoKeys,
    #[error("key frame {key} is past the last frame ({last})")]
    KeyPastEnd { key: u32, last: usize },
    #[error("{path}: output must end in .glb or .gltf")]
    OutputExtension { path: PathBuf },
    #[error("JSON: {0}")]
    ExportJson(#[source] serde_json::Error),
    #[cfg(feature = "gpu")]
    #[error(
        "no GPU adapter found ({0}). For headless/CI use install lavapipe: `apt-get install mesa-vulkan-drivers libvulkan1` and run with WGPU_BACKEND=vulkan"
    )]
    NoAdapter(String),
    #[cfg(feature = "gpu")]
    #[error("GPU device request failed: {0}")]
    Device(#[from] wgpu::RequestDeviceError),
    #[cfg(feature = "gpu")]
    #[error("waiting for the GPU: {0}")]
    Poll(#[from] wgpu::PollError),
    #[cfg(feature = "gpu")]
    #[error("mapping a GPU buffer: {0}")]
    Map(#[from] wgpu::BufferAsyncError),
    #[cfg(feature = "gpu")]
    #[error("reading a mapped GPU buffer: {0}")]
    MapRange(#[from] wgpu::MapRangeError),
    #[cfg(feature = "gpu")]
    #[error("the GPU readback callback never ran")]
    ReadbackLost,
    #[cfg(feature = "gpu")]
    #[error("GPU readback of {bytes} bytes does not hold whole {what}")]
    ReadbackSize { what: &'static str, bytes: usize },
    /// A buffer larger than one storage binding of this device.
    #[cfg(feature = "gpu")]
    #[error("{what} need {need} bytes, the device binds at most {max}")]
    BindingTooLarge { what: String, need: u64, max: u64 },
    #[cfg(feature = "gpu")]
    #[error("render size {width}×{height} is not within 1..={max}")]
    RenderSize { width: u32, height: u32, max: u32 },
    /// A caller's buffer that cannot take the blended vertices.
    #[cfg(feature = "gpu")]
    #[error(
        "output buffer must have STORAGE | COPY_DST usage and {need} bytes (has {usage}, {have} bytes)"
    )]
    OutputBuffer { need: u64, have: u64, usage: String },
    /// A caller's texture the renderer cannot draw into.
    #[cfg(feature = "gpu")]
    #[error(
        "render target is {found}; the renderer draws single-sample 2D {want} render attachments"
    )]
    RenderTarget { found: String, want: String },
    #[cfg(feature = "gpu")]
    #[error("{path}: image: {source}")]
    Image {
        path: PathBuf,
        #[source]
        source: image::ImageError,
    },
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

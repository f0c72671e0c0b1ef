//! Live input's error type.

/// Why a live take could not start or go on. One line each, naming the device, file or host.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    #[error(transparent)]
    Analysis(#[from] kuchipaku_analysis::Error),
    /// The sound device: no library, no device, a refused rate, a device that went away.
    #[error(transparent)]
    Device(#[from] kuchipaku_audio::Error),
    /// An input that says it has no channels.
    #[error("the input has no channels")]
    NoChannels,
    /// The latency measurement's test signal holds no steady stretch to measure against.
    #[error("latency signal too short")]
    LatencySignalTooShort,
    /// The latency measurement's output never answered an event of its test signal.
    #[error("the output never crossed half-way ({half:.3}) around the event at {at_s:.3} s")]
    LatencyNoResponse { half: f32, at_s: f64 },
    /// The VMC target is no address (`HOST:PORT`) or its host does not resolve.
    #[error("VMC target {target}: {message}")]
    VmcTarget { target: String, message: String },
    /// The local address to send from could not be bound (a port in use).
    #[error("VMC: cannot send from {bind}: {source}")]
    VmcBind {
        bind: String,
        #[source]
        source: std::io::Error,
    },
    /// Sending failed; `refused` when the target said no app listens on that port.
    #[error("VMC target {target}: {}", if *refused { "nothing listens on that port (is the receiving app running, with its VMC receiver on?)".to_owned() } else { format!("send failed ({source})") })]
    VmcSend {
        target: String,
        refused: bool,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Mapping {
        path: std::path::PathBuf,
        message: String,
    },
    /// Standard output was closed (the reader of the JSON lines went away).
    #[error("standard output: {0}")]
    Output(#[source] std::io::Error),
}

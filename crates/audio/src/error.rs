//! The audio crate's error type.

/// Result alias for the audio crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Why a sound device could not be used. Messages are one line naming the library or device.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The sound library is missing (no ALSA runtime installed) or not loadable.
    #[error("{library} could not be loaded ({source})")]
    Load {
        library: String,
        #[source]
        source: libloading::Error,
    },
    /// The library is too old or not libasound.
    #[error("{library} lacks {symbol} ({source})")]
    Symbol {
        library: String,
        symbol: String,
        #[source]
        source: libloading::Error,
    },
    #[error("bad ALSA device name {0:?}")]
    DeviceName(String),
    /// No such device, or it is busy.
    #[error("ALSA {direction} device \"{device}\" could not be opened ({message})")]
    Open {
        device: String,
        direction: &'static str,
        message: String,
    },
    /// The device does not take the sample format, rate or channel count asked for.
    #[error("ALSA device \"{device}\" refused {what} ({message})")]
    Refused {
        device: String,
        what: String,
        message: String,
    },
    /// Reading or writing failed for good: the device went away (unplugged, server stopped).
    #[error("ALSA device \"{device}\" stopped: {operation} failed ({message})")]
    Stopped {
        device: String,
        operation: &'static str,
        message: String,
    },
    #[error("no audio thread ({0})")]
    Thread(#[source] std::io::Error),
}

//! # kuchipaku-audio
//!
//! Sound in and out through ALSA, for the viewer's playback and for live input (the viewer's
//! live mode, `kuchipaku live`, a game that wants to capture without the viewer). Device I/O
//! only: no analysis, no resampling beyond what playback needs.
//!
//! `libasound.so.2` is opened with `dlopen` (the `libloading` crate) when a stream is opened, not
//! linked: the build needs no ALSA headers or `pkg-config`, and the same binary starts on a
//! machine without any audio library, where [`Player::open`] or [`Capture::open`] says why. No
//! maintained crate does this today (cpal, and so rodio, always link `alsa-sys`). On a desktop
//! the `default` device is PipeWire, PulseAudio or dmix/dsnoop.
//!
//! ```no_run
//! use kuchipaku_audio::{Capture, CaptureConfig, LIBRARY};
//! let mut mic = Capture::open(LIBRARY, &CaptureConfig::default())?;
//! let (rate, channels) = (mic.rate(), mic.channels());
//! let mut block = Vec::new();
//! mic.read(&mut block)?; // 10 ms, interleaved, −1..1
//! # Ok::<(), kuchipaku_audio::Error>(())
//! ```

mod api;
pub mod capture;
mod error;
pub mod playback;

pub use capture::{Capture, CaptureConfig};
pub use error::{Error, Result};
pub use playback::Player;

/// The sound library's file name (the runtime package's, not the `-dev` symlink).
pub const LIBRARY: &str = "libasound.so.2";
/// The device opened unless another is named.
pub const DEVICE: &str = "default";

//! # kuchipaku-analysis
//!
//! Speech analysis for lip sync. Audio in, one row of mouth-shape weights α_i per animation frame
//! out. No GPU, no windows: this crate is pure Rust DSP and file parsing, usable in a game's
//! asset pipeline or at run time.

pub mod audio;
mod error;
pub mod track;

pub use error::{Error, Result};
pub use track::{CLOSED, Keyframes, ShapeKeys, Track, TrackError, TrackSource, VOWELS, default_shapes};

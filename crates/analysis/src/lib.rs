//! # kuchipaku-analysis
//!
//! Speech analysis for lip sync. Audio in, one row of mouth-shape weights α_i per animation frame
//! out. No GPU, no windows: this crate is pure Rust DSP and file parsing, usable in a game's
//! asset pipeline or at run time.

pub mod acoustic;
pub mod align;
pub mod audio;
pub mod calibration;
pub mod closure;
mod error;
pub mod features;
pub mod formant;
pub mod frame;
pub mod julius;
pub mod keyframes;
pub mod lpc;
pub mod phones;
pub mod pipeline;
pub mod roots;
pub mod stream;
pub mod timing;
pub mod track;
pub mod tracker;
pub mod vowel;

pub use error::{Error, Result};
pub use track::{
    CLOSED, Keyframes, ShapeKeys, Track, TrackError, TrackSource, VOWELS, default_shapes,
};

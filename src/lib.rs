//! # kuchipaku
//!
//! Speech to facial animation for 3D game characters. This facade re-exports the three crates
//! that do the work and holds the few lines of glue the command line shares with them:
//!
//! - [`analysis`]: audio → formants → mouth-shape weights per animation frame (a [`analysis::Track`]);
//!   alignment files from forced aligners; speaker calibration; keyframe reduction.
//! - [`morph`]: a glTF face with morph targets, composed with the artist's curves
//!   (ΔC = γ·ΔP + ΔE + ΔM) and blended on the GPU (or by the CPU twin); offscreen rendering; export.
//! - [`runtime`]: what a game embeds: weights per frame from a track or live audio, with the
//!   artist's curves from the project file (whose format it owns).
//! - [`viewer`]: the artist's egui app.
//! - [`audio`]: sound in and out (ALSA, loaded at run time).
//! - [`live`]: a microphone through the streaming analyser, the weights sent on as they are
//!   final (JSON lines, the VMC protocol), and the measurement of its latency.
//!
//! See `ARCHITECTURE.md` for how they fit together.

pub use kuchipaku_analysis as analysis;
pub use kuchipaku_audio as audio;
pub use kuchipaku_live as live;
pub use kuchipaku_morph as morph;
pub use kuchipaku_runtime as runtime;
pub use kuchipaku_viewer as viewer;

pub mod output;

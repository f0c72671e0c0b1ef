//! # kuchipaku-analysis
//!
//! Speech analysis for lip sync. Audio in, one row of mouth-shape weights α_i per animation frame
//! out. No GPU, no windows: this crate is pure Rust DSP and file parsing, usable in a game's
//! asset pipeline or at run time.
//!
//! ## Offline: a line of dialogue to a track
//!
//! ```
//! use kuchipaku_analysis::pipeline::{AnalyzeOptions, analyze};
//! # fn main() -> kuchipaku_analysis::Result<()> {
//! let sample = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/sample/");
//! let opts = AnalyzeOptions {
//!     fps: 30.0,
//!     // The exact phone timings; without them the mouth shapes come from the audio alone.
//!     alignment: Some(format!("{sample}spk1_s01.truth.lab").into()),
//!     max_error: Some(0.02), // also reduce to keyframes within 0.02
//!     ..AnalyzeOptions::default()
//! };
//! let track = analyze(format!("{sample}spk1_s01.wav").as_ref(), &opts)?;
//! assert_eq!(&track.shapes[..5], &["a", "i", "u", "e", "o"]);
//! let frame = track.frame_at(0.77); // inside the あ of パン
//! assert!(track.weight(frame, "a") > 0.5);
//! # Ok(()) }
//! ```
//!
//! ## In a game loop: streaming
//!
//! ```
//! use kuchipaku_analysis::acoustic::AcousticOptions;
//! use kuchipaku_analysis::stream::StreamAnalyzer;
//! # fn main() -> kuchipaku_analysis::Result<()> {
//! let mut stream = StreamAnalyzer::new(16_000, AcousticOptions { fps: 60.0, ..Default::default() })?;
//! let block = vec![0.0f32; 16_000 / 60]; // one game frame of microphone or voice-line audio
//! for frame in stream.push(&block) {
//!     // frame.weights: a i u e o m_b_p for animation frame `frame.frame`
//!     assert!(frame.weights.iter().all(|w| (0.0..=1.0).contains(w)));
//! }
//! assert!(stream.latency_s() <= 0.050); // window + look-ahead at 60 fps
//! # Ok(()) }
//! ```
//!
//! ## Modules
//!
//! | module | holds |
//! |---|---|
//! | [`audio`] | decoding (WAV of any depth via hound, others via symphonia), downmix, resampling, a streaming reader |
//! | [`frame`], [`lpc`], [`roots`], [`formant`], [`tracker`] | framing, Burg/Levinson LPC, closed-phase weighted LPC (the default for formants), polynomial roots, formant candidates and bandwidths, the Viterbi tracker |
//! | [`features`], [`calibration`], [`vowel`], [`closure`], [`acoustic`], [`stream`] | per-frame features, the speaker calibration file, vowel and lip-closure weights, audio → [`Track`], its streaming twin |
//! | [`am`] | kuchipaku's own acoustic model: HMM readers, Julius's front end, kana → phones, forced alignment, the phone loop (audio alone, any voice) |
//! | [`align`], [`phones`], [`julius`] | alignment readers/writers, the phone → mouth-shape map, Julius's traps |
//! | [`timing`], [`keyframes`], [`pipeline`] | the timing model (influence times, closures, visual lead), optimal keyframe reduction, the whole job |
//! | [`track`] | the result: weights per animation frame |

pub mod acoustic;
pub mod align;
pub mod am;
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

//! # kuchipaku-runtime
//!
//! kuchipaku in a game: a face's morph-target weights every frame, from a line analysed ahead
//! of time (a [`Track`], played at the audio clock) or from live audio (the streaming
//! analyser), with the artist's γ/β/ΔM curves from the project file the viewer saves. Names are
//! resolved once when a line starts; [`TrackPlayer::write`] and [`LivePlayer::write`] are
//! arithmetic on slices and allocate nothing. No GPU, no windows: the engine blends the mesh
//! (or `kuchipaku-morph`'s `GpuBlender`/`CpuBlender` does).
//!
//! ```
//! use kuchipaku_runtime::{Character, Face, Lipsync, Project, load_track};
//! # fn main() -> kuchipaku_runtime::Result<()> {
//! let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/");
//! // The game knows its mesh's morph target names; here they come from the bundled glTF.
//! let face = Face::load(format!("{assets}face/ict_face_arkit.glb").as_ref())?;
//! let mapping = Character::load(format!("{assets}face/ict_face_arkit.mapping.json").as_ref())?;
//! let lipsync = Lipsync::new(face.target_names(), mapping);
//! // With the artist's curves: `.with_scene(Project::load(path)?.scene)`.
//! # let _ = Project::load;
//!
//! let mut line = lipsync.play(load_track(format!("{assets}sample/spk1_s01.track.json").as_ref())?)?;
//! let mut weights = vec![0.0; line.target_count()];
//! for frame in 0..90 {
//!     let audio_clock = frame as f64 / 60.0; // the voice line's playback position
//!     line.write(audio_clock, &mut weights)?; // no allocation
//!     // engine.set_morph_weights(&weights);
//! }
//! # Ok(()) }
//! ```
//!
//! A face whose targets follow VRM 1 (`aa ih ou ee oh`), VRM 0 (`A I U E O`) or ARKit needs no
//! mapping file: [`Lipsync::for_targets`].
//!
//! | module | holds |
//! |---|---|
//! | `lipsync` | [`Lipsync`]: a face's targets, mapping and scene, set up once |
//! | `player`, `live` | [`TrackPlayer`] (an analysed line), [`LivePlayer`] (the streaming analyser) |
//! | `convention` | [`Convention`]: mappings for VRM 1, VRM 0, ARKit and ICT-FaceKit names |
//! | `inspect` | [`strongest`]: a frame's strongest targets, for a log line or an overlay |
//! | [`project`] | the project file (`*.kuchipaku.json`): inputs, the artist's [`Scene`], settings |
//! | `atomic` | [`write_atomic`]: saves that a crash cannot tear |
//! | `error` | [`Error`], one enum for the crate |

mod atomic;
mod convention;
mod error;
mod inspect;
mod lipsync;
mod live;
mod player;
pub mod project;

pub use atomic::write_atomic;
pub use convention::{Convention, character_for};
pub use error::{Error, Result};
pub use inspect::strongest;
pub use lipsync::Lipsync;
pub use live::LivePlayer;
pub use player::{TrackPlayer, load_track};
pub use project::Project;

pub use kuchipaku_analysis::Track;
pub use kuchipaku_analysis::acoustic::AcousticOptions;
pub use kuchipaku_analysis::stream::StreamAnalyzer;
pub use kuchipaku_morph::{Character, Curve, Face, Interp, Key, Scene};
pub use {kuchipaku_analysis as analysis, kuchipaku_morph as morph};

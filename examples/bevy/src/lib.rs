//! kuchipaku in a Bevy game: a glTF face says a line, its `MorphWeights` written every frame
//! by kuchipaku-runtime's [`TrackPlayer`](kuchipaku_runtime::TrackPlayer) at the audio clock,
//! the sound played by kuchipaku-audio.
//!
//! | module | holds |
//! |---|---|
//! | [`speaker`] | the kuchipaku part: [`LipsyncPlugin`], a [`Speaker`] per face node, the per-frame system |
//! | [`clock`] | [`AudioClock`]: the sound device's position, or a silent or stepped clock |
//! | [`headless`] | `--frames N`: no window, the weights printed and kept |
//! | [`registry`] | the reflected types of a glTF scene (Bevy's default features are off) |

pub mod clock;
pub mod headless;
pub mod registry;
pub mod speaker;

pub use clock::AudioClock;
pub use headless::{FaceScene, HeadlessPlugin, Recorded};
pub use speaker::{Line, LipsyncPlugin, Speaker};

use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::log::LogPlugin;
use bevy::prelude::*;
use bevy::render::RenderPlugin;
use bevy::render::settings::WgpuSettings;
use bevy::window::ExitCondition;
use bevy::winit::WinitPlugin;
use kuchipaku_runtime::analysis::audio::read_audio;
use kuchipaku_runtime::{Character, Face, load_track};
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub type Error = Box<dyn std::error::Error>;

/// What to load, and how to run.
#[derive(Debug, Clone)]
pub struct Options {
    /// A `.glb`/`.gltf` whose meshes have morph targets.
    pub face: PathBuf,
    /// A mapping file (`assets/face/*.mapping.json`); `None`: the face's VRM expressions if it
    /// has them, else the convention its target names follow (VRM 1, VRM 0, ARKit, ICT).
    pub mapping: Option<PathBuf>,
    /// The line's track, as `kuchipaku analyze` writes it.
    pub track: PathBuf,
    /// The line's sound.
    pub audio: PathBuf,
    /// `Some(n)`: headless, `n` frames of the face speaking on a stepped clock, then exit.
    pub frames: Option<u32>,
}

impl Default for Options {
    /// The bundled face saying the bundled sample line, in a window.
    fn default() -> Self {
        let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
        Self {
            face: assets.join("face/ict_face_arkit.glb"),
            mapping: None,
            track: assets.join("sample/spk1_s01.track.json"),
            audio: assets.join("sample/spk1_s01.wav"),
            frames: None,
        }
    }
}

/// The Bevy app: the face's glTF scene, a camera and lights, [`LipsyncPlugin`], and either a
/// window with sound or, with `frames`, the headless mode.
pub fn app(options: &Options) -> Result<App, Error> {
    let track = load_track(&options.track)?;
    let mapping = match &options.mapping {
        Some(path) => Some(Character::load(path)?),
        // kuchipaku's own glTF reader sees VRM expressions (`VRMC_vrm`), which Bevy ignores.
        None => Face::load(&options.face)
            .ok()
            .and_then(|face| Character::from_vrm(&face)),
    };
    // Bevy loads assets relative to one folder: the face's.
    let face = std::fs::canonicalize(&options.face)
        .map_err(|e| format!("{}: {e}", options.face.display()))?;
    let (Some(folder), Some(file)) = (face.parent(), face.file_name()) else {
        return Err(format!("{}: not a file", face.display()).into());
    };
    let assets = AssetPlugin {
        file_path: folder.to_string_lossy().into_owned(),
        ..default()
    };

    let mut app = App::new();
    match options.frames {
        None => {
            let window = WindowPlugin {
                primary_window: Some(Window {
                    title: "kuchipaku in Bevy".into(),
                    ..default()
                }),
                ..default()
            };
            app.add_plugins(DefaultPlugins.set(assets).set(window));
            let audio = read_audio(&options.audio)?;
            app.insert_resource(AudioClock::open(Arc::new(audio.samples), audio.sample_rate))
                .add_systems(Startup, spawn_camera);
        }
        Some(frames) => {
            // No window, no event loop and no GPU device: the render plugins stay inert (the
            // scene's types are registered by `registry`, so the glTF scene still spawns).
            let window = WindowPlugin {
                primary_window: None,
                exit_condition: ExitCondition::DontExit,
                ..default()
            };
            let render = RenderPlugin {
                render_creation: WgpuSettings {
                    backends: None,
                    ..default()
                }
                .into(),
                ..default()
            };
            app.add_plugins(
                DefaultPlugins
                    .set(assets)
                    .set(window)
                    .set(render)
                    .set(LogPlugin {
                        // Without a renderer Bevy says so at every start; that is the point here.
                        filter: "warn,bevy_render=off,bevy_gltf=error,kuchipaku_example_bevy=info"
                            .into(),
                        ..default()
                    })
                    .disable::<WinitPlugin>(),
            )
            .insert_resource(AudioClock::Stepped(0))
            .add_plugins(HeadlessPlugin { frames });
        }
    }
    let scene = app
        .world()
        .resource::<AssetServer>()
        .load(GltfAssetLabel::Scene(0).from_asset(file.to_string_lossy().into_owned()));
    app.world_mut().spawn(WorldAssetRoot(scene.clone()));
    app.insert_resource(FaceScene(scene))
        .insert_resource(Line { track, mapping })
        .add_plugins((registry::SceneTypesPlugin, LipsyncPlugin));
    Ok(app)
}

/// A camera in front of the bundled face (glTF faces look down +Z), a key light and fill.
fn spawn_camera(mut commands: Commands) {
    let target = Vec3::new(0.0, -0.02, 0.0);
    commands.spawn((
        Camera3d::default(),
        // The filmic default needs the `tonemapping_luts` feature; Reinhard does not.
        Tonemapping::Reinhard,
        Transform::from_xyz(0.0, -0.02, 0.75).looking_at(target, Vec3::Y),
    ));
    commands.spawn((
        DirectionalLight::default(),
        Transform::from_xyz(0.4, 0.6, 1.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    commands.insert_resource(GlobalAmbientLight {
        brightness: 400.0,
        ..default()
    });
}

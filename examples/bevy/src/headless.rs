//! Headless mode (`--frames N`): no window and no GPU, but the same glTF scene, the same
//! plugins and the same morph-weights system; the weights of each frame are printed and kept.

use crate::speaker::Speaker;
use bevy::app::PluginsState;
use bevy::prelude::*;
use std::time::{Duration, Instant};

/// How long the face may take to appear before the run fails.
const LOAD_TIMEOUT: Duration = Duration::from_secs(60);

/// Runs until `frames` frames of the face speaking are recorded, then exits.
pub struct HeadlessPlugin {
    pub frames: u32,
}

/// What the face's weights were, frame by frame, since it started speaking.
#[derive(Resource, Debug, Default)]
pub struct Recorded {
    /// The first speaker's morph-target names.
    pub names: Vec<String>,
    /// `(audio clock, MorphWeights)` per frame.
    pub frames: Vec<(f64, Vec<f32>)>,
}

#[derive(Resource)]
struct Goal {
    frames: u32,
    started: Instant,
}

/// The glTF scene being loaded, so a failed load ends the run at once.
#[derive(Resource)]
pub struct FaceScene(pub Handle<WorldAsset>);

impl Plugin for HeadlessPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Recorded>()
            .insert_resource(Goal {
                frames: self.frames,
                started: Instant::now(),
            })
            .add_systems(Last, record);
    }
}

fn record(
    speakers: Query<(&Speaker, &MorphWeights)>,
    mut recorded: ResMut<Recorded>,
    goal: Res<Goal>,
    scene: Res<FaceScene>,
    assets: Res<AssetServer>,
    mut exit: MessageWriter<AppExit>,
) {
    let Some((speaker, weights)) = speakers.iter().next() else {
        let failed = assets.load_state(&scene.0).is_failed();
        if failed || goal.started.elapsed() > LOAD_TIMEOUT {
            error!(
                "the face never spoke: its glTF failed to load, or no mesh has targets the mapping moves"
            );
            exit.write(AppExit::error());
        }
        return;
    };
    if recorded.names.is_empty() {
        recorded.names.clone_from(&speaker.names);
    }
    let w = weights.weights();
    println!("{:6.3} s  {}", speaker.t, strongest(&speaker.names, w));
    recorded.frames.push((speaker.t, w.to_vec()));
    if recorded.frames.len() >= goal.frames as usize {
        exit.write(AppExit::Success);
    }
}

/// The three strongest targets, `jawOpen 0.42, …`.
fn strongest(names: &[String], weights: &[f32]) -> String {
    let shown: Vec<String> = kuchipaku_runtime::strongest(names, weights, 3)
        .iter()
        .map(|(name, w)| format!("{name} {w:.2}"))
        .collect();
    shown.join(", ")
}

/// Bevy's schedule-runner loop, kept here so a test can look at the world afterwards
/// (`App::run` consumes it).
pub fn run(app: &mut App) -> AppExit {
    while app.plugins_state() == PluginsState::Adding {
        bevy::tasks::tick_global_task_pools_on_main_thread();
    }
    app.finish();
    app.cleanup();
    loop {
        app.update();
        if let Some(exit) = app.should_exit() {
            return exit;
        }
    }
}

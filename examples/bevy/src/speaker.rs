//! The kuchipaku part: a [`Speaker`] on every glTF node whose morph targets the mapping moves,
//! and one system that writes its `MorphWeights` each frame at the audio clock.

use crate::clock::AudioClock;
use bevy::app::AnimationSystems;
use bevy::prelude::*;
use kuchipaku_runtime::{Character, Lipsync, Track, TrackPlayer};

/// Pause between the end of the line and its next playing.
const LOOP_PAUSE_S: f64 = 1.0;

/// The line every face says, and the mapping to use (`None`: the convention the face's target
/// names follow, [`Lipsync::for_targets`]).
#[derive(Resource)]
pub struct Line {
    pub track: Track,
    pub mapping: Option<Character>,
}

/// A node whose `MorphWeights` kuchipaku drives.
#[derive(Component)]
pub struct Speaker {
    pub line: TrackPlayer,
    /// The mesh's morph-target names, in the order of its `MorphWeights`.
    pub names: Vec<String>,
    /// The audio clock at the last write.
    pub t: f64,
}

/// A node with morph targets that the mapping does not move (eyelashes, a body, …).
#[derive(Component)]
struct NotSpeaking;

/// Attaches speakers as glTF scenes spawn, and drives them after Bevy's animation systems.
pub struct LipsyncPlugin;

impl Plugin for LipsyncPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Update, attach_speakers).add_systems(
            PostUpdate,
            // After AnimationSystems (PostUpdate), where `bevy_animation` writes MorphWeights
            // from clips: the voice wins over a clip animating the same targets. Bevy reads
            // the weights when it extracts the frame for rendering, after PostUpdate.
            drive_morph_weights.after(AnimationSystems),
        );
    }
}

/// Nodes [`attach_speakers`] has not decided on yet.
type NotYetSeen = (Without<Speaker>, Without<NotSpeaking>);

/// The glTF loader puts `MorphWeights` on each node whose mesh has morph targets, with a handle
/// to its first primitive; the target names come from that mesh (`mesh.extras.targetNames`).
fn attach_speakers(
    mut commands: Commands,
    nodes: Query<(Entity, &MorphWeights, Option<&Name>), NotYetSeen>,
    meshes: Res<Assets<Mesh>>,
    line: Res<Line>,
    mut clock: ResMut<AudioClock>,
) {
    let mut started = false;
    for (entity, weights, name) in &nodes {
        let Some(mesh) = weights.first_mesh().and_then(|h| meshes.get(h)) else {
            continue; // not loaded yet
        };
        let names = match mesh.try_morph_target_names() {
            Ok(Some(names)) => names.to_vec(),
            _ => {
                commands.entity(entity).insert(NotSpeaking);
                continue;
            }
        };
        let node = name.map_or_else(|| format!("{entity}"), |n| n.to_string());
        // Names are resolved here, once; `write` then only does arithmetic.
        let lipsync = match &line.mapping {
            Some(mapping) => Ok(Lipsync::new(&names, mapping.clone())),
            None => Lipsync::for_targets(&names),
        };
        match lipsync.and_then(|l| l.play(line.track.clone())) {
            Ok(player) => {
                info!("{node}: lip sync on {} morph targets", names.len());
                commands.entity(entity).insert(Speaker {
                    line: player,
                    names,
                    t: 0.0,
                });
                started = true;
            }
            Err(e) => {
                info!("{node}: no lip sync ({e})");
                commands.entity(entity).insert(NotSpeaking);
            }
        }
    }
    if started {
        // The sound starts with the first face, so the two begin together.
        clock.restart();
    }
}

/// Per frame: the audio clock in, the face's weights out, without allocating.
fn drive_morph_weights(
    mut speakers: Query<(&mut Speaker, &mut MorphWeights)>,
    mut clock: ResMut<AudioClock>,
) {
    if speakers.is_empty() {
        return;
    }
    let mut t = clock.now();
    let duration = speakers
        .iter()
        .map(|(s, _)| s.line.duration())
        .fold(0.0, f64::max);
    if t > duration + LOOP_PAUSE_S {
        clock.restart();
        t = clock.now();
    }
    for (mut speaker, mut weights) in &mut speakers {
        // MorphWeights holds one weight per target of the mesh, as many as `write` fills.
        if let Err(e) = speaker.line.write(t, weights.weights_mut()) {
            warn_once!("lip sync: {e}");
        }
        speaker.t = t;
    }
    clock.tick();
}

//! `kuchipaku export`: the face with a glTF `weights` animation of the track.

use super::CliError;
use super::face::FaceArgs;
use kuchipaku::morph::ControlFrames;
use kuchipaku::morph::export::write_animated_gltf_controlled;
use std::path::PathBuf;

/// Write the face with a glTF morph-weights animation (.glb or .gltf).
#[derive(Debug, clap::Args)]
#[command(after_help = "Example:\n  \
kuchipaku export --face assets/face/ict_face_arkit.glb --track line.json -o line.glb\n\n\
Uses the track's reduced keyframes when it has them (`analyze --max-error`), else every frame;\n\
with --project, every frame (the keys follow α, not the artist's curves). Control-point tweaks\n\
of the project become morph targets of their own (kuchipaku_control_<point>_<axis>).")]
pub struct Args {
    #[command(flatten)]
    pub face: FaceArgs,
    /// Output .glb or .gltf.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

pub fn run(args: Args) -> Result<(), CliError> {
    let posed = args.face.load()?;
    let weights: Vec<Vec<f32>> = (0..posed.track.len()).map(|n| posed.weights(n)).collect();
    let keys = match &posed.track.keys {
        Some(k) if args.face.project.is_none() => Some(k.frames.as_slice()),
        Some(_) => {
            log::info!("--project: exporting every frame, not the track's keyframes");
            None
        }
        None => None,
    };
    let offsets: Vec<Vec<[f32; 3]>> = match &posed.rig {
        Some(_) => (0..posed.track.len())
            .map(|n| posed.control_offsets(n))
            .collect(),
        None => Vec::new(),
    };
    let control = posed.rig.as_ref().map(|rig| ControlFrames {
        rig,
        offsets: &offsets,
    });
    write_animated_gltf_controlled(
        &args.face.face,
        &args.output,
        posed.track.fps,
        &weights,
        keys,
        control,
    )?;
    Ok(())
}

//! `kuchipaku export`: the face with a glTF `weights` animation of the track.

use super::CliError;
use super::face::FaceArgs;
use kuchipaku::morph::export::write_animated_gltf;
use std::path::PathBuf;

/// Write the face with a glTF morph-weights animation (.glb or .gltf).
#[derive(Debug, clap::Args)]
#[command(after_help = "Example:\n  \
kuchipaku export --face assets/face/ict_face_arkit.glb --track line.json -o line.glb\n\n\
Uses the track's reduced keyframes when it has them (`analyze --max-error`), else every frame.")]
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
    let keys = posed.track.keys.as_ref().map(|k| k.frames.as_slice());
    write_animated_gltf(
        &args.face.face,
        &args.output,
        posed.track.fps,
        &weights,
        keys,
    )?;
    Ok(())
}

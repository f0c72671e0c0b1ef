//! The runtime API in a game loop, without a GPU: the bundled face says the sample line and the
//! weights the engine would receive are printed for each 60 Hz frame.
//!
//! `cargo run -p kuchipaku-runtime --example play_line [-- face.glb mapping.json track.json [project]]`

use kuchipaku_runtime::{Character, Face, Lipsync, Project, load_track};
use std::path::PathBuf;

fn main() -> kuchipaku_runtime::Result<()> {
    let assets = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    let mut args = std::env::args_os().skip(1).map(PathBuf::from);
    let mut arg = |default: &str| args.next().unwrap_or_else(|| assets.join(default));
    let face = Face::load(&arg("face/ict_face_arkit.glb"))?;
    let mapping = Character::load(&arg("face/ict_face_arkit.mapping.json"))?;
    let track = load_track(&arg("sample/spk1_s01.track.json"))?;
    let scene = match args.next() {
        Some(project) => Project::load(&project)?.scene,
        None => Default::default(),
    };

    // Once per face and line: names resolved to indices here.
    let mut line = Lipsync::new(face.target_names(), mapping)
        .with_scene(scene)
        .play(track)?;
    let mut weights = vec![0.0f32; line.target_count()];

    // Per frame: the audio clock in, the face's weights out, no allocation.
    let names = face.target_names();
    let frames = (line.duration() * 60.0).ceil() as usize;
    for frame in 0..frames {
        let audio_clock = frame as f64 / 60.0;
        line.write(audio_clock, &mut weights)?;
        let shown: Vec<String> = kuchipaku_runtime::strongest(names, &weights, 3)
            .iter()
            .map(|(name, w)| format!("{name} {w:.2}"))
            .collect();
        println!("{audio_clock:6.3} s  {}", shown.join(", "));
    }
    Ok(())
}

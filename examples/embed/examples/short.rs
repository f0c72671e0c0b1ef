//! The whole kuchipaku part of a game, in under 30 lines: the bundled face says the sample line
//! at 60 frames a second, blended and drawn on the GPU (off screen here, into PNGs; a game hands
//! its own device and draws into its frame: `src/main.rs`). The clock is the frame time; a game
//! passes its audio clock. `cargo run -p kuchipaku-example-embed --release --example short -- OUT`
use kuchipaku_morph::{Context, Face, FrameRenderer, RenderOptions};
use kuchipaku_runtime::{Lipsync, load_track};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets");
    let face = Face::load(format!("{assets}/face/ict_face_arkit.glb").as_ref())?;
    let track = load_track(format!("{assets}/sample/spk1_s01.track.json").as_ref())?;
    // Target names resolved once (ARKit names: no mapping file needed).
    let mut line = Lipsync::for_targets(face.target_names())?.play(track)?;
    let gpu = Context::headless()?;
    let opts = RenderOptions::default();
    let mut renderer = FrameRenderer::new(&gpu.device, &gpu.queue, &face, None, &opts)?;
    let out = std::env::args().nth(1).unwrap_or_else(|| "frames".into());
    std::fs::create_dir_all(&out)?;
    let mut weights = vec![0.0; line.target_count()];
    for frame in 0..(line.duration() * 60.0).ceil() as usize {
        line.write(frame as f64 / 60.0, &mut weights)?; // no allocation, no lookups
        let image = renderer.render(&weights, &[])?;
        image.save(format!("{out}/{frame:04}.png"))?;
    }
    println!("{out}/: {} frames", (line.duration() * 60.0).ceil());
    Ok(())
}

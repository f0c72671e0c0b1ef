//! `cargo run --release --manifest-path examples/bevy/Cargo.toml -- [--frames N]
//! [--mapping face.mapping.json] [face.glb [track.json [line.wav]]]`
//!
//! Without arguments the bundled face says the bundled sample line, with sound, in a loop.
//! `--frames N` runs headless (no window, no GPU) and prints N frames of weights.

use kuchipaku_example_bevy::{Options, app, headless};
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    match parse(std::env::args().skip(1)).and_then(|options| {
        let mut app = app(&options)?;
        Ok(match options.frames {
            Some(_) => headless::run(&mut app),
            None => app.run(),
        })
    }) {
        Ok(exit) if exit.is_success() => ExitCode::SUCCESS,
        Ok(_) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("kuchipaku bevy example: {e}");
            ExitCode::FAILURE
        }
    }
}

fn parse(mut args: impl Iterator<Item = String>) -> Result<Options, kuchipaku_example_bevy::Error> {
    let mut options = Options::default();
    let mut files = Vec::new();
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--frames" => {
                let n = args.next().ok_or("--frames needs a number")?;
                options.frames = Some(n.parse().map_err(|e| format!("--frames {n}: {e}"))?);
            }
            "--mapping" => {
                options.mapping = Some(args.next().ok_or("--mapping needs a file")?.into())
            }
            "-h" | "--help" => {
                return Err(
                    "usage: [--frames N] [--mapping face.mapping.json] [face.glb [track.json [line.wav]]]"
                        .into(),
                );
            }
            _ => files.push(PathBuf::from(arg)),
        }
    }
    let mut files = files.into_iter();
    for slot in [&mut options.face, &mut options.track, &mut options.audio] {
        if let Some(path) = files.next() {
            *slot = path;
        }
    }
    Ok(options)
}

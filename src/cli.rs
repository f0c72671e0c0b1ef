//! Command-line definitions: flags here are part of kuchipaku's stable interface (scripts and
//! tests use them), so they only ever gain options.

mod align;
mod analyze;
mod calibrate;
mod error;
mod export;
mod face;
mod formants;
mod julius_prep;
mod phones;
mod render;
mod viewer;

pub use error::CliError;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "kuchipaku",
    version,
    about = "口パク: speech → facial animation for 3D characters",
    long_about = "kuchipaku turns recorded speech into mouth-shape weights per animation frame \
(vowels a i u e o from formants, lip closures from audio or alignment files), composes them with \
the artist's curves on a glTF face, and renders, exports or edits the result.",
    after_help = "Example:\n  kuchipaku analyze assets/sample/spk1_s01.wav --fps 30 -o line.json\n  \
kuchipaku align line.wav line.txt -o line.lab\n  \
kuchipaku render --face assets/face/ict_face_arkit.glb --track line.json --frame 12 -o f.png"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    Analyze(analyze::Args),
    Align(align::Args),
    Calibrate(calibrate::Args),
    Formants(formants::Args),
    Render(render::Args),
    Export(export::Args),
    Phones(phones::Args),
    #[command(name = "julius-prep")]
    JuliusPrep(julius_prep::Args),
    Viewer(viewer::Args),
}

pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Analyze(a) => analyze::run(a),
        Command::Align(a) => align::run(a),
        Command::Calibrate(a) => calibrate::run(a),
        Command::Formants(a) => formants::run(a),
        Command::Render(a) => render::run(a),
        Command::Export(a) => export::run(a),
        Command::Phones(a) => phones::run(a),
        Command::JuliusPrep(a) => julius_prep::run(a),
        Command::Viewer(a) => viewer::run(a),
    }
}

//! `kuchipaku viewer`: the artist's app.

use super::CliError;
use kuchipaku::viewer::ViewerOptions;
use std::path::PathBuf;

/// Open the viewer on a project or an audio file (default: the bundled sample).
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Examples:\n  cargo run --release viewer\n  kuchipaku viewer line.kuchipaku.json\n  \
kuchipaku viewer line.wav"
)]
pub struct Args {
    /// A project (.json) or an audio file.
    pub path: Option<PathBuf>,
    /// Play, quit after this many seconds and print the frames per second achieved.
    #[arg(long)]
    pub exit_after: Option<f64>,
}

pub fn run(args: Args) -> Result<(), CliError> {
    kuchipaku::viewer::run(ViewerOptions {
        path: args.path,
        exit_after: args.exit_after,
    })?;
    Ok(())
}

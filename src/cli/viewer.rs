//! `kuchipaku viewer`: the artist's app.

use super::CliError;
use kuchipaku::viewer::ViewerOptions;
use kuchipaku::viewer::live::LiveInput;
use std::path::PathBuf;

/// Open the viewer on a project or an audio file (default: the bundled sample).
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Examples:\n  cargo run --release viewer\n  kuchipaku viewer line.kuchipaku.json\n  \
kuchipaku viewer line.wav\n  \
kuchipaku viewer --live                      # the default microphone drives the face\n  \
kuchipaku viewer --live-input take.wav       # a file played as if live, at real time"
)]
pub struct Args {
    /// A project (.json) or an audio file.
    pub path: Option<PathBuf>,
    /// Play, quit after this many seconds and print the frames per second achieved (with a
    /// live take: once the take has heard this many seconds).
    #[arg(long)]
    pub exit_after: Option<f64>,
    /// Start a live take from the default input device: the face follows the microphone and
    /// the timeline records the take (the toolbar's Live toggle does the same).
    #[arg(long)]
    pub live: bool,
    /// Start a live take from this audio file, played as if it were captured live (at real
    /// time): reproducible takes.
    #[arg(long, value_name = "FILE", conflicts_with = "live")]
    pub live_input: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<(), CliError> {
    kuchipaku::viewer::run(ViewerOptions {
        path: args.path,
        exit_after: args.exit_after,
        live: match (args.live, args.live_input) {
            (_, Some(file)) => Some(LiveInput::File(file)),
            (true, None) => Some(LiveInput::default()),
            (false, None) => None,
        },
    })?;
    Ok(())
}

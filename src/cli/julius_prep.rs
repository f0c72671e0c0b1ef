//! `kuchipaku julius-prep`: inputs that Julius can neither drift on nor silently cut.

use super::CliError;
use kuchipaku::analysis::julius;
use std::path::PathBuf;

/// Prepare audio and transcript for the Julius segmentation-kit.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Example:\n  kuchipaku julius-prep line.wav line.txt -o julius_in/\n\n\
Writes a WAV whose exact-zero runs are dithered by ±1 LSB (Julius deletes runs of ≥ 16 zero samples\n\
and shifts every later time) and a transcript split into lines of at most 255 phones (Julius silently\n\
cuts longer lines)."
)]
pub struct Args {
    /// The audio file.
    pub audio: PathBuf,
    /// The hiragana transcript (the kit's .txt).
    pub transcript: PathBuf,
    /// Output folder.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

pub fn run(args: Args) -> Result<(), CliError> {
    let report = julius::julius_prep(&args.audio, &args.transcript, &args.output)?;
    for w in &report.warnings {
        eprintln!("kuchipaku: warning: {w}");
    }
    eprintln!(
        "wrote {} ({} zero runs dithered, {} samples changed) and {} ({} lines, at most {} phones a line)",
        report.wav.display(),
        report.runs_dithered,
        report.samples_changed,
        report.transcript.display(),
        report.lines,
        report.max_phones_per_line
    );
    Ok(())
}

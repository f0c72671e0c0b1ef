//! `kuchipaku calibrate`: learn a speaker from the five vowels あいうえお.

use super::CliError;
use kuchipaku::analysis::calibration::Calibration;
use std::path::PathBuf;

/// Calibrate a speaker from one recording of each vowel あ い う え お.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Example:\n  kuchipaku calibrate --a a.wav --i i.wav --u u.wav --e e.wav --o o.wav -o speaker.json\n\n\
The file is readable JSON: keep it with the speaker's lines and pass it to `analyze --calibration`."
)]
pub struct Args {
    /// Recording of あ (a).
    #[arg(long = "a")]
    pub a: PathBuf,
    /// Recording of い (i).
    #[arg(long = "i")]
    pub i: PathBuf,
    /// Recording of う (u).
    #[arg(long = "u")]
    pub u: PathBuf,
    /// Recording of え (e).
    #[arg(long = "e")]
    pub e: PathBuf,
    /// Recording of お (o).
    #[arg(long = "o")]
    pub o: PathBuf,
    /// Where to write the speaker calibration (JSON).
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

pub fn run(args: Args) -> Result<(), CliError> {
    let cal = Calibration::from_recordings([
        args.a.as_path(),
        args.i.as_path(),
        args.u.as_path(),
        args.e.as_path(),
        args.o.as_path(),
    ])?;
    cal.save(&args.output)?;
    Ok(())
}

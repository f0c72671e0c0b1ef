//! `kuchipaku phones`: print or convert the phone segments of an alignment file.

use super::CliError;
use kuchipaku::analysis::align;
use std::path::PathBuf;

/// Print the segments an alignment file holds, or convert it to another format.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Examples:\n  kuchipaku phones assets/sample/spk1_s01.julius.lab\n  \
kuchipaku phones aligned.TextGrid --tier phones -o aligned.lab\n\n\
Reads Julius segmentation-kit .lab and -palign logs, HTK labels and MLF, Praat TextGrid (long, short,\n\
UTF-16) and Rhubarb TSV/JSON, chosen by content. Prints `start end phone` in seconds."
)]
pub struct Args {
    /// The alignment file.
    pub alignment: PathBuf,
    /// TextGrid tier (default: `phones`, else the first interval tier).
    #[arg(long)]
    pub tier: Option<String>,
    /// Convert to this file instead of printing (.lab, .TextGrid or .json).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<(), CliError> {
    let al = align::read_alignment(&args.alignment, args.tier.as_deref())?;
    for w in &al.warnings {
        eprintln!("kuchipaku: warning: {w}");
    }
    match args.output {
        Some(out) => align::write_alignment(&al, &out)?,
        None => print!("{}", align::format_segments(&al)),
    }
    Ok(())
}

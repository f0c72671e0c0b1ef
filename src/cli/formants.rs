//! `kuchipaku formants`: a formant track at a fixed time step, as CSV.

use super::CliError;
use kuchipaku::analysis::formant::{FormantOptions, analyze_formants_file, write_formants_csv};
use kuchipaku::output::write_atomic;
use std::path::PathBuf;

/// Track formants F1–F3 with bandwidths and loudness at a fixed step.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Example:\n  kuchipaku formants assets/sample/spk1_s01.wav --step-ms 10 -o f.csv\n\n\
Columns: time,f1,f2,f3,b1,b2,b3,loudness_db (Hz, dB); a cell is empty where a frame has no estimate."
)]
pub struct Args {
    /// The audio file.
    pub audio: PathBuf,
    /// Time step between frames in milliseconds.
    #[arg(long, default_value_t = 10.0)]
    pub step_ms: f64,
    /// Formant ceiling in Hz (the LPC analysis band); default: 5000, which suits men and women
    /// alike with the closed-phase analysis (Praat uses 5500 for women, 5000 for men).
    #[arg(long)]
    pub max_formant: Option<f64>,
    /// Where to write the CSV.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

pub fn run(args: Args) -> Result<(), CliError> {
    if !(args.step_ms.is_finite() && args.step_ms >= 0.5 && args.step_ms <= 1000.0) {
        return Err(CliError::Usage(format!(
            "--step-ms {} is out of range (0.5 to 1000)",
            args.step_ms
        )));
    }
    let mut opts = FormantOptions {
        step_s: args.step_ms / 1000.0,
        ..FormantOptions::default()
    };
    if let Some(m) = args.max_formant {
        if !(m.is_finite() && (1000.0..=20000.0).contains(&m)) {
            return Err(CliError::Usage(format!(
                "--max-formant {m} is out of range (1000 to 20000 Hz)"
            )));
        }
        opts.max_formant_hz = m;
    }
    let frames = analyze_formants_file(&args.audio, &opts)?;
    write_atomic(&args.output, |w| write_formants_csv(&frames, w))
        .map_err(CliError::io(&args.output))
}

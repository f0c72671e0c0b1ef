//! `kuchipaku analyze`: audio → mouth-shape track (JSON or CSV), one file or thousands.

use super::CliError;
use indicatif::{ProgressBar, ProgressStyle};
use kuchipaku::analysis::Track;
use kuchipaku::analysis::am::{self, kana};
use kuchipaku::analysis::calibration::Calibration;
use kuchipaku::analysis::pipeline::{self, AnalyzeOptions, TranscriptText};
use kuchipaku::output::write_atomic;
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Audio file extensions picked up when a folder is given.
const AUDIO_EXTENSIONS: [&str; 6] = ["wav", "wave", "flac", "mp3", "ogg", "oga"];
/// Alignment file extensions looked up beside each audio file when `--alignment` is a folder.
const ALIGNMENT_EXTENSIONS: [&str; 6] = ["lab", "TextGrid", "textgrid", "log", "tsv", "json"];

/// Analyse speech into mouth-shape weights per animation frame.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
kuchipaku analyze assets/sample/spk1_s01.wav --fps 30 -o line.json\n  \
kuchipaku analyze line.wav --calibration speaker.json --alignment line.lab --fps 100 -o line.csv\n  \
kuchipaku analyze line.wav --text \"こんにちは sp げんきですか\" -o line.json\n  \
kuchipaku analyze voices/ --transcript voices/ -o tracks/\n  \
kuchipaku analyze voices/ --alignment labels/ --calibration speaker.json -o tracks/\n\n\
Phones come from --alignment, else from --text / --transcript aligned with the built-in acoustic\n\
model, else from the model's phone loop on the audio alone (--no-phone-loop: vowels from the\n\
spectrum against --calibration or the built-in voice). A folder's X.txt transcripts are only used\n\
when --transcript names their folder.")]
pub struct Args {
    /// Audio files or folders of audio files.
    #[arg(required = true)]
    pub audio: Vec<PathBuf>,
    /// Animation frames per second (window length and hop follow it).
    #[arg(long, default_value_t = 30.0)]
    pub fps: f64,
    /// Speaker calibration from `kuchipaku calibrate`.
    #[arg(long)]
    pub calibration: Option<PathBuf>,
    /// Forced-alignment file (Julius .lab or -palign log, HTK, TextGrid, Rhubarb); for several
    /// inputs, a folder holding `<audio name>.<ext>` for each.
    #[arg(long)]
    pub alignment: Option<PathBuf>,
    /// What the audio says, in kana or romaji (kanji need a reading), aligned with the built-in
    /// acoustic model instead of an alignment file (one audio file only).
    #[arg(long, conflicts_with_all = ["alignment", "transcript"])]
    pub text: Option<String>,
    /// A transcript file (kana or romaji) aligned with the built-in acoustic model instead of an
    /// alignment file; for several inputs, a folder holding `<audio name>.txt` for each.
    #[arg(long, conflicts_with = "alignment")]
    pub transcript: Option<PathBuf>,
    /// An acoustic model of your own (Julius `.binhmm` or HTK MMF) for --text, --transcript and
    /// the phone loop, instead of the built-in one.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Without an alignment or transcript, do not run the phone loop: vowels from the spectrum
    /// against --calibration (or the built-in voice), closures from the level.
    #[arg(long)]
    pub no_phone_loop: bool,
    /// Analyse the audio at the level it was recorded, without first bringing it to a standard
    /// level: what `kuchipaku live` does, which cannot know a take's level in advance. With
    /// --no-phone-loop --lead-ms 0 the track is then exactly `kuchipaku live --input`'s.
    #[arg(long)]
    pub keep_level: bool,
    /// Take the room's late reverberation out of what the acoustic model hears first: for lines
    /// recorded at a distance or in a live room, which otherwise lose their m/b/p closures.
    #[arg(long)]
    pub dereverb: bool,
    /// TextGrid tier to read phones from (default: `phones`, else the first interval tier).
    #[arg(long)]
    pub tier: Option<String>,
    /// Visual lead in milliseconds: transitions start this much before the sound (bounded so
    /// each phone keeps its centre).
    #[arg(long)]
    pub lead_ms: Option<f64>,
    /// Pure time shift of the whole track in milliseconds (positive = picture earlier).
    #[arg(long)]
    pub shift_ms: Option<f64>,
    /// Also reduce to the fewest keyframes with every frame within this weight error.
    #[arg(long)]
    pub max_error: Option<f32>,
    /// Take Julius timings at face value (no zero-strip repair, no late-bias correction).
    #[arg(long)]
    pub no_julius_fix: bool,
    /// Also subtract Julius's late bias from its times, in ms (the kit runs about 10 ms late).
    #[arg(long)]
    pub julius_bias_ms: Option<f64>,
    /// A per-character phone → mouth-shape map laid over the built-in one
    /// (format: assets/phonemap.json).
    #[arg(long)]
    pub phone_map: Option<PathBuf>,
    /// Output file (`.json` or `.csv`); with several inputs, a folder.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Output format for a folder of results.
    #[arg(long, value_parser = ["json", "csv"], default_value = "json")]
    pub format: String,
}

pub fn run(args: Args) -> Result<(), CliError> {
    if !(args.fps.is_finite() && args.fps > 0.0 && args.fps <= 1000.0) {
        return Err(CliError::Usage(format!(
            "--fps {} is out of range (0 < fps ≤ 1000)",
            args.fps
        )));
    }
    let calibration = args
        .calibration
        .as_deref()
        .map(Calibration::load)
        .transpose()?;
    let model = args
        .model
        .as_deref()
        .map(|p| am::load(p).map(Arc::new))
        .transpose()?;
    let inputs = collect_inputs(&args.audio)?;
    let batch = inputs.len() > 1 || args.audio.iter().any(|p| p.is_dir());
    if batch {
        if args.text.is_some() {
            return Err(CliError::Usage(
                "--text is for one audio file; for several, give --transcript FOLDER holding \
                 <audio name>.txt for each"
                    .into(),
            ));
        }
        if let Some(t) = args.transcript.as_deref().filter(|t| !t.is_dir()) {
            return Err(CliError::Usage(format!(
                "{}: with several audio files, --transcript must be a folder",
                t.display()
            )));
        }
    }
    let options = |audio: &Path| -> Result<AnalyzeOptions, CliError> {
        let mut o = AnalyzeOptions {
            fps: args.fps,
            calibration: calibration.clone(),
            calibration_path: args.calibration.clone(),
            alignment: alignment_for(audio, args.alignment.as_deref(), batch)?,
            tier: args.tier.clone(),
            max_error: args.max_error,
            julius_fix: !args.no_julius_fix,
            julius_bias_ms: args.julius_bias_ms,
            phone_map: args.phone_map.clone(),
            transcript: transcript_for(audio, args.text.as_deref(), args.transcript.as_deref())?,
            phone_loop: !args.no_phone_loop,
            model: model.clone(),
            normalise_level: !args.keep_level,
            dereverb: args.dereverb,
            ..AnalyzeOptions::default()
        };
        if let Some(l) = args.lead_ms {
            o.timing.lead_ms = l;
        }
        if let Some(s) = args.shift_ms {
            o.timing.shift_ms = s;
        }
        Ok(o)
    };

    if !batch {
        let audio = &inputs[0];
        let track = pipeline::analyze(audio, &options(audio)?)?;
        return write_track(&track, &args.output);
    }

    std::fs::create_dir_all(&args.output).map_err(CliError::io(&args.output))?;
    let bar = progress_bar(inputs.len());
    let failed: usize = inputs
        .par_iter()
        .map(|audio| {
            let out = args.output.join(format!(
                "{}.{}",
                audio.file_stem().unwrap_or_default().to_string_lossy(),
                args.format
            ));
            let result = options(audio)
                .and_then(|o| pipeline::analyze(audio, &o).map_err(CliError::from))
                .and_then(|t| write_track(&t, &out));
            bar.inc(1);
            match result {
                Ok(()) => 0,
                Err(e) => {
                    bar.suspend(|| eprintln!("kuchipaku: {e}"));
                    1
                }
            }
        })
        .sum();
    bar.finish_and_clear();
    eprintln!(
        "analysed {} of {} files into {}",
        inputs.len() - failed,
        inputs.len(),
        args.output.display()
    );
    if failed > 0 {
        return Err(CliError::Batch {
            failed,
            total: inputs.len(),
        });
    }
    Ok(())
}

/// Expands folders into their audio files (sorted, not recursive).
/// The batch progress bar: drawn on a terminal, hidden otherwise (logs, CI, pipes).
pub(super) fn progress_bar(len: usize) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(len as u64);
    b.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} {elapsed_precise} eta {eta} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b
}

pub(super) fn collect_inputs(paths: &[PathBuf]) -> Result<Vec<PathBuf>, CliError> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut files: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(CliError::io(p))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| {
                    f.extension().is_some_and(|x| {
                        AUDIO_EXTENSIONS
                            .iter()
                            .any(|a| x.to_string_lossy().eq_ignore_ascii_case(a))
                    })
                })
                .collect();
            files.sort();
            if files.is_empty() {
                return Err(CliError::Usage(format!(
                    "{}: no audio files (.wav, .flac, .mp3, .ogg) in this folder",
                    p.display()
                )));
            }
            out.extend(files);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

/// The alignment file for one audio file: the file given, or `<stem>.<ext>` in a given folder.
fn alignment_for(
    audio: &Path,
    alignment: Option<&Path>,
    batch: bool,
) -> Result<Option<PathBuf>, CliError> {
    let Some(a) = alignment else { return Ok(None) };
    if !a.is_dir() {
        if batch {
            return Err(CliError::Usage(format!(
                "{}: with several audio files, --alignment must be a folder",
                a.display()
            )));
        }
        return Ok(Some(a.to_path_buf()));
    }
    let stem = audio.file_stem().unwrap_or_default().to_string_lossy();
    ALIGNMENT_EXTENSIONS
        .iter()
        .map(|ext| a.join(format!("{stem}.{ext}")))
        .find(|p| p.is_file())
        .map(Some)
        .ok_or_else(|| {
            CliError::Usage(format!(
                "{}: no alignment for {} in this folder (looked for {stem}.lab, .TextGrid, …)",
                a.display(),
                audio.display()
            ))
        })
}

/// The transcript for one audio file: `--text`, the `--transcript` file, or `<stem>.txt` in a
/// `--transcript` folder. Parsed here once so that a kanji or a typo fails before any analysis.
fn transcript_for(
    audio: &Path,
    text: Option<&str>,
    transcript: Option<&Path>,
) -> Result<Option<TranscriptText>, CliError> {
    let t = match (text, transcript) {
        (Some(text), _) => TranscriptText {
            text: text.to_owned(),
            source: "--text".into(),
        },
        (None, Some(t)) => {
            let file = if t.is_dir() {
                let stem = audio.file_stem().unwrap_or_default().to_string_lossy();
                let f = t.join(format!("{stem}.txt"));
                if !f.is_file() {
                    return Err(CliError::Usage(format!(
                        "{}: no transcript for {} in this folder (looked for {stem}.txt)",
                        t.display(),
                        audio.display()
                    )));
                }
                f
            } else {
                t.to_path_buf()
            };
            let text = std::fs::read_to_string(&file).map_err(CliError::io(&file))?;
            TranscriptText {
                text: text.trim_start_matches('\u{feff}').to_owned(),
                source: file.display().to_string(),
            }
        }
        (None, None) => return Ok(None),
    };
    kana::parse(&t.text, &t.source)?;
    Ok(Some(t))
}

/// Writes a track as JSON or CSV by the output's extension.
fn write_track(track: &Track, out: &Path) -> Result<(), CliError> {
    let ext = out
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "csv" => write_atomic(out, |w| track.write_csv(w)),
        "json" => write_atomic(out, |w| w.write_all(track.to_json().as_bytes())),
        _ => {
            return Err(CliError::Usage(format!(
                "{}: the output must end in .json or .csv",
                out.display()
            )));
        }
    }
    .map_err(CliError::io(out))
}

//! `kuchipaku align`: audio + transcript → phone alignment (`.lab`, `.TextGrid`, `.json`) with
//! the built-in Japanese acoustic model, one file or a folder of them.

use super::CliError;
use super::analyze::{collect_inputs, progress_bar};
use kuchipaku::analysis::align::write_alignment;
use kuchipaku::analysis::am::aligner::{AlignOptions, PhoneAlignment};
use kuchipaku::analysis::am::model::AcousticModel;
use kuchipaku::analysis::am::{self, binhmm, kana, recognize};
use kuchipaku::analysis::audio::read_audio;
use kuchipaku::output::write_atomic;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Align a transcript to speech with the built-in Japanese acoustic model.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
kuchipaku align line.wav line.txt -o line.lab\n  \
kuchipaku align line.wav --text \"こんにちは sp げんきですか\" -o line.TextGrid\n  \
kuchipaku align voices/ -o labels/ --format json\n\n\
The transcript is kana or romaji (kanji need a reading); spaces separate words, punctuation or ` sp `\n\
marks a pause. With a folder, every audio file X.wav (.flac, .mp3, .ogg) that has X.txt beside it\n\
(or in the TRANSCRIPT folder) is aligned to OUTPUT/X.<format>; audio without one is reported and\n\
skipped. The .json output is MFA-style (read back by --alignment and `kuchipaku phones`) and also\n\
holds each phone's frames, log-likelihood and misfit per frame (how much worse than free\n\
recognition; phones that do not fit are also printed as warnings).")]
pub struct Args {
    /// The audio file, or a folder of audio files with their `.txt` transcripts.
    pub audio: PathBuf,
    /// The transcript (a text file in kana or romaji); with a folder of audio, an optional folder
    /// holding `<audio name>.txt` for each (default: beside the audio).
    pub transcript: Option<PathBuf>,
    /// The transcript as text, instead of a file (one audio file only).
    #[arg(long, conflicts_with = "transcript")]
    pub text: Option<String>,
    /// Output file (`.lab`, `.TextGrid` or `.json`); with a folder of audio, a folder.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Output format for a folder of results.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(["lab", "TextGrid", "json"]),
          ignore_case = true, default_value = "lab")]
    pub format: String,
    /// An acoustic model of your own (Julius `.binhmm` or HTK MMF) instead of the built-in one.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Take the room's late reverberation out first (for lines recorded at a distance or in a
    /// live room).
    #[arg(long)]
    pub dereverb: bool,
}

/// The output formats, by lower-case extension.
fn format_extension(format: &str) -> Option<&'static str> {
    match format.to_ascii_lowercase().as_str() {
        "lab" => Some("lab"),
        "textgrid" => Some("TextGrid"),
        "json" => Some("json"),
        _ => None,
    }
}

pub fn run(args: Args) -> Result<(), CliError> {
    if args.audio.is_dir() {
        let model = load_model(args.model.as_deref())?;
        return run_batch(&args, model.get());
    }
    if args.output.is_dir() {
        return Err(CliError::Usage(format!(
            "{}: is a folder; for one audio file give the output file (.lab, .TextGrid or .json)",
            args.output.display()
        )));
    }
    check_output_name(&args.output)?;
    let (text, source) = match (&args.text, &args.transcript) {
        (Some(t), _) => (t.clone(), "--text".to_owned()),
        (None, Some(p)) => (read_transcript(p)?, p.display().to_string()),
        (None, None) => {
            return Err(CliError::Usage(format!(
                "{}: give what it says, as a transcript file or --text \"…\"",
                args.audio.display()
            )));
        }
    };
    // The transcript first: a kanji or a typo is reported before any work on the audio.
    let transcript = kana::parse(&text, &source)?;
    let model = load_model(args.model.as_deref())?;
    let aligned = align_one(model.get(), &args.audio, transcript, &options(&args))?;
    for w in &aligned.warnings {
        eprintln!("kuchipaku: warning: {w}");
    }
    write_output(&aligned.phones, &args.output)
}

/// The user's acoustic model, or the bundled one.
enum Model {
    Bundled(&'static AcousticModel),
    Loaded(Box<AcousticModel>),
}

impl Model {
    fn get(&self) -> &AcousticModel {
        match self {
            Self::Bundled(m) => m,
            Self::Loaded(m) => m,
        }
    }
}

fn load_model(path: Option<&Path>) -> Result<Model, CliError> {
    Ok(match path {
        Some(p) => Model::Loaded(Box::new(am::load(p)?)),
        None => Model::Bundled(binhmm::bundled()?),
    })
}

/// Fails early (before any work) on an output name whose format cannot be chosen.
fn check_output_name(out: &Path) -> Result<(), CliError> {
    let ok = out
        .extension()
        .and_then(|e| e.to_str())
        .and_then(format_extension)
        .is_some();
    if ok {
        Ok(())
    } else {
        Err(CliError::Usage(format!(
            "{}: the output must end in .lab, .TextGrid or .json",
            out.display()
        )))
    }
}

/// Reads a transcript file (UTF-8, a byte-order mark allowed).
fn read_transcript(path: &Path) -> Result<String, CliError> {
    let text = std::fs::read_to_string(path).map_err(CliError::io(path))?;
    Ok(text.trim_start_matches('\u{feff}').to_owned())
}

/// An alignment and what to say about it.
struct Aligned {
    phones: PhoneAlignment,
    /// The transcript's and the aligner's warnings, one line each.
    warnings: Vec<String>,
}

/// The aligner's options from the command line.
fn options(args: &Args) -> AlignOptions {
    AlignOptions {
        dereverb: args.dereverb,
        ..AlignOptions::default()
    }
}

/// Aligns a parsed transcript to the audio.
fn align_one(
    model: &AcousticModel,
    audio_path: &Path,
    transcript: kana::Transcript,
    opts: &AlignOptions,
) -> Result<Aligned, CliError> {
    let audio = read_audio(audio_path)?;
    let phones = recognize::align(
        model,
        &audio,
        &transcript,
        opts,
        &audio_path.display().to_string(),
    )?;
    let mut warnings = transcript.warnings;
    warnings.extend(phones.warnings.iter().cloned());
    Ok(Aligned { phones, warnings })
}

/// Rounds a score for the JSON (three decimals are plenty and keep the file readable).
fn score(v: f32) -> f64 {
    (f64::from(v) * 1000.0).round() / 1000.0
}

/// The `.json` form: MFA-style `tiers.phones` (what the alignment readers take) plus, beside it,
/// the aligner's scores per phone.
fn to_json(al: &PhoneAlignment) -> String {
    let entries: Vec<serde_json::Value> = al
        .phones
        .iter()
        .map(|p| serde_json::json!([p.start, p.end, p.phone]))
        .collect();
    let phones: Vec<serde_json::Value> = al
        .phones
        .iter()
        .map(|p| {
            serde_json::json!({
                "phone": p.phone,
                "start": p.start,
                "end": p.end,
                "frames": p.frames,
                "log_likelihood": score(p.log_likelihood),
                "misfit_per_frame": score(p.misfit_per_frame),
            })
        })
        .collect();
    let v = serde_json::json!({
        "start": al.phones.first().map_or(0.0, |p| p.start),
        "end": al.phones.last().map_or(0.0, |p| p.end),
        "tiers": { "phones": { "type": "interval", "entries": entries } },
        "log_likelihood": score(al.log_likelihood),
        "phones": phones,
        "warnings": al.warnings,
    });
    let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
    s.push('\n');
    s
}

/// Writes the alignment in the format the extension names (atomically).
fn write_output(al: &PhoneAlignment, out: &Path) -> Result<(), CliError> {
    let ext = out
        .extension()
        .and_then(|e| e.to_str())
        .and_then(format_extension);
    if ext == Some("json") {
        let text = to_json(al);
        write_atomic(out, |w| w.write_all(text.as_bytes())).map_err(CliError::io(out))
    } else {
        Ok(write_alignment(&al.to_alignment(), out)?)
    }
}

/// One audio file of a folder and its transcript.
struct Job {
    audio: PathBuf,
    transcript: PathBuf,
}

fn run_batch(args: &Args, model: &AcousticModel) -> Result<(), CliError> {
    if args.text.is_some() {
        return Err(CliError::Usage(format!(
            "{}: --text is for one audio file; a folder's transcripts are the .txt files beside \
             the audio",
            args.audio.display()
        )));
    }
    let txt_dir = match &args.transcript {
        Some(t) if !t.is_dir() => {
            return Err(CliError::Usage(format!(
                "{}: with a folder of audio, the transcript must be a folder of .txt files",
                t.display()
            )));
        }
        Some(t) => t.clone(),
        None => args.audio.clone(),
    };
    let ext = format_extension(&args.format).unwrap_or("lab");
    let inputs = collect_inputs(std::slice::from_ref(&args.audio))?;
    let mut jobs = Vec::new();
    let mut skipped = 0usize;
    for audio in inputs {
        let stem = audio.file_stem().unwrap_or_default().to_string_lossy();
        let transcript = txt_dir.join(format!("{stem}.txt"));
        if transcript.is_file() {
            jobs.push(Job { audio, transcript });
        } else {
            skipped += 1;
            eprintln!(
                "kuchipaku: {}: no transcript ({} is missing): skipped",
                audio.display(),
                transcript.display()
            );
        }
    }
    if jobs.is_empty() {
        return Err(CliError::Usage(format!(
            "{}: no audio file here has a transcript <name>.txt",
            txt_dir.display()
        )));
    }
    std::fs::create_dir_all(&args.output).map_err(CliError::io(&args.output))?;
    let bar = progress_bar(jobs.len());
    let opts = options(args);
    let failed: usize = jobs
        .par_iter()
        .map(|job| {
            let stem = job.audio.file_stem().unwrap_or_default().to_string_lossy();
            let out = args.output.join(format!("{stem}.{ext}"));
            let result = read_transcript(&job.transcript)
                .and_then(|text| {
                    let source = job.transcript.display().to_string();
                    let transcript = kana::parse(&text, &source)?;
                    align_one(model, &job.audio, transcript, &opts)
                })
                .and_then(|a| {
                    bar.suspend(|| {
                        for w in &a.warnings {
                            eprintln!("kuchipaku: warning: {w}");
                        }
                    });
                    write_output(&a.phones, &out)
                });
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
    let skipped_note = if skipped > 0 {
        format!(" ({skipped} without a transcript skipped)")
    } else {
        String::new()
    };
    eprintln!(
        "aligned {} of {} files into {}{skipped_note}",
        jobs.len() - failed,
        jobs.len(),
        args.output.display()
    );
    if failed > 0 {
        return Err(CliError::Batch {
            failed,
            total: jobs.len(),
        });
    }
    Ok(())
}

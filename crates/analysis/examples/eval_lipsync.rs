//! Writes one CSV track per audio file of a set, for `shared/tools/score_lipsync.py`.
//!
//! `cargo run --release -p kuchipaku-analysis --example eval_lipsync -- WAV_DIR OUT_DIR MODE [--fps F] [--lead-ms L] [--gain G] [--calib DIR] [--dereverb]`
//!
//! MODE: `loop` (audio only, the phone loop, no calibration), `acoustic` (audio only, the
//! spectral path; with `--calib DIR` each speaker `spkN` calibrated from `DIR/spkN_vowel_V.wav`),
//! `text` (the `.txt` beside each wav, aligned by the built-in model). Beside each `X.csv`, the
//! phones the track was timed from go to `X.phones.lab` (`start end phone`, seconds).

use kuchipaku_analysis::calibration::Calibration;
use kuchipaku_analysis::pipeline::{AnalyzeOptions, TranscriptText, analyze_detailed};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let wav_dir = PathBuf::from(&args[0]);
    let out = PathBuf::from(&args[1]);
    let mode = args[2].clone();
    let mut fps = 100.0;
    let mut lead = 0.0;
    let mut gain = 1.0f32;
    let mut calib: Option<PathBuf> = None;
    let mut dereverb = AnalyzeOptions::default().dereverb;
    let mut i = 3;
    while i < args.len() {
        match args[i].as_str() {
            "--dereverb" => {
                dereverb = true;
                i += 1;
                continue;
            }
            "--fps" => fps = args[i + 1].parse()?,
            "--lead-ms" => lead = args[i + 1].parse()?,
            "--gain" => gain = args[i + 1].parse()?,
            "--calib" => calib = Some(PathBuf::from(&args[i + 1])),
            a => return Err(format!("unknown argument {a}").into()),
        }
        i += 2;
    }
    std::fs::create_dir_all(&out)?;
    let mut files: Vec<PathBuf> = std::fs::read_dir(&wav_dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "wav"))
        .collect();
    files.sort();
    let mut calibrations: HashMap<String, Calibration> = HashMap::new();
    let tmp = tempdir(&out);
    for wav in &files {
        let stem = wav
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .to_string();
        let spk = stem.split('_').next().unwrap_or("").to_string();
        let src = if gain != 1.0 {
            scaled(wav, gain, &tmp)?
        } else {
            wav.clone()
        };
        let mut o = AnalyzeOptions {
            fps,
            dereverb,
            ..AnalyzeOptions::default()
        };
        o.timing.lead_ms = lead;
        match mode.as_str() {
            "loop" | "acoustic" => {
                o.phone_loop = mode == "loop";
                if let Some(dir) = &calib {
                    if !calibrations.contains_key(&spk) {
                        let v = |x: &str| dir.join(format!("{spk}_vowel_{x}.wav"));
                        let c = Calibration::from_recordings([
                            &v("a"),
                            &v("i"),
                            &v("u"),
                            &v("e"),
                            &v("o"),
                        ])?;
                        calibrations.insert(spk.clone(), c);
                    }
                    o.calibration = calibrations.get(&spk).cloned();
                }
            }
            "text" => {
                let t = std::fs::read_to_string(wav.with_extension("txt"))?;
                o.transcript = Some(TranscriptText {
                    text: t,
                    source: wav.with_extension("txt").display().to_string(),
                });
            }
            m => return Err(format!("unknown mode {m}").into()),
        }
        match analyze_detailed(&src, &o) {
            Ok(an) => {
                let mut f = std::fs::File::create(out.join(format!("{stem}.csv")))?;
                an.track.write_csv(&mut f)?;
                if let Some(al) = &an.phones {
                    let lab: String = al
                        .segments
                        .iter()
                        .map(|s| format!("{:.4} {:.4} {}\n", s.start, s.end, s.phone))
                        .collect();
                    std::fs::write(out.join(format!("{stem}.phones.lab")), lab)?;
                }
            }
            Err(e) => eprintln!("{stem}: {e}"),
        }
    }
    Ok(())
}

fn tempdir(out: &Path) -> PathBuf {
    let d = out.join(".scaled");
    let _ = std::fs::create_dir_all(&d);
    d
}

/// A copy of `wav` with its samples multiplied by `gain` (16-bit).
fn scaled(wav: &Path, gain: f32, dir: &Path) -> Result<PathBuf, Box<dyn std::error::Error>> {
    let a = kuchipaku_analysis::audio::read_audio(wav)?;
    let p = dir.join(wav.file_name().unwrap_or_default());
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: a.sample_rate,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(&p, spec)?;
    for s in &a.samples {
        w.write_sample((s * gain * 32767.0).round().clamp(-32768.0, 32767.0) as i16)?;
    }
    w.finalize()?;
    Ok(p)
}

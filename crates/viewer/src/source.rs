//! The one place where the viewer calls the analysis and morph crates for its inputs: audio,
//! alignment, track, mapping and the composition of target weights. Each function here is a
//! thin adapter, so following those crates' APIs is a one-file change.

use crate::error::{Result, ViewerError};
use kuchipaku_analysis::Track;
use kuchipaku_analysis::align::{Alignment, Format, Segment};
use kuchipaku_analysis::timing::TimingOptions;
use kuchipaku_morph::Scene;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Mono audio for playback and the waveform.
#[derive(Debug, Clone)]
pub struct AudioData {
    pub samples: Arc<Vec<f32>>,
    pub rate: u32,
}

impl AudioData {
    pub fn duration(&self) -> f64 {
        self.samples.len() as f64 / f64::from(self.rate.max(1))
    }
}

/// Reads audio through the analysis crate's decoder (WAV, FLAC, MP3, Ogg…).
pub fn load_audio(path: &Path) -> Result<AudioData> {
    let a = kuchipaku_analysis::audio::read_audio(path).map_err(ViewerError::Audio)?;
    Ok(AudioData {
        samples: Arc::new(a.samples),
        rate: a.sample_rate,
    })
}

/// One labelled interval of the phone lane.
#[derive(Debug, Clone, PartialEq)]
pub struct Phone {
    pub start: f64,
    pub end: f64,
    pub label: String,
}

/// Reads a phone alignment with the analysis crate's readers (Julius `.lab`, HTK, TextGrid, MFA,
/// Rhubarb…, chosen by content).
pub fn load_alignment(path: &Path) -> Result<Vec<Phone>> {
    let al =
        kuchipaku_analysis::align::read_alignment(path, None).map_err(ViewerError::Analysis)?;
    Ok(al
        .segments
        .into_iter()
        .map(|s| Phone {
            start: s.start,
            end: s.end,
            label: s.phone,
        })
        .collect())
}

/// How the track was made, for the status bar.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackOrigin {
    /// The analysis crate's pipeline (acoustic analysis, plus the timing model when there is an
    /// alignment): what `kuchipaku analyze` writes.
    Pipeline,
    /// From the phone alignment (vowels and m/b/p closures at their labelled times).
    Alignment,
    /// Loudness only (no alignment): the mouth follows the envelope.
    Loudness,
    /// A live take's frames, as the streaming analyser gave them while it was heard.
    Live,
}

/// The speaker calibration the analysis uses, and where it came from (the inspector says).
#[derive(Debug, Clone)]
pub struct CalibrationInUse {
    /// `None`: the analysis crate's built-in default voice.
    pub calibration: Option<kuchipaku_analysis::calibration::Calibration>,
    pub origin: CalibrationOrigin,
}

#[derive(Debug, Clone, PartialEq)]
pub enum CalibrationOrigin {
    /// No calibration set, or it could not be loaded (then the inputs list the problem).
    Default,
    /// A calibration file (`kuchipaku calibrate`).
    File(std::path::PathBuf),
    /// Built when the project opened from the five vowel recordings in a folder (a i u e o).
    Vowels(std::path::PathBuf, Vec<std::path::PathBuf>),
}

impl CalibrationOrigin {
    /// One line for the inspector.
    pub fn describe(&self) -> String {
        let name = |p: &Path| {
            p.file_name().map_or_else(
                || p.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            )
        };
        match self {
            CalibrationOrigin::Default => "the built-in default voice (no calibration)".into(),
            CalibrationOrigin::File(p) => format!("the file {}", name(p)),
            CalibrationOrigin::Vowels(dir, _) => {
                format!("built from the five vowels in {}/", name(dir))
            }
        }
    }
}

/// The vowels of a calibration folder, in the order a i u e o: for each vowel, the one audio
/// file whose name (without extension) is the vowel or ends in `_<vowel>` or `-<vowel>`
/// (`spk1_vowel_a.wav`, `a.flac`). Errors name the vowels missing or found twice.
pub fn vowel_files(dir: &Path) -> Result<Vec<std::path::PathBuf>> {
    let bad = |problem: String| ViewerError::Vowels {
        dir: dir.to_path_buf(),
        problem,
    };
    let entries = std::fs::read_dir(dir).map_err(|e| ViewerError::io(dir, e))?;
    let mut files: Vec<std::path::PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_file()
                && p.extension().and_then(|e| e.to_str()).is_some_and(|e| {
                    matches!(
                        e.to_ascii_lowercase().as_str(),
                        "wav" | "flac" | "mp3" | "ogg" | "oga"
                    )
                })
        })
        .collect();
    files.sort();
    let mut found = Vec::new();
    let mut missing = Vec::new();
    for v in ["a", "i", "u", "e", "o"] {
        let hits: Vec<&std::path::PathBuf> = files
            .iter()
            .filter(|p| {
                let stem = p
                    .file_stem()
                    .and_then(|s| s.to_str())
                    .unwrap_or("")
                    .to_ascii_lowercase();
                stem == v || stem.ends_with(&format!("_{v}")) || stem.ends_with(&format!("-{v}"))
            })
            .collect();
        match hits.as_slice() {
            [one] => found.push((*one).clone()),
            [] => missing.push(v),
            many => {
                return Err(bad(format!(
                    "{} recordings of the vowel {v} ({}): keep one",
                    many.len(),
                    many.iter()
                        .filter_map(|p| p.file_name())
                        .map(|n| n.to_string_lossy())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
        }
    }
    if !missing.is_empty() {
        return Err(bad(format!(
            "no recording of the vowel(s) {} (name them like vowel_a.wav … vowel_o.wav)",
            missing.join(" ")
        )));
    }
    Ok(found)
}

/// Loads the calibration at `path`: a calibration file, or a folder of the five vowels (see
/// [`vowel_files`]), from which a calibration is built as `kuchipaku calibrate` builds one.
pub fn load_calibration(path: &Path) -> Result<CalibrationInUse> {
    use kuchipaku_analysis::calibration::Calibration;
    if path.is_dir() {
        let files = vowel_files(path)?;
        let paths: [&Path; 5] = std::array::from_fn(|i| files[i].as_path());
        let cal =
            Calibration::from_recordings(paths).map_err(|source| ViewerError::Calibration {
                dir: path.to_path_buf(),
                source,
            })?;
        return Ok(CalibrationInUse {
            calibration: Some(cal),
            origin: CalibrationOrigin::Vowels(path.to_path_buf(), files),
        });
    }
    let cal = Calibration::load(path).map_err(ViewerError::Analysis)?;
    Ok(CalibrationInUse {
        calibration: Some(cal),
        origin: CalibrationOrigin::File(path.to_path_buf()),
    })
}

/// Where a track's phones came from (the line the inspector shows names it).
#[derive(Debug, Clone, PartialEq)]
pub enum PhoneSource {
    /// An alignment file.
    Alignment(PathBuf),
    /// This transcript, aligned with the bundled acoustic model.
    Transcript(String),
    /// The audio alone: the bundled acoustic model's phone loop.
    PhoneLoop,
}

/// One run of the analysis pipeline, with everything it reads copied out of the document so
/// that it can run on another thread.
#[derive(Debug, Clone)]
pub struct AnalysisRequest {
    pub audio: PathBuf,
    pub phones: PhoneSource,
    pub calibration: CalibrationInUse,
    pub fps: f64,
}

/// What the pipeline made: the track, the phones it was timed from, and its warnings.
#[derive(Debug, Clone)]
pub struct Analysis {
    pub track: Track,
    pub phones: Vec<Phone>,
    pub source: PhoneSource,
    /// One line each, without the audio's path (the aligner's phones that do not fit, with
    /// their times; tolerated alignment problems).
    pub warnings: Vec<String>,
}

/// The name transcript errors give their source (`transcript: character 3 …`).
pub const TRANSCRIPT_SOURCE: &str = "transcript";

/// The track `kuchipaku analyze` makes for these inputs (same pipeline and options;
/// `--alignment`, `--text` or neither), with its phones and warnings.
pub fn analyze_pipeline(req: &AnalysisRequest) -> Result<Analysis> {
    let calibration = &req.calibration;
    let calibration_path = match &calibration.origin {
        CalibrationOrigin::Default => None,
        CalibrationOrigin::File(p) | CalibrationOrigin::Vowels(p, _) => Some(p.clone()),
    };
    let (alignment, transcript) = match &req.phones {
        PhoneSource::Alignment(p) => (Some(p.clone()), None),
        PhoneSource::Transcript(text) => (
            None,
            Some(kuchipaku_analysis::pipeline::TranscriptText {
                text: text.clone(),
                source: TRANSCRIPT_SOURCE.into(),
            }),
        ),
        PhoneSource::PhoneLoop => (None, None),
    };
    let opts = kuchipaku_analysis::pipeline::AnalyzeOptions {
        fps: req.fps,
        calibration: calibration.calibration.clone(),
        calibration_path,
        alignment,
        transcript,
        ..Default::default()
    };
    let audio = req.audio.as_path();
    let a = kuchipaku_analysis::pipeline::analyze_detailed(audio, &opts).map_err(|e| match e {
        kuchipaku_analysis::Error::Transcript { .. } => ViewerError::Transcript(e),
        kuchipaku_analysis::Error::Mismatch { .. } if transcript_given(&req.phones) => {
            ViewerError::Transcript(e)
        }
        e => ViewerError::Audio(e),
    })?;
    let phones = a
        .phones
        .map(|al| {
            al.segments
                .into_iter()
                .map(|s| Phone {
                    start: s.start,
                    end: s.end,
                    label: s.phone,
                })
                .collect()
        })
        .unwrap_or_default();
    Ok(Analysis {
        track: a.track,
        phones,
        source: req.phones.clone(),
        warnings: a.warnings.iter().map(|w| without_path(w, audio)).collect(),
    })
}

fn transcript_given(p: &PhoneSource) -> bool {
    matches!(p, PhoneSource::Transcript(_))
}

/// Reads a transcript as the aligner will (kana or romaji → the model's phones), so a kanji or
/// an empty text is reported at once, before any work on the audio.
pub fn check_transcript(text: &str) -> Result<Vec<String>> {
    let t = kuchipaku_analysis::am::kana::parse(text, TRANSCRIPT_SOURCE)
        .map_err(ViewerError::Transcript)?;
    Ok(t.phones().into_iter().map(str::to_string).collect())
}

/// A simpler track when the pipeline fails on these inputs: with phones, the analysis crate's
/// timing model on the phones alone (the same phone map and coarticulation `kuchipaku analyze`
/// uses, without the acoustic track); without them (or if that fails too) the loudness envelope
/// opens an "a".
pub fn analyze(audio: &AudioData, phones: Option<&[Phone]>, fps: f64) -> (Track, TrackOrigin) {
    let duration = audio.duration();
    let frames = (duration * fps).ceil().max(1.0) as usize;
    let loudness = loudness_db(audio, fps, frames);
    if let Some(phones) = phones.filter(|p| !p.is_empty()) {
        let al = alignment_of(phones);
        let opts = TimingOptions {
            fps,
            ..TimingOptions::default()
        };
        match kuchipaku_analysis::timing::track_from_alignment(&al, None, duration, &opts) {
            Ok(mut track) => {
                if track.loudness_db.len() == loudness.len() {
                    track.loudness_db = loudness;
                }
                return (track, TrackOrigin::Alignment);
            }
            Err(e) => log::warn!("the timing model failed on these phones ({e}); using loudness"),
        }
    }
    let mut track = Track::zeros(fps, frames, duration);
    track.loudness_db = loudness;
    let a = track.shape_index("a").unwrap_or(0);
    for (row, db) in track.weights.iter_mut().zip(&track.loudness_db) {
        row[a] = ((db + 45.0) / 30.0).clamp(0.0, 1.0);
    }
    (track, TrackOrigin::Loudness)
}

/// The phone lane as the analysis crate's alignment (no file, so no line numbers).
fn alignment_of(phones: &[Phone]) -> Alignment {
    Alignment {
        segments: phones
            .iter()
            .map(|p| Segment {
                start: p.start,
                end: p.end,
                phone: p.label.clone(),
                line: 0,
            })
            .collect(),
        format: Format::Lab,
        warnings: Vec::new(),
    }
}

fn loudness_db(audio: &AudioData, fps: f64, frames: usize) -> Vec<f32> {
    let hop = f64::from(audio.rate) / fps;
    (0..frames)
        .map(|n| {
            let a = (n as f64 * hop) as usize;
            let b = (((n + 1) as f64 * hop) as usize).min(audio.samples.len());
            let s = audio.samples.get(a..b).unwrap_or(&[]);
            if s.is_empty() {
                return -120.0;
            }
            let ms = s.iter().map(|v| v * v).sum::<f32>() / s.len() as f32;
            (10.0 * ms.max(1e-12).log10()).max(-120.0)
        })
        .collect()
}

/// Mouth shapes and emotions as weighted sets of the model's morph targets (the morph crate's
/// character mapping).
pub type Mapping = kuchipaku_morph::Character;

/// Reads a character mapping (`assets/face/*.mapping.json`).
pub fn load_mapping(path: &Path) -> Result<Mapping> {
    kuchipaku_morph::Character::load(path).map_err(ViewerError::Mapping)
}

/// Target weights at picture time `t`, by the morph crate's composition (the same as `export`):
/// `w_k = γ(t)·Σ_i α_i·m_ik + Σ_j β_j(t)·e_jk + Δm_k(t)` with its documented conflict rules,
/// clamped to [0, 1]. `targets` are the face's target names; without a face, every target the
/// mapping names.
pub fn compose(
    track: Option<&Track>,
    mapping: &Mapping,
    targets: Option<&[String]>,
    scene: &Scene,
    t: f64,
) -> BTreeMap<String, f32> {
    let all: Vec<String>;
    let names: &[String] = match targets {
        Some(n) => n,
        None => {
            let set: std::collections::BTreeSet<&String> = mapping
                .mouth_shapes
                .values()
                .chain(mapping.emotions.values())
                .flat_map(|s| s.keys())
                .chain(scene.target_tweaks.keys())
                .collect();
            all = set.into_iter().cloned().collect();
            &all
        }
    };
    let (shapes, alpha): (&[String], &[f32]) = match track {
        Some(tr) if !tr.is_empty() => (&tr.shapes, &tr.weights[tr.frame_at(t)]),
        _ => (&[], &[]),
    };
    let emotions = scene.emotions_at(t);
    let tweaks: BTreeMap<String, f32> = scene
        .target_tweaks
        .iter()
        .map(|(k, c)| (k.clone(), c.eval(t)))
        .collect();
    let w = kuchipaku_morph::compose::target_weights(
        mapping,
        names,
        shapes,
        alpha,
        scene.gamma.eval(t),
        &emotions,
        &tweaks,
    );
    names.iter().cloned().zip(w).collect()
}

/// The analysis's warnings start with the audio's path; the inspector lists them under the
/// line they belong to, so the path is left off there.
fn without_path(message: &str, path: &Path) -> String {
    let p = path.display().to_string();
    message
        .strip_prefix(&p)
        .map(|m| m.trim_start_matches(':').trim().to_string())
        .unwrap_or_else(|| message.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use kuchipaku_morph::{Curve, Interp, Key};

    fn sample_calib() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/sample/calib")
    }

    #[test]
    fn a_calib_folder_of_five_vowels_builds_the_calibration_calibrate_builds() {
        let dir = sample_calib();
        let files = vowel_files(&dir).expect("the sample's five vowels");
        let names: Vec<String> = files
            .iter()
            .map(|f| f.file_name().expect("name").to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            [
                "spk1_vowel_a.wav",
                "spk1_vowel_i.wav",
                "spk1_vowel_u.wav",
                "spk1_vowel_e.wav",
                "spk1_vowel_o.wav"
            ]
        );
        let used = load_calibration(&dir).expect("calibrates");
        assert_eq!(
            used.origin,
            CalibrationOrigin::Vowels(dir.clone(), files.clone())
        );
        assert_eq!(
            used.origin.describe(),
            "built from the five vowels in calib/"
        );
        let paths: [&Path; 5] = std::array::from_fn(|i| files[i].as_path());
        let direct = kuchipaku_analysis::calibration::Calibration::from_recordings(paths)
            .expect("calibrate");
        assert_eq!(used.calibration, Some(direct));
    }

    #[test]
    fn an_incomplete_calib_folder_names_the_missing_vowels_and_is_not_proposed() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let calib = tmp.path().join("calib");
        std::fs::create_dir(&calib).expect("mkdir");
        for v in ["a", "i", "o"] {
            std::fs::copy(
                sample_calib().join(format!("spk1_vowel_{v}.wav")),
                calib.join(format!("vowel_{v}.wav")),
            )
            .expect("copy");
        }
        let e = vowel_files(&calib).expect_err("two missing").to_string();
        assert!(e.contains("calib") && e.contains("vowel(s) u e"), "{e}");
        let audio = tmp.path().join("line.wav");
        std::fs::copy(sample_calib().join("spk1_vowel_a.wav"), &audio).expect("copy");
        let p = crate::document::project_for_audio(&audio, None);
        assert_eq!(p.calibration, None, "an incomplete calib/ is not proposed");
        for v in ["u", "e"] {
            std::fs::copy(
                sample_calib().join(format!("spk1_vowel_{v}.wav")),
                calib.join(format!("{v}.wav")),
            )
            .expect("copy");
        }
        let p = crate::document::project_for_audio(&audio, None);
        assert_eq!(p.calibration, Some(calib));
    }

    fn mapping() -> Mapping {
        let mut m = Mapping::default();
        m.mouth_shapes.insert(
            "a".into(),
            [("jawOpen".to_string(), 0.5), ("lipsUp".to_string(), 0.2)]
                .into_iter()
                .collect(),
        );
        m.emotions.insert(
            "joy".into(),
            [("smile".to_string(), 0.8)].into_iter().collect(),
        );
        m
    }

    #[test]
    fn composition_follows_the_formula() {
        let mut track = Track::zeros(10.0, 10, 1.0);
        track.weights[3][0] = 0.8; // "a" in frame 3
        let mut scene = Scene {
            gamma: Curve::constant(1.5),
            ..Scene::default()
        };
        let mut joy = Curve::default();
        joy.insert(Key {
            t: 0.0,
            value: 0.5,
            interp: Interp::Linear,
        });
        scene.emotions.insert("joy".into(), joy);
        scene
            .target_tweaks
            .insert("jawOpen".into(), Curve::constant(0.1));
        let w = compose(Some(&track), &mapping(), None, &scene, 0.35);
        assert!((w["jawOpen"] - (1.5 * 0.8 * 0.5 + 0.1)).abs() < 1e-6);
        assert!((w["lipsUp"] - 1.5 * 0.8 * 0.2).abs() < 1e-6);
        assert!((w["smile"] - 0.4).abs() < 1e-6);
        scene.gamma = Curve::constant(10.0);
        assert_eq!(
            compose(Some(&track), &mapping(), None, &scene, 0.35)["jawOpen"],
            1.0
        );
        let w = compose(Some(&track), &mapping(), None, &scene, 0.05);
        assert!((w["jawOpen"] - 0.1).abs() < 1e-6, "no α outside frame 3");
    }

    #[test]
    fn alignment_drives_vowels_and_closures() {
        let audio = AudioData {
            samples: Arc::new(vec![0.1; 16_000]),
            rate: 16_000,
        };
        let phones: Vec<Phone> = [
            (0.0, 0.2, "silB"),
            (0.2, 0.3, "m"),
            (0.3, 0.6, "a"),
            (0.6, 0.7, "N"),
            (0.7, 0.8, "b"),
            (0.8, 1.0, "o"),
        ]
        .into_iter()
        .map(|(start, end, label)| Phone {
            start,
            end,
            label: label.into(),
        })
        .collect();
        let (t, origin) = analyze(&audio, Some(&phones), 100.0);
        assert_eq!(origin, TrackOrigin::Alignment);
        assert_eq!(t.len(), 100);
        // The analysis crate's timing model (with its lead): the vowel open mid-phone, the lips
        // shut in m and in b, open in silence.
        let closed = |n: usize| t.weight(n, "m_b_p");
        let open = |n: usize| {
            ["a", "i", "u", "e", "o"]
                .map(|s| t.weight(n, s))
                .into_iter()
                .fold(0.0, f32::max)
        };
        assert!(
            t.weight(45, "a") > 0.5,
            "a at 0.45 s: {}",
            t.weight(45, "a")
        );
        assert!(t.weight(90, "o") > 0.5, "o at 0.9 s: {}", t.weight(90, "o"));
        assert!(closed(24) > 0.5, "m closes: {}", closed(24));
        assert!(closed(74) > 0.5, "b closes: {}", closed(74));
        assert!(open(5) < 0.25 && closed(5) < 0.5, "silence is neither");
        // Same as the pipeline's timing model on the same phones: one model, not two.
        let al = alignment_of(&phones);
        let opts = TimingOptions {
            fps: 100.0,
            ..TimingOptions::default()
        };
        let direct = kuchipaku_analysis::timing::track_from_alignment(&al, None, 1.0, &opts)
            .expect("timing");
        assert_eq!(direct.weights, t.weights);
    }
}

//! An open project with its inputs loaded: audio, phones, track, mapping and face. Inputs that
//! are missing or unreadable are listed in [`Document::problems`]; the project still opens.

use crate::project::{InputKind, Project};
use crate::source::{self, AudioData, Mapping, Phone, TrackOrigin};
use crate::spectrogram::Spectrogram;
use crate::waveform::Waveform;
use kuchipaku_analysis::Track;
use kuchipaku_morph::Face;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The bundled sample line (relative to the assets folder).
pub const SAMPLE_AUDIO: &str = "sample/spk1_s01.wav";
/// The bundled face and its mapping (relative to the assets folder).
pub const SAMPLE_FACE: &str = "face/ict_face_arkit.glb";
pub const SAMPLE_MAPPING: &str = "face/ict_face_arkit.mapping.json";

/// The assets folder: `$KUCHIPAKU_ASSETS`, else `assets/` beside or above the executable
/// (`target/release/kuchipaku` → `assets/`), in the source tree, or in the working directory.
pub fn find_assets() -> Option<PathBuf> {
    let has_sample = |d: &Path| d.join(SAMPLE_AUDIO).is_file();
    if let Some(d) = std::env::var_os("KUCHIPAKU_ASSETS").map(PathBuf::from)
        && has_sample(&d)
    {
        return Some(d);
    }
    let mut candidates = Vec::new();
    if let Ok(exe) = std::env::current_exe() {
        candidates.extend(exe.ancestors().skip(1).map(|a| a.join("assets")));
    }
    candidates.push(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets"));
    if let Ok(cwd) = std::env::current_dir() {
        candidates.push(cwd.join("assets"));
    }
    candidates.into_iter().find(|d| has_sample(d))
}

/// A new project for an audio file: the alignment and calibration found beside it (same stem,
/// `.lab`/`.julius.lab`/`.TextGrid`; a calibration file, or a `calib/` folder holding the five
/// vowels, from which [`source::load_calibration`] builds one), the bundled face and mapping.
/// A `calib/` folder without the five vowels is not proposed.
pub fn project_for_audio(audio: &Path, assets: Option<&Path>) -> Project {
    let dir = audio.parent().unwrap_or(Path::new("."));
    let stem = audio.file_stem().and_then(|s| s.to_str()).unwrap_or("");
    let alignment = [".julius.lab", ".lab", ".truth.lab", ".TextGrid"]
        .iter()
        .map(|ext| dir.join(format!("{stem}{ext}")))
        .find(|p| p.is_file());
    let calibration = [
        dir.join(format!("{stem}.calibration.json")),
        dir.join("calibration.json"),
        dir.join("calib"),
    ]
    .into_iter()
    .find(|p| p.is_file() || (p.is_dir() && source::vowel_files(p).is_ok()));
    Project {
        audio: Some(audio.to_path_buf()),
        alignment,
        calibration,
        face: assets.map(|a| a.join(SAMPLE_FACE)),
        mapping: assets.map(|a| a.join(SAMPLE_MAPPING)),
        ..Project::default()
    }
}

/// An open project.
pub struct Document {
    pub project: Project,
    /// The project file, once saved or opened from one.
    pub path: Option<PathBuf>,
    /// The state last saved (or opened): unsaved edits are the difference.
    pub saved: Project,
    pub audio: Option<AudioData>,
    pub waveform: Option<Waveform>,
    pub spectrogram: Option<Spectrogram>,
    /// Bumped whenever the audio is reloaded (the spectrogram texture follows it).
    pub audio_generation: u64,
    pub phones: Vec<Phone>,
    pub track: Option<Track>,
    pub track_origin: Option<TrackOrigin>,
    pub mapping: Option<Mapping>,
    pub face: Option<Arc<Face>>,
    /// Bumped whenever `face` changes, so the GPU rebuilds its mesh.
    pub face_generation: u64,
    /// The calibration the analysis uses and where it came from.
    pub calibration: source::CalibrationInUse,
    /// What could not be loaded, per input.
    pub problems: Vec<(InputKind, String)>,
    loaded: Vec<Option<PathBuf>>,
}

impl Document {
    /// Opens `project` (saved at `path`, if it has been) and loads its inputs.
    pub fn new(project: Project, path: Option<PathBuf>) -> Self {
        let mut d = Self {
            saved: project.clone(),
            project,
            path,
            audio: None,
            waveform: None,
            spectrogram: None,
            audio_generation: 0,
            phones: Vec::new(),
            track: None,
            track_origin: None,
            mapping: None,
            face: None,
            face_generation: 0,
            calibration: source::CalibrationInUse {
                calibration: None,
                origin: source::CalibrationOrigin::Default,
            },
            problems: Vec::new(),
            loaded: Vec::new(),
        };
        d.reload_inputs();
        d
    }

    /// Reloads inputs if their paths changed (relink, undo of a relink). Returns true if it did.
    pub fn sync_inputs(&mut self) -> bool {
        if self.loaded != self.input_paths() {
            self.reload_inputs();
            return true;
        }
        false
    }

    fn input_paths(&self) -> Vec<Option<PathBuf>> {
        InputKind::ALL
            .iter()
            .map(|k| self.project.input(*k).map(Path::to_path_buf))
            .collect()
    }

    /// Loads every input again, collecting problems instead of failing.
    pub fn reload_inputs(&mut self) {
        self.problems.clear();
        self.loaded = self.input_paths();
        let p = self.project.clone();
        let missing =
            |kind: InputKind, path: &Path| (kind, format!("{}: file not found", path.display()));

        self.audio = None;
        self.waveform = None;
        self.spectrogram = None;
        self.audio_generation += 1;
        match p.audio.as_deref() {
            Some(a) if !a.is_file() => self.problems.push(missing(InputKind::Audio, a)),
            Some(a) => match source::load_audio(a) {
                Ok(audio) => {
                    self.waveform = Some(Waveform::new(&audio.samples, audio.rate));
                    self.spectrogram = Spectrogram::new(&audio.samples, audio.rate);
                    self.audio = Some(audio);
                }
                Err(e) => self.problems.push((InputKind::Audio, e.to_string())),
            },
            None => self
                .problems
                .push((InputKind::Audio, "no audio file set".into())),
        }

        self.phones.clear();
        if let Some(al) = p.alignment.as_deref() {
            if !al.is_file() {
                self.problems.push(missing(InputKind::Alignment, al));
            } else {
                match source::load_alignment(al) {
                    Ok(ph) => self.phones = ph,
                    Err(e) => self.problems.push((InputKind::Alignment, e.to_string())),
                }
            }
        }
        self.calibration = source::CalibrationInUse {
            calibration: None,
            origin: source::CalibrationOrigin::Default,
        };
        if let Some(c) = p.calibration.as_deref() {
            if !c.exists() {
                self.problems.push(missing(InputKind::Calibration, c));
            } else {
                match source::load_calibration(c) {
                    Ok(cal) => self.calibration = cal,
                    Err(e) => self.problems.push((
                        InputKind::Calibration,
                        format!("{e}; using the built-in default voice"),
                    )),
                }
            }
        }

        self.mapping = None;
        if let Some(m) = p.mapping.as_deref() {
            if !m.is_file() {
                self.problems.push(missing(InputKind::Mapping, m));
            } else {
                match source::load_mapping(m) {
                    Ok(map) => self.mapping = Some(map),
                    Err(e) => self.problems.push((InputKind::Mapping, e.to_string())),
                }
            }
        }

        self.face = None;
        self.face_generation += 1;
        if let Some(f) = p.face.as_deref() {
            if !f.is_file() {
                self.problems.push(missing(InputKind::Face, f));
            } else {
                match Face::load(f) {
                    Ok(face) if face.targets.is_empty() => {
                        self.problems.push((
                            InputKind::Face,
                            format!(
                                "{}: the face has no morph targets, so its mouth cannot move",
                                f.display()
                            ),
                        ));
                        self.face = Some(Arc::new(face));
                    }
                    Ok(face) => {
                        if let Some(m) = &self.mapping {
                            let unknown = m.missing_targets(face.target_names());
                            if !unknown.is_empty() {
                                self.problems.push((
                                    InputKind::Mapping,
                                    format!(
                                        "{} mapped target(s) are not in the face, e.g. {}",
                                        unknown.len(),
                                        unknown[0]
                                    ),
                                ));
                            }
                        }
                        self.face = Some(Arc::new(face));
                    }
                    Err(e) => self.problems.push((InputKind::Face, e.to_string())),
                }
            }
        }
        self.reanalyze();
    }

    /// Recomputes the track (after the audio, alignment, calibration or fps changed) with the
    /// analysis pipeline; if that fails on these inputs, a simpler track from the alignment or
    /// loudness, and a problem saying why.
    pub fn reanalyze(&mut self) {
        self.track = None;
        self.track_origin = None;
        let (Some(audio), Some(path)) = (&self.audio, self.project.audio.clone()) else {
            return;
        };
        let alignment = self
            .project
            .alignment
            .as_deref()
            .filter(|a| a.is_file() && !self.phones.is_empty());
        match source::analyze_pipeline(
            &path,
            alignment,
            &self.calibration,
            self.project.settings.fps,
        ) {
            Ok(t) => {
                self.track = Some(t);
                self.track_origin = Some(TrackOrigin::Pipeline);
            }
            Err(e) => {
                self.problems.push((
                    InputKind::Audio,
                    format!("analysis: {e}; using a simpler track"),
                ));
                let phones = (!self.phones.is_empty()).then_some(self.phones.as_slice());
                let (t, o) = source::analyze(audio, phones, self.project.settings.fps);
                self.track = Some(t);
                self.track_origin = Some(o);
            }
        }
    }

    pub fn is_dirty(&self) -> bool {
        self.project != self.saved
    }

    /// Length of the line: the audio, else the alignment, else the last key.
    pub fn duration(&self) -> f64 {
        if let Some(a) = &self.audio {
            return a.duration();
        }
        let phones = self.phones.last().map_or(0.0, |p| p.end);
        let keys = self.project.scene.gamma.keys.last().map_or(0.0, |k| k.t);
        phones.max(keys).max(1.0)
    }

    /// Target weights at picture time `t`.
    pub fn weights_at(&self, t: f64) -> BTreeMap<String, f32> {
        let empty = Mapping::default();
        source::compose(
            self.track.as_ref(),
            self.mapping.as_ref().unwrap_or(&empty),
            self.face.as_deref().map(Face::target_names),
            &self.project.scene,
            t,
        )
    }

    /// A short name for the title bar.
    pub fn name(&self) -> String {
        match &self.path {
            Some(p) => p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            None => {
                let audio = self
                    .project
                    .audio
                    .as_deref()
                    .and_then(|a| a.file_name())
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "no audio".into());
                format!("untitled ({audio})")
            }
        }
    }

    /// Where "Save" goes for an untitled project: beside the audio, named after it.
    pub fn suggested_path(&self) -> PathBuf {
        if let Some(p) = &self.path {
            return p.clone();
        }
        let stem = self
            .project
            .audio
            .as_deref()
            .and_then(|a| a.file_stem())
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "untitled".into());
        let dir = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
        dir.join(format!("{stem}{}", crate::project::PROJECT_EXTENSION))
    }
}

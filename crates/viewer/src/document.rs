//! An open project with its inputs loaded: audio, phones, track, mapping and face. Inputs that
//! are missing or unreadable are listed in [`Document::problems`]; the project still opens.

use crate::project::{InputKind, PhonesFrom, Project};
use crate::reanalysis::{self, Job, Outcome};
use crate::source::{self, AnalysisRequest, AudioData, Mapping, Phone, PhoneSource, TrackOrigin};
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
    /// The phones the track was timed from (the phone lane): the alignment file's after its
    /// repairs, the transcript's as aligned, or the phone loop's.
    pub phones: Vec<Phone>,
    /// The alignment file as read.
    pub file_phones: Vec<Phone>,
    pub track: Option<Track>,
    pub track_origin: Option<TrackOrigin>,
    /// Where the track's phones came from (`None`: the pipeline failed, see `track_origin`).
    pub phone_source: Option<PhoneSource>,
    /// The analysis's warnings, one line each (phones of the transcript that do not fit the
    /// audio, with their times).
    pub analysis_warnings: Vec<String>,
    /// Why the transcript could not be aligned, when the project asks for it.
    pub transcript_error: Option<String>,
    /// The analysis running on a worker thread, if any.
    job: Option<Job>,
    /// The phone choice and frame rate of the analysis last started, to see when a change
    /// needs a new one.
    requested: (PhonesFrom, f64),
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
        let mut d = Self::unloaded(project, path);
        d.reload_inputs();
        d
    }

    /// A live take being recorded: `project`'s face, mapping and calibration, no audio file
    /// yet, and an empty track that the take fills ([`crate::live_mode`]).
    pub fn live(project: Project) -> Self {
        let mut d = Self::unloaded(project, None);
        d.load_inputs();
        d.problems.retain(|(k, _)| *k != InputKind::Audio);
        d.requested = (d.project.phones_from, d.project.settings.fps);
        d.track = Some(Track::zeros(d.project.settings.fps, 0, 0.0));
        d.track_origin = Some(TrackOrigin::Live);
        d
    }

    /// A finished take: `project` names its audio file; `track` is what the live analysis
    /// gave, kept instead of analysing the audio again (until a change asks for an analysis).
    pub fn from_take(project: Project, track: Track) -> Self {
        let mut d = Self::unloaded(project, None);
        d.load_inputs();
        d.requested = (d.project.phones_from, d.project.settings.fps);
        d.phones.clear();
        d.track = Some(track);
        d.track_origin = Some(TrackOrigin::Live);
        d
    }

    fn unloaded(project: Project, path: Option<PathBuf>) -> Self {
        Self {
            saved: project.clone(),
            project,
            path,
            audio: None,
            waveform: None,
            spectrogram: None,
            audio_generation: 0,
            phones: Vec::new(),
            file_phones: Vec::new(),
            track: None,
            track_origin: None,
            phone_source: None,
            analysis_warnings: Vec::new(),
            transcript_error: None,
            job: None,
            requested: (PhonesFrom::default(), 0.0),
            mapping: None,
            face: None,
            face_generation: 0,
            calibration: source::CalibrationInUse {
                calibration: None,
                origin: source::CalibrationOrigin::Default,
            },
            problems: Vec::new(),
            loaded: Vec::new(),
        }
    }

    /// Reloads inputs if their paths changed (relink, undo of a relink). Returns true if it did.
    pub fn sync_inputs(&mut self) -> bool {
        if self.loaded != self.input_paths() {
            self.reload_inputs();
            return true;
        }
        false
    }

    /// Points the project at a copy of its audio (a take saved beside its project) without
    /// loading or analysing it again: the samples are the same.
    pub fn move_audio(&mut self, path: PathBuf) {
        self.project.audio = Some(path);
        self.loaded = self.input_paths();
    }

    fn input_paths(&self) -> Vec<Option<PathBuf>> {
        InputKind::ALL
            .iter()
            .map(|k| self.project.input(*k).map(Path::to_path_buf))
            .collect()
    }

    /// Loads every input again, collecting problems instead of failing, and analyses.
    pub fn reload_inputs(&mut self) {
        self.load_inputs();
        self.reanalyze();
    }

    fn load_inputs(&mut self) {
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

        self.file_phones.clear();
        if let Some(al) = p.alignment.as_deref() {
            if !al.is_file() {
                self.problems.push(missing(InputKind::Alignment, al));
            } else {
                match source::load_alignment(al) {
                    Ok(ph) => self.file_phones = ph,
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
    }

    /// The analysis the project asks for, and where its phones come from when its transcript
    /// cannot be aligned. `None` without audio.
    fn analysis_request(&self) -> Option<(AnalysisRequest, PhoneSource)> {
        self.audio.as_ref()?;
        let audio = self.project.audio.clone()?;
        let fallback = match self.project.alignment.as_deref() {
            Some(a) if a.is_file() && !self.file_phones.is_empty() => {
                PhoneSource::Alignment(a.to_path_buf())
            }
            _ => PhoneSource::PhoneLoop,
        };
        let phones = match self.project.phones_from {
            PhonesFrom::Transcript => PhoneSource::Transcript(self.project.transcript.clone()),
            PhonesFrom::Alignment => fallback.clone(),
        };
        let req = AnalysisRequest {
            audio,
            phones,
            calibration: self.calibration.clone(),
            fps: self.project.settings.fps,
        };
        Some((req, fallback))
    }

    /// Recomputes the track (after the audio, alignment, calibration, phone source or fps
    /// changed) with the analysis pipeline, here and now; if that fails on these inputs, a
    /// simpler track from the alignment or loudness, and a problem saying why.
    pub fn reanalyze(&mut self) {
        self.job = None;
        self.requested = (self.project.phones_from, self.project.settings.fps);
        match self.analysis_request() {
            Some((req, fallback)) => {
                let out = reanalysis::run(&req, &fallback);
                self.apply(out);
            }
            None => self.apply(Outcome {
                analysis: Err(String::new()),
                transcript_error: None,
            }),
        }
    }

    /// [`Self::reanalyze`] on a worker thread: the current track stays until the new one is
    /// ready ([`Self::poll_analysis`]). A run already going is abandoned.
    pub fn reanalyze_in_background(&mut self) {
        self.requested = (self.project.phones_from, self.project.settings.fps);
        self.job = self
            .analysis_request()
            .map(|(req, fallback)| Job::spawn(req, fallback));
    }

    /// Whether the phone choice or frame rate changed since the last analysis was started.
    pub fn needs_analysis(&self) -> bool {
        self.requested != (self.project.phones_from, self.project.settings.fps)
    }

    /// The request of the analysis running in the background, if one is.
    pub fn analyzing(&self) -> Option<&AnalysisRequest> {
        self.job.as_ref().map(|j| &j.request)
    }

    /// Takes the background analysis's result when it has finished. Returns true when it did
    /// (the track, phones and warnings are then the new ones).
    pub fn poll_analysis(&mut self) -> bool {
        let Some(out) = self.job.as_ref().and_then(Job::poll) else {
            return false;
        };
        self.job = None;
        self.apply(out);
        true
    }

    /// Waits for the background analysis, if one is running, and takes its result.
    pub fn wait_for_analysis(&mut self) -> bool {
        let Some(job) = self.job.take() else {
            return false;
        };
        self.apply(job.wait());
        true
    }

    fn apply(&mut self, out: Outcome) {
        const PREFIX: &str = "analysis: ";
        self.problems.retain(|(_, m)| !m.starts_with(PREFIX));
        self.transcript_error = out.transcript_error;
        self.analysis_warnings.clear();
        self.track = None;
        self.track_origin = None;
        self.phone_source = None;
        self.phones = self.file_phones.clone();
        let Some(audio) = &self.audio else { return };
        match out.analysis {
            Ok(a) => {
                self.track = Some(a.track);
                self.track_origin = Some(TrackOrigin::Pipeline);
                self.phones = a.phones;
                self.phone_source = Some(a.source);
                self.analysis_warnings = a.warnings;
            }
            Err(e) => {
                self.problems.push((
                    InputKind::Audio,
                    format!("{PREFIX}{e}; using a simpler track"),
                ));
                let phones = (!self.phones.is_empty()).then_some(self.phones.as_slice());
                let (t, o) = source::analyze(audio, phones, self.project.settings.fps);
                self.track = Some(t);
                self.track_origin = Some(o);
            }
        }
    }

    /// One line for the artist: where the phones come from and the calibration in use.
    pub fn source_line(&self) -> String {
        let phones = match (&self.phone_source, self.track_origin) {
            (Some(PhoneSource::Alignment(p)), _) => {
                format!("the alignment file {}", self.display_path(p))
            }
            (Some(PhoneSource::Transcript(_)), _) => {
                "the transcript, aligned with the bundled model".to_string()
            }
            (Some(PhoneSource::PhoneLoop), _) => {
                "the audio alone (the bundled model's phone loop)".to_string()
            }
            (None, Some(TrackOrigin::Live)) => {
                "the live analysis, as the take was heard".to_string()
            }
            (None, Some(TrackOrigin::Alignment)) => {
                "the alignment file as read (the analysis failed)".to_string()
            }
            (None, Some(_)) => "the loudness only (the analysis failed)".to_string(),
            (None, None) => match &self.project.alignment {
                Some(p) if !self.file_phones.is_empty() => format!(
                    "the alignment file {} as read (no audio to analyse)",
                    self.display_path(p)
                ),
                _ => "nowhere yet (no audio to analyse)".to_string(),
            },
        };
        format!(
            "Phones from {phones}; calibration: {}",
            self.calibration.origin.describe()
        )
    }

    /// The full paths behind [`Self::source_line`], for its tooltip.
    pub fn source_details(&self) -> String {
        let mut lines = Vec::new();
        if let Some(PhoneSource::Alignment(p)) = &self.phone_source {
            lines.push(format!("Alignment: {}", p.display()));
        }
        match &self.calibration.origin {
            source::CalibrationOrigin::Vowels(_, files) => {
                lines.extend(files.iter().map(|f| f.display().to_string()));
            }
            source::CalibrationOrigin::File(p) => lines.push(p.display().to_string()),
            source::CalibrationOrigin::Default => lines.push(
                "Set a calibration with Relink… (a kuchipaku calibrate file, or a folder of the \
                 five vowels)"
                    .into(),
            ),
        }
        lines.join("\n")
    }

    /// A path as the project file holds it (relative to its folder) where it can be.
    pub fn display_path(&self, p: &Path) -> String {
        self.path
            .as_deref()
            .and_then(Path::parent)
            .and_then(|dir| p.strip_prefix(dir).ok())
            .unwrap_or(p)
            .display()
            .to_string()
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

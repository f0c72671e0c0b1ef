//! The project file: which audio, calibration, alignment, face and mapping belong together, plus
//! the artist's [`Scene`] (γ, β and ΔM curves) and the viewer's editing settings. The viewer
//! edits it; a game reads the scene from it ([`Project::load`]`(…)?.scene`).
//!
//! # Format (version 1)
//!
//! A UTF-8 JSON object:
//!
//! ```json
//! {
//!   "format": "kuchipaku-project",
//!   "version": 1,
//!   "audio": "spk1_s01.wav",
//!   "calibration": null,
//!   "alignment": "spk1_s01.julius.lab",
//!   "face": "../face/ict_face_arkit.glb",
//!   "mapping": "../face/ict_face_arkit.mapping.json",
//!   "scene": { "gamma": { "keys": [{ "t": 0.5, "value": 1.2, "interp": "smooth" }], "default": 1.0 },
//!              "emotions": { "joy": { "keys": [], "default": 0.0 } },
//!              "target_tweaks": {}, "control_tweaks": {} },
//!   "settings": { "fps": 60.0, "speed": 1.0, "loop_range": null, "snap_to_frames": true,
//!                 "autosave_interval_s": 5.0, "show_spectrogram": false },
//!   "transcript": "ままがぱんおたべるのー sp いもーとわぼんやりみていた",
//!   "phones_from": "transcript"
//! }
//! ```
//!
//! - `transcript` is what the line says, in kana or romaji, as typed in the inspector (absent:
//!   none). `phones_from` is where the analysis takes its phones: `"alignment"` (the default:
//!   the alignment file when one is set, else the audio alone) or `"transcript"` (the
//!   transcript, aligned with the bundled acoustic model when the project opens and on
//!   "Align"). Both are optional and left out when they have their defaults, so files without
//!   them are version 1 as before; an older viewer ignores them and takes the alignment or the
//!   audio.
//! - Paths are relative to the directory holding the project file (absolute paths are kept as
//!   they are); `/` separates components on every platform. Any path may be `null` or absent.
//! - `version` grows when a change would make an older kuchipaku misread the file. A file with a
//!   newer version is refused with a clear message and never overwritten ([`Project::save`]
//!   checks the file it would replace).
//! - Unknown fields are ignored, absent `settings` fields take their defaults.
//!
//! # Saving without losing work
//!
//! [`Project::save`] writes a temporary file beside the target, `fsync`s it, renames it over the
//! target and syncs the directory: a crash at any instant leaves either the old or the new file,
//! never a torn one. The viewer autosaves the same JSON to [`recovery_path`] every few seconds
//! while there are unsaved edits; reopening a project whose recovery file is newer offers it.

use crate::atomic::write_atomic;
use crate::error::{Error, Result};
use kuchipaku_morph::Scene;
use serde::{Deserialize, Serialize};
use std::fs;
use std::path::{Component, Path, PathBuf};

/// The `format` tag of a project file.
pub const PROJECT_FORMAT: &str = "kuchipaku-project";
/// The newest project version this build reads and the one it writes.
pub const PROJECT_VERSION: u32 = 1;
/// Suffix of project files (`line01.kuchipaku.json`).
pub const PROJECT_EXTENSION: &str = ".kuchipaku.json";

/// Editing and playback settings saved with a project.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// Animation frame rate of the analysis and of frame snapping.
    pub fps: f64,
    /// Playback speed (1 = real time).
    pub speed: f64,
    /// Loop playback between these times (seconds), when set.
    pub loop_range: Option<(f64, f64)>,
    /// Snap edited key times to frame centres.
    pub snap_to_frames: bool,
    /// Seconds between autosaves of unsaved edits to the recovery file.
    pub autosave_interval_s: f64,
    /// Show the spectrogram with the formant track under the waveform.
    pub show_spectrogram: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            fps: 60.0,
            speed: 1.0,
            loop_range: None,
            snap_to_frames: true,
            autosave_interval_s: 5.0,
            show_spectrogram: false,
        }
    }
}

/// Where the analysis takes its phones from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PhonesFrom {
    /// The alignment file when one is set, else the audio alone (the acoustic model's phone
    /// loop).
    #[default]
    Alignment,
    /// The project's transcript, aligned with the bundled acoustic model.
    Transcript,
}

impl PhonesFrom {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// A project: input files (absolute or relative to the working directory once loaded) and the
/// artist's scene.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Project {
    pub audio: Option<PathBuf>,
    pub calibration: Option<PathBuf>,
    pub alignment: Option<PathBuf>,
    pub face: Option<PathBuf>,
    pub mapping: Option<PathBuf>,
    pub scene: Scene,
    pub settings: Settings,
    /// What the line says, in kana or romaji (empty: no transcript).
    pub transcript: String,
    pub phones_from: PhonesFrom,
}

/// The on-disk form: paths as strings relative to the project file.
#[derive(Debug, Serialize, Deserialize)]
struct ProjectFile {
    format: String,
    version: u32,
    #[serde(default)]
    audio: Option<String>,
    #[serde(default)]
    calibration: Option<String>,
    #[serde(default)]
    alignment: Option<String>,
    #[serde(default)]
    face: Option<String>,
    #[serde(default)]
    mapping: Option<String>,
    #[serde(default)]
    scene: Scene,
    #[serde(default)]
    settings: Settings,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    transcript: String,
    #[serde(default, skip_serializing_if = "PhonesFrom::is_default")]
    phones_from: PhonesFrom,
}

/// The input files a project names, for listing what is missing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    Audio,
    Calibration,
    Alignment,
    Face,
    Mapping,
}

impl InputKind {
    pub const ALL: [InputKind; 5] = [
        InputKind::Audio,
        InputKind::Calibration,
        InputKind::Alignment,
        InputKind::Face,
        InputKind::Mapping,
    ];

    pub fn label(self) -> &'static str {
        match self {
            InputKind::Audio => "audio",
            InputKind::Calibration => "calibration",
            InputKind::Alignment => "alignment",
            InputKind::Face => "face",
            InputKind::Mapping => "mapping",
        }
    }
}

impl Project {
    /// Reads a project file. Relative paths inside are resolved against the file's directory.
    ///
    /// Corrupt JSON, a file that is not a kuchipaku project, and a version newer than
    /// [`PROJECT_VERSION`] are errors naming the file; nothing is written.
    pub fn load(path: &Path) -> Result<Project> {
        let text = fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_json(&text, path)
    }

    /// Parses project JSON as if read from `path` (which only anchors relative paths and names
    /// the file in errors).
    pub fn from_json(text: &str, path: &Path) -> Result<Project> {
        let format_err = |message: String| Error::ProjectFormat {
            path: path.to_path_buf(),
            message,
        };
        // Look at the version before the rest, so a future file with a changed layout gets the
        // version message rather than a confusing field error.
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| format_err(e.to_string()))?;
        let obj = value
            .as_object()
            .ok_or_else(|| format_err("the top level is not a JSON object".into()))?;
        match obj.get("format").and_then(|f| f.as_str()) {
            Some(PROJECT_FORMAT) => {}
            Some(other) => return Err(format_err(format!("format is {other:?}"))),
            None => {
                return Err(format_err(
                    "no \"format\": \"kuchipaku-project\" field".into(),
                ));
            }
        }
        let version = obj
            .get("version")
            .and_then(serde_json::Value::as_u64)
            .ok_or_else(|| format_err("no numeric \"version\" field".into()))?;
        if version > u64::from(PROJECT_VERSION) {
            return Err(Error::FutureVersion {
                path: path.to_path_buf(),
                found: u32::try_from(version).unwrap_or(u32::MAX),
                supported: PROJECT_VERSION,
            });
        }
        let file: ProjectFile =
            serde_json::from_value(value).map_err(|e| format_err(e.to_string()))?;
        let mut scene = file.scene;
        sanitize_scene(&mut scene);
        let base = base_dir(path);
        let resolve = |p: Option<String>| p.map(|p| base.join(PathBuf::from(p)));
        Ok(Project {
            audio: resolve(file.audio),
            calibration: resolve(file.calibration),
            alignment: resolve(file.alignment),
            face: resolve(file.face),
            mapping: resolve(file.mapping),
            scene,
            settings: sanitize_settings(file.settings),
            transcript: file.transcript,
            phones_from: file.phones_from,
        })
    }

    /// The JSON this project would be saved as at `path` (paths made relative to its directory).
    pub fn to_json(&self, path: &Path) -> String {
        let base = base_dir(path);
        let rel = |p: &Option<PathBuf>| p.as_ref().map(|p| relative_string(p, &base));
        let file = ProjectFile {
            format: PROJECT_FORMAT.into(),
            version: PROJECT_VERSION,
            audio: rel(&self.audio),
            calibration: rel(&self.calibration),
            alignment: rel(&self.alignment),
            face: rel(&self.face),
            mapping: rel(&self.mapping),
            scene: self.scene.clone(),
            settings: self.settings.clone(),
            transcript: self.transcript.clone(),
            phones_from: self.phones_from,
        };
        // Strings, numbers, maps and vectors only: serialisation cannot fail.
        let mut s = serde_json::to_string_pretty(&file).unwrap_or_default();
        s.push('\n');
        s
    }

    /// Saves atomically: a temporary file beside `path`, fsync, rename, directory sync.
    ///
    /// Refuses to replace a file that holds a project of a newer version.
    pub fn save(&self, path: &Path) -> Result<()> {
        refuse_future_file(path)?;
        write_atomic(path, self.to_json(path).as_bytes())
    }

    /// Writes this project as the recovery file of `project_path` (atomic as well).
    pub fn save_recovery(&self, recovery: &Path, project_path: Option<&Path>) -> Result<()> {
        // Paths are anchored at the project's directory (the recovery file lives beside it, or
        // stands alone for an untitled project), so restoring resolves them as the project would.
        let anchor = project_path.unwrap_or(recovery);
        write_atomic(recovery, self.to_json(anchor).as_bytes())
    }

    /// Which named input files do not exist on disk.
    pub fn missing_inputs(&self) -> Vec<(InputKind, PathBuf)> {
        InputKind::ALL
            .iter()
            .filter_map(|&k| {
                let p = self.input(k)?;
                (!p.is_file()).then(|| (k, p.to_path_buf()))
            })
            .collect()
    }

    /// The path of one input, if set.
    pub fn input(&self, kind: InputKind) -> Option<&Path> {
        match kind {
            InputKind::Audio => self.audio.as_deref(),
            InputKind::Calibration => self.calibration.as_deref(),
            InputKind::Alignment => self.alignment.as_deref(),
            InputKind::Face => self.face.as_deref(),
            InputKind::Mapping => self.mapping.as_deref(),
        }
    }

    /// Sets (relinks) one input.
    pub fn set_input(&mut self, kind: InputKind, path: Option<PathBuf>) {
        let slot = match kind {
            InputKind::Audio => &mut self.audio,
            InputKind::Calibration => &mut self.calibration,
            InputKind::Alignment => &mut self.alignment,
            InputKind::Face => &mut self.face,
            InputKind::Mapping => &mut self.mapping,
        };
        *slot = path;
    }
}

/// The recovery file that autosave writes for `project` (beside it): `name.kuchipaku.json` →
/// `name.kuchipaku.json.recovery`.
pub fn recovery_path(project: &Path) -> PathBuf {
    let mut name = project
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".recovery");
    project.with_file_name(name)
}

/// True when `path` names a project file by its suffix.
pub fn is_project_path(path: &Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.ends_with(PROJECT_EXTENSION) || n.ends_with(".kuchipaku"))
}

/// A recovery file worth offering for `project`: it exists, parses, is newer than the project
/// and differs from it.
pub fn pending_recovery(project: &Path) -> Option<(PathBuf, Project)> {
    let rec = recovery_path(project);
    let rec_time = fs::metadata(&rec).and_then(|m| m.modified()).ok()?;
    if let Ok(proj_time) = fs::metadata(project).and_then(|m| m.modified())
        && proj_time > rec_time
    {
        return None;
    }
    let recovered = Project::load_anchored(&rec, project).ok()?;
    match Project::load(project) {
        Ok(saved) if saved == recovered => None,
        _ => Some((rec, recovered)),
    }
}

impl Project {
    /// Loads `file` but resolves its relative paths as if it lived at `anchor`.
    fn load_anchored(file: &Path, anchor: &Path) -> Result<Project> {
        let text = fs::read_to_string(file).map_err(|e| Error::io(file, e))?;
        Self::from_json(&text, anchor).map_err(|e| match e {
            Error::ProjectFormat { message, .. } => Error::ProjectFormat {
                path: file.to_path_buf(),
                message,
            },
            other => other,
        })
    }
}

fn refuse_future_file(path: &Path) -> Result<()> {
    let Ok(text) = fs::read_to_string(path) else {
        return Ok(());
    };
    let Ok(value) = serde_json::from_str::<serde_json::Value>(&text) else {
        return Ok(());
    };
    let is_project = value.get("format").and_then(|f| f.as_str()) == Some(PROJECT_FORMAT);
    let version = value.get("version").and_then(serde_json::Value::as_u64);
    if is_project && version.is_some_and(|v| v > u64::from(PROJECT_VERSION)) {
        return Err(Error::ReadOnly {
            path: path.to_path_buf(),
        });
    }
    Ok(())
}

pub(crate) fn base_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Non-finite numbers cannot come from JSON, but keys out of order or NaN-free garbage can:
/// keep every curve sorted so evaluation stays correct.
fn sanitize_scene(scene: &mut Scene) {
    scene.gamma.sort();
    for c in scene.emotions.values_mut() {
        c.sort();
    }
    for c in scene.target_tweaks.values_mut() {
        c.sort();
    }
    for cs in scene.control_tweaks.values_mut() {
        for c in cs {
            c.sort();
        }
    }
}

fn sanitize_settings(mut s: Settings) -> Settings {
    let d = Settings::default();
    if !(s.fps.is_finite() && s.fps > 0.0 && s.fps <= 1000.0) {
        s.fps = d.fps;
    }
    if !(s.speed.is_finite() && s.speed > 0.0 && s.speed <= 8.0) {
        s.speed = d.speed;
    }
    if !(s.autosave_interval_s.is_finite() && s.autosave_interval_s > 0.0) {
        s.autosave_interval_s = d.autosave_interval_s;
    }
    if let Some((a, b)) = s.loop_range
        && !(a.is_finite() && b.is_finite() && b > a)
    {
        s.loop_range = None;
    }
    s
}

/// Lexically normalised absolute form of `p` (no file system access: the file may be missing).
fn absolute_lexical(p: &Path) -> PathBuf {
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other.as_os_str()),
        }
    }
    out
}

/// `p` relative to directory `base`, with `/` separators; absolute when they share no root.
fn relative_string(p: &Path, base: &Path) -> String {
    let p_abs = absolute_lexical(p);
    let b_abs = absolute_lexical(base);
    let pc: Vec<Component> = p_abs.components().collect();
    let bc: Vec<Component> = b_abs.components().collect();
    if pc.first() != bc.first() {
        return p_abs.to_string_lossy().into_owned();
    }
    let common = pc.iter().zip(&bc).take_while(|(a, b)| a == b).count();
    let mut parts: Vec<String> = Vec::new();
    parts.extend(std::iter::repeat_n("..".to_string(), bc.len() - common));
    parts.extend(
        pc[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    if parts.is_empty() {
        ".".into()
    } else {
        parts.join("/")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kuchipaku_morph::{Interp, Key};

    fn sample_project(dir: &Path) -> Project {
        let mut p = Project {
            audio: Some(dir.join("audio/line.wav")),
            alignment: Some(dir.join("audio/line.lab")),
            face: Some(dir.join("../faces/head.glb")),
            ..Project::default()
        };
        p.scene.gamma.insert(Key {
            t: 0.5,
            value: 1.3,
            interp: Interp::Smooth,
        });
        p.settings.loop_range = Some((0.25, 1.0));
        p
    }

    #[test]
    fn save_load_round_trip_with_relative_paths() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let dir = tmp.path().join("proj");
        fs::create_dir_all(&dir).expect("mkdir");
        let path = dir.join("line.kuchipaku.json");
        let p = sample_project(&dir);
        p.save(&path).expect("save");
        let text = fs::read_to_string(&path).expect("read");
        assert!(text.contains("\"audio\": \"audio/line.wav\""), "{text}");
        assert!(text.contains("\"face\": \"../faces/head.glb\""), "{text}");
        let back = Project::load(&path).expect("load");
        assert_eq!(
            back.audio.as_deref().map(absolute_lexical),
            p.audio.as_deref().map(absolute_lexical)
        );
        assert_eq!(
            back.face.as_deref().map(absolute_lexical),
            Some(absolute_lexical(&tmp.path().join("faces/head.glb")))
        );
        assert_eq!(back.scene, p.scene);
        assert_eq!(back.settings, p.settings);
        // No temporary file is left behind.
        let names: Vec<_> = fs::read_dir(&dir).expect("ls").flatten().collect();
        assert_eq!(names.len(), 1);
    }

    #[test]
    fn the_transcript_and_its_use_round_trip_and_older_files_have_none() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let path = tmp.path().join("line.kuchipaku.json");
        let plain = sample_project(tmp.path());
        plain.save(&path).expect("save");
        let text = fs::read_to_string(&path).expect("read");
        assert!(
            !text.contains("transcript"),
            "defaults are left out: {text}"
        );
        assert_eq!(
            Project::load(&path).expect("load").phones_from,
            PhonesFrom::Alignment
        );
        let p = Project {
            transcript: "ままが ぱんを\nたべる".into(),
            phones_from: PhonesFrom::Transcript,
            ..plain
        };
        p.save(&path).expect("save");
        let text = fs::read_to_string(&path).expect("read");
        assert!(text.contains("\"phones_from\": \"transcript\""), "{text}");
        assert!(text.contains("\"version\": 1"), "{text}");
        let back = Project::load(&path).expect("load");
        assert_eq!(back.transcript, p.transcript);
        assert_eq!(back.phones_from, PhonesFrom::Transcript);
        // A version-1 file written before transcripts existed.
        let old = Project::from_json(
            r#"{"format":"kuchipaku-project","version":1,"audio":"a.wav","alignment":"a.lab"}"#,
            &path,
        )
        .expect("old file");
        assert_eq!(old.transcript, "");
        assert_eq!(old.phones_from, PhonesFrom::Alignment);
        let bad = Project::from_json(
            r#"{"format":"kuchipaku-project","version":1,"phones_from":"guess"}"#,
            &path,
        )
        .expect_err("unknown source");
        assert!(bad.to_string().contains("guess"), "{bad}");
    }

    #[test]
    fn future_version_is_refused_and_never_overwritten() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let path = tmp.path().join("new.kuchipaku.json");
        let future = r#"{"format":"kuchipaku-project","version":7,"whatever":{"new":true}}"#;
        fs::write(&path, future).expect("write");
        let err = Project::load(&path).expect_err("must refuse");
        let msg = err.to_string();
        assert!(
            msg.contains("version 7") && msg.contains("new.kuchipaku.json"),
            "{msg}"
        );
        let err = Project::default()
            .save(&path)
            .expect_err("must not overwrite");
        assert!(matches!(err, Error::ReadOnly { .. }));
        assert_eq!(fs::read_to_string(&path).expect("read"), future);
    }

    #[test]
    fn corrupt_and_foreign_json_give_clear_errors() {
        let p = Path::new("/x/bad.kuchipaku.json");
        for (text, needle) in [
            ("{\"format\":\"kuchipaku-project\",", "bad.kuchipaku.json"),
            ("[1,2]", "not a JSON object"),
            ("{\"version\":1}", "format"),
            ("{\"format\":\"kuchipaku-project\"}", "version"),
            (
                "{\"format\":\"kuchipaku-project\",\"version\":1,\"scene\":{\"gamma\":3}}",
                "bad.kuchipaku.json",
            ),
        ] {
            let msg = Project::from_json(text, p).expect_err(text).to_string();
            assert!(msg.contains(needle), "{text} → {msg}");
        }
    }

    #[test]
    fn missing_inputs_are_listed() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let wav = tmp.path().join("a.wav");
        fs::write(&wav, b"RIFF").expect("write");
        let p = Project {
            audio: Some(wav),
            face: Some(tmp.path().join("gone.glb")),
            ..Project::default()
        };
        let missing = p.missing_inputs();
        assert_eq!(missing.len(), 1);
        assert_eq!(missing[0].0, InputKind::Face);
    }

    #[test]
    fn recovery_is_offered_only_when_newer_and_different() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let path = tmp.path().join("l.kuchipaku.json");
        let p = sample_project(tmp.path());
        p.save(&path).expect("save");
        assert!(pending_recovery(&path).is_none());
        let rec = recovery_path(&path);
        assert!(rec.to_string_lossy().ends_with("l.kuchipaku.json.recovery"));
        // Same content: nothing to offer.
        p.save_recovery(&rec, Some(&path)).expect("recovery");
        assert!(pending_recovery(&path).is_none());
        let mut edited = p.clone();
        edited.scene.gamma.insert(Key {
            t: 1.0,
            value: 0.2,
            interp: Interp::Step,
        });
        edited.save_recovery(&rec, Some(&path)).expect("recovery");
        let (_, got) = pending_recovery(&path).expect("offered");
        assert_eq!(got.scene, edited.scene);
        assert_eq!(
            got.audio.as_deref().map(absolute_lexical),
            p.audio.as_deref().map(absolute_lexical)
        );
    }

    #[test]
    fn failed_save_leaves_the_old_file() {
        let tmp = tempfile::tempdir().expect("tempdir");
        let path = tmp.path().join("keep.kuchipaku.json");
        let p = sample_project(tmp.path());
        p.save(&path).expect("save");
        let before = fs::read_to_string(&path).expect("read");
        // A directory where the temporary file goes makes the write fail part-way.
        let tmp_name = format!(".keep.kuchipaku.json.tmp-{}", std::process::id());
        fs::create_dir(tmp.path().join(tmp_name)).expect("mkdir");
        let mut q = p.clone();
        q.settings.speed = 0.5;
        assert!(q.save(&path).is_err());
        assert_eq!(fs::read_to_string(&path).expect("read"), before);
    }

    #[test]
    fn bad_settings_fall_back_to_defaults() {
        let text = r#"{"format":"kuchipaku-project","version":1,
            "settings":{"fps":-3,"speed":0,"loop_range":[2.0,1.0]}}"#;
        let p = Project::from_json(text, Path::new("p.kuchipaku.json")).expect("parse");
        assert_eq!(p.settings.fps, 60.0);
        assert_eq!(p.settings.speed, 1.0);
        assert_eq!(p.settings.loop_range, None);
        assert!(p.settings.snap_to_frames);
    }

    #[test]
    fn relative_paths() {
        assert_eq!(
            relative_string(Path::new("/a/b/c.wav"), Path::new("/a/b")),
            "c.wav"
        );
        assert_eq!(
            relative_string(Path::new("/a/x/c.wav"), Path::new("/a/b")),
            "../x/c.wav"
        );
        assert_eq!(
            relative_string(Path::new("/a/b/../c.wav"), Path::new("/a")),
            "c.wav"
        );
    }
}

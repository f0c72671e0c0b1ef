//! The viewer application: layout, shortcuts, dialogs, and the glue between the document, the
//! history, the timeline, playback and the face view.
//!
//! Layout (as in Blender's or Maya's animation layouts): menu bar and transport on top, the face
//! view in the middle, the inspector on the right, the timeline across the bottom and a status
//! bar under it.

use crate::autosave::Autosave;
use crate::control_mode::ControlMode;
use crate::document::{self, Document};
use crate::edit::{self, CurveId};
use crate::export::{self, ExportKind};
use crate::face_view::{FaceInput, FaceView};
use crate::history::History;
use crate::live_mode::LiveMode;
use crate::live_panel::LiveAction;
use crate::playback::{Playback, TimeSource};
use crate::project::{self, InputKind, Project};
use crate::recent::Recent;
use crate::timeline::{SHAPE_COLORS, Timeline, TimelineInput};
use egui::{Color32, Key, KeyboardShortcut, Modifiers, RichText, Ui};
use kuchipaku_morph::{Interp, Scene};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The keyboard shortcuts, for the menus, tooltips and the help panel.
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("Space", "Play / pause"),
    ("I", "Insert a key on the active curve at the playhead"),
    ("Del / Backspace", "Delete the selected keys"),
    ("Ctrl+Z", "Undo"),
    ("Ctrl+Y / Ctrl+Shift+Z", "Redo"),
    ("Ctrl+S", "Save"),
    ("Ctrl+O", "Open a project or audio file"),
    ("Home / End", "Playhead to start / end"),
    ("Left / Right", "Previous / next frame"),
    ("Ctrl+Enter", "Align the transcript (inspector)"),
    ("F1", "This help"),
    (
        "Timeline",
        "click key: select, Shift/Ctrl+click: add to selection, drag: move (Alt: no snapping)",
    ),
    (
        "",
        "double-click: add key, right-click key: interpolation, drag empty: box select",
    ),
    (
        "",
        "drag ruler: scrub, Ctrl+wheel: zoom, Shift+wheel / middle-drag: pan",
    ),
    (
        "Face view",
        "drag: orbit, wheel: zoom, double-click: reset camera",
    ),
    (
        "Control points",
        "toolbar toggle; drag a handle: key its x/y offset (ΔM) at the playhead, one undo step",
    ),
];

/// The face renders at this fraction of the view's resolution while playing: on a software
/// rasteriser (lavapipe in CI) the face's pixels are a large part of a frame, and in motion the
/// softer image is not noticed; paused, it renders at full resolution.
pub const PLAYBACK_RESOLUTION: f32 = 0.6;

const UNDO: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::Z);
const REDO: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::Y);
const REDO2: KeyboardShortcut =
    KeyboardShortcut::new(Modifiers::COMMAND.plus(Modifiers::SHIFT), Key::Z);
const SAVE: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::S);
const OPEN: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::O);

/// How the app is started.
pub struct AppConfig {
    /// A project, an audio file, or `None` for the bundled sample.
    pub path: Option<PathBuf>,
    /// Where recent projects and untitled recovery files live.
    pub config_dir: PathBuf,
    /// Quit after this many seconds, printing the frames per second achieved; plays in a loop.
    pub exit_after: Option<f64>,
    pub playback: Playback,
    /// The clock for autosave and the fps count.
    pub clock: Box<dyn TimeSource>,
}

enum Dialog {
    None,
    Open(String),
    SaveAs(String),
    Export(ExportKind, String),
    Relink(InputKind, String),
    Recovery(PathBuf, Box<Project>),
    Close,
    Error(String),
}

struct ExitTimer {
    after: f64,
    start: Option<f64>,
    frames: u64,
    /// When the run ended, and whether the screenshot (if any) is written.
    finishing: Option<(f64, std::sync::Arc<std::sync::atomic::AtomicBool>)>,
}

/// The viewer. [`ViewerApp::ui`] draws one frame; eframe and the kittest harness both call it.
pub struct ViewerApp {
    pub doc: Document,
    pub history: History<Project>,
    pub timeline: Timeline,
    pub playback: Playback,
    pub face_view: FaceView,
    /// Control-point mode (ΔM handles on the mouth).
    pub control: ControlMode,
    /// The window is cleared to the panel colour (`lib::run` sets this and eframe's clear
    /// colour together), so the panels need no fill of their own: on a software rasteriser a
    /// fill is a second coat of shading over most of the window.
    pub cleared_to_panel_fill: bool,
    /// Target weights at the playhead, as last drawn.
    pub weights: BTreeMap<String, f32>,
    /// Live mode: the take running, or the take that is the unsaved line.
    pub live: LiveMode,
    /// Counts documents opened, so a take can tell that another line replaced its own.
    pub(crate) doc_serial: u64,
    render_state: Option<egui_wgpu::RenderState>,
    clock: Box<dyn TimeSource>,
    pub(crate) config_dir: PathBuf,
    recent: Recent,
    autosave: Autosave,
    pub(crate) status: (String, bool),
    dialog: Dialog,
    show_help: bool,
    exit: Option<ExitTimer>,
    close_confirmed: bool,
    title: String,
    fps: (f64, u64, f64),
}

impl ViewerApp {
    /// Builds the app; `render_state` (eframe's or a test harness's) enables the GPU face.
    pub fn new(config: AppConfig, render_state: Option<&egui_wgpu::RenderState>) -> Self {
        if let Some(rs) = render_state {
            crate::face_render::install(rs);
        }
        let assets = document::find_assets();
        let mut app = Self {
            doc: Document::new(Project::default(), None),
            history: History::default(),
            timeline: Timeline::default(),
            playback: config.playback,
            face_view: FaceView::default(),
            control: ControlMode::default(),
            cleared_to_panel_fill: false,
            weights: BTreeMap::new(),
            live: LiveMode::default(),
            doc_serial: 0,
            render_state: render_state.cloned(),
            clock: config.clock,
            recent: Recent::load(&config.config_dir),
            config_dir: config.config_dir,
            autosave: Autosave::new(5.0),
            status: (String::new(), false),
            dialog: Dialog::None,
            show_help: false,
            exit: config.exit_after.map(|after| ExitTimer {
                after,
                start: None,
                frames: 0,
                finishing: None,
            }),
            close_confirmed: false,
            title: String::new(),
            fps: (0.0, 0, 0.0),
        };
        match config.path {
            Some(p) => app.open(&p),
            None => match assets {
                Some(a) => app.open_audio(&a.join(document::SAMPLE_AUDIO)),
                None => app.error(
                    "the bundled sample was not found (set KUCHIPAKU_ASSETS to the assets folder)",
                ),
            },
        }
        if app.exit.is_some() {
            // Timing runs measure playback: loop the whole line.
            let d = app.doc.duration();
            app.playback.set_loop(Some((0.0, d)));
            app.playback.play();
            app.dialog = Dialog::None;
        }
        app
    }

    /// The status bar's message and whether it is an error.
    pub fn status(&self) -> (&str, bool) {
        (&self.status.0, self.status.1)
    }

    pub(crate) fn info(&mut self, s: impl Into<String>) {
        self.status = (s.into(), false);
    }

    fn error(&mut self, s: impl Into<String>) {
        let s = s.into();
        log::warn!("{s}");
        self.status = (s.clone(), true);
        self.dialog = Dialog::Error(s);
    }

    /// Opens a project, an audio file, or relinks an input by its kind (drag and drop).
    pub fn open(&mut self, path: &Path) {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        if project::is_project_path(path) {
            self.open_project(path);
        } else if matches!(ext.as_str(), "wav" | "flac" | "mp3" | "ogg" | "oga") {
            self.open_audio(path);
        } else if matches!(ext.as_str(), "lab" | "textgrid" | "mlf" | "tsv")
            || name.ends_with(".palign.log")
        {
            self.relink(InputKind::Alignment, path.to_path_buf());
        } else if matches!(ext.as_str(), "glb" | "gltf" | "vrm") {
            self.relink(InputKind::Face, path.to_path_buf());
        } else if name.ends_with(".mapping.json") {
            self.relink(InputKind::Mapping, path.to_path_buf());
        } else if name.contains("calib") {
            self.relink(InputKind::Calibration, path.to_path_buf());
        } else if ext == "json" {
            // A JSON that is not named like a project may still be one.
            self.open_project(path);
        } else {
            self.error(format!(
                "{}: not a project, audio, alignment, face or mapping file",
                path.display()
            ));
        }
    }

    /// Opens a project file. Corrupt or newer files are refused with a message; nothing is
    /// written to them.
    pub fn open_project(&mut self, path: &Path) {
        match Project::load(path) {
            Ok(p) => {
                self.set_document(Document::new(p, Some(path.to_path_buf())));
                self.recent.add(&self.config_dir, path);
                if let Some((rec, recovered)) = project::pending_recovery(path) {
                    self.dialog = Dialog::Recovery(rec, Box::new(recovered));
                }
                self.opened_message();
            }
            Err(e) => self.error(e.to_string()),
        }
    }

    /// Starts an untitled project for an audio file (alignment and calibration found beside it).
    pub fn open_audio(&mut self, path: &Path) {
        let assets = document::find_assets();
        let p = project_for_audio_checked(path, assets.as_deref());
        self.set_document(Document::new(p, None));
        let rec = self.recovery_file();
        if let Ok(recovered) = Project::load(&rec)
            && recovered
                .audio
                .as_deref()
                .map(std::path::absolute)
                .and_then(Result::ok)
                == self
                    .doc
                    .project
                    .audio
                    .as_deref()
                    .map(std::path::absolute)
                    .and_then(Result::ok)
            && recovered != self.doc.project
        {
            self.dialog = Dialog::Recovery(rec, Box::new(recovered));
        }
        self.opened_message();
    }

    fn opened_message(&mut self) {
        let name = self.doc.name();
        if self.doc.problems.is_empty() {
            self.info(format!("Opened {name}"));
        } else {
            let kinds: Vec<&str> = self.doc.problems.iter().map(|(k, _)| k.label()).collect();
            self.status = (
                format!(
                    "Opened {name}; problems with: {} (see the inspector)",
                    kinds.join(", ")
                ),
                true,
            );
        }
    }

    pub(crate) fn set_document(&mut self, doc: Document) {
        // Generations keep rising across documents, so GPU meshes, textures and the control
        // rig built for the previous face are never mistaken for this one's.
        let (face_gen, audio_gen) = (self.doc.face_generation, self.doc.audio_generation);
        self.doc = doc;
        self.doc_serial += 1;
        self.doc.face_generation += face_gen;
        self.doc.audio_generation += audio_gen;
        self.control.invalidate();
        self.history.clear();
        self.timeline = Timeline::default();
        self.autosave = Autosave::new(self.doc.project.settings.autosave_interval_s);
        self.load_playback();
    }

    fn load_playback(&mut self) {
        match &self.doc.audio {
            Some(a) => self.playback.set_audio(a.samples.clone(), a.rate),
            None => {
                self.playback.set_audio(std::sync::Arc::new(Vec::new()), 0);
                self.playback.set_duration(self.doc.duration());
            }
        }
        self.playback.set_speed(self.doc.project.settings.speed);
        self.playback.set_loop(self.doc.project.settings.loop_range);
    }

    fn relink(&mut self, kind: InputKind, path: PathBuf) {
        let before = self.doc.project.clone();
        self.doc.project.set_input(kind, Some(path));
        if kind == InputKind::Alignment {
            self.doc.project.phones_from = project::PhonesFrom::Alignment;
        }
        self.commit(format!("Relink {}", kind.label()), before);
    }

    /// The file autosave writes to.
    pub fn recovery_file(&self) -> PathBuf {
        match &self.doc.path {
            Some(p) => project::recovery_path(p),
            None => self.config_dir.join("untitled.recovery.json"),
        }
    }

    /// Records an edit whose previous state was `before` (nothing if nothing changed).
    pub fn commit(&mut self, label: impl Into<String>, before: Project) {
        let label = label.into();
        if self
            .history
            .record_if_changed(label.clone(), before, &self.doc.project)
        {
            self.after_change();
            self.info(label);
        }
    }

    fn commit_scene(&mut self, label: String, before: Scene) {
        let mut p = self.doc.project.clone();
        p.scene = before;
        self.commit(label, p);
    }

    fn after_change(&mut self) {
        let reloaded = self.doc.sync_inputs();
        if reloaded {
            self.control.invalidate();
            self.load_playback();
        } else if self.doc.needs_analysis() {
            self.doc.reanalyze_in_background();
        }
        self.playback.set_speed(self.doc.project.settings.speed);
        self.playback.set_loop(self.doc.project.settings.loop_range);
        edit::prune(&self.doc.project.scene, &mut self.timeline.selection);
        // An undone "add curve" takes its lane away: key γ again rather than recreate it.
        if edit::curve(&self.doc.project.scene, &self.timeline.active).is_none() {
            self.timeline.active = CurveId::Gamma;
        }
    }

    pub fn undo(&mut self) {
        if let Some(l) = self.history.undo(&mut self.doc.project) {
            self.after_change();
            self.info(format!("Undid {l}"));
        }
    }

    pub fn redo(&mut self) {
        if let Some(l) = self.history.redo(&mut self.doc.project) {
            self.after_change();
            self.info(format!("Redid {l}"));
        }
    }

    /// Saves to the project file; an untitled project asks for a path.
    pub fn save(&mut self) {
        match self.doc.path.clone() {
            Some(p) => self.save_as(&p),
            None => self.dialog = Dialog::SaveAs(self.doc.suggested_path().display().to_string()),
        }
    }

    pub fn save_as(&mut self, path: &Path) {
        if self.live.is_unsaved_take(&self.doc) {
            return self.save_take(path);
        }
        let old_recovery = self.recovery_file();
        match self.doc.project.save(path) {
            Ok(()) => {
                let _ = std::fs::remove_file(&old_recovery);
                self.doc.path = Some(path.to_path_buf());
                let _ = std::fs::remove_file(self.recovery_file());
                self.doc.saved = self.doc.project.clone();
                self.autosave.reset();
                self.recent.add(&self.config_dir, path);
                self.info(format!("Saved {}", path.display()));
            }
            Err(e) => self.error(e.to_string()),
        }
    }

    fn tick_autosave(&mut self, ctx: &egui::Context) {
        let now = self.clock.now();
        self.autosave.interval = self.doc.project.settings.autosave_interval_s;
        if self.autosave.due(now, &self.doc.project, &self.doc.saved) {
            let rec = self.recovery_file();
            match self
                .doc
                .project
                .save_recovery(&rec, self.doc.path.as_deref())
            {
                Ok(()) => self.autosave.wrote(now, &self.doc.project),
                Err(e) => {
                    // Try again in one interval rather than every frame.
                    self.autosave.wrote(now, &Project::default());
                    self.status = (format!("autosave failed: {e}"), true);
                }
            }
        } else if self.doc.is_dirty() {
            ctx.request_repaint_after(std::time::Duration::from_secs_f64(
                self.autosave.wait(now).max(0.05),
            ));
        }
    }

    /// Deletes the recovery file when the document is clean (on a normal exit).
    pub fn on_exit(&mut self) {
        self.keep_take_on_exit();
        if !self.doc.is_dirty() {
            let _ = std::fs::remove_file(self.recovery_file());
        }
    }

    /// The frames-per-second line `--exit-after` prints.
    pub fn fps_report(&self) -> Option<String> {
        let e = self.exit.as_ref()?;
        let start = e.start?;
        let end = e
            .finishing
            .as_ref()
            .map_or_else(|| self.clock.now(), |(t, _)| *t);
        let secs = end - start;
        Some(format!(
            "viewer: {} frames in {secs:.1} s = {:.1} fps",
            e.frames,
            e.frames as f64 / secs.max(1e-9)
        ))
    }

    fn handle_keys(&mut self, ctx: &egui::Context) {
        let typing = ctx.egui_wants_keyboard_input();
        if ctx.input_mut(|i| i.consume_shortcut(&SAVE)) {
            self.save();
        }
        if typing {
            return;
        }
        if ctx.input_mut(|i| i.consume_shortcut(&REDO) || i.consume_shortcut(&REDO2)) {
            self.redo();
        }
        if ctx.input_mut(|i| i.consume_shortcut(&UNDO)) {
            self.undo();
        }
        if ctx.input_mut(|i| i.consume_shortcut(&OPEN)) {
            self.dialog = Dialog::Open(String::new());
        }
        let (space, insert, delete, home, end, left, right, f1) = ctx.input_mut(|i| {
            (
                i.consume_key(Modifiers::NONE, Key::Space),
                i.consume_key(Modifiers::NONE, Key::I),
                i.consume_key(Modifiers::NONE, Key::Delete)
                    || i.consume_key(Modifiers::NONE, Key::Backspace),
                i.consume_key(Modifiers::NONE, Key::Home),
                i.consume_key(Modifiers::NONE, Key::End),
                i.consume_key(Modifiers::NONE, Key::ArrowLeft),
                i.consume_key(Modifiers::NONE, Key::ArrowRight),
                i.consume_key(Modifiers::NONE, Key::F1),
            )
        });
        if space {
            self.playback.toggle();
        }
        if insert {
            self.insert_key();
        }
        if delete {
            self.delete_keys();
        }
        let frame = 1.0 / self.doc.project.settings.fps;
        if home {
            self.playback.seek(0.0);
        }
        if end {
            self.playback.seek(self.playback.duration());
        }
        if left || right {
            let t = self.playback.position() + if right { frame } else { -frame };
            self.playback.seek(t);
        }
        if f1 {
            self.show_help = !self.show_help;
        }
    }

    /// `I`: a key on the active curve at the playhead.
    pub fn insert_key(&mut self) {
        let t = self.playback.position();
        let snap = self
            .doc
            .project
            .settings
            .snap_to_frames
            .then_some(self.doc.project.settings.fps);
        if let Some((label, before)) = self
            .timeline
            .insert_at(&mut self.doc.project.scene, t, snap)
        {
            self.commit_scene(label, before);
        }
    }

    pub fn delete_keys(&mut self) {
        if let Some((label, before)) = self.timeline.delete_selected(&mut self.doc.project.scene) {
            self.commit_scene(label, before);
        }
    }

    /// A control point dragged in the face view: keys its x/y offsets at the playhead (on a
    /// frame centre when snapping), one undo step per drag.
    fn drag_control_point(&mut self, d: crate::face_view::PointDrag, t: f64) {
        let s = &self.doc.project.settings;
        let t = if s.snap_to_frames {
            edit::snap_to_frame(t, s.fps)
        } else {
            t
        };
        if let Some((label, before)) =
            self.control
                .drag(&mut self.doc.project.scene, d.point, d.delta, t, d.finished)
        {
            self.commit_scene(label, before);
        }
    }

    /// Adds a ΔM offset curve (constant 0) for morph target `name` and makes it the active
    /// curve, so `I` and double-clicks key it.
    pub fn add_target_tweak(&mut self, name: &str) {
        if self.doc.project.scene.target_tweaks.contains_key(name) {
            return;
        }
        let before = self.doc.project.clone();
        self.doc
            .project
            .scene
            .target_tweaks
            .insert(name.to_string(), kuchipaku_morph::Curve::constant(0.0));
        let id = CurveId::Target(name.to_string());
        self.timeline.active = id.clone();
        self.commit(format!("Add {}", id.label()), before);
    }

    /// Turns control-point mode on or off.
    pub fn set_control_mode(&mut self, on: bool) {
        self.control.enabled = on;
        if on {
            let face = self
                .doc
                .face
                .as_ref()
                .map(|f| (f, self.doc.face_generation));
            self.control
                .ensure(face, self.doc.mapping.as_ref(), &self.doc.project.scene);
            match &self.control.error {
                Some(e) => self.status = (e.clone(), true),
                None => self.info("Control points: drag one to key its offset at the playhead"),
            }
        }
    }

    fn live_action(&mut self, a: LiveAction) {
        match a {
            LiveAction::Start => self.start_live(self.live.input.clone()),
            LiveAction::Stop => self.stop_live(),
            LiveAction::SaveTake => {
                self.dialog = Dialog::SaveAs(self.doc.suggested_path().display().to_string());
            }
        }
    }

    /// Draws one frame.
    pub fn ui(&mut self, ui: &mut Ui) {
        let ctx = ui.ctx().clone();
        crate::fonts::install(&ctx);
        self.exit_timer(&ctx);
        self.measure_fps();
        // Dropped files.
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .collect()
        });
        for p in dropped {
            self.open(&p);
        }
        self.handle_close(&ctx);
        self.handle_keys(&ctx);
        self.poll_analysis(&ctx);
        self.tick_live(&ctx);

        let mut frame = egui::Frame::side_top_panel(ui.style());
        if self.cleared_to_panel_fill {
            frame.fill = Color32::TRANSPARENT;
        }
        egui::Panel::top("menu")
            .frame(frame)
            .show(ui, |ui| self.menu_bar(ui));
        egui::Panel::top("transport")
            .frame(frame)
            .show(ui, |ui| self.transport(ui));
        egui::Panel::bottom("status")
            .frame(frame)
            .show(ui, |ui| self.status_bar(ui));
        egui::Panel::bottom("timeline")
            .frame(frame)
            .resizable(true)
            .default_size(330.0)
            .min_size(120.0)
            .show(ui, |ui| self.timeline_panel(ui));
        egui::Panel::right("inspector")
            .frame(frame)
            .resizable(true)
            .default_size(270.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.inspector(ui));
            });
        egui::CentralPanel::no_frame().show(ui, |ui| {
            let t = self.playback.position();
            self.weights = self.doc.weights_at(t);
            let frame = self.doc.track.as_ref().map_or(0, |tr| tr.frame_at(t));
            let face = self
                .doc
                .face
                .as_ref()
                .map(|f| (f, self.doc.face_generation));
            self.control
                .ensure(face, self.doc.mapping.as_ref(), &self.doc.project.scene);
            let control = self.control.frame(&self.doc.project.scene, t);
            let drag = self.face_view.show(
                ui,
                FaceInput {
                    face,
                    render_state: self.render_state.as_ref(),
                    weights: &self.weights,
                    caption: format!(
                        "{}  frame {frame}  γ {:.2}",
                        format_time(t),
                        self.doc.project.scene.gamma.eval(t)
                    ),
                    handles: self.control.enabled && control.is_some(),
                    resolution: if self.playback.is_playing() {
                        PLAYBACK_RESOLUTION
                    } else {
                        1.0
                    },
                    control,
                },
            );
            if let Some(d) = drag {
                self.drag_control_point(d, t);
            }
        });
        self.dialogs(&ctx);
        if self.show_help {
            self.help_window(&ctx);
        }
        self.tick_autosave(&ctx);
        let title = format!(
            "kuchipaku — {}{}",
            self.doc.name(),
            if self.doc.is_dirty() { " •" } else { "" }
        );
        if title != self.title {
            ctx.send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.title = title;
        }
        if self.playback.is_playing() {
            ctx.request_repaint();
        }
    }

    /// `--exit-after`: count frames, and at the end print the fps, optionally save a screenshot
    /// (`KUCHIPAKU_VIEWER_SCREENSHOT=file.png`, for the smoke test), and close.
    fn exit_timer(&mut self, ctx: &egui::Context) {
        let Some(e) = &mut self.exit else { return };
        // A timing run draws continuously, whether or not anything moves.
        ctx.request_repaint();
        let now = self.clock.now();
        let start = *e.start.get_or_insert(now);
        if e.finishing.is_none() {
            e.frames += 1;
        }
        if now - start < e.after {
            return;
        }
        if e.finishing.is_none() {
            let line = self.fps_report().unwrap_or_default();
            println!("{line}");
            let drawn = self
                .face_view
                .status
                .lock()
                .map(|s| (s.frames, s.error.clone()))
                .unwrap_or((0, None));
            println!(
                "viewer: face rendered {} frames{}",
                drawn.0,
                drawn
                    .1
                    .map(|e| format!(", last error: {e}"))
                    .unwrap_or_default()
            );
            let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true));
            if let Some(path) = std::env::var_os("KUCHIPAKU_VIEWER_SCREENSHOT").map(PathBuf::from) {
                done.store(false, std::sync::atomic::Ordering::SeqCst);
                let flag = std::sync::Arc::clone(&done);
                ctx.request_screenshot(move |img| {
                    let [w, h] = img.size;
                    let rgba: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
                    match image::RgbaImage::from_raw(w as u32, h as u32, rgba)
                        .map(|i| i.save(&path))
                    {
                        Some(Ok(())) => println!("viewer: screenshot {}", path.display()),
                        Some(Err(e)) => eprintln!("viewer: screenshot {}: {e}", path.display()),
                        None => eprintln!("viewer: screenshot has a bad size"),
                    }
                    flag.store(true, std::sync::atomic::Ordering::SeqCst);
                });
            }
            let Some(e) = &mut self.exit else { return };
            e.finishing = Some((now, done));
        }
        let Some(e) = &mut self.exit else { return };
        if let Some((since, done)) = &e.finishing
            && (done.load(std::sync::atomic::Ordering::SeqCst) || now - since > 3.0)
        {
            self.close_confirmed = true;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        ctx.request_repaint();
    }

    fn measure_fps(&mut self) {
        let now = self.clock.now();
        let (t0, n, _) = self.fps;
        if now - t0 >= 1.0 {
            self.fps = (now, 0, n as f64 / (now - t0));
        } else {
            self.fps.1 += 1;
        }
    }

    fn handle_close(&mut self, ctx: &egui::Context) {
        if ctx.input(|i| i.viewport().close_requested())
            && self.doc.is_dirty()
            && !self.close_confirmed
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.dialog = Dialog::Close;
        }
    }

    fn menu_bar(&mut self, ui: &mut Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui
                    .add(egui::Button::new("Open…").shortcut_text("Ctrl+O"))
                    .clicked()
                {
                    self.dialog = Dialog::Open(String::new());
                }
                if ui.button("Open the bundled sample").clicked() {
                    match document::find_assets() {
                        Some(a) => self.open_audio(&a.join(document::SAMPLE_AUDIO)),
                        None => self.error("the bundled sample was not found"),
                    }
                }
                ui.menu_button("Open recent", |ui| {
                    if self.recent.paths.is_empty() {
                        ui.label("(none)");
                    }
                    for p in self.recent.paths.clone() {
                        if ui.button(p.display().to_string()).clicked() {
                            self.open(&p);
                        }
                    }
                });
                ui.separator();
                if ui
                    .add(egui::Button::new("Save").shortcut_text("Ctrl+S"))
                    .clicked()
                {
                    self.save();
                }
                if ui.button("Save as…").clicked() {
                    self.dialog = Dialog::SaveAs(self.doc.suggested_path().display().to_string());
                }
                ui.separator();
                ui.menu_button("Export", |ui| {
                    for kind in ExportKind::ALL {
                        let available = export::available(kind, self.render_state.is_some());
                        let r = ui.add_enabled(available.is_ok(), egui::Button::new(kind.label()));
                        let r = match &available {
                            Err(why) => r.on_disabled_hover_text(why.clone()),
                            Ok(()) => r,
                        };
                        if r.clicked() {
                            let path = export::default_path(kind, &self.doc.suggested_path());
                            self.dialog = Dialog::Export(kind, path.display().to_string());
                        }
                    }
                });
                ui.separator();
                if ui.button("Quit").clicked() {
                    ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                }
            });
            ui.menu_button("Edit", |ui| {
                let undo = self
                    .history
                    .undo_label()
                    .map(|l| format!("Undo {l}"))
                    .unwrap_or_else(|| "Undo".into());
                if ui
                    .add_enabled(
                        self.history.can_undo(),
                        egui::Button::new(undo).shortcut_text("Ctrl+Z"),
                    )
                    .clicked()
                {
                    self.undo();
                }
                let redo = self
                    .history
                    .redo_label()
                    .map(|l| format!("Redo {l}"))
                    .unwrap_or_else(|| "Redo".into());
                if ui
                    .add_enabled(
                        self.history.can_redo(),
                        egui::Button::new(redo).shortcut_text("Ctrl+Y"),
                    )
                    .clicked()
                {
                    self.redo();
                }
                ui.separator();
                if ui
                    .add(egui::Button::new("Insert key").shortcut_text("I"))
                    .clicked()
                {
                    self.insert_key();
                }
                if ui
                    .add_enabled(
                        !self.timeline.selection.is_empty(),
                        egui::Button::new("Delete keys").shortcut_text("Del"),
                    )
                    .clicked()
                {
                    self.delete_keys();
                }
            });
            ui.menu_button("View", |ui| {
                if ui.button("Fit timeline to the line").clicked() {
                    self.timeline.fit(self.doc.duration());
                }
                if ui.button("Reset camera").clicked() {
                    self.face_view.camera = Default::default();
                }
                let mut on = self.control.enabled;
                if ui.checkbox(&mut on, "Control points").changed() {
                    self.set_control_mode(on);
                }
            });
            ui.menu_button("Help", |ui| {
                if ui
                    .add(egui::Button::new("Keyboard shortcuts").shortcut_text("F1"))
                    .clicked()
                {
                    self.show_help = true;
                }
            });
        });
    }

    fn transport(&mut self, ui: &mut Ui) {
        ui.horizontal(|ui| {
            if ui
                .button("|<")
                .on_hover_text("Playhead to start (Home)")
                .clicked()
            {
                self.playback.seek(0.0);
            }
            let playing = self.playback.is_playing();
            if ui
                .button(if playing { "Pause" } else { "Play" })
                .on_hover_text("Play / pause (Space)")
                .clicked()
            {
                self.playback.toggle();
            }
            if ui
                .button(">|")
                .on_hover_text("Playhead to end (End)")
                .clicked()
            {
                self.playback.seek(self.playback.duration());
            }
            ui.separator();
            let before = self.doc.project.clone();
            let s = &mut self.doc.project.settings;
            let mut looping = s.loop_range.is_some();
            if ui
                .checkbox(&mut looping, "Loop")
                .on_hover_text("Loop the visible time range")
                .changed()
            {
                s.loop_range = looping.then(|| {
                    let (a, b) = self.timeline.view;
                    let d = self.playback.duration();
                    (a.clamp(0.0, d), b.clamp(0.0, d))
                });
            }
            ui.label("Speed");
            ui.add(
                egui::DragValue::new(&mut s.speed)
                    .range(0.25..=2.0)
                    .speed(0.01)
                    .suffix("×"),
            )
            .on_hover_text("Playback speed");
            ui.checkbox(&mut s.show_spectrogram, "Spectrogram")
                .on_hover_text(
                    "Show the spectrogram with the formant track (F1-F3) under the waveform",
                );
            ui.checkbox(&mut s.snap_to_frames, "Snap")
                .on_hover_text("Snap keys to frames (hold Alt while dragging to override)");
            let changed = before.settings != self.doc.project.settings;
            if changed {
                self.commit("Change playback settings", before);
            }
            if let Some(a) = crate::live_panel::toggle(ui, &self.live) {
                self.live_action(a);
            }
            let mut on = self.control.enabled;
            if ui
                .toggle_value(&mut on, "Control points")
                .on_hover_text(
                    "Show the mouth's control points; drag one to key its offset (ΔM) at the playhead",
                )
                .changed()
            {
                self.set_control_mode(on);
            }
            ui.separator();
            let t = self.playback.position();
            let frame = self.doc.track.as_ref().map_or(0, |tr| tr.frame_at(t));
            ui.label(
                RichText::new(format!(
                    "{} / {}",
                    format_time(t),
                    format_time(self.playback.duration())
                ))
                .monospace(),
            );
            ui.label(
                RichText::new(format!(
                    "frame {frame} @ {} fps",
                    self.doc.project.settings.fps
                ))
                .monospace(),
            );
            ui.separator();
            if ui
                .button("Fit")
                .on_hover_text("Show the whole line in the timeline")
                .clicked()
            {
                self.timeline.fit(self.doc.duration());
            }
            if ui
                .button("?")
                .on_hover_text("Keyboard shortcuts (F1)")
                .clicked()
            {
                self.show_help = !self.show_help;
            }
        });
    }

    fn status_bar(&mut self, ui: &mut Ui) {
        if let Some(note) = self.playback.take_announcement() {
            let msg = if self.status.0.is_empty() {
                note
            } else {
                format!("{}. {note}", self.status.0)
            };
            self.status.0 = msg;
        }
        ui.horizontal(|ui| {
            let (msg, err) = &self.status;
            let color = if *err {
                Color32::from_rgb(255, 130, 110)
            } else {
                ui.visuals().text_color()
            };
            ui.label(RichText::new(msg).color(color));
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                ui.label(format!("{:.0} fps", self.fps.2));
                if let Some(note) = self.playback.output_note() {
                    ui.separator();
                    ui.label(RichText::new("silent clock").color(Color32::from_rgb(230, 190, 90)))
                        .on_hover_text(note.to_string());
                }
                if let Some(o) = self.doc.track_origin {
                    ui.separator();
                    ui.label(match o {
                        crate::source::TrackOrigin::Pipeline => "α from analysis",
                        crate::source::TrackOrigin::Alignment => "α from alignment",
                        crate::source::TrackOrigin::Loudness => "α from loudness",
                        crate::source::TrackOrigin::Live => "α from live input",
                    });
                }
                ui.separator();
                if self.doc.is_dirty() {
                    ui.label(RichText::new("* unsaved").color(Color32::from_rgb(255, 200, 80)))
                        .on_hover_text("Unsaved changes (autosaved to the recovery file)");
                } else {
                    ui.label("saved");
                }
            });
        });
    }

    fn timeline_panel(&mut self, ui: &mut Ui) {
        let playhead = self.playback.position();
        let duration = self.playback.duration();
        let out = self.timeline.show(
            ui,
            TimelineInput {
                scene: &mut self.doc.project.scene,
                track: self.doc.track.as_ref(),
                waveform: self
                    .doc
                    .waveform
                    .as_ref()
                    .map(|w| (w, self.doc.audio_generation)),
                spectrogram: self
                    .doc
                    .spectrogram
                    .as_ref()
                    .filter(|_| self.doc.project.settings.show_spectrogram)
                    .map(|s| (s, self.doc.audio_generation)),
                phones: &self.doc.phones,
                playhead,
                duration,
                fps: self.doc.project.settings.fps,
                snap: self.doc.project.settings.snap_to_frames,
                loop_range: self.doc.project.settings.loop_range,
            },
        );
        if let Some(t) = out.seek {
            self.playback.seek(t);
        }
        if let Some((label, before)) = out.edit {
            self.commit_scene(label, before);
        }
    }

    fn inspector(&mut self, ui: &mut Ui) {
        ui.heading("Inspector");
        let unsaved_take = self.live.is_unsaved_take(&self.doc);
        if self.live.is_live() || unsaved_take {
            egui::CollapsingHeader::new("Live take")
                .default_open(true)
                .show(ui, |ui| {
                    if let Some(a) = crate::live_panel::show(ui, &self.live, unsaved_take) {
                        self.live_action(a);
                    }
                });
        }
        egui::CollapsingHeader::new("Project")
            .default_open(true)
            .show(ui, |ui| {
                let full = self
                    .doc
                    .path
                    .as_ref()
                    .map_or("(untitled)".to_string(), |p| p.display().to_string());
                ui.label(RichText::new(self.doc.name()).strong())
                    .on_hover_text(full);
                egui::Grid::new("inputs").num_columns(3).show(ui, |ui| {
                    for kind in InputKind::ALL {
                        ui.label(kind.label());
                        let problem = self
                            .doc
                            .problems
                            .iter()
                            .find(|(k, _)| *k == kind)
                            .map(|(_, m)| m.clone());
                        let name = self
                            .doc
                            .project
                            .input(kind)
                            .and_then(|p| p.file_name())
                            .map_or("—".to_string(), |n| n.to_string_lossy().into_owned());
                        match &problem {
                            Some(m) => ui
                                .label(
                                    RichText::new(format!("missing: {name}"))
                                        .color(Color32::from_rgb(255, 130, 110)),
                                )
                                .on_hover_text(m.clone()),
                            None => ui.label(name),
                        };
                        if ui
                            .small_button("Relink…")
                            .on_hover_text("Point this input at another file")
                            .clicked()
                        {
                            let cur = self
                                .doc
                                .project
                                .input(kind)
                                .map(|p| p.display().to_string())
                                .unwrap_or_default();
                            self.dialog = Dialog::Relink(kind, cur);
                        }
                        ui.end_row();
                    }
                });
                ui.label(self.doc.source_line())
                    .on_hover_text(self.doc.source_details());
            });
        egui::CollapsingHeader::new("Transcript")
            .default_open(true)
            .show(ui, |ui| {
                let action = crate::transcript_panel::show(ui, &mut self.doc);
                self.transcript_action(action);
            });
        egui::CollapsingHeader::new("Keys")
            .default_open(true)
            .show(ui, |ui| self.key_editor(ui));
        egui::CollapsingHeader::new("Curves")
            .default_open(true)
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.label("Active:");
                    ui.label(RichText::new(self.timeline.active.label()).strong());
                });
                let names: Vec<String> = self.doc.project.scene.emotions.keys().cloned().collect();
                for e in names {
                    ui.horizontal(|ui| {
                        if ui
                            .selectable_label(
                                self.timeline.active == CurveId::Emotion(e.clone()),
                                format!("β {e}"),
                            )
                            .clicked()
                        {
                            self.timeline.active = CurveId::Emotion(e.clone());
                        }
                        if ui
                            .small_button("x")
                            .on_hover_text("Remove this emotion's curve")
                            .clicked()
                        {
                            let before = self.doc.project.clone();
                            self.doc.project.scene.emotions.remove(&e);
                            if self.timeline.active == CurveId::Emotion(e.clone()) {
                                self.timeline.active = CurveId::Gamma;
                            }
                            self.commit(format!("Remove β {e}"), before);
                        }
                    });
                }
                let available: Vec<String> = self
                    .doc
                    .mapping
                    .as_ref()
                    .map(|m| {
                        m.emotions
                            .keys()
                            .filter(|e| !self.doc.project.scene.emotions.contains_key(*e))
                            .cloned()
                            .collect()
                    })
                    .unwrap_or_default();
                let tweaks: Vec<String> = self
                    .doc
                    .project
                    .scene
                    .target_tweaks
                    .keys()
                    .cloned()
                    .collect();
                for k in tweaks {
                    let id = CurveId::Target(k.clone());
                    ui.horizontal(|ui| {
                        if ui
                            .selectable_label(self.timeline.active == id, id.label())
                            .on_hover_text("An offset on this morph target's weight (ΔM)")
                            .clicked()
                        {
                            self.timeline.active = id.clone();
                        }
                        if ui
                            .small_button("x")
                            .on_hover_text("Remove this target's offset curve")
                            .clicked()
                        {
                            let before = self.doc.project.clone();
                            self.doc.project.scene.target_tweaks.remove(&k);
                            if self.timeline.active == id {
                                self.timeline.active = CurveId::Gamma;
                            }
                            self.commit(format!("Remove {}", id.label()), before);
                        }
                    });
                }
                let targets: Vec<String> = self
                    .doc
                    .face
                    .as_ref()
                    .map(|f| {
                        f.target_names()
                            .iter()
                            .filter(|t| !self.doc.project.scene.target_tweaks.contains_key(*t))
                            .cloned()
                            .collect()
                    })
                    .unwrap_or_default();
                if !targets.is_empty() {
                    ui.menu_button("+ Add target offset (ΔM)", |ui| {
                        egui::ScrollArea::vertical()
                            .max_height(300.0)
                            .show(ui, |ui| {
                                for t in targets {
                                    if ui.button(&t).clicked() {
                                        self.add_target_tweak(&t);
                                    }
                                }
                            });
                    });
                }
                if !available.is_empty() {
                    ui.menu_button("+ Add emotion curve", |ui| {
                        for e in available {
                            if ui.button(&e).clicked() {
                                let before = self.doc.project.clone();
                                self.doc
                                    .project
                                    .scene
                                    .emotions
                                    .insert(e.clone(), kuchipaku_morph::Curve::constant(0.0));
                                self.timeline.active = CurveId::Emotion(e.clone());
                                self.commit(format!("Add β {e}"), before);
                            }
                        }
                    });
                }
            });
        egui::CollapsingHeader::new("At the playhead")
            .default_open(true)
            .show(ui, |ui| {
                let t = self.playback.position();
                if let Some(track) = &self.doc.track {
                    let n = track.frame_at(t);
                    for (i, s) in track.shapes.iter().enumerate() {
                        let w = track
                            .weights
                            .get(n)
                            .and_then(|r| r.get(i))
                            .copied()
                            .unwrap_or(0.0);
                        ui.horizontal(|ui| {
                            ui.label(
                                RichText::new(format!("α {s:<5}"))
                                    .monospace()
                                    .color(SHAPE_COLORS[i % SHAPE_COLORS.len()]),
                            );
                            ui.add(
                                egui::ProgressBar::new(w)
                                    .desired_width(120.0)
                                    .text(format!("{w:.2}")),
                            );
                        });
                    }
                }
                ui.label(format!("γ = {:.3}", self.doc.project.scene.gamma.eval(t)));
                for (e, v) in self.doc.project.scene.emotions_at(t) {
                    ui.label(format!("β {e} = {v:.3}"));
                }
            });
        egui::CollapsingHeader::new("Settings")
            .default_open(false)
            .show(ui, |ui| {
                let before = self.doc.project.clone();
                let s = &mut self.doc.project.settings;
                ui.horizontal(|ui| {
                    ui.label("Frame rate");
                    egui::ComboBox::from_id_salt("fps")
                        .selected_text(format!("{}", s.fps))
                        .show_ui(ui, |ui| {
                            for f in [24.0, 25.0, 30.0, 50.0, 60.0, 100.0] {
                                ui.selectable_value(&mut s.fps, f, format!("{f}"));
                            }
                        });
                });
                ui.horizontal(|ui| {
                    ui.label("Autosave every");
                    ui.add(
                        egui::DragValue::new(&mut s.autosave_interval_s)
                            .range(1.0..=300.0)
                            .suffix(" s"),
                    );
                });
                if before.settings != self.doc.project.settings {
                    self.commit("Change settings", before);
                }
            });
    }

    fn key_editor(&mut self, ui: &mut Ui) {
        let sel: Vec<_> = self.timeline.selection.iter().cloned().collect();
        if sel.is_empty() {
            ui.label("No key selected. Double-click a curve or press I to add one.");
            return;
        }
        let before = self.doc.project.clone();
        if let [k] = sel.as_slice()
            && let Some(key) = edit::curve(&self.doc.project.scene, &k.curve)
                .and_then(|c| c.keys.get(k.index))
                .copied()
        {
            ui.label(k.curve.label());
            let mut t = key.t;
            let mut v = key.value;
            let mut interp = key.interp;
            let (lo, hi) = k.curve.range();
            egui::Grid::new("key").num_columns(2).show(ui, |ui| {
                ui.label("Time");
                ui.add(
                    egui::DragValue::new(&mut t)
                        .range(0.0..=self.playback.duration().max(0.0))
                        .speed(0.001)
                        .suffix(" s")
                        .max_decimals(4),
                );
                ui.end_row();
                ui.label("Frame");
                ui.label(format!("{:.1}", t * self.doc.project.settings.fps - 0.5));
                ui.end_row();
                ui.label("Value");
                ui.add(
                    egui::DragValue::new(&mut v)
                        .range(lo..=hi)
                        .speed(0.005)
                        .max_decimals(3),
                );
                ui.end_row();
                ui.label("Interpolation");
                interp_combo(ui, &mut interp);
                ui.end_row();
            });
            if t != key.t || v != key.value || interp != key.interp {
                let (scene, new_sel) = edit::move_keys(
                    &self.doc.project.scene,
                    &self.timeline.selection,
                    t - key.t,
                    (v - key.value) / (hi - lo),
                    None,
                );
                self.doc.project.scene = scene;
                self.timeline.selection = new_sel;
                edit::set_interp(
                    &mut self.doc.project.scene,
                    &self.timeline.selection,
                    interp,
                );
                let held = ui.input(|i| i.pointer.any_down());
                self.commit_merged("Edit key", before, held);
            }
        } else {
            ui.label(format!("{} keys selected", sel.len()));
            ui.horizontal(|ui| {
                for (name, interp) in [
                    ("Step", Interp::Step),
                    ("Linear", Interp::Linear),
                    ("Smooth", Interp::Smooth),
                ] {
                    if ui.button(name).clicked() {
                        edit::set_interp(
                            &mut self.doc.project.scene,
                            &self.timeline.selection,
                            interp,
                        );
                    }
                }
            });
            if before != self.doc.project {
                self.commit("Set interpolation", before);
            }
        }
        if ui
            .button("Delete")
            .on_hover_text("Delete the selected keys (Del)")
            .clicked()
        {
            self.delete_keys();
        }
    }

    /// Numeric entry changes a value every frame of a drag: one undo step for the whole drag.
    pub(crate) fn commit_merged(&mut self, label: &str, before: Project, pointer_held: bool) {
        if pointer_held && self.history.undo_label() == Some(label) {
            self.after_change();
            return;
        }
        self.commit(label, before);
    }

    fn dialogs(&mut self, ctx: &egui::Context) {
        let mut dialog = std::mem::replace(&mut self.dialog, Dialog::None);
        let mut keep = true;
        match &mut dialog {
            Dialog::None => keep = false,
            Dialog::Open(path) => {
                let mut go = None;
                modal(ctx, "open", |ui| {
                    ui.heading("Open");
                    ui.label("A project (.kuchipaku.json), an audio file, an alignment, a face (.glb) or a mapping. You can also drop files on the window.");
                    let r = ui.add(
                        egui::TextEdit::singleline(path)
                            .desired_width(480.0)
                            .hint_text("/path/to/file"),
                    );
                    let enter = r.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter));
                    if !self.recent.paths.is_empty() {
                        ui.label("Recent:");
                        for p in &self.recent.paths {
                            if ui.link(p.display().to_string()).clicked() {
                                go = Some(p.clone());
                            }
                        }
                    }
                    ui.horizontal(|ui| {
                        if ui.button("Open").clicked() || enter {
                            go = Some(PathBuf::from(path.trim()));
                        }
                        if ui.button("Cancel").clicked() {
                            keep = false;
                        }
                    });
                });
                if let Some(p) = go {
                    keep = false;
                    self.open(&p);
                    return self.finish_dialog(dialog, keep);
                }
            }
            Dialog::SaveAs(path) => {
                let mut go = None;
                modal(ctx, "saveas", |ui| {
                    ui.heading(if self.live.is_unsaved_take(&self.doc) {
                        "Save take as (its WAV goes beside the project)"
                    } else {
                        "Save project as"
                    });
                    ui.add(egui::TextEdit::singleline(path).desired_width(480.0));
                    ui.horizontal(|ui| {
                        if ui.button("Save").clicked() {
                            go = Some(PathBuf::from(path.trim()));
                        }
                        if ui.button("Cancel").clicked() {
                            keep = false;
                        }
                    });
                });
                if let Some(mut p) = go {
                    if !project::is_project_path(&p) {
                        p = PathBuf::from(format!("{}{}", p.display(), project::PROJECT_EXTENSION));
                    }
                    keep = false;
                    self.save_as(&p);
                    return self.finish_dialog(dialog, keep);
                }
            }
            Dialog::Export(kind, path) => {
                let kind = *kind;
                let mut go = None;
                modal(ctx, "export", |ui| {
                    ui.heading(kind.label());
                    ui.label(kind.help());
                    ui.add(egui::TextEdit::singleline(path).desired_width(480.0));
                    ui.horizontal(|ui| {
                        if ui.button("Export").clicked() {
                            go = Some(PathBuf::from(path.trim()));
                        }
                        if ui.button("Cancel").clicked() {
                            keep = false;
                        }
                    });
                });
                if let Some(p) = go {
                    keep = false;
                    let face = self
                        .doc
                        .face
                        .as_ref()
                        .map(|f| (f, self.doc.face_generation));
                    self.control
                        .ensure(face, self.doc.mapping.as_ref(), &self.doc.project.scene);
                    match export::run(
                        kind,
                        &self.doc,
                        &p,
                        self.render_state.as_ref(),
                        self.face_view.camera,
                        &self.control,
                    ) {
                        Ok(msg) => self.info(msg),
                        Err(e) => {
                            self.error(e.to_string());
                            return;
                        }
                    }
                }
            }
            Dialog::Relink(kind, path) => {
                let kind = *kind;
                let mut go = None;
                modal(ctx, "relink", |ui| {
                    ui.heading(format!("Relink {}", kind.label()));
                    ui.add(egui::TextEdit::singleline(path).desired_width(480.0));
                    ui.horizontal(|ui| {
                        if ui.button("Relink").clicked() {
                            go = Some(path.trim().to_string());
                        }
                        if ui.button("Clear").clicked() {
                            go = Some(String::new());
                        }
                        if ui.button("Cancel").clicked() {
                            keep = false;
                        }
                    });
                });
                if let Some(p) = go {
                    keep = false;
                    let before = self.doc.project.clone();
                    self.doc
                        .project
                        .set_input(kind, (!p.is_empty()).then(|| PathBuf::from(p)));
                    self.commit(format!("Relink {}", kind.label()), before);
                }
            }
            Dialog::Recovery(rec, recovered) => {
                let mut choice = None;
                modal(ctx, "recovery", |ui| {
                    ui.heading("Recover unsaved work?");
                    ui.label(format!(
                        "kuchipaku did not close normally. {} holds edits that were not saved.",
                        rec.display()
                    ));
                    ui.horizontal(|ui| {
                        if ui.button("Restore").clicked() {
                            choice = Some(true);
                        }
                        if ui.button("Discard").clicked() {
                            choice = Some(false);
                        }
                    });
                });
                match choice {
                    Some(true) => {
                        let before = self.doc.project.clone();
                        self.doc.project = (**recovered).clone();
                        self.commit("Restore recovered edits", before);
                        keep = false;
                    }
                    Some(false) => {
                        let _ = std::fs::remove_file(&*rec);
                        keep = false;
                    }
                    None => {}
                }
            }
            Dialog::Close => {
                let mut choice = None;
                modal(ctx, "close", |ui| {
                    ui.heading("Save changes before closing?");
                    ui.label(format!("{} has unsaved changes.", self.doc.name()));
                    ui.horizontal(|ui| {
                        if ui.button("Save").clicked() {
                            choice = Some(0);
                        }
                        if ui.button("Don't save").clicked() {
                            choice = Some(1);
                        }
                        if ui.button("Cancel").clicked() {
                            choice = Some(2);
                        }
                    });
                });
                match choice {
                    Some(0) => {
                        keep = false;
                        if self.doc.path.is_some() {
                            self.save();
                            if !self.doc.is_dirty() {
                                self.close_confirmed = true;
                                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                            }
                        } else {
                            self.save();
                            return;
                        }
                    }
                    Some(1) => {
                        keep = false;
                        let _ = std::fs::remove_file(self.recovery_file());
                        self.close_confirmed = true;
                        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                    }
                    Some(2) => keep = false,
                    _ => {}
                }
            }
            Dialog::Error(msg) => {
                modal(ctx, "error", |ui| {
                    ui.heading("Problem");
                    ui.label(msg.as_str());
                    if ui.button("OK").clicked() {
                        keep = false;
                    }
                });
            }
        }
        self.finish_dialog(dialog, keep);
    }

    fn finish_dialog(&mut self, dialog: Dialog, keep: bool) {
        // A dialog opened by the action just taken wins over the one that led to it.
        if keep && matches!(self.dialog, Dialog::None) {
            self.dialog = dialog;
        }
    }

    fn help_window(&mut self, ctx: &egui::Context) {
        let mut open = true;
        egui::Window::new("Keyboard shortcuts and gestures")
            .open(&mut open)
            .default_width(520.0)
            .show(ctx, |ui| {
                egui::Grid::new("help")
                    .num_columns(2)
                    .striped(true)
                    .show(ui, |ui| {
                        for (k, what) in SHORTCUTS {
                            ui.label(RichText::new(*k).monospace().strong());
                            ui.label(*what);
                            ui.end_row();
                        }
                    });
            });
        self.show_help = open;
    }
}

fn modal(ctx: &egui::Context, id: &str, content: impl FnOnce(&mut Ui)) {
    egui::Modal::new(egui::Id::unique(("kuchipaku-modal", id))).show(ctx, |ui| {
        ui.set_max_width(560.0);
        content(ui);
    });
}

fn interp_combo(ui: &mut Ui, interp: &mut Interp) {
    egui::ComboBox::from_id_salt("interp")
        .selected_text(match interp {
            Interp::Step => "Step",
            Interp::Linear => "Linear",
            Interp::Smooth => "Smooth",
        })
        .show_ui(ui, |ui| {
            ui.selectable_value(interp, Interp::Step, "Step");
            ui.selectable_value(interp, Interp::Linear, "Linear");
            ui.selectable_value(interp, Interp::Smooth, "Smooth");
        });
}

/// `m:ss.mmm`.
pub fn format_time(t: f64) -> String {
    let t = t.max(0.0);
    let m = (t / 60.0).floor();
    format!("{}:{:06.3}", m as u64, t - m * 60.0)
}

fn project_for_audio_checked(path: &Path, assets: Option<&Path>) -> Project {
    document::project_for_audio(path, assets)
}

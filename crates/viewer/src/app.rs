//! The viewer application: layout, shortcuts, dialogs, and the glue between the document, the
//! history, the timeline, playback and the face view.
//!
//! Layout (as in Blender's or Maya's animation layouts): menu bar and transport on top, the face
//! view in the middle, the inspector on the right, the timeline across the bottom and a status
//! bar under it.
//!
//! This file holds the window's state and the frame's layout; each part of the window is a room
//! of its own, an `impl ViewerApp` in `app/`:
//!
//! | room | holds |
//! |---|---|
//! | `bars` | the menu bar, the transport row, the status bar |
//! | `inspector` | the inspector panel and the key editor |
//! | `dialogs` | the modal dialogs and the help window |
//! | `files` | opening, saving, relinking, autosave and recovery |
//! | `editing` | every change to the document: one commit (undo snapshot, autosave, re-composition), keys, control points, the keyboard |
//! | `run` | what a harness around the window uses: loop the line, the clock, the face's frame count, close |
//!
//! The live take's panel and logic are `live_panel` and `live_mode`, beside this module.

use crate::autosave::Autosave;
use crate::control_mode::ControlMode;
use crate::document::{self, Document};
use crate::edit::{self, CurveId};
use crate::editor::{Applied, Editor};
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

mod bars;
mod dialogs;
mod editing;
mod files;
mod inspector;
mod run;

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

/// The viewer. [`ViewerApp::ui`] draws one frame; eframe and the kittest harness both call it.
pub struct ViewerApp {
    pub(crate) doc: Document,
    pub(crate) history: History<Project>,
    pub(crate) timeline: Timeline,
    pub(crate) playback: Playback,
    pub(crate) face_view: FaceView,
    /// Control-point mode (ΔM handles on the mouth).
    pub(crate) control: ControlMode,
    /// The window is cleared to the panel colour (`lib::run` sets this and eframe's clear
    /// colour together), so the panels need no fill of their own: on a software rasteriser a
    /// fill is a second coat of shading over most of the window.
    pub(crate) cleared_to_panel_fill: bool,
    /// Target weights at the playhead, as last drawn.
    pub(crate) weights: BTreeMap<String, f32>,
    /// Live mode: the take running, or the take that is the unsaved line.
    pub(crate) live: LiveMode,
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
            self.ensure_control_rig();
            let control = self.control.frame(&self.doc.project.scene, t);
            let face = self
                .doc
                .face
                .as_ref()
                .map(|f| (f, self.doc.face_generation));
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

    fn handle_close(&mut self, ctx: &egui::Context) {
        if ctx.input(|i| i.viewport().close_requested())
            && self.doc.is_dirty()
            && !self.close_confirmed
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.dialog = Dialog::Close;
        }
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
}

/// `m:ss.mmm`.
pub fn format_time(t: f64) -> String {
    let t = t.max(0.0);
    let m = (t / 60.0).floor();
    format!("{}:{:06.3}", m as u64, t - m * 60.0)
}

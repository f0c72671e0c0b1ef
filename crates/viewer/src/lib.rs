//! # kuchipaku-viewer
//!
//! The artist's tool: open a line of dialogue, hear it, watch the face, and shape the result with
//! keyed curves for the mouth gain γ(t) and the emotions β_j(t). Projects save atomically and
//! autosave to a recovery file, so a crash loses at most one autosave interval of work.
//!
//! ```no_run
//! // `kuchipaku viewer line.kuchipaku.json`
//! kuchipaku_viewer::run(kuchipaku_viewer::ViewerOptions {
//!     path: Some("line.kuchipaku.json".into()),
//!     exit_after: None,
//!     live: None,
//! })?;
//! # Ok::<(), kuchipaku_viewer::ViewerError>(())
//! ```
//!
//! The window is [`ViewerApp`]; tests drive the same type through `egui_kittest`.
//!
//! Live mode (`kuchipaku viewer --live`, the toolbar's Live toggle) records a take from a
//! microphone or a file played as if live: [`live`] runs the input and the streaming analyser on
//! a thread, [`live_mode`] grows the take in the document each frame, [`take`] turns it into a
//! track and a WAV, [`live_panel`] draws the toggle and the level meter.

mod app;
mod autosave;
pub mod control_mode;
pub mod document;
pub mod edit;
mod editor;
mod error;
pub mod export;
mod face_render;
pub mod face_view;
mod fonts;
pub mod history;
pub mod live;
pub mod live_mode;
mod live_panel;
pub mod playback;
pub mod project;
mod reanalysis;
mod recent;
mod smoke;
pub mod source;
mod spectrogram;
mod take;
mod theme;
pub mod timeline;
mod transcript_panel;
mod waveform;

pub use app::{AppConfig, ViewerApp};
pub use error::{Result, ViewerError};
pub use project::{PhonesFrom, Project, Settings};

use std::path::PathBuf;

/// How `kuchipaku viewer` starts.
#[derive(Debug, Clone, Default)]
pub struct ViewerOptions {
    /// A project (`.kuchipaku.json`) or an audio file; `None` opens the bundled sample.
    pub path: Option<PathBuf>,
    /// Quit after this many seconds of looped playback and print the frames per second achieved
    /// (`viewer: 612 frames in 10.0 s = 61.2 fps`): the smoke test and the fps measurement.
    /// With `live`, the seconds are those of the take heard.
    pub exit_after: Option<f64>,
    /// Start a live take from this input (`--live`: the default device; `--live-input FILE`).
    pub live: Option<live::LiveInput>,
}

/// Opens the viewer window and runs until it is closed.
///
/// Errors when no window can be opened (no display, no GPU adapter); never panics on user files.
pub fn run(opts: ViewerOptions) -> Result<()> {
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("kuchipaku")
            .with_inner_size([1280.0, 720.0])
            .with_min_inner_size([720.0, 420.0])
            .with_drag_and_drop(true),
        // Dithering adds noise math to every pixel egui draws; on a software rasteriser
        // (lavapipe) that is a measurable share of a frame, and the dark flat UI shows no banding.
        dithering: false,
        ..Default::default()
    };
    let ViewerOptions {
        path,
        exit_after,
        live,
    } = opts;
    eframe::run_native(
        "kuchipaku",
        native,
        Box::new(move |cc| {
            let config = AppConfig {
                path,
                config_dir: recent::config_dir(),
                playback: playback::Playback::with_default_device(),
                clock: Box::new(playback::SystemTime::default()),
            };
            let mut app = ViewerApp::new(config, cc.wgpu_render_state.as_ref());
            app.cleared_to_panel_fill = true;
            let smoke = exit_after.map(|after| smoke::Smoke::start(after, &mut app));
            if let Some(input) = live {
                app.start_live(input);
            }
            Ok(Box::new(Window { app, smoke }))
        }),
    )
    .map_err(ViewerError::Window)
}

/// eframe's view of the app, with the timing run when there is one.
struct Window {
    app: ViewerApp,
    smoke: Option<smoke::Smoke>,
}

impl eframe::App for Window {
    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        visuals.panel_fill.to_normalized_gamma_f32()
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.app.ui(ui);
        if let Some(s) = &mut self.smoke {
            s.after_frame(&mut self.app, ui.ctx());
        }
    }

    fn on_exit(&mut self) {
        self.app.on_exit();
    }
}

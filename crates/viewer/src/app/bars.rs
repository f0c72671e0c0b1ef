//! The menu bar, the transport row and the status bar.

use super::*;
use crate::theme;

impl ViewerApp {
    /// The status bar's frame rate, over the last second.
    pub(super) fn measure_fps(&mut self) {
        let now = self.clock.now();
        let (t0, n, _) = self.fps;
        if now - t0 >= 1.0 {
            self.fps = (now, 0, n as f64 / (now - t0));
        } else {
            self.fps.1 += 1;
        }
    }

    pub(super) fn menu_bar(&mut self, ui: &mut Ui) {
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
                            Err(why) => r.on_disabled_hover_text(why.to_string()),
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
                let label = |l: Option<&str>| l.map(str::to_owned);
                let (undo, redo) = (
                    label(self.history.undo_label()),
                    label(self.history.redo_label()),
                );
                if history_item(ui, "Undo", undo.as_deref(), "Ctrl+Z") {
                    self.undo();
                }
                if history_item(ui, "Redo", redo.as_deref(), "Ctrl+Y") {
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

    pub(super) fn transport(&mut self, ui: &mut Ui) {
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

    pub(super) fn status_bar(&mut self, ui: &mut Ui) {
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
                theme::ERROR
            } else {
                ui.visuals().text_color()
            };
            ui.label(RichText::new(msg).color(color));
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                ui.label(format!("{:.0} fps", self.fps.2));
                if let Some(note) = self.playback.output_note() {
                    ui.separator();
                    ui.label(RichText::new("silent clock").color(theme::WARNING))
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
                    ui.label(RichText::new("* unsaved").color(theme::UNSAVED))
                        .on_hover_text("Unsaved changes (autosaved to the recovery file)");
                } else {
                    ui.label("saved");
                }
            });
        });
    }
}

/// An Undo or Redo menu item: `verb` and the change it would undo or redo (disabled when there
/// is none). True when clicked.
fn history_item(ui: &mut egui::Ui, verb: &str, change: Option<&str>, shortcut: &str) -> bool {
    let text = change.map_or_else(|| verb.to_string(), |l| format!("{verb} {l}"));
    ui.add_enabled(
        change.is_some(),
        egui::Button::new(text).shortcut_text(shortcut),
    )
    .clicked()
}

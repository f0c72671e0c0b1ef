//! Modal dialogs (open, save as, export, relink, recovery, close, errors) and the help window.

use super::*;

impl ViewerApp {
    pub(super) fn dialogs(&mut self, ctx: &egui::Context) {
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
                    go = path_field(ui, path, "Save", &mut keep);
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
                    go = path_field(ui, path, "Export", &mut keep);
                });
                if let Some(p) = go {
                    keep = false;
                    match self.export(kind, &p) {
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
                    self.edit(format!("Relink {}", kind.label()), |project| {
                        project.set_input(kind, (!p.is_empty()).then(|| PathBuf::from(p)));
                    });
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

    pub(super) fn finish_dialog(&mut self, dialog: Dialog, keep: bool) {
        // A dialog opened by the action just taken wins over the one that led to it.
        if keep && matches!(self.dialog, Dialog::None) {
            self.dialog = dialog;
        }
    }

    pub(super) fn help_window(&mut self, ctx: &egui::Context) {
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

pub(super) fn modal(ctx: &egui::Context, id: &str, content: impl FnOnce(&mut Ui)) {
    egui::Modal::new(egui::Id::unique(("kuchipaku-modal", id))).show(ctx, |ui| {
        ui.set_max_width(560.0);
        content(ui);
    });
}

/// A path to type and `ok` / Cancel: the path when `ok` is pressed; Cancel clears `keep`.
fn path_field(ui: &mut Ui, path: &mut String, ok: &str, keep: &mut bool) -> Option<PathBuf> {
    ui.add(egui::TextEdit::singleline(path).desired_width(480.0));
    let mut go = None;
    ui.horizontal(|ui| {
        if ui.button(ok).clicked() {
            go = Some(PathBuf::from(path.trim()));
        }
        if ui.button("Cancel").clicked() {
            *keep = false;
        }
    });
    go
}

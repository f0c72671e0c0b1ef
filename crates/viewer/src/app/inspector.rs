//! The inspector on the right: the project's inputs, the transcript, the keys, curves and tweaks,
//! and the key editor.

use super::*;
use crate::theme;

impl ViewerApp {
    pub(super) fn inspector(&mut self, ui: &mut Ui) {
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
                                    RichText::new(format!("missing: {name}")).color(theme::ERROR),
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
                                self.add_curve(CurveId::Emotion(e));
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

    pub(super) fn key_editor(&mut self, ui: &mut Ui) {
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
}

pub(super) fn interp_combo(ui: &mut Ui, interp: &mut Interp) {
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

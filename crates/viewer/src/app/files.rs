//! Opening, saving, relinking and autosaving the line: everything that reads or writes the
//! document's files.

use super::*;

impl ViewerApp {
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

    pub(super) fn opened_message(&mut self) {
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

    pub(super) fn load_playback(&mut self) {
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

    pub(super) fn relink(&mut self, kind: InputKind, path: PathBuf) {
        self.edit(format!("Relink {}", kind.label()), |p| {
            p.set_input(kind, Some(path));
            if kind == InputKind::Alignment {
                p.phones_from = project::PhonesFrom::Alignment;
            }
        });
    }

    /// The file autosave writes to.
    pub fn recovery_file(&self) -> PathBuf {
        match &self.doc.path {
            Some(p) => project::recovery_path(p),
            None => self.config_dir.join("untitled.recovery.json"),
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

    pub(super) fn tick_autosave(&mut self, ctx: &egui::Context) {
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

    /// Exports the line as `kind` to `path`, seen from the face view's camera, with the
    /// control-point rig built first (ΔM is in every output): what the Export dialog runs.
    /// Returns the status line that says what was written.
    pub fn export(&mut self, kind: export::ExportKind, path: &Path) -> crate::Result<String> {
        self.ensure_control_rig();
        export::run(
            kind,
            &self.doc,
            path,
            self.render_state.as_ref(),
            self.face_view.camera,
            &self.control,
        )
    }

    /// Deletes the recovery file when the document is clean (on a normal exit).
    pub fn on_exit(&mut self) {
        self.keep_take_on_exit();
        if !self.doc.is_dirty() {
            let _ = std::fs::remove_file(self.recovery_file());
        }
    }
}

pub(super) fn project_for_audio_checked(path: &Path, assets: Option<&Path>) -> Project {
    document::project_for_audio(path, assets)
}

//! Changes to the document: one commit (undo snapshot + autosave + re-composition) for every edit,
//! the keyboard, keys, control points and target tweaks.

use super::*;

impl ViewerApp {
    /// The document and its history, for one action ([`Editor`]).
    pub(crate) fn editor(&mut self) -> Editor<'_> {
        Editor::new(&mut self.doc, &mut self.history)
    }

    /// Records an edit whose previous state was `before` (nothing if nothing changed).
    pub fn commit(&mut self, label: impl Into<String>, before: Project) {
        let label = label.into();
        let applied = self.editor().commit(&label, before);
        self.recorded(label, applied);
    }

    /// Changes the project with `change` and records it as one undo step.
    pub fn edit(&mut self, label: impl Into<String>, change: impl FnOnce(&mut Project)) {
        let label = label.into();
        let applied = self.editor().edit(&label, change);
        self.recorded(label, applied);
    }

    /// After a change was recorded (`Some`): the views follow and the status bar names it.
    fn recorded(&mut self, label: String, applied: Option<Applied>) {
        if let Some(applied) = applied {
            self.follow(applied);
            self.info(label);
        }
    }

    pub(super) fn commit_scene(&mut self, label: String, before: Scene) {
        let mut p = self.doc.project.clone();
        p.scene = before;
        self.commit(label, p);
    }

    /// The views and playback follow a change the editor applied.
    fn follow(&mut self, applied: Applied) {
        if applied.inputs_reloaded {
            self.control.invalidate();
            self.load_playback();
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
        if let Some((l, applied)) = self.editor().undo() {
            self.follow(applied);
            self.info(format!("Undid {l}"));
        }
    }

    pub fn redo(&mut self) {
        if let Some((l, applied)) = self.editor().redo() {
            self.follow(applied);
            self.info(format!("Redid {l}"));
        }
    }

    pub(super) fn handle_keys(&mut self, ctx: &egui::Context) {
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
    pub(super) fn drag_control_point(&mut self, d: crate::face_view::PointDrag, t: f64) {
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
        self.add_curve(CurveId::Target(name.to_string()));
    }

    /// Adds the curve `id` (constant 0: an emotion's β or a target's ΔM) as one edit and makes
    /// it the active curve; nothing when the scene has it already.
    pub fn add_curve(&mut self, id: CurveId) {
        if edit::curve(&self.doc.project.scene, &id).is_some() {
            return;
        }
        self.edit(format!("Add {}", id.label()), |p| {
            edit::curve_mut(&mut p.scene, &id);
        });
        self.timeline.active = id;
    }

    /// Builds (or keeps) the control-point rig for the current face, mapping and scene.
    pub(super) fn ensure_control_rig(&mut self) {
        let face = self
            .doc
            .face
            .as_ref()
            .map(|f| (f, self.doc.face_generation));
        self.control
            .ensure(face, self.doc.mapping.as_ref(), &self.doc.project.scene);
    }

    /// Turns control-point mode on or off.
    pub fn set_control_mode(&mut self, on: bool) {
        self.control.enabled = on;
        if on {
            self.ensure_control_rig();
            match &self.control.error {
                Some(e) => self.status = (e.clone(), true),
                None => self.info("Control points: drag one to key its offset at the playhead"),
            }
        }
    }

    /// Numeric entry changes a value every frame of a drag: one undo step for the whole drag.
    pub(crate) fn commit_merged(&mut self, label: &str, before: Project, pointer_held: bool) {
        if let Some((applied, new_step)) = self.editor().commit_merged(label, before, pointer_held)
        {
            self.follow(applied);
            if new_step {
                self.info(label);
            }
        }
    }
}

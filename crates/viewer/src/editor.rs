//! Document actions without egui: every change to the project is recorded for undo, and the
//! document follows it (inputs reloaded when a path changed, the analysis restarted when a
//! setting it depends on did). The app applies what an [`Applied`] reports to playback and the
//! views; tests drive an [`Editor`] directly.

use crate::document::Document;
use crate::history::History;
use crate::project::Project;

/// The open document and its undo history, borrowed together for one action.
pub struct Editor<'a> {
    pub doc: &'a mut Document,
    pub history: &'a mut History<Project>,
}

/// What a recorded, undone or redone change did to the document.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Applied {
    /// An input's path changed and the document loaded its inputs again (the app reloads the
    /// audio it plays and the face's rig).
    pub inputs_reloaded: bool,
}

impl<'a> Editor<'a> {
    pub fn new(doc: &'a mut Document, history: &'a mut History<Project>) -> Self {
        Self { doc, history }
    }

    /// Records the change from `before` to the current project as one undo step labelled
    /// `label`. `None`, and nothing recorded, when the project is as it was.
    pub fn commit(&mut self, label: &str, before: Project) -> Option<Applied> {
        self.history
            .record_if_changed(label, before, &self.doc.project)
            .then(|| self.follow())
    }

    /// Changes the project with `change` and records it as one undo step.
    pub fn edit(&mut self, label: &str, change: impl FnOnce(&mut Project)) -> Option<Applied> {
        let before = self.doc.project.clone();
        change(&mut self.doc.project);
        self.commit(label, before)
    }

    /// [`Self::commit`] for a value dragged frame by frame: while the pointer is held and the
    /// last undo step is this same change, the step grows instead of a new one per frame.
    /// Returns what it did and whether it made a new undo step.
    pub fn commit_merged(
        &mut self,
        label: &str,
        before: Project,
        pointer_held: bool,
    ) -> Option<(Applied, bool)> {
        if pointer_held && self.history.undo_label() == Some(label) {
            return Some((self.follow(), false));
        }
        self.commit(label, before).map(|applied| (applied, true))
    }

    /// Undoes the latest change: its label and what it did.
    pub fn undo(&mut self) -> Option<(String, Applied)> {
        let label = self.history.undo(&mut self.doc.project)?;
        Some((label, self.follow()))
    }

    /// Redoes the latest undone change: its label and what it did.
    pub fn redo(&mut self) -> Option<(String, Applied)> {
        let label = self.history.redo(&mut self.doc.project)?;
        Some((label, self.follow()))
    }

    /// The document follows its project: inputs reloaded when their paths changed, else the
    /// analysis restarted in the background when what it depends on changed.
    pub fn follow(&mut self) -> Applied {
        let inputs_reloaded = self.doc.sync_inputs();
        if !inputs_reloaded && self.doc.needs_analysis() {
            self.doc.reanalyze_in_background();
        }
        Applied { inputs_reloaded }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::project::Project;
    use kuchipaku_morph::{Interp, Key};

    fn key(t: f64, value: f32) -> Key {
        Key {
            t,
            value,
            interp: Interp::Linear,
        }
    }

    #[test]
    fn an_edit_is_one_undo_step_and_nothing_is_recorded_for_no_change() {
        let mut doc = Document::new(Project::default(), None);
        let mut history = History::default();
        let mut ed = Editor::new(&mut doc, &mut history);
        assert_eq!(ed.edit("Nothing", |_| {}), None);
        assert!(!ed.history.can_undo());

        let applied = ed.edit("Add key", |p| p.scene.gamma.keys.push(key(0.5, 0.8)));
        assert_eq!(
            applied,
            Some(Applied {
                inputs_reloaded: false
            })
        );
        assert!(ed.doc.is_dirty());
        assert_eq!(ed.history.undo_label(), Some("Add key"));

        let (label, _) = ed.undo().expect("undo");
        assert_eq!(label, "Add key");
        assert!(ed.doc.project.scene.gamma.keys.is_empty() && !ed.doc.is_dirty());
        let (label, _) = ed.redo().expect("redo");
        assert_eq!(label, "Add key");
        assert_eq!(ed.doc.project.scene.gamma.keys, [key(0.5, 0.8)]);
        assert!(ed.redo().is_none());
    }

    #[test]
    fn a_drag_is_one_step_however_many_frames_it_lasts() {
        let mut doc = Document::new(Project::default(), None);
        let mut history = History::default();
        let mut ed = Editor::new(&mut doc, &mut history);
        for frame in 0..10 {
            let before = ed.doc.project.clone();
            ed.doc.project.settings.speed = 1.0 + 0.05 * f64::from(frame + 1);
            let new_step = ed.commit_merged("Speed", before, true).map(|(_, n)| n);
            assert_eq!(new_step, Some(frame == 0), "frame {frame}");
        }
        // The pointer is let go: the next drag is a step of its own.
        let before = ed.doc.project.clone();
        ed.doc.project.settings.speed = 0.5;
        ed.commit_merged("Speed", before, false);
        ed.undo().expect("the second drag");
        assert!((ed.doc.project.settings.speed - 1.5).abs() < 1e-9);
        ed.undo().expect("the first drag");
        assert!((ed.doc.project.settings.speed - 1.0).abs() < 1e-9);
        assert!(ed.undo().is_none());
    }

    #[test]
    fn a_changed_input_path_reloads_the_inputs_and_undo_reloads_them_back() {
        let mut doc = Document::new(Project::default(), None);
        let initial = doc.problems.clone();
        let mut history = History::default();
        let mut ed = Editor::new(&mut doc, &mut history);
        let missing = std::path::PathBuf::from("no-such-line.wav");
        let applied = ed.edit("Relink audio", |p| p.audio = Some(missing.clone()));
        assert_eq!(
            applied,
            Some(Applied {
                inputs_reloaded: true
            })
        );
        // The document tried to load it and says why it could not.
        assert!(
            ed.doc
                .problems
                .iter()
                .any(|(_, m)| m.contains("no-such-line")),
            "{:?}",
            ed.doc.problems
        );
        let (_, applied) = ed.undo().expect("undo");
        assert!(applied.inputs_reloaded);
        assert_eq!(ed.doc.problems, initial);
    }
}

//! What the window that runs the app offers a harness around it (`smoke`, the fps run, the
//! tests): read-only views of its state, the playhead, loop the line, read the clock and the
//! face's frame count, close without asking.

use super::*;

impl ViewerApp {
    // What the window shows, read-only: the app's tests and tools read its state through these
    // and change it through the actions (`open`, `edit`, `seek`, `undo`, `start_live` …), the
    // way the window's own controls do.

    /// The open line: its project, audio, track, phones and face.
    pub fn document(&self) -> &Document {
        &self.doc
    }

    /// The document for a change outside the undo history and without a commit: what a tool
    /// or test uses to put the document in a state no control makes (a damaged track, say).
    pub fn document_mut(&mut self) -> &mut Document {
        &mut self.doc
    }

    /// The undo history.
    pub fn history(&self) -> &History<Project> {
        &self.history
    }

    /// The curve lanes: the active curve, the selection, and where things are drawn.
    pub fn timeline(&self) -> &Timeline {
        &self.timeline
    }

    /// The audio clock and transport.
    pub fn playback(&self) -> &Playback {
        &self.playback
    }

    /// Where the playhead is now, in seconds (the audio clock while playing).
    pub fn playhead(&mut self) -> f64 {
        self.playback.position()
    }

    /// Moves the playhead to `t` seconds.
    pub fn seek(&mut self, t: f64) {
        self.playback.seek(t);
    }

    /// The face's camera and the control points' positions on screen.
    pub fn face_view(&self) -> &FaceView {
        &self.face_view
    }

    /// Control-point mode (ΔM handles on the mouth).
    pub fn control(&self) -> &ControlMode {
        &self.control
    }

    /// Live mode: the take running, or the take that is the unsaved line.
    pub fn live(&self) -> &LiveMode {
        &self.live
    }

    /// The input the toolbar's Live toggle records from.
    pub fn set_live_input(&mut self, input: crate::live::LiveInput) {
        self.live.input = input;
    }

    /// Target weights at the playhead, as last drawn.
    pub fn weights(&self) -> &BTreeMap<String, f32> {
        &self.weights
    }

    /// Plays the whole line in a loop, with no dialog open: what a timing run measures.
    pub fn play_looped(&mut self) {
        let d = self.doc.duration();
        self.playback.set_loop(Some((0.0, d)));
        self.playback.play();
        self.dialog = Dialog::None;
    }

    /// The app's clock (seconds).
    pub fn now(&self) -> f64 {
        self.clock.now()
    }

    /// Frames the GPU face has rendered, and its last error.
    pub fn face_status(&self) -> (u64, Option<String>) {
        self.face_view
            .status
            .lock()
            .map(|s| (s.frames, s.error.clone()))
            .unwrap_or((0, None))
    }

    /// Closes the window without the unsaved-changes question.
    pub fn close_without_asking(&mut self, ctx: &egui::Context) {
        self.close_confirmed = true;
        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
    }
}

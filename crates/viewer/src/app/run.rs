//! What the window that runs the app offers a harness around it (`smoke`, the fps run): loop
//! the line, read the clock and the face's frame count, close without asking.

use super::*;

impl ViewerApp {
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

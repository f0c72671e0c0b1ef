//! Autosave: unsaved edits go to the recovery file within one interval.

use crate::project::Project;

/// Decides when the recovery file is due. Times are seconds on any monotonic clock.
#[derive(Debug, Clone)]
pub struct Autosave {
    pub interval: f64,
    last_write: Option<f64>,
    written: Option<Project>,
}

impl Autosave {
    pub fn new(interval: f64) -> Self {
        Self {
            interval: if interval.is_finite() && interval > 0.0 {
                interval
            } else {
                5.0
            },
            last_write: None,
            written: None,
        }
    }

    /// True when `project` has edits that neither the saved file nor the recovery file holds
    /// and the last recovery write is at least one interval old.
    ///
    /// So an edit reaches the disk at most one interval after it was made: right away when the
    /// recovery file is older than that, otherwise when the interval since the last write ends.
    pub fn due(&self, now: f64, project: &Project, saved: &Project) -> bool {
        project != saved
            && self.written.as_ref() != Some(project)
            && self.last_write.is_none_or(|t| now - t >= self.interval)
    }

    /// Seconds until [`due`](Self::due) may turn true (for scheduling a repaint).
    pub fn wait(&self, now: f64) -> f64 {
        self.last_write
            .map_or(0.0, |t| (t + self.interval - now).max(0.0))
    }

    /// Notes that `project` was written to the recovery file at `now`.
    pub fn wrote(&mut self, now: f64, project: &Project) {
        self.last_write = Some(now);
        self.written = Some(project.clone());
    }

    /// Forgets the recovery state (after a save, or when a new document opens).
    pub fn reset(&mut self) {
        self.written = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kuchipaku_morph::{Interp, Key};

    fn edited(v: f32) -> Project {
        let mut p = Project::default();
        p.scene.gamma.insert(Key {
            t: 0.5,
            value: v,
            interp: Interp::Linear,
        });
        p
    }

    #[test]
    fn an_edit_is_written_within_one_interval() {
        let saved = Project::default();
        let mut a = Autosave::new(5.0);
        assert!(!a.due(0.0, &saved, &saved), "nothing to save");
        // First edit: the recovery file is due at once.
        let p1 = edited(1.0);
        assert!(a.due(0.1, &p1, &saved));
        a.wrote(0.1, &p1);
        assert!(!a.due(0.2, &p1, &saved), "already written");
        // An edit right after a write waits for the interval, never longer.
        let p2 = edited(2.0);
        assert!(!a.due(0.3, &p2, &saved));
        assert!((a.wait(0.3) - 4.8).abs() < 1e-9);
        let mut t = 0.3;
        while !a.due(t, &p2, &saved) {
            t += 0.01;
        }
        assert!(t - 0.3 <= 5.0 + 1e-6, "written {t} s after the edit");
        // A project equal to the saved one is never written.
        a.reset();
        assert!(!a.due(100.0, &saved, &saved));
    }
}

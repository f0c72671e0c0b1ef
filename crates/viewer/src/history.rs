//! Undo and redo: every edit stores the state it replaced.
//!
//! The viewer's editable state (a [`Project`](crate::project::Project)) is small — a few curves
//! of keys and some paths — so whole snapshots are simpler and safer than inverse operations:
//! an edit cannot forget to record part of what it changed.

/// An undo stack of snapshots of `T`, each with a label for the menu ("Undo Move key").
#[derive(Debug, Clone)]
pub struct History<T> {
    undo: Vec<(String, T)>,
    redo: Vec<(String, T)>,
    limit: usize,
}

impl<T: Clone + PartialEq> Default for History<T> {
    fn default() -> Self {
        Self::new(500)
    }
}

impl<T: Clone + PartialEq> History<T> {
    /// A history remembering at most `limit` edits (the oldest are dropped).
    pub fn new(limit: usize) -> Self {
        Self {
            undo: Vec::new(),
            redo: Vec::new(),
            limit: limit.max(1),
        }
    }

    /// Records that an edit labelled `label` is about to replace `before`. Clears redo.
    pub fn record(&mut self, label: impl Into<String>, before: T) {
        self.undo.push((label.into(), before));
        if self.undo.len() > self.limit {
            self.undo.remove(0);
        }
        self.redo.clear();
    }

    /// Records only when the edit changed something: `before` versus `after`.
    pub fn record_if_changed(&mut self, label: impl Into<String>, before: T, after: &T) -> bool {
        if &before == after {
            return false;
        }
        self.record(label, before);
        true
    }

    /// Undoes the latest edit: `current` becomes the state before it. Returns the edit's label.
    pub fn undo(&mut self, current: &mut T) -> Option<String> {
        let (label, before) = self.undo.pop()?;
        let after = std::mem::replace(current, before);
        self.redo.push((label.clone(), after));
        Some(label)
    }

    /// Redoes the latest undone edit. Returns its label.
    pub fn redo(&mut self, current: &mut T) -> Option<String> {
        let (label, after) = self.redo.pop()?;
        let before = std::mem::replace(current, after);
        self.undo.push((label.clone(), before));
        Some(label)
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Label of the edit [`undo`](Self::undo) would revert.
    pub fn undo_label(&self) -> Option<&str> {
        self.undo.last().map(|(l, _)| l.as_str())
    }

    /// Label of the edit [`redo`](Self::redo) would reapply.
    pub fn redo_label(&self) -> Option<&str> {
        self.redo.last().map(|(l, _)| l.as_str())
    }

    /// Forgets everything (a new document was opened).
    pub fn clear(&mut self) {
        self.undo.clear();
        self.redo.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undo_redo_walks_back_and_forth() {
        let mut h = History::default();
        let mut s = vec![1];
        for v in 2..=4 {
            h.record(format!("add {v}"), s.clone());
            s.push(v);
        }
        assert_eq!(h.undo(&mut s).as_deref(), Some("add 4"));
        assert_eq!(s, [1, 2, 3]);
        assert_eq!(h.undo(&mut s).as_deref(), Some("add 3"));
        assert_eq!(h.redo(&mut s).as_deref(), Some("add 3"));
        assert_eq!(s, [1, 2, 3]);
        assert_eq!(h.redo_label(), Some("add 4"));
        // A new edit drops the redo branch.
        h.record("add 9", s.clone());
        s.push(9);
        assert!(!h.can_redo());
        assert_eq!(h.undo(&mut s).as_deref(), Some("add 9"));
        assert_eq!(h.undo(&mut s).as_deref(), Some("add 3"));
        assert_eq!(h.undo(&mut s).as_deref(), Some("add 2"));
        assert_eq!(h.undo(&mut s), None);
        assert_eq!(s, [1]);
    }

    #[test]
    fn limit_drops_oldest_and_unchanged_edits_are_not_recorded() {
        let mut h = History::new(2);
        let mut s = 0;
        for v in 1..=3 {
            h.record("set", s);
            s = v;
        }
        assert!(h.undo(&mut s).is_some());
        assert!(h.undo(&mut s).is_some());
        assert!(h.undo(&mut s).is_none());
        assert_eq!(s, 1);
        assert!(!h.record_if_changed("noop", 1, &1));
        assert!(h.record_if_changed("set", 1, &2));
        assert_eq!(h.undo_label(), Some("set"));
    }
}

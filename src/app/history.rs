//! Undo / redo as a stack of snapshots of the edited value.
//!
//! Every edit pushes the value it replaced. Continuous edits (dragging an object, a slider)
//! share a merge key: while a group is open, further edits with the same key replace nothing
//! on the stack, so one drag is one undo step.

/// One undoable step: the value before the edit and a short description ("Move bed").
#[derive(Debug, Clone)]
struct Step<T> {
    label: String,
    before: T,
}

/// Snapshot history over values of type `T`.
#[derive(Debug, Clone)]
pub struct History<T> {
    undo: Vec<Step<T>>,
    redo: Vec<Step<T>>,
    /// Merge key of the open group, if any (the last pushed step belongs to it).
    open_group: Option<String>,
    limit: usize,
}

impl<T: Clone> Default for History<T> {
    fn default() -> Self {
        Self::new(200)
    }
}

impl<T: Clone> History<T> {
    /// A history keeping at most `limit` undo steps (the oldest are dropped).
    pub fn new(limit: usize) -> Self {
        History {
            undo: Vec::new(),
            redo: Vec::new(),
            open_group: None,
            limit: limit.max(1),
        }
    }

    /// Records that `before` was replaced by an edit described by `label`. With a `merge`
    /// key equal to the open group's, the step joins the previous one (nothing is pushed).
    pub fn record(&mut self, label: &str, before: T, merge: Option<&str>) {
        self.redo.clear();
        if let (Some(key), Some(open)) = (merge, &self.open_group)
            && key == open
            && !self.undo.is_empty()
        {
            return;
        }
        self.undo.push(Step {
            label: label.to_string(),
            before,
        });
        if self.undo.len() > self.limit {
            self.undo.remove(0);
        }
        self.open_group = merge.map(str::to_string);
    }

    /// Closes the open merge group (call when the pointer is released or focus moves).
    pub fn end_group(&mut self) {
        self.open_group = None;
    }

    /// Undoes the last step: returns the value to restore, taking `current` for redo.
    pub fn undo(&mut self, current: T) -> Option<(T, String)> {
        self.open_group = None;
        let step = self.undo.pop()?;
        self.redo.push(Step {
            label: step.label.clone(),
            before: current,
        });
        Some((step.before, step.label))
    }

    /// Redoes the last undone step: returns the value to restore, taking `current` for undo.
    pub fn redo(&mut self, current: T) -> Option<(T, String)> {
        self.open_group = None;
        let step = self.redo.pop()?;
        self.undo.push(Step {
            label: step.label.clone(),
            before: current,
        });
        Some((step.before, step.label))
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Label of the step `undo` would revert.
    pub fn undo_label(&self) -> Option<&str> {
        self.undo.last().map(|s| s.label.as_str())
    }

    pub fn redo_label(&self) -> Option<&str> {
        self.redo.last().map(|s| s.label.as_str())
    }

    pub fn undo_len(&self) -> usize {
        self.undo.len()
    }

    pub fn clear(&mut self) {
        self.undo.clear();
        self.redo.clear();
        self.open_group = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undo_redo_round_trip() {
        let mut h = History::new(10);
        let mut v = 1;
        h.record("set 2", v, None);
        v = 2;
        h.record("set 3", v, None);
        v = 3;
        let (back, label) = h.undo(v).unwrap();
        assert_eq!((back, label.as_str()), (2, "set 3"));
        v = back;
        let (back, _) = h.undo(v).unwrap();
        assert_eq!(back, 1);
        v = back;
        assert!(h.undo(v).is_none());
        let (fwd, _) = h.redo(v).unwrap();
        assert_eq!(fwd, 2);
        v = fwd;
        let (fwd, _) = h.redo(v).unwrap();
        assert_eq!(fwd, 3);
        assert!(!h.can_redo());
    }

    #[test]
    fn merged_edits_are_one_step_and_new_edits_clear_redo() {
        let mut h = History::new(10);
        for before in 0..5 {
            h.record("drag", before, Some("drag bed"));
        }
        assert_eq!(h.undo_len(), 1);
        h.end_group();
        h.record("drag", 5, Some("drag bed"));
        assert_eq!(h.undo_len(), 2);
        let (v, _) = h.undo(6).unwrap();
        assert_eq!(v, 5);
        assert!(h.can_redo());
        h.record("other", 5, None);
        assert!(!h.can_redo());
        // The first group restored its very first value.
        let (_, _) = h.undo(7).unwrap();
        let (v, _) = h.undo(5).unwrap();
        assert_eq!(v, 0);
    }

    #[test]
    fn limit_drops_the_oldest() {
        let mut h = History::new(3);
        for i in 0..5 {
            h.record("x", i, None);
        }
        assert_eq!(h.undo_len(), 3);
        let mut v = 5;
        while let Some((b, _)) = h.undo(v) {
            v = b;
        }
        assert_eq!(v, 2);
    }
}

//! Undo and redo: one entry per user action, each holding the scene file the action left and
//! the selection before and after it. Undo restores the entry before, with the selection the
//! user had when the action began; redo restores the selection the action left. A new action
//! drops the redo tail.
//!
//! Entries are whole scene files (RON text), not diffs: a scene refers to its models by path
//! and stores only what differs from them, so an entry is small, and restoring one is the same
//! code path as opening a file, which the scene-file tests already hold byte-identical.

use std::sync::Arc;

/// One state of the document.
#[derive(Clone, Debug, PartialEq)]
pub struct HistoryEntry {
    /// What the action was ("Move Cube"), for the Edit menu and the History panel.
    pub label: String,
    /// The scene file after the action.
    pub snapshot: Arc<str>,
    /// Entity ids selected after the action.
    pub selection: Vec<u64>,
    /// Entity ids selected when the action began.
    pub selection_before: Vec<u64>,
}

/// The list of states and where the document is in it.
#[derive(Clone, Debug)]
pub struct History {
    entries: Vec<HistoryEntry>,
    current: usize,
    /// At most this many entries are kept; the oldest go first.
    limit: usize,
}

impl History {
    /// A history whose first state is `snapshot` (the file as opened).
    pub fn new(snapshot: Arc<str>, selection: Vec<u64>) -> Self {
        let first = HistoryEntry { label: "Open".into(), snapshot, selection_before: selection.clone(), selection };
        Self { entries: vec![first], current: 0, limit: 500 }
    }

    pub fn current(&self) -> &HistoryEntry {
        &self.entries[self.current]
    }

    pub fn current_index(&self) -> usize {
        self.current
    }

    pub fn entries(&self) -> &[HistoryEntry] {
        &self.entries
    }

    /// Records a new state after the current one, dropping anything that could be redone.
    /// Returns false (and records nothing) when the state is the current one: an action that
    /// changed nothing is not a step.
    pub fn push(&mut self, label: String, snapshot: Arc<str>, selection_before: Vec<u64>, selection: Vec<u64>) -> bool {
        if *snapshot == *self.current().snapshot {
            self.entries[self.current].selection = selection;
            return false;
        }
        self.entries.truncate(self.current + 1);
        self.entries.push(HistoryEntry { label, snapshot, selection, selection_before });
        if self.entries.len() > self.limit {
            self.entries.remove(0);
        }
        self.current = self.entries.len() - 1;
        true
    }

    /// The entry undo would go back to, if any.
    pub fn can_undo(&self) -> bool {
        self.current > 0
    }

    pub fn can_redo(&self) -> bool {
        self.current + 1 < self.entries.len()
    }

    /// The label of the action undo would revert.
    pub fn undo_label(&self) -> Option<&str> {
        self.can_undo().then(|| self.entries[self.current].label.as_str())
    }

    pub fn redo_label(&self) -> Option<&str> {
        self.can_redo().then(|| self.entries[self.current + 1].label.as_str())
    }

    /// Moves to entry `index`; returns its scene and the selection to restore (going back: the
    /// one the next action began with; going forward: the one the action left), or `None` when
    /// out of range or already there.
    pub fn jump(&mut self, index: usize) -> Option<(Arc<str>, Vec<u64>)> {
        if index >= self.entries.len() || index == self.current {
            return None;
        }
        let back = index < self.current;
        self.current = index;
        let selection =
            if back { self.entries[index + 1].selection_before.clone() } else { self.entries[index].selection.clone() };
        Some((self.entries[index].snapshot.clone(), selection))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(s: &str) -> Arc<str> {
        s.into()
    }

    #[test]
    fn undo_redo_and_a_new_action_drops_the_redo_tail() {
        let mut history = History::new(text("a"), vec![]);
        assert!(!history.can_undo());
        assert!(history.push("one".into(), text("b"), vec![], vec![1]));
        assert!(history.push("two".into(), text("c"), vec![1, 5], vec![2]));
        assert!(!history.push("nothing".into(), text("c"), vec![2], vec![3]), "an unchanged state is not a step");
        assert_eq!(history.undo_label(), Some("two"));
        // Undo "two": its scene before, and the selection "two" began with.
        assert_eq!(history.jump(1).unwrap(), (text("b"), vec![1, 5]));
        assert_eq!(history.redo_label(), Some("two"));
        // Redo "two": the selection it left (as last updated).
        assert_eq!(history.jump(2).unwrap(), (text("c"), vec![3]));
        history.jump(1);
        assert!(history.push("three".into(), text("d"), vec![], vec![]));
        assert!(!history.can_redo());
        let labels: Vec<&str> = history.entries().iter().map(|e| e.label.as_str()).collect();
        assert_eq!(labels, ["Open", "one", "three"]);
        assert_eq!(history.jump(0).unwrap().0, text("a"));
        assert!(history.jump(7).is_none());
    }
}

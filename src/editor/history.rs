//! Undo and redo: one step per user action, each holding the ops the action applied and their
//! inverses (see [`super::edit`]), never a copy of the scene. Undo applies a step's inverse to
//! the live world, redo its ops, so both cost what the step changed. Each step also keeps the
//! selection before and after it: undo restores the selection the user had when the action
//! began, redo the one it left. A new action drops the redo tail.

use super::edit_ops::Op;

/// One user action.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// What the action was ("Move Cube"), for the Edit menu and the History panel.
    pub label: String,
    /// The ops the action applied, in order.
    pub(crate) forward: Vec<Op>,
    /// The ops that undo it, in the order they are applied.
    pub(crate) inverse: Vec<Op>,
    /// Entity ids selected when the action began.
    pub selection_before: Vec<u64>,
    /// Entity ids selected after the action.
    pub selection_after: Vec<u64>,
    /// Names the state after this step, for telling whether the document is as saved.
    serial: u64,
}

impl Step {
    /// Heap bytes the step holds, its own size included.
    pub fn heap_bytes(&self) -> usize {
        size_of::<Self>()
            + self.label.capacity()
            + self.forward.iter().chain(&self.inverse).map(Op::heap_bytes).sum::<usize>()
            + (self.selection_before.capacity() + self.selection_after.capacity()) * size_of::<u64>()
    }
}

/// The steps and where the document is among them.
#[derive(Clone, Debug)]
pub struct History {
    steps: Vec<Step>,
    /// Steps applied: `steps[..applied]` are done, the rest can be redone.
    applied: usize,
    /// The state before the first kept step (the file as opened, or after steps dropped for room).
    base_serial: u64,
    next_serial: u64,
    /// At most this many steps are kept; the oldest go first.
    pub limit_steps: usize,
    /// At most about this many bytes of steps are kept; the oldest go first.
    pub limit_bytes: usize,
    bytes: usize,
}

impl Default for History {
    fn default() -> Self {
        Self::new()
    }
}

impl History {
    pub fn new() -> Self {
        Self {
            steps: Vec::new(),
            applied: 0,
            base_serial: 0,
            next_serial: 1,
            limit_steps: 10_000,
            limit_bytes: 256 << 20,
            bytes: 0,
        }
    }

    /// Names the current state: equal serials are the same state of the document.
    pub fn serial(&self) -> u64 {
        if self.applied == 0 { self.base_serial } else { self.steps[self.applied - 1].serial }
    }

    /// The index of the current state in [`History::labels`] (0: as opened).
    pub fn current_index(&self) -> usize {
        self.applied
    }

    /// "Open", then each step's label.
    pub fn labels(&self) -> impl Iterator<Item = &str> {
        std::iter::once("Open").chain(self.steps.iter().map(|s| s.label.as_str()))
    }

    /// Number of states ("Open" and every step).
    pub fn len(&self) -> usize {
        self.steps.len() + 1
    }

    pub fn is_empty(&self) -> bool {
        false
    }

    /// Heap bytes of every step kept.
    pub fn heap_bytes(&self) -> usize {
        self.bytes
    }

    /// Records a step after the current state, dropping anything that could be redone.
    pub fn push(&mut self, label: String, forward: Vec<Op>, inverse: Vec<Op>, before: Vec<u64>, after: Vec<u64>) {
        for dropped in self.steps.drain(self.applied..) {
            self.bytes -= dropped.heap_bytes();
        }
        let step = Step {
            label,
            forward,
            inverse,
            selection_before: before,
            selection_after: after,
            serial: self.next_serial,
        };
        self.next_serial += 1;
        self.bytes += step.heap_bytes();
        self.steps.push(step);
        while self.steps.len() > self.limit_steps || (self.bytes > self.limit_bytes && self.steps.len() > 1) {
            let oldest = self.steps.remove(0);
            self.bytes -= oldest.heap_bytes();
            self.base_serial = oldest.serial;
        }
        self.applied = self.steps.len();
    }

    /// Updates the selection the current step left (a selection change after it).
    pub fn set_selection_after(&mut self, selection: &[u64]) {
        if self.applied > 0 {
            selection.clone_into(&mut self.steps[self.applied - 1].selection_after);
        }
    }

    pub fn can_undo(&self) -> bool {
        self.applied > 0
    }

    pub fn can_redo(&self) -> bool {
        self.applied < self.steps.len()
    }

    /// The label of the action undo would revert.
    pub fn undo_label(&self) -> Option<&str> {
        self.can_undo().then(|| self.steps[self.applied - 1].label.as_str())
    }

    pub fn redo_label(&self) -> Option<&str> {
        self.can_redo().then(|| self.steps[self.applied].label.as_str())
    }

    /// The step undo would revert, moving back over it.
    pub(crate) fn step_back(&mut self) -> Option<&Step> {
        self.applied = self.applied.checked_sub(1)?;
        Some(&self.steps[self.applied])
    }

    /// The step redo would apply, moving forward over it.
    pub(crate) fn step_forward(&mut self) -> Option<&Step> {
        let step = self.steps.get(self.applied)?;
        self.applied += 1;
        Some(step)
    }

    /// Moves the current state back by one without applying anything (a step whose undo failed).
    pub(crate) fn unstep_forward(&mut self) {
        self.applied -= 1;
    }

    pub(crate) fn unstep_back(&mut self) {
        self.applied += 1;
    }

    /// Adds `forward` and `inverse` to the current step, renamed `label`: the step and what
    /// follows it are one action (a duplicate moved into place with the mouse). The step names a
    /// new state. Returns `false`, changing nothing, when there is no current step.
    pub(crate) fn amend_current(&mut self, label: String, forward: Vec<Op>, inverse: Vec<Op>, after: Vec<u64>) -> bool {
        let Some(step) = self.applied.checked_sub(1).and_then(|at| self.steps.get_mut(at)) else { return false };
        self.bytes -= step.heap_bytes();
        step.label = label;
        step.forward.extend(forward);
        // The later ops are undone first.
        let mut inverse = inverse;
        inverse.append(&mut step.inverse);
        step.inverse = inverse;
        step.selection_after = after;
        step.serial = self.next_serial;
        self.next_serial += 1;
        self.bytes += step.heap_bytes();
        true
    }

    /// Forgets the steps that could be redone (an action undone because it was cancelled).
    pub(crate) fn drop_redo_tail(&mut self) {
        for dropped in self.steps.drain(self.applied..) {
            self.bytes -= dropped.heap_bytes();
        }
    }

    /// Every op kept, for rewriting the paths they hold (Save as into another folder).
    pub(crate) fn ops_mut(&mut self) -> impl Iterator<Item = &mut Op> {
        self.steps.iter_mut().flat_map(|s| s.forward.iter_mut().chain(s.inverse.iter_mut()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::components::Transform;

    fn op(x: f64) -> Op {
        Op::Set {
            id: 1,
            value: super::super::edit::Property::Transform(Transform::from_translation(glam::DVec3::splat(x))),
        }
    }

    #[test]
    fn undo_redo_and_a_new_action_drops_the_redo_tail() {
        let mut history = History::new();
        assert!(!history.can_undo());
        let opened = history.serial();
        history.push("one".into(), vec![op(1.0)], vec![op(0.0)], vec![], vec![1]);
        history.push("two".into(), vec![op(2.0)], vec![op(1.0)], vec![1, 5], vec![2]);
        let after_two = history.serial();
        assert_eq!(history.undo_label(), Some("two"));
        let back = history.step_back().unwrap();
        assert_eq!((back.inverse.clone(), back.selection_before.clone()), (vec![op(1.0)], vec![1, 5]));
        assert_eq!(history.redo_label(), Some("two"));
        assert_eq!(history.step_forward().unwrap().forward, vec![op(2.0)]);
        assert_eq!(history.serial(), after_two);
        history.step_back();
        history.push("three".into(), vec![op(3.0)], vec![op(1.0)], vec![], vec![]);
        assert!(!history.can_redo());
        assert_ne!(history.serial(), after_two, "a new step is a new state");
        assert_eq!(history.labels().collect::<Vec<_>>(), ["Open", "one", "three"]);
        history.step_back();
        history.step_back();
        assert_eq!(history.serial(), opened);
        assert!(history.step_back().is_none());
    }

    #[test]
    fn an_amended_step_is_one_action_and_a_new_state() {
        let mut history = History::new();
        history.push("Duplicate".into(), vec![op(1.0)], vec![op(0.0)], vec![1], vec![2]);
        let before = history.serial();
        assert!(history.amend_current("Duplicate and move".into(), vec![op(2.0)], vec![op(1.0)], vec![3]));
        assert_ne!(history.serial(), before);
        assert_eq!(history.labels().collect::<Vec<_>>(), ["Open", "Duplicate and move"]);
        let step = history.step_back().unwrap();
        assert_eq!(step.forward, vec![op(1.0), op(2.0)]);
        assert_eq!(step.inverse, vec![op(1.0), op(0.0)], "the move is undone before the duplicate");
        assert_eq!((step.selection_before.clone(), step.selection_after.clone()), (vec![1], vec![3]));
        history.drop_redo_tail();
        assert_eq!(history.labels().collect::<Vec<_>>(), ["Open"]);
        assert_eq!(history.heap_bytes(), 0);
        assert!(!history.amend_current("x".into(), vec![], vec![], vec![]), "nothing to amend");
    }

    #[test]
    fn the_oldest_steps_go_when_the_history_is_full() {
        let mut history = History { limit_steps: 3, ..History::new() };
        for i in 0..5 {
            history.push(format!("{i}"), vec![op(f64::from(i))], vec![op(0.0)], vec![], vec![]);
        }
        assert_eq!(history.labels().collect::<Vec<_>>(), ["Open", "2", "3", "4"]);
        let kept: usize = history.steps.iter().map(Step::heap_bytes).sum();
        assert_eq!(history.heap_bytes(), kept);
    }
}

//! One edit's transaction: the ops run so far with their inverses, rolled back when a later op
//! is refused.

use super::super::edit_ops::Op;
use std::collections::HashMap;

use super::EditError;

/// Ops applied so far by one edit, with their inverses, so a refusal half-way undoes them.
#[derive(Default)]
pub(super) struct Tx {
    pub(super) forward: Vec<Op>,
    /// In the order they were made (the reverse of the order that undoes them).
    pub(super) inverse: Vec<Op>,
}

impl Tx {
    pub(super) fn run(&mut self, world: &mut bevy_ecs::world::World, op: Op) -> Result<(), EditError> {
        let op = op.normalized();
        let inverse = op.clone().apply(world).map_err(EditError::Refused)?;
        self.forward.push(op);
        self.inverse.push(inverse);
        Ok(())
    }

    pub(super) fn inverse_in_order(&self) -> Vec<Op> {
        self.inverse.clone()
    }

    pub(super) fn rollback(self, world: &mut bevy_ecs::world::World) {
        for undo in self.inverse.into_iter().rev() {
            if let Err(e) = undo.apply(world) {
                tracing::error!("rolling back a refused edit failed: {e}");
            }
        }
    }

    /// The ops, and the ops that undo them in the order they are applied.
    pub(super) fn finish(self) -> (Vec<Op>, Vec<Op>) {
        let mut inverse = self.inverse;
        inverse.reverse();
        (self.forward, inverse)
    }
}

/// Whether value sets put back exactly what was there (`inverse` in either order).
pub(super) fn same_values(forward: &[Op], inverse: &[Op]) -> bool {
    let before: HashMap<(u64, u8), &Op> = inverse.iter().filter_map(|i| Some((i.set_key()?, i))).collect();
    forward.iter().all(|f| f.set_key().and_then(|key| before.get(&key)).is_some_and(|i| *i == f))
}

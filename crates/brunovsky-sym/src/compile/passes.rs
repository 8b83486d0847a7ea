//! Passes over a lowered program (run by [`super::compile()`] after lowering).

use std::collections::HashMap;

use super::{Op, R};

/// Replaces each pair `Sin { dst: s, a }`, `Cos { dst: c, a }` of the same argument register by one
/// `SinCos { s, c, a }` at the position of the earlier of the two (the argument is computed before
/// both, and every reader of `s` or `c` comes after its own op, hence after the earlier one).
pub(super) fn fuse_sin_cos(ops: &mut Vec<Op>) {
    // argument register -> index of the first unpaired Sin/Cos of it
    let mut first: HashMap<R, usize> = HashMap::new();
    let mut drop = vec![false; ops.len()];
    for i in 0..ops.len() {
        let (a, is_sin, dst) = match ops[i] {
            Op::Sin { dst, a } => (a, true, dst),
            Op::Cos { dst, a } => (a, false, dst),
            _ => continue,
        };
        match first.get(&a).map(|&j| (j, ops[j])) {
            Some((j, Op::Sin { dst: s, .. })) if !is_sin => {
                ops[j] = Op::SinCos { s, c: dst, a };
                drop[i] = true;
                first.remove(&a);
            }
            Some((j, Op::Cos { dst: c, .. })) if is_sin => {
                ops[j] = Op::SinCos { s: dst, c, a };
                drop[i] = true;
                first.remove(&a);
            }
            Some(_) => {}
            None => {
                first.insert(a, i);
            }
        }
    }
    let mut k = 0;
    ops.retain(|_| {
        let keep = !drop[k];
        k += 1;
        keep
    });
}

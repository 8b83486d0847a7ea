//! The interpreter: one `match` per instruction over a workspace of registers. It is the reference
//! semantics of a [`Compiled`] program (every other backend is checked against it) and the
//! fallback when no native backend is available.

use super::{Compiled, Op};

/// `x.sin_cos()` out of line: inside the interpreter's `match` LLVM merges this `sin` with the one
/// of `Op::Sin` (and the `cos` with `Op::Cos`) and so never forms the single libm `sincos` call;
/// on its own it does (measured with callgrind: one `__sincos` instead of `__sin` + `__cos`).
#[inline(never)]
pub(super) fn sin_cos(x: f64) -> (f64, f64) {
    crate::math::sin_cos(x)
}

impl Compiled {
    /// The interpreter loop; the caller has checked the three lengths.
    pub(super) fn interpret(&self, inputs: &[f64], w: &mut [f64], out: &mut [f64]) {
        w[..self.n_inputs].copy_from_slice(inputs);
        for op in &self.ops {
            match *op {
                Op::Const { dst, v } => w[dst as usize] = v,
                Op::Add { dst, a, b } => w[dst as usize] = w[a as usize] + w[b as usize],
                Op::Sub { dst, a, b } => w[dst as usize] = w[a as usize] - w[b as usize],
                Op::MulAdd { dst, a, b, c } => w[dst as usize] = w[a as usize] + c * w[b as usize],
                Op::AddC { dst, a, c } => w[dst as usize] = w[a as usize] + c,
                Op::Mul { dst, a, b } => w[dst as usize] = w[a as usize] * w[b as usize],
                Op::MulC { dst, a, c } => w[dst as usize] = c * w[a as usize],
                Op::Div { dst, a, b } => w[dst as usize] = w[a as usize] / w[b as usize],
                Op::CDiv { dst, a, c } => w[dst as usize] = c / w[a as usize],
                Op::Neg { dst, a } => w[dst as usize] = -w[a as usize],
                Op::Sqrt { dst, a } => w[dst as usize] = w[a as usize].sqrt(),
                Op::Powf { dst, a, e } => w[dst as usize] = w[a as usize].powf(e),
                Op::Sin { dst, a } => w[dst as usize] = crate::math::sin(w[a as usize]),
                Op::Cos { dst, a } => w[dst as usize] = crate::math::cos(w[a as usize]),
                Op::SinCos { s, c, a } => {
                    let (sv, cv) = sin_cos(w[a as usize]);
                    w[s as usize] = sv;
                    w[c as usize] = cv;
                }
                Op::Tan { dst, a } => w[dst as usize] = w[a as usize].tan(),
                Op::Exp { dst, a } => w[dst as usize] = w[a as usize].exp(),
                Op::Ln { dst, a } => w[dst as usize] = w[a as usize].ln(),
                Op::Abs { dst, a } => w[dst as usize] = w[a as usize].abs(),
            }
        }
        for (o, &r) in out.iter_mut().zip(&self.outputs) {
            *o = w[r as usize];
        }
    }
}

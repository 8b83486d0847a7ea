//! Compiled evaluators: expressions -> one straight-line program over an input layout.
//!
//! [`compile()`] walks the hash-consed DAG of all outputs once; every distinct node becomes one
//! register, so a common subexpression is computed once (CSE is node identity). The program is a
//! flat `Vec` of register ops with fused forms for the shapes canonical expressions take:
//! a sum $\sum c_i t_i$ becomes a chain of `acc + c_i t_i` ops, a product
//! $c \prod b_i^{e_i}$ becomes multiplications, one division for the negative powers and one
//! scaling; small integer powers are repeated multiplication ($x^5 = (x^2)^2 x$), halves use
//! `sqrt`; $\sin a$ and $\cos a$ of the same argument are one `f64::sin_cos` (two registers).
//! Evaluation allocates nothing and follows IEEE arithmetic (outside the real domain a value is
//! NaN; use [`crate::Expr::eval`] for checked evaluation).
//!
//! # Examples
//! ```
//! use brunovsky_sym::{compile, parse, Symbol};
//! let (x, y) = (Symbol::new("x"), Symbol::new("y"));
//! let f = [parse("x^2*sin(y) + 1").unwrap(), parse("sin(y)/x").unwrap()];
//! let c = compile(&f, &[x, y]).unwrap();
//! let mut ev = c.evaluator();
//! let mut out = [0.0; 2];
//! ev.eval(&[2.0, 0.5], &mut out);
//! assert!((out[0] - (4.0 * 0.5f64.sin() + 1.0)).abs() < 1e-15);
//! assert!((out[1] - 0.5f64.sin() / 2.0).abs() < 1e-15);
//! ```

use std::collections::HashMap;

use crate::SymError;
use crate::expr::{Expr, Func, Node, Rational, Symbol, split_coef};

type R = u32;

/// One instruction: `dst = f(operands)`; registers index the workspace.
#[derive(Clone, Copy, Debug)]
enum Op {
    Const {
        dst: R,
        v: f64,
    },
    Add {
        dst: R,
        a: R,
        b: R,
    },
    Sub {
        dst: R,
        a: R,
        b: R,
    },
    /// dst = a + c*b
    MulAdd {
        dst: R,
        a: R,
        b: R,
        c: f64,
    },
    AddC {
        dst: R,
        a: R,
        c: f64,
    },
    Mul {
        dst: R,
        a: R,
        b: R,
    },
    MulC {
        dst: R,
        a: R,
        c: f64,
    },
    Div {
        dst: R,
        a: R,
        b: R,
    },
    /// dst = c / a
    CDiv {
        dst: R,
        a: R,
        c: f64,
    },
    Neg {
        dst: R,
        a: R,
    },
    Sqrt {
        dst: R,
        a: R,
    },
    Powf {
        dst: R,
        a: R,
        e: f64,
    },
    Sin {
        dst: R,
        a: R,
    },
    Cos {
        dst: R,
        a: R,
    },
    /// `(s, c) = (sin a, cos a)` with one `f64::sin_cos` (fused from a `Sin` and a `Cos` of the same
    /// argument register).
    SinCos {
        s: R,
        c: R,
        a: R,
    },
    Tan {
        dst: R,
        a: R,
    },
    Exp {
        dst: R,
        a: R,
    },
    Ln {
        dst: R,
        a: R,
    },
    Abs {
        dst: R,
        a: R,
    },
}

/// A compiled straight-line program computing `n_outputs` expressions of `n_inputs` inputs.
///
/// `Send + Sync + Clone`; evaluation needs a workspace of [`Compiled::workspace_len`] `f64`s
/// (or use an [`Evaluator`], which owns one).
#[derive(Clone, Debug)]
pub struct Compiled {
    n_inputs: usize,
    ops: Vec<Op>,
    outputs: Vec<R>,
    n_regs: usize,
}

/// A [`Compiled`] program together with its own workspace: `eval` allocates nothing.
#[derive(Clone, Debug)]
pub struct Evaluator {
    prog: Compiled,
    ws: Vec<f64>,
}

struct Builder {
    ops: Vec<Op>,
    regs: HashMap<Expr, R>,
    pows: HashMap<(R, u32), R>,
    consts: HashMap<u64, R>,
    n: R,
}

impl Builder {
    fn fresh(&mut self) -> R {
        let r = self.n;
        self.n += 1;
        r
    }
    fn konst(&mut self, v: f64) -> R {
        if let Some(&r) = self.consts.get(&v.to_bits()) {
            return r;
        }
        let dst = self.fresh();
        self.ops.push(Op::Const { dst, v });
        self.consts.insert(v.to_bits(), dst);
        dst
    }
    fn un(&mut self, a: R, mk: fn(R, R) -> Op) -> R {
        let dst = self.fresh();
        self.ops.push(mk(dst, a));
        dst
    }
    fn bin(&mut self, a: R, b: R, mk: fn(R, R, R) -> Op) -> R {
        let dst = self.fresh();
        self.ops.push(mk(dst, a, b));
        dst
    }
    /// `a^n`, n >= 1, by squaring, sharing powers of the same register.
    fn powu(&mut self, a: R, n: u32) -> R {
        if n == 1 {
            return a;
        }
        if let Some(&r) = self.pows.get(&(a, n)) {
            return r;
        }
        let half = self.powu(a, n / 2);
        let sq = self.bin(half, half, |dst, a, b| Op::Mul { dst, a, b });
        let r = if n % 2 == 1 {
            self.bin(sq, a, |dst, a, b| Op::Mul { dst, a, b })
        } else {
            sq
        };
        self.pows.insert((a, n), r);
        r
    }
    /// `b^|k|` as a register (the caller divides for negative k).
    fn pow_abs(&mut self, b: &Expr, k: Rational) -> R {
        let rb = self.reg(b);
        let k = k.abs();
        if k.is_integer() && k.numer() <= 64 {
            return self.powu(rb, k.numer() as u32);
        }
        if k.denom() == 2 && k.numer() <= 65 {
            let s = match self.pows.get(&(rb, 0)) {
                Some(&s) => s,
                None => {
                    let s = self.un(rb, |dst, a| Op::Sqrt { dst, a });
                    self.pows.insert((rb, 0), s);
                    s
                }
            };
            return self.powu(s, k.numer() as u32);
        }
        let e = k.to_f64();
        let dst = self.fresh();
        self.ops.push(Op::Powf { dst, a: rb, e });
        dst
    }

    fn reg(&mut self, e: &Expr) -> R {
        if let Some(&r) = self.regs.get(e) {
            return r;
        }
        let r = match e.node() {
            Node::Rat(q) => self.konst(q.to_f64()),
            Node::Float(v) => self.konst(*v),
            Node::Pi => self.konst(std::f64::consts::PI),
            Node::Sym(_) => unreachable!("symbols are bound to input registers before emission"),
            Node::Add(v) => {
                let mut constant = 0.0;
                let mut acc: Option<R> = None;
                for t in v.iter() {
                    if let Some(c) = t.num() {
                        constant += c.to_f64();
                        continue;
                    }
                    let (c, body) = split_coef(t);
                    let c = c.to_f64();
                    let rb = self.reg(&body);
                    acc = Some(match acc {
                        None if c == 1.0 => rb,
                        None if c == -1.0 => self.un(rb, |dst, a| Op::Neg { dst, a }),
                        None => {
                            let dst = self.fresh();
                            self.ops.push(Op::MulC { dst, a: rb, c });
                            dst
                        }
                        Some(a) if c == 1.0 => self.bin(a, rb, |dst, a, b| Op::Add { dst, a, b }),
                        Some(a) if c == -1.0 => self.bin(a, rb, |dst, a, b| Op::Sub { dst, a, b }),
                        Some(a) => {
                            let dst = self.fresh();
                            self.ops.push(Op::MulAdd { dst, a, b: rb, c });
                            dst
                        }
                    });
                }
                let a = acc.expect("a canonical sum has a non-constant term");
                if constant != 0.0 {
                    let dst = self.fresh();
                    self.ops.push(Op::AddC { dst, a, c: constant });
                    dst
                } else {
                    a
                }
            }
            Node::Mul(v) => {
                let mut coef = 1.0;
                let mut num: Option<R> = None;
                let mut den: Option<R> = None;
                for f in v.iter() {
                    if let Some(c) = f.num() {
                        coef *= c.to_f64();
                        continue;
                    }
                    let (b, k) = crate::expr::base_exp(f);
                    let r = if k.is_negative() {
                        self.pow_abs(b, k)
                    } else {
                        self.reg(f)
                    };
                    let slot = if k.is_negative() { &mut den } else { &mut num };
                    let prev = *slot;
                    let nr = match prev {
                        None => r,
                        Some(p) => self.bin(p, r, |dst, a, b| Op::Mul { dst, a, b }),
                    };
                    if k.is_negative() {
                        den = Some(nr);
                    } else {
                        num = Some(nr);
                    }
                }
                match (num, den) {
                    (Some(n), Some(d)) => {
                        let q = self.bin(n, d, |dst, a, b| Op::Div { dst, a, b });
                        self.scale(q, coef)
                    }
                    (Some(n), None) => self.scale(n, coef),
                    (None, Some(d)) => {
                        let dst = self.fresh();
                        self.ops.push(Op::CDiv { dst, a: d, c: coef });
                        dst
                    }
                    (None, None) => self.konst(coef),
                }
            }
            Node::Pow(b, k) => {
                let p = self.pow_abs(b, *k);
                if k.is_negative() {
                    let dst = self.fresh();
                    self.ops.push(Op::CDiv { dst, a: p, c: 1.0 });
                    dst
                } else {
                    p
                }
            }
            Node::Func(f, a) => {
                let ra = self.reg(a);
                let mk: fn(R, R) -> Op = match f {
                    Func::Sin => |dst, a| Op::Sin { dst, a },
                    Func::Cos => |dst, a| Op::Cos { dst, a },
                    Func::Tan => |dst, a| Op::Tan { dst, a },
                    Func::Exp => |dst, a| Op::Exp { dst, a },
                    Func::Ln => |dst, a| Op::Ln { dst, a },
                    Func::Abs => |dst, a| Op::Abs { dst, a },
                };
                self.un(ra, mk)
            }
        };
        self.regs.insert(e.clone(), r);
        r
    }

    fn scale(&mut self, a: R, c: f64) -> R {
        if c == 1.0 {
            a
        } else if c == -1.0 {
            self.un(a, |dst, a| Op::Neg { dst, a })
        } else {
            let dst = self.fresh();
            self.ops.push(Op::MulC { dst, a, c });
            dst
        }
    }
}

/// Compile `exprs` into one program whose inputs are `inputs` (in that order).
///
/// Every free symbol of `exprs` must be listed in `inputs`, else [`SymError::UnboundSymbol`].
/// Inputs that no expression uses are allowed.
pub fn compile(exprs: &[Expr], inputs: &[Symbol]) -> Result<Compiled, SymError> {
    let mut b = Builder {
        ops: Vec::new(),
        regs: HashMap::new(),
        pows: HashMap::new(),
        consts: HashMap::new(),
        n: 0,
    };
    for s in inputs {
        let r = b.fresh();
        b.regs.entry(Expr::symbol(s)).or_insert(r);
    }
    for s in Expr::free_symbols_of(exprs) {
        if !inputs.contains(&s) {
            return Err(SymError::UnboundSymbol {
                name: s.name().to_string(),
            });
        }
    }
    let mut outputs = Vec::with_capacity(exprs.len());
    for e in exprs {
        let r = b.reg(e);
        outputs.push(r);
    }
    let mut ops = b.ops;
    fuse_sin_cos(&mut ops);
    Ok(Compiled {
        n_inputs: inputs.len(),
        ops,
        outputs,
        n_regs: b.n as usize,
    })
}

/// Replaces each pair `Sin { dst: s, a }`, `Cos { dst: c, a }` of the same argument register by one
/// `SinCos { s, c, a }` at the position of the earlier of the two (the argument is computed before
/// both, and every reader of `s` or `c` comes after its own op, hence after the earlier one).
fn fuse_sin_cos(ops: &mut Vec<Op>) {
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

/// `x.sin_cos()` out of line: inside the interpreter's `match` LLVM merges this `sin` with the one
/// of `Op::Sin` (and the `cos` with `Op::Cos`) and so never forms the single libm `sincos` call;
/// on its own it does (measured with callgrind: one `__sincos` instead of `__sin` + `__cos`).
#[inline(never)]
fn sin_cos(x: f64) -> (f64, f64) {
    x.sin_cos()
}

impl Compiled {
    /// Number of inputs (the length `eval` expects of `inputs`).
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }
    /// Number of outputs (the length `eval` expects of `out`).
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }
    /// The workspace length `eval` expects.
    pub fn workspace_len(&self) -> usize {
        self.n_regs
    }
    /// Number of instructions of the program (a measure of its cost).
    pub fn n_ops(&self) -> usize {
        self.ops.len()
    }

    /// Evaluate all outputs at `inputs` into `out`, using `workspace` as scratch.
    ///
    /// # Panics
    /// If `inputs.len() != n_inputs()`, `workspace.len() != workspace_len()` or
    /// `out.len() != n_outputs()`.
    #[track_caller]
    pub fn eval(&self, inputs: &[f64], workspace: &mut [f64], out: &mut [f64]) {
        assert_eq!(
            inputs.len(),
            self.n_inputs,
            "Compiled::eval: inputs has the wrong length"
        );
        assert_eq!(
            workspace.len(),
            self.n_regs,
            "Compiled::eval: workspace has the wrong length"
        );
        assert_eq!(
            out.len(),
            self.outputs.len(),
            "Compiled::eval: out has the wrong length"
        );
        let w = workspace;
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
                Op::Sin { dst, a } => w[dst as usize] = w[a as usize].sin(),
                Op::Cos { dst, a } => w[dst as usize] = w[a as usize].cos(),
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

    /// An [`Evaluator`] owning a workspace for this program.
    pub fn evaluator(&self) -> Evaluator {
        Evaluator {
            prog: self.clone(),
            ws: vec![0.0; self.n_regs],
        }
    }
}

impl Evaluator {
    /// Evaluate into `out` (no allocation).
    ///
    /// # Panics
    /// If `inputs.len() != n_inputs()` or `out.len() != n_outputs()` of the program.
    #[track_caller]
    pub fn eval(&mut self, inputs: &[f64], out: &mut [f64]) {
        self.prog.eval(inputs, &mut self.ws, out)
    }
    /// The program.
    pub fn program(&self) -> &Compiled {
        &self.prog
    }
}

//! Lowering: the hash-consed DAG of the outputs -> a straight-line register program.
//!
//! Every distinct node becomes one register (common subexpressions are computed once because they
//! are one node); sums become chains of `acc + c_i t_i`, products multiplications with one
//! division for the negative powers and one scaling, small integer powers repeated squaring and
//! half-integer powers a `sqrt` (module docs of [`super`]).

use std::collections::HashMap;

use super::{Op, R};
use crate::expr::{Expr, Func, Node, Rational, split_coef};

/// The lowering state: the program so far and the register of every node, power and constant
/// already emitted.
pub(super) struct Builder {
    pub(super) ops: Vec<Op>,
    pub(super) regs: HashMap<Expr, R>,
    pows: HashMap<(R, u32), R>,
    consts: HashMap<u64, R>,
    pub(super) n: R,
}

impl Builder {
    /// An empty program.
    pub(super) fn new() -> Self {
        Self {
            ops: Vec::new(),
            regs: HashMap::new(),
            pows: HashMap::new(),
            consts: HashMap::new(),
            n: 0,
        }
    }
    pub(super) fn fresh(&mut self) -> R {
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

    /// The register holding `e`, emitting the ops that compute it on first sight.
    pub(super) fn reg(&mut self, e: &Expr) -> R {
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

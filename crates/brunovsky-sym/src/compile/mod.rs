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
//! # Layout
//! - [`Compiled`] is the read-only program (`lower.rs` builds it from the DAG, `passes.rs`
//!   rewrites it, e.g. the `sin_cos` fusion);
//! - [`Evaluate`] is what a backend implements: sizes, `eval`, `eval_batch`, explicit scratch;
//! - the interpreter (`interp.rs`) is the reference semantics and the fallback;
//! - the native backend ([`NativeProgram`], `jit.rs`, cargo feature `jit`, on by default)
//!   translates the same instructions one for one to machine code with Cranelift; it computes
//!   the same IEEE operations in the same order, and calls the same Rust `f64` functions for
//!   `sin`, `cos`, `tan`, `exp`, `ln`, `powf`, `sin_cos`, so its results equal the
//!   interpreter's bit for bit;
//! - [`Compiled::to_source`] prints the same instructions as one C99 function or one `core`-only
//!   Rust function (`codegen.rs`; [`Compiled::to_c`] is its C form over `x[i]`);
//! - [`FastProgram`] is the program on the fastest backend available (native when the feature
//!   is on and the host is supported, else the interpreter).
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

use crate::SymError;
use crate::expr::{Expr, Symbol};

mod codegen;
mod interp;
#[cfg(feature = "jit")]
mod jit;
mod lower;
mod passes;

pub use codegen::{FnSpec, Lang, MATH_TRAIT_RUST, float_literal};
#[cfg(feature = "jit")]
pub use jit::NativeProgram;

/// A register: an index into the workspace.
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
/// Read-only once built; `Send + Sync + Clone`. Evaluation (the interpreter) needs a workspace of
/// [`Compiled::workspace_len`] `f64`s (or use an [`Evaluator`], which owns one); the first
/// `n_inputs` registers hold the inputs.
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

/// An evaluation backend of a compiled program $y = F(x)$, $F: \mathbb{R}^{n_{in}} \to
/// \mathbb{R}^{n_{out}}$, with caller-provided scratch (so one program can be shared across
/// threads, each thread with its own scratch).
///
/// Contract: `eval(x, s, y)` writes $F(x)$ into `y` for any `s` of [`Evaluate::scratch_len`]
/// entries (its contents on entry do not matter), allocates nothing, and every backend of the same
/// [`Compiled`] program computes the same `f64` operations (bit-for-bit equal results).
pub trait Evaluate {
    /// Number of inputs $n_{in}$.
    fn n_inputs(&self) -> usize;
    /// Number of outputs $n_{out}$.
    fn n_outputs(&self) -> usize;
    /// The scratch length `eval` and `eval_batch` expect.
    fn scratch_len(&self) -> usize;
    /// $y = F(x)$ into `out`.
    ///
    /// # Panics
    /// If `inputs.len() != n_inputs()`, `scratch.len() != scratch_len()` or
    /// `out.len() != n_outputs()`.
    fn eval(&self, inputs: &[f64], scratch: &mut [f64], out: &mut [f64]);
    /// $y_j = F(x_j)$ for $k$ points: `inputs` holds $x_0, \dots, x_{k-1}$ one after the other
    /// ($k\,n_{in}$ entries), `out` receives $y_0, \dots, y_{k-1}$ ($k\,n_{out}$ entries).
    ///
    /// # Panics
    /// If the lengths do not describe the same $k$ or the scratch has the wrong length.
    #[track_caller]
    fn eval_batch(&self, inputs: &[f64], scratch: &mut [f64], out: &mut [f64]) {
        let (ni, no) = (self.n_inputs(), self.n_outputs());
        let k = inputs
            .len()
            .checked_div(ni)
            .unwrap_or_else(|| out.len() / no.max(1));
        assert!(
            inputs.len() == k * ni && out.len() == k * no,
            "eval_batch: {} inputs and {} outputs are not k = {k} points of {ni} inputs and {no} outputs",
            inputs.len(),
            out.len()
        );
        for j in 0..k {
            self.eval(
                &inputs[j * ni..(j + 1) * ni],
                scratch,
                &mut out[j * no..(j + 1) * no],
            );
        }
    }
}

/// Compile `exprs` into one program whose inputs are `inputs` (in that order).
///
/// Every free symbol of `exprs` must be listed in `inputs`, else [`SymError::UnboundSymbol`].
/// Inputs that no expression uses are allowed.
pub fn compile(exprs: &[Expr], inputs: &[Symbol]) -> Result<Compiled, SymError> {
    compile_with_lets(&[], exprs, inputs)
}

/// [`compile()`] with intermediate values: each `(s, e)` of `lets` computes `e` once (over the
/// inputs and the earlier lets) and binds `s` to that value, and `exprs` use `s` as an opaque
/// input. Nothing simplifies through a let: `x * s` with `s := 1/x` stays a product of `x` and the
/// value of `s` (`0 * inf = NaN` at `x = 0`, as when the two are evaluated apart), while common
/// subexpressions of the lets and of `exprs` are still computed once.
///
/// # Errors
/// [`SymError::UnboundSymbol`] for a free symbol that is neither an input nor an earlier let.
///
/// # Examples
/// ```
/// use brunovsky_sym::{compile_with_lets, parse, Symbol};
/// let (x, s) = (Symbol::new("x"), Symbol::new("s"));
/// let c = compile_with_lets(&[(s, parse("1/x").unwrap())], &[parse("x*s").unwrap()], &[x]).unwrap();
/// let mut ev = c.evaluator();
/// let mut y = [0.0];
/// ev.eval(&[0.0], &mut y);
/// assert!(y[0].is_nan()); // 0 * inf, not the cancelled 1
/// ```
pub fn compile_with_lets(
    lets: &[(Symbol, Expr)],
    exprs: &[Expr],
    inputs: &[Symbol],
) -> Result<Compiled, SymError> {
    let mut b = lower::Builder::new();
    for s in inputs {
        let r = b.fresh();
        b.regs.entry(Expr::symbol(s)).or_insert(r);
    }
    let mut bound: Vec<Symbol> = inputs.to_vec();
    // one pass over the shared DAG of all the expressions checked at once (per-output
    // free_symbols was quadratic on shared DAGs: 8% of a 12-state analysis)
    let check = |es: &[Expr], bound: &[Symbol]| -> Result<(), SymError> {
        for s in Expr::free_symbols_of(es) {
            if !bound.contains(&s) {
                return Err(SymError::UnboundSymbol {
                    name: s.name().to_string(),
                });
            }
        }
        Ok(())
    };
    for (s, e) in lets {
        check(std::slice::from_ref(e), &bound)?;
        let r = b.reg(e);
        b.regs.insert(Expr::symbol(s), r);
        bound.push(s.clone());
    }
    check(exprs, &bound)?;
    let mut outputs = Vec::with_capacity(exprs.len());
    for e in exprs {
        let r = b.reg(e);
        outputs.push(r);
    }
    let mut ops = b.ops;
    passes::fuse_sin_cos(&mut ops);
    Ok(Compiled {
        n_inputs: inputs.len(),
        ops,
        outputs,
        n_regs: b.n as usize,
    })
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
        self.interpret(inputs, workspace, out);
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

impl Evaluate for Compiled {
    fn n_inputs(&self) -> usize {
        self.n_inputs
    }
    fn n_outputs(&self) -> usize {
        self.outputs.len()
    }
    fn scratch_len(&self) -> usize {
        self.n_regs
    }
    #[track_caller]
    fn eval(&self, inputs: &[f64], scratch: &mut [f64], out: &mut [f64]) {
        Compiled::eval(self, inputs, scratch, out)
    }
}

/// Which backend a [`FastProgram`] runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// The interpreter (the reference semantics).
    Interpreter,
    /// Native machine code ([`NativeProgram`], cargo feature `jit`).
    Native,
}

/// A [`Compiled`] program on the fastest backend available: native code when the cargo feature
/// `jit` is on (the default) and the host is supported, the interpreter otherwise. Both compute
/// the same operations, so the results do not depend on the backend (bit for bit).
///
/// `Send + Sync + Clone`; scratch of [`Evaluate::scratch_len`] entries
/// (= [`Compiled::workspace_len`]) on either backend.
///
/// # Examples
/// ```
/// use brunovsky_sym::{compile, parse, Evaluate, FastProgram, Symbol};
/// let x = Symbol::new("x");
/// let fast = FastProgram::new(compile(&[parse("x^3 - cos(x)").unwrap()], &[x]).unwrap());
/// let mut s = vec![0.0; fast.scratch_len()];
/// let mut y = [0.0];
/// fast.eval(&[2.0], &mut s, &mut y);
/// assert_eq!(y[0], 8.0 - brunovsky_sym::math::cos(2.0));
/// ```
#[derive(Clone, Debug)]
pub struct FastProgram {
    prog: Compiled,
    #[cfg(feature = "jit")]
    native: Option<NativeProgram>,
    /// The entry of `native` when it is one chunk ([`FastProgram::call`]'s path).
    #[cfg(feature = "jit")]
    direct: Option<jit::Direct>,
}

impl FastProgram {
    /// `prog` on native code when available, else on the interpreter (a native compilation error
    /// is not an error here: the interpreter evaluates every program; see [`FastProgram::backend`]).
    pub fn new(prog: Compiled) -> Self {
        #[cfg(feature = "jit")]
        {
            let native = NativeProgram::new(&prog).ok();
            let direct = native.as_ref().and_then(NativeProgram::direct);
            Self { prog, native, direct }
        }
        #[cfg(not(feature = "jit"))]
        Self { prog }
    }

    /// `prog` on the interpreter, whatever is available (for cross-checks and comparisons).
    pub fn interpreted(prog: Compiled) -> Self {
        Self {
            prog,
            #[cfg(feature = "jit")]
            native: None,
            #[cfg(feature = "jit")]
            direct: None,
        }
    }

    /// The backend `eval` runs on.
    pub fn backend(&self) -> Backend {
        #[cfg(feature = "jit")]
        if self.native.is_some() {
            return Backend::Native;
        }
        Backend::Interpreter
    }

    /// The program.
    pub fn program(&self) -> &Compiled {
        &self.prog
    }

    /// The native code `eval` runs, if it runs on native code.
    #[cfg(feature = "jit")]
    pub fn native(&self) -> Option<&NativeProgram> {
        self.native.as_ref()
    }

    /// $y = F(x)$ into `out` without caller scratch, for evaluating a small program once at a
    /// time (a controller call): native code of one chunk needs no scratch at all
    /// ([`NativeProgram::eval_without_scratch`]); otherwise a per-thread buffer, grown once per
    /// thread, serves as scratch (no allocation per call after the first in a thread). Same
    /// results as [`Evaluate::eval`], bit for bit.
    ///
    /// # Panics
    /// If `inputs.len() != n_inputs()` or `out.len() != n_outputs()`.
    #[track_caller]
    #[inline]
    pub fn call(&self, inputs: &[f64], out: &mut [f64]) {
        #[cfg(feature = "jit")]
        if let Some(d) = &self.direct {
            return d.call(inputs, out);
        }
        self.call_with_thread_scratch(inputs, out)
    }

    #[track_caller]
    #[inline(never)]
    fn call_with_thread_scratch(&self, inputs: &[f64], out: &mut [f64]) {
        CALL_SCRATCH.with(|s| {
            let mut s = s.borrow_mut();
            let len = self.prog.n_regs;
            if s.len() < len {
                s.resize(len, 0.0);
            }
            self.eval(inputs, &mut s[..len], out)
        })
    }
}

thread_local! {
    /// The scratch of [`FastProgram::call`] when the program needs one (per thread, so a shared
    /// program can be called from any thread with `&self`).
    static CALL_SCRATCH: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

impl Evaluate for FastProgram {
    fn n_inputs(&self) -> usize {
        self.prog.n_inputs
    }
    fn n_outputs(&self) -> usize {
        self.prog.outputs.len()
    }
    fn scratch_len(&self) -> usize {
        self.prog.n_regs
    }
    #[track_caller]
    #[inline]
    fn eval(&self, inputs: &[f64], scratch: &mut [f64], out: &mut [f64]) {
        #[cfg(feature = "jit")]
        if let Some(d) = &self.direct {
            // one chunk: the scratch is not touched, only its length is part of the contract
            assert_eq!(
                scratch.len(),
                self.prog.n_regs,
                "FastProgram::eval: scratch has the wrong length"
            );
            return d.call(inputs, out);
        }
        #[cfg(feature = "jit")]
        if let Some(n) = &self.native {
            return n.eval(inputs, scratch, out);
        }
        self.prog.eval(inputs, scratch, out)
    }
}

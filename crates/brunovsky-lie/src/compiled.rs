//! The feedback-linearizing tuple compiled for controllers.

use std::cell::RefCell;

use brunovsky_sym::{Compiled, Expr, Symbol, compile};

use crate::LieError;
use crate::inverse::{NewtonOptions, NewtonSolution};

thread_local! {
    static SCRATCH: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// Runs `f` with a per-thread scratch buffer of at least `len` entries (grown
/// once per thread, then reused: no allocation per call).
fn with_scratch<R>(len: usize, f: impl FnOnce(&mut [f64]) -> R) -> R {
    SCRATCH.with(|s| {
        let mut s = s.borrow_mut();
        if s.len() < len {
            s.resize(len, 0.0);
        }
        f(&mut s[..len])
    })
}

/// $T$, $\alpha$, $\beta$, $\partial T/\partial x$ and (when available) the
/// closed-form $T^{-1}$, compiled by `brunovsky_sym::compile` with the
/// parameters folded in.
///
/// The evaluation methods take `&self` and allocate nothing per call: the
/// workspace is a per-thread buffer sized on the first call in each thread.
/// The type is `Send + Sync + Clone`, so a controller can share one instance
/// across rayon workers.
///
/// # Panics
/// Every method panics (documented misuse) when a slice does not have `n` entries.
#[derive(Debug, Clone)]
pub struct CompiledTuple {
    n: usize,
    t: Compiled,
    ab: Compiled,
    alpha: Compiled,
    beta: Compiled,
    jac: Compiled,
    inv: Option<Compiled>,
}

impl CompiledTuple {
    pub(crate) fn build(
        states: &[Symbol],
        t: &[Expr],
        ab: &[Expr; 2],
        jac: &[Expr],
        inv: Option<(Vec<Expr>, Vec<Symbol>)>,
    ) -> Result<Self, LieError> {
        let t = compile(t, states)?;
        let alpha = compile(&ab[..1], states)?;
        let beta = compile(&ab[1..], states)?;
        let ab = compile(ab, states)?;
        let jac = compile(jac, states)?;
        let inv = match inv {
            Some((x, z)) => Some(compile(&x, &z)?),
            None => None,
        };
        Ok(Self {
            n: states.len(),
            t,
            ab,
            alpha,
            beta,
            jac,
            inv,
        })
    }

    /// Number of states `n`.
    pub fn n(&self) -> usize {
        self.n
    }

    #[track_caller]
    fn check(&self, what: &str, len: usize) {
        assert!(len == self.n, "{what} has {len} entries, expected n = {}", self.n);
    }

    /// $z = T(x)$ into `out`.
    #[track_caller]
    pub fn t(&self, x: &[f64], out: &mut [f64]) {
        self.check("x", x.len());
        self.check("out", out.len());
        with_scratch(self.t.workspace_len(), |w| self.t.eval(x, w, out));
    }

    /// $(\alpha(x), \beta(x))$ in one pass.
    #[track_caller]
    pub fn alpha_beta(&self, x: &[f64]) -> (f64, f64) {
        self.check("x", x.len());
        let mut ab = [0.0; 2];
        with_scratch(self.ab.workspace_len(), |w| self.ab.eval(x, w, &mut ab));
        (ab[0], ab[1])
    }

    /// $\alpha(x) = -L_f^n h / L_g L_f^{n-1} h$.
    #[track_caller]
    pub fn alpha(&self, x: &[f64]) -> f64 {
        self.check("x", x.len());
        let mut a = [0.0];
        with_scratch(self.alpha.workspace_len(), |w| self.alpha.eval(x, w, &mut a));
        a[0]
    }

    /// $\beta(x) = 1 / L_g L_f^{n-1} h$.
    #[track_caller]
    pub fn beta(&self, x: &[f64]) -> f64 {
        self.check("x", x.len());
        let mut b = [0.0];
        with_scratch(self.beta.workspace_len(), |w| self.beta.eval(x, w, &mut b));
        b[0]
    }

    /// The linearizing control $u = \alpha(x) + \beta(x) v$.
    #[track_caller]
    pub fn control(&self, x: &[f64], v: f64) -> f64 {
        let (a, b) = self.alpha_beta(x);
        a + b * v
    }

    /// $\partial T/\partial x$ at `x`, row-major into `out` (`n * n` entries).
    ///
    /// # Panics
    /// When `out.len() != n * n`.
    #[track_caller]
    pub fn jacobian(&self, x: &[f64], out: &mut [f64]) {
        self.check("x", x.len());
        assert!(
            out.len() == self.n * self.n,
            "out has {} entries, expected n*n = {}",
            out.len(),
            self.n * self.n
        );
        with_scratch(self.jac.workspace_len(), |w| self.jac.eval(x, w, out));
    }

    /// `true` when a closed-form $T^{-1}$ was compiled.
    pub fn has_closed_form_inverse(&self) -> bool {
        self.inv.is_some()
    }

    /// $x = T^{-1}(z)$ by the closed form into `out`; returns `false` (and leaves
    /// `out` untouched) when there is none.
    #[track_caller]
    pub fn inverse_closed_form(&self, z: &[f64], out: &mut [f64]) -> bool {
        self.check("z", z.len());
        self.check("out", out.len());
        match &self.inv {
            Some(c) => {
                with_scratch(c.workspace_len(), |w| c.eval(z, w, out));
                true
            }
            None => false,
        }
    }

    /// $x = T^{-1}(z)$ by damped Newton's method from `guess` (allocates its workspace): the
    /// Newton of [`crate::FeedbackLinearization::inverse_newton`] without its stall-at-rounding
    /// rule (a step that cannot decrease the residual ends in
    /// [`LieError::NewtonDidNotConverge`]).
    ///
    /// # Errors
    /// [`LieError::InvalidTolerance`] when `opts` fails [`NewtonOptions::validate`];
    /// [`LieError::NewtonDidNotConverge`], [`LieError::SingularJacobian`].
    #[track_caller]
    pub fn inverse_newton(
        &self,
        z: &[f64],
        guess: &[f64],
        opts: &NewtonOptions,
    ) -> Result<NewtonSolution, LieError> {
        self.check("z", z.len());
        self.check("guess", guess.len());
        crate::inverse::newton_inverse(
            self.n,
            z,
            guess,
            opts,
            false,
            |x, out| self.t(x, out),
            |x, out| self.jacobian(x, out),
        )
    }
}

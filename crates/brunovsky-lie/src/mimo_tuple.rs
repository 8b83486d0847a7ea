//! Multi-input linearization by outputs with a vector relative degree: the tuple
//! $T(x)$, the decoupling matrix $A(x)$, $b(x)$, the feedback $u = A^{-1}(v - b)$ and the
//! Brunovsky form with one chain of integrators per output; the search for linearizing
//! outputs; the zero dynamics when $\sum_i r_i < n$.
//!
//! For outputs $h_1, \dots, h_m$ with vector relative degree $(r_1, \dots, r_m)$
//! ($L_{g_j} L_f^k h_i \equiv 0$ for $k < r_i - 1$, $A_{ij} = L_{g_j} L_f^{r_i - 1} h_i$
//! nonsingular):
//! $$T(x) = (h_1, L_f h_1, \dots, L_f^{r_1 - 1} h_1, \dots, h_m, \dots, L_f^{r_m - 1} h_m),
//! \quad b_i = L_f^{r_i} h_i, \quad y_i^{(r_i)} = b_i(x) + \sum_j A_{ij}(x) u_j,$$
//! so $u = A(x)^{-1}(v - b(x))$ gives $\dot z = A_c z + B_c v$ with
//! $A_c = \mathrm{blockdiag}(A_{r_1}, \dots, A_{r_m})$, $B_c = \mathrm{blockdiag}(e_{r_1},
//! \dots, e_{r_m})$ ($A_r$ the $r \times r$ shift, $e_r$ the last unit vector). When
//! $\sum_i r_i = n$ this is full input-state linearization and the $r_i$ are the
//! controllability indices up to order; when $\sum_i r_i < n$ it is input-output
//! linearization and decoupling, with $n - \sum_i r_i$-dimensional zero dynamics.
//!
//! ## References
//! A. Isidori, *Nonlinear Control Systems*, 3rd ed., Springer 1995, §5.1–5.3;
//! H. Nijmeijer, A. van der Schaft, *Nonlinear Dynamical Control Systems*, Springer 1990, ch. 8.

use brunovsky_sym::{Expr, Symbol};
use nalgebra::DMatrix;

use crate::derivation::SHOW_CHARS;
use crate::lie::{determinant, lie_derivative, submatrix, subsets};
use crate::mimo::generic_ranks;
use crate::numeric::RankTolerance;
use crate::reldeg::{VectorRelativeDegree, vector_relative_degree};
use crate::system::{ControlAffine, zero_check_bound};
use crate::{LieError, Method, ZeroCheck};

/// Where the decoupling matrix is singular: $\{x : \det A(x) = 0\}$.
#[derive(Debug, Clone, PartialEq)]
pub enum SingularSet {
    /// $\det A$ is free of the states (and not zero): $A$ is nonsingular everywhere.
    Empty,
    /// The zero set of this expression ($\det A$ with the bound parameter values).
    Zeros(Expr),
    /// $\det A$ is too large to print (more than [`SHOW_CHARS`] characters): its DAG size.
    Large {
        /// DAG nodes of $\det A$.
        nodes: usize,
        /// The expression itself.
        expr: Expr,
    },
}

impl SingularSet {
    /// One line: `"none (det A is free of the states)"`, `"det A = <expr> = 0"` or, following
    /// the crate's convention for large expressions, `"det A = <N DAG nodes> = 0"`.
    pub fn text(&self) -> String {
        match self {
            SingularSet::Empty => "none (det A is free of the states)".into(),
            SingularSet::Zeros(e) => format!("det A = {} = 0", e.to_text()),
            SingularSet::Large { nodes, .. } => format!("det A = <{nodes} DAG nodes> = 0"),
        }
    }

    /// The expression whose zero set it is (`None` for [`SingularSet::Empty`]).
    pub fn expr(&self) -> Option<&Expr> {
        match self {
            SingularSet::Empty => None,
            SingularSet::Zeros(e) | SingularSet::Large { expr: e, .. } => Some(e),
        }
    }
}

/// The singular set of a determinant with the bound values `det_bound`.
pub(crate) fn singular_set_of(det_bound: &Expr, states: &[Symbol]) -> SingularSet {
    if !states.iter().any(|s| det_bound.depends_on(s)) {
        SingularSet::Empty
    } else if det_bound.node_count_exceeds(2 * SHOW_CHARS)
        || brunovsky_sym::text_exceeds(det_bound, SHOW_CHARS)
    {
        SingularSet::Large {
            nodes: det_bound.node_count(),
            expr: det_bound.clone(),
        }
    } else {
        SingularSet::Zeros(det_bound.clone())
    }
}

/// The MIMO linearization of a square system ($m$ outputs, $m$ inputs) by outputs with a
/// vector relative degree (see the module docs).
#[derive(Debug, Clone)]
pub struct MimoLinearization {
    /// State symbols.
    pub states: Vec<Symbol>,
    /// The outputs $h_i$.
    pub outputs: Vec<Expr>,
    /// The vector relative degree $(r_1, \dots, r_m)$.
    pub r: Vec<usize>,
    /// $T(x)$: the chains $(h_i, \dots, L_f^{r_i - 1} h_i)$ one after the other ($\sum r_i$ entries).
    pub t: Vec<Expr>,
    /// Index in `t` where each chain starts.
    pub chain_starts: Vec<usize>,
    /// The decoupling matrix $A_{ij} = L_{g_j} L_f^{r_i - 1} h_i$ (rows = outputs).
    pub a: Vec<Vec<Expr>>,
    /// $b_i = L_f^{r_i} h_i$.
    pub b: Vec<Expr>,
    /// $\det A$ (the formula, parameters as symbols).
    pub det: Expr,
    /// $\det A$ with the system's bound parameter values.
    pub det_bound: Expr,
    /// Where $A$ is singular.
    pub singular_set: SingularSet,
    /// The zero tests $L_{g_j} L_f^k h_i \equiv 0$, $k < r_i - 1$, that the relative degrees rest
    /// on, and the non-zero test of $\det A$ (last).
    pub checks: Vec<ZeroCheck>,
    /// How the relative degrees and $\det A \not\equiv 0$ were decided.
    pub method: Method,
}

impl MimoLinearization {
    /// The interval certificate of $\det A$ (bound values) on the box `bounds`: `Some` with
    /// `nonzero = true` when $\{\det A = 0\}$ provably misses the box. `None` when the singular
    /// set is empty by the formula, a parameter of `sys` is symbolic, or the certificate fails
    /// to run.
    pub fn singular_set_certificate(
        &self,
        sys: &ControlAffine,
        bounds: &[(f64, f64)],
    ) -> Option<crate::BoxCertificate> {
        let det = self.singular_set.expr()?;
        let params: std::collections::BTreeMap<Symbol, f64> = sys
            .params
            .iter()
            .map(|(p, v)| v.map(|v| (p.clone(), v)))
            .collect::<Option<_>>()?;
        crate::certify::certify_nonzero(det, &sys.states, &params, bounds, &Default::default()).ok()
    }

    /// The linearization of `sys` by `outputs` ($m$ of them, one per input).
    ///
    /// # Errors
    /// [`LieError::Shape`] unless there is one output per input; [`LieError::NoRelativeDegree`]
    /// when an output never sees an input; [`LieError::SingularDecoupling`] when $\det A \equiv 0$
    /// (no vector relative degree: see [`crate::dynamic_extension()`]); output errors.
    ///
    /// # Examples
    /// ```
    /// use brunovsky_lie::{ControlAffine, MimoLinearization};
    /// use brunovsky_sym::{Expr, Symbol};
    /// let s = |n: &str| Symbol::new(n);
    /// let z = Expr::zero;
    /// // x1' = x2, x2' = u1, x3' = u2 + sin(x1): outputs (x1, x3), r = (2, 1)
    /// let sys = ControlAffine::new("s", vec![s("x1"), s("x2"), s("x3")], vec![s("u1"), s("u2")],
    ///     vec![Expr::sym("x2"), z(), Expr::sym("x1").sin()],
    ///     vec![vec![z(), Expr::one(), z()], vec![z(), z(), Expr::one()]], vec![], Default::default()).unwrap();
    /// let l = MimoLinearization::new(&sys, &[Expr::sym("x1"), Expr::sym("x3")]).unwrap();
    /// assert_eq!(l.r, vec![2, 1]);
    /// assert_eq!(l.t, vec![Expr::sym("x1"), Expr::sym("x2"), Expr::sym("x3")]);
    /// assert_eq!(l.b[1], Expr::sym("x1").sin());
    /// assert!(l.verify_normal_form(&sys).unwrap().holds);
    /// ```
    pub fn new(sys: &ControlAffine, outputs: &[Expr]) -> Result<Self, LieError> {
        if outputs.len() != sys.m() {
            return Err(LieError::Shape {
                what: "outputs of the MIMO linearization".into(),
                expected: format!("{} outputs (one per input)", sys.m()),
                got: outputs.len(),
            });
        }
        let vrd = vector_relative_degree(sys, outputs, None, RankTolerance::default())?;
        Self::from_vrd(sys, &vrd)
    }

    /// The linearization from a vector relative degree already computed (for the same system).
    ///
    /// # Errors
    /// As [`MimoLinearization::new`].
    pub fn from_vrd(sys: &ControlAffine, vrd: &VectorRelativeDegree) -> Result<Self, LieError> {
        let (Some(det), Some(det_zero), Some(det_bound)) = (&vrd.det, &vrd.det_zero, &vrd.det_bound) else {
            return Err(LieError::Shape {
                what: "outputs of the MIMO linearization".into(),
                expected: format!("{} outputs (one per input)", sys.m()),
                got: vrd.outputs.len(),
            });
        };
        if det_zero.zero {
            return Err(LieError::SingularDecoupling {
                outputs: vrd
                    .outputs
                    .iter()
                    .map(|e| e.to_text())
                    .collect::<Vec<_>>()
                    .join(", "),
                rank: vrd.decoupling_rank,
                p: vrd.outputs.len(),
            });
        }
        let values = sys.bound_values();
        let mut checks = vec![];
        let mut method = vrd.method;
        let mut t = vec![];
        let mut chain_starts = vec![];
        for (i, h) in vrd.outputs.iter().enumerate() {
            chain_starts.push(t.len());
            for k in 0..vrd.r[i] {
                let lfk = &vrd.lf[i][k];
                t.push(lfk.clone());
                if k + 1 < vrd.r[i] {
                    for gj in &sys.g {
                        let (z, _) = zero_check_bound(&lie_derivative(lfk, gj, &sys.states), &values);
                        method = method.and(z.method);
                        checks.push(z);
                    }
                }
            }
            let _ = h;
        }
        method = method.and(det_zero.method);
        checks.push(det_zero.clone());
        Ok(Self {
            states: sys.states.clone(),
            outputs: vrd.outputs.clone(),
            r: vrd.r.clone(),
            t,
            chain_starts,
            a: vrd.decoupling.clone(),
            b: vrd.drift.clone(),
            det: det.clone(),
            det_bound: det_bound.clone(),
            singular_set: singular_set_of(det_bound, &sys.states),
            checks,
            method,
        })
    }

    /// $\sum_i r_i$, the dimension of the linear part.
    pub fn order(&self) -> usize {
        self.r.iter().sum()
    }

    /// `true` when $\sum_i r_i = n$: full input-state linearization (no zero dynamics).
    pub fn is_full_state(&self) -> bool {
        self.order() == self.states.len()
    }

    /// $A^{-1} = \mathrm{adj}(A) / \det A$ (cofactors by [`determinant`]).
    pub fn inverse_decoupling(&self) -> Vec<Vec<Expr>> {
        let m = self.a.len();
        (0..m)
            .map(|i| {
                (0..m)
                    .map(|j| {
                        let rows: Vec<usize> = (0..m).filter(|&r| r != j).collect();
                        let cols: Vec<usize> = (0..m).filter(|&c| c != i).collect();
                        let c = determinant(&submatrix(&self.a, &rows, &cols));
                        let c = if (i + j) % 2 == 0 { c } else { -c };
                        c / self.det.clone()
                    })
                    .collect()
            })
            .collect()
    }

    /// The linearizing feedback $u = A(x)^{-1}(v - b(x))$ as expressions in the states and `v`.
    ///
    /// # Panics
    /// When `v` does not have one symbol per output.
    #[track_caller]
    pub fn feedback(&self, v: &[Symbol]) -> Vec<Expr> {
        assert_eq!(v.len(), self.outputs.len(), "one new input v_i per output");
        let inv = self.inverse_decoupling();
        let w: Vec<Expr> = v
            .iter()
            .zip(&self.b)
            .map(|(vi, bi)| Expr::sym(vi.name()) - bi.clone())
            .collect();
        inv.iter()
            .map(|row| Expr::sum(row.iter().zip(&w).map(|(a, wi)| a.clone() * wi.clone())))
            .collect()
    }

    /// The Brunovsky pair $(A_c, B_c)$: block-diagonal chains of integrators of lengths $r_i$
    /// ($\sum r_i \times \sum r_i$ and $\sum r_i \times m$).
    pub fn brunovsky(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        brunovsky_chains(&self.r)
    }

    /// Checks the normal form as an identity in $x$ and $v$: with the new inputs as fresh
    /// symbols and $u = A^{-1}(v - b)$,
    /// $\frac{\partial T}{\partial x}\bigl(f + g\,u\bigr) - (A_c T + B_c v) \equiv 0$,
    /// entry by entry, by the zero test of `brunovsky-sym` (exact or randomized; the
    /// parameters stay symbols, so it holds for every parameter value).
    ///
    /// # Errors
    /// [`LieError::Shape`] when `sys` is not the system the linearization was built for.
    pub fn verify_normal_form(&self, sys: &ControlAffine) -> Result<MimoNormalFormCheck, LieError> {
        if sys.states != self.states || sys.m() != self.outputs.len() {
            return Err(LieError::Shape {
                what: "system of verify_normal_form".into(),
                expected: format!(
                    "the {} states and {} inputs of the linearization",
                    self.states.len(),
                    self.outputs.len()
                ),
                got: sys.n(),
            });
        }
        let v = fresh_symbols(sys, "v", self.outputs.len());
        let u = self.feedback(&v);
        let closed: Vec<Expr> = (0..sys.n())
            .map(|s| {
                Expr::sum(
                    std::iter::once(sys.f[s].clone())
                        .chain(sys.g.iter().zip(&u).map(|(gj, uj)| gj[s].clone() * uj.clone())),
                )
            })
            .collect();
        let mut residuals = vec![];
        let mut method = Method::Exact;
        let mut holds = true;
        for (i, &start) in self.chain_starts.iter().enumerate() {
            let ri = self.r[i];
            for k in 0..ri {
                let z = &self.t[start + k];
                let dz = lie_derivative(z, &closed, &sys.states);
                let target = if k + 1 < ri {
                    self.t[start + k + 1].clone()
                } else {
                    Expr::sym(v[i].name())
                };
                let check = ZeroCheck::of(&(dz - target));
                method = method.and(check.method);
                holds &= check.zero;
                residuals.push(check);
            }
        }
        Ok(MimoNormalFormCheck {
            residuals,
            holds,
            method,
            v,
        })
    }
}

/// The result of [`MimoLinearization::verify_normal_form`].
#[derive(Debug, Clone)]
pub struct MimoNormalFormCheck {
    /// The zero tests of $\dot z_k - (A_c z + B_c v)_k$, one per entry of $T$.
    pub residuals: Vec<ZeroCheck>,
    /// `true` when every residual is identically zero.
    pub holds: bool,
    /// How it was decided.
    pub method: Method,
    /// The symbols used for the new inputs $v$.
    pub v: Vec<Symbol>,
}

/// Block-diagonal chains of integrators: $A_c$ with ones on the superdiagonal inside each block
/// of length $r_i$, $B_c$ with a one in the last row of block $i$, column $i$.
///
/// # Examples
/// ```
/// let (a, b) = brunovsky_lie::brunovsky_chains(&[2, 1]);
/// assert_eq!(a[(0, 1)], 1.0);
/// assert_eq!(a[(1, 2)], 0.0); // no coupling between the chains
/// assert_eq!((b[(1, 0)], b[(2, 1)]), (1.0, 1.0));
/// ```
pub fn brunovsky_chains(r: &[usize]) -> (DMatrix<f64>, DMatrix<f64>) {
    let n: usize = r.iter().sum();
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, r.len());
    let mut start = 0;
    for (i, &ri) in r.iter().enumerate() {
        for k in 0..ri.saturating_sub(1) {
            a[(start + k, start + k + 1)] = 1.0;
        }
        if ri > 0 {
            b[(start + ri - 1, i)] = 1.0;
        }
        start += ri;
    }
    (a, b)
}

/// `count` symbols `{stem}1..` that are not names of `sys` (an underscore appended until free).
pub(crate) fn fresh_symbols(sys: &ControlAffine, stem: &str, count: usize) -> Vec<Symbol> {
    let taken = |name: &str| {
        sys.states
            .iter()
            .chain(&sys.inputs)
            .chain(sys.params.keys())
            .any(|s| s.name() == name)
    };
    (1..=count)
        .map(|i| {
            let mut name = format!("{stem}{i}");
            while taken(&name) {
                name.push('_');
            }
            Symbol::new(&name)
        })
        .collect()
}

/// An output's index and its row of the decoupling matrix.
type IndexRow = (usize, Vec<Expr>);

/// One candidate tried by [`search_mimo_outputs`].
#[derive(Debug, Clone, PartialEq)]
pub struct MimoCandidate {
    /// The outputs.
    pub outputs: Vec<Expr>,
    /// Their indices (first order at which an input appears), when every output has one below
    /// the largest controllability index.
    pub indices: Option<Vec<usize>>,
    /// `true` when they linearize: indices summing to $n$ and $\det A \not\equiv 0$.
    pub linearizing: bool,
    /// Why not, or what was found.
    pub note: String,
}

/// The result of [`search_mimo_outputs`].
#[derive(Debug, Clone, PartialEq)]
pub struct MimoOutputSearch {
    /// The controllability indices the relative degrees must match (up to order).
    pub indices: Vec<usize>,
    /// The first linearizing outputs found.
    pub found: Option<Vec<Expr>>,
    /// Every candidate tried, in order.
    pub tried: Vec<MimoCandidate>,
    /// How the decisions on the candidates were made.
    pub method: Method,
}

/// Searches linearizing outputs $h_1, \dots, h_m$ for full input-state linearization: outputs
/// whose relative degrees are the controllability indices `indices` (up to order, so
/// $\sum r_i = n$) and whose decoupling matrix is nonsingular. Candidates, in order: `first`
/// (e.g. the outputs of a system file) when it has $m$ entries, then every set of $m$ distinct
/// states, then sums and differences $x_a \pm x_b$ of pairs of states together with single
/// states; at most `max_candidates` are tried. Each is checked exactly: for every output the
/// first $k$ with $L_{g_j} L_f^k h \not\equiv 0$ for some $j$ (the zero tests of `brunovsky-sym`,
/// at most $\kappa_1$ orders), then $\det A \not\equiv 0$.
///
/// # Errors
/// Output errors for a `first` candidate that uses inputs or unknown names.
pub fn search_mimo_outputs(
    sys: &ControlAffine,
    indices: &[usize],
    first: &[Expr],
    max_candidates: usize,
) -> Result<MimoOutputSearch, LieError> {
    let n = sys.n();
    let m = sys.m();
    let k1 = indices.iter().copied().max().unwrap_or(0);
    let values = sys.bound_values();
    let mut method = Method::Exact;
    // per-output index and decoupling row, cached across candidates
    let mut cache: Vec<(Expr, Option<IndexRow>)> = vec![];
    let mut index_of = |h: &Expr, method: &mut Method| -> Option<(usize, Vec<Expr>)> {
        if let Some((_, r)) = cache.iter().find(|(e, _)| e == h) {
            return r.clone();
        }
        let mut chain = crate::lie::LieChain::new(h.clone(), sys.f.clone(), sys.states.clone());
        let mut out = None;
        for k in 0..k1 {
            let row: Vec<Expr> = sys.g.iter().map(|gj| chain.lg_lf(gj, k)).collect();
            let mut any = false;
            for e in &row {
                let (z, _) = zero_check_bound(e, &values);
                *method = method.and(z.method);
                any |= !z.zero;
            }
            if any {
                out = Some((k + 1, row));
                break;
            }
        }
        cache.push((h.clone(), out.clone()));
        out
    };
    let mut candidates: Vec<Vec<Expr>> = vec![];
    if first.len() == m {
        for h in first {
            crate::reldeg::check_output(sys, h)?;
        }
        candidates.push(first.to_vec());
    }
    let xs: Vec<Expr> = sys.states.iter().map(|s| Expr::sym(s.name())).collect();
    for set in subsets(n, m) {
        candidates.push(set.iter().map(|&i| xs[i].clone()).collect());
    }
    let mut combos: Vec<Expr> = xs.clone();
    for a in 0..n {
        for b in a + 1..n {
            combos.push(xs[a].clone() + xs[b].clone());
            combos.push(xs[a].clone() - xs[b].clone());
        }
    }
    if m <= 2 {
        for set in subsets(combos.len(), m) {
            if set.iter().all(|&i| i < n) {
                continue; // plain states: already listed
            }
            candidates.push(set.iter().map(|&i| combos[i].clone()).collect());
            if candidates.len() > max_candidates {
                break;
            }
        }
    }
    let mut wanted = indices.to_vec();
    wanted.sort_unstable();
    let mut tried = vec![];
    let mut found = None;
    for cand in candidates.into_iter().take(max_candidates) {
        let mut rs = vec![];
        let mut rows = vec![];
        let mut ok = true;
        for h in &cand {
            match index_of(h, &mut method) {
                Some((r, row)) => {
                    rs.push(r);
                    rows.push(row);
                }
                None => {
                    ok = false;
                    break;
                }
            }
        }
        if !ok {
            tried.push(MimoCandidate {
                outputs: cand,
                indices: None,
                linearizing: false,
                note: format!("an output has no index up to order {k1} (the largest controllability index)"),
            });
            continue;
        }
        let mut sorted = rs.clone();
        sorted.sort_unstable();
        if sorted != wanted {
            tried.push(MimoCandidate {
                outputs: cand,
                indices: Some(rs.clone()),
                linearizing: false,
                note: format!("indices {rs:?} are not the controllability indices {indices:?}"),
            });
            continue;
        }
        let rank = generic_ranks(std::slice::from_ref(&rows)).pop().flatten();
        let (full, note) = match rank {
            Some((r, meth)) => {
                method = method.and(meth);
                (
                    r == m,
                    format!("decoupling matrix of generic rank {r} of {m} ({meth})"),
                )
            }
            None => {
                let d = determinant(&rows);
                let (z, _) = zero_check_bound(&d, &values);
                method = method.and(z.method);
                (
                    !z.zero,
                    format!(
                        "det A zero test: {} ({})",
                        if z.zero { "zero" } else { "non-zero" },
                        z.method
                    ),
                )
            }
        };
        let linearizing = full;
        tried.push(MimoCandidate {
            outputs: cand.clone(),
            indices: Some(rs),
            linearizing,
            note,
        });
        if linearizing {
            found = Some(cand);
            break;
        }
    }
    Ok(MimoOutputSearch {
        indices: indices.to_vec(),
        found,
        tried,
        method,
    })
}

//! Relative degree (SISO) and vector relative degree with the decoupling matrix (MIMO).
//!
//! SISO: $y = h(x)$ has relative degree $r$ when $L_g L_f^k h \equiv 0$ for
//! $k < r - 1$ and $L_g L_f^{r-1} h \not\equiv 0$; then
//! $y^{(r)} = L_f^r h + L_g L_f^{r-1} h\, u$. The relative degree is *defined*
//! at $x$ only where the leading coefficient $L_g L_f^{r-1} h(x) \neq 0$.
//!
//! MIMO: output $h_i$ has index $r_i$ when some $L_{g_j} L_f^{r_i-1} h_i \not\equiv 0$
//! and all $L_{g_j} L_f^{k} h_i \equiv 0$ for $k < r_i - 1$; the decoupling matrix is
//! $A_{ij}(x) = L_{g_j} L_f^{r_i - 1} h_i(x)$, and $(r_1, \dots, r_p)$ is the vector
//! relative degree where $A(x)$ is nonsingular.
//!
//! ## References
//! Isidori 1995, §4.1 and §5.1; Khalil 2002, §13.2.

use brunovsky_sym::Expr;

use crate::distribution::{MAX_LISTED_POINTS, check_point};
use crate::lie::{LieChain, determinant, lie_derivative};
use crate::numeric::{NumFn, PointRank, RankTolerance};
use crate::region::{Region, SampledParams};
use crate::singular::{SingularSetScan, scan};
use crate::system::{ControlAffine, zero_check_bound};
use crate::{LieError, Method, ZeroCheck};

/// The relative degree of a SISO output and where it is not defined.
#[derive(Debug, Clone, PartialEq)]
pub struct RelativeDegree {
    /// The output $h$.
    pub output: Expr,
    /// The relative degree $r$ (generic: the leading coefficient is not identically
    /// zero — decided with the system's bound parameter values substituted, see
    /// [`ControlAffine::bound_values`]).
    pub r: usize,
    /// $L_f^k h$ for $k = 0..=r$.
    pub lf: Vec<Expr>,
    /// The zero tests of $L_g L_f^k h$ for $k = 0..r-1$ (the last one is the leading
    /// coefficient, non-zero): `expr` is the formula, `zero` the decision with the
    /// bound parameter values (see `zero_for_values`).
    pub lg_lf: Vec<ZeroCheck>,
    /// The leading coefficient $L_g L_f^{r-1} h$ (the formula, with the parameters as symbols).
    pub leading: Expr,
    /// The leading coefficient with the system's bound parameter values substituted
    /// (equal to `leading` when no parameter is bound): what the decisions use.
    pub leading_bound: Expr,
    /// The `k` for which $L_g L_f^k h$ is not identically zero as a formula but
    /// vanishes for the system's bound parameter values (so `r` is larger than
    /// for generic parameters; e.g. Khalil's $a \sin x_2$ with `a = 0`).
    pub zero_for_values: Vec<usize>,
    /// `true` when the leading coefficient (with the bound values) depends on the states.
    pub leading_depends_on_states: bool,
    /// How the zero tests were decided.
    pub method: Method,
    /// When a region was given: its sampled points where
    /// $|L_g L_f^{r-1} h(x)| \le \mathrm{rtol}\cdot\max_{\text{sample}} |L_g L_f^{r-1} h|$
    /// — the relative degree is not defined there (at most
    /// [`MAX_LISTED_POINTS`] listed).
    pub undefined_at: Vec<Vec<f64>>,
    /// How many sampled points have an undefined relative degree.
    pub undefined_count: usize,
    /// Number of sampled points (0 without a region).
    pub points: usize,
    /// Parameter values used for sampling.
    pub params: SampledParams,
    /// When a region was given: the scan of the leading coefficient over the
    /// sample — where it changes sign (then it vanishes, or has a pole, inside the
    /// region; located by bisection), its smallest relative value, and whether
    /// its zero set is excluded (only when it is free of the states).
    pub leading_scan: Option<SingularSetScan>,
}

/// The relative degree of `h` for a single-input `sys`, decided with the exact
/// zero test, and (given a region) where it is undefined.
///
/// # Errors
/// [`LieError::InvalidTolerance`] when `tol` fails [`RankTolerance::validate`];
/// [`LieError::NotSingleInput`]; [`LieError::NoRelativeDegree`] when
/// $L_g L_f^k h \equiv 0$ for all $k < n$; region errors.
///
/// # Examples
/// ```
/// use brunovsky_lie::{ControlAffine, RankTolerance, relative_degree};
/// use brunovsky_sym::{Expr, Symbol};
/// // double integrator, y = x1: r = 2, L_g L_f h = 1
/// let sys = ControlAffine::new("di", vec![Symbol::new("x1"), Symbol::new("x2")], vec![Symbol::new("u")],
///     vec![Expr::sym("x2"), Expr::zero()], vec![vec![Expr::zero(), Expr::one()]], vec![], Default::default()).unwrap();
/// let rd = relative_degree(&sys, &Expr::sym("x1"), None, RankTolerance::default()).unwrap();
/// assert_eq!(rd.r, 2);
/// assert_eq!(rd.leading, Expr::one());
/// ```
pub fn relative_degree(
    sys: &ControlAffine,
    h: &Expr,
    region: Option<&Region>,
    tol: RankTolerance,
) -> Result<RelativeDegree, LieError> {
    tol.validate()?;
    if sys.m() != 1 {
        return Err(LieError::NotSingleInput {
            what: "relative_degree".into(),
            inputs: sys.m(),
        });
    }
    check_output(sys, h)?;
    let n = sys.n();
    let values = sys.bound_values();
    let mut chain = LieChain::new(h.clone(), sys.f.clone(), sys.states.clone());
    let mut checks = vec![];
    let mut method = Method::Exact;
    let mut r = None;
    let mut zero_for_values = vec![];
    for k in 0..n {
        let c = chain.lg_lf(&sys.g[0], k);
        let (z, only_values) = zero_check_bound(&c, &values);
        if only_values {
            zero_for_values.push(k);
        }
        method = method.and(z.method);
        let zero = z.zero;
        checks.push(z);
        if !zero {
            r = Some(k + 1);
            break;
        }
    }
    let Some(r) = r else {
        return Err(LieError::NoRelativeDegree {
            output: h.to_string(),
            n,
            method,
        });
    };
    let lf: Vec<Expr> = (0..=r).map(|k| chain.lf(k).clone()).collect();
    let leading = checks.last().expect("r >= 1").expr.clone();
    let leading_bound = if values.is_empty() {
        leading.clone()
    } else {
        leading.subs(&values)
    };
    let leading_depends_on_states = sys.states.iter().any(|s| leading_bound.depends_on(s));
    let mut out = RelativeDegree {
        output: h.clone(),
        r,
        lf,
        lg_lf: checks,
        leading: leading.clone(),
        leading_bound: leading_bound.clone(),
        zero_for_values,
        leading_depends_on_states,
        method,
        undefined_at: vec![],
        undefined_count: 0,
        points: 0,
        params: SampledParams::default(),
        leading_scan: None,
    };
    if let Some(region) = region {
        let sample = region.sample(sys)?;
        out.leading_scan = Some(scan(
            &leading_bound,
            &sys.states,
            &sample,
            &region.bounds,
            tol.rtol,
        )?);
        let mut nf = NumFn::new(std::slice::from_ref(&leading), &sys.states, &sample.params)?;
        nf.expect_evaluations(sample.points.len());
        let vals: Vec<f64> = sample.points.iter().map(|x| nf.eval_vec(x)[0]).collect();
        let scale = vals.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut undefined = vec![];
        for (x, v) in sample.points.iter().zip(&vals) {
            if !v.is_finite() || v.abs() <= tol.rtol * scale {
                undefined.push(x.clone());
            }
        }
        out.undefined_count = undefined.len();
        undefined.truncate(MAX_LISTED_POINTS);
        out.undefined_at = undefined;
        out.points = sample.points.len();
        out.params = SampledParams::from(&sample);
    }
    Ok(out)
}

/// The vector relative degree and decoupling matrix of a multi-output system.
#[derive(Debug, Clone, PartialEq)]
pub struct VectorRelativeDegree {
    /// The outputs $h_i$.
    pub outputs: Vec<Expr>,
    /// The indices $r_i$.
    pub r: Vec<usize>,
    /// $L_f^k h_i$, $k = 0..=r_i$, per output.
    pub lf: Vec<Vec<Expr>>,
    /// The decoupling matrix $A_{ij} = L_{g_j} L_f^{r_i-1} h_i$ ($p \times m$).
    pub decoupling: Vec<Vec<Expr>>,
    /// $b_i = L_f^{r_i} h_i$, so that $y_i^{(r_i)} = b_i + \sum_j A_{ij} u_j$.
    pub drift: Vec<Expr>,
    /// $\det A$ when square.
    pub det: Option<Expr>,
    /// The zero test of $\det A$ (when square).
    pub det_zero: Option<ZeroCheck>,
    /// $\det A$ with the system's bound parameter values substituted (when square).
    pub det_bound: Option<Expr>,
    /// The generic rank of $A$ (largest minor not identically zero, with the bound
    /// parameter values; `None` when the minors exceeded the size budget, then the
    /// largest sampled rank is used for `exists`).
    pub decoupling_rank: Option<usize>,
    /// `true` when $A(x)$ has full row rank $p$ (for $p = m$: $\det A \not\equiv 0$)
    /// somewhere, so the vector relative degree $(r_1, \dots, r_p)$ exists on the open
    /// set $\{\mathrm{rank}\, A(x) = p\}$. `false`: $A$ is singular everywhere and
    /// there is **no** vector relative degree; `r` then only lists the per-output
    /// indices (the first order at which some input appears in each output).
    pub exists: bool,
    /// When the vector relative degree exists but $\det A$ depends on the states: the
    /// formula of $\det A$ (bound values substituted) whose zero set
    /// $\{x : \det A(x) = 0\}$ is where it is not defined (`None` for $p \ne m$, a
    /// state-free determinant, or when it does not exist).
    pub singular_set: Option<Expr>,
    /// How the indices were decided.
    pub method: Method,
    /// Sampled points where $A(x)$ loses rank (at most [`MAX_LISTED_POINTS`]).
    pub singular_points: Vec<PointRank>,
    /// How many sampled points are singular.
    pub singular_count: usize,
    /// Number of sampled points (0 without a region).
    pub points: usize,
    /// Parameter values used for sampling.
    pub params: SampledParams,
}

/// The vector relative degree $(r_1, \dots, r_p)$ and decoupling matrix of
/// `outputs` for `sys` (any number of inputs).
///
/// # Errors
/// [`LieError::InvalidTolerance`] when `tol` fails [`RankTolerance::validate`];
/// [`LieError::NoRelativeDegree`] when some output is unaffected by every input
/// up to order `n`; region errors.
pub fn vector_relative_degree(
    sys: &ControlAffine,
    outputs: &[Expr],
    region: Option<&Region>,
    tol: RankTolerance,
) -> Result<VectorRelativeDegree, LieError> {
    tol.validate()?;
    let n = sys.n();
    let values = sys.bound_values();
    let mut r = vec![];
    let mut lf = vec![];
    let mut decoupling = vec![];
    let mut drift = vec![];
    let mut method = Method::Exact;
    for h in outputs {
        check_output(sys, h)?;
        let mut chain = LieChain::new(h.clone(), sys.f.clone(), sys.states.clone());
        let mut found = None;
        for k in 0..n {
            let row: Vec<Expr> = sys.g.iter().map(|gj| chain.lg_lf(gj, k)).collect();
            let mut any = false;
            for e in &row {
                let (z, _) = zero_check_bound(e, &values);
                method = method.and(z.method);
                any |= !z.zero;
            }
            if any {
                found = Some((k + 1, row));
                break;
            }
        }
        let Some((ri, row)) = found else {
            return Err(LieError::NoRelativeDegree {
                output: h.to_string(),
                n,
                method,
            });
        };
        r.push(ri);
        lf.push((0..=ri).map(|k| chain.lf(k).clone()).collect::<Vec<_>>());
        drift.push(chain.lf(ri).clone());
        decoupling.push(row);
    }
    let (det, det_zero, det_bound) = if outputs.len() == sys.m() {
        let d = determinant(&decoupling);
        let (z, _) = zero_check_bound(&d, &values);
        let db = if values.is_empty() {
            d.clone()
        } else {
            d.subs(&values)
        };
        (Some(d), Some(z), Some(db))
    } else {
        (None, None, None)
    };
    let p = outputs.len();
    let symbolic = crate::distribution::symbolic_rank_with(&decoupling, &values);
    method = method.and(symbolic.method);
    // square: the exact zero test of det A decides; otherwise the generic rank of A
    let exists_symbolic = match (&det_zero, symbolic.rank) {
        (Some(z), _) => Some(!z.zero),
        (None, Some(rk)) => Some(rk == p && p <= sys.m()),
        (None, None) => None,
    };
    let singular_set = match (&det_bound, exists_symbolic) {
        (Some(db), Some(true)) if sys.states.iter().any(|s| db.depends_on(s)) => Some(db.clone()),
        _ => None,
    };
    let mut out = VectorRelativeDegree {
        outputs: outputs.to_vec(),
        r,
        lf,
        decoupling,
        drift,
        det,
        det_zero,
        det_bound,
        decoupling_rank: symbolic.rank,
        exists: exists_symbolic.unwrap_or(false),
        singular_set,
        method,
        singular_points: vec![],
        singular_count: 0,
        points: 0,
        params: SampledParams::default(),
    };
    if let Some(region) = region {
        let sample = region.sample(sys)?;
        let flat: Vec<Expr> = out.decoupling.concat();
        let mut nf = NumFn::new(&flat, &sys.states, &sample.params)?;
        nf.expect_evaluations(sample.points.len());
        let m = sys.m();
        let full = p.min(m);
        let mut singular = vec![];
        let mut mats = vec![];
        for x in &sample.points {
            check_point(x, n)?;
            let v = nf.eval_vec(x);
            mats.push(
                (0..p)
                    .map(|i| v[i * m..(i + 1) * m].to_vec())
                    .collect::<Vec<Vec<f64>>>(),
            );
        }
        // the decision is invariant to the units of the outputs (rows) and inputs (columns)
        let (row_scale, col_scale) = crate::numeric::equilibration_scales(&mats);
        let infos = crate::distribution::per_point(&sample.points, &mats, |x, rows| {
            crate::numeric::numeric_rank_scaled(rows, &row_scale, &col_scale, tol)
                .map_err(|e| crate::distribution::at_point(e, x))
        })?;
        for (x, info) in sample.points.iter().zip(infos) {
            if info.rank < full {
                singular.push(PointRank { x: x.clone(), info });
            }
        }
        out.singular_count = singular.len();
        if exists_symbolic.is_none() {
            // the minors were too large to test: A has full row rank somewhere on the sample
            out.exists = p <= m && singular.len() < sample.points.len();
        }
        singular.truncate(MAX_LISTED_POINTS);
        out.singular_points = singular;
        out.points = sample.points.len();
        out.params = SampledParams::from(&sample);
    }
    Ok(out)
}

/// An output may use states and parameters only.
pub(crate) fn check_output(sys: &ControlAffine, h: &Expr) -> Result<(), LieError> {
    for s in h.free_symbols() {
        if sys.inputs.contains(&s) {
            return Err(LieError::InputInField {
                name: s.name().to_string(),
                field: "output".into(),
            });
        }
        if !sys.states.contains(&s) && !sys.params.contains_key(&s) {
            return Err(LieError::UnknownSymbol {
                name: s.name().to_string(),
                field: "output".into(),
            });
        }
    }
    Ok(())
}

/// $L_g h$ for each input field: a helper for callers building their own chains.
pub fn lg(sys: &ControlAffine, h: &Expr) -> Vec<Expr> {
    sys.g
        .iter()
        .map(|gj| lie_derivative(h, gj, &sys.states))
        .collect()
}

//! The controllability matrix of a control-affine system,
//! $M(x) = [g, \mathrm{ad}_f g, \dots, \mathrm{ad}_f^{n-1} g]$, its determinant
//! and the singular set $\{x : \det M(x) = 0\}$.
//!
//! For several inputs the columns are $\mathrm{ad}_f^k g_j$, $j = 1..m$, grouped by `k`, and the
//! matrix $[\mathrm{ad}_f^k g_j]_{k < n}$ is $n \times nm$ (no determinant). Its columns are formed
//! only as far as its rank needs: $k = 0, 1, \dots, K$ with $K$ the first order at which the
//! columns reach rank $n$ generically and at every sample point (further columns cannot raise a
//! rank that is already $n$), or $K = n - 1$ (the whole matrix) when they do not. The fields
//! $\mathrm{ad}_f^k g$ grow quickly with $k$: a 12-state, 4-input system reaches rank 12 at
//! $K = 2$, and forming all of $k \le 11$ took 30 s of its analysis.

use brunovsky_sym::Expr;

use crate::distribution::{Distribution, RegionRank, columns_to_rows};
use crate::lie::{BracketTable, ad_chain, determinant, tidy};
use crate::mimo::generic_ranks_with_witness;
use crate::numeric::RankTolerance;
use crate::region::Region;
use crate::system::{ControlAffine, zero_check_bound};
use crate::{LieError, Method, ZeroCheck};

/// The controllability matrix and what it implies over a region.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllabilityReport {
    /// The columns $\mathrm{ad}_f^k g_j$ ($k = 0..=$ [`Self::k_max`]; for each `k` all inputs
    /// `j`).
    pub columns: Vec<Vec<Expr>>,
    /// The largest order `k` among the columns: $n - 1$ for one input; for several, the first
    /// order at which the columns have rank $n$ generically and at every sample point (the
    /// rank of the whole $[\mathrm{ad}_f^k g_j]_{k < n}$, which cannot exceed $n$), else $n - 1$.
    pub k_max: usize,
    /// The matrix $M$ as rows ($n \times m (k_{max} + 1)$).
    pub matrix: Vec<Vec<Expr>>,
    /// $\det M$ when $M$ is square (single input), simplified.
    pub det: Option<Expr>,
    /// The zero test of $\det M$ ($\det M \equiv 0$ means rank $< n$ everywhere),
    /// decided with the system's bound parameter values substituted
    /// ([`ControlAffine::bound_values`]); its `expr` is the formula.
    pub det_zero: Option<ZeroCheck>,
    /// $\det M$ with the bound parameter values substituted (what the decisions
    /// and the singular-set scan use; equal to `det` when nothing is bound).
    pub det_bound: Option<Expr>,
    /// `true` when the formula $\det M$ is not identically zero but vanishes for
    /// the bound parameter values (e.g. Khalil's $a \cos x_2$ with `a = 0`).
    pub det_zero_for_values: bool,
    /// `true` when $\det M$ (with the bound values) depends on the states (so the
    /// singular set $\{\det M = 0\}$ may cut the region); `false` when it is a
    /// constant or a function of the parameters only, or identically zero.
    pub det_depends_on_states: bool,
    /// `true` when $M$ has full rank $n$ generically (exactly when decided so).
    pub full_rank: bool,
    /// How `full_rank` was decided.
    pub method: Method,
    /// The numeric ranks over the region: points where $\mathrm{rank}\, M(x) < n$ are in
    /// `region.deficient`. Of the columns formed: with several inputs and `k_max < n - 1` the
    /// ranks, deficient and undefined points are the whole matrix's (rank $n$ everywhere on the
    /// sample, and $f$, $g$ and their Jacobians finite there), but the singular values, the
    /// scales, the witness and the number of points evaluated describe the smaller matrix.
    pub region: RegionRank,
}

/// Builds the controllability matrix of `sys` and decides its rank over `region`.
///
/// Rank $n$ is *exact* when the symbolic rank (largest non-zero minor, here
/// $\det M$ for one input) is decided by the exact zero test. Points of the
/// region where the numeric rank drops below $n$ are listed in
/// `region.deficient`; for a state-dependent $\det M$ these approximate the
/// singular set.
///
/// # Errors
/// [`LieError::InvalidTolerance`] when `tol` fails [`RankTolerance::validate`]; a region that does not match the states, or a non-finite value.
///
/// # Examples
/// ```
/// use brunovsky_lie::{ControlAffine, Region, RankTolerance, controllability};
/// use brunovsky_sym::{Expr, Symbol};
/// // double integrator x1' = x2, x2' = u
/// let sys = ControlAffine::new("di", vec![Symbol::new("x1"), Symbol::new("x2")], vec![Symbol::new("u")],
///     vec![Expr::sym("x2"), Expr::zero()], vec![vec![Expr::zero(), Expr::one()]], vec![], Default::default()).unwrap();
/// let c = controllability(&sys, &Region::cube(2, -1.0, 1.0).unwrap(), RankTolerance::default()).unwrap();
/// assert!(c.full_rank);
/// assert_eq!(c.det, Some(Expr::one()));
/// ```
pub fn controllability(
    sys: &ControlAffine,
    region: &Region,
    tol: RankTolerance,
) -> Result<ControllabilityReport, LieError> {
    tol.validate()?;
    let n = sys.n();
    let m = sys.m();
    let (columns, k_max, region_rank) = if m == 1 {
        let columns = ad_chain(&sys.f, &sys.g[0], n.saturating_sub(1), &sys.states);
        let region_rank = Distribution::new(sys, columns.clone())?.region_rank(region, tol)?;
        (columns, n.saturating_sub(1), region_rank)
    } else {
        grown_columns(sys, region, tol)?
    };
    let matrix = columns_to_rows(&columns, n);
    let values = sys.bound_values();
    let mut det_bound = None;
    let mut det_zero_for_values = false;
    let (det, det_zero, det_depends_on_states, full_rank, method) = if m == 1 {
        let d = determinant(&matrix);
        let (z, only_values) = zero_check_bound(&d, &values);
        det_zero_for_values = only_values;
        let db = if values.is_empty() {
            d.clone()
        } else {
            d.subs(&values)
        };
        let dep = !z.zero && sys.states.iter().any(|s| db.depends_on(s));
        det_bound = Some(db);
        let full = !z.zero;
        let method = z.method;
        (Some(d), Some(z), dep, full, method)
    } else {
        let sr = &region_rank.symbolic;
        match sr.rank {
            Some(r) => (None, None, true, r == n, sr.method),
            None => (None, None, true, region_rank.max_rank == n, region_rank.method),
        }
    };
    Ok(ControllabilityReport {
        columns,
        k_max,
        matrix,
        det,
        det_zero,
        det_bound,
        det_zero_for_values,
        det_depends_on_states,
        full_rank,
        method,
        region: region_rank,
    })
}

/// The columns $\mathrm{ad}_f^k g_j$, $k = 0..=K$, of a multi-input system, with $K$ grown until
/// their rank is $n$ generically (the randomized modular rank, or the minors) and on the whole
/// sample (no deficient or undefined point), or $K = n - 1$; and the region rank of those
/// columns (the whole matrix's: rank $n$ of a subset of its columns is its rank).
fn grown_columns(
    sys: &ControlAffine,
    region: &Region,
    tol: RankTolerance,
) -> Result<(Vec<Vec<Expr>>, usize, RegionRank), LieError> {
    let n = sys.n();
    let mut table = BracketTable::new(vec![sys.f.clone()], sys.states.clone());
    let mut last: Vec<usize> = sys
        .g
        .iter()
        .map(|gj| table.push(gj.iter().cloned().map(tidy).collect()))
        .collect();
    let mut columns: Vec<Vec<Expr>> = last.iter().map(|&i| table.field(i).to_vec()).collect();
    // Stopping early drops the later columns' undefined points: only where f, g and their
    // Jacobians are finite on the whole sample. After one prefix of generic rank n that is
    // deficient or undefined somewhere, the whole matrix decides (no region rank per order).
    let mut may_stop = smooth_on_sample(sys, region);
    let mut k = 0;
    loop {
        let last_order = k + 1 >= n;
        let generic_full = last_order
            || (may_stop
                && generic_ranks_with_witness(&[columns_to_rows(&columns, n)])
                    .pop()
                    .flatten()
                    .is_some_and(|(r, _, _)| r >= n));
        if generic_full {
            let region_rank = Distribution::new(sys, columns.clone())?.region_rank(region, tol)?;
            let everywhere = region_rank.generic_rank >= n
                && region_rank.deficient_count == 0
                && region_rank.undefined_count == 0;
            if last_order || everywhere {
                return Ok((columns, k, region_rank));
            }
            may_stop = false;
        }
        k += 1;
        for idx in last.iter_mut() {
            let next = table.bracket(0, *idx);
            *idx = table.push(next);
            columns.push(table.field(*idx).to_vec());
        }
    }
}

/// `true` when $f$, the $g_j$ and their Jacobians are finite at every point of `region`'s whole
/// sample ([`Region::points`]) with the system's bound parameter values (`false` when a
/// parameter has none). The columns $\mathrm{ad}_f^k g_j$ are built from derivatives of these,
/// so a prefix of the controllability matrix (or of the accessibility chains) may stand for the
/// whole only where they are defined; a point where only a second or higher derivative is
/// undefined is not seen.
pub(crate) fn smooth_on_sample(sys: &ControlAffine, region: &Region) -> bool {
    if sys.params.values().any(Option::is_none) {
        return false;
    }
    let values = sys.bound_values();
    let mut exprs = vec![];
    for field in std::iter::once(&sys.f).chain(sys.g.iter()) {
        for e in field {
            let e = if values.is_empty() {
                e.clone()
            } else {
                e.subs(&values)
            };
            for x in &sys.states {
                exprs.push(e.diff(x));
            }
            exprs.push(e);
        }
    }
    let Ok(prog) = brunovsky_sym::compile(&exprs, &sys.states) else {
        return false;
    };
    let mut ev = prog.evaluator();
    let mut out = vec![0.0; exprs.len()];
    region.points().iter().all(|p| {
        ev.eval(p, &mut out);
        out.iter().all(|v| v.is_finite())
    })
}

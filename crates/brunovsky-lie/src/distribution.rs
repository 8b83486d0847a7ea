//! Distributions $\Delta(x) = \mathrm{span}\{v_1(x), \dots, v_k(x)\}$: rank at
//! a point, generic rank, involutivity.
//!
//! A distribution is *involutive* when it is closed under the Lie bracket:
//! $\lbrack v_i, v_j\rbrack(x) \in \Delta(x)$ for all $i, j$, i.e.
//! $\mathrm{rank}\,[v_1, \dots, v_k, [v_i, v_j]] = \mathrm{rank}\,[v_1, \dots, v_k]$.
//!
//! ## How it is decided
//! *Exactly* when the symbolic zero test decides: the symbolic rank $r$ is the
//! size of the largest minor of $[v_1 \dots v_k]$ that is not identically zero,
//! and $[v_i, v_j] \in \Delta$ generically iff every $(r+1)\times(r+1)$ minor of
//! $[v_1 \dots v_k \; [v_i, v_j]]$ that uses the bracket column vanishes
//! identically. *Sampled* otherwise (or when the minors grow past a size
//! budget): at every point of a [`Region`] the numeric ranks (faer singular
//! values, [`RankTolerance`]) of $\Delta(x)$ and of $\Delta(x)$ with all brackets
//! are compared. The sampled pass always runs, to name points where the rank
//! drops (the distribution is singular there) or where a bracket leaves it.
//!
//! ## References
//! A. Isidori, *Nonlinear Control Systems*, 3rd ed., Springer 1995, §1.3 and §4.2;
//! H. K. Khalil, *Nonlinear Systems*, 3rd ed., Prentice Hall 2002, §13.2.

use std::collections::BTreeMap;

use brunovsky_sym::modular::{ModularRank, modular_ranks};
use brunovsky_sym::{Expr, Symbol};

use crate::lie::{
    BracketTable, SIMPLIFIED_MINORS_UP_TO, determinant, minor_count, submatrix, subset_count, subsets,
};
use crate::numeric::{
    NumFn, PointRank, RankInfo, RankTolerance, equilibration_scales, numeric_rank, numeric_rank_scaled,
};
use crate::region::{Region, Sample, SampledParams};
use crate::system::ControlAffine;
use crate::{LieError, Method, ZeroCheck};

/// Largest DAG size of a minor that the exact path still tests; beyond it the
/// decision is left to sampling (minors of large non-constant fields grow
/// combinatorially).
pub const MINOR_NODE_BUDGET: usize = 50_000;
/// Largest number of minors the exact path tests before leaving the decision to sampling.
pub const MINOR_COUNT_BUDGET: usize = 2_000;
/// At most this many failing points are listed in a verdict (the count is always given).
pub const MAX_LISTED_POINTS: usize = 32;

/// A distribution $\mathrm{span}\{v_1, \dots, v_k\}$ of vector fields on $\mathbb{R}^n$.
#[derive(Debug, Clone)]
pub struct Distribution {
    /// Coordinates `x`.
    pub states: Vec<Symbol>,
    /// Parameters the fields may use (bound or symbolic), as in [`ControlAffine::params`].
    pub params: BTreeMap<Symbol, Option<f64>>,
    /// The generating fields `v_j`, each with one entry per state.
    pub fields: Vec<Vec<Expr>>,
}

/// The symbolic (generic) rank of a matrix of expressions: the size of its
/// largest minor that is not identically zero.
#[derive(Debug, Clone, PartialEq)]
pub struct SymbolicRank {
    /// The generic rank (`None` when the minors exceeded the budget).
    pub rank: Option<usize>,
    /// A non-zero minor of size `rank` (its determinant), when `rank > 0`.
    pub witness: Option<Expr>,
    /// How it was decided.
    pub method: Method,
}

/// The rank of a distribution over a region.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionRank {
    /// The symbolic rank, where the exact path decided it.
    pub symbolic: SymbolicRank,
    /// The reference rank: the symbolic rank when decided, else `max_rank`.
    pub generic_rank: usize,
    /// The largest numeric rank met on the sample.
    pub max_rank: usize,
    /// Points where the numeric rank is below `generic_rank` (the distribution is
    /// singular there); at most [`MAX_LISTED_POINTS`] are listed.
    pub deficient: Vec<PointRank>,
    /// How many sampled points are deficient (listed or not).
    pub deficient_count: usize,
    /// The smallest ratio $\sigma_{r}/\sigma_1$ (with $r$ = `max_rank`) over the full-rank points:
    /// how close the sample came to losing rank.
    pub min_relative_sigma: f64,
    /// How many points were evaluated.
    pub points: usize,
    /// Whether the exact analysis settled the rank on the whole box before sampling (the
    /// rank is then `generic_rank` at every point, and the sample is the region's
    /// [`Region::cross_check`]: a numeric cross-check with no singular set to locate).
    pub settled: Settled,
    /// The method of the sampled part.
    pub method: Method,
    /// Parameter values used for sampling.
    pub params: SampledParams,
    /// The row scales applied before every SVD of the region (see
    /// [`crate::numeric::equilibration_scales`]): the rank decisions are those of
    /// $D_r^{-1} [v_1 \dots v_k]{(x)} D_c^{-1}$, invariant to the units of the fields.
    pub row_scale: Vec<f64>,
    /// The column scales applied before every SVD of the region.
    pub col_scale: Vec<f64>,
    /// Sample points where an entry of the matrix is not finite (a pole or a domain error of
    /// the fields there): singular points, not an error (at most [`MAX_LISTED_POINTS`]).
    pub undefined: Vec<Vec<f64>>,
    /// How many sample points are undefined (listed or not).
    pub undefined_count: usize,
}

/// One bracket of two generators, $[v_i, v_j]$.
#[derive(Debug, Clone, PartialEq)]
pub struct Bracket {
    /// Index of the first field.
    pub i: usize,
    /// Index of the second field.
    pub j: usize,
    /// $[v_i, v_j]$.
    pub field: Vec<Expr>,
    /// Whether the bracket lies in the distribution generically, decided by
    /// the minors of $[\Delta\;[v_i, v_j]]$ (`None` when not decided exactly). Minors of up
    /// to [`SIMPLIFIED_MINORS_UP_TO`] rows are built and tested one by one (`expr` is the
    /// last one tested); larger ones are never built: the rank of $[\Delta\;[v_i, v_j]]$ is
    /// found by elimination modulo primes at random points
    /// ([`brunovsky_sym::modular::modular_rank`]), and `expr` is a non-zero minor when the
    /// bracket leaves $\Delta$, `0` otherwise.
    pub in_span: Option<ZeroCheck>,
}

/// A sampled point where a bracket leaves the distribution (or the distribution is singular).
#[derive(Debug, Clone, PartialEq)]
pub struct InvolutivityFailure {
    /// The point.
    pub x: Vec<f64>,
    /// Numeric rank of $\Delta(x)$.
    pub distribution: RankInfo,
    /// Numeric rank of $\Delta(x)$ with every bracket added.
    pub augmented: RankInfo,
}

/// Whether a distribution is involutive, how that was decided, and where it fails.
#[derive(Debug, Clone, PartialEq)]
pub struct InvolutivityReport {
    /// The pairwise brackets $[v_i, v_j]$, $i < j$.
    pub brackets: Vec<Bracket>,
    /// The symbolic rank of the distribution.
    pub symbolic_rank: SymbolicRank,
    /// The verdict: `true` when involutive (on the sample, and generically where exact).
    pub involutive: bool,
    /// How the verdict was reached: `Exact` when every minor was decided exactly.
    pub method: Method,
    /// A minor that is not identically zero and proves non-involutivity, with the bracket it uses.
    pub witness: Option<(usize, usize, Expr)>,
    /// Sampled points where adding the brackets raises the rank (at most [`MAX_LISTED_POINTS`]).
    pub failing_points: Vec<InvolutivityFailure>,
    /// How many sampled points fail (listed or not).
    pub failing_count: usize,
    /// Sampled points where the distribution itself loses rank (it is singular
    /// there; at most [`MAX_LISTED_POINTS`]).
    pub singular_points: Vec<PointRank>,
    /// How many sampled points are singular.
    pub singular_count: usize,
    /// Number of sampled points.
    pub points: usize,
    /// Whether the exact path settled every point of the box before sampling: the distribution
    /// is involutive generically, its fields and brackets are entire and its rank is settled
    /// on the box ([`Settled`]), so no point can fail. The sample is then the region's
    /// [`Region::cross_check`] (no grid), a numeric cross-check.
    pub settled: Settled,
    /// Parameter values used for sampling.
    pub params: SampledParams,
    /// Sample points where an entry of $\Delta$ or a bracket is not finite (a pole or a
    /// domain error there): singular points, not an error (at most [`MAX_LISTED_POINTS`]).
    pub undefined: Vec<Vec<f64>>,
    /// How many sample points are undefined (listed or not).
    pub undefined_count: usize,
}

impl Distribution {
    /// The distribution spanned by `fields` in the coordinates and parameters of `sys`.
    ///
    /// # Errors
    /// [`LieError::Shape`] when a field does not have one entry per state.
    pub fn new(sys: &ControlAffine, fields: Vec<Vec<Expr>>) -> Result<Self, LieError> {
        Self::from_parts(sys.states.clone(), sys.params.clone(), fields)
    }

    /// The distribution from its parts.
    ///
    /// # Errors
    /// [`LieError::Shape`] when a field does not have one entry per state.
    pub fn from_parts(
        states: Vec<Symbol>,
        params: BTreeMap<Symbol, Option<f64>>,
        fields: Vec<Vec<Expr>>,
    ) -> Result<Self, LieError> {
        for (j, v) in fields.iter().enumerate() {
            if v.len() != states.len() {
                return Err(LieError::Shape {
                    what: format!("field {j} of the distribution"),
                    expected: format!("{} entries (one per state)", states.len()),
                    got: v.len(),
                });
            }
        }
        Ok(Self {
            states,
            params,
            fields,
        })
    }

    /// Number of generators `k`.
    pub fn len(&self) -> usize {
        self.fields.len()
    }

    /// `true` when there are no generators.
    pub fn is_empty(&self) -> bool {
        self.fields.is_empty()
    }

    /// The $n \times k$ matrix $[v_1 \dots v_k]$ as rows.
    pub fn matrix(&self) -> Vec<Vec<Expr>> {
        columns_to_rows(&self.fields, self.states.len())
    }

    /// The numeric rank of $[v_1(x) \dots v_k(x)]$ at `x`, with `params` giving
    /// values for symbolic parameters.
    ///
    /// # Errors
    /// [`LieError::InvalidTolerance`] when `tol` fails [`RankTolerance::validate`]; unbound parameters, a wrong point length, or a non-finite entry.
    pub fn rank_at(
        &self,
        x: &[f64],
        params: &BTreeMap<Symbol, f64>,
        tol: RankTolerance,
    ) -> Result<PointRank, LieError> {
        tol.validate()?;
        check_point(x, self.states.len())?;
        let values = crate::numeric::param_values(&self.params, params, "a rank at a point")?;
        let mut nf = NumFn::new(&self.fields.concat(), &self.states, &values)?;
        let rows = eval_columns(&mut nf, x, self.states.len(), self.fields.len());
        let info = numeric_rank(&rows, tol).map_err(|e| at_point(e, x))?;
        Ok(PointRank { x: x.to_vec(), info })
    }

    /// The symbolic rank: the size of the largest minor not identically zero —
    /// for the bound parameter values (a minor that vanishes only for those values
    /// counts as zero; symbolic parameters stay generic). The witness is the
    /// minor's formula.
    pub fn symbolic_rank(&self) -> SymbolicRank {
        symbolic_rank_with(&self.matrix(), &self.bound_values())
    }

    /// The bound parameter values as expressions (see [`ControlAffine::bound_values`]).
    fn bound_values(&self) -> std::collections::HashMap<Symbol, Expr> {
        self.params
            .iter()
            .filter_map(|(p, v)| v.map(|v| (p.clone(), crate::system::num_expr(v))))
            .collect()
    }

    /// The rank over a region: the symbolic rank and the sampled numeric ranks.
    ///
    /// # Errors
    /// [`LieError::InvalidTolerance`] when `tol` fails [`RankTolerance::validate`]; a region that does not match the states, or a non-finite value.
    pub fn region_rank(&self, region: &Region, tol: RankTolerance) -> Result<RegionRank, LieError> {
        tol.validate()?;
        let symbolic = self.symbolic_rank();
        let (sample, settled) = region.settled_sample(&self.states, &self.params, |cross| {
            rank_settled(
                symbolic.witness.as_ref(),
                cross,
                &self.states,
                &region.bounds,
                &self.fields,
            )
        })?;
        let n = self.states.len();
        let k = self.fields.len();
        let mut nf = NumFn::new(&self.fields.concat(), &self.states, &sample.params)?;
        nf.expect_evaluations(sample.points.len());
        let (mats, pts, undefined) = split_finite(
            sample
                .points
                .iter()
                .map(|x| (x.clone(), eval_columns(&mut nf, x, n, k))),
        );
        let undefined_count = undefined.len();
        let (row_scale, col_scale) = equilibration_scales(&mats);
        let ranks = per_point(&pts, &mats, |x, rows| {
            Ok(PointRank {
                x: x.clone(),
                info: numeric_rank_scaled(rows, &row_scale, &col_scale, tol).map_err(|e| at_point(e, x))?,
            })
        })?;
        let max_rank = ranks.iter().map(|r| r.info.rank).max().unwrap_or(0);
        let generic_rank = symbolic.rank.unwrap_or(max_rank);
        let min_relative_sigma = ranks
            .iter()
            .filter(|r| r.info.rank >= generic_rank && generic_rank > 0)
            .map(|r| r.info.singular_values[generic_rank - 1] / r.info.singular_values[0])
            .fold(f64::INFINITY, f64::min);
        let deficient: Vec<PointRank> = ranks.into_iter().filter(|r| r.info.rank < generic_rank).collect();
        let deficient_count = deficient.len();
        Ok(RegionRank {
            symbolic,
            generic_rank,
            max_rank,
            deficient: deficient.into_iter().take(MAX_LISTED_POINTS).collect(),
            deficient_count,
            min_relative_sigma,
            points: sample.points.len(),
            settled,
            method: sample.method(),
            params: SampledParams::from(&sample),
            row_scale,
            col_scale,
            undefined: undefined.into_iter().take(MAX_LISTED_POINTS).collect(),
            undefined_count,
        })
    }

    /// The numeric rank at `x` after the scaling `row_scale`, `col_scale` (e.g. a
    /// region's [`RegionRank::row_scale`], [`RegionRank::col_scale`]).
    ///
    /// # Errors
    /// As [`Distribution::rank_at`] and [`numeric_rank_scaled`].
    pub fn rank_at_scaled(
        &self,
        x: &[f64],
        params: &BTreeMap<Symbol, f64>,
        row_scale: &[f64],
        col_scale: &[f64],
        tol: RankTolerance,
    ) -> Result<PointRank, LieError> {
        tol.validate()?;
        check_point(x, self.states.len())?;
        let values = crate::numeric::param_values(&self.params, params, "a rank at a point")?;
        let mut nf = NumFn::new(&self.fields.concat(), &self.states, &values)?;
        let rows = eval_columns(&mut nf, x, self.states.len(), self.fields.len());
        let info = numeric_rank_scaled(&rows, row_scale, col_scale, tol).map_err(|e| at_point(e, x))?;
        Ok(PointRank { x: x.to_vec(), info })
    }

    /// Decides whether the distribution is involutive (see the module docs).
    ///
    /// # Errors
    /// [`LieError::InvalidTolerance`] when `tol` fails [`RankTolerance::validate`]; a region that does not match the states, or a non-finite value.
    pub fn involutivity(&self, region: &Region, tol: RankTolerance) -> Result<InvolutivityReport, LieError> {
        tol.validate()?;
        let n = self.states.len();
        let k = self.fields.len();
        let mut brackets = vec![];
        let mut table = BracketTable::new(self.fields.clone(), self.states.clone());
        for i in 0..k {
            for j in i + 1..k {
                brackets.push(Bracket {
                    i,
                    j,
                    field: table.bracket(i, j),
                    in_span: None,
                });
            }
        }
        // ---- exact path
        let symbolic = self.symbolic_rank();
        let values = self.bound_values();
        let mut exact_method = symbolic.method;
        let mut exact_decided = symbolic.rank.is_some();
        let mut witness = None;
        if let Some(r) = symbolic.rank {
            let d = self.matrix();
            let augmented = |b: &Bracket| -> Vec<Vec<Expr>> {
                let mut aug = d.clone();
                for (row, e) in aug.iter_mut().zip(&b.field) {
                    row.push(e.clone());
                }
                aug
            };
            // above SIMPLIFIED_MINORS_UP_TO rows the minors are never built: every augmented
            // matrix is reduced modulo primes at the same random points, in one program
            let mut modular: Vec<Option<ModularRank>> = vec![None; brackets.len()];
            if r + 1 > SIMPLIFIED_MINORS_UP_TO && r < n {
                let bind = |e: &Expr| {
                    if values.is_empty() {
                        e.clone()
                    } else {
                        e.subs(&values)
                    }
                };
                let mats: Vec<Vec<Vec<Expr>>> = brackets
                    .iter()
                    .map(|b| {
                        augmented(b)
                            .iter()
                            .map(|row| row.iter().map(bind).collect())
                            .collect()
                    })
                    .collect();
                modular = modular_ranks(&mats);
            }
            for (b, mr) in brackets.iter_mut().zip(&modular) {
                if b.field.iter().all(Expr::is_exact_zero) {
                    b.in_span = Some(ZeroCheck {
                        expr: Expr::zero(),
                        zero: true,
                        method: Method::Exact,
                    });
                    continue;
                }
                if r >= n {
                    b.in_span = Some(ZeroCheck {
                        expr: Expr::zero(),
                        zero: true,
                        method: Method::Exact,
                    });
                    continue;
                }
                let aug = augmented(b);
                if let Some(z) = mr.as_ref().and_then(|mr| in_span_modular(&aug, r, mr)) {
                    exact_method = exact_method.and(z.method);
                    if !z.zero && witness.is_none() {
                        witness = Some((b.i, b.j, z.expr.clone()));
                    }
                    b.in_span = Some(z);
                    continue;
                }
                if subset_count(n, r + 1).saturating_mul(subset_count(k, r)) > MINOR_COUNT_BUDGET {
                    exact_decided = false;
                    break;
                }
                let rows_sets = subsets(n, r + 1);
                let col_sets = subsets(k, r);
                let mut verdict: Option<ZeroCheck> = None;
                'minors: for rs in &rows_sets {
                    for cs in &col_sets {
                        let mut cols = cs.clone();
                        cols.push(k);
                        let m = determinant(&submatrix(&aug, rs, &cols));
                        if m.node_count_exceeds(MINOR_NODE_BUDGET) {
                            exact_decided = false;
                            break 'minors;
                        }
                        let (z, _) = crate::system::zero_check_bound(&m, &values);
                        exact_method = exact_method.and(z.method);
                        if !z.zero {
                            verdict = Some(z);
                            break 'minors;
                        }
                        verdict = Some(z);
                    }
                }
                if !exact_decided {
                    break;
                }
                if let Some(v) = &verdict
                    && !v.zero
                    && witness.is_none()
                {
                    witness = Some((b.i, b.j, v.expr.clone()));
                }
                b.in_span = verdict;
            }
        }
        // ---- sampled path (on the cross-check sample only when the exact path settled every
        // point of the box: involutive generically, with a rank witness of Delta that is a
        // nonzero number and entire fields and brackets, no point can fail)
        let involutive_generically = exact_decided
            && brackets
                .iter()
                .all(|b| b.in_span.as_ref().is_some_and(|z| z.zero));
        let (sample, settled) = region.settled_sample(&self.states, &self.params, |cross| {
            if involutive_generically && brackets.iter().all(|b| Expr::all_entire(&b.field)) {
                rank_settled(
                    symbolic.witness.as_ref(),
                    cross,
                    &self.states,
                    &region.bounds,
                    &self.fields,
                )
            } else {
                Settled::No
            }
        })?;
        let mut all: Vec<Expr> = self.fields.concat();
        for b in &brackets {
            all.extend(b.field.iter().cloned());
        }
        let mut nf = NumFn::new(&all, &self.states, &sample.params)?;
        nf.expect_evaluations(sample.points.len());
        let mut failing_points = vec![];
        let mut singular_points = vec![];
        let (mats, pts, undefined) = split_finite(
            sample
                .points
                .iter()
                .map(|x| (x.clone(), eval_columns(&mut nf, x, n, k + brackets.len()))),
        );
        let undefined_count = undefined.len();
        // one scaling for Delta and Delta with its brackets (rows shared, columns per field)
        let (row_scale, col_scale) = equilibration_scales(&mats);
        let ranks: Vec<(Vec<f64>, RankInfo, RankInfo)> =
            span_and_augmented_ranks(&pts, &mats, k, &row_scale, &col_scale, tol)?
                .into_iter()
                .zip(&pts)
                .map(|((d, a), x)| (x.clone(), d, a))
                .collect();
        let generic = symbolic
            .rank
            .unwrap_or_else(|| ranks.iter().map(|(_, d, _)| d.rank).max().unwrap_or(0));
        for (x, d, a) in ranks {
            if d.rank < generic {
                singular_points.push(PointRank {
                    x: x.clone(),
                    info: d.clone(),
                });
            }
            if a.rank > d.rank {
                failing_points.push(InvolutivityFailure {
                    x,
                    distribution: d,
                    augmented: a,
                });
            }
        }
        let failing_count = failing_points.len();
        let singular_count = singular_points.len();
        failing_points.truncate(MAX_LISTED_POINTS);
        singular_points.truncate(MAX_LISTED_POINTS);
        let (involutive, method) = if exact_decided {
            let inv = brackets
                .iter()
                .all(|b| b.in_span.as_ref().is_some_and(|z| z.zero));
            (inv, exact_method)
        } else {
            for b in brackets.iter_mut() {
                b.in_span = None;
            }
            witness = None;
            (failing_count == 0, sample.method())
        };
        Ok(InvolutivityReport {
            brackets,
            symbolic_rank: symbolic,
            involutive,
            method,
            witness,
            failing_points,
            failing_count,
            singular_points,
            singular_count,
            points: sample.points.len(),
            settled,
            params: SampledParams::from(&sample),
            undefined: undefined.into_iter().take(MAX_LISTED_POINTS).collect(),
            undefined_count,
        })
    }
}

/// Whether the last column of `aug` (a bracket beside the $k$ columns of $\Delta$, whose generic
/// rank is `r`) lies in $\Delta$ generically, from `mr`, the [`brunovsky_sym::modular::modular_rank`] of `aug` with the
/// bound parameter values substituted: no minor is built to decide. A rank above `r` at a point
/// proves the bracket leaves $\Delta$ (the returned `expr` is then a non-zero minor, built once
/// for the report); rank `r` at every point is the randomized verdict "in the span" (`expr` is
/// `0`). `None` when the points were unlucky for $\Delta$'s own minor (rank below `r`); the
/// caller then enumerates minors.
fn in_span_modular(aug: &[Vec<Expr>], r: usize, mr: &ModularRank) -> Option<ZeroCheck> {
    if mr.rank > r {
        // rows/cols of a non-singular (r+1)-minor at a point; keep r+1 of them (with the bracket)
        let m = determinant(&submatrix(aug, &mr.rows[..=r], &mr.cols[..=r]));
        Some(ZeroCheck {
            expr: m,
            zero: false,
            method: Method::Exact,
        })
    } else if mr.rank == r {
        Some(ZeroCheck {
            expr: Expr::zero(),
            zero: true,
            method: if mr.full {
                Method::Exact
            } else {
                Method::Randomized {
                    points: mr.points,
                    error_bound: mr.error_bound,
                }
            },
        })
    } else {
        None
    }
}

/// The symbolic rank of a matrix of expressions (rows): the largest `s` with
/// an `s x s` minor that is not identically zero (see [`SymbolicRank`]).
pub fn symbolic_rank(rows: &[Vec<Expr>]) -> SymbolicRank {
    symbolic_rank_with(rows, &std::collections::HashMap::new())
}

/// [`symbolic_rank`] for the parameter values `values` (a minor counts as zero
/// when it vanishes identically or for those values).
pub(crate) fn symbolic_rank_with(
    rows: &[Vec<Expr>],
    values: &std::collections::HashMap<Symbol, Expr>,
) -> SymbolicRank {
    let nr = rows.len();
    let nc = rows.first().map_or(0, |r| r.len());
    let mut method = Method::Exact;
    for s in (1..=nr.min(nc)).rev() {
        if minor_count(nr, nc, s) > MINOR_COUNT_BUDGET {
            return SymbolicRank {
                rank: None,
                witness: None,
                method,
            };
        }
        let rs = subsets(nr, s);
        let cs = subsets(nc, s);
        for r in &rs {
            for c in &cs {
                let m = determinant(&submatrix(rows, r, c));
                if m.node_count_exceeds(MINOR_NODE_BUDGET) {
                    return SymbolicRank {
                        rank: None,
                        witness: None,
                        method,
                    };
                }
                let (z, _) = crate::system::zero_check_bound(&m, values);
                method = method.and(z.method);
                if !z.zero {
                    return SymbolicRank {
                        rank: Some(s),
                        witness: Some(m),
                        method,
                    };
                }
            }
        }
    }
    SymbolicRank {
        rank: Some(0),
        witness: None,
        method,
    }
}

/// Interval evaluations one quick certificate may spend when a sampled pass asks whether its
/// rank witness is nonzero on the whole box ([`Settled::OnTheBox`]); when it does not succeed
/// within them, the pass simply keeps its grid.
pub const SETTLE_MAX_BOXES: usize = 64;

/// Relative widening of the box on which [`Settled::OnTheBox`] is certified: each interval
/// `[lo, hi]` grows by `SETTLE_MARGIN * max(1, |lo|, |hi|, hi - lo)` on both sides, so that a
/// singular set on the box's edge (or just outside it, within numerical reach of the grid's
/// edge points) keeps the grid.
pub const SETTLE_MARGIN: f64 = 1e-6;

/// How the exact analysis settled a sampled pass before it ran. A settled pass runs on the
/// region's [`Region::cross_check`] (its random and user points, no grid): there is no
/// singular set to locate, and the points remain an independent numeric cross-check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Settled {
    /// Not settled: the pass runs on the whole sample (grid, random and user points).
    #[default]
    No,
    /// At every point of $\mathbb{R}^n$: the deciding scalar (a rank witness minor, every pivot of
    /// a closed-form inverse) is a nonzero number for the sample's parameter values, and the
    /// entries are entire ([`brunovsky_sym::Expr::is_entire`]).
    Everywhere,
    /// At every point of the box: the rank witness is certified nonzero there by interval
    /// arithmetic ([`crate::certify_nonzero`], at most [`SETTLE_MAX_BOXES`] boxes, on the box
    /// widened by [`SETTLE_MARGIN`]), and the entries are entire.
    OnTheBox,
}

impl Settled {
    /// `true` unless [`Settled::No`].
    pub fn is_settled(self) -> bool {
        self != Settled::No
    }

    /// Why, for the text of a verdict ("" when not settled).
    pub fn reason(self) -> &'static str {
        match self {
            Settled::No => "",
            Settled::Everywhere => "a rank witness minor that is a nonzero number",
            Settled::OnTheBox => "a rank witness minor certified nonzero on the box by interval arithmetic",
        }
    }
}

/// Whether the rank of `fields` is settled on every point of the box by the exact analysis:
/// every entry of `fields` is entire (defined and finite at every point), and `witness` (a
/// nonzero minor of the generic size), with the sample's parameter values substituted exactly,
/// is a nonzero rational number ([`Settled::Everywhere`]) or is certified nonzero on `bounds`
/// by a quick interval certificate ([`Settled::OnTheBox`]). The rank is then the generic rank
/// at every point of the box: at least that (the minor does not vanish there) and never more
/// (the generic rank is the largest).
pub(crate) fn rank_settled(
    witness: Option<&Expr>,
    sample: &Sample,
    states: &[Symbol],
    bounds: &[(f64, f64)],
    fields: &[Vec<Expr>],
) -> Settled {
    let Some(w) = witness else { return Settled::No };
    if !fields.iter().all(|f| Expr::all_entire(f)) {
        return Settled::No;
    }
    let w = sample.substitute(w);
    if let Some(r) = w.as_rational() {
        return if r.is_zero() {
            Settled::No
        } else {
            Settled::Everywhere
        };
    }
    let opts = crate::certify::BoxOptions {
        max_boxes: SETTLE_MAX_BOXES,
        ..Default::default()
    };
    // on the box widened by SETTLE_MARGIN: a singular set on (or a rounding away from) the
    // box's edge, such as cos x2 = 0 for a box edge typed as pi/2, leaves the grid in place
    let widened: Vec<(f64, f64)> = bounds
        .iter()
        .map(|&(lo, hi)| {
            let d = SETTLE_MARGIN * 1f64.max(lo.abs()).max(hi.abs()).max(hi - lo);
            (lo - d, hi + d)
        })
        .collect();
    let certified = sample.drawn.is_empty()
        && bounds.len() == states.len()
        && crate::certify::certify_nonzero(&w, states, &sample.params, &widened, &opts)
            .is_ok_and(|c| c.nonzero);
    if certified { Settled::OnTheBox } else { Settled::No }
}

/// Column fields -> rows of the `n x k` matrix.
pub(crate) fn columns_to_rows(cols: &[Vec<Expr>], n: usize) -> Vec<Vec<Expr>> {
    (0..n)
        .map(|i| cols.iter().map(|c| c[i].clone()).collect())
        .collect()
}

/// Splits evaluated sample matrices into the finite ones (matrices, points) and the points
/// where some entry is not finite.
type Split = (Vec<Vec<Vec<f64>>>, Vec<Vec<f64>>, Vec<Vec<f64>>);
fn split_finite(it: impl Iterator<Item = (Vec<f64>, Vec<Vec<f64>>)>) -> Split {
    let (mut mats, mut pts, mut bad) = (vec![], vec![], vec![]);
    for (x, m) in it {
        if m.iter().flatten().all(|v| v.is_finite()) {
            mats.push(m);
            pts.push(x);
        } else {
            bad.push(x);
        }
    }
    (mats, pts, bad)
}

/// Sample passes with at least this many points decide their per-point ranks on rayon's
/// pool; smaller ones stay on the calling thread.
pub(crate) const PARALLEL_POINTS: usize = 256;

/// `f(x, rows)` for every sample point and its evaluated matrix, in order. The points are
/// independent (each is one or two SVDs), so a pass of [`PARALLEL_POINTS`] or more runs on
/// rayon's pool; the results, and the first error in point order, are the same either way.
pub(crate) fn per_point<T: Send>(
    pts: &[Vec<f64>],
    mats: &[Vec<Vec<f64>>],
    f: impl Fn(&Vec<f64>, &Vec<Vec<f64>>) -> Result<T, LieError> + Sync,
) -> Result<Vec<T>, LieError> {
    use rayon::prelude::*;
    let results: Vec<Result<T, LieError>> = if pts.len() >= PARALLEL_POINTS {
        pts.par_iter()
            .zip(mats.par_iter())
            .map(|(x, m)| f(x, m))
            .collect()
    } else {
        pts.iter().zip(mats).map(|(x, m)| f(x, m)).collect()
    };
    results.into_iter().collect()
}

/// The involutivity test at every sample point: the numeric rank of the first `k` columns
/// (the distribution) and of all columns (the distribution with its brackets), under one
/// scaling, in point order (on rayon's pool for long passes, see [`per_point`]).
pub(crate) fn span_and_augmented_ranks(
    pts: &[Vec<f64>],
    mats: &[Vec<Vec<f64>>],
    k: usize,
    row_scale: &[f64],
    col_scale: &[f64],
    tol: RankTolerance,
) -> Result<Vec<(RankInfo, RankInfo)>, LieError> {
    per_point(pts, mats, |x, rows| {
        let d_rows: Vec<Vec<f64>> = rows.iter().map(|r| r[..k].to_vec()).collect();
        let d = numeric_rank_scaled(&d_rows, row_scale, &col_scale[..k], tol).map_err(|e| at_point(e, x))?;
        let a = numeric_rank_scaled(rows, row_scale, col_scale, tol).map_err(|e| at_point(e, x))?;
        Ok((d, a))
    })
}

/// Evaluates `k` concatenated columns of length `n` and returns the rows.
pub(crate) fn eval_columns(nf: &mut NumFn, x: &[f64], n: usize, k: usize) -> Vec<Vec<f64>> {
    let v = nf.eval_vec(x);
    (0..n).map(|i| (0..k).map(|j| v[j * n + i]).collect()).collect()
}

pub(crate) fn check_point(x: &[f64], n: usize) -> Result<(), LieError> {
    if x.len() != n {
        return Err(LieError::Shape {
            what: "point x".into(),
            expected: format!("{n} coordinates"),
            got: x.len(),
        });
    }
    if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(LieError::NonFinitePoint {
            what: "point x".into(),
            index: i,
            value: *v,
        });
    }
    Ok(())
}

pub(crate) fn at_point(e: LieError, x: &[f64]) -> LieError {
    match e {
        LieError::NonFiniteValue { what, value, .. } => LieError::NonFiniteValue {
            what,
            value,
            x: x.to_vec(),
        },
        other => other,
    }
}

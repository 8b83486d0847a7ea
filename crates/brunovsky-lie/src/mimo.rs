//! Multi-input input-state linearizability: the distributions
//! $G_i = \mathrm{span}\{\mathrm{ad}_f^k g_j : 0 \le k \le i,\ 1 \le j \le m\}$, their
//! constant rank and involutivity over a region, and the controllability indices
//! $\kappa_1 \ge \dots \ge \kappa_m$.
//!
//! **Theorem** (Isidori 1995, Thm 5.2.3; Khalil 2002, §13.2; Jakubczyk–Respondek 1980,
//! Hunt–Su–Meyer 1983). $\dot x = f(x) + \sum_j g_j(x) u_j$ is feedback linearizable near
//! $x^0$ (there are $z = T(x)$ and $u = \alpha(x) + \beta(x) v$ giving the Brunovsky form)
//! iff
//!
//! 1. $G_i$ has constant dimension near $x^0$ for $0 \le i \le n - 1$;
//! 2. $G_{n-1}$ has dimension $n$;
//! 3. $G_i$ is involutive for $0 \le i \le n - 2$.
//!
//! With $r_i = \dim G_i$ ($r_{-1} = 0$) the controllability indices are
//! $\kappa_j = \#\{i \ge 0 : r_i - r_{i-1} \ge j\}$, $j = 1..m$, with
//! $\sum_j \kappa_j = r_{n-1}$; the Brunovsky form has one chain of length $\kappa_j$ per
//! input. The ranks stop growing at $i = \kappa_1 - 1$ (if $G_i = G_{i-1}$ then
//! $\mathrm{ad}_f G_i \subset G_i$ and every later $G_{i'}$ equals $G_i$), so only
//! $G_0, \dots, G_{\kappa_1 - 1}$ are formed and involutivity is needed for
//! $i \le \kappa_1 - 2$ ($G_i = \mathbb{R}^n$ afterwards is involutive).
//!
//! ## How it is decided
//! The generic rank of each $G_i$, and of $G_i$ with all its brackets beside it, is the
//! modular rank of `brunovsky_sym::modular` on the formulas with the parameters as symbols
//! (no minor is built: exact arithmetic modulo primes above $2^{60}$ at seeded points, a
//! proven lower bound that is exact when full, otherwise [`Method::Randomized`] with the
//! Schwartz–Zippel bound); outside the modular class the largest non-zero minor decides
//! (as [`crate::Distribution`] does). A bracket that raises the rank at one point proves
//! non-involutivity. Then every sampled point of the [`Region`] is checked in floating
//! point with the bound parameter values: a point where $\dim G_i(x)$ is below its generic
//! rank, where a bracket leaves $G_i(x)$, or where an entry is not finite is a
//! [`FailingPoint`].
//!
//! ## References
//! A. Isidori, *Nonlinear Control Systems*, 3rd ed., Springer 1995, §5.2;
//! H. K. Khalil, *Nonlinear Systems*, 3rd ed., Prentice Hall 2002, §13.2;
//! L. R. Hunt, R. Su, G. Meyer, "Design for multi-input nonlinear systems", in
//! *Differential Geometric Control Theory*, Birkhäuser 1983, 268–298.

use brunovsky_sym::Expr;
use brunovsky_sym::modular::{ModularRank, modular_ranks};

use crate::distribution::{
    MAX_LISTED_POINTS, at_point, columns_to_rows, eval_columns, per_point, span_and_augmented_ranks,
    symbolic_rank_with,
};
use crate::lie::{BracketTable, determinant, submatrix, tidy};
use crate::linearizability::{FailReason, FailingPoint, Verdict};
use crate::numeric::{NumFn, RankTolerance, equilibration_scales, numeric_rank_scaled};
use crate::region::{Region, SampledParams};
use crate::system::ControlAffine;
use crate::{LieError, Method};

/// One distribution $G_i = \mathrm{span}\{\mathrm{ad}_f^k g_j : k \le i\}$ and what was
/// decided about it.
#[derive(Debug, Clone, PartialEq)]
pub struct GDistribution {
    /// The index `i`.
    pub i: usize,
    /// Names of the generators, `ad_f^k g_j` (inputs numbered from 1), grouped by `k`.
    pub names: Vec<String>,
    /// The generators, one entry per state each.
    pub fields: Vec<Vec<Expr>>,
    /// The generic rank $\dim G_i$ (for generic parameter values: the parameters are symbols).
    pub rank: usize,
    /// How the generic rank was decided.
    pub rank_method: Method,
    /// `true` when the sample with the bound parameter values never reached the generic rank
    /// (the parameter values make the rank drop everywhere; then `rank` is the sampled one
    /// and `rank_method` is sampled).
    pub rank_drops_for_values: bool,
    /// Whether $G_i$ is involutive (`None` when it was not needed: $i > \kappa_1 - 2$).
    pub involutive: Option<bool>,
    /// How involutivity was decided.
    pub involutivity_method: Option<Method>,
    /// Number of brackets $[v_a, v_b]$, $a < b$, tested (0 when involutivity was not needed).
    pub brackets: usize,
    /// When not involutive: the names of a bracket that leaves $G_i$ (`"[ad_f^0 g1, ad_f^1 g2]"`).
    pub witness: Option<String>,
    /// Sampled points where $\dim G_i(x) <$ `rank` (at most [`MAX_LISTED_POINTS`]).
    pub deficient: Vec<(Vec<f64>, usize)>,
    /// How many sampled points are rank deficient.
    pub deficient_count: usize,
    /// Sampled points where a bracket leaves $G_i(x)$: (point, rank, rank with the brackets).
    pub not_involutive_at: Vec<(Vec<f64>, usize, usize)>,
    /// How many sampled points fail involutivity.
    pub not_involutive_count: usize,
    /// When the verdict is [`Verdict::Linearizable`]: why the rank is constant on the whole box
    /// (a maximal minor free of the states, or its interval certificate).
    pub constant_rank: Option<String>,
}

/// The result of [`check_mimo_linearizability`].
#[derive(Debug, Clone, PartialEq)]
pub struct MimoLinearizabilityReport {
    /// $G_0, \dots, G_{\kappa_1 - 1}$ (or up to where the rank stops growing below $n$).
    pub distributions: Vec<GDistribution>,
    /// The generic ranks $r_i = \dim G_i$, one per distribution.
    pub ranks: Vec<usize>,
    /// The controllability indices $\kappa_1 \ge \dots \ge \kappa_m$ (zeros for inputs that
    /// add no direction); their sum is the last rank.
    pub indices: Vec<usize>,
    /// The verdict: [`Verdict::Linearizable`] when the three conditions hold generically, no
    /// sampled point fails, and every $G_i$ has a non-zero maximal minor that is free of the
    /// states or certified nonzero on the region's box (interval arithmetic, [`certify_nonzero`](crate::certify_nonzero)):
    /// never on the evidence of the sample alone;
    /// [`Verdict::LinearizableAwayFromSingularSet`] when they hold generically but some sampled
    /// points fail or the constant rank was not proven; [`Verdict::NotLinearizable`] when a
    /// condition fails generically.
    pub verdict: Verdict,
    /// How the generic conditions were decided (ranks and involutivity as identities).
    pub generic_method: Method,
    /// How the verdict over the region was decided: the generic method combined with the
    /// sample (constant rank is a statement about the region's points).
    pub method: Method,
    /// Sampled points where a condition fails (at most [`MAX_LISTED_POINTS`] per reason).
    pub failing_points: Vec<FailingPoint>,
    /// Number of sampled points.
    pub points: usize,
    /// The parameter values the sample used.
    pub params: SampledParams,
    /// Human-readable reasons for the verdict, one per line.
    pub reasons: Vec<String>,
    /// Where $f$ and the $g_j$ are defined and analytic on the box ([`crate::check_domain`]):
    /// [`Verdict::Linearizable`] needs every domain condition to hold on the whole box.
    pub domain: crate::DomainReport,
}

/// The method of a modular rank: exact when full, randomized otherwise.
pub(crate) fn modular_method(mr: &ModularRank) -> Method {
    if mr.full {
        Method::Exact
    } else {
        Method::Randomized {
            points: mr.points,
            error_bound: mr.error_bound,
        }
    }
}

/// The generic ranks of several matrices (rows), the parameters left as symbols: modular ranks
/// where the entries are in the modular class, the largest non-zero minor otherwise (`None`
/// when the minors exceed their budget).
pub(crate) fn generic_ranks(mats: &[Vec<Vec<Expr>>]) -> Vec<Option<(usize, Method)>> {
    generic_ranks_with_witness(mats)
        .into_iter()
        .map(|r| r.map(|(rank, m, _)| (rank, m)))
        .collect()
}

/// A non-zero maximal minor: its rows and columns, or the minor itself.
#[derive(Debug, Clone)]
pub(crate) enum Witness {
    Indices(Vec<usize>, Vec<usize>),
    Minor(Expr),
}

/// [`generic_ranks`] with a witness of each rank (a non-zero minor of that size).
pub(crate) fn generic_ranks_with_witness(
    mats: &[Vec<Vec<Expr>>],
) -> Vec<Option<(usize, Method, Option<Witness>)>> {
    let modular = modular_ranks(mats);
    mats.iter()
        .zip(modular)
        .map(|(m, mr)| match mr {
            Some(mr) => Some((
                mr.rank,
                modular_method(&mr),
                Some(Witness::Indices(mr.rows.clone(), mr.cols.clone())),
            )),
            None => {
                let s = symbolic_rank_with(m, &Default::default());
                s.rank.map(|r| (r, s.method, s.witness.map(Witness::Minor)))
            }
        })
        .collect()
}

/// Decides multi-input feedback linearizability of `sys` over `region` (see the module docs):
/// the distributions $G_i$, their generic ranks and involutivity, the controllability
/// indices, and the sampled points where a condition fails.
///
/// # Errors
/// [`LieError::InvalidTolerance`] when `tol` fails [`RankTolerance::validate`]; region errors
/// (a box that does not match the states, a non-finite bound); [`LieError::Shape`] for a
/// system with no input.
///
/// # Examples
/// ```
/// use brunovsky_lie::{ControlAffine, RankTolerance, Region, Verdict, check_mimo_linearizability};
/// use brunovsky_sym::{Expr, Symbol};
/// // two double integrators x1'' = u1, x3'' = u2: indices (2, 2)
/// let s = |n: &str| Symbol::new(n);
/// let z = Expr::zero;
/// let sys = ControlAffine::new("2di", vec![s("x1"), s("x2"), s("x3"), s("x4")], vec![s("u1"), s("u2")],
///     vec![Expr::sym("x2"), z(), Expr::sym("x4"), z()],
///     vec![vec![z(), Expr::one(), z(), z()], vec![z(), z(), z(), Expr::one()]], vec![], Default::default()).unwrap();
/// let r = check_mimo_linearizability(&sys, &Region::cube(4, -1.0, 1.0).unwrap(), RankTolerance::default()).unwrap();
/// assert_eq!(r.indices, vec![2, 2]);
/// assert_eq!(r.ranks, vec![2, 4]);
/// assert_eq!(r.verdict, Verdict::Linearizable);
/// ```
pub fn check_mimo_linearizability(
    sys: &ControlAffine,
    region: &Region,
    tol: RankTolerance,
) -> Result<MimoLinearizabilityReport, LieError> {
    tol.validate()?;
    let n = sys.n();
    let m = sys.m();
    if m == 0 {
        return Err(LieError::Shape {
            what: "inputs of check_mimo_linearizability".into(),
            expected: "at least one input".into(),
            got: 0,
        });
    }
    // where f and g are defined: a model undefined everywhere (or on the whole box) has no verdict
    let domain = crate::check_domain(sys, region)?;
    let sample = region.sample(sys)?;
    // ---- G_i and their generic ranks, grown until rank n or no growth
    let mut table = BracketTable::new(vec![sys.f.clone()], sys.states.clone());
    let mut last: Vec<usize> = sys
        .g
        .iter()
        .map(|gj| table.push(gj.iter().cloned().map(tidy).collect()))
        .collect();
    let mut all_fields: Vec<Vec<Expr>> = sys
        .g
        .iter()
        .map(|gj| gj.iter().cloned().map(tidy).collect())
        .collect();
    let mut all_names: Vec<String> = (1..=m).map(|j| format!("ad_f^0 g{j}")).collect();
    let mut distributions: Vec<GDistribution> = vec![];
    let mut ranks: Vec<usize> = vec![];
    let mut generic_method = Method::Exact;
    let mut witnesses: Vec<Option<Expr>> = vec![];
    for i in 0..n {
        if i > 0 {
            for (j, idx) in last.iter_mut().enumerate() {
                let next = table.bracket(0, *idx);
                *idx = table.push(next.clone());
                all_fields.push(next);
                all_names.push(format!("ad_f^{i} g{}", j + 1));
            }
        }
        let rows = columns_to_rows(&all_fields, n);
        let (rank, method, witness) = match generic_ranks_with_witness(std::slice::from_ref(&rows))
            .pop()
            .flatten()
        {
            Some(x) => x,
            None => (usize::MAX, sample.method(), None),
        };
        witnesses.push(witness.map(|w| match w {
            Witness::Minor(e) => e,
            Witness::Indices(r, c) => determinant(&submatrix(&rows, &r, &c)),
        }));
        distributions.push(GDistribution {
            i,
            names: all_names.clone(),
            fields: all_fields.clone(),
            rank,
            rank_method: method,
            rank_drops_for_values: false,
            involutive: None,
            involutivity_method: None,
            brackets: 0,
            witness: None,
            deficient: vec![],
            deficient_count: 0,
            not_involutive_at: vec![],
            not_involutive_count: 0,
            constant_rank: None,
        });
        // the rank is settled by the sample below when the minors were too large
        if rank == usize::MAX {
            let max = sampled_max_rank(sys, &all_fields, &sample, tol)?;
            let d = distributions.last_mut().expect("pushed");
            d.rank = max;
        }
        let d = distributions.last().expect("pushed");
        generic_method = generic_method.and(d.rank_method);
        let r = d.rank;
        let grew = ranks.last().is_none_or(|&p| r > p);
        ranks.push(r);
        if r >= n || !grew {
            break;
        }
    }
    // a last G_i that did not grow is the same distribution as the one before: drop it
    if ranks.len() >= 2 && ranks[ranks.len() - 1] == ranks[ranks.len() - 2] {
        ranks.pop();
        distributions.pop();
        witnesses.pop();
    }
    let indices = indices_from_ranks(&ranks, m);
    let k1 = indices.first().copied().unwrap_or(0);
    let full = ranks.last().copied().unwrap_or(0) >= n;
    // ---- involutivity of G_i for i <= kappa_1 - 2 (and of every formed G_i below rank n)
    for d in distributions.iter_mut() {
        let needed = if full { d.i + 2 <= k1 } else { d.rank < n };
        if !needed {
            continue;
        }
        involutivity(sys, d, &sample, tol)?;
        generic_method = generic_method.and(d.involutivity_method.unwrap_or(Method::Exact));
    }
    // ---- sampled ranks of every G_i at every point
    let mut failing = vec![];
    let mut undefined_listed = 0usize;
    for d in distributions.iter_mut() {
        let (deficient, undefined, drops) = sampled_ranks(sys, &d.fields, d.rank, &sample, tol)?;
        d.deficient_count = deficient.len();
        if drops {
            d.rank_drops_for_values = true;
            d.rank = deficient.iter().map(|(_, r)| *r).max().unwrap_or(0);
            d.rank_method = sample.method();
        }
        for (x, r) in deficient.iter().take(MAX_LISTED_POINTS) {
            if !drops {
                failing.push(FailingPoint {
                    x: x.clone(),
                    reason: if d.i == distributions_last_index(&ranks) && *r < n {
                        FailReason::RankDeficient { rank: *r }
                    } else {
                        FailReason::SingularDistribution { rank: *r }
                    },
                });
            }
        }
        d.deficient = deficient.into_iter().take(MAX_LISTED_POINTS).collect();
        for x in undefined {
            if undefined_listed < MAX_LISTED_POINTS && !failing.iter().any(|p: &FailingPoint| p.x == x) {
                failing.push(FailingPoint {
                    x,
                    reason: FailReason::Undefined,
                });
                undefined_listed += 1;
            }
        }
        for (x, r, a) in &d.not_involutive_at {
            failing.push(FailingPoint {
                x: x.clone(),
                reason: FailReason::NotInvolutive {
                    rank: *r,
                    augmented: *a,
                },
            });
        }
    }
    // ranks after the sample (a rank that drops for the parameter values everywhere)
    let ranks: Vec<usize> = distributions.iter().map(|d| d.rank).collect();
    let indices = if distributions.iter().any(|d| d.rank_drops_for_values) {
        indices_from_ranks(&ranks, m)
    } else {
        indices
    };
    if distributions.iter().any(|d| d.rank_drops_for_values) {
        generic_method = generic_method.and(sample.method());
    }
    let full = ranks.last().copied().unwrap_or(0) >= n;
    let involutive = distributions.iter().all(|d| d.involutive != Some(false));
    let mut reasons = vec![];
    reasons.push(format!(
        "ranks of G_0..G_{}: {:?} ({generic_method}); controllability indices {:?}",
        ranks.len().saturating_sub(1),
        ranks,
        indices
    ));
    if full {
        reasons.push(format!("G_{} has rank n = {n}", ranks.len() - 1));
    } else {
        reasons.push(format!(
            "the ranks stop growing at {} < n = {n}: not input-state linearizable",
            ranks.last().copied().unwrap_or(0)
        ));
    }
    for d in &distributions {
        match d.involutive {
            Some(true) => reasons.push(format!(
                "G_{} is involutive ({} brackets; {})",
                d.i,
                d.brackets,
                d.involutivity_method.unwrap_or(Method::Exact)
            )),
            Some(false) => reasons.push(format!(
                "G_{} is not involutive: {} leaves it ({}); at {} of {} sampled points",
                d.i,
                d.witness.as_deref().unwrap_or("a bracket"),
                d.involutivity_method.unwrap_or(Method::Exact),
                d.not_involutive_count,
                sample.points.len()
            )),
            None => {}
        }
        if d.deficient_count > 0 && !d.rank_drops_for_values {
            reasons.push(format!(
                "G_{} drops below its rank {} at {} of {} sampled points (not of constant rank there)",
                d.i,
                d.rank,
                d.deficient_count,
                sample.points.len()
            ));
        }
        if d.rank_drops_for_values {
            reasons.push(format!(
                "G_{} has rank {} for the system's parameter values at every sampled point (below its generic rank)",
                d.i, d.rank
            ));
        }
    }
    // ---- constant rank on the whole box: a non-zero maximal minor of each G_i free of the
    // states, or certified nonzero on the box by interval arithmetic
    let mut excluded_method = Method::Exact;
    let mut excluded = full && involutive && failing.is_empty() && sample.drawn.is_empty();
    if excluded {
        let values = sys.bound_values();
        for (d, w) in distributions.iter_mut().zip(&witnesses) {
            let Some(w) = w else {
                excluded = false;
                break;
            };
            let wb = if values.is_empty() {
                w.clone()
            } else {
                w.subs(&values)
            };
            if !sys.states.iter().any(|x| wb.depends_on(x)) {
                d.constant_rank = Some(format!(
                    "a maximal minor of G_{} is free of the states ({})",
                    d.i,
                    show(&wb)
                ));
                continue;
            }
            if wb.node_count_exceeds(CERTIFY_NODE_LIMIT) {
                excluded = false;
                break;
            }
            let cert = crate::certify::certify_nonzero(
                &wb,
                &sys.states,
                &sample.params,
                &region.bounds,
                &Default::default(),
            )?;
            if cert.nonzero {
                excluded_method = excluded_method.and(Method::Certified {
                    boxes: cert.boxes_examined,
                });
                d.constant_rank = Some(cert.summary(&format!("a maximal minor of G_{}", d.i)));
            } else {
                excluded = false;
                break;
            }
        }
    }
    let domain_ok = domain.holds_on_box();
    reasons.extend(domain.summary_lines());
    let verdict = if !full || !involutive {
        failing.clear();
        Verdict::NotLinearizable
    } else if excluded && domain_ok {
        Verdict::Linearizable
    } else {
        if failing.is_empty() {
            reasons.push(
                "no sampled point fails, but the constant rank of the G_i on the region was not proven (no maximal minor free of the states or certified nonzero on the box)"
                    .into(),
            );
        }
        crate::linearizability::push_undefined(&mut failing, domain.failing_points());
        Verdict::LinearizableAwayFromSingularSet
    };
    let method = match verdict {
        Verdict::NotLinearizable => generic_method,
        Verdict::Linearizable => generic_method.and(excluded_method).and(domain.method()),
        Verdict::LinearizableAwayFromSingularSet => generic_method.and(sample.method()),
    };
    Ok(MimoLinearizabilityReport {
        distributions,
        ranks,
        indices,
        verdict,
        generic_method,
        method,
        failing_points: failing,
        points: sample.points.len(),
        params: SampledParams::from(&sample),
        reasons,
        domain,
    })
}

/// Largest DAG size of a rank witness minor that [`check_mimo_linearizability`] certifies on the
/// box by interval arithmetic; a larger one leaves the constant rank to the sample.
pub const CERTIFY_NODE_LIMIT: usize = 20_000;

fn show(e: &Expr) -> String {
    crate::method::brief(e)
}

fn distributions_last_index(ranks: &[usize]) -> usize {
    ranks.len().saturating_sub(1)
}

/// $\kappa_j = \#\{i : r_i - r_{i-1} \ge j\}$ for $j = 1..m$ ($r_{-1} = 0$).
///
/// # Examples
/// ```
/// // ranks 2, 3, 4 with two inputs: differences 2, 1, 1 -> indices (3, 1)
/// assert_eq!(brunovsky_lie::indices_from_ranks(&[2, 3, 4], 2), vec![3, 1]);
/// ```
pub fn indices_from_ranks(ranks: &[usize], m: usize) -> Vec<usize> {
    let mut prev = 0usize;
    let diffs: Vec<usize> = ranks
        .iter()
        .map(|&r| {
            let d = r.saturating_sub(prev);
            prev = r;
            d
        })
        .collect();
    (1..=m)
        .map(|j| diffs.iter().filter(|&&d| d >= j).count())
        .collect()
}

/// Evaluates the fields at the sample points: (finite matrices with their points, undefined points).
type Evaluated = (Vec<(Vec<f64>, Vec<Vec<f64>>)>, Vec<Vec<f64>>);
fn evaluate(
    sys: &ControlAffine,
    fields: &[Vec<Expr>],
    sample: &crate::region::Sample,
) -> Result<Evaluated, LieError> {
    let n = sys.n();
    let mut nf = NumFn::new(&fields.concat(), &sys.states, &sample.params)?;
    let mut ok = vec![];
    let mut bad = vec![];
    for x in &sample.points {
        let rows = eval_columns(&mut nf, x, n, fields.len());
        if rows.iter().flatten().all(|v| v.is_finite()) {
            ok.push((x.clone(), rows));
        } else {
            bad.push(x.clone());
        }
    }
    Ok((ok, bad))
}

/// The numeric rank of `fields` at every sample point where they are finite (one
/// equilibration for the whole sample): `(point, rank)` pairs in sample order, and the points
/// where an entry is not finite.
type PointRanks = (Vec<(Vec<f64>, usize)>, Vec<Vec<f64>>);
fn point_ranks(
    sys: &ControlAffine,
    fields: &[Vec<Expr>],
    sample: &crate::region::Sample,
    tol: RankTolerance,
) -> Result<PointRanks, LieError> {
    let (ok, bad) = evaluate(sys, fields, sample)?;
    let (pts, mats): (Vec<Vec<f64>>, Vec<Vec<Vec<f64>>>) = ok.into_iter().unzip();
    let (rs, cs) = equilibration_scales(&mats);
    let ranks = per_point(&pts, &mats, |x, rows| {
        Ok(numeric_rank_scaled(rows, &rs, &cs, tol)
            .map_err(|e| at_point(e, x))?
            .rank)
    })?;
    Ok((pts.into_iter().zip(ranks).collect(), bad))
}

fn sampled_max_rank(
    sys: &ControlAffine,
    fields: &[Vec<Expr>],
    sample: &crate::region::Sample,
    tol: RankTolerance,
) -> Result<usize, LieError> {
    let (ranks, _) = point_ranks(sys, fields, sample, tol)?;
    Ok(ranks.into_iter().map(|(_, r)| r).max().unwrap_or(0))
}

/// The sampled ranks of `fields` (deficient points with their rank, undefined points, and
/// `true` when no point reaches `generic`).
type SampledRanks = (Vec<(Vec<f64>, usize)>, Vec<Vec<f64>>, bool);
fn sampled_ranks(
    sys: &ControlAffine,
    fields: &[Vec<Expr>],
    generic: usize,
    sample: &crate::region::Sample,
    tol: RankTolerance,
) -> Result<SampledRanks, LieError> {
    let (ranks, bad) = point_ranks(sys, fields, sample, tol)?;
    let drops = !ranks.is_empty() && ranks.iter().all(|(_, r)| *r < generic);
    let deficient: Vec<(Vec<f64>, usize)> = ranks.into_iter().filter(|(_, r)| *r < generic).collect();
    Ok((deficient, bad, drops))
}

/// Decides involutivity of `d` (generic: modular ranks of $[G_i, [v_a, v_b]]$; sampled: the
/// numeric ranks at every point) and fills its fields.
fn involutivity(
    sys: &ControlAffine,
    d: &mut GDistribution,
    sample: &crate::region::Sample,
    tol: RankTolerance,
) -> Result<(), LieError> {
    let n = sys.n();
    let k = d.fields.len();
    let mut table = BracketTable::new(d.fields.clone(), sys.states.clone());
    let mut brackets: Vec<(usize, usize, Vec<Expr>)> = vec![];
    for a in 0..k {
        for b in a + 1..k {
            let br = table.bracket(a, b);
            brackets.push((a, b, br));
        }
    }
    d.brackets = brackets.len();
    let nonzero: Vec<&(usize, usize, Vec<Expr>)> = brackets
        .iter()
        .filter(|(_, _, br)| !br.iter().all(Expr::is_exact_zero))
        .collect();
    if nonzero.is_empty() || d.rank >= n {
        d.involutive = Some(true);
        d.involutivity_method = Some(Method::Exact);
        return Ok(());
    }
    let base = columns_to_rows(&d.fields, n);
    let mats: Vec<Vec<Vec<Expr>>> = nonzero
        .iter()
        .map(|(_, _, br)| {
            let mut m = base.clone();
            for (row, e) in m.iter_mut().zip(br) {
                row.push(e.clone());
            }
            m
        })
        .collect();
    let ranks = generic_ranks(&mats);
    let mut method = Method::Exact;
    let mut involutive = true;
    let mut decided = true;
    for ((a, b, _), rk) in nonzero.iter().zip(&ranks) {
        match rk {
            Some((r, meth)) => {
                if *r > d.rank {
                    // a point where the augmented rank exceeds dim G_i proves it
                    involutive = false;
                    method = Method::Exact;
                    d.witness = Some(format!("[{}, {}]", d.names[*a], d.names[*b]));
                    break;
                }
                method = method.and(*meth);
            }
            None => decided = false,
        }
    }
    // ---- sampled: rank of G_i(x) against rank with every bracket at x
    let mut all = d.fields.clone();
    all.extend(nonzero.iter().map(|(_, _, br)| br.clone()));
    let (ok, _) = evaluate(sys, &all, sample)?;
    let (pts, mats): (Vec<Vec<f64>>, Vec<Vec<Vec<f64>>>) = ok.into_iter().unzip();
    let (rs, cs) = equilibration_scales(&mats);
    let ranks = span_and_augmented_ranks(&pts, &mats, k, &rs, &cs, tol)?;
    let mut failing = vec![];
    for (x, (dr, ar)) in pts.into_iter().zip(ranks) {
        if ar.rank > dr.rank {
            failing.push((x, dr.rank, ar.rank));
        }
    }
    if !decided && involutive {
        involutive = failing.is_empty();
        method = sample.method();
    }
    d.not_involutive_count = failing.len();
    failing.truncate(MAX_LISTED_POINTS);
    d.not_involutive_at = failing;
    d.involutive = Some(involutive);
    d.involutivity_method = Some(method);
    Ok(())
}

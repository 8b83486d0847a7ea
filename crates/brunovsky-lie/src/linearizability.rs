//! Full-state feedback linearizability of a single-input system.
//!
//! **Theorem** (Isidori 1995, Thm 4.2.3; Khalil 2002, Thm 13.2). The system
//! $\dot x = f(x) + g(x) u$ is feedback linearizable near $x^0$ iff
//!
//! 1. $\mathrm{rank}\,[g, \mathrm{ad}_f g, \dots, \mathrm{ad}_f^{n-1} g](x^0) = n$, and
//! 2. $\Delta = \mathrm{span}\{g, \mathrm{ad}_f g, \dots, \mathrm{ad}_f^{n-2} g\}$ is involutive near $x^0$.
//!
//! [`check_linearizability`] decides both over a [`Region`].

use crate::controllability::{ControllabilityReport, controllability};
use crate::distribution::{Distribution, InvolutivityReport};
use crate::domain::{DomainReport, DomainStatus, check_domain};
use crate::method::brief;
use crate::numeric::RankTolerance;
use crate::region::Region;
use crate::singular::{SingularSetScan, scan};
use crate::system::ControlAffine;
use crate::{LieError, Method};

/// The verdict of [`check_linearizability`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Linearizable on the whole region: both conditions hold generically, and
    /// their singular sets cannot meet the region — $\det M$ and a non-zero
    /// maximal minor of $\Delta$ are free of the states (decided exactly, on the
    /// expressions) or certified nonzero on the box (interval arithmetic). Never
    /// given on the evidence of a sample alone.
    Linearizable,
    /// Both conditions hold generically, but $\det M$ (or $\Delta$'s rank witness)
    /// depends on the states, so the region may contain singular points: the
    /// system is linearizable on the region minus the singular set. When the
    /// sample shows the singular set meets the region (a sign change, located by
    /// bisection, or a near-zero point) those points are listed in
    /// [`LinearizabilityReport::failing_points`]; when it shows nothing,
    /// [`LinearizabilityReport::singular_set_excluded`] is `false` and the reasons
    /// say "linearizable at every sampled point; the singular set was not
    /// excluded on the region".
    LinearizableAwayFromSingularSet,
    /// A condition fails generically (rank $M < n$ everywhere, or $\Delta$ not involutive).
    NotLinearizable,
}

/// Why a point of the region fails the theorem's conditions.
#[derive(Debug, Clone, PartialEq)]
pub enum FailReason {
    /// $\mathrm{rank}\, M(x) < n$ (singular values in the report's controllability part).
    RankDeficient {
        /// The numeric rank at the point.
        rank: usize,
    },
    /// A bracket of $\Delta$ leaves $\Delta$ at the point.
    NotInvolutive {
        /// Rank of $\Delta(x)$.
        rank: usize,
        /// Rank with the brackets added.
        augmented: usize,
    },
    /// $\Delta$ loses rank at the point (it is singular there).
    SingularDistribution {
        /// Rank of $\Delta(x)$.
        rank: usize,
    },
    /// An entry of $M$, $\Delta$ or a bracket is not finite at the point: a pole or a domain
    /// error of the system there (a singular point, issue 14).
    Undefined,
}

/// A point of the region where the conditions fail.
#[derive(Debug, Clone, PartialEq)]
pub struct FailingPoint {
    /// The point.
    pub x: Vec<f64>,
    /// Why it fails.
    pub reason: FailReason,
}

/// The result of [`check_linearizability`]: both conditions, the verdict, the
/// method, and the failing points.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearizabilityReport {
    /// Condition 1: the controllability matrix and its rank.
    pub controllability: ControllabilityReport,
    /// Condition 2: involutivity of $\mathrm{span}\{g, \dots, \mathrm{ad}_f^{n-2} g\}$.
    pub involutivity: InvolutivityReport,
    /// The verdict.
    pub verdict: Verdict,
    /// How the verdict *over the region* was decided: `Exact` only when both
    /// conditions were decided by the exact zero test *and* their singular sets
    /// cannot meet the region (`det M` and the non-zero minor of $\Delta$ are free
    /// of the states); otherwise `Sampled` with the region's point count and seed.
    pub method: Method,
    /// How the generic conditions (rank $M = n$, $\Delta$ involutive, as identities)
    /// were decided.
    pub generic_method: Method,
    /// Number of sampled points.
    pub points: usize,
    /// Points of the region where a condition fails (at most
    /// [`crate::distribution::MAX_LISTED_POINTS`] per condition).
    pub failing_points: Vec<FailingPoint>,
    /// Human-readable reasons for the verdict, one per line.
    pub reasons: Vec<String>,
    /// `true` only when the singular sets of both conditions provably miss the
    /// region ($\det M$ and a non-zero maximal minor of $\Delta$ free of the
    /// states, or certified nonzero on the box by interval branch and bound —
    /// then `method` is [`Method::Certified`] or weaker): the condition for an
    /// unconditional [`Verdict::Linearizable`].
    /// `false` means the verdict rests on the sample: even with no failing point,
    /// $\{\det M = 0\}$ (expression in `det_scan`) may meet the region.
    pub singular_set_excluded: bool,
    /// `true` when the sample shows a singular set meets the region (a sign
    /// change of $\det M$ or of $\Delta$'s witness, or a point near it).
    pub singular_set_found: bool,
    /// The scan of $\det M$ over the sample: sign changes, located zeros, smallest relative value.
    pub det_scan: Option<SingularSetScan>,
    /// The scan of $\Delta$'s rank witness minor (`None` when $\Delta$ has a
    /// non-zero maximal minor free of the states, or no fields).
    pub distribution_scan: Option<SingularSetScan>,
    /// Where $f$ and $g$ are defined and analytic on the box ([`check_domain`]): an unconditional
    /// [`Verdict::Linearizable`] needs every domain condition to hold on the whole box.
    pub domain: DomainReport,
}

impl LinearizabilityReport {
    /// `true` unless the verdict is [`Verdict::NotLinearizable`].
    pub fn is_linearizable_somewhere(&self) -> bool {
        self.verdict != Verdict::NotLinearizable
    }
}

/// Decides full-state feedback linearizability of a single-input system over `region`.
///
/// # Errors
/// [`LieError::InvalidTolerance`] when `tol` fails [`RankTolerance::validate`]; [`LieError::NotSingleInput`] for `m != 1`;
/// region or evaluation errors.
///
/// # Examples
/// ```
/// use brunovsky_lie::{ControlAffine, Region, RankTolerance, Verdict, check_linearizability};
/// use brunovsky_sym::{Expr, Symbol};
/// let x = vec![Symbol::new("x1"), Symbol::new("x2")];
/// // x1' = sin x2, x2' = u : linearizable where cos x2 != 0
/// let sys = ControlAffine::new("k", x, vec![Symbol::new("u")],
///     vec![Expr::sym("x2").sin(), Expr::zero()], vec![vec![Expr::zero(), Expr::one()]],
///     vec![], Default::default()).unwrap();
/// let region = Region::cube(2, -1.0, 1.0).unwrap();
/// let r = check_linearizability(&sys, &region, RankTolerance::default()).unwrap();
/// // det M = cos x2 depends on the states; cos x2 >= 0.54 on the box is certified by
/// // interval arithmetic, so the singular set is excluded
/// assert_eq!(r.verdict, Verdict::Linearizable);
/// assert!(r.singular_set_excluded && !r.singular_set_found);
/// assert_eq!(r.method.label(), "certified");
/// // on [-2, 2] the sign change of cos x2 locates x2 = +-pi/2
/// let wide = Region::cube(2, -2.0, 2.0).unwrap();
/// let r = check_linearizability(&sys, &wide, RankTolerance::default()).unwrap();
/// assert!(r.singular_set_found);
/// let pi2 = std::f64::consts::FRAC_PI_2;
/// assert!(r.failing_points.iter().any(|p| (p.x[1].abs() - pi2).abs() < 1e-12));
/// ```
pub fn check_linearizability(
    sys: &ControlAffine,
    region: &Region,
    tol: RankTolerance,
) -> Result<LinearizabilityReport, LieError> {
    tol.validate()?;
    if sys.m() != 1 {
        return Err(LieError::NotSingleInput {
            what: "check_linearizability".into(),
            inputs: sys.m(),
        });
    }
    let n = sys.n();
    // where f and g are defined: a model undefined everywhere (or on the whole box) has no verdict
    let domain = check_domain(sys, region)?;
    let ctrl = controllability(sys, region, tol)?;
    let d_fields: Vec<_> = ctrl.columns[..n - 1].to_vec();
    let dist = Distribution::new(sys, d_fields)?;
    let inv = dist.involutivity(region, tol)?;
    let mut reasons = vec![];
    let mut failing = vec![];
    for p in &ctrl.region.deficient {
        failing.push(FailingPoint {
            x: p.x.clone(),
            reason: FailReason::RankDeficient { rank: p.info.rank },
        });
    }
    if ctrl.region.generic_rank < n {
        // every point fails; the generic reason says it all
        failing.clear();
    }
    push_undefined(
        &mut failing,
        ctrl.region.undefined.iter().chain(&inv.undefined).cloned(),
    );
    for p in &inv.failing_points {
        failing.push(FailingPoint {
            x: p.x.clone(),
            reason: FailReason::NotInvolutive {
                rank: p.distribution.rank,
                augmented: p.augmented.rank,
            },
        });
    }
    for p in &inv.singular_points {
        failing.push(FailingPoint {
            x: p.x.clone(),
            reason: FailReason::SingularDistribution { rank: p.info.rank },
        });
    }
    let generic_ok = ctrl.full_rank && inv.involutive;
    if !ctrl.full_rank {
        reasons.push(match &ctrl.det {
            Some(d) if ctrl.det_zero_for_values => format!(
                "det M = {} vanishes for the system's parameter values ({}): rank M < n = {n} everywhere ({})",
                brief(d),
                values_text(sys),
                ctrl.method
            ),
            Some(d) => format!(
                "det M = {} vanishes identically: rank M < n = {n} everywhere ({})",
                brief(d),
                ctrl.method
            ),
            None => format!("rank M < n = {n} generically ({})", ctrl.method),
        });
    } else {
        let det = match (&ctrl.det, &ctrl.det_bound) {
            (Some(d), Some(b)) if b != d => {
                format!(
                    "det M = {} = {} for the system's parameter values",
                    brief(d),
                    brief(b)
                )
            }
            (Some(d), _) => format!("det M = {}", brief(d)),
            _ => String::new(),
        };
        if ctrl.det_depends_on_states {
            reasons.push(format!(
                "rank M = {n} generically ({det}; {}); {} of {} sampled points lie near the singular set det M = 0",
                ctrl.method, ctrl.region.deficient_count, ctrl.region.points
            ));
        } else {
            reasons.push(format!(
                "rank M = {n} everywhere ({det}, free of the states; {})",
                ctrl.method
            ));
        }
    }
    if inv.involutive {
        reasons.push(format!(
            "span{{g, ..., ad_f^{} g}} is involutive ({}; {} brackets)",
            n.saturating_sub(2),
            inv.method,
            inv.brackets.len()
        ));
    } else {
        let w = inv
            .witness
            .as_ref()
            .map(|(i, j, m)| {
                format!(
                    "; the minor with [v{i}, v{j}] is {}, not identically zero",
                    brief(m)
                )
            })
            .unwrap_or_default();
        reasons.push(format!(
            "span{{g, ..., ad_f^{} g}} is not involutive ({}{w}); a bracket leaves it at {} of {} sampled points",
            n.saturating_sub(2),
            inv.method,
            inv.failing_count,
            inv.points
        ));
    }
    // ---- the singular sets: det M, and the rank witness of Delta
    let sample = region.sample(sys)?;
    let state_free = |e: &brunovsky_sym::Expr| sys.states.iter().all(|x| !e.depends_on(x));
    let values = sys.bound_values();
    let bound = |e: &brunovsky_sym::Expr| {
        if values.is_empty() {
            e.clone()
        } else {
            e.subs(&values)
        }
    };
    let det_scan = match &ctrl.det_bound {
        Some(d) if generic_ok => Some(scan(d, &sys.states, &sample, &region.bounds, tol.rtol)?),
        _ => None,
    };
    let dist_free = match inv.symbolic_rank.rank {
        Some(r) => state_free_minor(&dist.matrix(), r, &sys.states, &values),
        None => false,
    };
    let witness = inv.symbolic_rank.witness.as_ref().map(&bound);
    let distribution_scan = match &witness {
        Some(w) if generic_ok && !dist_free => Some(scan(w, &sys.states, &sample, &region.bounds, tol.rtol)?),
        _ => None,
    };
    if let Some(sc) = &det_scan {
        for z in &sc.located {
            if z.pole {
                // a pole: M (or Delta) is undefined there; named in the scan's reason
                continue;
            }
            // det M changes sign across the located point: rank M < n there
            // (the numeric rank there; at most n - 1, which is also used when M is not finite there)
            let sc = (&ctrl.region.row_scale[..], &ctrl.region.col_scale[..]);
            let rank = dist_rank_at(sys, &ctrl.columns, &z.x, &sample, sc, tol)?
                .unwrap_or(n - 1)
                .min(n - 1);
            failing.push(FailingPoint {
                x: z.x.clone(),
                reason: FailReason::RankDeficient { rank },
            });
        }
    }
    // points near the singular set found by minimizing |det M| (no sign change needed)
    // (only when the sample itself showed nothing: no near point, no sign change)
    let unseen = |sc: &&SingularSetScan| sc.near_count == 0 && sc.sign_change.is_none();
    if let Some(x) = det_scan
        .as_ref()
        .filter(unseen)
        .and_then(SingularSetScan::minimized_near)
    {
        let sc = (&ctrl.region.row_scale[..], &ctrl.region.col_scale[..]);
        if let Some(rank) = dist_rank_at(sys, &ctrl.columns, x, &sample, sc, tol)?
            && rank < n
        {
            failing.push(FailingPoint {
                x: x.to_vec(),
                reason: FailReason::RankDeficient { rank },
            });
        }
    }
    if let (Some(sc), Some(r)) = (&distribution_scan, inv.symbolic_rank.rank)
        && (sc.located.iter().any(|z| !z.pole) || sc.minimized_near().is_some())
    {
        let rr = dist.region_rank(region, tol)?;
        for z in &sc.located {
            if z.pole {
                // a pole: M (or Delta) is undefined there; named in the scan's reason
                continue;
            }
            // the witness vanishes there; Delta is singular only if every maximal minor does
            let scales = (&rr.row_scale[..], &rr.col_scale[..]);
            let rank = dist_rank_at(sys, &dist.fields, &z.x, &sample, scales, tol)?;
            if let Some(rank) = rank
                && rank < r
            {
                failing.push(FailingPoint {
                    x: z.x.clone(),
                    reason: FailReason::SingularDistribution { rank },
                });
            }
        }
        if let Some(x) = Some(sc).filter(unseen).and_then(SingularSetScan::minimized_near) {
            let scales = (&rr.row_scale[..], &rr.col_scale[..]);
            if let Some(rank) = dist_rank_at(sys, &dist.fields, x, &sample, scales, tol)?
                && rank < r
            {
                failing.push(FailingPoint {
                    x: x.to_vec(),
                    reason: FailReason::SingularDistribution { rank },
                });
            }
        }
    }
    // excluded: free of the states (decided on the expression), or certified nonzero on the box
    // by interval branch and bound (crate::certify)
    let det_certified = det_scan.as_ref().is_some_and(SingularSetScan::certified_nonzero);
    let dist_certified = distribution_scan
        .as_ref()
        .is_some_and(SingularSetScan::certified_nonzero);
    let det_free =
        (ctrl.det_bound.as_ref().is_some_and(&state_free) && ctrl.method.is_exact()) || det_certified;
    let dist_excluded = dist_free || witness.as_ref().is_none_or(&state_free) || dist_certified;
    let domain_ok = domain.holds_on_box();
    push_undefined(&mut failing, domain.failing_points());
    let singular_set_excluded = generic_ok && det_free && dist_excluded && domain_ok;
    let certified_boxes: usize = det_scan
        .iter()
        .chain(&distribution_scan)
        .filter(|sc| sc.certified_nonzero())
        .filter_map(|sc| sc.certificate.as_ref().map(|c| c.boxes_examined))
        .sum();
    let by_certificate = singular_set_excluded && (det_certified || dist_certified);
    let singular_set_found = !failing.is_empty()
        || det_scan.as_ref().is_some_and(SingularSetScan::meets_region)
        || distribution_scan
            .as_ref()
            .is_some_and(SingularSetScan::meets_region)
        || domain
            .conditions
            .iter()
            .any(|c| matches!(c.status, DomainStatus::Fails { .. }));
    let verdict = if !generic_ok {
        Verdict::NotLinearizable
    } else if singular_set_excluded && failing.is_empty() {
        Verdict::Linearizable
    } else {
        Verdict::LinearizableAwayFromSingularSet
    };
    reasons.extend(domain.summary_lines());
    if generic_ok {
        if let Some(sc) = &det_scan
            && sc.depends_on_states
        {
            reasons.push(sc.summary("det M"));
        }
        if let Some(sc) = &distribution_scan
            && sc.depends_on_states
        {
            reasons.push(sc.summary("the rank witness minor of Delta"));
        }
        let symbolic_params: Vec<&str> = sys
            .params
            .iter()
            .filter(|(_, v)| v.is_none())
            .map(|(p, _)| p.name())
            .collect();
        if let Some(d) = &ctrl.det_bound
            && !symbolic_params.is_empty()
            && sys
                .params
                .keys()
                .any(|p| d.depends_on(p) && symbolic_params.contains(&p.name()))
        {
            reasons.push(format!(
                "with symbolic parameters ({}): valid for the parameter values where det M = {} is not zero \
                 (a condition on the parameters, not checked)",
                symbolic_params.join(", "),
                brief(d)
            ));
        }
        if !singular_set_excluded && !singular_set_found {
            reasons.push(format!(
                "linearizable at every sampled point ({} points); the singular set was NOT excluded on the region \
                 (it depends on the states and a sample cannot rule out a thin set): not an unconditional verdict",
                sample.points.len()
            ));
        } else if singular_set_found {
            reasons.push(format!(
                "the singular set meets the region: linearizable only on the region minus it ({} failing points listed{})",
                failing.len(),
                if det_scan.iter().chain(&distribution_scan).any(|sc| sc.located.iter().any(|z| z.pole)) {
                    "; poles, where the system is undefined, are named above"
                } else {
                    ""
                }
            ));
        }
    }
    let points = sample.points.len();
    let generic_method = ctrl.method.and(inv.method);
    if by_certificate {
        reasons.push(
            "the singular set is certified to miss the region (interval arithmetic with outward rounding on the whole box)"
                .to_string(),
        );
    }
    let method = if by_certificate && verdict != Verdict::NotLinearizable {
        generic_method
            .and(Method::Certified {
                boxes: certified_boxes,
            })
            .and(domain.method())
    } else if verdict == Verdict::NotLinearizable {
        generic_method
    } else if singular_set_excluded {
        generic_method.and(domain.method())
    } else {
        generic_method.and(ctrl.region.method)
    };
    Ok(LinearizabilityReport {
        method,
        generic_method,
        controllability: ctrl,
        involutivity: inv,
        verdict,
        points,
        failing_points: failing,
        reasons,
        singular_set_excluded,
        singular_set_found,
        det_scan,
        distribution_scan,
        domain,
    })
}

/// Appends each of `points` not yet listed in `failing` as [`FailReason::Undefined`].
pub(crate) fn push_undefined(failing: &mut Vec<FailingPoint>, points: impl IntoIterator<Item = Vec<f64>>) {
    for x in points {
        if !failing.iter().any(|p| p.x == x) {
            failing.push(FailingPoint {
                x,
                reason: FailReason::Undefined,
            });
        }
    }
}

/// The bound parameter values, `a = 0, b = 1/2`.
fn values_text(sys: &ControlAffine) -> String {
    let v: Vec<String> = sys
        .bound_values()
        .iter()
        .map(|(p, e)| format!("{} = {e}", p.name()))
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    v.join(", ")
}

/// `true` when some `r x r` minor of `rows` is free of the states and not
/// identically zero (then the rank is `r` everywhere). Budgeted like the exact path.
fn state_free_minor(
    rows: &[Vec<brunovsky_sym::Expr>],
    r: usize,
    states: &[brunovsky_sym::Symbol],
    values: &std::collections::HashMap<brunovsky_sym::Symbol, brunovsky_sym::Expr>,
) -> bool {
    use crate::lie::{determinant, minor_count, submatrix, subsets};
    if r == 0 {
        return true;
    }
    let nr = rows.len();
    let nc = rows.first().map_or(0, |x| x.len());
    if minor_count(nr, nc, r) > crate::distribution::MINOR_COUNT_BUDGET {
        return false;
    }
    let (rs, cs) = (subsets(nr, r), subsets(nc, r));
    for a in &rs {
        for b in &cs {
            let m = determinant(&submatrix(rows, a, b));
            let mb = if values.is_empty() {
                m.clone()
            } else {
                m.subs(values)
            };
            if states.iter().all(|x| !mb.depends_on(x)) && !crate::system::zero_check_bound(&m, values).0.zero
            {
                return true;
            }
        }
    }
    false
}

/// The numeric rank of the fields at `x` (parameter values of the sample, the region's scaling);
/// `None` when an entry is not finite there.
fn dist_rank_at(
    sys: &ControlAffine,
    fields: &[Vec<brunovsky_sym::Expr>],
    x: &[f64],
    sample: &crate::region::Sample,
    (row_scale, col_scale): (&[f64], &[f64]),
    tol: RankTolerance,
) -> Result<Option<usize>, LieError> {
    let d = Distribution::new(sys, fields.to_vec())?;
    match d.rank_at_scaled(x, &sample.params, row_scale, col_scale, tol) {
        Ok(p) => Ok(Some(p.info.rank)),
        Err(LieError::NonFiniteValue { .. }) => Ok(None),
        Err(e) => Err(e),
    }
}

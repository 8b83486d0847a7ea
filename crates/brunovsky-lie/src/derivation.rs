//! The whole feedback-linearization derivation of a single-input system in one
//! value, with text and LaTeX renderings a reader can hold next to a textbook.

use brunovsky_sym::{Expr, LetOptions, let_bind, text_exceeds};

use crate::LieError;
use crate::lie::ad_chain;
use crate::linearizability::{LinearizabilityReport, check_linearizability};
use crate::numeric::RankTolerance;
use crate::output::{OutputCheck, OutputSearch, check_linearizing_output, search_linearizing_outputs};
use crate::region::Region;
use crate::reldeg::{RelativeDegree, relative_degree};
use crate::system::ControlAffine;
use crate::tuple::{FeedbackLinearization, NormalFormCheck, RoundTripCheck};

/// Relative tolerance of the round-trip check $T^{-1}(T(x)) = x$ run by
/// [`Derivation::run`] (Newton stops at residual `1e-12 (1 + |z|)`; the
/// conditioning of $T$ on the plants here costs at most a few digits).
pub const ROUND_TRIP_TOL: f64 = 1e-8;

/// How many failing points of each kind the text rendering lists (the counts are always printed).
const LISTED: usize = 8;

/// Sizes of the derived quantities in distinct DAG nodes (shared subexpressions once), so
/// that growth with the state dimension is visible: $\mathrm{ad}_f^{n-1} g$ (all entries),
/// $L_f^n h$, $T$ (all entries), $\alpha$, $\beta$ (`None` without a tuple).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DerivationSizes {
    /// $\mathrm{ad}_f^{n-1} g$.
    pub ad_last: usize,
    /// $L_f^n h$.
    pub lf_n: Option<usize>,
    /// $T = (h, \dots, L_f^{n-1} h)$.
    pub t: Option<usize>,
    /// $\alpha$.
    pub alpha: Option<usize>,
    /// $\beta$.
    pub beta: Option<usize>,
}

impl DerivationSizes {
    /// `ad_f^(n-1) g: N, L_f^n h: N, T: N, alpha: N, beta: N`.
    pub fn to_text(&self) -> String {
        let o = |v: Option<usize>| v.map_or("-".to_string(), |v| v.to_string());
        format!(
            "ad_f^(n-1) g: {}, L_f^n h: {}, T: {}, alpha: {}, beta: {}",
            self.ad_last,
            o(self.lf_n),
            o(self.t),
            o(self.alpha),
            o(self.beta)
        )
    }
}

/// Every step of the derivation: conditions, output, relative degree, tuple, checks.
#[derive(Debug, Clone)]
pub struct Derivation {
    /// The system (as given).
    pub system: ControlAffine,
    /// $\mathrm{ad}_f^k g$, $k = 0..n-1$.
    pub ad: Vec<Vec<Expr>>,
    /// The two conditions of the theorem and the verdict.
    pub linearizability: LinearizabilityReport,
    /// Linearizing outputs found among the states and their $\{-1,0,1\}$ combinations.
    pub search: OutputSearch,
    /// The output used: the one passed to [`Derivation::run`], else the system's first output,
    /// else the first linearizing output found by the search.
    pub output: Option<Expr>,
    /// The check of that output.
    pub output_check: Option<OutputCheck>,
    /// Its relative degree over the region.
    pub relative_degree: Option<RelativeDegree>,
    /// When the output has no relative degree ($L_g L_f^k h \equiv 0$ for $k < n$, hence for every
    /// $k$): the statement, with the method of its zero tests (`relative_degree` is then `None`).
    pub no_relative_degree: Option<String>,
    /// The tuple, when the relative degree is $n$.
    pub tuple: Option<FeedbackLinearization>,
    /// The symbolic check of the normal form.
    pub normal_form: Option<NormalFormCheck>,
    /// The sampled check of $T^{-1}(T(x)) = x$.
    pub round_trip: Option<RoundTripCheck>,
}

/// The verdict in words (`linearizable away from the singular set`, not the enum name).
pub fn verdict_words(v: crate::Verdict) -> &'static str {
    match v {
        crate::Verdict::Linearizable => "linearizable",
        crate::Verdict::LinearizableAwayFromSingularSet => "linearizable away from the singular set",
        crate::Verdict::NotLinearizable => "not linearizable",
    }
}

/// The verdict in words, as [`verdict_words`]: `linearizable away from the singular set`.
///
/// ```
/// assert_eq!(brunovsky_lie::Verdict::NotLinearizable.to_string(), "not linearizable");
/// ```
impl std::fmt::Display for crate::Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(verdict_words(*self))
    }
}

impl Derivation {
    /// Runs every step for `sys` over `region`, with the output `output` (when
    /// `None`: the system's first output, else the first linearizing output found).
    ///
    /// # Errors
    /// [`LieError::NotSingleInput`], region and evaluation errors. A failing
    /// condition is not an error: it is recorded, and the later steps that
    /// need it are `None`.
    pub fn run(sys: &ControlAffine, output: Option<&Expr>, region: &Region) -> Result<Self, LieError> {
        let tol = RankTolerance::default();
        let lin = check_linearizability(sys, region, tol)?;
        let search = search_linearizing_outputs(sys, 1)?;
        let ad = ad_chain(&sys.f, &sys.g[0], sys.n() - 1, &sys.states);
        let output = output
            .cloned()
            .or_else(|| sys.outputs.first().cloned())
            .or_else(|| search.found.first().map(|c| c.lambda.clone()));
        let mut no_relative_degree = None;
        let (output_check, rd) = match &output {
            Some(h) => {
                let oc = check_linearizing_output(sys, h)?;
                let rd = match relative_degree(sys, h, Some(region), tol) {
                    Ok(rd) => Some(rd),
                    Err(LieError::NoRelativeDegree { n, method, .. }) => {
                        no_relative_degree = Some(format!(
                            "the output has no relative degree: L_g L_f^k h = 0 for every k ({method}: zero for k = 0..{}, hence for every k, since a relative degree cannot exceed n = {n}); the input never reaches the output",
                            n - 1
                        ));
                        None
                    }
                    Err(e) => return Err(e),
                };
                (Some(oc), rd)
            }
            None => (None, None),
        };
        let tuple = match (&output, &rd) {
            (Some(h), Some(rd)) if rd.r == sys.n() => Some(FeedbackLinearization::new(sys, h)?),
            _ => None,
        };
        let normal_form = tuple.as_ref().map(|t| t.verify_normal_form());
        let round_trip = match &tuple {
            Some(t) => Some(t.check_round_trip(region, ROUND_TRIP_TOL)?),
            None => None,
        };
        Ok(Self {
            system: sys.clone(),
            ad,
            linearizability: lin,
            search,
            output,
            output_check,
            relative_degree: rd,
            no_relative_degree,
            tuple,
            normal_form,
            round_trip,
        })
    }

    /// The sizes of the derived quantities, in distinct DAG nodes (see [`DerivationSizes`]).
    pub fn sizes(&self) -> DerivationSizes {
        let t = self.tuple.as_ref();
        DerivationSizes {
            ad_last: self.ad.last().map_or(0, |v| Expr::node_count_of(v)),
            lf_n: t.map(|t| t.lf_n.node_count()),
            t: t.map(|t| Expr::node_count_of(&t.t)),
            alpha: t.map(|t| t.alpha.node_count()),
            beta: t.map(|t| t.beta.node_count()),
        }
    }

    /// A plain-text rendering (expressions in `brunovsky-sym`'s text form; no floats
    /// except rounded failing points).
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let sys = &self.system;
        let names: Vec<&str> = sys.states.iter().map(|x| x.name()).collect();
        let push = |s: &mut String, line: String| {
            s.push_str(&line);
            s.push('\n');
        };
        push(&mut s, format!("system: {}", sys.name));
        push(&mut s, format!("states x = ({})", names.join(", ")));
        push(&mut s, format!("f = {}", vec_text(&sys.f)));
        push(&mut s, format!("g = {}", vec_text(&sys.g[0])));
        push(&mut s, String::new());
        push(
            &mut s,
            "-- condition 1: rank [g, ad_f g, ..., ad_f^(n-1) g] = n".into(),
        );
        for (k, v) in self.ad.iter().enumerate() {
            push(&mut s, format!("ad_f^{k} g = {}", vec_text(v)));
        }
        let c = &self.linearizability.controllability;
        push(&mut s, "M =".into());
        for row in &c.matrix {
            push(&mut s, format!("  {}", vec_text(row)));
        }
        if let Some(d) = &c.det {
            push(&mut s, format!("det M = {}", show(d)));
            if let Some(b) = c.det_bound.as_ref().filter(|b| *b != d) {
                push(
                    &mut s,
                    format!(
                        "det M = {} with the system's parameter values (the decisions use these)",
                        show(b)
                    ),
                );
            }
        }
        if c.full_rank {
            push(
                &mut s,
                format!(
                    "rank M = n generically: true ({}); det M depends on x: {}; rank-deficient sample points: {} of {}{}",
                    c.method,
                    c.det_depends_on_states,
                    c.region.deficient_count,
                    c.region.points,
                    settled_text(c.region.settled, "rank n at every point")
                ),
            );
        } else {
            // rank M < n identically: every point is rank-deficient; the sample only shows the rank
            push(
                &mut s,
                format!(
                    "rank M = n generically: false ({}): rank M = {} < n = {} at every point; the sample ({} points) shows rank at most {}",
                    c.method,
                    c.region.generic_rank,
                    sys.n(),
                    c.region.points,
                    c.region.max_rank
                ),
            );
        }
        for p in c.region.deficient.iter().take(LISTED) {
            push(
                &mut s,
                format!("  rank {} at x = {}", p.info.rank, point_text(&p.x)),
            );
        }
        push(&mut s, String::new());
        push(
            &mut s,
            "-- condition 2: span{g, ..., ad_f^(n-2) g} involutive".into(),
        );
        let inv = &self.linearizability.involutivity;
        for b in &inv.brackets {
            push(
                &mut s,
                format!("[ad_f^{} g, ad_f^{} g] = {}", b.i, b.j, vec_text(&b.field)),
            );
        }
        if let Some((i, j, m)) = &inv.witness {
            push(
                &mut s,
                format!(
                    "minor with [ad_f^{i} g, ad_f^{j} g] (not identically zero): {}",
                    show(m)
                ),
            );
        }
        let where_fails = if inv.failing_count == 0 {
            format!(
                "no bracket leaves the span at any of the {} sample points{}",
                inv.points,
                settled_text(inv.settled, "involutivity at every point (it holds generically)")
            )
        } else if inv.involutive {
            // exact involutivity holds generically; at these points the span's rank drops
            // (it is singular there), so a bracket is not in it only there
            format!(
                "a bracket leaves the span at {} of {} sample points, where the distribution's rank drops ({} singular points): it is singular there, not non-involutive",
                inv.failing_count, inv.points, inv.singular_count
            )
        } else {
            format!(
                "a bracket leaves the span at {} of {} sample points",
                inv.failing_count, inv.points
            )
        };
        push(
            &mut s,
            format!("involutive: {} ({}); {where_fails}", inv.involutive, inv.method),
        );
        push(&mut s, String::new());
        push(
            &mut s,
            format!(
                "verdict: {} ({})",
                verdict_words(self.linearizability.verdict),
                self.linearizability.method
            ),
        );
        let lin = &self.linearizability;
        if lin.verdict != crate::Verdict::NotLinearizable {
            push(
                &mut s,
                format!(
                    "singular set excluded on the region: {}{}",
                    lin.singular_set_excluded,
                    // the verdict's method is the weakest of its parts (a randomized generic
                    // rank with a certified singular set is "randomized"): ask the scans
                    if lin.singular_set_excluded
                        && lin
                            .det_scan
                            .iter()
                            .chain(&lin.distribution_scan)
                            .any(|sc| sc.certified_nonzero())
                    {
                        " (certified on the box by interval arithmetic)"
                    } else if lin.singular_set_excluded {
                        " (det M and the distribution's minor are free of the states)"
                    } else if lin.singular_set_found {
                        "; the sample shows it meets the region"
                    } else {
                        "; linearizable at every sampled point, but the singular set was not excluded"
                    }
                ),
            );
        }
        for r in &self.linearizability.reasons {
            push(&mut s, format!("  {r}"));
        }
        let located: Vec<&crate::FailingPoint> = lin
            .failing_points
            .iter()
            .filter(|p| {
                lin.det_scan
                    .iter()
                    .chain(&lin.distribution_scan)
                    .any(|sc| sc.located.iter().any(|z| z.x == p.x))
            })
            .collect();
        for p in located.iter().take(LISTED) {
            push(
                &mut s,
                format!("  singular point located by bisection: x = {}", point_text(&p.x)),
            );
        }
        push(&mut s, String::new());
        push(&mut s, "-- linearizing output".into());
        let found: Vec<String> = self.search.found.iter().map(|c| show(&c.lambda)).collect();
        push(
            &mut s,
            format!(
                "candidates that work ({} tried): [{}]",
                self.search.tried,
                found.join(", ")
            ),
        );
        if let (Some(h), Some(oc)) = (&self.output, &self.output_check) {
            let vals: Vec<String> = oc.values.iter().map(|z| show(&z.expr)).collect();
            push(
                &mut s,
                format!(
                    "lambda = {h}: L_(ad_f^k g) lambda, k = 0..: [{}]; works: {}",
                    vals.join(", "),
                    oc.works
                ),
            );
        }
        if let Some(why) = &self.no_relative_degree {
            push(&mut s, String::new());
            push(&mut s, "-- relative degree".into());
            push(&mut s, why.clone());
        }
        if let Some(rd) = &self.relative_degree {
            push(&mut s, String::new());
            push(&mut s, "-- relative degree".into());
            let lg: Vec<String> = rd.lg_lf.iter().map(|z| show(&z.expr)).collect();
            push(&mut s, format!("L_g L_f^k h, k = 0..r-1: [{}]", lg.join(", ")));
            if !rd.zero_for_values.is_empty() {
                push(
                    &mut s,
                    format!(
                        "  L_g L_f^k h vanishes for the system's parameter values at k = {:?} (not as a formula)",
                        rd.zero_for_values
                    ),
                );
            }
            push(
                &mut s,
                format!(
                    "r = {} ({}); undefined at {} of {} sample points",
                    rd.r, rd.method, rd.undefined_count, rd.points
                ),
            );
            for x in rd.undefined_at.iter().take(LISTED) {
                push(
                    &mut s,
                    format!("  leading coefficient vanishes at x = {}", point_text(x)),
                );
            }
            if let Some(sc) = &rd.leading_scan {
                push(&mut s, format!("  {}", sc.summary("L_g L_f^(r-1) h")));
                for z in sc.located.iter().take(LISTED) {
                    push(
                        &mut s,
                        format!(
                            "  the leading coefficient changes sign at x = {} ({} value {:.3e}; relative degree undefined there)",
                            point_text(&z.x),
                            if z.pole { "a pole:" } else { "a zero:" },
                            z.value
                        ),
                    );
                }
            }
        }
        if let Some(t) = &self.tuple {
            push(&mut s, String::new());
            push(&mut s, "-- tuple".into());
            for (i, e) in t.t.iter().enumerate() {
                push(&mut s, format!("z{} = T{} = {}", i + 1, i + 1, show(e)));
            }
            push(&mut s, format!("L_f^n h = {}", show(&t.lf_n)));
            push(&mut s, format!("L_g L_f^(n-1) h = {}", show(&t.lg_lf)));
            push(&mut s, format!("alpha = {}", show(&t.alpha)));
            // the expansion of an alpha too long to print is longer still: not tried
            let expanded = if too_long(&t.alpha) {
                None
            } else {
                t.alpha.expand_within(EXPANDED_ALPHA_BUDGET)
            };
            match expanded {
                Some(e) if !too_long(&e) => push(&mut s, format!("alpha (expanded) = {}", e.to_text())),
                Some(e) => push(
                    &mut s,
                    format!("alpha (expanded) = ({} monomials; too long to print)", terms(&e)),
                ),
                None => push(
                    &mut s,
                    format!(
                        "alpha (expanded): not built (more than {EXPANDED_ALPHA_BUDGET} monomial products)"
                    ),
                ),
            }
            push(&mut s, format!("beta = {}", show(&t.beta)));
            let mut quantities: Vec<Expr> = t.t.clone();
            quantities.extend([t.lf_n.clone(), t.alpha.clone(), t.beta.clone()]);
            if quantities.iter().any(too_long) {
                let mut labels: Vec<String> = (1..=t.t.len()).map(|i| format!("T{i}")).collect();
                labels.extend(["L_f^n h".to_string(), "alpha".into(), "beta".into()]);
                let labels: Vec<&str> = labels.iter().map(String::as_str).collect();
                let form = let_bind(&quantities, LetOptions::default().prefix("w"));
                push(
                    &mut s,
                    format!(
                        "T, L_f^n h, alpha, beta with shared subexpressions named once ({} bindings):",
                        form.bindings.len()
                    ),
                );
                for l in form.to_text_labeled(&labels).lines() {
                    push(&mut s, format!("  {l}"));
                }
            }
            push(&mut s, format!("A_c = {:?}", matrix_rows(&t.a_c)));
            push(&mut s, format!("B_c = {:?}", t.b_c.iter().collect::<Vec<_>>()));
            push(&mut s, format!("size (DAG nodes): {}", self.sizes().to_text()));
            match &t.inverse {
                Some(inv) => {
                    for (x, e) in t.states.iter().zip(&inv.x) {
                        push(&mut s, format!("{x} = {}", show(e)));
                    }
                    // the pivots that are nonzero numbers say nothing; each other one once
                    let mut conds: Vec<String> = vec![];
                    for c in inv.conditions() {
                        let text = c.to_string();
                        let nonzero_number = c.as_f64().is_some_and(|v| v != 0.0 && v.is_finite());
                        if !nonzero_number && !conds.contains(&text) {
                            conds.push(text);
                        }
                    }
                    push(
                        &mut s,
                        if conds.is_empty() {
                            "T^-1 valid everywhere (every pivot is a nonzero number)".to_string()
                        } else if conds.len() == 1 {
                            format!("T^-1 valid where {} != 0", conds[0])
                        } else {
                            format!("T^-1 valid where each of [{}] != 0", conds.join(", "))
                        },
                    );
                }
                None => push(&mut s, "T^-1: no closed form (Newton's method only)".into()),
            }
        }
        if let Some(nf) = &self.normal_form {
            push(
                &mut s,
                format!(
                    "normal form dT/dx (f + g (alpha + beta v)) = A_c T + B_c v: {} ({})",
                    nf.holds, nf.method
                ),
            );
        }
        if let Some(rt) = &self.round_trip {
            let unconverged = rt.newton_failure_count - rt.newton_other_preimage_count;
            let newton = if rt.newton_outside_count > 0 || rt.newton_inaccurate_count > 0 {
                // a preimage off the region refutes nothing on it: said apart
                let parts: Vec<String> = [
                    (
                        unconverged - rt.newton_outside_count - rt.newton_inaccurate_count,
                        "did not converge",
                    ),
                    (
                        rt.newton_inaccurate_count,
                        "reached x only to within Newton's accuracy there (an ill-conditioned Jacobian)",
                    ),
                    (
                        rt.newton_other_preimage_count,
                        "reached another preimage in the region",
                    ),
                    (rt.newton_outside_count, "reached a preimage off the region"),
                ]
                .iter()
                .filter(|(k, _)| *k > 0)
                .map(|(k, w)| format!("{k} {w}"))
                .collect();
                format!(
                    "Newton failures {} ({})",
                    rt.newton_failure_count,
                    parts.join(", ")
                )
            } else if unconverged > 0
                && rt.newton_other_preimage_count == 0
                && rt.closed_form_max_error.is_some()
            {
                // the closed form verifies those points: Newton's failure to converge from the
                // centre is the method's, not T's
                format!(
                    "Newton failures {unconverged} (did not converge from the centre; the closed form holds there)"
                )
            } else if unconverged > 0 && rt.newton_other_preimage_count > 0 {
                format!(
                    "Newton failures {} ({unconverged} did not converge, {} reached another preimage)",
                    rt.newton_failure_count, rt.newton_other_preimage_count
                )
            } else {
                format!("Newton failures {}", rt.newton_failure_count)
            };
            let settled = if rt.settled.is_settled() {
                ", the random points only, as a numeric cross-check: every pivot is a nonzero number and T is entire, so T is a bijection of R^n"
            } else {
                ""
            };
            push(
                &mut s,
                format!(
                    "T^-1(T(x)) = x on the sample (closed form; Newton from the region's centre): {} ({} points{settled}; {newton}; closed-form failures {})",
                    rt.holds,
                    rt.points,
                    rt.closed_form_failures.len()
                ),
            );
        }
        s
    }

    /// A LaTeX rendering (`align*`-ready lines, one equation per line).
    pub fn to_latex(&self) -> String {
        let mut s = String::new();
        let sys = &self.system;
        let line = |s: &mut String, l: String| {
            s.push_str(&l);
            s.push_str(" \\\\\n");
        };
        line(&mut s, format!("f(x) &= {}", vec_latex(&sys.f)));
        line(&mut s, format!("g(x) &= {}", vec_latex(&sys.g[0])));
        for (k, v) in self.ad.iter().enumerate().skip(1) {
            line(&mut s, format!("\\mathrm{{ad}}_f^{{{k}}} g &= {}", vec_latex(v)));
        }
        let c = &self.linearizability.controllability;
        line(&mut s, format!("M &= {}", matrix_latex(&c.matrix)));
        if let Some(d) = &c.det {
            line(&mut s, format!("\\det M &= {}", show_latex(d)));
            if let Some(b) = c.det_bound.as_ref().filter(|b| *b != d) {
                line(
                    &mut s,
                    format!("&= {} \\quad \\text{{(parameter values)}}", b.to_latex()),
                );
            }
        }
        let lin = &self.linearizability;
        let verdict = match lin.verdict {
            crate::Verdict::Linearizable => "linearizable on the region".to_string(),
            crate::Verdict::NotLinearizable => "not linearizable".to_string(),
            crate::Verdict::LinearizableAwayFromSingularSet if lin.singular_set_found => {
                "linearizable away from the singular set, which meets the region".to_string()
            }
            crate::Verdict::LinearizableAwayFromSingularSet => {
                "linearizable at every sampled point; the singular set was not excluded".to_string()
            }
        };
        line(&mut s, format!("&\\text{{{verdict}}}"));
        for b in &self.linearizability.involutivity.brackets {
            line(
                &mut s,
                format!(
                    "[\\mathrm{{ad}}_f^{{{}}} g, \\mathrm{{ad}}_f^{{{}}} g] &= {}",
                    b.i,
                    b.j,
                    vec_latex(&b.field)
                ),
            );
        }
        if let Some(h) = &self.output {
            line(&mut s, format!("\\lambda(x) &= {}", h.to_latex()));
        }
        if self.no_relative_degree.is_some() {
            line(
                &mut s,
                "&\\text{no relative degree: } L_g L_f^k h = 0 \\text{ for every } k".to_string(),
            );
        }
        if let Some(rd) = &self.relative_degree {
            for (k, z) in rd.lg_lf.iter().enumerate() {
                line(&mut s, format!("L_g L_f^{{{k}}} h &= {}", z.expr.to_latex()));
            }
            line(&mut s, format!("r &= {}", rd.r));
        }
        if let Some(t) = &self.tuple {
            let mut quantities: Vec<Expr> = t.t.clone();
            quantities.extend([t.alpha.clone(), t.beta.clone()]);
            if quantities.iter().any(too_long) {
                // shared subexpressions named once: w_1, w_2, ...
                let form = let_bind(&quantities, LetOptions::default().prefix("w"));
                for (name, body) in &form.bindings {
                    line(
                        &mut s,
                        format!("{} &= {}", Expr::symbol(name).to_latex(), body.to_latex()),
                    );
                }
                let n = t.t.len();
                line(&mut s, format!("T(x) &= {}", vec_latex(&form.results[..n])));
                line(&mut s, format!("\\alpha(x) &= {}", form.results[n].to_latex()));
                line(&mut s, format!("\\beta(x) &= {}", form.results[n + 1].to_latex()));
            } else {
                line(&mut s, format!("T(x) &= {}", vec_latex(&t.t)));
                line(&mut s, format!("\\alpha(x) &= {}", t.alpha.to_latex()));
                if let Some(e) = t.alpha.expand_within(EXPANDED_ALPHA_BUDGET)
                    && !too_long(&e)
                {
                    line(
                        &mut s,
                        format!("\\alpha(x) &= {} \\quad \\text{{(expanded)}}", e.to_latex()),
                    );
                }
                line(&mut s, format!("\\beta(x) &= {}", t.beta.to_latex()));
            }
            if let Some(inv) = &t.inverse {
                line(&mut s, format!("T^{{-1}}(z) &= {}", vec_latex(&inv.x)));
            }
        }
        s
    }
}

/// Expressions whose text is longer than this are shown by their size (and the tuple in its
/// let-bound form) instead of as a tree.
pub const SHOW_CHARS: usize = 2_000;

/// The expansion budget (monomial products) of the printed `alpha (expanded)`.
pub const EXPANDED_ALPHA_BUDGET: usize = 20_000;

/// `e` as text when it is at most [`SHOW_CHARS`] long, else its size.
fn show(e: &Expr) -> String {
    if too_long(e) {
        format!("<{} DAG nodes>", e.node_count())
    } else {
        e.to_text()
    }
}

/// `true` when `e` prints longer than [`SHOW_CHARS`]: a DAG of more than `2 * SHOW_CHARS`
/// nodes always does (every node adds a character, or has two children that do), which saves
/// the length estimate on large expressions.
fn too_long(e: &Expr) -> bool {
    e.node_count_exceeds(2 * SHOW_CHARS) || text_exceeds(e, SHOW_CHARS)
}

fn show_latex(e: &Expr) -> String {
    if too_long(e) {
        format!("\\langle\\text{{{} DAG nodes}}\\rangle", e.node_count())
    } else {
        e.to_latex()
    }
}

fn terms(e: &Expr) -> usize {
    match e.node() {
        brunovsky_sym::Node::Add(v) => v.len(),
        _ => 1,
    }
}

fn vec_text(v: &[Expr]) -> String {
    let parts: Vec<String> = v.iter().map(show).collect();
    format!("[{}]", parts.join(", "))
}

fn vec_latex(v: &[Expr]) -> String {
    let parts: Vec<String> = v.iter().map(show_latex).collect();
    format!("\\begin{{bmatrix}} {} \\end{{bmatrix}}", parts.join(" \\\\ "))
}

fn matrix_latex(rows: &[Vec<Expr>]) -> String {
    let rs: Vec<String> = rows
        .iter()
        .map(|r| r.iter().map(show_latex).collect::<Vec<_>>().join(" & "))
        .collect();
    format!("\\begin{{bmatrix}} {} \\end{{bmatrix}}", rs.join(" \\\\ "))
}

fn matrix_rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

/// A point rounded to 6 significant decimals for printing.
pub(crate) fn point_text(x: &[f64]) -> String {
    let parts: Vec<String> = x.iter().map(|v| format!("{:.6}", v)).collect();
    format!("({})", parts.join(", "))
}

/// The words after a settled pass's point count: which points were used and why no grid
/// (`then`: what the exact analysis gives at every point); "" when not settled.
fn settled_text(settled: crate::Settled, then: &str) -> String {
    if settled.is_settled() {
        format!(
            " (the random points only, as a numeric cross-check: entire entries and {} give {then})",
            settled.reason()
        )
    } else {
        String::new()
    }
}

//! Where a system is defined: the domain conditions of $f$, $g$ and the outputs, decided on the
//! region's box.
//!
//! Every formula of a system file is built from rationals, $\pi$, symbols, `+ - * /`, rational
//! powers and `sin cos tan exp ln abs`. Such a formula is real-analytic on the open set where
//!
//! - every **denominator** $b$ of a negative integer power $b^{-k}$ is $\ne 0$,
//! - every **base** $b$ of a non-integer power $b^{p/q}$ (`sqrt` included) is $> 0$,
//! - every argument $a$ of $\ln a$ is $> 0$,
//! - every argument $a$ of $\tan a$ has $\cos a \ne 0$,
//! - every argument $a$ of $|a|$ is $\ne 0$ (where $|\cdot|$ is smooth),
//!
//! and derivatives of any order (the brackets $\mathrm{ad}_f^k g$, $L_f^k h$, $\alpha$, $\beta$)
//! are analytic there too, with no new singularity. [`check_domain`] collects these
//! conditions (the *domain conditions*) from $f$, $g$ and the outputs, binds the parameter values,
//! and decides each on the box:
//!
//! - free of the states: decided exactly; a condition that fails makes the model undefined
//!   **everywhere** ([`LieError::UndefinedModel`]: no verdict exists; e.g. `x3' = x1/L` with
//!   `L = 0`); one that depends only on symbolic parameters is stated, not decided;
//! - depending on the states: certified on the whole box by interval branch and bound
//!   ([`crate::certify_nonzero`], which also proves the condition's function defined and
//!   continuous there); where that fails, the sample is searched for points that violate it
//!   (listed), and a condition violated at every sampled point and nowhere certified is an error
//!   ([`LieError::UndefinedOnRegion`]).
//!
//! A positive linearizability verdict needs every condition to hold on the whole box; otherwise
//! the verdict is restricted to the box minus the set where the system is undefined.

use std::collections::{BTreeMap, HashMap, HashSet};

use brunovsky_sym::{Expr, Func, Node, Symbol};

use crate::certify::{BoxOptions, certify_nonzero};
use crate::region::Region;
use crate::system::ControlAffine;
use crate::{LieError, Method};

/// At most this many violating sample points are listed per condition.
pub const MAX_DOMAIN_POINTS: usize = 8;

/// What a domain condition asks of its function $c(x)$.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DomainKind {
    /// $c \ne 0$ for a denominator $c$ (a negative integer power $c^{-k}$).
    Denominator,
    /// $c > 0$ for the base $c$ of a non-integer power $c^{e}$ (`sqrt` is $e = 1/2$); the
    /// exponent is kept as text (`5/2`).
    FractionalPower {
        /// The exponent, as printed.
        exponent: String,
    },
    /// $c > 0$ for the argument of $\ln c$.
    Logarithm,
    /// $\cos c \ne 0$ for the argument $c$ of $\tan c$ (the function decided is $\cos c$).
    TangentPole,
    /// $c \ne 0$ for the argument of $|c|$ (not differentiable at $0$).
    AbsoluteValue,
}

impl DomainKind {
    /// `true` when the condition is $c > 0$ (else $c \ne 0$).
    pub fn needs_positive(&self) -> bool {
        matches!(self, DomainKind::FractionalPower { .. } | DomainKind::Logarithm)
    }
}

/// How a domain condition stands on the box.
#[derive(Debug, Clone, PartialEq)]
pub enum DomainStatus {
    /// It holds on the whole box: free of the states and decided exactly, or certified by interval
    /// arithmetic (`method` says which).
    Holds {
        /// [`Method::Exact`] or [`Method::Certified`].
        method: Method,
    },
    /// It depends only on symbolic parameters: the system is defined where it holds (a condition
    /// on the parameters, not decided).
    OnParameters,
    /// Sampled points of the box violate it: the system is undefined (or not smooth) there.
    Fails {
        /// Violating points (at most [`MAX_DOMAIN_POINTS`]).
        points: Vec<Vec<f64>>,
        /// How many sampled points violate it.
        count: usize,
        /// Sampled points.
        of: usize,
    },
    /// Not certified on the box, and no sampled point violates it: a thin set where the system
    /// is undefined may meet the box (the interval enclosure could not exclude it).
    NotExcluded {
        /// Interval evaluations spent.
        boxes: usize,
    },
}

/// One domain condition of the system.
#[derive(Debug, Clone, PartialEq)]
pub struct DomainCondition {
    /// What is asked of `condition`.
    pub kind: DomainKind,
    /// Where it occurs first: `f[3] (x3')`, `g[2]`, `g_2[1]`, `output 1`.
    pub entry: String,
    /// The sub-expression that imposes it, as written (parameters symbolic): `x1^(5/2)`, `1/L`.
    pub term: Expr,
    /// The function that must be nonzero (or positive), parameters symbolic.
    pub symbolic: Expr,
    /// The same with the parameter values bound (what is decided).
    pub condition: Expr,
    /// How it stands on the box.
    pub status: DomainStatus,
}

impl DomainCondition {
    /// The requirement in words: `x1 > 0`, `L != 0`, `cos(x2) != 0`.
    pub fn requirement(&self) -> String {
        let op = if self.kind.needs_positive() { ">" } else { "!=" };
        format!("{} {op} 0", self.symbolic)
    }
}

/// The result of [`check_domain`]: every domain condition and how it stands on the box.
#[derive(Debug, Clone, PartialEq)]
pub struct DomainReport {
    /// The conditions, in order of first occurrence (duplicates merged).
    pub conditions: Vec<DomainCondition>,
    /// The box.
    pub bounds: Vec<(f64, f64)>,
    /// Sampled points used for the conditions that were not certified.
    pub points: usize,
}

impl DomainReport {
    /// `true` when every condition holds on the whole box (exactly or certified), or holds
    /// given only conditions on symbolic parameters: $f$, $g$ and the outputs are then defined
    /// and analytic on the box.
    pub fn holds_on_box(&self) -> bool {
        self.conditions
            .iter()
            .all(|c| matches!(c.status, DomainStatus::Holds { .. } | DomainStatus::OnParameters))
    }

    /// Sampled points where some condition fails.
    pub fn failing_points(&self) -> Vec<Vec<f64>> {
        let mut out: Vec<Vec<f64>> = vec![];
        for c in &self.conditions {
            if let DomainStatus::Fails { points, .. } = &c.status {
                for p in points {
                    if !out.contains(p) {
                        out.push(p.clone());
                    }
                }
            }
        }
        out
    }

    /// The weakest method among the conditions that hold ([`Method::Exact`] when there are none).
    pub fn method(&self) -> Method {
        self.conditions
            .iter()
            .fold(Method::Exact, |m, c| match &c.status {
                DomainStatus::Holds { method } => m.and(*method),
                _ => m,
            })
    }

    /// One line per condition that is not plainly satisfied (state-free and exact conditions are
    /// summarized in one line), for the verdict's reasons.
    pub fn summary_lines(&self) -> Vec<String> {
        let mut out = vec![];
        let mut certified = vec![];
        let mut on_params = vec![];
        for c in &self.conditions {
            match &c.status {
                DomainStatus::Holds {
                    method: Method::Certified { .. },
                } => certified.push(c.requirement()),
                DomainStatus::Holds { .. } => {}
                DomainStatus::OnParameters => on_params.push(c.requirement()),
                DomainStatus::Fails { points, count, of } => out.push(format!(
                    "{} in {} needs {}: the system is undefined or not smooth where it fails, at {count} of {of} sampled points{}; the verdict holds only where {}",
                    c.term,
                    c.entry,
                    c.requirement(),
                    points
                        .first()
                        .map(|p| format!(", e.g. x = {}", point_text(p)))
                        .unwrap_or_default(),
                    c.requirement()
                )),
                DomainStatus::NotExcluded { boxes } => out.push(format!(
                    "{} (from {} in {}) is not certified on the box ({boxes} interval boxes): the set where the system is undefined may meet the region",
                    c.requirement(),
                    c.term,
                    c.entry
                )),
            }
        }
        if !on_params.is_empty() {
            out.insert(
                0,
                format!(
                    "f and g are defined where {} (conditions on the symbolic parameters, not checked)",
                    on_params.join(", ")
                ),
            );
        }
        if !certified.is_empty() {
            out.insert(
                0,
                format!(
                    "the system is defined and analytic on the box: {} certified (interval arithmetic)",
                    certified.join(", ")
                ),
            );
        }
        out
    }
}

fn point_text(x: &[f64]) -> String {
    let v: Vec<String> = x.iter().map(|v| format!("{v:.4}")).collect();
    format!("({})", v.join(", "))
}

/// The domain conditions of one formula, appended to `out` (deduplicated by function and kind).
fn collect(e: &Expr, entry: &str, seen: &mut HashSet<Expr>, out: &mut Vec<(DomainKind, String, Expr, Expr)>) {
    let mut stack = vec![e.clone()];
    while let Some(e) = stack.pop() {
        if !seen.insert(e.clone()) {
            continue;
        }
        let found = match e.node() {
            Node::Add(ts) | Node::Mul(ts) => {
                stack.extend(ts.iter().cloned());
                None
            }
            Node::Pow(b, p) => {
                stack.push(b.clone());
                if !p.is_integer() {
                    Some((
                        DomainKind::FractionalPower {
                            exponent: p.to_string(),
                        },
                        b.clone(),
                    ))
                } else if p.is_negative() {
                    Some((DomainKind::Denominator, b.clone()))
                } else {
                    None
                }
            }
            Node::Func(f, a) => {
                stack.push(a.clone());
                match f {
                    Func::Ln => Some((DomainKind::Logarithm, a.clone())),
                    Func::Tan => Some((DomainKind::TangentPole, a.cos())),
                    Func::Abs => Some((DomainKind::AbsoluteValue, a.clone())),
                    _ => None,
                }
            }
            _ => None,
        };
        if let Some((kind, c)) = found
            && !out.iter().any(|(k, _, _, s)| *k == kind && *s == c)
        {
            out.push((kind, entry.to_string(), e.clone(), c));
        }
    }
}

/// The domain conditions of `sys` ($f$, $g$, the outputs) decided on `region`'s box (module
/// docs). Parameter values: the system's bound values, overridden by `region.params`.
///
/// # Errors
/// [`LieError::UndefinedModel`] when a condition free of the states fails for the parameter
/// values (the model is undefined everywhere); [`LieError::UndefinedOnRegion`] when a condition
/// fails at every sampled point and holds at none of the box (the model is undefined on the
/// whole region); region errors.
///
/// # Examples
/// ```
/// use brunovsky_lie::{ControlAffine, DomainStatus, Region, check_domain};
/// use brunovsky_sym::{parse, Symbol};
/// let x = vec![Symbol::new("x1"), Symbol::new("x2")];
/// let f = vec![parse("x2 + x1^2.5").unwrap(), parse("0").unwrap()];
/// let g = vec![vec![parse("0").unwrap(), parse("1").unwrap()]];
/// let sys = ControlAffine::new("frac", x, vec![Symbol::new("u")], f, g, vec![], Default::default()).unwrap();
/// // x1^(5/2) needs x1 > 0: certified on [0.5, 2] x [-2, 2], violated on [-2, 2]^2
/// let ok = check_domain(&sys, &Region::new(vec![(0.5, 2.0), (-2.0, 2.0)]).unwrap()).unwrap();
/// assert!(ok.holds_on_box());
/// let bad = check_domain(&sys, &Region::cube(2, -2.0, 2.0).unwrap()).unwrap();
/// assert!(!bad.holds_on_box());
/// assert!(matches!(bad.conditions[0].status, DomainStatus::Fails { .. }));
/// ```
pub fn check_domain(sys: &ControlAffine, region: &Region) -> Result<DomainReport, LieError> {
    let sample = region.sample(sys)?;
    let mut found = vec![];
    let mut seen = HashSet::new();
    let m = sys.m();
    for (i, e) in sys.f.iter().enumerate() {
        let entry = format!("f[{}] ({}')", i + 1, sys.states[i].name());
        collect(e, &entry, &mut seen, &mut found);
    }
    for (j, col) in sys.g.iter().enumerate() {
        for (i, e) in col.iter().enumerate() {
            let entry = if m == 1 {
                format!("g[{}]", i + 1)
            } else {
                format!("g_{}[{}]", j + 1, i + 1)
            };
            collect(e, &entry, &mut seen, &mut found);
        }
    }
    for (k, e) in sys.outputs.iter().enumerate() {
        collect(e, &format!("output {}", k + 1), &mut seen, &mut found);
    }
    // the values decided with: bound values, overridden by the region's (drawn values are not used:
    // a condition on unbound parameters is stated, not decided)
    let mut values: HashMap<Symbol, Expr> = sys.bound_values();
    for (p, v) in &region.params {
        values.insert(p.clone(), crate::system::num_expr(*v));
    }
    let numeric: BTreeMap<Symbol, f64> = sample.params.clone();
    let is_state = |s: &Symbol| sys.states.contains(s);
    let mut conditions = vec![];
    for (kind, entry, term, symbolic) in found {
        let condition = if values.is_empty() {
            symbolic.clone()
        } else {
            symbolic.subs(&values)
        };
        let free = condition.free_symbols();
        let depends_on_states = free.iter().any(is_state);
        let unbound: Vec<&Symbol> = free.iter().filter(|s| !is_state(s)).collect();
        let status = if !depends_on_states && !unbound.is_empty() {
            DomainStatus::OnParameters
        } else if !depends_on_states {
            let ok = state_free_holds(&condition, kind.needs_positive());
            if !ok {
                return Err(undefined_model(sys, &kind, &entry, &term, &symbolic, &condition));
            }
            DomainStatus::Holds {
                method: Method::Exact,
            }
        } else {
            let cert = certify_nonzero(
                &condition,
                &sys.states,
                &numeric,
                &region.bounds,
                &BoxOptions::default(),
            )?;
            let centre: Vec<f64> = region.bounds.iter().map(|&(l, h)| 0.5 * (l + h)).collect();
            let at = |x: &[f64]| -> f64 {
                let mut b: HashMap<Symbol, f64> = numeric.iter().map(|(k, v)| (k.clone(), *v)).collect();
                for (s, v) in sys.states.iter().zip(x) {
                    b.insert(s.clone(), *v);
                }
                condition.eval(&b).unwrap_or(f64::NAN)
            };
            let violates = |v: f64| {
                if kind.needs_positive() {
                    v.is_nan() || v <= 0.0
                } else {
                    v == 0.0 || !v.is_finite()
                }
            };
            if cert.nonzero && !(kind.needs_positive() && at(&centre) < 0.0) {
                DomainStatus::Holds {
                    method: Method::Certified {
                        boxes: cert.boxes_examined,
                    },
                }
            } else {
                let bad: Vec<&Vec<f64>> = sample.points.iter().filter(|p| violates(at(p))).collect();
                let everywhere = cert.nonzero || (!bad.is_empty() && bad.len() == sample.points.len());
                if everywhere {
                    return Err(LieError::UndefinedOnRegion {
                        entry,
                        term: term.to_string(),
                        requirement: format!(
                            "{} {} 0",
                            symbolic,
                            if kind.needs_positive() { ">" } else { "!=" }
                        ),
                        region: region
                            .bounds
                            .iter()
                            .zip(&sys.states)
                            .map(|((l, h), s)| format!("{} in [{l}, {h}]", s.name()))
                            .collect::<Vec<_>>()
                            .join(", "),
                    });
                }
                if bad.is_empty() {
                    DomainStatus::NotExcluded {
                        boxes: cert.boxes_examined,
                    }
                } else {
                    DomainStatus::Fails {
                        points: bad.iter().take(MAX_DOMAIN_POINTS).map(|p| p.to_vec()).collect(),
                        count: bad.len(),
                        of: sample.points.len(),
                    }
                }
            }
        };
        conditions.push(DomainCondition {
            kind,
            entry,
            term,
            symbolic,
            condition,
            status,
        });
    }
    Ok(DomainReport {
        conditions,
        bounds: region.bounds.clone(),
        points: sample.points.len(),
    })
}

/// A state-free condition decided exactly where it can be: `c != 0` by the zero test, `c > 0` by
/// the sign of an exact rational, else by its interval enclosure, else by its `f64` value.
fn state_free_holds(c: &Expr, positive: bool) -> bool {
    if let Node::Rat(r) = c.node() {
        return if positive {
            !r.is_negative() && !r.is_zero()
        } else {
            !r.is_zero()
        };
    }
    if c.is_zero().is_zero() {
        return false;
    }
    if !positive {
        return true;
    }
    let certified_positive = brunovsky_sym::interval::IntervalProgram::new(std::slice::from_ref(c), &[])
        .is_ok_and(|p| {
            let v = &p.eval(&[])[0];
            v.continuous && v.value.lo() > 0.0
        });
    certified_positive || c.eval(&HashMap::new()).is_ok_and(|x| x > 0.0)
}

fn undefined_model(
    sys: &ControlAffine,
    kind: &DomainKind,
    entry: &str,
    term: &Expr,
    symbolic: &Expr,
    condition: &Expr,
) -> LieError {
    let params: Vec<String> = symbolic
        .free_symbols()
        .into_iter()
        .filter(|s| !sys.states.contains(s))
        .filter_map(|s| {
            sys.params
                .get(&s)
                .copied()
                .flatten()
                .map(|v| format!("{} = {v}", s.name()))
        })
        .collect();
    let what = match kind {
        DomainKind::Denominator => format!("divides by {symbolic}"),
        DomainKind::FractionalPower { exponent } => {
            format!("raises {symbolic} to the power {exponent} (defined and smooth for {symbolic} > 0)")
        }
        DomainKind::Logarithm => format!("needs {symbolic} > 0"),
        DomainKind::TangentPole => format!("has a pole of tan there ({symbolic} = 0)"),
        DomainKind::AbsoluteValue => format!("takes |{symbolic}| where it is not differentiable"),
    };
    let req = if kind.needs_positive() { "> 0" } else { "!= 0" };
    let params = if params.is_empty() {
        "the constants as written".to_string()
    } else {
        params.join(", ")
    };
    LieError::UndefinedModel {
        entry: entry.to_string(),
        term: term.to_string(),
        detail: format!("{what}; with {params} that is {condition}"),
        valid: format!("parameter values with {symbolic} {req}"),
    }
}

//! Where a scalar function of the states vanishes on a region: the singular set
//! $\{x : s(x) = 0\}$ of $s = \det M$, of a rank witness minor of a distribution,
//! or of the leading coefficient $L_g L_f^{r-1} h$ of a relative degree.
//!
//! A singular set of measure zero is practically never hit by sample points, so
//! "no sample point is singular" proves nothing. [`SingularSetScan`] says what the
//! sample *does* show:
//!
//! * **a sign change**: $s$ is continuous where it is defined and the box is
//!   connected (the segment between two sample points lies in it), so if
//!   $s(x_a) > 0 > s(x_b)$ then $s$ vanishes (or is undefined — a pole) on the
//!   segment $[x_a, x_b]$. Bisection along the segment locates that point to
//!   machine precision; it is reported in [`SingularSetScan::located`];
//! * **the smallest relative value** $\min |s(x)| / \max |s(x)|$ over the sample
//!   and where it is taken (a value at or below the rank tolerance is a point
//!   *near* the singular set);
//! * **whether the singular set is excluded** on the region: only when $s$ is
//!   free of the states (a non-zero constant, or a function of the parameters
//!   only) — decided exactly, on the expression. A state-dependent $s$ without
//!   a sign change (e.g. $s = x_1^2$, which touches zero without changing
//!   sign) is *not* excluded by the sample;
//! * **a certificate on the box** ([`certify_nonzero`](crate::certify_nonzero)): when every parameter has a
//!   value, interval branch and bound either proves $s \ne 0$ (and $s$ defined) on the
//!   whole box — then the singular set is excluded, *certified* — or encloses
//!   $\{s = 0\}$ and the poles of $s$ in sub-boxes down to a width. Only when neither
//!   the expression nor the certificate decides is the verdict "holds at every
//!   sampled point; the singular set $\{s = 0\}$ was not excluded".

use brunovsky_sym::{Expr, Symbol};

use crate::LieError;
use crate::certify::{BoxCertificate, BoxOptions, certify_nonzero};
use crate::numeric::NumFn;
use crate::region::Sample;

/// At most this many points of the singular set are located by bisection per scan.
pub const MAX_LOCATED: usize = 8;
/// Above this many sample points of one sign, only an evenly strided subset is
/// paired with the other sign (the pairing is quadratic).
const PAIR_CAP: usize = 1500;

/// A point of the singular set located by bisection between two sample points of
/// opposite sign: a zero of the function, or a pole (see [`LocatedZero::pole`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LocatedZero {
    /// The located point (state order).
    pub x: Vec<f64>,
    /// The value of the scanned function there (about `1e-16` of its scale at a
    /// simple zero; large or non-finite at a pole).
    pub value: f64,
    /// The two sample points of opposite sign whose segment contains it.
    pub bracket: (Vec<f64>, Vec<f64>),
    /// Euclidean length of the final bisection interval (the location error bound).
    pub width: f64,
    /// `true` when the sign change is a pole, not a zero: the value at the
    /// located point is not finite or exceeds the values at both bracket ends
    /// (the function, and what it is built from, is undefined there).
    pub pole: bool,
}

/// What a sample shows about the singular set $\{x : s(x) = 0\}$ of one scalar function (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct SingularSetScan {
    /// The scanned function $s$ (with the parameter values used for the decision).
    pub expr: Expr,
    /// `true` when $s$ depends on the states.
    pub depends_on_states: bool,
    /// `true` only when the singular set cannot meet the region: $s$ is free of
    /// the states and not identically zero.
    pub excluded: bool,
    /// Number of sample points evaluated (0 when $s$ is free of the states).
    pub points: usize,
    /// The closest pair of sample points where $s$ takes opposite signs, when there is one.
    pub sign_change: Option<(Vec<f64>, Vec<f64>)>,
    /// Points of the singular set located by bisection (at most [`MAX_LOCATED`]).
    pub located: Vec<LocatedZero>,
    /// The smallest $|s(x)| / \max_{\text{sample}} |s|$ over the sample, and where
    /// (`None` when no point was evaluated).
    pub min_relative: Option<(f64, Vec<f64>)>,
    /// Sample points with $|s(x)| \le \mathrm{rtol} \cdot \max_{\text{sample}} |s|$ (or non-finite).
    pub near_count: usize,
    /// A local minimization of $|s|$ inside the box, started from the sample
    /// points with the smallest $|s|$ (coordinate-wise golden-section search):
    /// the smallest $|s(x)| / \max_{\text{sample}} |s|$ reached and where. A value at
    /// or below the tolerance is a point near the singular set that the sample
    /// missed (e.g. $s = x_2^2$ touching zero between grid lines).
    pub minimized: Option<(f64, Vec<f64>)>,
    /// The relative tolerance used for "near".
    pub rtol: f64,
    /// The interval certificate on the region's box: $s \ne 0$ proved, or $\{s = 0\}$
    /// enclosed (`None` when $s$ is free of the states, or a parameter's value was drawn
    /// at random, or the expression cannot be evaluated in intervals).
    pub certificate: Option<BoxCertificate>,
}

impl SingularSetScan {
    /// `true` when the sample shows the singular set meets the region (a sign
    /// change, or a sample point at or below the tolerance).
    pub fn meets_region(&self) -> bool {
        self.sign_change.is_some()
            || self.near_count > 0
            || self.minimized_near().is_some()
            || self
                .certificate
                .as_ref()
                .is_some_and(|c| c.verified_zero_count > 0)
    }

    /// `true` when the certificate proves $s \ne 0$ and $s$ defined on the whole box.
    pub fn certified_nonzero(&self) -> bool {
        self.certificate.as_ref().is_some_and(|c| c.nonzero)
    }

    /// The minimized point when it lies near the singular set (relative value at or below `rtol`).
    pub fn minimized_near(&self) -> Option<&[f64]> {
        self.minimized
            .as_ref()
            .filter(|(r, _)| *r <= self.rtol)
            .map(|(_, x)| x.as_slice())
    }

    /// One line for a person: the function, whether the set is excluded, what the sample showed.
    pub fn summary(&self, name: &str) -> String {
        if self.excluded {
            return format!(
                "{name} = {} is free of the states: its singular set is empty",
                crate::method::brief(&self.expr)
            );
        }
        if !self.depends_on_states {
            return format!(
                "{name} = {} vanishes identically",
                crate::method::brief(&self.expr)
            );
        }
        let mut s = format!(
            "{name} = {} depends on the states",
            crate::method::brief(&self.expr)
        );
        if let Some((a, b)) = &self.sign_change {
            s.push_str(&format!(
                "; it changes sign between sample points {} and {}, so {{{name} = 0}} cuts the region",
                crate::derivation::point_text(a),
                crate::derivation::point_text(b)
            ));
            for (pole, what) in [(false, "a zero"), (true, "a pole (value not finite or growing)")] {
                let list: Vec<&LocatedZero> = self.located.iter().filter(|z| z.pole == pole).collect();
                if list.is_empty() {
                    continue;
                }
                let pts: Vec<String> = list
                    .iter()
                    .take(3)
                    .map(|z| crate::derivation::point_text(&z.x))
                    .collect();
                let more = list.len().saturating_sub(3);
                let more = if more > 0 {
                    format!(" and {more} more")
                } else {
                    String::new()
                };
                s.push_str(&format!(
                    "; {what} located (bisection) at {}{more}",
                    pts.join(", ")
                ));
            }
        } else if let Some(x) = self.minimized_near() {
            s.push_str(&format!(
                "; minimizing |{name}| from the sample reaches {:.3e} of its scale at {}: a point near {{{name} = 0}}",
                self.minimized.as_ref().map_or(0.0, |m| m.0),
                crate::derivation::point_text(x)
            ));
        } else if self.near_count > 0 {
            s.push_str(&format!(
                "; {} of {} sample points lie near {{{name} = 0}}",
                self.near_count, self.points
            ));
        } else if self.certified_nonzero() {
            s.push_str(&format!(
                "; no sign change and no near-zero on the {} sample points",
                self.points
            ));
        } else {
            s.push_str(&format!(
                "; no sign change and no near-zero on the {} sample points, but the singular set {{{name} = 0}} was NOT excluded on the region",
                self.points
            ));
        }
        if let Some(c) = &self.certificate {
            s.push_str("; ");
            s.push_str(&c.summary(name));
        }
        if let Some((r, x)) = &self.min_relative {
            s.push_str(&format!(
                " (smallest |{name}| / max |{name}| on the sample: {r:.3e} at {})",
                crate::derivation::point_text(x)
            ));
        }
        s
    }
}

/// Scans `expr` over `sample` (see the module docs); `rtol` is the relative
/// threshold of a near-zero.
pub(crate) fn scan(
    expr: &Expr,
    states: &[Symbol],
    sample: &Sample,
    bounds: &[(f64, f64)],
    rtol: f64,
) -> Result<SingularSetScan, LieError> {
    let depends = states.iter().any(|s| expr.depends_on(s));
    let identically_zero = expr.is_exact_zero();
    let mut out = SingularSetScan {
        expr: expr.clone(),
        depends_on_states: depends,
        excluded: !depends && !identically_zero,
        points: 0,
        sign_change: None,
        located: vec![],
        min_relative: None,
        near_count: 0,
        minimized: None,
        rtol,
        certificate: None,
    };
    if !depends {
        return Ok(out);
    }
    if sample.drawn.is_empty() && bounds.len() == states.len() {
        // an expression the interval evaluator cannot read (a missing value) gets no certificate
        out.certificate = certify_nonzero(expr, states, &sample.params, bounds, &BoxOptions::default()).ok();
    }
    let mut nf = NumFn::new(std::slice::from_ref(expr), states, &sample.params)?;
    let pts = &sample.points;
    nf.expect_evaluations(pts.len());
    let vals: Vec<f64> = pts.iter().map(|x| nf.eval_vec(x)[0]).collect();
    out.points = pts.len();
    let scale = vals
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0f64, |a, v| a.max(v.abs()));
    let mut best: Option<(f64, usize)> = None;
    for (i, v) in vals.iter().enumerate() {
        let rel = if !v.is_finite() {
            0.0
        } else if scale > 0.0 {
            v.abs() / scale
        } else {
            0.0
        };
        if !v.is_finite() || v.abs() <= rtol * scale {
            out.near_count += 1;
        }
        if best.is_none_or(|(b, _)| rel < b) {
            best = Some((rel, i));
        }
    }
    out.min_relative = best.map(|(r, i)| (r, pts[i].clone()));
    if scale > 0.0 && scale.is_finite() && bounds.len() == states.len() {
        let mut order: Vec<usize> = (0..pts.len()).filter(|&i| vals[i].is_finite()).collect();
        order.sort_by(|&a, &b| vals[a].abs().total_cmp(&vals[b].abs()));
        let mut bestm: Option<(f64, Vec<f64>)> = None;
        for &i in order.iter().take(MINIMIZE_STARTS) {
            let (v, x) = minimize_abs(&mut nf, &pts[i], bounds);
            let rel = v / scale;
            if bestm.as_ref().is_none_or(|(b, _)| rel < *b) {
                bestm = Some((rel, x));
            }
        }
        out.minimized = bestm;
    }
    // opposite-sign pairs, closest first
    let pos: Vec<usize> = (0..pts.len())
        .filter(|&i| vals[i].is_finite() && vals[i] > 0.0)
        .collect();
    let neg: Vec<usize> = (0..pts.len())
        .filter(|&i| vals[i].is_finite() && vals[i] < 0.0)
        .collect();
    if pos.is_empty() || neg.is_empty() {
        return Ok(out);
    }
    let stride = |v: &[usize]| -> Vec<usize> {
        let step = v.len().div_ceil(PAIR_CAP).max(1);
        v.iter().step_by(step).copied().collect()
    };
    let (a_set, b_set) = (stride(&pos), stride(&neg));
    let mut pairs: Vec<(f64, usize, usize)> = a_set
        .iter()
        .map(|&i| {
            let (d, j) = b_set
                .iter()
                .map(|&j| (dist(&pts[i], &pts[j]), j))
                .fold((f64::INFINITY, usize::MAX), |a, b| if b.0 < a.0 { b } else { a });
            (d, i, j)
        })
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (_, i0, j0) = pairs[0];
    out.sign_change = Some((pts[i0].clone(), pts[j0].clone()));
    for &(_, i, j) in &pairs {
        if out.located.len() >= MAX_LOCATED {
            break;
        }
        let z = bisect(&mut nf, &pts[i], &pts[j]);
        let far = out
            .located
            .iter()
            .all(|o| dist(&o.x, &z.x) > 1e-6 * (1.0 + norm(&z.x)));
        if far {
            out.located.push(z);
        }
    }
    Ok(out)
}

/// Starts of the local minimization of |s|.
const MINIMIZE_STARTS: usize = 3;

/// Coordinate-wise golden-section descent of `|s|` from `x0`, inside `bounds`:
/// each sweep minimizes along every coordinate on the whole interval of the box
/// and keeps a step only when it lowers `|s|`. Returns `(|s|, x)`.
fn minimize_abs(nf: &mut NumFn, x0: &[f64], bounds: &[(f64, f64)]) -> (f64, Vec<f64>) {
    let mut x = x0.to_vec();
    let mut fx = nf.eval_vec(&x)[0].abs();
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..4 {
        for i in 0..x.len() {
            let (mut a, mut b) = bounds[i];
            let mut eval = |t: f64, x: &mut Vec<f64>| {
                let old = x[i];
                x[i] = t;
                let v = nf.eval_vec(x)[0].abs();
                x[i] = old;
                if v.is_finite() { v } else { f64::INFINITY }
            };
            let mut c = b - phi * (b - a);
            let mut d = a + phi * (b - a);
            let (mut fc, mut fd) = (eval(c, &mut x), eval(d, &mut x));
            for _ in 0..80 {
                if fc < fd {
                    b = d;
                    d = c;
                    fd = fc;
                    c = b - phi * (b - a);
                    fc = eval(c, &mut x);
                } else {
                    a = c;
                    c = d;
                    fc = fd;
                    d = a + phi * (b - a);
                    fd = eval(d, &mut x);
                }
                if b - a <= 1e-15 * (1.0 + a.abs().max(b.abs())) {
                    break;
                }
            }
            let (t, ft) = if fc < fd { (c, fc) } else { (d, fd) };
            if ft < fx {
                x[i] = t;
                fx = ft;
            }
            if fx == 0.0 {
                return (fx, x);
            }
        }
    }
    (fx, x)
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

fn norm(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Bisection of $s(a + t (b - a))$ on $t \in [0, 1]$, with $s(a) > 0 > s(b)$
/// (or the reverse), until the point stops moving in `f64`.
fn bisect(nf: &mut NumFn, a: &[f64], b: &[f64]) -> LocatedZero {
    let at = |t: f64| -> Vec<f64> { a.iter().zip(b).map(|(x, y)| x + t * (y - x)).collect() };
    let len = dist(a, b);
    let sa = nf.eval_vec(a)[0] > 0.0;
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let mut best = (a.to_vec(), nf.eval_vec(a)[0]);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        let x = at(mid);
        let v = nf.eval_vec(&x)[0];
        if v == 0.0 || !v.is_finite() {
            return LocatedZero {
                x,
                value: v,
                bracket: (a.to_vec(), b.to_vec()),
                width: 0.0,
                pole: !v.is_finite(),
            };
        }
        if (v > 0.0) == sa {
            lo = mid;
        } else {
            hi = mid;
        }
        best = (x, v);
        if at(lo) == at(hi) {
            break;
        }
    }
    let (xl, xh) = (at(lo), at(hi));
    let (vl, vh) = (nf.eval_vec(&xl)[0], nf.eval_vec(&xh)[0]);
    let (x, value) = if vl.abs() <= vh.abs() { (xl, vl) } else { (xh, vh) };
    let (x, value) = if value.abs() <= best.1.abs() {
        (x, value)
    } else {
        best
    };
    let ends = nf.eval_vec(a)[0].abs().max(nf.eval_vec(b)[0].abs());
    LocatedZero {
        x,
        value,
        bracket: (a.to_vec(), b.to_vec()),
        width: (hi - lo) * len,
        pole: !value.is_finite() || value.abs() > ends,
    }
}

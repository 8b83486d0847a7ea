//! Certified verdicts on a box: branch and bound with interval arithmetic.
//!
//! For a scalar function $s(x)$ of the states ($\det M$, the rank witness minor of a
//! distribution, $L_g L_f^{r-1} h$, a decoupling determinant) and a box
//! $B = \prod_i [a_i, b_i]$, [`certify_nonzero`] either proves
//! $$s(x) \ne 0 \text{ and } s \text{ defined and continuous for every } x \in B$$
//! ("certified on the box"), or returns sub-boxes whose union contains every point of $B$ where
//! $s$ vanishes or is undefined (the singular set, enclosed).
//!
//! **Method.** The interval extension $S(X) \supseteq \{s(x) : x \in X\}$ of
//! [`brunovsky_sym::interval`] (outward rounding; poles and domain errors flagged) is evaluated on
//! boxes taken widest first from a queue. A box is discarded when $S(X)$ is defined, continuous
//! and excludes 0 — then $s$ has no zero and no pole on it. Otherwise it is bisected at the
//! midpoint of its widest coordinate *among the coordinates $s$ depends on* (a coordinate $s$
//! does not depend on keeps its full range: the zero set is a cylinder along it), until that
//! width is at most [`BoxOptions::min_width`]. The boxes left form the enclosure. When
//! [`BoxOptions::max_boxes`] evaluations are spent first, the queue is the enclosure at the
//! width reached (reported, with [`BoxCertificate::complete`] `false`).
//!
//! A box of the enclosure is *a verified zero* when $s$ is continuous on it and takes
//! opposite certified signs at two of its points (the two ends of its widest dependent edge
//! through the centre): by the intermediate value theorem it contains a zero. It is *undefined*
//! when the enclosure is not defined and continuous there (a pole or a domain boundary may be
//! inside, e.g. $1/(a + x_1)$ at $x_1 = -a$).
//!
//! Parameters must all have values (bound in the system or given by the region); a certificate
//! for randomly drawn values would be no certificate, so callers skip it then.
//!
//! # Examples
//! ```
//! use brunovsky_lie::{BoxOptions, certify_nonzero};
//! use brunovsky_sym::{parse, Symbol};
//! let x = [Symbol::new("x1"), Symbol::new("x2")];
//! let c = certify_nonzero(&parse("cos(x2)").unwrap(), &x, &Default::default(),
//!     &[(-1.0, 1.0), (-1.0, 1.0)], &BoxOptions::default()).unwrap();
//! assert!(c.nonzero);
//! let c = certify_nonzero(&parse("cos(x2)").unwrap(), &x, &Default::default(),
//!     &[(-2.0, 2.0), (-2.0, 2.0)], &BoxOptions::default()).unwrap();
//! assert_eq!(c.enclosure.len(), 2); // x2 = -pi/2 and x2 = pi/2
//! assert!(c.enclosure.iter().all(|b| b.zero_verified && b.width <= 1e-9));
//! ```
//!
//! ## References
//! - R. E. Moore, R. B. Kearfott, M. J. Cloud, *Introduction to Interval Analysis*, SIAM 2009,
//!   ch. 8 (global optimization and zero exclusion by branch and bound).

use std::collections::{BTreeMap, BinaryHeap};

use brunovsky_sym::{Expr, Interval, IntervalProgram, Symbol};

use crate::LieError;

/// Default [`BoxOptions::min_width`]: sub-boxes of the singular set are refined to this width.
pub const DEFAULT_MIN_WIDTH: f64 = 1e-9;
/// Default [`BoxOptions::max_boxes`]: interval evaluations one certificate may spend (about
/// 0.1 s for the shipped systems' determinants).
pub const DEFAULT_MAX_BOXES: usize = 20_000;
/// At most this many boxes of an enclosure are kept in the report (the count is exact).
pub const MAX_LISTED_BOXES: usize = 64;

/// Limits of [`certify_nonzero`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxOptions {
    /// Boxes of the enclosure are bisected until their widest dependent coordinate is at most
    /// this (absolute, in state units; > 0).
    pub min_width: f64,
    /// Most interval evaluations (boxes examined; >= 1).
    pub max_boxes: usize,
}

impl Default for BoxOptions {
    fn default() -> Self {
        Self {
            min_width: DEFAULT_MIN_WIDTH,
            max_boxes: DEFAULT_MAX_BOXES,
        }
    }
}

/// One sub-box of an enclosure of the singular set.
#[derive(Debug, Clone, PartialEq)]
pub struct SubBox {
    /// `[lo, hi]` per state (state order).
    pub bounds: Vec<(f64, f64)>,
    /// Its widest coordinate among those $s$ depends on.
    pub width: f64,
    /// `false` when $s$ may be undefined (a pole, a domain boundary) somewhere in the box.
    pub continuous: bool,
    /// `true` when the box provably contains a zero (a certified sign change, $s$ continuous).
    pub zero_verified: bool,
}

/// The result of [`certify_nonzero`] (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct BoxCertificate {
    /// The function $s$ (parameter values substituted by the caller or given in `params`).
    pub expr: Expr,
    /// The box.
    pub bounds: Vec<(f64, f64)>,
    /// `true` when $s \ne 0$ is certified on the whole box, with $s$ defined and continuous
    /// there (the enclosure is empty).
    pub nonzero: bool,
    /// Sub-boxes whose union contains every zero and every undefined point of $s$ in the box
    /// (the first [`MAX_LISTED_BOXES`], widest first; `enclosure_count` counts them all).
    pub enclosure: Vec<SubBox>,
    /// Number of boxes of the enclosure.
    pub enclosure_count: usize,
    /// Of which: boxes that provably contain a zero.
    pub verified_zero_count: usize,
    /// Of which: boxes where $s$ may be undefined.
    pub undefined_count: usize,
    /// The widest dependent coordinate over the enclosure (0 when empty).
    pub width: f64,
    /// `true` when every box of the enclosure reached `min_width` within the budget.
    pub complete: bool,
    /// Interval evaluations spent.
    pub boxes_examined: usize,
    /// The options used.
    pub options: BoxOptions,
}

impl BoxCertificate {
    /// One line for a person: certified nonzero, or the enclosure of the singular set.
    pub fn summary(&self, name: &str) -> String {
        if self.nonzero {
            return format!(
                "certified: {name} != 0 and defined on the whole box (interval branch and bound, {} boxes)",
                self.boxes_examined
            );
        }
        let mut s = format!(
            "{{{name} = 0}} enclosed (interval branch and bound, {} boxes examined) in {} sub-boxes of width <= {:.1e}",
            self.boxes_examined, self.enclosure_count, self.width
        );
        if self.verified_zero_count > 0 {
            s.push_str(&format!("; {} provably contain a zero", self.verified_zero_count));
        }
        if self.undefined_count > 0 {
            s.push_str(&format!(
                "; in {} {name} may be undefined (a pole or a domain boundary)",
                self.undefined_count
            ));
        }
        if !self.complete {
            s.push_str(&format!(
                "; the budget of {} evaluations ran out before the width {:.0e}",
                self.options.max_boxes, self.options.min_width
            ));
        }
        s
    }
}

struct Queued {
    width: f64,
    seq: usize,
    bx: Vec<Interval>,
}

impl PartialEq for Queued {
    fn eq(&self, o: &Self) -> bool {
        self.width == o.width && self.seq == o.seq
    }
}
impl Eq for Queued {}
impl PartialOrd for Queued {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Queued {
    /// Widest first; among equal widths, first queued first.
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.width.total_cmp(&o.width).then(o.seq.cmp(&self.seq))
    }
}

/// Certifies $s \ne 0$ on the box `bounds`, or encloses its zero set (module docs).
///
/// `params` gives every parameter of `expr` a value; `states` are the coordinates of `bounds`.
///
/// # Errors
/// [`LieError::Shape`] when `bounds` and `states` differ in length; [`LieError::InvalidRegion`]
/// for a non-finite or reversed interval; [`LieError::InvalidTolerance`] for `min_width <= 0`
/// or `max_boxes == 0`; [`LieError::UnboundParameters`] when a symbol of `expr` is neither a
/// state nor a parameter with a value.
pub fn certify_nonzero(
    expr: &Expr,
    states: &[Symbol],
    params: &BTreeMap<Symbol, f64>,
    bounds: &[(f64, f64)],
    opts: &BoxOptions,
) -> Result<BoxCertificate, LieError> {
    if bounds.len() != states.len() {
        return Err(LieError::Shape {
            what: "certificate box".into(),
            expected: format!("{} intervals (one per state)", states.len()),
            got: bounds.len(),
        });
    }
    for (i, (&(lo, hi), s)) in bounds.iter().zip(states).enumerate() {
        if !lo.is_finite() || !hi.is_finite() || lo > hi {
            return Err(LieError::InvalidRegion {
                index: i,
                state: s.name().to_string(),
                lower: lo,
                upper: hi,
            });
        }
    }
    if !(opts.min_width > 0.0 && opts.min_width.is_finite()) || opts.max_boxes == 0 {
        return Err(LieError::InvalidTolerance {
            name: "box certificate options".into(),
            value: opts.min_width,
            valid: "min_width > 0 (finite) and max_boxes >= 1".into(),
        });
    }
    let mut inputs: Vec<Symbol> = states.to_vec();
    let mut fixed: Vec<Interval> = vec![];
    for (p, v) in params {
        if !states.contains(p) {
            inputs.push(p.clone());
            fixed.push(Interval::point(*v));
        }
    }
    let prog = IntervalProgram::new(std::slice::from_ref(expr), &inputs).map_err(|e| match e {
        brunovsky_sym::SymError::UnboundSymbol { name } => LieError::UnboundParameters {
            names: vec![name],
            what: "the box certificate (interval evaluation needs every parameter's value)".into(),
        },
        other => LieError::from(other),
    })?;
    let dep: Vec<bool> = states.iter().map(|s| expr.depends_on(s)).collect();
    let n = states.len();
    let mut full = vec![Interval::point(0.0); n + fixed.len()];
    full[n..].copy_from_slice(&fixed);
    let mut ws = Vec::new();
    let mut eval = |bx: &[Interval]| {
        full[..n].copy_from_slice(bx);
        prog.eval_into(&full, &mut ws);
        ws[ws.len() - 1]
    };
    let dep_width = |bx: &[Interval]| -> (f64, Option<usize>) {
        let mut best = (0.0, None);
        for (i, iv) in bx.iter().enumerate() {
            let w = iv.hi() - iv.lo();
            if dep[i] && (best.1.is_none() || w > best.0) {
                best = (w, Some(i));
            }
        }
        best
    };
    let root: Vec<Interval> = bounds
        .iter()
        .map(|&(l, u)| Interval::point(l).hull(&Interval::point(u)))
        .collect();
    let mut queue = BinaryHeap::new();
    let mut seq = 0usize;
    queue.push(Queued {
        width: dep_width(&root).0,
        seq,
        bx: root,
    });
    let mut done: Vec<(Vec<Interval>, bool)> = vec![];
    let mut examined = 0usize;
    while examined < opts.max_boxes {
        let Some(q) = queue.pop() else { break };
        examined += 1;
        let enc = eval(&q.bx);
        if enc.certainly_nonzero() {
            continue;
        }
        let (w, axis) = dep_width(&q.bx);
        let Some(k) = axis.filter(|_| w > opts.min_width) else {
            done.push((q.bx, enc.continuous));
            continue;
        };
        let (a, b) = q.bx[k].bisect();
        if a == q.bx[k] || b == q.bx[k] {
            // the coordinate cannot be split further in f64
            done.push((q.bx, enc.continuous));
            continue;
        }
        for half in [a, b] {
            let mut child = q.bx.clone();
            child[k] = half;
            seq += 1;
            queue.push(Queued {
                width: dep_width(&child).0,
                seq,
                bx: child,
            });
        }
    }
    let complete = queue.is_empty();
    // the boxes left in the queue belong to the enclosure at the width reached
    for q in queue.into_vec() {
        let c = eval(&q.bx).continuous;
        done.push((q.bx, c));
    }
    done.sort_by(|a, b| dep_width(&b.0).0.total_cmp(&dep_width(&a.0).0));
    let mut enclosure = vec![];
    let (mut verified, mut undefined, mut width) = (0usize, 0usize, 0.0f64);
    for (bx, continuous) in &done {
        let (w, axis) = dep_width(bx);
        width = width.max(w);
        let zero_verified = *continuous && axis.is_some_and(|k| sign_change(&mut eval, bx, k));
        verified += usize::from(zero_verified);
        undefined += usize::from(!continuous);
        if enclosure.len() < MAX_LISTED_BOXES {
            enclosure.push(SubBox {
                bounds: bx.iter().map(|iv| (iv.lo(), iv.hi())).collect(),
                width: w,
                continuous: *continuous,
                zero_verified,
            });
        }
    }
    Ok(BoxCertificate {
        expr: expr.clone(),
        bounds: bounds.to_vec(),
        nonzero: done.is_empty(),
        enclosure_count: done.len(),
        enclosure,
        verified_zero_count: verified,
        undefined_count: undefined,
        width,
        complete,
        boxes_examined: examined,
        options: *opts,
    })
}

/// `true` when $s$ takes certified opposite signs at the two ends of the box's edge along `k`
/// through its centre (point enclosures, so rounding cannot fake a sign).
fn sign_change(
    eval: &mut impl FnMut(&[Interval]) -> brunovsky_sym::Enclosure,
    bx: &[Interval],
    k: usize,
) -> bool {
    let mut p: Vec<Interval> = bx.iter().map(|iv| Interval::point(iv.mid())).collect();
    p[k] = Interval::point(bx[k].lo());
    let a = eval(&p);
    p[k] = Interval::point(bx[k].hi());
    let b = eval(&p);
    a.continuous
        && b.continuous
        && ((a.value.lo() > 0.0 && b.value.hi() < 0.0) || (a.value.hi() < 0.0 && b.value.lo() > 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use brunovsky_sym::parse;

    fn xs() -> [Symbol; 2] {
        [Symbol::new("x1"), Symbol::new("x2")]
    }

    #[test]
    fn one_plus_square_is_certified() {
        let c = certify_nonzero(
            &parse("1 + x1^2").unwrap(),
            &xs(),
            &BTreeMap::new(),
            &[(-1.0, 1.0), (-1.0, 1.0)],
            &BoxOptions::default(),
        )
        .unwrap();
        assert!(c.nonzero && c.complete && c.boxes_examined == 1);
    }

    #[test]
    fn a_touching_zero_is_enclosed_not_verified() {
        // x1^2 touches 0 at x1 = 0 without a sign change
        let c = certify_nonzero(
            &parse("x1^2").unwrap(),
            &xs(),
            &BTreeMap::new(),
            &[(-1.0, 1.0), (-1.0, 1.0)],
            &BoxOptions::default(),
        )
        .unwrap();
        assert!(!c.nonzero && c.complete);
        assert!(
            c.enclosure
                .iter()
                .all(|b| b.bounds[0].0 <= 0.0 && 0.0 <= b.bounds[0].1)
        );
        assert!(c.enclosure.iter().all(|b| b.bounds[1] == (-1.0, 1.0)));
        assert_eq!(c.verified_zero_count, 0);
    }

    #[test]
    fn a_pole_is_an_undefined_box() {
        let mut p = BTreeMap::new();
        p.insert(Symbol::new("a"), 0.5);
        let c = certify_nonzero(
            &parse("1/(a + x1)^2").unwrap(),
            &xs(),
            &p,
            &[(-1.0, 1.0), (-1.0, 1.0)],
            &BoxOptions::default(),
        )
        .unwrap();
        assert!(!c.nonzero && c.undefined_count >= 1 && c.verified_zero_count == 0);
        assert!(
            c.enclosure
                .iter()
                .all(|b| !b.continuous && b.bounds[0].0 <= -0.5 && -0.5 <= b.bounds[0].1)
        );
    }

    #[test]
    fn budget_exhaustion_is_reported() {
        let c = certify_nonzero(
            &parse("x1^2 + x2^2 - 1").unwrap(),
            &xs(),
            &BTreeMap::new(),
            &[(-2.0, 2.0), (-2.0, 2.0)],
            &BoxOptions {
                min_width: 1e-9,
                max_boxes: 500,
            },
        )
        .unwrap();
        assert!(!c.nonzero && !c.complete && c.width > 1e-9);
        assert!(c.enclosure_count > 0);
    }
}

//! How a decision was made: exactly, or on sampled points.

use brunovsky_sym::{Expr, ZeroMethod, ZeroVerdict};

/// How a verdict was reached.
///
/// `Exact` means the symbolic zero test of `brunovsky-sym` decided every
/// expression the verdict rests on (it never reports zero for a non-zero
/// expression). `Sampled` means at least one part was decided by evaluating
/// at `points` seeded points (`seed`), so the verdict holds on those points
/// and is evidence, not proof, elsewhere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Decided by exact symbolic computation.
    Exact,
    /// Decided by exact arithmetic, with the zero verdicts it rests on reached by the
    /// randomized identity test of `brunovsky-sym` (modular evaluation at `points` random
    /// points): the verdict is wrong with probability at most `error_bound`, and holds on the
    /// whole domain (it is not a statement about sampled points).
    Randomized {
        /// Most points any one test evaluated.
        points: usize,
        /// Sum of the error bounds of the tests it rests on (a union bound).
        error_bound: f64,
    },
    /// Decided by interval arithmetic with outward rounding over the whole box (a branch and
    /// bound over `boxes` sub-boxes, [`certify_nonzero`](crate::certify_nonzero)): a proof for every point of the box,
    /// resting on the rounding model stated in `brunovsky_sym::interval`.
    Certified {
        /// Interval evaluations the certificates spent.
        boxes: usize,
    },
    /// Decided on `points` sampled points drawn with `seed`.
    Sampled {
        /// Number of points evaluated.
        points: usize,
        /// Seed of the random part of the sample.
        seed: u64,
    },
}

impl Method {
    /// Combines two methods, the weaker one deciding: exact only when both are exact; sampled
    /// when either is (the larger point count when both are); randomized when either is (the
    /// error bounds added); certified when both are certified or exact (the boxes added).
    pub fn and(self, other: Method) -> Method {
        match (self, other) {
            (Method::Exact, m) | (m, Method::Exact) => m,
            (s @ Method::Sampled { .. }, Method::Randomized { .. } | Method::Certified { .. })
            | (Method::Randomized { .. } | Method::Certified { .. }, s @ Method::Sampled { .. }) => s,
            (r @ Method::Randomized { .. }, Method::Certified { .. })
            | (Method::Certified { .. }, r @ Method::Randomized { .. }) => r,
            (Method::Certified { boxes: a }, Method::Certified { boxes: b }) => {
                Method::Certified { boxes: a + b }
            }
            (
                Method::Randomized {
                    points: a,
                    error_bound: e,
                },
                Method::Randomized {
                    points: b,
                    error_bound: f,
                },
            ) => Method::Randomized {
                points: a.max(b),
                error_bound: e + f,
            },
            (Method::Sampled { points: a, seed: s }, Method::Sampled { points: b, seed: t }) => {
                if a >= b {
                    Method::Sampled { points: a, seed: s }
                } else {
                    Method::Sampled { points: b, seed: t }
                }
            }
        }
    }

    /// The one-word label of the method for JSON and tables: `exact`, `randomized`,
    /// `certified` or `sampled`.
    pub fn label(&self) -> &'static str {
        match self {
            Method::Exact => "exact",
            Method::Randomized { .. } => "randomized",
            Method::Certified { .. } => "certified",
            Method::Sampled { .. } => "sampled",
        }
    }

    /// `true` for [`Method::Exact`].
    pub fn is_exact(&self) -> bool {
        matches!(self, Method::Exact)
    }

    /// `true` unless the method is [`Method::Sampled`]: the verdict holds on the whole domain
    /// (exactly, or up to the stated error bound of the randomized identity test).
    pub fn is_symbolic(&self) -> bool {
        !matches!(self, Method::Sampled { .. })
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Method::Exact => write!(f, "exact"),
            Method::Randomized { points, error_bound } => write!(
                f,
                "randomized identity test, exact arithmetic mod p ({points} points, error <= {error_bound:.0e})"
            ),
            Method::Certified { boxes } => write!(f, "certified (interval arithmetic, {boxes} boxes)"),
            Method::Sampled { points, seed } => write!(f, "sampled ({points} points, seed {seed})"),
        }
    }
}

/// The outcome of the zero test on one expression: `e ≡ 0`?
#[derive(Debug, Clone, PartialEq)]
pub struct ZeroCheck {
    /// The expression tested.
    pub expr: Expr,
    /// `true` when the expression is identically zero.
    pub zero: bool,
    /// How it was decided.
    pub method: Method,
}

impl ZeroCheck {
    /// Runs the zero test of `brunovsky-sym` on `e`.
    pub fn of(e: &Expr) -> ZeroCheck {
        if e.is_exact_zero() {
            return ZeroCheck {
                expr: e.clone(),
                zero: true,
                method: Method::Exact,
            };
        }
        if e.as_f64().is_some() {
            return ZeroCheck {
                expr: e.clone(),
                zero: false,
                method: Method::Exact,
            };
        }
        let v: ZeroVerdict = e.is_zero();
        ZeroCheck {
            expr: e.clone(),
            zero: v.is_zero(),
            method: method_of(v.method()),
        }
    }
}

pub(crate) fn method_of(m: &ZeroMethod) -> Method {
    match m {
        ZeroMethod::Exact => Method::Exact,
        ZeroMethod::Randomized { points, .. } => Method::Randomized {
            points: *points,
            error_bound: m.error_bound().unwrap_or(1.0),
        },
        ZeroMethod::Sampled { points, seed } => Method::Sampled {
            points: *points,
            seed: *seed,
        },
    }
}

/// Expressions longer than this (characters of text) are named by their size in the one-line
/// reasons of a verdict; the whole expression is in its own section of the derivation and in
/// the JSON output.
pub const VERDICT_EXPR_CHARS: usize = 200;

/// `e` as text when it prints in at most [`VERDICT_EXPR_CHARS`] characters, else
/// `<N DAG nodes>` (for the one-line reasons of a verdict).
pub(crate) fn brief(e: &brunovsky_sym::Expr) -> String {
    if e.node_count_exceeds(VERDICT_EXPR_CHARS) || brunovsky_sym::text_exceeds(e, VERDICT_EXPR_CHARS) {
        format!("<{} DAG nodes>", e.node_count())
    } else {
        e.to_text()
    }
}

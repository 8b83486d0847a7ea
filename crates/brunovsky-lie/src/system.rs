//! Control-affine systems `x' = f(x) + sum_j g_j(x) u_j`, `y = h(x)`.

use std::collections::BTreeMap;

use brunovsky_sym::{Expr, Symbol};

use crate::LieError;

/// A control-affine system
/// $\dot x = f(x) + \sum_{j=1}^{m} g_j(x)\,u_j$, with optional outputs $y_i = h_i(x)$.
///
/// `states` fixes the coordinate order `x = (x_1, …, x_n)`; `f` has `n`
/// entries and each input field `g[j]` has `n` entries. `params` lists the
/// parameters the expressions may use: `Some(v)` binds a number (used by
/// [`ControlAffine::bind_params`] and numeric evaluation), `None` keeps it
/// symbolic.
///
/// The fields are private: [`ControlAffine::new`] checks them together, and the accessors
/// ([`ControlAffine::states`], [`ControlAffine::f`], [`ControlAffine::g`], …) read them, so a
/// system in hand always passed that check.
#[derive(Clone, Debug)]
pub struct ControlAffine {
    /// A human-readable name ("flexible-joint arm").
    pub(crate) name: String,
    /// State symbols, in order.
    pub(crate) states: Vec<Symbol>,
    /// Input symbols (names only: the dynamics are affine in them).
    pub(crate) inputs: Vec<Symbol>,
    /// Drift vector field `f(x)`, one entry per state.
    pub(crate) f: Vec<Expr>,
    /// Input vector fields: `g[j]` multiplies input `j`; each has one entry per state.
    pub(crate) g: Vec<Vec<Expr>>,
    /// Outputs `h_i(x)` (possibly empty).
    pub(crate) outputs: Vec<Expr>,
    /// Parameters: bound to a number, or symbolic (`None`).
    pub(crate) params: BTreeMap<Symbol, Option<f64>>,
}

impl ControlAffine {
    /// Builds a system and checks its shape: `f` and every `g[j]` have
    /// `states.len()` rows, there is one field per input, names are unique,
    /// every free symbol of `f`, `g`, `outputs` is a state or a parameter,
    /// and bound parameter values are finite.
    pub fn new(
        name: impl Into<String>,
        states: Vec<Symbol>,
        inputs: Vec<Symbol>,
        f: Vec<Expr>,
        g: Vec<Vec<Expr>>,
        outputs: Vec<Expr>,
        params: BTreeMap<Symbol, Option<f64>>,
    ) -> Result<Self, LieError> {
        let n = states.len();
        if n == 0 {
            return Err(LieError::Shape {
                what: "states".into(),
                expected: "at least one state".into(),
                got: 0,
            });
        }
        if f.len() != n {
            return Err(LieError::Shape {
                what: "f".into(),
                expected: format!("{n} rows (one per state)"),
                got: f.len(),
            });
        }
        if g.len() != inputs.len() {
            return Err(LieError::Shape {
                what: "g".into(),
                expected: format!("{} input fields (one per input)", inputs.len()),
                got: g.len(),
            });
        }
        for (j, gj) in g.iter().enumerate() {
            if gj.len() != n {
                return Err(LieError::Shape {
                    what: format!("g[{j}]"),
                    expected: format!("{n} rows (one per state)"),
                    got: gj.len(),
                });
            }
        }
        let mut seen = std::collections::BTreeSet::new();
        for s in states.iter().chain(inputs.iter()).chain(params.keys()) {
            if !seen.insert(s.clone()) {
                return Err(LieError::DuplicateName {
                    name: s.name().to_string(),
                });
            }
        }
        for (p, v) in &params {
            if let Some(v) = v
                && !v.is_finite()
            {
                return Err(LieError::NonFiniteParameter {
                    name: p.name().to_string(),
                    value: *v,
                });
            }
        }
        let known = |s: &Symbol| states.contains(s) || params.contains_key(s);
        for (what, e) in f
            .iter()
            .map(|e| ("f", e))
            .chain(g.iter().flatten().map(|e| ("g", e)))
            .chain(outputs.iter().map(|e| ("output", e)))
        {
            for s in e.free_symbols() {
                if inputs.contains(&s) {
                    return Err(LieError::InputInField {
                        name: s.name().to_string(),
                        field: what.into(),
                    });
                }
                if !known(&s) {
                    return Err(LieError::UnknownSymbol {
                        name: s.name().to_string(),
                        field: what.into(),
                    });
                }
            }
        }
        Ok(Self {
            name: name.into(),
            states,
            inputs,
            f,
            g,
            outputs,
            params,
        })
    }

    /// The system's name ("flexible-joint arm").
    pub fn name(&self) -> &str {
        &self.name
    }

    /// State symbols $x_1, \dots, x_n$, in order.
    pub fn states(&self) -> &[Symbol] {
        &self.states
    }

    /// Input symbols $u_1, \dots, u_m$ (names only: the dynamics are affine in them).
    pub fn inputs(&self) -> &[Symbol] {
        &self.inputs
    }

    /// The drift $f(x)$, one entry per state.
    pub fn f(&self) -> &[Expr] {
        &self.f
    }

    /// The input fields: `g()[j]` $= g_j(x)$ multiplies input $u_j$, one entry per state.
    pub fn g(&self) -> &[Vec<Expr>] {
        &self.g
    }

    /// The outputs $h_i(x)$ (possibly none).
    pub fn outputs(&self) -> &[Expr] {
        &self.outputs
    }

    /// The parameters: bound to a number, or symbolic (`None`).
    pub fn params(&self) -> &BTreeMap<Symbol, Option<f64>> {
        &self.params
    }

    /// Number of states `n`.
    pub fn n(&self) -> usize {
        self.states.len()
    }

    /// Number of inputs `m`.
    pub fn m(&self) -> usize {
        self.inputs.len()
    }

    /// The same system with every parameter symbolic (the bound values dropped), for
    /// derivations that must hold for all parameter values.
    pub fn unbind_params(&self) -> Self {
        let mut sys = self.clone();
        sys.params.values_mut().for_each(|v| *v = None);
        sys
    }

    /// The same system with every bound parameter substituted by its number
    /// (symbolic parameters stay symbols).
    pub fn bind_params(&self) -> Self {
        let map: std::collections::HashMap<Symbol, Expr> = self
            .params
            .iter()
            .filter_map(|(p, v)| v.map(|v| (p.clone(), num_expr(v))))
            .collect();
        let sub = |e: &Expr| e.subs(&map);
        Self {
            name: self.name.clone(),
            states: self.states.clone(),
            inputs: self.inputs.clone(),
            f: self.f.iter().map(sub).collect(),
            g: self.g.iter().map(|gj| gj.iter().map(sub).collect()).collect(),
            outputs: self.outputs.iter().map(sub).collect(),
            params: self
                .params
                .iter()
                .filter(|(_, v)| v.is_none())
                .map(|(p, v)| (p.clone(), *v))
                .collect(),
        }
    }
}

impl ControlAffine {
    /// The bound parameter values as exact expressions where possible (integers
    /// and short decimals become rationals, as in [`ControlAffine::bind_params`]).
    /// The exact ("generic") decisions of this crate — rank of $M$, involutivity,
    /// relative degree, linearizing outputs — are made with these values
    /// substituted, so a file that binds `a = 0` is decided for `a = 0`; the
    /// formulas reported keep the parameters as symbols.
    pub fn bound_values(&self) -> std::collections::HashMap<Symbol, Expr> {
        self.params
            .iter()
            .filter_map(|(p, v)| v.map(|v| (p.clone(), num_expr(v))))
            .collect()
    }
}

/// The zero test of `e` for the bound parameter values `values`: `e` itself
/// first (identically zero for every parameter value), then, when it is not and
/// it uses a bound parameter, `e` with the values substituted. Returns the test
/// (its `expr` is `e`, the formula) and `true` when `e` vanishes *only* for the
/// bound values.
pub(crate) fn zero_check_bound(
    e: &Expr,
    values: &std::collections::HashMap<Symbol, Expr>,
) -> (crate::ZeroCheck, bool) {
    let z = crate::ZeroCheck::of(e);
    if z.zero || values.is_empty() || !values.keys().any(|p| e.depends_on(p)) {
        return (z, false);
    }
    let b = crate::ZeroCheck::of(&e.subs(values));
    if b.zero {
        (
            crate::ZeroCheck {
                expr: e.clone(),
                zero: true,
                method: z.method.and(b.method),
            },
            true,
        )
    } else {
        (z, false)
    }
}

/// A parameter value as an expression: exact when it is an integer or a short
/// decimal, a float constant otherwise.
pub(crate) fn num_expr(v: f64) -> Expr {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        return Expr::int(v as i64);
    }
    // exact short decimals (9.81 -> 981/100) keep derivations exact
    for digits in 1..=6u32 {
        let scale = 10f64.powi(digits as i32);
        let scaled = v * scale;
        if (scaled.round() - scaled).abs() < 1e-9 * scale.max(1.0)
            && scaled.abs() < 1e15
            && let Ok(e) = Expr::rational(scaled.round() as i64, scale as i64)
        {
            return e;
        }
    }
    Expr::float(v).expect("finite parameter values are checked on construction")
}

//! Properties over many random inputs (proptest, fixed seed, modest case counts so the file runs
//! in a few seconds):
//!
//! - the expression parser never panics — arbitrary strings, token soups with huge numbers and
//!   unicode, nesting far beyond its limit — and what it accepts prints and re-parses to itself;
//! - the system-file loader never panics on arbitrary strings nor on mutated shipped files, and
//!   what it accepts is well shaped; its errors point inside the file;
//! - `T^-1(T(x)) = x` for the flexible joint at random points and parameters, by the closed form
//!   and by Newton's method;
//! - the `f64`, `Expr` and dual-number evaluations of every plant agree (and the dual derivative
//!   agrees with the symbolic one and with central differences), as does the plant's
//!   `ControlAffine` used by the Lie tools;
//! - integrators are deterministic: the same trajectory bit for bit twice, and inside rayon
//!   pools of 1 and 2 threads;
//! - sweeps are order-independent: shuffled points give the same rows, keyed by point;
//! - rank decisions report the singular values, threshold and gap they used, consistently;
//! - a start near the RMRC singularity is caught from the smallest singular value (no NaN).

use std::collections::{BTreeMap, HashMap};
use std::sync::LazyLock;

use brunovsky::control::ControlError;
use brunovsky::control::{RmrcMethod, rmrc_run};
use brunovsky::control::{Shard, SweepRow, rmrc_grid, rmrc_sweep};
use brunovsky::lie::{ControlAffine, FeedbackLinearization, NewtonOptions, RankTolerance, numeric_rank};
use brunovsky::ode::{Dop853, DormandPrince45, Integrator, Rk4, Solution, colon};
use brunovsky::plants::dual::Dual;
use brunovsky::plants::{
    ControlAffinePlant, FlexibleJoint, FlexibleJointParams, Pendulum, PendulumParams, PlantError, Quadratic,
    TwoLinkArm, TwoLinkParams, parse_system,
};
use brunovsky::sym::{Expr, SymError, Symbol, parse};
use nalgebra::{SMatrix, SVector, Vector2, Vector4};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// Seeded configuration: reproducible; a failure is persisted under `tests/proptest-regressions/`.
fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x6272_756e_6f76_736b),
        ..Config::default()
    }
}

// ---------------------------------------------------------------- the expression parser

/// Tokens of (and around) the expression grammar: huge and tiny numbers, unicode, stray characters.
const TOKENS: &[&str] = &[
    "x",
    "y",
    "x1",
    "pi",
    "2",
    "0",
    "0.5",
    "1e-3",
    "1e308",
    "1e400",
    "1e-400",
    "99999999999999999999999999999999999999999999",
    "0.00000000000000000000000000000000000001",
    "+",
    "-",
    "*",
    "/",
    "^",
    "(",
    ")",
    "sin(",
    "cos(",
    "tan(",
    "exp(",
    "ln(",
    "sqrt(",
    "abs(",
    "foo(",
    ",",
    " ",
    "\n",
    "\t",
    "µ",
    "é",
    "𝑥",
    "∞",
    "\u{0}",
    "\u{200b}",
    "1/0",
    "^-1",
    "^(1/2)",
    "^0.5",
    "E",
    "e",
    ".",
    "..",
    "_",
    "x_",
    "2^2^2^2^2",
    "9^9^9",
    "(-1)^(1/3)",
    "0^0",
    "0^-1",
];

fn token_soup() -> impl Strategy<Value = String> {
    prop::collection::vec(prop::sample::select(TOKENS), 0..40).prop_map(|v| v.concat())
}

/// Well-formed expressions of the grammar (every operator and function, huge and tiny numbers),
/// so that the round trip `parse(print(e)) = e` is exercised on many accepted inputs.
fn grammatical() -> impl Strategy<Value = String> {
    grammatical_from(&[
        "x",
        "y",
        "x1",
        "pi",
        "0",
        "1",
        "2",
        "0.5",
        "1e-3",
        "1e30",
        "123456789012345678901234567890",
        "1e-30",
    ])
}

/// Well-formed expressions over float-only literals (`1e300`, `1e-300`, beyond an `i128`
/// rational) whose folding overflows or underflows — left out of [`grammatical`] until the
/// parser stopped folding them into `inf` or `1/0` (see `properties.proptest-regressions`).
fn grammatical_extreme() -> impl Strategy<Value = String> {
    grammatical_from(&[
        "x", "y", "pi", "0", "1", "2", "0.5", "1e300", "1e-300", "1e308", "1e-308",
    ])
}

/// Random expressions of the grammar over the literals `leaves`.
fn grammatical_from(leaves: &'static [&'static str]) -> impl Strategy<Value = String> {
    let leaf = prop::sample::select(leaves).prop_map(str::to_string);
    leaf.prop_recursive(6, 64, 3, |inner| {
        prop_oneof![
            (
                inner.clone(),
                prop::sample::select(&["+", "-", "*", "/", "^"][..]),
                inner.clone()
            )
                .prop_map(|(a, op, b)| format!("({a}){op}({b})")),
            (
                prop::sample::select(&["sin", "cos", "tan", "exp", "ln", "sqrt", "abs"][..]),
                inner.clone()
            )
                .prop_map(|(f, a)| format!("{f}({a})")),
            inner.clone().prop_map(|a| format!("-{a}")),
            (inner, -3..4i32).prop_map(|(a, k)| format!("({a})^{k}")),
        ]
    })
}

/// `depth` nested wrappers around `x`.
fn nested() -> impl Strategy<Value = String> {
    (prop::collection::vec(0..5usize, 0..700), any::<bool>()).prop_map(|(levels, close)| {
        let open = ["(", "-(", "sin(", "2^(", "x*("];
        let mut s: String = levels.iter().map(|&i| open[i]).collect();
        s.push('x');
        if close {
            s.push_str(&")".repeat(levels.len()));
        }
        s
    })
}

/// Whether `e` holds a float constant (exact rationals and `pi` round-trip exactly through text).
fn has_float(e: &Expr) -> bool {
    use brunovsky::sym::Node;
    match e.node() {
        Node::Float(_) => true,
        Node::Rat(_) | Node::Pi | Node::Sym(_) => false,
        Node::Add(v) | Node::Mul(v) => v.iter().any(has_float),
        Node::Pow(b, _) | Node::Func(_, b) => has_float(b),
    }
}

/// The parser's contract on any input: a value or a typed error with a 1-based position;
/// an accepted expression prints and re-parses to itself and evaluates without panicking.
fn check_parse(src: &str) -> Result<(), TestCaseError> {
    check_parse_with(src, false)
}

/// [`check_parse`]; with `floats_decimal`, an expression holding a float constant need only
/// print as text that reads back and is then a fixed point: a float prints as its shortest
/// decimal, which reads back as the exact rational of that decimal when it fits (a documented
/// limit of brunovsky-sym; e.g. `sin(1e300)` folds to a float in [-1, 1]).
fn check_parse_with(src: &str, floats_decimal: bool) -> Result<(), TestCaseError> {
    match parse(src) {
        Ok(e) => {
            let text = e.to_text();
            let back = parse(&text);
            if floats_decimal && has_float(&e) {
                // the printed text must read back (never `1/0` or `inf`), then be a fixed point
                let back = back.map_err(|err| {
                    TestCaseError::fail(format!(
                        "{src:?} printed as {text:?}, which fails to parse: {err}"
                    ))
                })?;
                let again = back.to_text();
                let twice = parse(&again);
                prop_assert_eq!(
                    twice.as_ref(),
                    Ok(&back),
                    "{:?} -> {:?} -> {:?}",
                    src,
                    text,
                    again
                );
            } else {
                prop_assert_eq!(back.as_ref(), Ok(&e), "{:?} printed as {:?}", src, text);
            }
            let at: HashMap<Symbol, f64> = [
                ("x", 0.3),
                ("y", -1.7),
                ("x1", 2.0),
                ("x_", 0.0),
                ("E", 1.0),
                ("e", 2.0),
                ("_", 3.0),
            ]
            .into_iter()
            .map(|(n, v)| (Symbol::new(n), v))
            .collect();
            match e.eval(&at) {
                Ok(v) => prop_assert!(!v.is_nan(), "{:?} evaluated to NaN instead of an error", src),
                Err(err) => prop_assert!(
                    matches!(err, SymError::DomainError { .. } | SymError::UnboundSymbol { .. }),
                    "{err:?}"
                ),
            }
        }
        Err(SymError::ParseError { line, column, .. } | SymError::UnknownFunction { line, column, .. }) => {
            let lines = src.split('\n').count();
            prop_assert!(line >= 1 && line <= lines, "line {} of {}", line, lines);
            prop_assert!(column >= 1);
        }
        Err(SymError::DivisionByZero { .. } | SymError::NonFinite { .. } | SymError::Underflow { .. }) => {}
        Err(other) => prop_assert!(false, "unexpected error kind {other:?} for {src:?}"),
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(512))]

    #[test]
    fn parser_never_panics_on_arbitrary_strings(src in any::<String>()) {
        check_parse(&src)?;
    }

    #[test]
    fn parser_never_panics_on_token_soup(src in token_soup()) {
        check_parse(&src)?;
    }

    #[test]
    fn parser_round_trips_grammatical_input(src in grammatical()) {
        check_parse(&src)?;
    }

    #[test]
    fn parser_round_trips_extreme_float_literals(src in grammatical_extreme()) {
        check_parse_with(&src, true)?;
    }
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn parser_never_panics_on_deep_nesting(src in nested()) {
        check_parse(&src)?;
    }
}

// ---------------------------------------------------------------- the system-file loader

const SHIPPED: &[&str] = &[
    include_str!("../systems/flexible_joint.toml"),
    include_str!("../systems/pendulum.toml"),
    include_str!("../systems/quadratic.toml"),
    include_str!("../systems/khalil_13_1.toml"),
    include_str!("../systems/ball_and_beam.toml"),
    include_str!("../systems/two_link_arm.toml"),
];

/// Fragments a mutation may insert: TOML punctuation, keys, values, expression pieces.
const FRAGMENTS: &[&str] = &[
    "\"",
    "'",
    "\"\"\"",
    "[",
    "]",
    "[[",
    "]]",
    "{",
    "}",
    "=",
    ",",
    "\n",
    "#",
    "\\",
    "nan",
    "inf",
    "-inf",
    "1e999",
    "-1",
    "0",
    "\"symbolic\"",
    "x1",
    "q2",
    "tau",
    "u",
    "pi",
    "sin(",
    ")",
    "^",
    "/0",
    "*",
    "µ",
    "\u{0}",
    "\u{feff}",
    "[params]",
    "[dynamics]",
    "states = []",
    "inputs = []",
    "f = []",
    "g = [[]]",
    "g = [\"0\"]",
    "output = 3",
    "output = [\"x1\", \"x2\"]",
    "name = \"n\"",
    "x1 = 1",
    "extra = 1",
    "f = [\"x\", \"y\"]",
];

#[derive(Debug, Clone)]
enum Mutation {
    Delete { at: usize, len: usize },
    Insert { at: usize, fragment: &'static str },
    DuplicateLine { line: usize },
    DeleteLine { line: usize },
    SwapLines { a: usize, b: usize },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1..20usize).prop_map(|(at, len)| Mutation::Delete { at, len }),
        (any::<usize>(), prop::sample::select(FRAGMENTS))
            .prop_map(|(at, fragment)| Mutation::Insert { at, fragment }),
        any::<usize>().prop_map(|line| Mutation::DuplicateLine { line }),
        any::<usize>().prop_map(|line| Mutation::DeleteLine { line }),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines { a, b }),
    ]
}

/// The largest char boundary `<= i` in `s`.
fn boundary(s: &str, i: usize) -> usize {
    let mut i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(text: &str, m: &Mutation) -> String {
    let mut lines: Vec<&str> = text.split('\n').collect();
    let n = lines.len();
    match *m {
        Mutation::Delete { at, len } => {
            let a = boundary(text, at % (text.len() + 1));
            let b = boundary(text, a + len);
            format!("{}{}", &text[..a], &text[b..])
        }
        Mutation::Insert { at, fragment } => {
            let a = boundary(text, at % (text.len() + 1));
            format!("{}{}{}", &text[..a], fragment, &text[a..])
        }
        Mutation::DuplicateLine { line } => {
            let l = lines[line % n];
            lines.insert(line % n, l);
            lines.join("\n")
        }
        Mutation::DeleteLine { line } => {
            lines.remove(line % n);
            lines.join("\n")
        }
        Mutation::SwapLines { a, b } => {
            lines.swap(a % n, b % n);
            lines.join("\n")
        }
    }
}

/// The loader's contract: a well-shaped system, or an error; a file error points inside the file.
fn check_load(text: &str) -> Result<(), TestCaseError> {
    match parse_system(text, "fuzz.toml") {
        Ok(sys) => {
            let n = sys.n();
            prop_assert!(n >= 1);
            prop_assert_eq!(sys.f().len(), n);
            prop_assert_eq!(sys.g().len(), sys.inputs().len());
            for col in sys.g() {
                prop_assert_eq!(col.len(), n);
            }
            // numbers in, numbers or a typed error out
            let mut at: HashMap<Symbol, f64> = sys
                .params()
                .iter()
                .filter_map(|(p, v)| v.map(|v| (p.clone(), v)))
                .collect();
            for s in sys.states() {
                at.insert(s.clone(), 0.25);
            }
            for p in sys.params().keys() {
                at.entry(p.clone()).or_insert(1.5);
            }
            for e in sys
                .f()
                .iter()
                .chain(sys.g().iter().flatten())
                .chain(sys.outputs())
            {
                if let Ok(v) = e.eval(&at) {
                    prop_assert!(!v.is_nan(), "{} evaluated to NaN", e);
                }
            }
        }
        Err(e @ PlantError::SystemFile { .. }) => {
            let msg = e.to_string();
            let PlantError::SystemFile { line, column, .. } = e else {
                unreachable!()
            };
            let lines = text.split('\n').count();
            prop_assert!(line >= 1 && line <= lines, "line {} of {}: {}", line, lines, msg);
            prop_assert!(column >= 1, "{}", msg);
            prop_assert!(
                msg.starts_with(&format!("fuzz.toml:{line}:{column}: ")),
                "{}",
                msg
            );
        }
        Err(other) => prop_assert!(false, "a string should give a SystemFile error, got {other:?}"),
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn loader_never_panics_on_arbitrary_strings(text in any::<String>()) {
        check_load(&text)?;
    }

    #[test]
    fn loader_never_panics_on_mutated_files(
        file in 0..SHIPPED.len(),
        mutations in prop::collection::vec(mutation(), 1..4),
    ) {
        let mut text = SHIPPED[file].to_string();
        for m in &mutations {
            text = apply(&text, m);
        }
        check_load(&text)?;
    }
}

#[test]
fn shipped_files_load() {
    for text in SHIPPED {
        parse_system(text, "shipped.toml").unwrap();
    }
}

// ---------------------------------------------------------------- T^-1 of the flexible joint

/// The flexible joint's tuple with symbolic parameters, derived once.
static FLEX: LazyLock<FeedbackLinearization> = LazyLock::new(|| {
    let sys = FlexibleJoint::symbolic().control_affine().unwrap();
    FeedbackLinearization::new(&sys, &sys.outputs()[0]).unwrap()
});

fn flex_params() -> impl Strategy<Value = FlexibleJointParams> {
    prop::array::uniform9(0.5..2.0f64).prop_map(|a| {
        let mut i = 0;
        FlexibleJointParams::default().map(|_| {
            i += 1;
            a[i - 1]
        })
    })
}

fn state<const N: usize>(r: f64) -> impl Strategy<Value = SVector<f64, N>> {
    prop::array::uniform::<_, N>(-r..r).prop_map(SVector::<f64, N>::from)
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn flexible_joint_inverse_round_trips(p in flex_params(), x in state::<4>(1.5)) {
        let values: BTreeMap<Symbol, f64> =
            p.to_named().into_iter().map(|(n, v)| (Symbol::new(n), v)).collect();
        let tuple = FLEX.compile_with(&values).unwrap();
        prop_assert!(tuple.has_closed_form_inverse());
        let mut z = [0.0; 4];
        tuple.t(x.as_slice(), &mut z);
        let scale = 1.0 + x.amax();
        // closed form: exact up to rounding (z3, z4 are solved for q1, w1 through divisions by K/N...)
        let mut xc = [0.0; 4];
        prop_assert!(tuple.inverse_closed_form(&z, &mut xc));
        for i in 0..4 {
            prop_assert!((xc[i] - x[i]).abs() <= 1e-10 * scale, "closed form x[{}]: {} vs {}", i, xc[i], x[i]);
        }
        // Newton from the origin
        let sol = tuple.inverse_newton(&z, &[0.0; 4], &NewtonOptions::default()).unwrap();
        for i in 0..4 {
            prop_assert!((sol.x[i] - x[i]).abs() <= 1e-9 * scale, "Newton x[{}]: {} vs {}", i, sol.x[i], x[i]);
        }
        // the same through the symbolic tuple's Newton (numeric plant: every parameter bound)
        let fj = FlexibleJoint::new(p).unwrap();
        let sys = fj.control_affine();
        let lin = FeedbackLinearization::new(&sys, &sys.outputs()[0]).unwrap();
        let xs = lin.inverse_closed_form(&z).unwrap().expect("closed form");
        for i in 0..4 {
            prop_assert!((xs[i] - x[i]).abs() <= 1e-10 * scale);
        }
        let sol = lin.inverse_newton(&z, &[0.0; 4], &NewtonOptions::default()).unwrap();
        for i in 0..4 {
            prop_assert!((sol.x[i] - x[i]).abs() <= 1e-9 * scale);
        }
    }
}

// ---------------------------------------------------------------- f64, Expr and dual agree

/// `|a - b| <= rtol (1 + |a| + |b|)`.
fn close(a: f64, b: f64, rtol: f64) -> bool {
    (a - b).abs() <= rtol * (1.0 + a.abs() + b.abs())
}

/// One plant in its three scalar types at one state, input and direction `v`.
#[allow(clippy::too_many_arguments)]
fn agree<P, Q, R, const N: usize, const M: usize>(
    num: &P,
    dual: &Q,
    sym: &R,
    sys: &ControlAffine,
    params: &[(&'static str, f64)],
    x: &SVector<f64, N>,
    u: &SVector<f64, M>,
    v: &SVector<f64, N>,
) -> Result<(), TestCaseError>
where
    P: ControlAffinePlant<f64, N, M>,
    Q: ControlAffinePlant<Dual, N, M>,
    R: ControlAffinePlant<Expr, N, M>,
{
    let xdot = num.state_derivative(x, u);
    prop_assert!(xdot.iter().all(|v| v.is_finite()));
    // Expr: symbolic parameters, states and inputs, evaluated
    let sn = sym.state_names();
    let un = sym.input_names();
    let xs = SVector::<Expr, N>::from_fn(|i, _| Expr::sym(sn[i]));
    let us = SVector::<Expr, M>::from_fn(|j, _| Expr::sym(un[j]));
    let fe = sym.state_derivative(&xs, &us);
    let mut at: HashMap<Symbol, f64> = params.iter().map(|(n, v)| (Symbol::new(n), *v)).collect();
    for i in 0..N {
        at.insert(Symbol::new(sn[i]), x[i]);
    }
    for j in 0..M {
        at.insert(Symbol::new(un[j]), u[j]);
    }
    for i in 0..N {
        let e = fe[i].eval(&at).unwrap();
        prop_assert!(
            close(e, xdot[i], 1e-12),
            "Expr vs f64, xdot[{}]: {} vs {}",
            i,
            e,
            xdot[i]
        );
    }
    // the ControlAffine the Lie tools see: f + sum_j g_j u_j with the bound parameters
    let mut at_sys: HashMap<Symbol, f64> = sys
        .params()
        .iter()
        .map(|(p, v)| (p.clone(), v.unwrap()))
        .collect();
    for (s, xi) in sys.states().iter().zip(x.iter()) {
        at_sys.insert(s.clone(), *xi);
    }
    for i in 0..N {
        let mut acc = sys.f()[i].eval(&at_sys).unwrap();
        for j in 0..M {
            acc += sys.g()[j][i].eval(&at_sys).unwrap() * u[j];
        }
        prop_assert!(
            close(acc, xdot[i], 1e-12),
            "ControlAffine vs f64, xdot[{}]: {} vs {}",
            i,
            acc,
            xdot[i]
        );
    }
    // dual: the value part is the f64 model, the eps part the directional derivative
    let xd = SVector::<Dual, N>::from_fn(|i, _| Dual::new(x[i], v[i]));
    let ud = SVector::<Dual, M>::from_fn(|j, _| Dual::constant(u[j]));
    let fd = dual.state_derivative(&xd, &ud);
    let h = 1e-6;
    let fp = num.state_derivative(&(x + v * h), u);
    let fm = num.state_derivative(&(x - v * h), u);
    for i in 0..N {
        prop_assert!(
            close(fd[i].re(), xdot[i], 1e-13),
            "dual value vs f64, xdot[{}]",
            i
        );
        let ds: f64 = (0..N)
            .map(|k| fe[i].diff(&Symbol::new(sn[k])).eval(&at).unwrap() * v[k])
            .sum();
        prop_assert!(
            close(fd[i].eps(), ds, 1e-11),
            "dual vs symbolic derivative [{}]: {} vs {}",
            i,
            fd[i].eps(),
            ds
        );
        // central differences: O(h^2) truncation + O(eps/h) rounding
        let fdiff = (fp[i] - fm[i]) / (2.0 * h);
        prop_assert!(
            close(fd[i].eps(), fdiff, 1e-6),
            "dual vs central difference [{}]: {} vs {}",
            i,
            fd[i].eps(),
            fdiff
        );
    }
    Ok(())
}

fn positive<const K: usize>() -> impl Strategy<Value = [f64; K]> {
    prop::array::uniform::<_, K>(0.5..2.0f64)
}

/// Values from `a` in field order, through the params struct's `map`.
fn from_array<const K: usize>(a: [f64; K]) -> impl FnMut(f64) -> f64 {
    let mut i = 0;
    move |_| {
        i += 1;
        a[i - 1]
    }
}

proptest! {
    #![proptest_config(config(48))]

    #[test]
    fn plants_agree_in_three_scalar_types(
        pf in positive::<9>(), pp in positive::<4>(), pt in positive::<11>(), a in -2.0..2.0f64,
        x4 in state::<4>(2.0), v4 in state::<4>(1.0), x2 in state::<2>(2.0), v2 in state::<2>(1.0),
        x1 in -2.0..2.0f64, u in state::<2>(3.0),
    ) {
        let u1 = SVector::<f64, 1>::new(u[0]);
        let fj = FlexibleJoint::new(FlexibleJointParams::default().map(from_array(pf))).unwrap();
        let named = fj.params().to_named();
        agree(&fj, &fj.map_scalar(Dual::constant), &FlexibleJoint::symbolic(), &fj.control_affine(),
            &named, &x4, &u1, &v4)?;
        let pe = Pendulum::new(PendulumParams::default().map(from_array(pp))).unwrap();
        let named = pe.params().to_named();
        agree(&pe, &pe.map_scalar(Dual::constant), &Pendulum::symbolic(), &pe.control_affine(),
            &named, &x2, &u1, &v2)?;
        let qu = Quadratic::new(a).unwrap();
        let named = qu.params().to_named();
        agree(&qu, &qu.map_scalar(Dual::constant), &Quadratic::symbolic(), &qu.control_affine(),
            &named, &SVector::<f64, 1>::new(x1), &u1, &SVector::<f64, 1>::new(1.0))?;
        let tl = TwoLinkArm::new(TwoLinkParams::default().map(from_array(pt))).unwrap();
        let named = tl.params().to_named();
        agree(&tl, &tl.map_scalar(Dual::constant), &TwoLinkArm::symbolic(), &tl.control_affine(),
            &named, &x4, &u, &v4)?;
    }
}

// ---------------------------------------------------------------- deterministic integrators

/// The flexible joint driven by `tau = sin(3 t)`.
fn driven(t: f64, x: &Vector4<f64>) -> Vector4<f64> {
    static ARM: LazyLock<FlexibleJoint> = LazyLock::new(FlexibleJoint::default);
    ARM.xdot(x, (3.0 * t).sin())
}

fn bits<const N: usize>(s: &Solution<N>) -> Vec<u64> {
    s.t.iter()
        .map(|t| t.to_bits())
        .chain(s.y.iter().flat_map(|y| y.iter().map(|v| v.to_bits())))
        .collect()
}

/// Every integrator's trajectory from `x0` over `[0, 5]`, as bits.
fn all_trajectories(x0: &Vector4<f64>) -> Vec<Vec<u64>> {
    let tspan = colon(0.0, 0.1, 5.0).unwrap();
    let mut f = driven;
    vec![
        bits(&DormandPrince45::ode45().solve_at(&mut f, &tspan, x0).unwrap()),
        bits(
            &DormandPrince45::new(1e-9, 1e-9)
                .solve(&mut f, 0.0, x0, 5.0)
                .unwrap(),
        ),
        bits(&Dop853::new(1e-10, 1e-10).solve(&mut f, 0.0, x0, 5.0).unwrap()),
        bits(&Rk4::new(0.01).solve_at(&mut f, &tspan, x0).unwrap()),
    ]
}

proptest! {
    #![proptest_config(config(6))]

    #[test]
    fn integrators_are_deterministic_across_thread_counts(x0 in state::<4>(1.0)) {
        use rayon::prelude::*;
        let reference = all_trajectories(&x0);
        prop_assert_eq!(&all_trajectories(&x0), &reference, "second run differs");
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        prop_assert_eq!(&one.install(|| all_trajectories(&x0)), &reference, "1-thread pool differs");
        let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let runs: Vec<Vec<Vec<u64>>> = two.install(|| (0..4).into_par_iter().map(|_| all_trajectories(&x0)).collect());
        for r in &runs {
            prop_assert_eq!(r, &reference, "run in a 2-thread pool differs");
        }
    }
}

// ---------------------------------------------------------------- order-independent sweeps

/// RMRC points: three laws, four starts (one singular for J^-1), three targets (one unreachable).
static POINTS: LazyLock<Vec<brunovsky::control::RmrcPoint>> = LazyLock::new(|| {
    rmrc_grid(
        &[
            RmrcMethod::JacobianInverse,
            RmrcMethod::EsmCode,
            RmrcMethod::DampedLeastSquares { mu: 0.1 },
        ],
        &[1.0],
        &[
            Vector2::new(0.0, std::f64::consts::FRAC_PI_2),
            Vector2::new(0.0, std::f64::consts::FRAC_PI_8),
            Vector2::new(-1.0, 2.0),
            Vector2::new(0.5, 0.0),
        ],
        &[
            Vector2::new(0.0, 1.0),
            Vector2::new(1.0, 1.0),
            Vector2::new(3.0, 0.0),
        ],
    )
});

/// Rows keyed by the point, the metrics in full (Debug prints every f64 exactly).
fn keyed(rows: &[SweepRow<brunovsky::control::RmrcPoint>]) -> BTreeMap<String, String> {
    rows.iter()
        .map(|r| (r.point.csv_fields(), format!("{:?}", r.metrics)))
        .collect()
}

fn sweep(points: &[brunovsky::control::RmrcPoint]) -> Vec<SweepRow<brunovsky::control::RmrcPoint>> {
    let tspan = colon(0.0, 0.1, 5.0).unwrap();
    rmrc_sweep(
        &TwoLinkArm::default(),
        points,
        &tspan,
        &DormandPrince45::ode45(),
        1e-3,
        Shard::ALL,
        None,
    )
}

static BASELINE: LazyLock<BTreeMap<String, String>> = LazyLock::new(|| {
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let rows = one.install(|| sweep(&POINTS));
    let map = keyed(&rows);
    assert_eq!(map.len(), POINTS.len(), "points are distinct");
    // the grid has failures as well as successes, so both kinds of row are compared
    assert!(rows.iter().any(|r| r.metrics.failure.is_some()));
    assert!(rows.iter().any(|r| r.metrics.converged));
    map
});

proptest! {
    #![proptest_config(config(4))]

    #[test]
    fn sweeps_are_order_independent(points in Just(POINTS.clone()).prop_shuffle()) {
        let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let rows = two.install(|| sweep(&points));
        // rows come back in index order, each with its own point
        for (k, r) in rows.iter().enumerate() {
            prop_assert_eq!(r.index, k);
            prop_assert_eq!(r.point, points[k]);
        }
        prop_assert_eq!(&keyed(&rows), &*BASELINE);
    }
}

// ---------------------------------------------------------------- numerical hygiene

proptest! {
    #![proptest_config(config(128))]

    /// A product of random `n x r` and `r x n` factors has rank `r`; the decision reports the
    /// singular values, the threshold `rtol sigma_max` and the gap `sigma_r / sigma_(r+1)`.
    #[test]
    fn rank_decisions_report_their_gap(
        n in 2..6usize, r_frac in 0.0..1.0f64,
        a in prop::collection::vec(-1.0..1.0f64, 36), b in prop::collection::vec(-1.0..1.0f64, 36),
    ) {
        let r = ((n + 1) as f64 * r_frac) as usize; // 0..=n
        let rows: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..n).map(|j| (0..r).map(|k| a[i * 6 + k] * b[k * 6 + j]).sum()).collect())
            .collect();
        let tol = RankTolerance::default();
        let info = numeric_rank(&rows, tol).unwrap();
        let sv = &info.singular_values;
        prop_assert_eq!(sv.len(), n);
        prop_assert!(sv.windows(2).all(|w| w[0] >= w[1]) && sv.iter().all(|&s| s >= 0.0));
        prop_assert_eq!(info.threshold, tol.rtol * sv[0]);
        let above = sv.iter().filter(|&&s| s > info.threshold).count();
        prop_assert_eq!(info.rank, if sv[0] == 0.0 { 0 } else { above });
        match info.gap {
            Some(g) => {
                prop_assert!(info.rank > 0 && info.rank < n);
                let expect = if sv[info.rank] == 0.0 { f64::INFINITY } else { sv[info.rank - 1] / sv[info.rank] };
                prop_assert_eq!(g, expect);
            }
            None => prop_assert!(info.rank == 0 || info.rank == n),
        }
        // a well-separated sample: the decided rank is the constructed one, with a wide gap
        if r > 0 && sv[r - 1] > 1e-6 * sv[0] {
            prop_assert_eq!(info.rank, r, "singular values {:?}", sv);
            if r < n {
                prop_assert!(info.gap.unwrap() > 1e6, "gap {:?} for {:?}", info.gap, sv);
            }
        }
        if r == 0 {
            prop_assert_eq!(info.rank, 0);
        }
    }
}

proptest! {
    #![proptest_config(config(32))]

    /// Starts within `1e-15..1e-7` rad of an elbow singularity (q2 = 0 or pi; the flag is
    /// `sigma_min < 1e-6 l1 l2 / (l1 + l2)`, i.e. `|sin q2| < ~5e-7` here): `J^-1` RMRC stops at once
    /// with `SingularJacobian` carrying a finite, tiny smallest singular value — never a NaN run.
    #[test]
    fn rmrc_near_singularity_is_detected(q1 in -3.0..3.0f64, e in -15.0..-7.0f64, neg in any::<bool>(), far in any::<bool>()) {
        let q2 = if neg { -(10f64.powf(e)) } else { 10f64.powf(e) };
        let q2 = if far { q2 + std::f64::consts::PI } else { q2 };
        let res = rmrc_run(
            &TwoLinkArm::default(), RmrcMethod::JacobianInverse, &Vector2::new(q1, q2),
            &Vector2::new(0.0, 1.0), 1.0, &colon(0.0, 0.1, 2.0).unwrap(), &DormandPrince45::ode45(),
        );
        match res {
            Err(ControlError::SingularJacobian { t, sigma_min, threshold, .. }) => {
                prop_assert_eq!(t, 0.0);
                prop_assert!(sigma_min.is_finite() && sigma_min < threshold, "{} vs {}", sigma_min, threshold);
            }
            other => prop_assert!(false, "q2 = {}: expected SingularJacobian, got {:?}", q2, other.map(|r| r.q_final)),
        }
    }
}

#[test]
fn dual_jacobian_matches_symbolic_for_the_two_link_arm() {
    // a fixed point, as a smoke check that the dual feature is on in this build
    let arm = TwoLinkArm::default();
    let x = Vector4::new(0.3, 1.1, -0.2, 0.4);
    let j = brunovsky::plants::dual::drift_jacobian(&arm.map_scalar(Dual::constant), &x);
    let h = 1e-6;
    let fd = SMatrix::<f64, 4, 4>::from_fn(|i, k| {
        let mut e = Vector4::zeros();
        e[k] = h;
        (arm.drift(&(x + e))[i] - arm.drift(&(x - e))[i]) / (2.0 * h)
    });
    assert!((j - fd).amax() < 1e-6, "{j} vs {fd}");
}

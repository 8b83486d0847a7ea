//! The catalogue of bad input: every kind of input a user can get wrong, across the crates,
//! ends in a typed error (the variant is asserted with `matches!`) whose message names the
//! culprit — the parameter, the value, the line and column — or, where the question has an
//! answer, in a correct verdict (a non-involutive distribution is `NotLinearizable` with a
//! witness, not an error). Never a panic, never a NaN passed off as a result, never a hang.
//!
//! Each kind is one function, listed once in the `catalogue!` table, which makes it one test
//! (`case::<function>`, so a failure, or a panic inside a library call, is reported under its
//! case's name, with its description on stderr) and one entry of [`CASES`], whose length
//! `catalogue_has_every_kind_once` checks. `cargo test --test bad_input` runs them all.

use std::collections::{BTreeMap, HashMap};
use std::f64::consts::FRAC_PI_2;

use brunovsky::control::ComputedTorque;
use brunovsky::control::Constant;
use brunovsky::control::ControlError;
use brunovsky::control::SearchBox;
use brunovsky::control::{Complex64, chain_gains};
use brunovsky::control::{EscapeOptions, open_loop};
use brunovsky::control::{FeedbackLinearizingController, compare_with_linear_model};
use brunovsky::control::{RmrcController, RmrcMethod, RmrcOptions, rmrc_run};
use brunovsky::control::{sample_instants, simulate_sampled};
use brunovsky::lie::{
    ControlAffine, FeedbackLinearization, LieError, NewtonOptions, RankTolerance, Region, Verdict,
    check_linearizability, numeric_rank, relative_degree,
};
use brunovsky::ode::{Dop853, DormandPrince45, Integrator, OdeError, Rk4, colon};
use brunovsky::plants::{
    FlexibleJoint, FlexibleJointParams, Pendulum, PendulumParams, PlantError, Quadratic, SystemFileProblem,
    TwoLinkArm, TwoLinkParams, parse_system,
};
use brunovsky::sym::{Expr, SymError, Symbol, parse};
use nalgebra::{Vector1, Vector2};

/// The catalogue: `case_function => "what it covers"`. Each line becomes one `#[test]` in the
/// module `case` (so `cargo test --test bad_input case::tolerances` runs one, and a failure is
/// reported under its case's name and description) and one entry of [`CASES`].
macro_rules! catalogue {
    ($($case:ident => $what:literal,)*) => {
        /// Every kind of bad input covered: its description and its check (panics on failure).
        const CASES: &[(&str, fn())] = &[$(($what, $case)),*];

        /// One test per kind of bad input.
        mod case {
            $(
                #[test]
                fn $case() {
                    let _what = super::OnFailure($what);
                    super::$case();
                }
            )*
        }
    };
}

catalogue! {
    flexible_joint_params => "plant parameter non-finite or non-physical: flexible joint",
    pendulum_params => "plant parameter non-finite or non-physical: pendulum",
    two_link_params => "plant parameter non-finite or non-physical: two-link arm",
    quadratic_params => "plant parameter non-finite: quadratic",
    tspan_too_short => "time span: empty or one-point tspan",
    tspan_non_monotone => "time span: non-monotone tspan",
    tspan_reversed => "time span: reversed (colon gives nothing, sampled loop needs t_end > t0)",
    span_degenerate => "time span: zero length or non-finite end",
    tolerances => "tolerance: negative, zero or NaN rtol / atol",
    step_options => "step options: zero / negative / NaN step, zero max_steps",
    initial_state_non_finite => "initial state not finite",
    parse_errors => "expression: unparsable, with line and column",
    unknown_function => "expression: unknown function",
    unknown_symbol => "expression: unknown symbol (evaluation and systems)",
    exact_division_by_zero => "expression: exact division by zero",
    domain_errors => "expression: domain error at the point (1/x at 0, ln, sqrt)",
    system_file_toml => "system file: TOML syntax error, empty file, binary garbage",
    system_file_keys => "system file: unknown or missing key",
    system_file_f_rows => "system file: wrong number of rows in f",
    system_file_g_shape => "system file: wrong number of rows or columns in g",
    system_file_state_as_param => "system file: a state used as a parameter",
    system_file_duplicate => "system file: duplicate names",
    system_file_non_finite_param => "system file: non-finite parameter value",
    system_file_invalid_name => "system file: invalid or reserved name",
    system_file_expression_position => "system file: expression error at its line and column",
    system_file_input_in_f => "system file: input inside f (not control-affine)",
    control_affine_new => "control-affine system built in code: shape, names, parameters",
    unreachable_target => "target outside the arm's reach",
    rmrc_singular_start => "RMRC start on the singular configuration q2 = 0 (J^-1)",
    rmrc_near_singular_start => "RMRC start near the singularity, q2 = 1e-9: detected, not NaN",
    rmrc_singular_target => "RMRC target on the workspace boundary (J_d singular for J_d^-1)",
    rmrc_parameters => "RMRC gain and method parameters",
    jacobian_inverse_singular => "Jacobian inverse at a singular configuration",
    relative_degree_undefined_at_point => "relative degree not defined at the given point (ball and beam, origin)",
    no_relative_degree => "relative degree not defined at all (input never reaches the output)",
    relative_degree_below_n => "relative degree below n for full-state linearization",
    not_involutive => "non-involutive distribution: a NotLinearizable verdict with a witness",
    singular_set_in_region => "a region crossing the singular set: a verdict that names the failing points",
    beta_at_singular_point => "beta and alpha where L_g L_f^(n-1) h = 0",
    closed_loop_at_singular_point => "closed loop started where L_g L_f^(n-1) h = 0",
    newton_outside_image => "T^-1 of a point outside the image of T (Newton)",
    finite_escape => "finite escape time, x' = a x^2",
    step_size_too_small => "integrator cannot meet its tolerance: StepSizeTooSmall",
    max_steps => "integrator step limit: MaxSteps",
    invalid_boxes => "invalid region or search box",
    bad_poles => "pole placement: non-finite, unpaired complex, wrong count",
    controller_parameters => "controller gains and periods",
    compile_non_finite_param => "compiling the tuple with a non-finite parameter",
    rank_tolerance_invalid => "rank tolerance: negative, zero, >= 1, infinite or NaN rtol",
    newton_and_round_trip_tolerance => "Newton options and round-trip tolerance: NaN, negative or zero tol, zero iterations",
    non_finite_constants => "expression: float constant folding that overflows or underflows",
}

/// Prints the description of the case whose check is unwinding (a panic inside a library call
/// included), beside the test's name that the harness reports.
struct OnFailure(&'static str);

impl Drop for OnFailure {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("bad-input case failed: {}", self.0);
        }
    }
}

/// The number of kinds in the catalogue (kept by hand so that a deleted case is noticed).
const EXPECTED_KINDS: usize = 51;

#[test]
fn catalogue_has_every_kind_once() {
    let mut names: Vec<&str> = CASES.iter().map(|c| c.0).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), CASES.len(), "case descriptions must be unique");
    assert_eq!(
        CASES.len(),
        EXPECTED_KINDS,
        "update EXPECTED_KINDS with the catalogue"
    );
}

// ---------------------------------------------------------------- helpers

/// `msg` contains every one of `parts`.
#[track_caller]
fn names(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} does not name {p:?}");
    }
}

/// A closure replacing the `k`-th value it sees by `bad` (for `Params::map`).
fn replace_nth(k: usize, bad: f64) -> impl FnMut(f64) -> f64 {
    let mut i = 0;
    move |v| {
        let r = if i == k { bad } else { v };
        i += 1;
        r
    }
}

/// The bad values for a parameter: non-finite always; `0` and `-1` if it must be `> 0`;
/// `-1` if it must be `>= 0`.
fn bad_values(name: &str, positive: &[&str], nonnegative: &[&str]) -> Vec<f64> {
    let mut v = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    if positive.contains(&name) {
        v.extend([0.0, -1.0]);
    } else if nonnegative.contains(&name) {
        v.push(-1.0);
    } else {
        panic!("test table: {name} has no rule");
    }
    v
}

/// Asserts an `InvalidParameter` naming `name` and `value`.
#[track_caller]
fn invalid_parameter<T: std::fmt::Debug>(r: Result<T, PlantError>, name: &str, value: f64) {
    let e = r.expect_err("a bad parameter must be rejected");
    assert!(
        matches!(&e, PlantError::InvalidParameter { name: n, value: v, .. }
            if *n == name && (v.to_bits() == value.to_bits())),
        "{e:?}"
    );
    names(
        &e.to_string(),
        &[&format!("`{name}`"), &format!("{value}"), "expected"],
    );
}

fn decay(_t: f64, y: &Vector1<f64>) -> Vector1<f64> {
    -y
}

fn sys_of(text: &str) -> ControlAffine {
    parse_system(text, "test.toml").unwrap_or_else(|e| panic!("fixture does not load: {e}"))
}

/// The system-file error of `text`: (line, column, problem, message).
#[track_caller]
fn sf_err(text: &str) -> (usize, usize, SystemFileProblem, String) {
    match parse_system(text, "bad.toml") {
        Err(e @ PlantError::SystemFile { .. }) => {
            let msg = e.to_string();
            let PlantError::SystemFile {
                origin,
                line,
                column,
                problem,
            } = e
            else {
                unreachable!()
            };
            assert_eq!(origin, "bad.toml");
            assert!(msg.starts_with(&format!("bad.toml:{line}:{column}: ")), "{msg}");
            (line, column, problem, msg)
        }
        Err(e) => panic!("expected a SystemFile error, got {e:?}"),
        Ok(_) => panic!("malformed system file accepted:\n{text}"),
    }
}

/// 1-based (line, column) of the first occurrence of `needle` in `text` (columns in chars).
fn position(text: &str, needle: &str) -> (usize, usize) {
    for (i, l) in text.lines().enumerate() {
        if let Some(b) = l.find(needle) {
            return (i + 1, l[..b].chars().count() + 1);
        }
    }
    panic!("{needle:?} not in the text")
}

const BALL_AND_BEAM: &str = include_str!("../systems/ball_and_beam.toml");
const KHALIL: &str = include_str!("../systems/khalil_13_1.toml");

/// `x1' = x2^3, x2' = u`, `y = x1`: relative degree 2 with `L_g L_f h = 3 x2^2`, zero on `x2 = 0`.
const CUBIC: &str = r#"
name = "cubic"
states = ["x1", "x2"]
inputs = ["u"]
output = "x1"
[dynamics]
f = ["x2^3", "0"]
g = ["0", "1"]
"#;

// ---------------------------------------------------------------- plants

fn flexible_joint_params() {
    let pos = ["J1", "J2", "K", "N", "m"];
    let nonneg = ["F1", "F2", "g", "d"];
    for (k, name) in FlexibleJointParams::<f64>::NAMES.iter().enumerate() {
        for bad in bad_values(name, &pos, &nonneg) {
            let p = FlexibleJointParams::default().map(replace_nth(k, bad));
            invalid_parameter(FlexibleJoint::new(p), name, bad);
        }
    }
}

fn pendulum_params() {
    for (k, name) in PendulumParams::<f64>::NAMES.iter().enumerate() {
        for bad in bad_values(name, &["m", "l"], &["g", "b"]) {
            let p = PendulumParams::default().map(replace_nth(k, bad));
            invalid_parameter(Pendulum::new(p), name, bad);
        }
    }
}

fn two_link_params() {
    let pos = ["l1", "l2", "m1", "m2", "I1", "I2"];
    let nonneg = ["lc1", "lc2", "d1", "d2", "g"];
    for (k, name) in TwoLinkParams::<f64>::NAMES.iter().enumerate() {
        for bad in bad_values(name, &pos, &nonneg) {
            let p = TwoLinkParams::default().map(replace_nth(k, bad));
            invalid_parameter(TwoLinkArm::new(p), name, bad);
        }
    }
    invalid_parameter(TwoLinkArm::with_lengths(1.0, -0.5), "l2", -0.5);
}

fn quadratic_params() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        invalid_parameter(Quadratic::new(bad), "a", bad);
    }
}

// ---------------------------------------------------------------- time spans, tolerances

fn tspan_too_short() {
    let y0 = Vector1::new(1.0);
    for (ts, len) in [(&[][..], 0), (&[0.0][..], 1)] {
        let e = DormandPrince45::ode45()
            .solve_at(&mut decay, ts, &y0)
            .unwrap_err();
        assert!(
            matches!(e, OdeError::TspanTooShort { len: l } if l == len),
            "{e:?}"
        );
        names(&e.to_string(), &[&format!("{len} points")]);
    }
    // through a controller: an empty tspan for RMRC
    let e = rmrc_run(
        &TwoLinkArm::default(),
        RmrcMethod::JacobianInverse,
        &Vector2::new(0.0, FRAC_PI_2),
        &Vector2::new(0.0, 1.0),
        1.0,
        &[],
        &DormandPrince45::ode45(),
    )
    .unwrap_err();
    assert!(
        matches!(e, ControlError::Ode(OdeError::TspanTooShort { len: 0 })),
        "{e:?}"
    );
}

fn tspan_non_monotone() {
    let y0 = Vector1::new(1.0);
    let e = DormandPrince45::ode45()
        .solve_at(&mut decay, &[0.0, 0.5, 0.4, 1.0], &y0)
        .unwrap_err();
    assert!(
        matches!(e, OdeError::InvalidOutputTime { index: 2, value, .. } if value == 0.4),
        "{e:?}"
    );
    names(&e.to_string(), &["[2] = 0.4", "monotone"]);
    // a repeated time is not strictly monotone either
    let e = Dop853::default()
        .solve_at(&mut decay, &[0.0, 0.5, 0.5, 1.0], &y0)
        .unwrap_err();
    assert!(matches!(e, OdeError::InvalidOutputTime { index: 2, .. }), "{e:?}");
}

fn tspan_reversed() {
    // MATLAB's 1:0.1:0 is empty; using it is an error, not a silent no-op
    let ts = colon(1.0, 0.1, 0.0).unwrap();
    assert!(ts.is_empty());
    let e = Rk4::new(0.1)
        .solve_at(&mut decay, &ts, &Vector1::new(1.0))
        .unwrap_err();
    assert!(matches!(e, OdeError::TspanTooShort { len: 0 }), "{e:?}");
    // the sampled loop runs forward only
    let e = sample_instants(2.0, 0.0, 0.1).unwrap_err();
    assert!(
        matches!(&e, ControlError::InvalidParameter { name, value, .. } if name == "t_end" && *value == 0.0),
        "{e:?}"
    );
    names(&e.to_string(), &["t_end = 0", "> t0 = 2"]);
    let plant = |_t: f64, _x: &Vector1<f64>, u: &Vector1<f64>| *u;
    let law = |_t: f64, x: &Vector1<f64>| -x;
    let e = simulate_sampled(
        &Rk4::new(0.05),
        &plant,
        &law,
        &Vector1::new(1.0),
        &[1.0, 0.5, 0.0],
        0.1,
    )
    .unwrap_err();
    assert!(
        matches!(&e, ControlError::InvalidParameter { name, .. } if name == "t_end"),
        "{e:?}"
    );
}

fn span_degenerate() {
    let y0 = Vector1::new(1.0);
    let e = DormandPrince45::ode45()
        .solve(&mut decay, 1.0, &y0, 1.0)
        .unwrap_err();
    assert_eq!(e, OdeError::InvalidSpan { t0: 1.0, t_end: 1.0 });
    names(&e.to_string(), &["t0 = 1", "t_end = 1"]);
    for t_end in [f64::NAN, f64::INFINITY] {
        let e = Dop853::default().solve(&mut decay, 0.0, &y0, t_end).unwrap_err();
        assert!(matches!(e, OdeError::InvalidSpan { .. }), "{e:?}");
        names(&e.to_string(), &[&format!("t_end = {t_end}")]);
    }
}

fn tolerances() {
    let y0 = Vector1::new(1.0);
    for (rtol, atol, name, value) in [
        (-1e-3, 1e-6, "rtol", -1e-3),
        (0.0, 1e-6, "rtol", 0.0),
        (f64::NAN, 1e-6, "rtol", f64::NAN),
        (1e-3, 0.0, "atol", 0.0),
        (1e-3, -1.0, "atol", -1.0),
        (1e-3, f64::INFINITY, "atol", f64::INFINITY),
    ] {
        let errs = [
            DormandPrince45::new(rtol, atol)
                .solve(&mut decay, 0.0, &y0, 1.0)
                .unwrap_err(),
            Dop853::new(rtol, atol)
                .solve(&mut decay, 0.0, &y0, 1.0)
                .unwrap_err(),
            DormandPrince45::ode45()
                .with_rtol(rtol)
                .with_atol(atol)
                .solve(&mut decay, 0.0, &y0, 1.0)
                .unwrap_err(),
        ];
        for e in errs {
            assert!(
                matches!(e, OdeError::InvalidTolerance { name: n, value: v, .. }
                    if n == name && v.to_bits() == value.to_bits()),
                "{e:?}"
            );
            names(&e.to_string(), &[name, &format!("{value}"), "> 0"]);
        }
    }
    // the escape detector's bound is a tolerance too
    for bound in [0.0, -1.0, f64::NAN] {
        let e = open_loop(
            &Quadratic::default(),
            1.0,
            2.0,
            &EscapeOptions {
                bound,
                ..EscapeOptions::default()
            },
        )
        .unwrap_err();
        assert!(
            matches!(&e, ControlError::InvalidParameter { name, .. } if name == "escape bound"),
            "{e:?}"
        );
    }
}

fn step_options() {
    let y0 = Vector1::new(1.0);
    for dt in [0.0, -0.1, f64::NAN] {
        let e = Rk4::new(dt).solve(&mut decay, 0.0, &y0, 1.0).unwrap_err();
        assert!(matches!(e, OdeError::InvalidStep { name: "dt", .. }), "{e:?}");
        names(&e.to_string(), &["dt", &format!("{dt}")]);
    }
    let e = DormandPrince45::default()
        .with_max_step(-1.0)
        .solve(&mut decay, 0.0, &y0, 1.0)
        .unwrap_err();
    assert!(
        matches!(e, OdeError::InvalidStep { name: "max_step", .. }),
        "{e:?}"
    );
    let e = Dop853::default()
        .with_initial_step(f64::NAN)
        .solve(&mut decay, 0.0, &y0, 1.0)
        .unwrap_err();
    assert!(
        matches!(
            e,
            OdeError::InvalidStep {
                name: "initial_step",
                ..
            }
        ),
        "{e:?}"
    );
    let e = DormandPrince45::default()
        .with_max_steps(0)
        .solve(&mut decay, 0.0, &y0, 1.0)
        .unwrap_err();
    assert_eq!(e, OdeError::ZeroMaxSteps);
    names(&e.to_string(), &["max_steps = 0"]);
}

fn initial_state_non_finite() {
    let e = DormandPrince45::ode45()
        .solve_at(&mut decay, &[0.0, 1.0], &Vector1::new(f64::NAN))
        .unwrap_err();
    assert!(
        matches!(e, OdeError::NonFiniteInitialState { index: 0, .. }),
        "{e:?}"
    );
    names(&e.to_string(), &["y0[0] = NaN"]);
    let e = rmrc_run(
        &TwoLinkArm::default(),
        RmrcMethod::JacobianInverse,
        &Vector2::new(0.0, f64::INFINITY),
        &Vector2::new(0.0, 1.0),
        1.0,
        &[0.0, 1.0],
        &DormandPrince45::ode45(),
    )
    .unwrap_err();
    assert!(
        matches!(&e, ControlError::InvalidParameter { name, .. } if name == "q0[1]"),
        "{e:?}"
    );
    names(&e.to_string(), &["q0[1] = inf"]);
}

// ---------------------------------------------------------------- expressions

fn parse_errors() {
    for (src, line, column, token) in [
        ("x + * y", 1, 5, "*"),
        ("x +\n  * y", 2, 3, "*"),
        ("sin(x", 1, 6, "end of input"),
        ("", 1, 1, "end of input"),
        ("(a + b))", 1, 8, ")"),
        ("2 3", 1, 3, "3"),
    ] {
        let e = parse(src).unwrap_err();
        assert!(
            matches!(&e, SymError::ParseError { line: l, column: c, token: t, .. }
                if *l == line && *c == column && t.contains(token)),
            "{src:?}: {e:?}"
        );
        names(&e.to_string(), &[&format!("line {line}, column {column}"), token]);
    }
    // a character outside the grammar, not a panic on a multi-byte code point
    let e = parse("x + µ").unwrap_err();
    assert!(
        matches!(
            e,
            SymError::ParseError {
                line: 1,
                column: 5,
                ..
            }
        ),
        "{e:?}"
    );
    // nesting beyond the parser's limit is an error, not a stack overflow
    let deep = format!("{}x{}", "(".repeat(100_000), ")".repeat(100_000));
    assert!(matches!(parse(&deep), Err(SymError::ParseError { .. })));
}

fn unknown_function() {
    let e = parse("1 + foo(x)").unwrap_err();
    assert!(
        matches!(&e, SymError::UnknownFunction { name, line: 1, column: 5 } if name == "foo"),
        "{e:?}"
    );
    names(&e.to_string(), &["`foo`", "line 1, column 5", "sin"]);
    let text = KHALIL.replace("a*sin(x2)", "a*sinh(x2)");
    let (line, column, problem, msg) = sf_err(&text);
    assert!(
        matches!(&problem, SystemFileProblem::UnknownFunction { name } if name == "sinh"),
        "{problem:?}"
    );
    assert_eq!((line, column), position(&text, "sinh"));
    names(&msg, &["`sinh`"]);
}

fn unknown_symbol() {
    let e = parse("x + y")
        .unwrap()
        .eval(&HashMap::from([(Symbol::new("x"), 1.0)]))
        .unwrap_err();
    assert!(
        matches!(&e, SymError::UnboundSymbol { name } if name == "y"),
        "{e:?}"
    );
    names(&e.to_string(), &["`y`"]);
    let text = KHALIL.replace("\"-x1^2\"", "\"-x1^2 + Q\"");
    let (line, column, problem, msg) = sf_err(&text);
    assert!(
        matches!(&problem, SystemFileProblem::UnknownSymbol { name, field, .. }
            if name == "Q" && field == "dynamics.f[1]"),
        "{problem:?}"
    );
    assert_eq!((line, column), position(&text, "Q\""));
    names(&msg, &["`Q`", "dynamics.f[1]", "x1, x2, a"]);
    // an output using an unknown name
    let text = KHALIL.replace("output      = \"x1\"", "output      = \"x3\"");
    let (_, _, problem, msg) = sf_err(&text);
    assert!(
        matches!(&problem, SystemFileProblem::UnknownSymbol { name, .. } if name == "x3"),
        "{problem:?}"
    );
    names(&msg, &["`x3`"]);
}

fn exact_division_by_zero() {
    let e = parse("x/(2 - 2)").unwrap_err();
    assert!(matches!(e, SymError::DivisionByZero { .. }), "{e:?}");
    names(&e.to_string(), &["division by zero"]);
    let e = Expr::sym("x").checked_div(&Expr::zero()).unwrap_err();
    assert!(matches!(e, SymError::DivisionByZero { .. }), "{e:?}");
    let text = KHALIL.replace("\"-x1^2\"", "\"-x1^2/0\"");
    let (_, _, problem, msg) = sf_err(&text);
    assert!(
        matches!(problem, SystemFileProblem::InvalidExpression { .. }),
        "{problem:?}"
    );
    names(&msg, &["-x1^2/0"]);
}

fn domain_errors() {
    let at = |v: f64| HashMap::from([(Symbol::new("x"), v)]);
    for (src, x) in [
        ("1/x", 0.0),
        ("ln(x)", -1.0),
        ("ln(x)", 0.0),
        ("sqrt(x)", -4.0),
        ("x^(-2)", 0.0),
    ] {
        let e = parse(src).unwrap().eval(&at(x)).unwrap_err();
        assert!(matches!(e, SymError::DomainError { .. }), "{src} at {x}: {e:?}");
        names(&e.to_string(), &["undefined at this point"]);
    }
    let e = parse("1/x").unwrap().eval(&at(0.0)).unwrap_err();
    names(&e.to_string(), &["x"]);
}

// ---------------------------------------------------------------- system files

fn system_file_toml() {
    for text in [
        "name = \"x\"\nstates = [\"x\"\n",                       // unclosed array
        "",                                                      // empty file: missing keys
        "\u{0}\u{1}\u{fffd}\u{7f}garbage\u{0}\n",                // binary garbage
        "name = 1\nstates = [\"x\"]\n[dynamics]\nf = [\"x\"]\n", // wrong type
    ] {
        let (line, column, problem, _msg) = sf_err(text);
        assert!(
            matches!(problem, SystemFileProblem::Toml { .. }),
            "{text:?}: {problem:?}"
        );
        assert!(line >= 1 && column >= 1);
    }
    let (line, _, _, _) = sf_err("name = \"x\"\nstates = [\"x\"\n");
    assert!(line >= 2, "the syntax error is on line 2 or at the end");
    let (line, _, _, msg) = sf_err("name = 1\nstates = [\"x\"]\n[dynamics]\nf = [\"x\"]\n");
    assert_eq!(line, 1);
    names(&msg, &["string"]);
}

fn system_file_keys() {
    let text = KHALIL.replace("output ", "ouput ");
    let (line, column, problem, msg) = sf_err(&text);
    assert!(matches!(problem, SystemFileProblem::Toml { .. }), "{problem:?}");
    assert_eq!((line, column), position(&text, "ouput"));
    names(&msg, &["`ouput`", "`output`"]);
    let (_, _, problem, msg) = sf_err("name = \"x\"\nstates = [\"x\"]\n");
    assert!(matches!(problem, SystemFileProblem::Toml { .. }), "{problem:?}");
    names(&msg, &["dynamics"]);
}

fn system_file_f_rows() {
    let text = KHALIL.replace("f = [\"a*sin(x2)\", \"-x1^2\"]", "f = [\"a*sin(x2)\"]");
    let (line, _, problem, msg) = sf_err(&text);
    assert!(
        matches!(&problem, SystemFileProblem::WrongLength { field, got: 1, .. } if field == "dynamics.f"),
        "{problem:?}"
    );
    assert_eq!(line, position(&text, "f = [").0);
    names(&msg, &["dynamics.f has 1 entry", "expected 2"]);
    let text = KHALIL.replace(
        "f = [\"a*sin(x2)\", \"-x1^2\"]",
        "f = [\"a*sin(x2)\", \"-x1^2\", \"x1\"]",
    );
    let (_, _, problem, _) = sf_err(&text);
    assert!(
        matches!(problem, SystemFileProblem::WrongLength { got: 3, .. }),
        "{problem:?}"
    );
}

fn system_file_g_shape() {
    // a column of the wrong length
    let text = KHALIL.replace("g = [\"0\", \"1\"]", "g = [\"0\", \"1\", \"0\"]");
    let (line, _, problem, msg) = sf_err(&text);
    assert!(
        matches!(&problem, SystemFileProblem::WrongLength { field, got: 3, .. } if field.starts_with("dynamics.g")),
        "{problem:?}"
    );
    assert_eq!(line, position(&text, "g = [").0);
    names(&msg, &["dynamics.g", "3 entries"]);
    // two inputs, one column
    let text = KHALIL
        .replace("inputs      = [\"u\"]", "inputs      = [\"u\", \"v\"]")
        .replace("g = [\"0\", \"1\"]", "g = [[\"0\", \"1\"]]");
    let (_, _, problem, msg) = sf_err(&text);
    assert!(
        matches!(&problem, SystemFileProblem::WrongLength { field, got: 1, .. } if field == "dynamics.g"),
        "{problem:?}"
    );
    names(&msg, &["dynamics.g has 1 entry"]);
    // a flat list for two inputs
    let text = KHALIL.replace("inputs      = [\"u\"]", "inputs      = [\"u\", \"v\"]");
    let (_, _, problem, _) = sf_err(&text);
    assert!(
        matches!(problem, SystemFileProblem::GShape { inputs: 2, .. }),
        "{problem:?}"
    );
}

fn system_file_state_as_param() {
    let text = KHALIL.replace("a = 1.0", "a = 1.0\nx2 = 3.0");
    let (line, _, problem, msg) = sf_err(&text);
    assert!(
        matches!(&problem, SystemFileProblem::StateAsParameter { name, kind: "state" } if name == "x2"),
        "{problem:?}"
    );
    assert_eq!(line, position(&text, "x2 = 3.0").0);
    names(&msg, &["`x2`", "state"]);
    let text = KHALIL.replace("a = 1.0", "a = 1.0\nu = 3.0");
    let (_, _, problem, _) = sf_err(&text);
    assert!(
        matches!(problem, SystemFileProblem::StateAsParameter { kind: "input", .. }),
        "{problem:?}"
    );
}

fn system_file_duplicate() {
    let text = KHALIL.replace("states      = [\"x1\", \"x2\"]", "states      = [\"x1\", \"x1\"]");
    let (line, column, problem, msg) = sf_err(&text);
    assert!(
        matches!(&problem, SystemFileProblem::DuplicateName { name } if name == "x1"),
        "{problem:?}"
    );
    let (l, c) = position(&text, "\"x1\"]");
    assert_eq!((line, column), (l, c), "points at the second x1");
    names(&msg, &["`x1`", "more than once"]);
    let text = KHALIL.replace("inputs      = [\"u\"]", "inputs      = [\"x2\"]");
    let (_, _, problem, _) = sf_err(&text);
    assert!(
        matches!(&problem, SystemFileProblem::DuplicateName { name } if name == "x2"),
        "{problem:?}"
    );
}

fn system_file_non_finite_param() {
    for v in ["nan", "inf", "-inf", "\"ten\""] {
        let text = KHALIL.replace("a = 1.0", &format!("a = {v}"));
        let (line, _, problem, msg) = sf_err(&text);
        assert!(
            matches!(&problem, SystemFileProblem::InvalidParameterValue { name, .. } if name == "a"),
            "{v}: {problem:?}"
        );
        assert_eq!(line, position(&text, "a = ").0);
        names(&msg, &["parameter `a`", "finite"]);
    }
}

fn system_file_invalid_name() {
    for bad in ["2x", "pi", "sin", "x-1", ""] {
        let text = KHALIL.replace(
            "states      = [\"x1\", \"x2\"]",
            &format!("states      = [\"x1\", \"{bad}\"]"),
        );
        let (_, _, problem, msg) = sf_err(&text);
        assert!(
            matches!(&problem, SystemFileProblem::InvalidName { name } if name == bad),
            "{bad:?}: {problem:?}"
        );
        names(&msg, &[&format!("`{bad}`"), "identifier"]);
    }
}

fn system_file_expression_position() {
    // the parse error's position inside the string, carried over to the file
    let text = KHALIL.replace("\"-x1^2\"", "\"-x1^^2\"");
    let (line, column, problem, msg) = sf_err(&text);
    assert!(
        matches!(&problem, SystemFileProblem::Expression { token, .. } if token == "^"),
        "{problem:?}"
    );
    let (l, c) = position(&text, "^^");
    assert_eq!((line, column), (l, c + 1), "at the second ^");
    names(&msg, &["`^`"]);
    // in a multi-line string: the line inside the string counts
    let text = KHALIL.replace("\"-x1^2\"", "\"\"\"\n-x1^2 +\n   )\"\"\"");
    let (line, column, problem, _) = sf_err(&text);
    assert!(
        matches!(&problem, SystemFileProblem::Expression { token, .. } if token == ")"),
        "{problem:?}"
    );
    assert_eq!(
        (line, column),
        position(&text, "   )").0.checked_add(0).map(|l| (l, 4)).unwrap()
    );
}

fn system_file_input_in_f() {
    let text = KHALIL.replace("\"-x1^2\"", "\"-x1^2*u\"");
    let (line, _, problem, msg) = sf_err(&text);
    assert!(
        matches!(&problem, SystemFileProblem::InputInExpression { name, field } if name == "u" && field == "dynamics.f[1]"),
        "{problem:?}"
    );
    assert_eq!(line, position(&text, "-x1^2*u").0);
    names(&msg, &["input `u`", "dynamics.f[1]", "control-affine"]);
}

fn control_affine_new() {
    let s = |n: &str| Symbol::new(n);
    let e = |t: &str| parse(t).unwrap();
    let build =
        |f: Vec<Expr>, g: Vec<Vec<Expr>>, params: BTreeMap<Symbol, Option<f64>>, states: Vec<Symbol>| {
            ControlAffine::new("t", states, vec![s("u")], f, g, vec![], params)
        };
    let two = || vec![s("x1"), s("x2")];
    let g = || vec![vec![e("0"), e("1")]];
    let err = build(vec![e("x2")], g(), BTreeMap::new(), two()).unwrap_err();
    assert!(
        matches!(&err, LieError::Shape { what, got: 1, .. } if what == "f"),
        "{err:?}"
    );
    names(&err.to_string(), &["f", "2 rows", "got 1"]);
    let err = build(vec![e("x2"), e("0")], vec![vec![e("1")]], BTreeMap::new(), two()).unwrap_err();
    assert!(
        matches!(&err, LieError::Shape { what, got: 1, .. } if what == "g[0]"),
        "{err:?}"
    );
    let err = build(
        vec![e("x2"), e("0")],
        g(),
        BTreeMap::new(),
        vec![s("x1"), s("x1")],
    )
    .unwrap_err();
    assert!(
        matches!(&err, LieError::DuplicateName { name } if name == "x1"),
        "{err:?}"
    );
    let err = build(vec![e("x2 + k"), e("0")], g(), BTreeMap::new(), two()).unwrap_err();
    assert!(
        matches!(&err, LieError::UnknownSymbol { name, .. } if name == "k"),
        "{err:?}"
    );
    names(&err.to_string(), &["`k`"]);
    let err = build(vec![e("x2 * u"), e("0")], g(), BTreeMap::new(), two()).unwrap_err();
    assert!(
        matches!(&err, LieError::InputInField { name, .. } if name == "u"),
        "{err:?}"
    );
    let p = BTreeMap::from([(s("k"), Some(f64::NAN))]);
    let err = build(vec![e("x2 + k"), e("0")], g(), p, two()).unwrap_err();
    assert!(
        matches!(&err, LieError::NonFiniteParameter { name, .. } if name == "k"),
        "{err:?}"
    );
    names(&err.to_string(), &["`k`", "NaN"]);
    let p = BTreeMap::from([(s("x1"), Some(1.0))]);
    let err = build(vec![e("x2"), e("0")], g(), p, two()).unwrap_err();
    assert!(
        matches!(&err, LieError::DuplicateName { name } if name == "x1"),
        "state as parameter: {err:?}"
    );
}

// ---------------------------------------------------------------- arms and RMRC

fn unreachable_target() {
    let arm = TwoLinkArm::default();
    let e = rmrc_run(
        &arm,
        RmrcMethod::JacobianInverse,
        &Vector2::new(0.0, FRAC_PI_2),
        &Vector2::new(3.0, 0.0),
        1.0,
        &[0.0, 1.0],
        &DormandPrince45::ode45(),
    )
    .unwrap_err();
    assert!(
        matches!(&e, ControlError::Plant(PlantError::Unreachable { target, min, max })
            if *target == [3.0, 0.0] && *min == 0.0 && *max == 2.0),
        "{e:?}"
    );
    names(&e.to_string(), &["target (3, 0)", "|r| = 3", "0 <= |r| <= 2"]);
    // inside the inner radius of an arm with unequal links
    let arm = TwoLinkArm::with_lengths(1.0, 0.5).unwrap();
    let e = arm.ik(&Vector2::new(0.1, 0.0)).unwrap_err();
    assert!(
        matches!(
            e,
            PlantError::Unreachable {
                min: 0.5,
                max: 1.5,
                ..
            }
        ),
        "{e:?}"
    );
    let e = arm.ik(&Vector2::new(f64::NAN, 0.0)).unwrap_err();
    assert!(
        matches!(e, PlantError::NonFinite { what: "target x", .. }),
        "{e:?}"
    );
}

fn rmrc_singular_start() {
    let e = rmrc_run(
        &TwoLinkArm::default(),
        RmrcMethod::JacobianInverse,
        &Vector2::new(0.0, 0.0),
        &Vector2::new(0.0, 1.0),
        1.0,
        &colon(0.0, 0.1, 20.0).unwrap(),
        &DormandPrince45::ode45(),
    )
    .unwrap_err();
    assert!(
        matches!(&e, ControlError::SingularJacobian { q, t, sigma_min, matrix: "J(q)", .. }
            if *q == [0.0, 0.0] && *t == 0.0 && *sigma_min == 0.0),
        "{e:?}"
    );
    names(&e.to_string(), &["J(q) is singular", "t = 0", "q = (0, 0)"]);
}

fn rmrc_near_singular_start() {
    let arm = TwoLinkArm::default();
    for q2 in [1e-9, -1e-9, 1e-12] {
        let e = rmrc_run(
            &arm,
            RmrcMethod::JacobianInverse,
            &Vector2::new(0.3, q2),
            &Vector2::new(0.0, 1.0),
            1.0,
            &colon(0.0, 0.1, 20.0).unwrap(),
            &DormandPrince45::ode45(),
        )
        .unwrap_err();
        let ControlError::SingularJacobian {
            q,
            t,
            sigma_min,
            threshold,
            ..
        } = e
        else {
            panic!("q2 = {q2}: expected SingularJacobian, got {e:?}")
        };
        // detected from the smallest singular value, before anything blows up
        assert!(
            sigma_min.is_finite() && sigma_min > 0.0 && sigma_min < threshold,
            "{sigma_min}"
        );
        assert_eq!(t, 0.0);
        assert!(q[1].abs() <= 1e-9, "{q:?}");
        // sigma_min ~ l1 l2 |sin q2| / sigma_max: a few times 1e-9 / 2
        assert!(
            (sigma_min / (q2.abs() / 2.0) - 1.0).abs() < 0.5,
            "{sigma_min} vs {q2}"
        );
    }
    // a start just outside the threshold runs and stays finite
    let run = rmrc_run(
        &arm,
        RmrcMethod::DampedLeastSquares { mu: 0.1 },
        &Vector2::new(0.3, 1e-9),
        &Vector2::new(0.0, 1.0),
        1.0,
        &colon(0.0, 0.1, 5.0).unwrap(),
        &DormandPrince45::ode45(),
    )
    .unwrap();
    assert!(run.q.iter().all(|q| q.iter().all(|v| v.is_finite())));
}

fn rmrc_singular_target() {
    let e = RmrcController::new(
        &TwoLinkArm::default(),
        RmrcMethod::ConstantJdInverse,
        &Vector2::new(0.0, FRAC_PI_2),
        &Vector2::new(2.0, 0.0),
        RmrcOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, ControlError::SingularTargetJacobian { .. }), "{e:?}");
    names(&e.to_string(), &["J_d", "singular", "inside the workspace"]);
}

fn rmrc_parameters() {
    let arm = TwoLinkArm::default();
    let new = |method, lambda: f64| {
        RmrcController::new(
            &arm,
            method,
            &Vector2::new(0.0, FRAC_PI_2),
            &Vector2::new(0.0, 1.0),
            RmrcOptions {
                lambda,
                ..RmrcOptions::default()
            },
        )
    };
    for lambda in [0.0, -1.0, f64::NAN] {
        let e = new(RmrcMethod::JacobianInverse, lambda).unwrap_err();
        assert!(
            matches!(&e, ControlError::InvalidParameter { name, .. } if name == "lambda"),
            "{e:?}"
        );
        names(&e.to_string(), &[&format!("lambda = {lambda}")]);
    }
    let e = new(RmrcMethod::DampedLeastSquares { mu: -0.1 }, 1.0).unwrap_err();
    assert!(
        matches!(&e, ControlError::InvalidParameter { name, .. } if name.contains("mu")),
        "{e:?}"
    );
    let e = new(RmrcMethod::SvdThreshold { sigma_min: f64::NAN }, 1.0).unwrap_err();
    assert!(
        matches!(&e, ControlError::InvalidParameter { name, .. } if name.contains("sigma_min")),
        "{e:?}"
    );
}

fn jacobian_inverse_singular() {
    let arm = TwoLinkArm::default();
    for q in [Vector2::new(0.4, 0.0), Vector2::new(0.4, std::f64::consts::PI)] {
        let e = arm.jacobian_inverse(&q).unwrap_err();
        assert!(matches!(e, PlantError::Singular { .. }), "{e:?}");
        names(&e.to_string(), &["singular at q = (0.4,", "tolerance"]);
    }
}

// ---------------------------------------------------------------- Lie-algebra verdicts

fn relative_degree_undefined_at_point() {
    let sys = sys_of(BALL_AND_BEAM);
    let origin = vec![0.0; 4];
    let near = vec![0.5, 0.0, 0.0, 0.5];
    let region = Region::cube(4, -1.0, 1.0)
        .unwrap()
        .with_grid(0)
        .with_random(0, 1)
        .with_points(vec![origin.clone(), near]);
    let rd = relative_degree(&sys, &sys.outputs()[0], Some(&region), RankTolerance::default()).unwrap();
    assert_eq!(rd.r, 3);
    assert!(rd.leading_depends_on_states);
    assert_eq!(rd.points, 2);
    assert_eq!(rd.undefined_count, 1);
    assert_eq!(rd.undefined_at, vec![origin], "undefined exactly at the origin");
}

fn no_relative_degree() {
    let text = r#"
name = "decoupled"
states = ["x1", "x2"]
inputs = ["u"]
output = "x1"
[dynamics]
f = ["-x1", "0"]
g = ["0", "1"]
"#;
    let sys = sys_of(text);
    let e = relative_degree(&sys, &sys.outputs()[0], None, RankTolerance::default()).unwrap_err();
    assert!(
        matches!(&e, LieError::NoRelativeDegree { output, n: 2, .. } if output == "x1"),
        "{e:?}"
    );
    names(&e.to_string(), &["`x1`", "no relative degree"]);
}

fn relative_degree_below_n() {
    let sys = sys_of(BALL_AND_BEAM);
    let e = FeedbackLinearization::new(&sys, &sys.outputs()[0]).unwrap_err();
    assert!(
        matches!(e, LieError::RelativeDegreeBelowN { r: 3, n: 4, .. }),
        "{e:?}"
    );
    names(&e.to_string(), &["relative degree 3", "n = 4"]);
}

fn not_involutive() {
    let sys = sys_of(BALL_AND_BEAM);
    let region = Region::cube(4, -1.0, 1.0)
        .unwrap()
        .with_grid(3)
        .with_random(16, 7);
    let report = check_linearizability(&sys, &region, RankTolerance::default()).unwrap();
    assert_eq!(report.verdict, Verdict::NotLinearizable, "{:?}", report.reasons);
    assert!(!report.involutivity.involutive);
    let (i, j, minor) = report.involutivity.witness.clone().expect("a witness minor");
    assert!(
        i < j && j < sys.n() - 1,
        "a bracket of two generators of Delta: ({i}, {j})"
    );
    assert!(!minor.is_exact_zero());
    assert!(!report.reasons.is_empty());
    assert!(
        report.involutivity.failing_count > 0,
        "sampled points where the bracket leaves Delta"
    );
    // every listed failure shows the rank going up
    for p in &report.involutivity.failing_points {
        assert!(p.augmented.rank > p.distribution.rank, "{p:?}");
    }
}

fn singular_set_in_region() {
    // Khalil 13.1: M = [g, ad_f g] has det = a cos x2, so rank M < 2 on x2 = +-pi/2; the
    // region's grid reaches both edges
    let sys = sys_of(KHALIL);
    let region = Region::new(vec![(-1.0, 1.0), (-FRAC_PI_2, FRAC_PI_2)])
        .unwrap()
        .with_random(0, 1);
    let report = check_linearizability(&sys, &region, RankTolerance::default()).unwrap();
    assert_eq!(
        report.verdict,
        Verdict::LinearizableAwayFromSingularSet,
        "{:?}",
        report.reasons
    );
    assert!(!report.failing_points.is_empty());
    for p in &report.failing_points {
        assert!(
            (p.x[1].abs() - FRAC_PI_2).abs() < 1e-12,
            "fails only on the edges: {p:?}"
        );
        assert!(
            matches!(p.reason, brunovsky::lie::FailReason::RankDeficient { rank: 1 }),
            "{p:?}"
        );
    }
    // the grid has 5 points per edge, all listed
    assert_eq!(report.failing_points.len(), 10);
    // strictly inside, every sampled point passes, and cos x2 >= cos 1.5 > 0 on the box is
    // certified by interval arithmetic (issue 16; a sample alone could not exclude the set)
    let inside = Region::new(vec![(-1.0, 1.0), (-1.5, 1.5)]).unwrap();
    let report = check_linearizability(&sys, &inside, RankTolerance::default()).unwrap();
    assert!(report.failing_points.is_empty(), "{:?}", report.failing_points);
    assert!(
        !report.singular_set_found && report.singular_set_excluded,
        "{:?}",
        report.reasons
    );
    assert_eq!(report.verdict, Verdict::Linearizable, "{:?}", report.reasons);
    assert_eq!(report.method.label(), "certified");
}

fn beta_at_singular_point() {
    let sys = sys_of(CUBIC);
    let lin = FeedbackLinearization::new(&sys, &sys.outputs()[0]).unwrap();
    let at = HashMap::from([(Symbol::new("x1"), 1.0), (Symbol::new("x2"), 0.0)]);
    let lg = lin.lg_lf.eval(&at).unwrap();
    assert_eq!(lg, 0.0, "L_g L_f h = 3 x2^2 vanishes at x2 = 0");
    let e = lin.beta.eval(&at).unwrap_err();
    assert!(matches!(e, SymError::DomainError { .. }), "beta: {e:?}");
    // alpha = -L_f^2 h / L_g L_f h is 0/0 there
    if !lin.alpha.is_exact_zero() {
        let e = lin.alpha.eval(&at).unwrap_err();
        assert!(matches!(e, SymError::DomainError { .. }), "alpha: {e:?}");
    }
    // away from it both are finite
    let at = HashMap::from([(Symbol::new("x1"), 1.0), (Symbol::new("x2"), 0.5)]);
    assert!(lin.beta.eval(&at).unwrap().is_finite());
}

fn closed_loop_at_singular_point() {
    let sys = sys_of(CUBIC);
    let ctrl =
        FeedbackLinearizingController::<2>::with_poles(&sys, &sys.outputs()[0], &[-1.0, -2.0]).unwrap();
    let x0 = nalgebra::Vector2::new(1.0, 0.0);
    let e = compare_with_linear_model(&sys, &ctrl, None, &x0, &[0.0, 1.0], &DormandPrince45::default())
        .unwrap_err();
    // u = alpha + beta v is infinite at x0: the integrator refuses the first step (it does not
    // return NaN rows); the message does not say that the control is the culprit (see report)
    assert!(
        matches!(e, ControlError::Ode(OdeError::NonFinite { t: 0.0 })),
        "{e:?}"
    );
    names(&e.to_string(), &["non-finite", "t = 0"]);
}

fn newton_outside_image() {
    // Khalil 13.1: T(x) = (x1, a sin x2) with a = 1 never reaches z2 = 2
    let sys = sys_of(KHALIL);
    let lin = FeedbackLinearization::new(&sys, &sys.outputs()[0]).unwrap();
    let e = lin
        .inverse_newton(&[0.0, 2.0], &[0.0, 0.0], &NewtonOptions::default())
        .unwrap_err();
    assert!(
        matches!(
            e,
            LieError::NewtonDidNotConverge { .. } | LieError::SingularJacobian { .. }
        ),
        "{e:?}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("z = [0.0, 2.0]") || msg.contains("singular"),
        "{msg}"
    );
    // non-finite targets and guesses are refused up front
    let e = lin
        .inverse_newton(&[0.0, f64::NAN], &[0.0, 0.0], &NewtonOptions::default())
        .unwrap_err();
    assert!(matches!(e, LieError::NonFinitePoint { index: 1, .. }), "{e:?}");
    let e = lin
        .inverse_newton(&[0.0], &[0.0, 0.0], &NewtonOptions::default())
        .unwrap_err();
    assert!(matches!(e, LieError::Shape { got: 1, .. }), "{e:?}");
}

// ---------------------------------------------------------------- integrator failures

fn finite_escape() {
    let e = open_loop(&Quadratic::new(1.0).unwrap(), 2.0, 5.0, &EscapeOptions::default()).unwrap_err();
    let ControlError::FiniteEscape {
        t_escape_estimate,
        t_last,
        ..
    } = e
    else {
        panic!("expected FiniteEscape, got {e:?}")
    };
    assert!(
        (t_escape_estimate - 0.5).abs() < 1e-6,
        "1/(a x0) = 0.5, got {t_escape_estimate}"
    );
    assert!(t_last <= 0.5 + 1e-9);
    names(&e.to_string(), &["finite escape", "x0 = [2.0]"]);
    // with no bound the integrator's own failure is turned into the same verdict
    let e = open_loop(
        &Quadratic::new(2.0).unwrap(),
        1.0,
        3.0,
        &EscapeOptions {
            bound: f64::INFINITY,
            ..EscapeOptions::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(e, ControlError::FiniteEscape { t_escape_estimate, .. } if (t_escape_estimate - 0.5).abs() < 1e-3),
        "{e:?}"
    );
    // the closed-form solution refuses times past the escape
    let e = Quadratic::new(2.0)
        .unwrap()
        .open_loop_solution(0.5, 1.5)
        .unwrap_err();
    assert!(
        matches!(e, PlantError::FiniteEscape { t_escape: 1.0, .. }),
        "{e:?}"
    );
    names(&e.to_string(), &["escapes to infinity at t = 1", "t = 1.5"]);
}

fn step_size_too_small() {
    // y' = y^2, y(0) = 1 blows up at t = 1: the tolerance cannot be met past it
    let mut f = |_t: f64, y: &Vector1<f64>| Vector1::new(y[0] * y[0]);
    let e = DormandPrince45::new(1e-8, 1e-10)
        .solve(&mut f, 0.0, &Vector1::new(1.0), 2.0)
        .unwrap_err();
    let OdeError::StepSizeTooSmall { t, h } = e else {
        panic!("expected StepSizeTooSmall, got {e:?}")
    };
    assert!((t - 1.0).abs() < 1e-3 && h < 1e-10, "t = {t}, h = {h}");
    names(&e.to_string(), &["cannot be met", &format!("t = {t}")]);
}

fn max_steps() {
    let e = DormandPrince45::new(1e-12, 1e-12)
        .with_max_steps(10)
        .solve(&mut decay, 0.0, &Vector1::new(1.0), 10.0)
        .unwrap_err();
    assert!(
        matches!(e, OdeError::MaxSteps { steps: 10, t } if t > 0.0 && t < 10.0),
        "{e:?}"
    );
    names(&e.to_string(), &["step limit of 10"]);
    let e = Dop853::default()
        .with_max_steps(3)
        .solve(&mut decay, 0.0, &Vector1::new(1.0), 100.0)
        .unwrap_err();
    assert!(matches!(e, OdeError::MaxSteps { steps: 3, .. }), "{e:?}");
}

// ---------------------------------------------------------------- boxes, poles, gains

fn invalid_boxes() {
    let e = Region::new(vec![(0.0, 1.0), (1.0, -1.0)]).unwrap_err();
    assert!(
        matches!(
            e,
            LieError::InvalidRegion {
                index: 1,
                lower: 1.0,
                upper: -1.0,
                ..
            }
        ),
        "{e:?}"
    );
    names(&e.to_string(), &["interval 1", "[1, -1]"]);
    let e = Region::new(vec![(f64::NEG_INFINITY, 1.0)]).unwrap_err();
    assert!(matches!(e, LieError::InvalidRegion { index: 0, .. }), "{e:?}");
    let e = SearchBox::new(vec![(-1.0, 1.0), (2.0, f64::NAN)]).unwrap_err();
    assert!(matches!(e, ControlError::InvalidBox { index: 1, .. }), "{e:?}");
    let e = SearchBox::new(vec![]).unwrap_err();
    assert!(matches!(e, ControlError::InvalidBox { .. }), "{e:?}");
    // a region with the wrong dimension for the system
    let sys = sys_of(KHALIL);
    let e = check_linearizability(
        &sys,
        &Region::cube(3, -1.0, 1.0).unwrap(),
        RankTolerance::default(),
    )
    .unwrap_err();
    assert!(matches!(e, LieError::Shape { got: 3, .. }), "{e:?}");
}

fn bad_poles() {
    let e = chain_gains(&[Complex64::new(-1.0, 0.0), Complex64::new(f64::NAN, 0.0)]).unwrap_err();
    assert!(matches!(e, ControlError::NonFinitePole { index: 1, .. }), "{e:?}");
    names(&e.to_string(), &["pole #1"]);
    let e = chain_gains(&[Complex64::new(-1.0, 2.0), Complex64::new(-1.0, 1.0)]).unwrap_err();
    assert!(
        matches!(e, ControlError::MissingConjugate { index: 0, .. }),
        "{e:?}"
    );
    names(&e.to_string(), &["conjugate"]);
    let sys = sys_of(KHALIL);
    let e = FeedbackLinearizingController::<2>::with_poles(&sys, &sys.outputs()[0], &[-1.0]).unwrap_err();
    assert!(matches!(e, ControlError::PoleCount { n: 2, got: 1 }), "{e:?}");
}

fn controller_parameters() {
    let reference = Constant {
        q: Vector2::new(0.1, 0.2),
    };
    for (k1, k2, bad) in [(-1.0, 2.0, "k1"), (4.0, f64::NAN, "k2"), (0.0, 1.0, "k1")] {
        let e = ComputedTorque::new(TwoLinkArm::default(), k1, k2, reference).unwrap_err();
        assert!(
            matches!(&e, ControlError::InvalidParameter { name, .. } if name == bad),
            "{e:?}"
        );
    }
    for period in [0.0, -0.1, f64::INFINITY] {
        let e = sample_instants(0.0, 1.0, period).unwrap_err();
        assert!(
            matches!(&e, ControlError::InvalidParameter { name, .. } if name == "sampling period"),
            "{e:?}"
        );
    }
}

fn compile_non_finite_param() {
    let sys = sys_of(KHALIL);
    let lin = FeedbackLinearization::new(&sys, &sys.outputs()[0]).unwrap();
    let e = lin
        .compile_with(&BTreeMap::from([(Symbol::new("a"), f64::INFINITY)]))
        .unwrap_err();
    assert!(
        matches!(&e, LieError::NonFiniteParameter { name, .. } if name == "a"),
        "{e:?}"
    );
    names(&e.to_string(), &["`a`", "inf"]);
    // a symbolic parameter left without a value
    let text = KHALIL.replace("a = 1.0", "a = \"symbolic\"");
    let sys = sys_of(&text);
    let lin = FeedbackLinearization::new(&sys, &sys.outputs()[0]).unwrap();
    let e = lin.compile().unwrap_err();
    assert!(
        matches!(&e, LieError::UnboundParameters { names: n, .. } if n == &["a".to_string()]),
        "{e:?}"
    );
}

// ---------------------------------------------------------------- tolerances of the Lie tools

/// Asserts an `InvalidTolerance` naming `name` and `value` (bit for bit, so NaN counts).
#[track_caller]
fn invalid_tolerance<T: std::fmt::Debug>(r: Result<T, LieError>, name: &str, value: f64) {
    let e = r.expect_err("an invalid tolerance must be rejected");
    assert!(
        matches!(&e, LieError::InvalidTolerance { name: n, value: v, .. }
            if n == name && v.to_bits() == value.to_bits()),
        "{e:?}"
    );
    names(&e.to_string(), &[name, &format!("{value}"), "must be"]);
}

fn rank_tolerance_invalid() {
    // rtol = -1 used to give rank 2 of a rank-1 matrix, NaN or rtol >= 1 rank 0
    let rows = [vec![1.0, 2.0], vec![2.0, 4.0]];
    let bad = [-1.0, 0.0, 1.0, 2.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    for rtol in bad {
        invalid_tolerance(
            numeric_rank(&rows, RankTolerance { rtol }),
            "RankTolerance.rtol",
            rtol,
        );
        invalid_tolerance(RankTolerance::new(rtol), "RankTolerance.rtol", rtol);
    }
    assert_eq!(
        numeric_rank(&rows, RankTolerance::new(1e-6).unwrap())
            .unwrap()
            .rank,
        1
    );
    // a NaN rtol used to report nonsense for the ball and beam; now it is refused up front
    let sys = sys_of(BALL_AND_BEAM);
    let region = Region::cube(4, -1.0, 1.0).unwrap().with_grid(3);
    for rtol in [f64::NAN, -1.0, 1.0] {
        let tol = RankTolerance { rtol };
        invalid_tolerance(
            check_linearizability(&sys, &region, tol),
            "RankTolerance.rtol",
            rtol,
        );
        invalid_tolerance(
            relative_degree(&sys, &sys.outputs()[0], Some(&region), tol),
            "RankTolerance.rtol",
            rtol,
        );
    }
}

fn newton_and_round_trip_tolerance() {
    let sys = sys_of(KHALIL);
    let lin = FeedbackLinearization::new(&sys, &sys.outputs()[0]).unwrap();
    let region = Region::cube(2, -1.0, 1.0).unwrap();
    // round-trip tol NaN used to give holds = true
    for tol in [f64::NAN, -1e-9, 0.0, f64::INFINITY] {
        invalid_tolerance(lin.check_round_trip(&region, tol), "round-trip tol", tol);
    }
    assert!(lin.check_round_trip(&region, 1e-9).unwrap().holds);
    // NaN or negative Newton tol used to end in NewtonDidNotConverge with residual 0
    let compiled = lin.compile().unwrap();
    for tol in [f64::NAN, -1.0, 0.0, f64::INFINITY] {
        let opts = NewtonOptions {
            tol,
            ..NewtonOptions::default()
        };
        invalid_tolerance(opts.validate(), "NewtonOptions.tol", tol);
        invalid_tolerance(
            lin.inverse_newton(&[0.1, 0.2], &[0.0, 0.0], &opts),
            "NewtonOptions.tol",
            tol,
        );
        invalid_tolerance(
            compiled.inverse_newton(&[0.1, 0.2], &[0.0, 0.0], &opts),
            "NewtonOptions.tol",
            tol,
        );
    }
    let opts = NewtonOptions {
        max_iterations: 0,
        ..NewtonOptions::default()
    };
    invalid_tolerance(
        lin.inverse_newton(&[0.1, 0.2], &[0.0, 0.0], &opts),
        "NewtonOptions.max_iterations",
        0.0,
    );
    let sol = lin
        .inverse_newton(&[0.1, 0.2], &[0.0, 0.0], &NewtonOptions::default())
        .unwrap();
    assert!(sol.residual <= 1e-12 * 1.2);
}

// ---------------------------------------------------------------- float constant folding

fn non_finite_constants() {
    // used to fold to an infinite constant printed as `inf`, or to `1/0`
    for (src, culprit) in [
        ("1e300*1e300", "1e300*1e300"),
        ("(1e-300)^-2", "(1e-300)^-2"),
        ("x + 1e308 + 1e308", "x+1e308+1e308"),
        ("sin(x*(1e200*1e200))", "1e200*1e200"),
    ] {
        let e = parse(src).unwrap_err();
        assert!(
            matches!(&e, SymError::NonFinite { value, .. } if !value.is_finite()),
            "{src}: {e:?}"
        );
        names(
            &e.to_string(),
            &[&format!("`{culprit}`"), "line 1", "must be finite"],
        );
    }
    // used to fold to an exact 0
    for (src, culprit) in [("1e-300*1e-300", "1e-300*1e-300"), ("2*1e-400", "1e-400")] {
        let e = parse(src).unwrap_err();
        assert!(matches!(&e, SymError::Underflow { .. }), "{src}: {e:?}");
        names(&e.to_string(), &[&format!("`{culprit}`"), "underflows to 0"]);
    }
    // a float power that underflows stays the nonzero power and reads back as itself
    let p = parse("1e-300^2").unwrap();
    assert!(!p.is_exact_zero());
    assert_eq!(parse(&p.to_text()).unwrap(), p);
    // an infinite float made through the operators never prints as `inf` (a symbol on re-parse)
    let big = Expr::float(1e300).unwrap();
    let text = (&big * &big * Expr::sym("x")).to_text();
    assert!(!text.contains("inf"), "{text}");
    assert!(parse(&text).is_err(), "{text}");
    // and in a system file the expression error names the row
    let text = KHALIL.replace("\"-x1^2\"", "\"-x1^2*1e300*1e300\"");
    let (_, _, problem, msg) = sf_err(&text);
    assert!(
        matches!(problem, SystemFileProblem::InvalidExpression { .. }),
        "{problem:?}"
    );
    names(&msg, &["1e300*1e300", "must be finite"]);
}

//! The shipped system files: each loads; the flexible-joint, pendulum,
//! quadratic and two-link files agree with the Rust plants (numerically at
//! random points, and symbolically after renaming the states); malformed
//! files give errors with file, line, column and what was expected.

mod common;

use std::collections::HashMap;
use std::path::PathBuf;

use brunovsky_lie::ControlAffine;
use brunovsky_plants::{
    ControlAffinePlant, FlexibleJoint, FlexibleJointParams, Pendulum, PlantError, Quadratic,
    SystemFileProblem, TwoLinkArm, TwoLinkParams, load_system, parse_system,
};
use brunovsky_sym::{Expr, Symbol};
use common::{assert_close, eval};
use nalgebra::{SVector, Vector2};
use proptest::prelude::*;

fn systems_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../systems")
}

fn load(name: &str) -> ControlAffine {
    load_system(systems_dir().join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn names(v: &[Symbol]) -> Vec<&str> {
    v.iter().map(|s| s.name()).collect()
}

#[test]
fn every_shipped_file_loads() {
    let mut seen = Vec::new();
    for entry in std::fs::read_dir(systems_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let sys = load_system(&path).unwrap_or_else(|e| panic!("{e}"));
            seen.push((
                path.file_name().unwrap().to_string_lossy().to_string(),
                sys.n(),
                sys.m(),
            ));
        }
    }
    seen.sort();
    let expect: Vec<(String, usize, usize)> = [
        ("ball_and_beam.toml", 4, 1),
        ("flexible_joint.toml", 4, 1),
        ("flexible_two_link.toml", 8, 2),
        ("khalil_13_1.toml", 2, 1),
        ("pendulum.toml", 2, 1),
        ("quadratic.toml", 1, 1),
        ("two_link_arm.toml", 4, 2),
    ]
    .iter()
    .map(|(a, b, c)| (a.to_string(), *b, *c))
    .collect();
    assert_eq!(seen, expect);
}

/// The file's parameter values are the plant's documented defaults.
#[test]
fn flexible_joint_file_has_the_default_parameters() {
    let sys = load("flexible_joint.toml");
    assert_eq!(names(sys.states()), ["q1", "q2", "w1", "w2"]);
    assert_eq!(names(sys.inputs()), ["tau"]);
    assert_eq!(sys.outputs(), vec![Expr::sym("q2")]);
    for (name, v) in FlexibleJointParams::default().to_named() {
        assert_eq!(sys.params().get(&Symbol::new(name)), Some(&Some(v)), "{name}");
    }
    assert_eq!(sys.params().len(), 9);
}

/// Symbolically: renaming the file's states q1 q2 w1 w2 to the plant's
/// x1 x2 x3 x4 gives the plant's f and g (the difference is zero).
#[test]
fn flexible_joint_file_equals_plant_symbolically() {
    let file = load("flexible_joint.toml");
    let plant = FlexibleJoint::symbolic().control_affine().unwrap();
    let rename: HashMap<Symbol, Expr> = [("q1", "x1"), ("q2", "x2"), ("w1", "x3"), ("w2", "x4")]
        .iter()
        .map(|(a, b)| (Symbol::new(a), Expr::sym(b)))
        .collect();
    for i in 0..4 {
        let d = file.f()[i].subs(&rename) - plant.f()[i].clone();
        assert!(
            d.is_zero().is_zero(),
            "f[{i}]: file {} vs plant {}",
            file.f()[i],
            plant.f()[i]
        );
        let d = file.g()[0][i].subs(&rename) - plant.g()[0][i].clone();
        assert!(
            d.is_zero().is_zero(),
            "g[{i}]: file {} vs plant {}",
            file.g()[0][i],
            plant.g()[0][i]
        );
    }
    assert_eq!(file.outputs()[0].subs(&rename), plant.outputs()[0]);
    // a control: without the renaming the fields differ
    assert!(!(file.f()[3].clone() - plant.f()[3].clone()).is_zero().is_zero());
}

/// Bindings `params ∪ states` for a file evaluated at `x` with parameters `p`.
fn at(p: &[(&'static str, f64)], states: &[&str], x: &[f64]) -> HashMap<Symbol, f64> {
    let mut b: Vec<(&str, f64)> = p.to_vec();
    b.extend(states.iter().copied().zip(x.iter().copied()));
    common::bind(&b)
}

fn eval_fg(sys: &ControlAffine, b: &HashMap<Symbol, f64>) -> (Vec<f64>, Vec<f64>) {
    let f = sys.f().iter().map(|e| eval(e, b)).collect();
    let g = sys.g().iter().flatten().map(|e| eval(e, b)).collect();
    (f, g)
}

fn pos() -> impl Strategy<Value = f64> {
    0.1..3.0f64
}

prop_compose! {
    fn arm_params()(l1 in pos(), l2 in pos(), m1 in pos(), m2 in pos(), lc1 in 0.0..2.0f64,
                    lc2 in 0.0..2.0f64, i1 in 0.01..1.0f64, i2 in 0.01..1.0f64, d1 in 0.0..1.0f64,
                    d2 in 0.0..1.0f64, g in 0.0..10.0f64) -> TwoLinkParams {
        TwoLinkParams { l1, l2, m1, m2, lc1, lc2, i1, i2, d1, d2, g }
    }
}

prop_compose! {
    fn flex_params()(j1 in pos(), j2 in pos(), f1 in 0.0..2.0f64, f2 in 0.0..2.0f64, k in pos(), n in pos(),
                     m in pos(), g in 0.0..10.0f64, d in 0.0..2.0f64) -> FlexibleJointParams {
        FlexibleJointParams { j1, j2, f1, f2, k, n, m, g, d }
    }
}

fn state<const N: usize>() -> impl Strategy<Value = SVector<f64, N>> {
    proptest::array::uniform::<_, N>(-4.0..4.0f64).prop_map(SVector::<f64, N>::from)
}

proptest! {
    #![proptest_config(common::config(64))]

    /// The flexible-joint file and plant at random parameters and states.
    /// Tolerance: two independently written formulas of O(10) flops: 1e-12 relative.
    #[test]
    fn flexible_joint_file_equals_plant_numerically(p in flex_params(), x in state::<4>()) {
        let file = load("flexible_joint.toml");
        let plant = FlexibleJoint::new(p.clone()).unwrap();
        let (f, g) = eval_fg(&file, &at(&p.to_named(), &["q1", "q2", "w1", "w2"], x.as_slice()));
        assert_close(&f, plant.drift(&x).as_slice(), 1e-12, "f");
        assert_close(&g, plant.input_matrix(&x).as_slice(), 1e-12, "g");
    }

    /// The two-link file (M^-1 written out by hand) and the plant (adjugate
    /// formula in code) at random parameters and states. Tolerance: the
    /// division by det M amplifies rounding by at most cond(M) <= ~1e4 for
    /// these ranges: 1e-10 relative.
    #[test]
    fn two_link_file_equals_plant_numerically(p in arm_params(), x in state::<4>()) {
        let file = load("two_link_arm.toml");
        let plant = TwoLinkArm::new(p.clone()).unwrap();
        let (f, g) = eval_fg(&file, &at(&p.to_named(), &["q1", "q2", "w1", "w2"], x.as_slice()));
        assert_close(&f, plant.drift(&x).as_slice(), 1e-10, "f");
        assert_close(&g, plant.input_matrix(&x).as_slice(), 1e-10, "G");
    }

    #[test]
    fn pendulum_and_quadratic_files_equal_plants(x in state::<2>(), a in -3.0..3.0f64) {
        let file = load("pendulum.toml");
        let plant = Pendulum::default();
        let p = plant.params().to_named();
        let (f, g) = eval_fg(&file, &at(&p, &["theta", "omega"], x.as_slice()));
        assert_close(&f, plant.drift(&x).as_slice(), 1e-12, "pendulum f");
        assert_close(&g, plant.input_matrix(&x).as_slice(), 1e-12, "pendulum g");
        let file = load("quadratic.toml");
        let q = Quadratic::new(a).unwrap();
        let (f, g) = eval_fg(&file, &at(&[("a", a)], &["x"], &[x[0]]));
        assert_close(&f, &[q.xdot(x[0], 0.0)], 1e-12, "quadratic f");
        assert_close(&g, &[1.0], 1e-12, "quadratic g");
    }
}

/// The two-link file's bound parameters are TwoLinkParams::default() (I = 1/12
/// written as a 17-digit decimal), and the file reproduces the default plant.
#[test]
fn two_link_file_defaults() {
    let file = load("two_link_arm.toml");
    assert_eq!(names(file.inputs()), ["tau1", "tau2"]);
    assert_eq!(file.outputs(), vec![Expr::sym("q1"), Expr::sym("q2")]);
    for (name, v) in TwoLinkParams::default().to_named() {
        assert_eq!(file.params().get(&Symbol::new(name)), Some(&Some(v)), "{name}");
    }
    let plant = TwoLinkArm::default();
    let x = [0.3, -1.1, 0.7, 2.0];
    let (f, g) = common::eval_system(&file, &x);
    let xs = SVector::<f64, 4>::from(x);
    assert_close(&f, plant.drift(&xs).as_slice(), 1e-12, "f");
    assert_close(&g.concat(), plant.input_matrix(&xs).as_slice(), 1e-12, "G");
    let _ = Vector2::new(0.0, 0.0);
}

#[test]
fn khalil_and_ball_and_beam_by_hand() {
    let k = load("khalil_13_1.toml");
    let (f, g) = common::eval_system(&k, &[2.0, 0.5]);
    assert_close(&f, &[0.5f64.sin(), -4.0], 1e-15, "khalil f");
    assert_close(&g[0], &[0.0, 1.0], 0.0, "khalil g");
    let bb = load("ball_and_beam.toml");
    let (f, g) = common::eval_system(&bb, &[0.5, 0.1, 0.2, -1.0]);
    let x2d = 0.7143 * (0.5 * 1.0 - 9.81 * 0.2f64.sin());
    assert_close(&f, &[0.1, x2d, -1.0, 0.0], 1e-14, "ball and beam f");
    assert_close(&g[0], &[0.0, 0.0, 0.0, 1.0], 0.0, "ball and beam g");
}

const GOOD: &str = r#"name = "test"
states = ["x1", "x2"]
inputs = ["u"]
[params]
a = 2.0
[dynamics]
f = ["x2", "-a*sin(x1)"]
g = ["0", "1"]
"#;

#[test]
fn symbolic_parameters_and_both_g_forms() {
    let sys = parse_system(GOOD, "good.toml").unwrap();
    assert_eq!(sys.params().get(&Symbol::new("a")), Some(&Some(2.0)));
    let src = GOOD.replace("a = 2.0", "a = \"symbolic\"");
    let sys = parse_system(&src, "sym.toml").unwrap();
    assert_eq!(sys.params().get(&Symbol::new("a")), Some(&None));
    // the list-of-columns form for one input is the same system
    let cols = GOOD.replace(r#"g = ["0", "1"]"#, r#"g = [["0", "1"]]"#);
    let sys2 = parse_system(&cols, "cols.toml").unwrap();
    assert_eq!(sys2.g(), parse_system(GOOD, "good.toml").unwrap().g());
    // integer parameter values are numbers too
    let sys3 = parse_system(&GOOD.replace("a = 2.0", "a = 2"), "int.toml").unwrap();
    assert_eq!(sys3.params().get(&Symbol::new("a")), Some(&Some(2.0)));
    // constant expression strings bind like numbers (to the nearest double)
    for (text, value) in [
        ("\"1/12\"", 1.0 / 12.0),
        ("\"pi/2\"", std::f64::consts::FRAC_PI_2),
        ("\"-3\"", -3.0),
        ("\"2*9.81\"", 19.62),
        ("\" 1/4 \"", 0.25),
    ] {
        let sys = parse_system(&GOOD.replace("a = 2.0", &format!("a = {text}")), "expr.toml")
            .unwrap_or_else(|e| panic!("{text}: {e}"));
        assert_eq!(sys.params().get(&Symbol::new("a")), Some(&Some(value)), "{text}");
    }
    // ... and a value with a name, or an infinite one, is an error naming the parameter
    for bad in ["\"x1/2\"", "\"1/0\"", "\"1e400\"", "\"sym\""] {
        let e = parse_system(&GOOD.replace("a = 2.0", &format!("a = {bad}")), "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("parameter `a`") && e.contains("constant expression"),
            "{bad}: {e}"
        );
    }
    // a system without inputs
    let none = "name = \"free\"\nstates = [\"x\"]\n[dynamics]\nf = [\"-x\"]\n";
    assert_eq!(parse_system(none, "free.toml").unwrap().m(), 0);
}

/// One malformed file per kind of error: (what is changed, the file, the
/// expected line and column, a check on the problem).
#[test]
fn malformed_files_name_line_column_and_expectation() {
    type Check = fn(&SystemFileProblem) -> bool;
    let cases: Vec<(&str, String, (usize, usize), Check)> = vec![
        (
            "unknown symbol inside an expression",
            GOOD.replace(r#""-a*sin(x1)""#, r#""-a*sin(x1) + Q""#),
            (7, 26),
            |p| matches!(p, SystemFileProblem::UnknownSymbol { name, .. } if name == "Q"),
        ),
        (
            "parse error inside an expression",
            GOOD.replace(r#""-a*sin(x1)""#, r#""-a*sin(x1 +)""#),
            (7, 24),
            |p| matches!(p, SystemFileProblem::Expression { .. }),
        ),
        (
            "unknown function",
            GOOD.replace(r#""-a*sin(x1)""#, r#""-a*sinh(x1)""#),
            (7, 16),
            |p| matches!(p, SystemFileProblem::UnknownFunction { name } if name == "sinh"),
        ),
        (
            "f has too few rows",
            GOOD.replace(r#"f = ["x2", "-a*sin(x1)"]"#, r#"f = ["x2"]"#),
            (7, 5),
            |p| matches!(p, SystemFileProblem::WrongLength { got: 1, .. }),
        ),
        (
            "g has too many rows",
            GOOD.replace(r#"g = ["0", "1"]"#, r#"g = ["0", "1", "0"]"#),
            (8, 5),
            |p| matches!(p, SystemFileProblem::WrongLength { got: 3, .. }),
        ),
        (
            "a state used as a parameter",
            GOOD.replace("a = 2.0", "x1 = 2.0"),
            (5, 1),
            |p| matches!(p, SystemFileProblem::StateAsParameter { name, kind: "state" } if name == "x1"),
        ),
        (
            "an input used as a parameter",
            GOOD.replace("a = 2.0", "a = 2.0\nu = 1.0"),
            (6, 1),
            |p| matches!(p, SystemFileProblem::StateAsParameter { kind: "input", .. }),
        ),
        (
            "an input inside f",
            GOOD.replace(r#""-a*sin(x1)""#, r#""-a*sin(x1)*u""#),
            (7, 24),
            |p| matches!(p, SystemFileProblem::InputInExpression { name, .. } if name == "u"),
        ),
        (
            "unknown top-level key",
            GOOD.replace("inputs = [\"u\"]", "inputs = [\"u\"]\nouput = \"x1\""),
            (4, 1),
            |p| matches!(p, SystemFileProblem::Toml { message } if message.contains("ouput")),
        ),
        (
            "unknown key in [dynamics]",
            GOOD.replace("[dynamics]", "[dynamics]\nh = [\"x1\"]"),
            (7, 1),
            |p| matches!(p, SystemFileProblem::Toml { message } if message.contains("`h`")),
        ),
        (
            "TOML syntax error",
            GOOD.replace("a = 2.0", "a = = 2.0"),
            (5, 5),
            |p| matches!(p, SystemFileProblem::Toml { .. }),
        ),
        (
            "wrong value type",
            GOOD.replace("states = [\"x1\", \"x2\"]", "states = \"x1\""),
            (2, 10),
            |p| matches!(p, SystemFileProblem::Toml { .. }),
        ),
        (
            "parameter value neither number nor \"symbolic\"",
            GOOD.replace("a = 2.0", "a = \"sym\""),
            (5, 5),
            |p| matches!(p, SystemFileProblem::InvalidParameterValue { name, .. } if name == "a"),
        ),
        (
            "non-finite parameter",
            GOOD.replace("a = 2.0", "a = nan"),
            (5, 5),
            |p| matches!(p, SystemFileProblem::InvalidParameterValue { .. }),
        ),
        (
            "flat g for two inputs",
            GOOD.replace("inputs = [\"u\"]", "inputs = [\"u\", \"v\"]"),
            (8, 5),
            |p| matches!(p, SystemFileProblem::GShape { inputs: 2, .. }),
        ),
        (
            "wrong number of g columns",
            GOOD.replace("inputs = [\"u\"]", "inputs = [\"u\", \"v\"]")
                .replace(r#"g = ["0", "1"]"#, r#"g = [["0", "1"]]"#),
            (8, 5),
            |p| matches!(p, SystemFileProblem::WrongLength { got: 1, .. }),
        ),
        (
            "a g column of the wrong length",
            GOOD.replace(r#"g = ["0", "1"]"#, r#"g = [["0", "1", "2"]]"#),
            (8, 6),
            |p| matches!(p, SystemFileProblem::WrongLength { got: 3, .. }),
        ),
        (
            "mixed g",
            GOOD.replace(r#"g = ["0", "1"]"#, r#"g = ["0", ["1"]]"#),
            (8, 5),
            |p| matches!(p, SystemFileProblem::GShape { .. }),
        ),
        (
            "missing g",
            GOOD.replace("g = [\"0\", \"1\"]\n", ""),
            (6, 1),
            |p| matches!(p, SystemFileProblem::Toml { message } if message.contains("missing field `g`")),
        ),
        (
            "duplicate state",
            GOOD.replace("[\"x1\", \"x2\"]", "[\"x1\", \"x1\"]"),
            (2, 17),
            |p| matches!(p, SystemFileProblem::DuplicateName { name } if name == "x1"),
        ),
        (
            "reserved name",
            GOOD.replace("a = 2.0", "pi = 3.0").replace("-a*", "-pi*"),
            (5, 1),
            |p| matches!(p, SystemFileProblem::InvalidName { name } if name == "pi"),
        ),
        (
            "exact division by zero",
            GOOD.replace(r#""-a*sin(x1)""#, r#""1/0""#),
            (7, 12),
            |p| matches!(p, SystemFileProblem::InvalidExpression { .. }),
        ),
    ];
    let mut messages = String::new();
    for (what, src, (line, column), check) in cases {
        match parse_system(&src, "bad.toml") {
            Err(PlantError::SystemFile {
                origin,
                line: l,
                column: c,
                problem,
            }) => {
                assert_eq!(origin, "bad.toml");
                assert!(check(&problem), "{what}: unexpected problem {problem:?}");
                assert_eq!((l, c), (line, column), "{what}: position of {problem}\n{src}");
                let err = PlantError::SystemFile {
                    origin,
                    line: l,
                    column: c,
                    problem,
                };
                messages.push_str(&format!("{what}:\n  {err}\n"));
            }
            other => panic!("{what}: expected a SystemFile error, got {other:?}\n{src}"),
        }
    }
    insta::assert_snapshot!(messages);
}

#[test]
fn a_multi_line_expression_keeps_its_position() {
    let src = GOOD.replace(
        r#"f = ["x2", "-a*sin(x1)"]"#,
        "f = [\"x2\", \"\"\"\n-a*sin(x1)\n  + Z\"\"\"]",
    );
    match parse_system(&src, "ml.toml") {
        Err(PlantError::SystemFile {
            line,
            column,
            problem: SystemFileProblem::UnknownSymbol { name, .. },
            ..
        }) => {
            assert_eq!(name, "Z");
            assert_eq!((line, column), (9, 5));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn missing_file_is_an_io_error() {
    match load_system("/nonexistent/system.toml") {
        Err(PlantError::Io { path, .. }) => assert_eq!(path, "/nonexistent/system.toml"),
        other => panic!("{other:?}"),
    }
}

/// Symbolically: the two-link file's hand-expanded M^-1 terms equal the
/// plant's adjugate formulas (the difference is decided zero).
#[test]
fn two_link_file_equals_plant_symbolically() {
    let file = load("two_link_arm.toml");
    let plant = TwoLinkArm::symbolic().control_affine().unwrap();
    assert_eq!(names(file.states()), names(plant.states()));
    for i in 0..4 {
        let d = file.f()[i].clone() - plant.f()[i].clone();
        assert!(d.is_zero().is_zero(), "f[{i}]");
        for j in 0..2 {
            let d = file.g()[j][i].clone() - plant.g()[j][i].clone();
            assert!(d.is_zero().is_zero(), "g[{j}][{i}]");
        }
    }
    // a control: different rows are not equal
    assert!(!(file.f()[2].clone() - plant.f()[3].clone()).is_zero().is_zero());
    assert!(
        !(file.g()[0][2].clone() - plant.g()[1][3].clone())
            .is_zero()
            .is_zero()
    );
}

#[test]
fn region_table_gives_intervals_and_its_errors_name_the_state() {
    let src = format!("{GOOD}[region]\nx1 = \"-pi..pi\"\n");
    let file = brunovsky_plants::parse_system_file(&src, "r.toml").unwrap();
    let pi = std::f64::consts::PI;
    assert_eq!(file.region, vec![Some((-pi, pi)), None]);
    // a state not in the file, a malformed interval, reversed bounds, a name in a bound
    let cases: [(&str, (usize, usize), &str); 5] = [
        ("x9 = \"0..1\"", (10, 1), "`x9` is not a state"),
        ("x2 = \"0,1\"", (10, 6), "[region] x2"),
        ("x2 = \"1..0\"", (10, 6), "lower bound 1 exceeds upper bound 0"),
        ("x2 = \"-a..1\"", (10, 6), "uses the name `a`"),
        ("x2 = 3", (10, 6), "not a string"),
    ];
    for (entry, (line, column), says) in cases {
        let src = format!("{GOOD}[region]\n{entry}\n");
        match brunovsky_plants::parse_system_file(&src, "r.toml") {
            Err(e @ PlantError::SystemFile { .. }) => {
                let PlantError::SystemFile {
                    line: l, column: c, ..
                } = &e
                else {
                    unreachable!()
                };
                assert_eq!((*l, *c), (line, column), "{entry}: {e}");
                assert!(e.to_string().contains(says), "{entry}: {e}");
            }
            other => panic!("{entry}: expected a system-file error, got {other:?}"),
        }
    }
    // every shipped file carries a region for every state
    for f in [
        "flexible_joint",
        "pendulum",
        "quadratic",
        "khalil_13_1",
        "ball_and_beam",
        "two_link_arm",
    ] {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../systems/{f}.toml"));
        let file = brunovsky_plants::load_system_file(&path).unwrap();
        assert!(file.region.iter().all(Option::is_some), "{f}: {:?}", file.region);
    }
    let pendulum = brunovsky_plants::load_system_file(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../systems/pendulum.toml"),
    )
    .unwrap();
    assert_eq!(
        pendulum.region[0],
        Some((-4.0, 4.0)),
        "+-pi must be inside the pendulum's region"
    );
}

//! `codegen::generate` output compiled and run: the Rust file as a `#![no_std]` rlib (rustc,
//! `-D warnings`) called from a small std program with the `f64` math, the C file with `cc`
//! (when present; `-std=c99 -Wall -Werror`), both evaluated at seeded random states and compared
//! with the library: $u$ with `FeedbackLinearizingController::control`, $T$ with `transform`,
//! $f$ and $g$ with `Expr::eval` of the system's own expressions.
//!
//! Tolerance $10^{-12}(1 + |v|)$: the generated code reads the parameters as named constants
//! while the library folds them into the expressions before compiling, so the two evaluate the
//! same function by different sequences of at most a few hundred roundings of
//! $\epsilon = 2.2 \cdot 10^{-16}$ on values of the size of the output (the states are drawn away
//! from the singular sets, where no cancellation amplifies them).

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use brunovsky_control::FeedbackLinearizingController;
use brunovsky_control::{CodegenOptions, Placement, generate};
use brunovsky_control::{Complex64, chain_gains};
use brunovsky_lie::{ControlAffine, FeedbackLinearization};
use brunovsky_plants::families::{Family, load_family};
use brunovsky_plants::{FlexibleJoint, load_system};
use brunovsky_sym::zero::SplitMix64;
use brunovsky_sym::{Expr, Lang};
use nalgebra::SVector;

fn scratch_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brunovsky_codegen_{}_{tag}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(cmd: &mut Command, what: &str) {
    let out = cmd.output().unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(
        out.status.success(),
        "{what} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Runs `exe` with the states on stdin (one line of hex bit patterns per state) and reads one line
/// of hex bit patterns per state back.
fn run_points(exe: &Path, xs: &[Vec<f64>]) -> Vec<Vec<f64>> {
    use std::io::Write;
    let mut input = String::new();
    for x in xs {
        let w: Vec<String> = x.iter().map(|v| format!("{:016x}", v.to_bits())).collect();
        let _ = writeln!(input, "{}", w.join(" "));
    }
    let mut child = Command::new(exe)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| {
            l.split_whitespace()
                .map(|w| f64::from_bits(u64::from_str_radix(w, 16).unwrap()))
                .collect()
        })
        .collect()
}

/// The generated Rust as a `#![no_std]` rlib plus a std driver; its outputs at `xs` (u, T, f, g
/// concatenated per state).
fn run_rust(src: &str, tag: &str, xs: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let d = scratch_dir(&format!("{tag}_rs"));
    std::fs::write(d.join("gen.rs"), src).unwrap();
    std::fs::write(d.join("lib.rs"), "#![no_std]\ninclude!(\"gen.rs\");\n").unwrap();
    std::fs::write(
        d.join("main.rs"),
        r#"use std::io::BufRead;
struct StdMath;
impl ctrl::Math for StdMath {
    fn sin(x: f64) -> f64 { x.sin() }
    fn cos(x: f64) -> f64 { x.cos() }
    fn tan(x: f64) -> f64 { x.tan() }
    fn exp(x: f64) -> f64 { x.exp() }
    fn ln(x: f64) -> f64 { x.ln() }
    fn powf(x: f64, e: f64) -> f64 { x.powf(e) }
    fn sqrt(x: f64) -> f64 { x.sqrt() }
    fn sin_cos(x: f64) -> (f64, f64) { x.sin_cos() }
}
fn main() {
    for line in std::io::stdin().lock().lines() {
        let v: Vec<f64> = line.unwrap().split_whitespace()
            .map(|w| f64::from_bits(u64::from_str_radix(w, 16).unwrap())).collect();
        let x: [f64; ctrl::STATES] = v.try_into().unwrap();
        let mut out: Vec<f64> = ctrl::u::<StdMath>(&x).to_vec();
        out.extend(ctrl::t::<StdMath>(&x));
        out.extend(ctrl::f::<StdMath>(&x));
        out.extend(ctrl::g::<StdMath>(&x));
        let w: Vec<String> = out.iter().map(|v| format!("{:016x}", v.to_bits())).collect();
        println!("{}", w.join(" "));
    }
}
"#,
    )
    .unwrap();
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    run(
        Command::new(&rustc).current_dir(&d).args([
            "--edition",
            "2021",
            "--crate-type",
            "rlib",
            "--crate-name",
            "ctrl",
            "-C",
            "opt-level=1",
            "-D",
            "warnings",
            "lib.rs",
        ]),
        "rustc (generated no_std rlib)",
    );
    run(
        Command::new(&rustc).current_dir(&d).args([
            "--edition",
            "2021",
            "-C",
            "opt-level=1",
            "--extern",
            "ctrl=libctrl.rlib",
            "-o",
            "driver",
            "main.rs",
        ]),
        "rustc (driver)",
    );
    let v = run_points(&d.join("driver"), xs);
    std::fs::remove_dir_all(&d).unwrap();
    v
}

/// The generated C with a driver, or `None` without a C compiler.
fn run_c(src: &str, prefix: &str, n: usize, tag: &str, xs: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    if Command::new("cc").arg("--version").output().is_err() {
        eprintln!("codegen: no `cc` on PATH, the C comparison is skipped");
        return None;
    }
    let d = scratch_dir(&format!("{tag}_c"));
    std::fs::write(d.join("gen.c"), src).unwrap();
    let main = format!(
        r#"#include <stdio.h>
#include <string.h>
#include "gen.c"
static void put(const double *v, int k) {{
    for (int i = 0; i < k; i++) {{ unsigned long long b; memcpy(&b, &v[i], 8); printf("%016llx ", b); }}
}}
int main(void) {{
    double x[{n}], u[1], z[{n}], f[{n}], g[{n}];
    for (;;) {{
        for (int i = 0; i < {n}; i++) {{
            unsigned long long b;
            if (scanf("%llx", &b) != 1) return 0;
            memcpy(&x[i], &b, 8);
        }}
        {p}_u(x, u); {p}_T(x, z); {p}_f(x, f); {p}_g(x, g);
        put(u, 1); put(z, {n}); put(f, {n}); put(g, {n}); printf("\n");
    }}
}}
"#,
        p = prefix
    );
    std::fs::write(d.join("main.c"), main).unwrap();
    run(
        Command::new("cc").current_dir(&d).args([
            "-std=c99", "-O2", "-Wall", "-Werror", "-o", "driver", "main.c", "-lm",
        ]),
        "cc (generated C)",
    );
    let v = run_points(&d.join("driver"), xs);
    std::fs::remove_dir_all(&d).unwrap();
    Some(v)
}

/// The library's u, T, f, g at `x` (concatenated like the drivers print them).
fn library<const N: usize>(
    sys: &ControlAffine,
    ctrl: &FeedbackLinearizingController<N>,
    x: &[f64],
) -> Vec<f64> {
    let xv = SVector::<f64, N>::from_column_slice(x);
    let mut v = vec![ctrl.control(&xv)];
    v.extend(ctrl.transform(&xv).iter());
    let mut at: HashMap<_, f64> = sys.states().iter().cloned().zip(x.iter().copied()).collect();
    for (p, val) in sys.params() {
        at.insert(p.clone(), val.unwrap());
    }
    v.extend(sys.f().iter().map(|e| e.eval(&at).unwrap()));
    v.extend(sys.g()[0].iter().map(|e| e.eval(&at).unwrap()));
    v
}

/// The generated Rust and C (prefix `prefix`) of `sys`, output `h`, poles `poles`.
fn sources(sys: &ControlAffine, h: &Expr, poles: &[Complex64], prefix: &str) -> (String, String) {
    let placement = Placement::Poles(poles.to_vec());
    let rust = generate(
        sys,
        h,
        &placement,
        &CodegenOptions {
            lang: Lang::Rust,
            prefix: None,
        },
    )
    .unwrap();
    let c = generate(
        sys,
        h,
        &placement,
        &CodegenOptions {
            lang: Lang::C,
            prefix: Some(prefix.into()),
        },
    )
    .unwrap();
    (rust, c)
}

/// Generates, compiles and compares at `points` seeded states of `bounds`.
fn check<const N: usize>(
    sys: &ControlAffine,
    h: &Expr,
    poles: &[Complex64],
    bounds: &[(f64, f64)],
    tag: &str,
) {
    let prefix = format!("t_{tag}");
    let (rust, c) = sources(sys, h, poles, &prefix);
    compare::<N>(sys, h, poles, &rust, &c, bounds, tag);
}

/// Compiles the generated `rust` and `c` (prefix `t_TAG`) and compares them with the library's
/// controller of `sys`, output `h`, poles `poles` at 64 seeded states of `bounds`.
fn compare<const N: usize>(
    sys: &ControlAffine,
    h: &Expr,
    poles: &[Complex64],
    rust: &str,
    c: &str,
    bounds: &[(f64, f64)],
    tag: &str,
) {
    let prefix = format!("t_{tag}");
    let lin = FeedbackLinearization::new(sys, h).unwrap();
    let k = chain_gains(poles).unwrap();
    let ctrl =
        FeedbackLinearizingController::<N>::new(&lin, SVector::from_column_slice(k.as_slice())).unwrap();
    let mut r = SplitMix64::new(0xc0de_0015);
    let xs: Vec<Vec<f64>> = (0..64)
        .map(|_| bounds.iter().map(|&(lo, hi)| r.uniform(lo, hi)).collect())
        .collect();
    let want: Vec<Vec<f64>> = xs.iter().map(|x| library(sys, &ctrl, x)).collect();
    let mut results = vec![("Rust", run_rust(rust, tag, &xs))];
    if let Some(v) = run_c(c, &prefix, N, tag, &xs) {
        results.push(("C", v));
    }
    for (lang, got) in &results {
        assert_eq!(got.len(), xs.len(), "{lang}: one line per state");
        let mut bits = 0;
        for ((x, w), g) in xs.iter().zip(&want).zip(got) {
            assert_eq!(g.len(), 1 + 3 * N, "{lang}: u, T, f, g per state");
            for (i, (a, b)) in w.iter().zip(g).enumerate() {
                assert!(a.is_finite(), "library output {i} at {x:?} is {a}");
                assert!(
                    (a - b).abs() <= 1e-12 * (1.0 + a.abs()),
                    "{tag} {lang}: output {i} at {x:?}: library {a:e}, generated {b:e}"
                );
                bits += usize::from(a.to_bits() == b.to_bits());
            }
        }
        println!(
            "{tag} {lang}: {bits} of {} outputs bit-identical to the library",
            xs.len() * (1 + 3 * N)
        );
    }
}

fn real(p: &[f64]) -> Vec<Complex64> {
    p.iter().map(|&re| Complex64::new(re, 0.0)).collect()
}

fn systems_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../systems")
}

#[test]
fn flexible_joint_controller_compiles_and_agrees() {
    let sys = FlexibleJoint::default().control_affine();
    let poles = vec![
        Complex64::new(-1.0, 2.0),
        Complex64::new(-1.0, -2.0),
        Complex64::new(-3.0, 0.0),
        Complex64::new(-4.0, 0.0),
    ];
    check::<4>(&sys, &sys.outputs()[0], &poles, &[(-3.0, 3.0); 4], "fj");
}

#[test]
fn system_file_controllers_compile_and_agree() {
    // Khalil 13.1: beta = 1/(a cos x2), drawn away from x2 = +-pi/2
    let sys = load_system(systems_dir().join("khalil_13_1.toml")).unwrap();
    check::<2>(
        &sys,
        &sys.outputs()[0],
        &real(&[-1.0, -2.0]),
        &[(-2.0, 2.0), (-1.2, 1.2)],
        "khalil",
    );
    let sys = load_system(systems_dir().join("pendulum.toml")).unwrap();
    check::<2>(
        &sys,
        &sys.outputs()[0],
        &real(&[-2.0, -3.0]),
        &[(-4.0, 4.0), (-2.0, 2.0)],
        "pendulum",
    );
}

#[test]
fn family_controllers_compile_and_agree() {
    let sys = load_family(Family::PolyChain, 5).unwrap();
    check::<5>(
        &sys,
        &sys.outputs()[0],
        &real(&[-1.0, -2.0, -3.0, -4.0, -5.0]),
        &[(-1.0, 1.0); 5],
        "poly5",
    );
    let sys = load_family(Family::TrigChain, 6).unwrap();
    check::<6>(
        &sys,
        &sys.outputs()[0],
        &real(&[-1.0, -1.5, -2.0, -2.5, -3.0, -3.5]),
        &[(-1.0, 1.0); 6],
        "trig6",
    );
}

#[test]
fn parameter_functions_become_derived_constants() {
    // sqrt, sin and a half power of parameters: derived constants that are no Rust `const`
    // (a `let` in each function reading them) and C locals calling math.h
    let sys = brunovsky_plants::parse_system(
        r#"
name = "scaled pendulum"
states = ["th", "om"]
inputs = ["tau"]
output = "th"
[params]
g = 9.81
l = 0.75
c = 0.3
a = 0.4
[dynamics]
f = ["om", "-sqrt(g/l)*sin(th) - c*sin(a)*om + l^(3/2)*om^2"]
g = ["0", "1/(l*exp(a))"]
"#,
        "test",
    )
    .unwrap();
    let poles = real(&[-1.0, -2.0]);
    let (rust, c) = sources(&sys, &sys.outputs()[0], &poles, "t_pf");
    assert!(rust.contains("    let d") && rust.contains("M::sqrt("), "{rust}");
    assert!(c.contains("const double d") && c.contains("sqrt("), "{c}");
    compare::<2>(
        &sys,
        &sys.outputs()[0],
        &poles,
        &rust,
        &c,
        &[(-2.0, 2.0), (-2.0, 2.0)],
        "pf",
    );
}

#[test]
fn refusals_name_the_problem() {
    let sys = load_system(systems_dir().join("two_link_arm.toml")).unwrap();
    let e = generate(
        &sys,
        &Expr::symbol(&sys.states()[0]),
        &Placement::Gains(vec![]),
        &CodegenOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("single-input") && e.contains("2 inputs"), "{e}");
    let sys = FlexibleJoint::default().control_affine();
    let h = &sys.outputs()[0];
    let bad_prefix = CodegenOptions {
        lang: Lang::C,
        prefix: Some("9lives".into()),
    };
    let e = generate(&sys, h, &Placement::Gains(vec![-1.0; 4]), &bad_prefix)
        .unwrap_err()
        .to_string();
    assert!(e.contains("9lives") && e.contains("C identifier"), "{e}");
    let e = generate(
        &sys,
        h,
        &Placement::Gains(vec![-1.0; 3]),
        &CodegenOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("4 entries") && e.contains('3'), "{e}");
    let e = generate(
        &sys,
        h,
        &Placement::Poles(real(&[-1.0; 2])),
        &CodegenOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains('2') && e.contains('4'), "{e}");
    let rust_prefix = CodegenOptions {
        lang: Lang::Rust,
        prefix: Some("fj".into()),
    };
    assert!(generate(&sys, h, &Placement::Gains(vec![-1.0; 4]), &rust_prefix).is_err());
}

#[test]
fn the_summary_names_parameters_gains_and_the_singular_set() {
    let sys = load_system(systems_dir().join("khalil_13_1.toml")).unwrap();
    let c = generate(
        &sys,
        &sys.outputs()[0],
        &Placement::Poles(vec![Complex64::new(-1.0, 1.0), Complex64::new(-1.0, -1.0)]),
        &CodegenOptions::default(),
    )
    .unwrap();
    let mut want = String::new();
    let _ = write!(
        want,
        "static const double Khalil_Example_13_1_P_a = 1.0000000000000000e0; /* a */"
    );
    assert!(c.contains(&want), "{c}");
    assert!(
        c.contains("Poles of A_c + B_c k^T: -1+1i, -1-1i; k = (-2, -2)"),
        "{c}"
    );
    assert!(c.contains("u is undefined where L_g L_f^1 h ="), "{c}");
    assert!(
        c.contains("void Khalil_Example_13_1_u(const double *x, double *u)"),
        "{c}"
    );
}

/// The derived constants of the generated Rust (`/// `FORMULA``, `pub const Dj: f64 = …;`), as
/// (name, formula text with `k[i]` written `k_i`).
fn derived_consts(rust: &str) -> Vec<(String, String)> {
    let lines: Vec<&str> = rust.lines().collect();
    let mut out = Vec::new();
    for w in lines.windows(2) {
        if let (Some(doc), Some(def)) = (w[0].strip_prefix("/// `"), w[1].strip_prefix("pub const D")) {
            let name = format!("D{}", def.split(':').next().unwrap());
            let mut text = doc.trim_end_matches('`').to_string();
            if text.ends_with("DAG nodes)") {
                continue; // too long to print: the code line is the only formula
            }
            for i in 0..16 {
                text = text.replace(&format!("k[{i}]"), &format!("k_{i}"));
            }
            out.push((name, text));
        }
    }
    out
}

#[test]
fn derived_constants_equal_their_parameter_expressions() {
    // the file-level constants of the Rust file, compiled and printed, against their formula
    // (the comment above each) evaluated by the library with the parameters and gains: both
    // evaluate a formula of at most ~40 operations on values below ~1e3 in different orders, so
    // they agree to 1e-12 (1 + |v|); a formula that does not match its constant is off by O(1)
    let sys = FlexibleJoint::default().control_affine();
    let poles = real(&[-1.0, -2.0, -3.0, -4.0]);
    let (rust, _) = sources(&sys, &sys.outputs()[0], &poles, "t_dc");
    let consts = derived_consts(&rust);
    assert!(consts.len() >= 10, "derived constants expected:\n{rust}");
    // the summary and the comments print the parameters' and gains' names, no internal symbol
    assert!(!rust.contains("d#") && !rust.contains("k#"), "{rust}");
    let d = scratch_dir("dc_rs");
    std::fs::write(d.join("gen.rs"), &rust).unwrap();
    let mut main = String::from("#![allow(dead_code)]\nmod ctrl { include!(\"gen.rs\"); }\nfn main() {\n");
    for (name, _) in &consts {
        let _ = writeln!(main, "    println!(\"{{:016x}}\", ctrl::{name}.to_bits());");
    }
    main.push_str("}\n");
    std::fs::write(d.join("main.rs"), main).unwrap();
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    run(
        Command::new(&rustc).current_dir(&d).args([
            "--edition",
            "2021",
            "-D",
            "warnings",
            "-o",
            "driver",
            "main.rs",
        ]),
        "rustc (derived constants)",
    );
    let out = Command::new(d.join("driver")).output().unwrap();
    assert!(out.status.success());
    let got: Vec<f64> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|w| f64::from_bits(u64::from_str_radix(w, 16).unwrap()))
        .collect();
    std::fs::remove_dir_all(&d).unwrap();
    assert_eq!(got.len(), consts.len());
    let mut at: HashMap<brunovsky_sym::Symbol, f64> = HashMap::new();
    for (p, v) in sys.params() {
        at.insert(p.clone(), v.unwrap());
    }
    for (i, k) in chain_gains(&poles).unwrap().iter().enumerate() {
        at.insert(brunovsky_sym::Symbol::new(&format!("k_{i}")), *k);
    }
    for ((name, text), v) in consts.iter().zip(&got) {
        let want = brunovsky_sym::parse(text)
            .unwrap_or_else(|e| panic!("{name}: `{text}`: {e}"))
            .eval(&at)
            .unwrap();
        assert!(
            (want - v).abs() <= 1e-12 * (1.0 + want.abs()),
            "{name} = {v:e}, its formula `{text}` = {want:e}"
        );
    }
}

#[test]
fn edited_parameters_are_read_by_the_code() {
    // the named constants are what the code computes with: the generated files with two
    // parameters changed in place (K 10 -> 7.5, m 1 -> 1.25) agree with the library's controller
    // of the system with those values, to the tolerance of `check`
    let path = systems_dir().join("flexible_joint.toml");
    let sys = load_system(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let edited_text = text
        .replace("K  = 10.0", "K  = 7.5")
        .replace("m  = 1.0 ", "m  = 1.25");
    assert_ne!(edited_text, text);
    let edited = brunovsky_plants::parse_system(&edited_text, "edited flexible joint").unwrap();
    let poles = real(&[-1.0, -2.0, -3.0, -4.0]);
    let (rust, c) = sources(&sys, &sys.outputs()[0], &poles, "t_edit");
    let edit = |src: &str, pairs: &[(&str, &str)]| {
        let mut s = src.to_string();
        for (from, to) in pairs {
            assert!(s.contains(from), "`{from}` not in the generated file");
            s = s.replace(from, to);
        }
        s
    };
    let rust = edit(
        &rust,
        &[
            (
                "pub const P_K: f64 = 1.0000000000000000e1;",
                "pub const P_K: f64 = 7.5;",
            ),
            (
                "pub const P_m: f64 = 1.0000000000000000e0;",
                "pub const P_m: f64 = 1.25;",
            ),
        ],
    );
    let c = edit(
        &c,
        &[
            ("t_edit_P_K = 1.0000000000000000e1;", "t_edit_P_K = 7.5;"),
            ("t_edit_P_m = 1.0000000000000000e0;", "t_edit_P_m = 1.25;"),
        ],
    );
    compare::<4>(
        &edited,
        &edited.outputs()[0],
        &poles,
        &rust,
        &c,
        &[(-2.0, 2.0); 4],
        "edit",
    );
}

/// The arithmetic operators of the per-call statements (`rN = …`) of function `name`.
fn ops_of(src: &str, name: &str) -> (usize, usize) {
    let body: Vec<&str> = src
        .lines()
        .skip_while(|l| !l.starts_with(&format!("void {name}(const double *x")))
        .take_while(|l| *l != "}")
        .filter(|l| l.trim_start().starts_with("const double r"))
        .collect();
    let count = |op: &str| body.iter().map(|l| l.matches(op).count()).sum::<usize>();
    (
        count(" + ") + count(" - ") + count(" * ") + count(" / "),
        count(" / "),
    )
}

#[test]
fn named_constants_cost_what_the_folded_code_costs() {
    // per call, the code with named parameters does the arithmetic of the folded code (within
    // 10%) and divides by no parameter: the parameter-only parts are derived constants
    let sys = FlexibleJoint::default().control_affine();
    let h = Expr::symbol(&sys.states()[1]);
    let gains = Placement::Gains(vec![-24.0, -50.0, -35.0, -10.0]);
    let opts = CodegenOptions {
        lang: Lang::C,
        prefix: Some("fj".into()),
    };
    let named = generate(&sys, &h, &gains, &opts).unwrap();
    let folded = brunovsky_control::generate_folded(&sys, &h, &gains, &opts).unwrap();
    for f in ["fj_u", "fj_T", "fj_f"] {
        let ((n_named, div_named), (n_folded, _)) = (ops_of(&named, f), ops_of(&folded, f));
        // the folded `acc + c * t` is two operators, as `acc + d * t` is
        assert!(n_folded > 0, "{f}: no operators found in\n{folded}");
        assert!(
            n_named as f64 <= 1.1 * n_folded as f64 && div_named == 0,
            "{f}: {n_named} operators ({div_named} divisions) with named constants, {n_folded} folded"
        );
    }
}

//! `generate_folded` (`brunovsky codegen --fold`): the parameters and the gain folded into the
//! code. Its `u` is the controller's own regulation program (`FeedbackLinearizingController::
//! law_program`) printed as C / Rust, so compiled with IEEE semantics (`-std=c99`, no
//! `-ffast-math`; rustc never contracts) it computes `control(x)`; checked at seeded states to
//! $10^{-12}(1 + |u|)$ (the bound of the unfolded code's test) and, since the operations are the
//! same, bit for bit at every state where the platform libm (the C file's `sin`/`cos`, Rust's
//! `sin_cos`) and the library's `brunovsky_sym::math` give the same bits. The Rust file builds as a `#![no_std]` rlib with `-D warnings`, the C file with
//! `-Wall -Werror`, and neither defines the parameter constants or `K`.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

use brunovsky_control::{CodegenOptions, FeedbackLinearizingController, Placement, generate_folded};
use brunovsky_plants::FlexibleJoint;
use brunovsky_sym::zero::SplitMix64;
use brunovsky_sym::{Lang, math};
use nalgebra::Vector4;

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brunovsky_codegen_folded_{}_{tag}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ok(cmd: &mut Command, what: &str) {
    let out = cmd.output().unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(
        out.status.success(),
        "{what} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

const GAINS: [f64; 4] = [-24.0, -50.0, -35.0, -10.0];

#[test]
fn folded_c_and_rust_compute_the_controllers_u() {
    let sys = FlexibleJoint::default().control_affine();
    let h = sys.outputs()[0].clone();
    let placement = Placement::Gains(GAINS.to_vec());
    let c = generate_folded(
        &sys,
        &h,
        &placement,
        &CodegenOptions {
            lang: Lang::C,
            prefix: Some("fj".into()),
        },
    )
    .unwrap();
    assert!(
        !c.contains("fj_P_") && !c.contains("fj_K["),
        "folded: no constants"
    );
    assert!(c.contains("Folded into the code: the parameters"));
    let rust = generate_folded(
        &sys,
        &h,
        &placement,
        &CodegenOptions {
            lang: Lang::Rust,
            prefix: None,
        },
    )
    .unwrap();
    assert!(!rust.contains("pub const K") && !rust.contains("pub const P_"));

    let ctrl = FeedbackLinearizingController::<4>::new(
        &brunovsky_lie::FeedbackLinearization::new(&sys, &h).unwrap(),
        Vector4::from(GAINS),
    )
    .unwrap();
    let mut r = SplitMix64::new(0x15_3001);
    let xs: Vec<[f64; 4]> = (0..64)
        .map(|_| {
            [
                r.uniform(-1.5, 1.5),
                r.uniform(-1.5, 1.5),
                r.uniform(-3.0, 3.0),
                r.uniform(-3.0, 3.0),
            ]
        })
        .collect();
    let want: Vec<f64> = xs.iter().map(|x| ctrl.control(&Vector4::from(*x))).collect();
    let input: String = xs
        .iter()
        .map(|x| {
            x.iter()
                .map(|v| format!("{:016x}", v.to_bits()))
                .collect::<Vec<_>>()
                .join(" ")
                + "\n"
        })
        .collect();
    let check = |exe: PathBuf, what: &str| {
        let mut child = Command::new(exe)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        child.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
        let out = child.wait_with_output().unwrap();
        assert!(out.status.success(), "{what}");
        let got: Vec<f64> = String::from_utf8(out.stdout)
            .unwrap()
            .split_whitespace()
            .map(|w| f64::from_bits(u64::from_str_radix(w, 16).unwrap()))
            .collect();
        assert_eq!(got.len(), want.len(), "{what}");
        for (i, (a, b)) in want.iter().zip(&got).enumerate() {
            assert!(
                (a - b).abs() <= 1e-12 * (1.0 + a.abs()),
                "{what}: state {i}: {a} vs {b}"
            );
        }
        // Bit for bit where both sides' sine and cosine agree: the library's are
        // `brunovsky_sym::math` (musl's), the compiled files' the platform libm's (the C file's
        // math.h, the Rust driver's `f64::sin_cos`), which differ in the last bit for a few per
        // cent of arguments. The flexible joint's u takes sin and cos of states only, so a state
        // whose every entry gets the same bits from both libms has the same operations on the
        // same values.
        let mut compared = 0;
        for (i, ((a, b), x)) in want.iter().zip(&got).zip(&xs).enumerate() {
            let libms_agree = x.iter().all(|&v| {
                let (s, c) = math::sin_cos(v);
                let (s_std, c_std) = v.sin_cos();
                s.to_bits() == s_std.to_bits() && c.to_bits() == c_std.to_bits()
            });
            if libms_agree {
                compared += 1;
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "{what}: state {i} ({x:?}): the same operations give the same bits"
                );
            }
        }
        eprintln!(
            "{what}: {compared}/{} states bit-identical to control(x) (the others: libms differ)",
            want.len()
        );
        assert!(
            2 * compared >= want.len(),
            "{what}: only {compared} states compared bit for bit"
        );
    };

    // Rust: a no_std rlib and a std driver
    let d = dir("rs");
    std::fs::write(d.join("gen.rs"), &rust).unwrap();
    std::fs::write(d.join("lib.rs"), "#![no_std]\ninclude!(\"gen.rs\");\n").unwrap();
    std::fs::write(
        d.join("main.rs"),
        r#"use std::io::BufRead;
struct M;
impl ctrl::Math for M {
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
        println!("{:016x}", ctrl::u::<M>(&x)[0].to_bits());
    }
}
"#,
    )
    .unwrap();
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    ok(
        Command::new(&rustc).current_dir(&d).args([
            "--edition",
            "2021",
            "--crate-type",
            "rlib",
            "--crate-name",
            "ctrl",
            "-C",
            "opt-level=2",
            "-D",
            "warnings",
            "lib.rs",
        ]),
        "rustc (folded no_std rlib)",
    );
    ok(
        Command::new(&rustc).current_dir(&d).args([
            "--edition",
            "2021",
            "-C",
            "opt-level=2",
            "--extern",
            "ctrl=libctrl.rlib",
            "-o",
            "driver",
            "main.rs",
        ]),
        "rustc (driver)",
    );
    check(d.join("driver"), "folded Rust");
    std::fs::remove_dir_all(&d).unwrap();

    // C, when a compiler is present
    if Command::new("cc").arg("--version").output().is_err() {
        eprintln!("codegen_folded: no `cc` on PATH, the C check is skipped");
        return;
    }
    let d = dir("c");
    std::fs::write(d.join("gen.c"), &c).unwrap();
    std::fs::write(
        d.join("main.c"),
        r#"#include <stdio.h>
#include <string.h>
#include "gen.c"
int main(void) {
    double x[4], u[1];
    for (;;) {
        for (int i = 0; i < 4; i++) {
            unsigned long long b;
            if (scanf("%llx", &b) != 1) return 0;
            memcpy(&x[i], &b, 8);
        }
        fj_u(x, u);
        unsigned long long b; memcpy(&b, &u[0], 8); printf("%016llx\n", b);
    }
}
"#,
    )
    .unwrap();
    ok(
        Command::new("cc").current_dir(&d).args([
            "-std=c99", "-O2", "-Wall", "-Werror", "-o", "driver", "main.c", "-lm",
        ]),
        "cc (folded C)",
    );
    check(d.join("driver"), "folded C");
    std::fs::remove_dir_all(&d).unwrap();
}

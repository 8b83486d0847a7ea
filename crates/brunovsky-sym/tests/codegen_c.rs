//! `Compiled::to_c` compiled with the system C compiler (`cc`, when present) and run, against the
//! interpreter at seeded points: equal to 1e-12 relative (the arithmetic rounds identically
//! without contraction; only the C library's `sin`/`cos`/`pow`… may differ from Rust's, each by
//! at most an ulp or so, amplified by at most the few tens of operations after them).

mod common;

use std::fmt::Write as _;
use std::process::Command;

use brunovsky_sym::zero::SplitMix64;
use brunovsky_sym::{Compiled, Symbol, compile, parse};

/// Compiles `progs` into one C program that prints every output at every point (`%.17g`, which
/// reads back exactly) and returns the values, or `None` when no C compiler is installed.
fn run_c(progs: &[&Compiled], pts: &[Vec<Vec<f64>>]) -> Option<Vec<Vec<Vec<f64>>>> {
    if Command::new("cc").arg("--version").output().is_err() {
        eprintln!("codegen_c: no `cc` on PATH, the C comparison is skipped");
        return None;
    }
    let mut src = String::from("#include <math.h>\n#include <stdio.h>\n\n");
    for (i, p) in progs.iter().enumerate() {
        src.push_str(&p.to_c(&format!("prog{i}")));
        src.push('\n');
    }
    src.push_str("int main(void)\n{\n    double out[64];\n");
    for (i, (p, pts)) in progs.iter().zip(pts).enumerate() {
        for x in pts {
            let xs: Vec<String> = x.iter().map(|v| format!("{v:.17e}")).collect();
            let _ = writeln!(
                src,
                "    {{ const double x[] = {{{}}}; prog{i}(x, out); for (int k = 0; k < {}; k++) printf(\"%.17g\\n\", out[k]); }}",
                if xs.is_empty() {
                    "0".to_string()
                } else {
                    xs.join(", ")
                },
                p.n_outputs()
            );
        }
    }
    src.push_str("    return 0;\n}\n");
    let dir = std::env::temp_dir().join(format!("brunovsky_codegen_c_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (c, exe) = (dir.join("prog.c"), dir.join("prog"));
    std::fs::write(&c, &src).unwrap();
    let st = Command::new("cc")
        .args(["-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Werror", "-o"])
        .arg(&exe)
        .arg(&c)
        .arg("-lm")
        .status()
        .unwrap();
    assert!(st.success(), "cc failed on {}", c.display());
    let out = Command::new(&exe).output().unwrap();
    assert!(out.status.success());
    std::fs::remove_dir_all(&dir).unwrap();
    let mut vals = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| l.trim().parse::<f64>().unwrap_or(f64::NAN))
        .collect::<Vec<f64>>()
        .into_iter();
    Some(
        progs
            .iter()
            .zip(pts)
            .map(|(p, pts)| {
                pts.iter()
                    .map(|_| (0..p.n_outputs()).map(|_| vals.next().unwrap()).collect())
                    .collect()
            })
            .collect(),
    )
}

#[test]
fn generated_c_matches_the_interpreter() {
    let (x, f, g) = common::flexible_joint();
    let params = ["J1", "J2", "F1", "F2", "K", "N", "m", "g", "d"].map(Symbol::new);
    let mut outs = f.clone();
    outs.extend(common::bracket(&f, &g, &x));
    let inputs: Vec<Symbol> = x.iter().chain(params.iter()).cloned().collect();
    let fj = compile(&outs, &inputs).unwrap();
    let s = [Symbol::new("x"), Symbol::new("y")];
    let misc = compile(
        &[
            parse("x^(1/3) + sqrt(y^2 + 1)^3 - abs(x)/exp(y)").unwrap(),
            parse("tan(x/4) + ln(y^2 + 2)*cos(x) - 3*sin(x)*cos(x)").unwrap(),
            parse("-(x + y)^-2 + pi").unwrap(),
            parse("y").unwrap(),
        ],
        &s,
    )
    .unwrap();
    let mut r = SplitMix64::new(0x15_0c0d);
    let pts_fj: Vec<Vec<f64>> = (0..20)
        .map(|_| {
            (0..inputs.len())
                .map(|i| {
                    if i < 4 {
                        r.uniform(-3.0, 3.0)
                    } else {
                        r.uniform(0.5, 2.0)
                    }
                })
                .collect()
        })
        .collect();
    let pts_misc: Vec<Vec<f64>> = (0..20)
        .map(|_| vec![r.uniform(0.1, 2.0), r.uniform(-2.0, 2.0)])
        .collect();
    let progs = [&fj, &misc];
    let pts = [pts_fj, pts_misc];
    let Some(c) = run_c(&progs, &pts) else { return };
    let mut exact = 0usize;
    let mut total = 0usize;
    for ((p, pts), cvals) in progs.iter().zip(&pts).zip(&c) {
        let mut ws = vec![0.0; p.workspace_len()];
        let mut out = vec![0.0; p.n_outputs()];
        for (x, cv) in pts.iter().zip(cvals) {
            p.eval(x, &mut ws, &mut out);
            for (i, (a, b)) in out.iter().zip(cv).enumerate() {
                assert!(a.is_finite(), "output {i} at {x:?} is {a}");
                assert!(
                    (a - b).abs() <= 1e-12 * a.abs().max(1.0),
                    "output {i} at {x:?}: Rust {a:e}, C {b:e}"
                );
                exact += usize::from(a.to_bits() == b.to_bits());
                total += 1;
            }
        }
    }
    println!("{exact} of {total} outputs bit-identical between C and the interpreter");
}

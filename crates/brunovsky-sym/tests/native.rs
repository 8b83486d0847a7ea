//! The native backend against the interpreter: the same operations in the same order, so the
//! results must be equal bit for bit (NaN compared as "both NaN": the payload is not part of the
//! contract). Random programs come from a fixed seed.
#![cfg(feature = "jit")]

mod common;

use brunovsky_sym::zero::SplitMix64;
use brunovsky_sym::{
    Backend, Compiled, Evaluate, Expr, FastProgram, NativeProgram, Rational, Symbol, compile, parse,
};

const NAMES: [&str; 3] = ["x", "y", "z"];

fn syms() -> Vec<Symbol> {
    NAMES.iter().map(|n| Symbol::new(n)).collect()
}

fn below(r: &mut SplitMix64, n: u64) -> u64 {
    r.next_u64() % n
}

fn leaf(r: &mut SplitMix64) -> Expr {
    match below(r, 8) {
        0..=3 => Expr::sym(NAMES[below(r, 3) as usize]),
        4 | 5 => Expr::int(below(r, 9) as i64 - 4),
        6 => Expr::rational(below(r, 11) as i64 - 5, 1 + below(r, 4) as i64).unwrap(),
        _ => Expr::pi(),
    }
}

/// A random tree with `ops` operations over every operation the compiler lowers (sums with
/// coefficients, products with negative and half-integer powers, every function).
fn tree(r: &mut SplitMix64, ops: usize) -> Expr {
    if ops == 0 {
        return leaf(r);
    }
    let binary = |r: &mut SplitMix64| {
        let left = below(r, ops as u64) as usize;
        (tree(r, left), tree(r, ops - 1 - left))
    };
    match below(r, 22) {
        0..=3 => {
            let (a, b) = binary(r);
            a + b * Expr::rational(below(r, 7) as i64 - 3, 2).unwrap()
        }
        4 | 5 => {
            let (a, b) = binary(r);
            a - b
        }
        6..=9 => {
            let (a, b) = binary(r);
            a * b
        }
        10 | 11 => {
            let (a, b) = binary(r);
            a.checked_div(&b).unwrap_or(a)
        }
        12 | 13 => {
            let a = tree(r, ops - 1);
            let n = below(r, 9) as i64 - 3;
            a.checked_powi(n).unwrap_or(a)
        }
        14 => tree(r, ops - 1).sin(),
        15 => tree(r, ops - 1).cos(),
        16 => (tree(r, ops - 1) * Expr::rational(1, 4).unwrap()).exp(),
        17 => tree(r, ops - 1).ln(),
        18 => tree(r, ops - 1).sqrt(),
        19 => tree(r, ops - 1).tan(),
        20 => tree(r, ops - 1).abs(),
        _ => {
            let a = tree(r, ops - 1);
            // a^(k/3) (powf) or a^(k/2) (sqrt and multiplications)
            let e = Rational::new(below(r, 7) as i128 - 3, 2 + below(r, 2) as i128).unwrap();
            Expr::checked_pow_rat(&a, e).unwrap_or(a)
        }
    }
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// Evaluates `prog` on both backends at `pts` and asserts equal bits.
fn assert_bitwise(prog: &Compiled, pts: &[Vec<f64>], what: &str) {
    let native = NativeProgram::new(prog).unwrap();
    assert_eq!(
        (native.n_inputs(), native.n_outputs(), native.scratch_len()),
        (prog.n_inputs(), prog.n_outputs(), prog.workspace_len())
    );
    let mut ws = vec![0.0; prog.workspace_len()];
    // scratch starts as garbage: the contract says its contents do not matter
    let mut scratch = vec![f64::NAN; native.scratch_len()];
    let (mut a, mut b) = (vec![0.0; prog.n_outputs()], vec![0.0; prog.n_outputs()]);
    for p in pts {
        prog.eval(p, &mut ws, &mut a);
        native.eval(p, &mut scratch, &mut b);
        for (i, (u, v)) in a.iter().zip(&b).enumerate() {
            assert!(
                same(*u, *v),
                "{what}: output {i} at {p:?}: interpreter {u:e}, native {v:e}"
            );
        }
    }
}

#[test]
fn random_programs_equal_the_interpreter_bit_for_bit() {
    let mut r = SplitMix64::new(0x15_0001);
    let s = syms();
    let mut finite = 0usize;
    for case in 0..300 {
        let n_out = 1 + below(&mut r, 5) as usize;
        let es: Vec<Expr> = (0..n_out)
            .map(|_| {
                let ops = below(&mut r, 25) as usize;
                tree(&mut r, ops)
            })
            .collect();
        let prog = compile(&es, &s).unwrap();
        let pts: Vec<Vec<f64>> = (0..5)
            .map(|_| (0..3).map(|_| r.uniform(-2.0, 2.0)).collect())
            .collect();
        let mut ws = vec![0.0; prog.workspace_len()];
        let mut out = vec![0.0; n_out];
        prog.eval(&pts[0], &mut ws, &mut out);
        finite += out.iter().filter(|v| v.is_finite()).count();
        assert_bitwise(&prog, &pts, &format!("case {case}: {es:?}"));
    }
    // the comparison is not vacuous: most outputs are ordinary numbers
    assert!(finite > 300, "only {finite} finite outputs");
}

#[test]
fn flexible_joint_brackets_equal_the_interpreter() {
    let (x, f, g) = common::flexible_joint();
    let params = ["J1", "J2", "F1", "F2", "K", "N", "m", "g", "d"].map(Symbol::new);
    let mut ad = g.clone();
    let mut outs = g.clone();
    for _ in 0..3 {
        ad = common::bracket(&f, &ad, &x);
        outs.extend(ad.iter().cloned());
    }
    outs.extend(f.iter().cloned());
    let inputs: Vec<Symbol> = x.iter().chain(params.iter()).cloned().collect();
    let prog = compile(&outs, &inputs).unwrap();
    let mut r = SplitMix64::new(0x15_0002);
    let pts: Vec<Vec<f64>> = (0..50)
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
    assert_bitwise(&prog, &pts, "flexible joint ad_f^k g");
}

#[test]
fn long_programs_are_split_and_still_equal() {
    // 1200 outputs sum_k c_k sin(k x + y) z^k: several thousand instructions, so several chunks,
    // with registers of early chunks read by late ones (the common sin, cos, powers of z)
    let s = syms();
    let (x, y, z) = (Expr::sym("x"), Expr::sym("y"), Expr::sym("z"));
    let terms: Vec<Expr> = (1..=1200)
        .map(|k| {
            let kk = Expr::int(k);
            (&kk * &x + &y).sin() * z.clone().powi(k % 7) + (&x * &y).cos() / &kk
        })
        .collect();
    let prog = compile(&terms, &s).unwrap();
    let native = NativeProgram::new(&prog).unwrap();
    assert!(
        native.n_chunks() >= 2,
        "{} ops in {} chunks",
        prog.n_ops(),
        native.n_chunks()
    );
    let mut r = SplitMix64::new(0x15_0003);
    let pts: Vec<Vec<f64>> = (0..5)
        .map(|_| (0..3).map(|_| r.uniform(-2.0, 2.0)).collect())
        .collect();
    assert_bitwise(&prog, &pts, "1200 outputs");
}

#[test]
fn outputs_that_are_inputs_or_constants() {
    let s = syms();
    let es = [
        parse("z").unwrap(),
        parse("7/2").unwrap(),
        parse("x").unwrap(),
        parse("pi").unwrap(),
    ];
    let prog = compile(&es, &s).unwrap();
    let native = NativeProgram::new(&prog).unwrap();
    let mut scratch = vec![0.0; native.scratch_len()];
    let mut out = [0.0; 4];
    native.eval(&[1.5, 2.5, -3.5], &mut scratch, &mut out);
    assert_eq!(out, [-3.5, 3.5, 1.5, std::f64::consts::PI]);
    // a program with no inputs
    let prog = compile(&[parse("sin(1/3)").unwrap()], &[]).unwrap();
    let native = NativeProgram::new(&prog).unwrap();
    let mut out = [0.0];
    native.eval(&[], &mut vec![0.0; native.scratch_len()], &mut out);
    assert_eq!(out[0], (1.0f64 / 3.0).sin());
}

#[test]
fn fast_program_is_native_and_batches() {
    let s = syms();
    let es = [
        parse("x*sin(y) - z^2").unwrap(),
        parse("exp(x)/(1 + y^2)").unwrap(),
    ];
    let prog = compile(&es, &s).unwrap();
    let fast = FastProgram::new(prog.clone());
    assert_eq!(fast.backend(), Backend::Native);
    assert_eq!(
        FastProgram::interpreted(prog.clone()).backend(),
        Backend::Interpreter
    );
    let mut r = SplitMix64::new(0x15_0004);
    let pts: Vec<f64> = (0..30).map(|_| r.uniform(-2.0, 2.0)).collect();
    let mut scratch = vec![0.0; fast.scratch_len()];
    let mut batch = vec![0.0; 20];
    fast.eval_batch(&pts, &mut scratch, &mut batch);
    let mut ws = vec![0.0; prog.workspace_len()];
    for j in 0..10 {
        let mut one = [0.0; 2];
        prog.eval(&pts[3 * j..3 * j + 3], &mut ws, &mut one);
        assert_eq!(one[0].to_bits(), batch[2 * j].to_bits());
        assert_eq!(one[1].to_bits(), batch[2 * j + 1].to_bits());
    }
}

#[test]
#[should_panic(expected = "scratch has the wrong length")]
fn native_eval_checks_lengths() {
    let prog = compile(&[parse("x + 1").unwrap()], &[Symbol::new("x")]).unwrap();
    let native = NativeProgram::new(&prog).unwrap();
    native.eval(&[1.0], &mut [], &mut [0.0]);
}

#[test]
#[should_panic(expected = "eval_batch")]
fn eval_batch_checks_lengths() {
    let prog = compile(&[parse("x + 1").unwrap()], &[Symbol::new("x")]).unwrap();
    let fast = FastProgram::new(prog);
    let mut s = vec![0.0; fast.scratch_len()];
    fast.eval_batch(&[1.0, 2.0], &mut s, &mut [0.0]);
}

#[test]
fn native_is_send_sync_and_clones_share_code() {
    fn check<T: Send + Sync + Clone>() {}
    check::<NativeProgram>();
    check::<FastProgram>();
    let prog = compile(&[parse("x^2").unwrap()], &[Symbol::new("x")]).unwrap();
    let a = NativeProgram::new(&prog).unwrap();
    let b = a.clone();
    drop(a);
    let mut out = [0.0];
    b.eval(&[3.0], &mut [0.0; 8][..prog.workspace_len()], &mut out);
    assert_eq!(out[0], 9.0);
    // evaluated from several threads at once
    std::thread::scope(|sc| {
        for t in 0..2 {
            let b = &b;
            sc.spawn(move || {
                let mut s = vec![0.0; b.scratch_len()];
                let mut o = [0.0];
                for i in 0..1000 {
                    let x = (t * 1000 + i) as f64;
                    b.eval(&[x], &mut s, &mut o);
                    assert_eq!(o[0], x * x);
                }
            });
        }
    });
}

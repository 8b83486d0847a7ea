//! `FastProgram::call` (no caller scratch) against the interpreter, bit for bit: one-chunk native
//! code through its direct entry (no scratch at all, calls scheduled first), a program of several
//! chunks and the interpreter through the per-thread scratch; and the refusals of wrong lengths.
#![cfg(feature = "jit")]

use brunovsky_sym::zero::SplitMix64;
use brunovsky_sym::{Backend, Compiled, Expr, FastProgram, NativeProgram, Symbol, compile, parse};

fn syms() -> Vec<Symbol> {
    ["x", "y", "z"].iter().map(|n| Symbol::new(n)).collect()
}

/// Equal bits, or both NaN (the payload is not part of the contract).
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// `call` on the native program and on the interpreter equals `Compiled::eval` at `pts`.
fn assert_call_bitwise(prog: &Compiled, pts: &[[f64; 3]], what: &str) {
    let fast = FastProgram::new(prog.clone());
    assert_eq!(fast.backend(), Backend::Native, "{what}");
    let interp = FastProgram::interpreted(prog.clone());
    let mut ws = vec![0.0; prog.workspace_len()];
    let n = prog.n_outputs();
    let (mut want, mut got, mut got_i) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for p in pts {
        prog.eval(p, &mut ws, &mut want);
        fast.call(p, &mut got);
        interp.call(p, &mut got_i);
        for i in 0..n {
            assert!(
                same(want[i], got[i]) && same(want[i], got_i[i]),
                "{what}: output {i} at {p:?}: interpreter {:e}, native call {:e}, interpreted call {:e}",
                want[i],
                got[i],
                got_i[i]
            );
        }
    }
}

fn points(seed: u64, k: usize) -> Vec<[f64; 3]> {
    let mut r = SplitMix64::new(seed);
    (0..k)
        .map(|_| [r.uniform(-2.0, 2.0), r.uniform(-2.0, 2.0), r.uniform(0.1, 2.0)])
        .collect()
}

#[test]
fn call_of_small_programs_with_calls_equals_the_interpreter() {
    // calls (sin_cos, exp, ln, tan, powf) with arguments that are inputs, intermediate values and
    // results of other calls: the native code moves each call up to its argument
    let exprs = [
        "x^2*sin(y) + cos(y)*z - exp(x/3)",
        "sin(cos(x) + y) * ln(z) + tan(x*y/5)",
        "z^(1/3) * sin(x + y) - cos(x + y)/(1 + z)",
        "exp(sin(z)) + 2*x - y",
    ];
    let es: Vec<Expr> = exprs.iter().map(|e| parse(e).unwrap()).collect();
    let prog = compile(&es, &syms()).unwrap();
    assert!(!NativeProgram::new(&prog).unwrap().needs_scratch());
    assert_call_bitwise(&prog, &points(0x15_1001, 200), "small programs");
    // the same through eval_without_scratch
    let native = NativeProgram::new(&prog).unwrap();
    let mut ws = vec![0.0; prog.workspace_len()];
    let (mut a, mut b) = ([0.0; 4], [0.0; 4]);
    for p in points(0x15_1002, 50) {
        prog.eval(&p, &mut ws, &mut a);
        native.eval_without_scratch(&p, &mut b);
        assert!(a.iter().zip(&b).all(|(u, v)| same(*u, *v)), "{a:?} vs {b:?}");
    }
}

#[test]
fn call_of_a_program_of_several_chunks_uses_a_scratch_and_is_equal() {
    let (x, y, z) = (Expr::sym("x"), Expr::sym("y"), Expr::sym("z"));
    let terms: Vec<Expr> = (1..=1200)
        .map(|k| {
            let kk = Expr::int(k);
            (&kk * &x + &y).sin() * z.clone().powi(k % 7) + (&x * &y).cos() / &kk
        })
        .collect();
    let prog = compile(&terms, &syms()).unwrap();
    assert!(NativeProgram::new(&prog).unwrap().needs_scratch());
    assert_call_bitwise(&prog, &points(0x15_1003, 4), "1200 outputs");
}

#[test]
#[should_panic(expected = "one chunk needed")]
fn eval_without_scratch_refuses_several_chunks() {
    let x = Expr::sym("x");
    let terms: Vec<Expr> = (1..=1200).map(|k| (Expr::int(k) * &x).sin()).collect();
    let prog = compile(&terms, &syms()).unwrap();
    let native = NativeProgram::new(&prog).unwrap();
    native.eval_without_scratch(&[1.0, 2.0, 3.0], &mut vec![0.0; 1200]);
}

#[test]
#[should_panic(expected = "FastProgram::call")]
fn call_checks_lengths() {
    let prog = compile(&[parse("x + 1").unwrap()], &[Symbol::new("x")]).unwrap();
    FastProgram::new(prog).call(&[1.0, 2.0], &mut [0.0]);
}

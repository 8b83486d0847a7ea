//! Shared fixture: the flexible-joint arm of the homework (seed 000, eq. (1)).

use brunovsky_sym::{Expr, Symbol};

/// States `x1..x4` = (q1, q2, q1', q2') and the drift `f(x)` and input field `g(x)` of
/// $J_1 \ddot q_1 + F_1 \dot q_1 + \frac{K}{N}(q_2 - q_1/N) = \tau$,
/// $J_2 \ddot q_2 + F_2 \dot q_2 + K(q_2 - q_1/N) = -m g d \cos q_2$.
#[allow(dead_code)]
pub fn flexible_joint() -> (Vec<Symbol>, Vec<Expr>, Vec<Expr>) {
    let x: Vec<Symbol> = (1..=4).map(|i| Symbol::new(&format!("x{i}"))).collect();
    let [x1, x2, x3, x4] = [0, 1, 2, 3].map(|i| Expr::symbol(&x[i]));
    let p = |n: &str| Expr::sym(n);
    let (j1, j2, f1, f2, k, n, m, g, d) = (
        p("J1"),
        p("J2"),
        p("F1"),
        p("F2"),
        p("K"),
        p("N"),
        p("m"),
        p("g"),
        p("d"),
    );
    let spring = &x2 - &x1 / &n;
    let f = vec![
        x3.clone(),
        x4.clone(),
        (-(&f1 * &x3) - &k / &n * &spring) / &j1,
        (-(&f2 * &x4) - &k * &spring - &m * &g * &d * x2.cos()) / &j2,
    ];
    let gv = vec![Expr::zero(), Expr::zero(), Expr::one() / &j1, Expr::zero()];
    (x, f, gv)
}

/// `[f, g] = (dg/dx) f - (df/dx) g` (the convention of `ARCHITECTURE.md`).
#[allow(dead_code)]
pub fn bracket(f: &[Expr], g: &[Expr], x: &[Symbol]) -> Vec<Expr> {
    let jf = brunovsky_sym::jacobian(f, x);
    let jg = brunovsky_sym::jacobian(g, x);
    (0..f.len())
        .map(|i| {
            Expr::sum(
                (0..x.len())
                    .map(|j| &jg[i][j] * &f[j] - &jf[i][j] * &g[j])
                    .collect::<Vec<_>>(),
            )
        })
        .collect()
}

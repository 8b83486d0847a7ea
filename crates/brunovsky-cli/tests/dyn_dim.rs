//! `simulate` and `sweep poles` on a 10-state system file (beyond the old fixed-size limits
//! of 8 and 6 states), checked against an independent computation: in the Brunovsky
//! coordinates $z = T(x)$ the closed loop is linear, $z(t) = e^{A_{cl} t} z_0$, with $A_{cl}$
//! the companion matrix of $\prod_i (s - p_i)$. The test computes $T$ from the formulas of
//! `tests/data/chain10.toml` (not from the derived tuple), the gains by expanding the
//! polynomial and $e^{A_{cl} t}$ with nalgebra, and compares with the CLI's trajectory.

mod common;

use common::{json, text};
use nalgebra::{DMatrix, DVector};

const SYSTEM: &str = "crates/brunovsky-cli/tests/data/chain10.toml";
const X0: [f64; 10] = [0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1];
const POLES: [f64; 10] = [-1.0, -1.2, -1.4, -1.6, -1.8, -2.0, -2.2, -2.4, -2.6, -2.8];
const RTOL: f64 = 1e-10;
const ATOL: f64 = 1e-12;

fn poles_arg(scale: f64) -> String {
    POLES
        .iter()
        .map(|p| format!("{}", p * scale))
        .collect::<Vec<_>>()
        .join(",")
}

fn x0_arg() -> String {
    X0.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(",")
}

/// $T(x)$ of the chain, by hand (the data file's comment).
fn t_of_x(x: &[f64]) -> DVector<f64> {
    let mut z = DVector::from_column_slice(x);
    z[8] = x[8] + x[7].sin() / 10.0;
    z[9] = x[9] + x[8] * x[8] / 10.0 + x[7].cos() * (x[8] + x[7].sin() / 10.0) / 10.0;
    z
}

/// $A_c + B_c k^\top$ for poles `p`: companion matrix of $\prod (s - p_i) = s^n + \sum a_j s^j$,
/// last row $-a_0, \dots, -a_{n-1}$.
fn a_cl(p: &[f64]) -> DMatrix<f64> {
    let n = p.len();
    // coefficients of the monic polynomial, lowest degree first
    let mut c = vec![1.0];
    for &r in p {
        let mut next = vec![0.0; c.len() + 1];
        for (j, cj) in c.iter().enumerate() {
            next[j + 1] += cj;
            next[j] -= r * cj;
        }
        c = next;
    }
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n - 1 {
        a[(i, i + 1)] = 1.0;
    }
    for j in 0..n {
        a[(n - 1, j)] = -c[j];
    }
    a
}

fn solver_args() -> Vec<String> {
    [
        "--solver",
        "dp45",
        "--rtol",
        &RTOL.to_string(),
        "--atol",
        &ATOL.to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

#[test]
fn simulate_a_ten_state_file_follows_the_exact_linear_closed_loop() {
    let (x0, poles) = (x0_arg(), poles_arg(1.0));
    let mut args: Vec<String> = ["simulate", SYSTEM, "--x0", &x0, "--poles", &poles, "--t-end", "6"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    args.extend(solver_args());
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let summary = json(&[argv.as_slice(), &["--format", "json"]].concat());
    assert_eq!(summary["completed"], true);
    assert_eq!(summary["follows_linear_model"], true);
    let steps = summary["stats"]["steps"].as_u64().expect("steps") as f64;
    let csv = text(&[argv.as_slice(), &["--format", "csv", "--dt-out", "0.05"]].concat());
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    assert_eq!(header.len(), 1 + 10 + 10 + 10 + 1, "{header:?}");
    assert_eq!(header[10], "x10");
    assert_eq!(header[30], "z10");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().expect("a number")).collect())
        .collect();
    assert_eq!(rows.len(), 121);
    let a = a_cl(&POLES);
    let z0 = t_of_x(&X0);
    // the error model: DP45 keeps each step's local error below rtol |z| + atol and the loop
    // contracts, so the global error stays below steps * (rtol max|z| + atol)
    let z_max = rows
        .iter()
        .map(|r| t_of_x(&r[1..11]).amax())
        .fold(0.0f64, f64::max);
    let tol = steps * (RTOL * z_max + ATOL);
    assert!(
        tol < 1e-5,
        "the bound must be tight enough to mean something: {tol}"
    );
    let mut worst = 0.0f64;
    for r in &rows {
        let t = r[0];
        let x = &r[1..11];
        let exact = (&a * t).exp() * &z0;
        let t_hand = t_of_x(x);
        // the CLI's T(x) column is the derived tuple: the hand formulas agree to rounding
        for i in 0..10 {
            assert!(
                (r[11 + i] - t_hand[i]).abs() <= 1e-12 * (1.0 + t_hand[i].abs()),
                "t = {t}: T{}",
                i + 1
            );
        }
        let d = (&t_hand - &exact).amax();
        worst = worst.max(d);
        assert!(d <= tol, "t = {t}: |T(x(t)) - exp(A t) z0| = {d:e} > {tol:e}");
        // and the integrated linear model beside it
        let zm = DVector::from_column_slice(&r[21..31]);
        assert!((&zm - &exact).amax() <= tol, "t = {t}: linear model column");
    }
    // the loop really moved: z decays from |z0| = 0.2 by orders of magnitude
    let last = &rows[rows.len() - 1];
    assert!(t_of_x(&last[1..11]).amax() < 0.2 * 0.6, "{last:?}");
    assert!(worst > 0.0);
}

#[test]
fn sweep_poles_on_a_ten_state_file_settles_as_the_exact_linear_loop() {
    let (x0, poles) = (x0_arg(), poles_arg(1.0));
    let mut args: Vec<String> = [
        "sweep", "poles", SYSTEM, "--x0", &x0, "--poles", &poles, "--scale", "1..2:3", "--t-end", "20",
        "--quiet", "--format", "json",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    args.extend(solver_args());
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = text(&argv);
    let rows: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    assert_eq!(rows.len(), 3);
    // the grid of the sweep: 2001 points over [0, 20], t_j = j / 100
    let grid: Vec<f64> = (0..=2000).map(|j| j as f64 / 100.0).collect();
    let z0 = t_of_x(&X0);
    let band = 0.02 * z0[0].abs();
    let mut previous = f64::INFINITY;
    for (row, scale) in rows.iter().zip([1.0, 1.5, 2.0]) {
        assert_eq!(row["scale"].as_f64(), Some(scale));
        assert_eq!(row["converged"], true, "{row}");
        let scaled: Vec<f64> = POLES.iter().map(|p| p * scale).collect();
        let a = a_cl(&scaled);
        let y: Vec<f64> = grid.iter().map(|t| ((&a * *t).exp() * &z0)[0].abs()).collect();
        // exact settling time: the first grid time after which |y| stays in the band
        let last_out = y
            .iter()
            .rposition(|&v| v > band)
            .expect("y(0) is outside the band");
        let exact = grid[last_out + 1];
        let got = row["settling_time"].as_f64().expect("a settling time");
        // the integrated y differs from the exact one by far less than the band, so the two
        // settle at the same grid point unless y crosses the band within that difference of
        // a grid value: allow one grid step
        assert!(
            (got - exact).abs() <= 0.01 + 1e-12,
            "scale {scale}: settling {got} vs exact {exact}"
        );
        assert!(
            got < previous,
            "faster poles settle sooner: {got} after {previous}"
        );
        previous = got;
        // |y(20)| by the same error model as simulate (a few thousand steps at most)
        let final_y = row["final_abs_T"].as_f64().expect("final |T1|");
        let want = y[2000];
        assert!(
            (final_y - want).abs() <= 5e3 * (RTOL * 0.2 + ATOL),
            "scale {scale}: |y(20)| = {final_y:e}, exact {want:e}"
        );
    }
}

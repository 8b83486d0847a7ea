//! Numeric rank from singular values, and the private numeric helpers
//! (seeded random numbers, compiled evaluation of expression lists).

use std::collections::BTreeMap;

use brunovsky_sym::{Compiled, Evaluate, Expr, FastProgram, Symbol, compile};

use crate::LieError;

/// The relative tolerance of a numeric rank decision.
///
/// The rank of a matrix with singular values
/// $\sigma_1 \ge \sigma_2 \ge \dots$ is the number of $\sigma_i$ with
/// $\sigma_i > \mathrm{rtol}\cdot\sigma_1$ (and `0` when $\sigma_1 = 0$).
/// The default `rtol = 1e-9` sits far above the ~`1e-15` relative error
/// of evaluating the entries in `f64` and far below the spread of the
/// singular values of the plants this crate is used on; every verdict
/// reports the singular values so a reader can see the gap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RankTolerance {
    /// Relative tolerance: singular values at or below `rtol * sigma_max` count as zero.
    pub rtol: f64,
}

impl RankTolerance {
    /// A validated tolerance: `rtol` must be finite with `0 < rtol < 1`.
    ///
    /// # Errors
    /// [`LieError::InvalidTolerance`] naming `RankTolerance.rtol`, the value and the valid range.
    pub fn new(rtol: f64) -> Result<Self, LieError> {
        let t = Self { rtol };
        t.validate()?;
        Ok(t)
    }

    /// Checks `rtol` is finite with `0 < rtol < 1` (a negative `rtol` would count every
    /// singular value, `rtol >= 1` or NaN none). Every public entry point taking a
    /// [`RankTolerance`] calls this first.
    ///
    /// # Errors
    /// [`LieError::InvalidTolerance`] naming `RankTolerance.rtol`, the value and the valid range.
    pub fn validate(&self) -> Result<(), LieError> {
        if self.rtol.is_finite() && self.rtol > 0.0 && self.rtol < 1.0 {
            Ok(())
        } else {
            Err(LieError::InvalidTolerance {
                name: "RankTolerance.rtol".into(),
                value: self.rtol,
                valid: "finite with 0 < rtol < 1 (default 1e-9)".into(),
            })
        }
    }
}

/// Checks a positive tolerance `value` (finite, `> 0`) named `name`.
pub(crate) fn validate_positive_tol(name: &str, value: f64, default: &str) -> Result<(), LieError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(LieError::InvalidTolerance {
            name: name.into(),
            value,
            valid: format!("finite and > 0 (e.g. {default})"),
        })
    }
}

impl Default for RankTolerance {
    fn default() -> Self {
        Self { rtol: 1e-9 }
    }
}

/// The numeric rank of one matrix and the numbers it rests on.
#[derive(Debug, Clone, PartialEq)]
pub struct RankInfo {
    /// Singular values, non-increasing (from faer).
    pub singular_values: Vec<f64>,
    /// The relative tolerance used.
    pub rtol: f64,
    /// The absolute threshold `rtol * sigma_max`.
    pub threshold: f64,
    /// Number of singular values above the threshold.
    pub rank: usize,
    /// The gap $\sigma_r / \sigma_{r+1}$ between the last kept and the first
    /// dropped singular value (`None` when nothing was dropped or nothing kept;
    /// infinite when $\sigma_{r+1} = 0$ exactly).
    pub gap: Option<f64>,
    /// The row scaling applied before the SVD: row `i` was divided by `row_scale[i]`
    /// (all ones when unscaled, see [`numeric_rank_scaled`]).
    pub row_scale: Vec<f64>,
    /// The column scaling applied before the SVD: column `j` was divided by `col_scale[j]`.
    pub col_scale: Vec<f64>,
}

/// The numeric rank of a matrix at one point of state space.
#[derive(Debug, Clone, PartialEq)]
pub struct PointRank {
    /// The point `x` (state order).
    pub x: Vec<f64>,
    /// The rank and its singular values.
    pub info: RankInfo,
}

/// Numeric rank of the matrix given by its rows, from faer's singular values.
///
/// `rank = #{ i : sigma_i > rtol * sigma_max }`.
///
/// # Errors
/// [`LieError::InvalidTolerance`] when `tol` fails [`RankTolerance::validate`];
/// [`LieError::NonFiniteValue`] when an entry is NaN or infinite;
/// [`LieError::Svd`] when the SVD does not converge.
///
/// # Examples
/// ```
/// use brunovsky_lie::{RankTolerance, numeric_rank};
/// let r = numeric_rank(&[vec![1.0, 2.0], vec![2.0, 4.0]], RankTolerance::default()).unwrap();
/// assert_eq!(r.rank, 1);
/// ```
pub fn numeric_rank(rows: &[Vec<f64>], tol: RankTolerance) -> Result<RankInfo, LieError> {
    let nrows = rows.len();
    let ncols = rows.first().map_or(0, |r| r.len());
    numeric_rank_scaled(rows, &vec![1.0; nrows], &vec![1.0; ncols], tol)
}

/// Numeric rank of $D_r^{-1} A D_c^{-1}$, where $A$ is given by its rows and
/// $D_r = \mathrm{diag}(\texttt{row\_scale})$, $D_c = \mathrm{diag}(\texttt{col\_scale})$
/// (positive finite entries): `rank = #{ i : sigma_i > rtol * sigma_max }` of the
/// scaled matrix. Diagonal scaling never changes the exact rank; it makes the
/// *numeric* decision independent of units when the scales come from the
/// quantities themselves (see [`equilibration_scales`]). The reported singular
/// values and gap are those of the scaled matrix.
///
/// # Errors
/// As [`numeric_rank`]; [`LieError::Shape`] when a scale vector has the wrong
/// length, [`LieError::InvalidTolerance`] when a scale is not finite and positive.
pub fn numeric_rank_scaled(
    rows: &[Vec<f64>],
    row_scale: &[f64],
    col_scale: &[f64],
    tol: RankTolerance,
) -> Result<RankInfo, LieError> {
    tol.validate()?;
    let nrows = rows.len();
    let ncols = rows.first().map_or(0, |r| r.len());
    for (what, v, len) in [("row_scale", row_scale, nrows), ("col_scale", col_scale, ncols)] {
        if v.len() != len {
            return Err(LieError::Shape {
                what: what.into(),
                expected: format!("{len} scales"),
                got: v.len(),
            });
        }
        if let Some(&bad) = v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
            return Err(LieError::InvalidTolerance {
                name: what.into(),
                value: bad,
                valid: "finite and > 0".into(),
            });
        }
    }
    for r in rows {
        for &v in r {
            if !v.is_finite() {
                return Err(LieError::NonFiniteValue {
                    what: "matrix entry".into(),
                    value: v,
                    x: vec![],
                });
            }
        }
    }
    if nrows == 0 || ncols == 0 {
        return Ok(RankInfo {
            singular_values: vec![],
            rtol: tol.rtol,
            threshold: 0.0,
            rank: 0,
            gap: None,
            row_scale: row_scale.to_vec(),
            col_scale: col_scale.to_vec(),
        });
    }
    let sv = if nrows.min(ncols) <= JACOBI_SVD_UP_TO {
        jacobi_singular_values(rows, row_scale, col_scale).ok_or_else(|| LieError::Svd {
            what: format!("a {nrows}x{ncols} matrix"),
        })?
    } else {
        let m = faer::Mat::<f64>::from_fn(nrows, ncols, |i, j| rows[i][j] / (row_scale[i] * col_scale[j]));
        m.singular_values().map_err(|_| LieError::Svd {
            what: format!("a {nrows}x{ncols} matrix"),
        })?
    };
    let mut info = rank_from_singular_values(sv, tol);
    info.row_scale = row_scale.to_vec();
    info.col_scale = col_scale.to_vec();
    Ok(info)
}

/// Matrices with at most this many rows or columns get their singular values from
/// [`jacobi_singular_values`]; larger ones from faer's bidiagonal SVD. The sampled passes
/// factor thousands of small matrices, where faer's setup costs more than the arithmetic.
const JACOBI_SVD_UP_TO: usize = 16;

/// The singular values of $A_{ij} = \mathrm{rows}_{ij} / (r_i c_j)$ by one-sided (Hestenes)
/// Jacobi: the `p = min(rows, cols)` columns of $B = A$ (or $A^T$ when $A$ is wide) are rotated
/// in pairs until every pair is orthogonal to `p max(rows, cols)` ulps,
/// $|b_i \cdot b_j| \le \varepsilon \|b_i\| \|b_j\|$; the singular values are then the
/// column norms. One-sided Jacobi computes every singular value to high relative accuracy
/// (Demmel & Veselić 1992), so rank decisions near the threshold are no worse than a
/// bidiagonal SVD's. When the columns are at least [`QR_PRECONDITION_RATIO`] times longer
/// than there are columns, a Householder QR with column pivoting first reduces them to the
/// `p x p` triangle $R$ (Drmač & Veselić 2008), whose singular values are those of $B$, and the
/// rows of $R$ are rotated instead. `None` when the rotations have not converged after 60
/// sweeps (they converge quadratically; 4 to 7 sweeps in practice) or an entry is not finite.
pub(crate) fn jacobi_singular_values(
    rows: &[Vec<f64>],
    row_scale: &[f64],
    col_scale: &[f64],
) -> Option<Vec<f64>> {
    let nrows = rows.len();
    let ncols = rows.first().map_or(0, |r| r.len());
    let wide = ncols > nrows;
    let (p, q) = if wide { (nrows, ncols) } else { (ncols, nrows) };
    // b[c * q + i]: column c of B, entry i; scaled by the largest entry so no square overflows
    let mut b = vec![0.0; p * q];
    let mut big = 0.0f64;
    for (i, row) in rows.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            let a = v / (row_scale[i] * col_scale[j]);
            if !a.is_finite() {
                return None;
            }
            big = big.max(a.abs());
            let (c, e) = if wide { (i, j) } else { (j, i) };
            b[c * q + e] = a;
        }
    }
    if big == 0.0 {
        return Some(vec![0.0; p]);
    }
    for v in &mut b {
        *v /= big;
    }
    let (mut b, q) = if q >= QR_PRECONDITION_RATIO * p {
        (triangle_transposed(&mut b, p, q), p)
    } else {
        (b, q)
    };
    let eps = f64::EPSILON * q.max(p) as f64;
    let mut converged = false;
    for _sweep in 0..60 {
        let mut rotated = false;
        for i in 0..p {
            for j in i + 1..p {
                let (head, tail) = b.split_at_mut(j * q);
                let bi = &mut head[i * q..(i + 1) * q];
                let bj = &mut tail[..q];
                let (mut alpha, mut beta, mut gamma) = (0.0, 0.0, 0.0);
                for (x, y) in bi.iter().zip(bj.iter()) {
                    alpha += x * x;
                    beta += y * y;
                    gamma += x * y;
                }
                if gamma == 0.0 || gamma.abs() <= eps * (alpha * beta).sqrt() {
                    continue;
                }
                let zeta = (beta - alpha) / (2.0 * gamma);
                // |zeta| large: t ~ 1 / (2 zeta) without overflowing zeta^2
                let t = if zeta.abs() > 1e150 {
                    0.5 / zeta
                } else {
                    zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt())
                };
                // a rotation too small to change either column (a pair whose inner product
                // underflows against the norms) is as good as orthogonal
                if t == 0.0 || !t.is_finite() {
                    continue;
                }
                rotated = true;
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for (x, y) in bi.iter_mut().zip(bj.iter_mut()) {
                    let (u, w) = (*x, *y);
                    *x = c * u - s * w;
                    *y = s * u + c * w;
                }
            }
        }
        if !rotated {
            converged = true;
            break;
        }
    }
    if !converged {
        return None;
    }
    Some(
        b.chunks(q)
            .map(|col| col.iter().map(|v| v * v).sum::<f64>().sqrt() * big)
            .collect(),
    )
}

/// [`jacobi_singular_values`] first reduces `p` columns of length `q` to a `p x p` triangle
/// when `q` is at least this many times `p`: the rotations then work on vectors of `p`
/// entries instead of `q`. Below that the QR costs about what it saves (callgrind: at `q = 2p`,
/// the 5-state trig chain's 5 x 10 involutivity matrices, 1 % more instructions in all; at
/// `q = 3p`, the 7-state pendulum chain's 7 x 21, 6 % fewer).
const QR_PRECONDITION_RATIO: usize = 3;

/// Householder QR with column pivoting of the `q x p` matrix whose column `c` is
/// `b[c * q..(c + 1) * q]` (`q >= p`; `b` is overwritten): returns the columns of $R^T$,
/// column `k` at `[k * p..(k + 1) * p]` holding row `k` of $R$ (zeros left of the diagonal).
/// At step `k` the remaining column of largest norm is brought to position `k`. The singular
/// values of $R^T$ are those of the matrix (Householder QR is backward stable).
fn triangle_transposed(b: &mut [f64], p: usize, q: usize) -> Vec<f64> {
    let mut r = vec![0.0; p * p];
    let mut order: Vec<usize> = (0..p).collect();
    let mut v = vec![0.0; q];
    for k in 0..p {
        // pivot: the remaining column with the largest norm of entries k..q
        let norm2 = |c: usize, b: &[f64]| b[c * q + k..(c + 1) * q].iter().map(|t| t * t).sum::<f64>();
        let (mut best, mut best_n) = (k, norm2(order[k], b));
        for (j, &c) in order.iter().enumerate().skip(k + 1) {
            let nj = norm2(c, b);
            if nj > best_n {
                (best, best_n) = (j, nj);
            }
        }
        order.swap(k, best);
        // the rows of R above k hold their entries by column position: swap those too
        for i in 0..k {
            r.swap(i * p + k, i * p + best);
        }
        let ck = order[k];
        let norm = best_n.sqrt();
        if norm == 0.0 {
            // every remaining column is zero below row k: R is zero from row k on
            break;
        }
        // reflector v = x - alpha e_k with alpha = -sign(x_k) ||x||: no cancellation
        let x = &b[ck * q + k..(ck + 1) * q];
        let alpha = if x[0] >= 0.0 { -norm } else { norm };
        let v = &mut v[..q - k];
        v.copy_from_slice(x);
        v[0] -= alpha;
        let vv: f64 = v.iter().map(|t| t * t).sum();
        r[k * p + k] = alpha;
        for (j, &c) in order.iter().enumerate().skip(k + 1) {
            let col = &mut b[c * q + k..(c + 1) * q];
            let dot: f64 = v.iter().zip(col.iter()).map(|(a, y)| a * y).sum();
            let f = 2.0 * dot / vv;
            for (y, a) in col.iter_mut().zip(v.iter()) {
                *y -= f * a;
            }
            r[k * p + j] = col[0];
        }
    }
    r
}

/// Row and column scales that equilibrate a family of matrices (the values of
/// one matrix of vector fields at every sample point), so that the numeric rank
/// decision of [`numeric_rank_scaled`] does not depend on units.
///
/// With $S_{ij} = \max_{\text{samples}} |A_{ij}|$ (non-finite entries ignored), the
/// scales alternate a column step ($c_j \leftarrow c_j \max_i S_{ij}$, then
/// $S_{ij} \leftarrow S_{ij} / \max_i S_{ij}$) and a row step (the same over `j`),
/// three rounds, starting with the columns. A row or column that is zero at every
/// sample keeps scale 1.
///
/// *Invariance.* Scaling column $j$ of every matrix by a constant $d_j > 0$ (a
/// change of units of the field, of time, or of the input) multiplies $c_j$ by
/// $d_j$ and leaves the scaled matrices, hence every rank decision, **exactly**
/// unchanged (up to rounding). Scaling rows (units of the states) is absorbed by
/// the row steps: exactly for one round when the columns are already balanced,
/// and to within the convergence of the alternating iteration in general.
/// The scales are constant over the region, so a column that is small at one
/// point *relative to its size elsewhere on the region* still counts as
/// small: points near a singular set stay detectable.
pub fn equilibration_scales(mats: &[Vec<Vec<f64>>]) -> (Vec<f64>, Vec<f64>) {
    let nrows = mats.first().map_or(0, |m| m.len());
    let ncols = mats.first().and_then(|m| m.first()).map_or(0, |r| r.len());
    let mut smax = vec![vec![0.0f64; ncols]; nrows];
    for m in mats {
        for (i, row) in m.iter().enumerate().take(nrows) {
            for (j, v) in row.iter().enumerate().take(ncols) {
                if v.is_finite() {
                    smax[i][j] = smax[i][j].max(v.abs());
                }
            }
        }
    }
    let mut r = vec![1.0; nrows];
    let mut c = vec![1.0; ncols];
    for _ in 0..3 {
        for j in 0..ncols {
            let mx = (0..nrows).map(|i| smax[i][j]).fold(0.0f64, f64::max);
            if mx > 0.0 && mx.is_finite() {
                c[j] *= mx;
                for row in smax.iter_mut() {
                    row[j] /= mx;
                }
            }
        }
        for i in 0..nrows {
            let mx = smax[i].iter().copied().fold(0.0f64, f64::max);
            if mx > 0.0 && mx.is_finite() {
                r[i] *= mx;
                for v in smax[i].iter_mut() {
                    *v /= mx;
                }
            }
        }
    }
    let fix = |v: &mut Vec<f64>| {
        for x in v.iter_mut() {
            if !(x.is_finite() && *x > 0.0) {
                *x = 1.0;
            }
        }
    };
    fix(&mut r);
    fix(&mut c);
    (r, c)
}

pub(crate) fn rank_from_singular_values(mut sv: Vec<f64>, tol: RankTolerance) -> RankInfo {
    sv.sort_by(|a, b| b.partial_cmp(a).unwrap_or(std::cmp::Ordering::Equal));
    let smax = sv.first().copied().unwrap_or(0.0);
    let threshold = tol.rtol * smax;
    let rank = if smax == 0.0 {
        0
    } else {
        sv.iter().filter(|&&s| s > threshold).count()
    };
    let gap = if rank > 0 && rank < sv.len() {
        let next = sv[rank];
        Some(if next == 0.0 {
            f64::INFINITY
        } else {
            sv[rank - 1] / next
        })
    } else {
        None
    };
    RankInfo {
        singular_values: sv,
        rtol: tol.rtol,
        threshold,
        rank,
        gap,
        row_scale: vec![],
        col_scale: vec![],
    }
}

/// The workspace's one seeded generator (SplitMix64, Steele, Lea, Flood 2014).
pub(crate) use brunovsky_sym::zero::SplitMix64;

/// After this many evaluations the crate's numeric evaluator (`NumFn`, used by the sampled
/// passes and by Newton) compiles its program to native code (where the `jit` feature of
/// brunovsky-sym is on and the host is supported), so that only functions
/// evaluated many times pay the compile time: a program evaluated `k` times costs at most about
/// `min(k, JIT_AFTER_EVALUATIONS)` interpreted evaluations plus one native compilation beyond
/// the best of the two strategies. Results are unchanged: the native code performs the
/// interpreter's operations in the same order (bit for bit, checked in brunovsky-sym's tests).
pub const JIT_AFTER_EVALUATIONS: usize = 3000;

/// A pass that announces how many evaluations it will make (`NumFn::expect_evaluations`, the
/// sampled passes over a region's points) compiles before its first evaluation when it will
/// make at least this many, and never during the pass otherwise. Measured on the 5-state
/// trigonometric chain: a native compilation costs about 2300 interpreted evaluations of the
/// same program and a native evaluation about 0.2 of an interpreted one, so compiling first
/// pays from about 2300 / 0.8 ~ 2900 evaluations.
pub const JIT_BREAK_EVEN_EVALUATIONS: usize = 3000;

/// A list of expressions compiled over `states ++ params`, with the parameter
/// values fixed: `eval(x, out)` evaluates all of them at `x` (interpreted for the first
/// [`JIT_AFTER_EVALUATIONS`] calls, natively after).
pub(crate) struct NumFn {
    tier: Tier,
    evaluations: usize,
    /// the evaluation at which the interpreted program is compiled
    jit_at: usize,
    inputs: Vec<f64>,
    workspace: Vec<f64>,
    n_states: usize,
}

enum Tier {
    Interpreted(Compiled),
    Fast(FastProgram),
}

impl NumFn {
    pub(crate) fn new(
        exprs: &[Expr],
        states: &[Symbol],
        params: &BTreeMap<Symbol, f64>,
    ) -> Result<Self, LieError> {
        let mut syms: Vec<Symbol> = states.to_vec();
        let mut inputs = vec![0.0; states.len()];
        for (p, v) in params {
            syms.push(p.clone());
            inputs.push(*v);
        }
        let compiled = compile(exprs, &syms)?;
        let workspace = vec![0.0; compiled.workspace_len()];
        Ok(Self {
            tier: Tier::Interpreted(compiled),
            evaluations: 0,
            jit_at: JIT_AFTER_EVALUATIONS,
            inputs,
            workspace,
            n_states: states.len(),
        })
    }

    pub(crate) fn n_outputs(&self) -> usize {
        match &self.tier {
            Tier::Interpreted(c) => c.n_outputs(),
            Tier::Fast(f) => f.n_outputs(),
        }
    }

    /// How many times the program has been evaluated.
    pub(crate) fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// Announces that the next `count` evaluations are one pass (a region's sample points):
    /// with at least [`JIT_BREAK_EVEN_EVALUATIONS`] of them the program is compiled now,
    /// otherwise not before the pass is over (and then only after [`JIT_AFTER_EVALUATIONS`]
    /// more). Values do not depend on it.
    pub(crate) fn expect_evaluations(&mut self, count: usize) {
        if count >= JIT_BREAK_EVEN_EVALUATIONS {
            self.switch_to_native();
        } else {
            self.jit_at = self.jit_at.max(self.evaluations + count + JIT_AFTER_EVALUATIONS);
        }
    }

    fn switch_to_native(&mut self) {
        if let Tier::Interpreted(c) = &self.tier {
            // a copy of the instruction list: small beside the native compilation itself
            let fast = FastProgram::new(c.clone());
            if self.workspace.len() < fast.scratch_len() {
                self.workspace.resize(fast.scratch_len(), 0.0);
            }
            self.tier = Tier::Fast(fast);
        }
    }

    pub(crate) fn eval(&mut self, x: &[f64], out: &mut [f64]) {
        self.inputs[..self.n_states].copy_from_slice(x);
        self.evaluations += 1;
        if self.evaluations == self.jit_at {
            self.switch_to_native();
        }
        match &self.tier {
            Tier::Interpreted(c) => c.eval(&self.inputs, &mut self.workspace, out),
            Tier::Fast(f) => f.eval(&self.inputs, &mut self.workspace, out),
        }
    }

    pub(crate) fn eval_vec(&mut self, x: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.n_outputs()];
        self.eval(x, &mut out);
        out
    }
}

/// The numeric values of the parameters: bound ones from the system, the
/// others from `extra`; names still missing are reported.
pub(crate) fn param_values(
    params: &BTreeMap<Symbol, Option<f64>>,
    extra: &BTreeMap<Symbol, f64>,
    what: &str,
) -> Result<BTreeMap<Symbol, f64>, LieError> {
    let mut out = BTreeMap::new();
    let mut missing = vec![];
    for (p, v) in params {
        match (v, extra.get(p)) {
            (_, Some(e)) => {
                out.insert(p.clone(), *e);
            }
            (Some(v), None) => {
                out.insert(p.clone(), *v);
            }
            (None, None) => missing.push(p.name().to_string()),
        }
    }
    if missing.is_empty() {
        Ok(out)
    } else {
        Err(LieError::UnboundParameters {
            names: missing,
            what: what.into(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numfn_values_do_not_change_when_it_moves_to_native_code() {
        // the same points before and after the tier switch: bit-identical values
        let e = brunovsky_sym::parse("sin(x)*cos(y)^2/(1 + x^2) + exp(-y)*x^3 - tan(x/3)").unwrap();
        let states = vec![Symbol::new("x"), Symbol::new("y")];
        let mut f = NumFn::new(std::slice::from_ref(&e), &states, &BTreeMap::new()).unwrap();
        let pts: Vec<[f64; 2]> = (0..50)
            .map(|k| [0.37 * k as f64 - 9.0, 1.5 - 0.11 * k as f64])
            .collect();
        let first: Vec<u64> = pts.iter().map(|p| f.eval_vec(p)[0].to_bits()).collect();
        for _ in 0..JIT_AFTER_EVALUATIONS {
            f.eval_vec(&pts[0]);
        }
        assert!(matches!(f.tier, Tier::Fast(_)));
        let later: Vec<u64> = pts.iter().map(|p| f.eval_vec(p)[0].to_bits()).collect();
        assert_eq!(first, later);
    }

    #[test]
    fn jacobi_singular_values_match_faer_to_relative_accuracy() {
        // seeded random matrices of every shape up to 6 x 9, some of them of low rank (a
        // product of a q x r and an r x p factor); the singular values of both methods agree to
        // a few ulps of the largest one (a backward-stable SVD's error is eps * ||A||)
        let mut rng = SplitMix64::new(0x5BD1);
        for case in 0..400 {
            let nr = 1 + case % 6;
            let nc = 1 + (case / 6) % 9;
            let r = 1 + (case / 54) % nr.min(nc);
            let u: Vec<Vec<f64>> = (0..nr)
                .map(|_| (0..r).map(|_| rng.uniform(-1.0, 1.0)).collect())
                .collect();
            let v: Vec<Vec<f64>> = (0..r)
                .map(|_| (0..nc).map(|_| rng.uniform(-1.0, 1.0)).collect())
                .collect();
            let full = case % 3 == 0;
            let rows: Vec<Vec<f64>> = (0..nr)
                .map(|i| {
                    (0..nc)
                        .map(|j| {
                            if full {
                                rng.uniform(-3.0, 3.0)
                            } else {
                                (0..r).map(|k| u[i][k] * v[k][j]).sum()
                            }
                        })
                        .collect()
                })
                .collect();
            let ones_r = vec![1.0; nr];
            let ones_c = vec![1.0; nc];
            let mut jac = jacobi_singular_values(&rows, &ones_r, &ones_c).unwrap();
            let m = faer::Mat::<f64>::from_fn(nr, nc, |i, j| rows[i][j]);
            let mut fa = m.singular_values().unwrap();
            jac.sort_by(|a, b| b.total_cmp(a));
            fa.sort_by(|a, b| b.total_cmp(a));
            assert_eq!(jac.len(), fa.len(), "case {case}");
            let scale = fa[0].max(1e-300);
            for (a, b) in jac.iter().zip(&fa) {
                assert!(
                    (a - b).abs() <= 64.0 * f64::EPSILON * scale,
                    "case {case} ({nr}x{nc}, rank {r}): jacobi {a} vs faer {b}"
                );
            }
            if !full {
                let info = rank_from_singular_values(jac, RankTolerance::default());
                assert_eq!(info.rank, r, "case {case}: a product of rank {r}");
            }
        }
        assert_eq!(
            jacobi_singular_values(&[vec![0.0, 0.0]], &[1.0], &[1.0, 1.0]),
            Some(vec![0.0])
        );
        // a column of subnormals beside ordinary ones: its squares underflow, the rotations
        // must still stop
        let tiny = vec![
            vec![1.0, 3e-320, 0.5],
            vec![2.0, -1e-321, 0.25],
            vec![0.5, 2e-320, 1.0],
        ];
        let sv = jacobi_singular_values(&tiny, &[1.0; 3], &[1.0; 3]).expect("converges");
        assert_eq!(sv.len(), 3);
        assert_eq!(jacobi_singular_values(&[vec![f64::NAN]], &[1.0], &[1.0]), None);
    }

    #[test]
    fn rank_counts_singular_values_above_relative_threshold() {
        let r = numeric_rank(&[vec![1.0, 0.0], vec![0.0, 1e-12]], RankTolerance::default()).unwrap();
        assert_eq!(r.rank, 1);
        assert!((r.gap.unwrap() - 1e12).abs() < 1e3);
        let r = numeric_rank(&[vec![1.0, 0.0], vec![0.0, 1e-6]], RankTolerance::default()).unwrap();
        assert_eq!(r.rank, 2);
        assert_eq!(r.gap, None);
        let r = numeric_rank(&[vec![0.0, 0.0]], RankTolerance::default()).unwrap();
        assert_eq!(r.rank, 0);
    }

    #[test]
    fn rank_rejects_invalid_tolerance() {
        let rows = [vec![1.0, 2.0], vec![2.0, 4.0]];
        for rtol in [-1.0, 0.0, 1.0, 2.0, f64::NAN, f64::INFINITY] {
            let e = numeric_rank(&rows, RankTolerance { rtol }).unwrap_err();
            assert!(
                matches!(&e, LieError::InvalidTolerance { name, value, .. }
                    if name == "RankTolerance.rtol" && value.to_bits() == rtol.to_bits()),
                "{rtol}: {e:?}"
            );
            assert!(RankTolerance::new(rtol).is_err());
        }
        assert_eq!(RankTolerance::new(1e-6).unwrap().rtol, 1e-6);
        assert_eq!(
            numeric_rank(&rows, RankTolerance::new(0.5).unwrap())
                .unwrap()
                .rank,
            1
        );
    }

    #[test]
    fn equilibrated_rank_is_invariant_to_column_scaling() {
        // M(t) = [[0, -a cos t], [1, 0]] on a sample of t, for wildly different a
        let ts: Vec<f64> = (0..40).map(|i| -2.0 + 0.1 * i as f64).collect();
        let mats = |a: f64| -> Vec<Vec<Vec<f64>>> {
            ts.iter()
                .map(|t| vec![vec![0.0, -a * t.cos()], vec![1.0, 0.0]])
                .collect()
        };
        let reference = mats(1.0);
        let (r0, c0) = equilibration_scales(&reference);
        for a in [1e-12, 1e-9, 1e9, 1e12] {
            let m = mats(a);
            let (r, c) = equilibration_scales(&m);
            for (m0, ma) in reference.iter().zip(&m) {
                let i0 = numeric_rank_scaled(m0, &r0, &c0, RankTolerance::default()).unwrap();
                let ia = numeric_rank_scaled(ma, &r, &c, RankTolerance::default()).unwrap();
                assert_eq!(i0.rank, ia.rank);
                for (x, y) in i0.singular_values.iter().zip(&ia.singular_values) {
                    assert!((x - y).abs() <= 1e-14 * x.max(1e-300), "{a}: {x} vs {y}");
                }
            }
            // unscaled, the same matrices lose rank for large a: the bug the scaling fixes
            let raw = numeric_rank(&m[0], RankTolerance::default()).unwrap();
            if a >= 1e12 {
                assert_eq!(raw.rank, 1);
            }
        }
        // a column that is zero at a point still loses rank after scaling
        let z = vec![
            vec![vec![1.0, 0.0], vec![0.0, 0.0]],
            vec![vec![1.0, 0.0], vec![0.0, 5.0]],
        ];
        let (r, c) = equilibration_scales(&z);
        assert_eq!(
            numeric_rank_scaled(&z[0], &r, &c, RankTolerance::default())
                .unwrap()
                .rank,
            1
        );
        assert!(numeric_rank_scaled(&z[0], &[1.0], &c, RankTolerance::default()).is_err());
    }

    #[test]
    fn rank_rejects_nan() {
        assert!(numeric_rank(&[vec![f64::NAN]], RankTolerance::default()).is_err());
    }

    #[test]
    fn splitmix_is_reproducible_and_in_range() {
        let mut a = SplitMix64::new(7);
        let mut b = SplitMix64::new(7);
        for _ in 0..100 {
            let x = a.uniform(0.0, 1.0);
            assert_eq!(x, b.uniform(0.0, 1.0));
            assert!((0.0..1.0).contains(&x));
        }
    }
}

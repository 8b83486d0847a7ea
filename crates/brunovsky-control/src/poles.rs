//! Pole placement: the chain of integrators in closed form, and Ackermann's
//! formula for a general single-input pair `(A, b)`.
//!
//! ## Sign convention (fixed project-wide, see `ARCHITECTURE.md`)
//!
//! The control is `u = k^T x` (plus sign), so the closed loop is
//! `x' = (A + b k^T) x`. For the chain of integrators
//! `z1' = z2, …, zn' = v` with `v = k^T z` and the desired polynomial
//!
//! $$ \prod_i (s - p_i) = s^n + a_{n-1} s^{n-1} + \dots + a_1 s + a_0 , $$
//!
//! the gain is `k = -(a_0, a_1, …, a_(n-1))`. Poles -1, -2, -3, -4 give
//! `s^4 + 10 s^3 + 35 s^2 + 50 s + 24`, so `k = (-24, -50, -35, -10)`.
//!
//! For a general controllable pair, Ackermann's formula in this convention is
//!
//! $$ k^T = -e_n^T \, \mathcal{C}^{-1} \, \varphi(A), \qquad
//!    \mathcal{C} = [\, b,\ A b,\ \dots,\ A^{n-1} b \,], $$
//!
//! where `phi` is the desired polynomial; the textbook form `u = -K x` has
//! `K = e_n^T C^-1 phi(A)` and `k = -K^T`.
//!
//! The polynomial is expanded with complex arithmetic, so repeated and
//! complex-conjugate poles are handled exactly (the cases where
//! eigenvector-based `place` routines refuse or lose accuracy). Complex poles
//! must come in conjugate pairs; otherwise [`ControlError::MissingConjugate`].
//!
//! ## References
//! - J. Ackermann, "Der Entwurf linearer Regelungssysteme im Zustandsraum",
//!   Regelungstechnik 20 (1972) 297–300.
//! - K. J. Åström, R. M. Murray, *Feedback Systems*, §7.2 (eigenvalue assignment).

use nalgebra::{Complex, DMatrix, DVector, RowDVector, SMatrix, SVector};

use crate::error::ControlError;

/// A complex number in double precision: poles and eigenvalues (num-complex's `Complex<f64>`, as nalgebra re-exports it).
pub type Complex64 = Complex<f64>;

/// Default relative tolerance for the controllability rank decision: a singular
/// value `sigma_i` of `C` counts toward the rank when `sigma_i > rtol * sigma_max`.
///
/// `1e-10` leaves about six decimal digits of margin above the `n * eps` level at
/// which a rank-deficient `C` computed in floating point shows its zero singular
/// values, while accepting the (legitimately ill-conditioned) controllability
/// matrices of systems up to order ~8 with well-scaled data.
pub const CONTROLLABILITY_RTOL: f64 = 1e-10;

/// Relative tolerance for pairing a complex pole with its conjugate:
/// `|p_j - conj(p_i)| <= CONJUGATE_RTOL * max(1, |p_i|)`; a pole whose imaginary
/// part is below that bound is treated as real.
pub const CONJUGATE_RTOL: f64 = 1e-9;

/// Coefficients `(a_0, a_1, …, a_(n-1))` of the monic polynomial
/// `prod_i (s - p_i) = s^n + a_(n-1) s^(n-1) + … + a_0`.
///
/// Expanded with complex arithmetic; the result is real because the poles are
/// checked to be conjugate-symmetric first (the imaginary parts that remain
/// after expansion are rounding, of order `eps * prod(1 + |p_i|)`, and dropped).
///
/// # Errors
/// [`ControlError::NonFinitePole`] for a NaN or infinite pole,
/// [`ControlError::MissingConjugate`] for a complex pole without its conjugate.
///
/// # Examples
/// ```
/// use brunovsky_control::{monic_poly_from_roots, Complex64};
/// let p: Vec<Complex64> = [-1.0, -2.0].iter().map(|&r| Complex64::new(r, 0.0)).collect();
/// assert_eq!(monic_poly_from_roots(&p).unwrap(), vec![2.0, 3.0]); // s^2 + 3 s + 2
/// ```
pub fn monic_poly_from_roots(poles: &[Complex64]) -> Result<Vec<f64>, ControlError> {
    check_conjugate_symmetry(poles)?;
    // c[j] is the coefficient of s^j; start with the polynomial 1.
    let mut c: Vec<Complex64> = vec![Complex64::new(1.0, 0.0)];
    for &p in poles {
        // multiply by (s - p)
        let mut next = vec![Complex64::new(0.0, 0.0); c.len() + 1];
        for (j, &cj) in c.iter().enumerate() {
            next[j + 1] += cj;
            next[j] -= cj * p;
        }
        c = next;
    }
    let n = poles.len();
    Ok(c[..n].iter().map(|z| z.re).collect())
}

/// Checks that the poles are finite and that every complex pole has a distinct
/// conjugate partner (as a multiset: a pair repeated twice needs two conjugates).
///
/// # Errors
/// [`ControlError::NonFinitePole`], [`ControlError::MissingConjugate`].
pub fn check_conjugate_symmetry(poles: &[Complex64]) -> Result<(), ControlError> {
    for (index, p) in poles.iter().enumerate() {
        if !p.re.is_finite() || !p.im.is_finite() {
            return Err(ControlError::NonFinitePole {
                index,
                re: p.re,
                im: p.im,
            });
        }
    }
    let mut used = vec![false; poles.len()];
    for i in 0..poles.len() {
        let p = poles[i];
        let tol = CONJUGATE_RTOL * p.norm().max(1.0);
        if used[i] || p.im.abs() <= tol {
            continue;
        }
        used[i] = true;
        let target = p.conj();
        let partner = (0..poles.len())
            .filter(|&j| !used[j] && (poles[j] - target).norm() <= tol)
            .min_by(|&a, &b| (poles[a] - target).norm().total_cmp(&(poles[b] - target).norm()));
        match partner {
            Some(j) => used[j] = true,
            None => {
                return Err(ControlError::MissingConjugate {
                    index: i,
                    re: p.re,
                    im: p.im,
                    tol,
                });
            }
        }
    }
    Ok(())
}

/// Gain `k = -(a_0, …, a_(n-1))` that places the poles of the chain of
/// integrators `z1' = z2, …, zn' = v` under `v = k^T z`.
///
/// The closed loop is the companion matrix of `s^n + a_(n-1) s^(n-1) + … + a_0`.
///
/// # Errors
/// As [`monic_poly_from_roots`].
///
/// # Examples
/// ```
/// use brunovsky_control::{chain_gains, Complex64};
/// let p: Vec<Complex64> = [-1.0, -2.0, -3.0, -4.0].iter().map(|&r| Complex64::new(r, 0.0)).collect();
/// assert_eq!(chain_gains(&p).unwrap().as_slice(), &[-24.0, -50.0, -35.0, -10.0]);
/// ```
pub fn chain_gains(poles: &[Complex64]) -> Result<DVector<f64>, ControlError> {
    let a = monic_poly_from_roots(poles)?;
    Ok(DVector::from_iterator(a.len(), a.iter().map(|&x| -x)))
}

/// [`chain_gains`] for real poles given as `f64`.
///
/// # Errors
/// [`ControlError::NonFinitePole`] for a NaN or infinite pole.
pub fn chain_gains_real(poles: &[f64]) -> Result<DVector<f64>, ControlError> {
    let p: Vec<Complex64> = poles.iter().map(|&r| Complex64::new(r, 0.0)).collect();
    chain_gains(&p)
}

/// [`chain_gains`] for poles of any type that converts to [`Complex64`]: `f64` (real poles) or
/// `Complex64` (complex poles in conjugate pairs), as the `with_poles` constructors take them.
///
/// # Errors
/// As [`chain_gains`]: [`ControlError::NonFinitePole`], [`ControlError::MissingConjugate`].
///
/// # Examples
/// ```
/// use brunovsky_control::{chain_gains_of, Complex64};
/// // (s + 1 - 2i)(s + 1 + 2i) = s^2 + 2 s + 5
/// let k = chain_gains_of(&[Complex64::new(-1.0, 2.0), Complex64::new(-1.0, -2.0)]).unwrap();
/// assert_eq!(k.as_slice(), &[-5.0, -2.0]);
/// assert_eq!(chain_gains_of(&[-1.0, -2.0]).unwrap().as_slice(), &[-2.0, -3.0]);
/// ```
pub fn chain_gains_of<P: Copy + Into<Complex64>>(poles: &[P]) -> Result<DVector<f64>, ControlError> {
    let p: Vec<Complex64> = poles.iter().map(|&x| x.into()).collect();
    chain_gains(&p)
}

/// [`chain_gains`] into a fixed-size vector (`N` poles, `N`-vector gain).
///
/// # Errors
/// As [`chain_gains`].
pub fn chain_gains_static<const N: usize>(poles: &[Complex64; N]) -> Result<SVector<f64, N>, ControlError> {
    let k = chain_gains(poles)?;
    Ok(SVector::<f64, N>::from_column_slice(k.as_slice()))
}

/// Companion matrix of the chain of integrators, `A` with ones on the
/// superdiagonal, and `b = e_n`: `z_i' = z_(i+1)`, `z_n' = v`.
/// (The Brunovsky pair of brunovsky-lie, [`brunovsky_lie::brunovsky_form`].)
pub fn integrator_chain(n: usize) -> (DMatrix<f64>, DVector<f64>) {
    brunovsky_lie::brunovsky_form(n)
}

/// Controllability matrix `C = [b, A b, A^2 b, …, A^(n-1) b]` (`n × n`).
///
/// # Errors
/// [`ControlError::Shape`] if `A` is not square or `b` has the wrong length.
pub fn controllability_matrix(a: &DMatrix<f64>, b: &DVector<f64>) -> Result<DMatrix<f64>, ControlError> {
    check_pair(a, b)?;
    let n = a.nrows();
    let mut c = DMatrix::zeros(n, n);
    let mut col = b.clone();
    for j in 0..n {
        c.set_column(j, &col);
        col = a * &col;
    }
    Ok(c)
}

/// Result of the controllability test: numerical rank of `C` and its extreme
/// singular values, with the relative tolerance that decided the rank.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controllability {
    /// Number of singular values `sigma_i > rtol * sigma_max`.
    pub rank: usize,
    /// System order `n`.
    pub n: usize,
    /// Smallest singular value of `C`.
    pub sigma_min: f64,
    /// Largest singular value of `C`.
    pub sigma_max: f64,
    /// Relative tolerance used.
    pub rtol: f64,
}

impl Controllability {
    /// `rank == n`.
    pub fn is_controllable(&self) -> bool {
        self.rank == self.n
    }
}

/// Numerical rank of the controllability matrix from its singular values
/// (faer SVD): `rank = #{ i : sigma_i > rtol * sigma_max }`.
///
/// # Errors
/// [`ControlError::Shape`], [`ControlError::InvalidParameter`] for a
/// non-positive or non-finite `rtol`, [`ControlError::SvdNoConvergence`].
pub fn controllability(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    rtol: f64,
) -> Result<Controllability, ControlError> {
    if !(rtol.is_finite() && rtol > 0.0 && rtol < 1.0) {
        return Err(ControlError::InvalidParameter {
            name: "rtol".into(),
            value: rtol,
            valid: "a finite relative tolerance in (0, 1)".into(),
        });
    }
    let c = controllability_matrix(a, b)?;
    let n = c.nrows();
    let s = singular_values(&c, "the controllability matrix")?;
    let sigma_max = s.first().copied().unwrap_or(0.0);
    let sigma_min = s.last().copied().unwrap_or(0.0);
    let rank = s.iter().filter(|&&x| x > rtol * sigma_max && x > 0.0).count();
    Ok(Controllability {
        rank,
        n,
        sigma_min,
        sigma_max,
        rtol,
    })
}

/// Singular values (nonincreasing) of a real matrix, via faer.
///
/// # Errors
/// [`ControlError::SvdNoConvergence`]; non-finite entries give
/// [`ControlError::InvalidParameter`].
pub fn singular_values(m: &DMatrix<f64>, what: &str) -> Result<Vec<f64>, ControlError> {
    if let Some(&bad) = m.iter().find(|x| !x.is_finite()) {
        return Err(ControlError::InvalidParameter {
            name: format!("an entry of {what}"),
            value: bad,
            valid: "finite numbers".into(),
        });
    }
    let fm = faer::MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols());
    fm.singular_values()
        .map_err(|_| ControlError::SvdNoConvergence { what: what.into() })
}

/// Ackermann's formula in the project's convention `u = k^T x`:
/// `k^T = -e_n^T C^-1 phi(A)`, so that `A + b k^T` has characteristic
/// polynomial `phi(s) = prod (s - p_i)`.
///
/// Uses [`CONTROLLABILITY_RTOL`]; see [`ackermann_with_rtol`].
///
/// # Errors
/// [`ControlError::Shape`], [`ControlError::PoleCount`],
/// [`ControlError::Uncontrollable`], and the pole errors of
/// [`monic_poly_from_roots`].
///
/// # Examples
/// ```
/// use brunovsky_control::{ackermann, Complex64};
/// use nalgebra::{DMatrix, DVector};
/// // double integrator: x1' = x2, x2' = u; poles -1 +- i  ->  s^2 + 2 s + 2
/// let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
/// let b = DVector::from_column_slice(&[0.0, 1.0]);
/// let p = [Complex64::new(-1.0, 1.0), Complex64::new(-1.0, -1.0)];
/// let k = ackermann(&a, &b, &p).unwrap();
/// assert!((k[0] + 2.0).abs() < 1e-12 && (k[1] + 2.0).abs() < 1e-12);
/// ```
pub fn ackermann(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    poles: &[Complex64],
) -> Result<DVector<f64>, ControlError> {
    ackermann_with_rtol(a, b, poles, CONTROLLABILITY_RTOL)
}

/// [`ackermann`] with an explicit relative tolerance for the controllability
/// rank test (`sigma_i > rtol * sigma_max` counts).
///
/// The linear system `C^T w = e_n` is solved by LU with partial pivoting, and
/// `k^T = -w^T phi(A)` is evaluated by Horner's rule on the row vector
/// (`n` vector–matrix products, no matrix powers).
///
/// # Errors
/// As [`ackermann`], plus [`ControlError::InvalidParameter`] for a bad `rtol`.
pub fn ackermann_with_rtol(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    poles: &[Complex64],
    rtol: f64,
) -> Result<DVector<f64>, ControlError> {
    check_pair(a, b)?;
    let n = a.nrows();
    if poles.len() != n {
        return Err(ControlError::PoleCount { n, got: poles.len() });
    }
    let coeffs = monic_poly_from_roots(poles)?;
    let ctrb = controllability(a, b, rtol)?;
    if !ctrb.is_controllable() {
        return Err(ControlError::Uncontrollable {
            rank: ctrb.rank,
            n,
            sigma_min: ctrb.sigma_min,
            sigma_max: ctrb.sigma_max,
            rtol,
        });
    }
    let c = controllability_matrix(a, b)?;
    let mut e_n = DVector::zeros(n);
    e_n[n - 1] = 1.0;
    let w = c
        .transpose()
        .lu()
        .solve(&e_n)
        .ok_or(ControlError::Uncontrollable {
            rank: ctrb.rank.saturating_sub(1),
            n,
            sigma_min: ctrb.sigma_min,
            sigma_max: ctrb.sigma_max,
            rtol,
        })?;
    // r = w^T phi(A) by Horner: r <- r A + a_i w^T, starting from r = w^T.
    let wt: RowDVector<f64> = w.transpose();
    let mut r = wt.clone();
    for &ai in coeffs.iter().rev() {
        r = &r * a + &wt * ai;
    }
    Ok(-r.transpose())
}

/// [`ackermann`] for fixed-size `(A, b)`.
///
/// # Errors
/// As [`ackermann`].
pub fn ackermann_static<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
    poles: &[Complex64],
) -> Result<SVector<f64, N>, ControlError> {
    let ad = DMatrix::from_column_slice(N, N, a.as_slice());
    let bd = DVector::from_column_slice(b.as_slice());
    let k = ackermann(&ad, &bd, poles)?;
    Ok(SVector::<f64, N>::from_column_slice(k.as_slice()))
}

/// Eigenvalues of the closed loop `A + b k^T` (nalgebra's
/// `complex_eigenvalues`, which handles complex pairs).
///
/// # Errors
/// [`ControlError::Shape`] if the sizes disagree.
pub fn closed_loop_poles(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    k: &DVector<f64>,
) -> Result<Vec<Complex64>, ControlError> {
    check_pair(a, b)?;
    if k.len() != a.nrows() {
        return Err(ControlError::Shape {
            what: "gain k".into(),
            expected: format!("length {}", a.nrows()),
            got: format!("length {}", k.len()),
        });
    }
    let acl = a + b * k.transpose();
    Ok(acl.complex_eigenvalues().iter().copied().collect())
}

fn check_pair(a: &DMatrix<f64>, b: &DVector<f64>) -> Result<(), ControlError> {
    if a.nrows() != a.ncols() || a.nrows() == 0 {
        return Err(ControlError::Shape {
            what: "state matrix A".into(),
            expected: "a non-empty square matrix".into(),
            got: format!("{} x {}", a.nrows(), a.ncols()),
        });
    }
    if b.len() != a.nrows() {
        return Err(ControlError::Shape {
            what: "input vector b".into(),
            expected: format!("length {} (the order of A)", a.nrows()),
            got: format!("length {}", b.len()),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn real(p: &[f64]) -> Vec<Complex64> {
        p.iter().map(|&r| Complex64::new(r, 0.0)).collect()
    }

    /// det(s I - M) for complex s, by complex LU.
    fn char_poly_at(m: &DMatrix<f64>, s: Complex64) -> Complex64 {
        let n = m.nrows();
        let mc = m.map(|x| Complex64::new(x, 0.0));
        let si = DMatrix::<Complex64>::identity(n, n) * s;
        (si - mc).determinant()
    }

    fn prod_at(poles: &[Complex64], s: Complex64) -> Complex64 {
        poles
            .iter()
            .fold(Complex64::new(1.0, 0.0), |acc, &p| acc * (s - p))
    }

    /// The closed-loop characteristic polynomial equals prod(s - p_i) at a set of
    /// complex test points, to a relative 1e-10 (rounding in the gain and the LU
    /// determinant; independent of eigenvalue conditioning, so it also checks
    /// repeated poles).
    fn assert_char_poly(acl: &DMatrix<f64>, poles: &[Complex64]) {
        for s in [
            Complex64::new(0.3, 0.0),
            Complex64::new(-1.7, 0.4),
            Complex64::new(2.0, -1.1),
            Complex64::new(0.0, 3.0),
        ] {
            let got = char_poly_at(acl, s);
            let want = prod_at(poles, s);
            let scale = poles.iter().fold(1.0, |acc, p| acc * (s.norm() + p.norm()));
            assert!(
                (got - want).norm() <= 1e-10 * scale,
                "s = {s}: det = {got}, prod = {want}"
            );
        }
    }

    #[test]
    fn design_md_example() {
        let k = chain_gains(&real(&[-1.0, -2.0, -3.0, -4.0])).unwrap();
        assert_eq!(k.as_slice(), &[-24.0, -50.0, -35.0, -10.0]);
        let ks = chain_gains_static(&[-1.0, -2.0, -3.0, -4.0].map(|r| Complex64::new(r, 0.0))).unwrap();
        assert_eq!(ks.as_slice(), k.as_slice());
    }

    #[test]
    fn repeated_poles() {
        // (s + 2)^4 = s^4 + 8 s^3 + 24 s^2 + 32 s + 16
        let k = chain_gains_real(&[-2.0; 4]).unwrap();
        assert_eq!(k.as_slice(), &[-16.0, -32.0, -24.0, -8.0]);
        let (a, b) = integrator_chain(4);
        let k2 = ackermann(&a, &b, &real(&[-2.0; 4])).unwrap();
        for i in 0..4 {
            assert!((k2[i] - k[i]).abs() < 1e-12, "{k2} vs {k}");
        }
        assert_char_poly(&(&a + &b * k2.transpose()), &real(&[-2.0; 4]));
    }

    #[test]
    fn complex_pairs_and_repeated_complex() {
        // (s^2 + 2 s + 5)^2: the repeated complex pair -1 +- 2i (twice)
        let p = vec![
            Complex64::new(-1.0, 2.0),
            Complex64::new(-1.0, -2.0),
            Complex64::new(-1.0, 2.0),
            Complex64::new(-1.0, -2.0),
        ];
        // (s^2 + 2s + 5)^2 = s^4 + 4 s^3 + 14 s^2 + 20 s + 25
        let a = monic_poly_from_roots(&p).unwrap();
        assert_eq!(a, vec![25.0, 20.0, 14.0, 4.0]);
        let (am, bm) = integrator_chain(4);
        let k = ackermann(&am, &bm, &p).unwrap();
        assert_char_poly(&(&am + &bm * k.transpose()), &p);
    }

    #[test]
    fn missing_conjugate_is_an_error() {
        let p = [Complex64::new(-1.0, 2.0), Complex64::new(-1.0, 2.0)];
        match chain_gains(&p) {
            Err(ControlError::MissingConjugate { index: 0, re, im, .. }) => {
                assert_eq!((re, im), (-1.0, 2.0));
            }
            other => panic!("expected MissingConjugate, got {other:?}"),
        }
        // a pair repeated twice needs two conjugates
        let p3 = [
            Complex64::new(-1.0, 2.0),
            Complex64::new(-1.0, -2.0),
            Complex64::new(-1.0, 2.0),
        ];
        assert!(matches!(
            chain_gains(&p3),
            Err(ControlError::MissingConjugate { index: 2, .. })
        ));
        let nan = [Complex64::new(f64::NAN, 0.0)];
        assert!(matches!(
            chain_gains(&nan),
            Err(ControlError::NonFinitePole { index: 0, .. })
        ));
    }

    #[test]
    fn general_pair_closed_loop_eigenvalues() {
        // a non-companion controllable pair (DC motor + integrator style)
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, -0.5, 2.0, 0.0, -1.0, -3.0]);
        let b = DVector::from_column_slice(&[0.0, 0.3, 1.0]);
        let p = vec![
            Complex64::new(-2.0, 0.0),
            Complex64::new(-1.0, 1.5),
            Complex64::new(-1.0, -1.5),
        ];
        let k = ackermann(&a, &b, &p).unwrap();
        let mut got = closed_loop_poles(&a, &b, &k).unwrap();
        // distinct poles: eigenvalues are well conditioned, match to 1e-9
        for want in &p {
            let (idx, d) = got
                .iter()
                .enumerate()
                .map(|(i, g)| (i, (g - want).norm()))
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .unwrap();
            assert!(d < 1e-9, "pole {want} not found in {got:?}");
            got.remove(idx);
        }
        assert_char_poly(&(&a + &b * k.transpose()), &p);
    }

    #[test]
    fn uncontrollable_pair_is_named() {
        // x2 is decoupled from u
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -2.0]);
        let b = DVector::from_column_slice(&[1.0, 0.0]);
        match ackermann(&a, &b, &real(&[-3.0, -4.0])) {
            Err(ControlError::Uncontrollable {
                rank: 1,
                n: 2,
                sigma_min,
                rtol,
                ..
            }) => {
                assert!(sigma_min <= 1e-12);
                assert_eq!(rtol, CONTROLLABILITY_RTOL);
            }
            other => panic!("expected Uncontrollable, got {other:?}"),
        }
        assert!(matches!(
            ackermann(&a, &DVector::from_column_slice(&[1.0, 1.0]), &real(&[-3.0])),
            Err(ControlError::PoleCount { n: 2, got: 1 })
        ));
        assert!(matches!(
            ackermann(&a, &DVector::from_column_slice(&[1.0]), &real(&[-3.0, -4.0])),
            Err(ControlError::Shape { .. })
        ));
    }

    #[test]
    fn static_matches_dynamic() {
        let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, 2.0, -0.1);
        let b = SVector::<f64, 2>::new(0.0, 1.0);
        let k = ackermann_static(&a, &b, &real(&[-1.0, -2.0])).unwrap();
        let acl = a + b * k.transpose();
        // s^2 + 3 s + 2: trace -3, det 2
        assert!((acl.trace() + 3.0).abs() < 1e-12);
        assert!((acl.determinant() - 2.0).abs() < 1e-12);
    }

    mod props {
        use super::*;
        use proptest::prelude::*;

        proptest! {
            #![proptest_config(ProptestConfig { cases: 64, rng_seed: proptest::test_runner::RngSeed::Fixed(0x90135eed), failure_persistence: None, ..ProptestConfig::default() })]
            /// Random 4x4 pairs (entries in [-2, 2]) and a random set of two real
            /// poles and one complex pair: the closed-loop polynomial matches.
            #[test]
            fn random_pairs(
                entries in proptest::collection::vec(-2.0f64..2.0, 20),
                r1 in -5.0f64..-0.1, r2 in -5.0f64..-0.1, re in -3.0f64..-0.1, im in 0.1f64..3.0,
            ) {
                let a = DMatrix::from_column_slice(4, 4, &entries[..16]);
                let b = DVector::from_column_slice(&entries[16..]);
                let p = vec![Complex64::new(r1, 0.0), Complex64::new(r2, 0.0),
                             Complex64::new(re, im), Complex64::new(re, -im)];
                let ctrb = controllability(&a, &b, 1e-6).unwrap();
                prop_assume!(ctrb.is_controllable());
                // keep reasonably conditioned draws so 1e-10 relative is a fair bound
                prop_assume!(ctrb.sigma_min > 1e-3 * ctrb.sigma_max);
                let k = ackermann(&a, &b, &p).unwrap();
                let acl = &a + &b * k.transpose();
                for s in [Complex64::new(0.3, 0.0), Complex64::new(-1.7, 0.4), Complex64::new(2.0, -1.1)] {
                    let got = char_poly_at(&acl, s);
                    let want = prod_at(&p, s);
                    let scale = p.iter().fold(1.0, |acc, q| acc * (s.norm() + q.norm()));
                    let kscale = 1.0 + k.norm();
                    prop_assert!((got - want).norm() <= 1e-9 * scale * kscale * kscale,
                        "s = {}: {} vs {}", s, got, want);
                }
            }
        }
    }
}

//! The sine and cosine of every `f64` evaluation of an [`Expr`](crate::Expr) in this crate: the
//! tree evaluator ([`Func::apply_f64`](crate::Func::apply_f64), so `Expr::eval` and the numeric
//! zero test), the interpreter of compiled programs and their native code. All three call these
//! functions, so a program gives the same bits on every backend and the same bits as the
//! expression it was compiled from.
//!
//! They are musl's algorithms as the `libm` crate ports them (Payne–Hanek/Cody–Waite argument
//! reduction and the `__sin`/`__cos` kernels), with an error below 1 ulp. They replace the
//! platform libm's (glibc's) because a glibc `sin`, `cos` or `sincos` saves, sets and restores the
//! SSE rounding mode on every call (`stmxcsr`/`ldmxcsr`), and in a closed-loop right-hand side
//! the trigonometric calls are a third of the time: on this project's flexible-joint loop glibc's
//! `sincos` takes about 106 instructions a call. The two libms differ in the last bit for about
//! 3 % of arguments (at most 1 ulp; measured over 4e6 arguments in [-10, 10]).
//!
//! `sin_cos(x)` equals `(sin(x), cos(x))` bit for bit (the same reduction and kernels), so fusing
//! a `sin` and a `cos` of one argument into one call changes no result.
//!
//! [`Scalar`](crate::Scalar)'s `f64` implementation (hand-written models) and the interval
//! enclosures keep the standard library's functions: the enclosures widen by their own error
//! bound and do not need the same bits.

/// $\sin x$ (musl's algorithm, error < 1 ulp).
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// $\cos x$ (musl's algorithm, error < 1 ulp).
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// $(\sin x, \cos x)$ in one argument reduction; equal to `(sin(x), cos(x))` bit for bit.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fixed xorshift sequence of arguments: small, moderate, huge and arbitrary bit patterns
    /// (the large-argument reduction path included).
    fn arguments() -> impl Iterator<Item = f64> {
        let mut s: u64 = 0x1234_5678_9abc_def0;
        (0..200_000u64).map(move |i| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let unit = s as f64 / u64::MAX as f64 - 0.5;
            match i % 4 {
                0 => unit * 20.0,
                1 => unit * 2e6,
                2 => f64::from_bits(s),
                _ => unit * 1e-3,
            }
        })
    }

    #[test]
    fn sin_cos_is_sin_and_cos_bit_for_bit() {
        for x in arguments() {
            let (s, c) = sin_cos(x);
            assert_eq!(s.to_bits(), sin(x).to_bits(), "sin({x:e})");
            assert_eq!(c.to_bits(), cos(x).to_bits(), "cos({x:e})");
        }
    }

    #[test]
    fn within_one_ulp_of_the_platform_libm() {
        // Both are faithful (error < 1 ulp), so they differ by at most one ulp where finite.
        for x in arguments().filter(|x| x.is_finite()) {
            for (ours, std) in [(sin(x), x.sin()), (cos(x), x.cos())] {
                let ulps = (ours.to_bits() as i64).wrapping_sub(std.to_bits() as i64).abs();
                assert!(ulps <= 1, "x = {x:e}: {ours:e} vs {std:e}");
            }
        }
    }
}

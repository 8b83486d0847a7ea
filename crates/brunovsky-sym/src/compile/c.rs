//! C99 source for a compiled program: the same instructions as straight-line C with `math.h`.

use std::fmt::Write as _;

use super::{Compiled, Op, R};

/// A C99 literal that reads back as exactly `v` (17 significant digits; non-finite values as
/// `math.h` macros).
fn lit(v: f64) -> String {
    if v.is_nan() {
        "NAN".into()
    } else if v.is_infinite() {
        if v > 0.0 {
            "INFINITY".into()
        } else {
            "(-INFINITY)".into()
        }
    } else {
        format!("{v:.16e}")
    }
}

impl Compiled {
    /// The program as one C99 function `void NAME(const double *x, double *out)` (`x`:
    /// `n_inputs` entries, `out`: `n_outputs`), allocation-free, using only `math.h` (`sin`, `cos`,
    /// `tan`, `exp`, `log`, `pow`, `sqrt`, `fabs`). Every instruction is one statement computing
    /// the same IEEE operation as the interpreter; compiled without contraction
    /// (`-ffp-contract=off`, no `-ffast-math`) the arithmetic rounds identically, and the math
    /// library calls differ from Rust's only where the C library differs.
    ///
    /// `name` must be a C identifier (the caller's responsibility; it is written verbatim).
    ///
    /// # Examples
    /// ```
    /// use brunovsky_sym::{compile, parse, Symbol};
    /// let c = compile(&[parse("x*sin(x)").unwrap()], &[Symbol::new("x")]).unwrap();
    /// let src = c.to_c("f");
    /// assert!(src.starts_with("void f(const double *x, double *out)"));
    /// assert!(src.contains("sin("));
    /// ```
    pub fn to_c(&self, name: &str) -> String {
        let reg = |r: R| {
            if (r as usize) < self.n_inputs {
                format!("x[{r}]")
            } else {
                format!("r{r}")
            }
        };
        let mut s = format!("void {name}(const double *x, double *out)\n{{\n");
        for op in &self.ops {
            let line = match *op {
                Op::Const { dst, v } => format!("{} = {}", reg(dst), lit(v)),
                Op::Add { dst, a, b } => format!("{} = {} + {}", reg(dst), reg(a), reg(b)),
                Op::Sub { dst, a, b } => format!("{} = {} - {}", reg(dst), reg(a), reg(b)),
                Op::MulAdd { dst, a, b, c } => {
                    format!("{} = {} + {} * {}", reg(dst), reg(a), lit(c), reg(b))
                }
                Op::AddC { dst, a, c } => format!("{} = {} + {}", reg(dst), reg(a), lit(c)),
                Op::Mul { dst, a, b } => format!("{} = {} * {}", reg(dst), reg(a), reg(b)),
                Op::MulC { dst, a, c } => format!("{} = {} * {}", reg(dst), lit(c), reg(a)),
                Op::Div { dst, a, b } => format!("{} = {} / {}", reg(dst), reg(a), reg(b)),
                Op::CDiv { dst, a, c } => format!("{} = {} / {}", reg(dst), lit(c), reg(a)),
                Op::Neg { dst, a } => format!("{} = -{}", reg(dst), reg(a)),
                Op::Sqrt { dst, a } => format!("{} = sqrt({})", reg(dst), reg(a)),
                Op::Powf { dst, a, e } => format!("{} = pow({}, {})", reg(dst), reg(a), lit(e)),
                Op::Sin { dst, a } => format!("{} = sin({})", reg(dst), reg(a)),
                Op::Cos { dst, a } => format!("{} = cos({})", reg(dst), reg(a)),
                Op::SinCos { s: rs, c, a } => {
                    format!(
                        "{} = sin({}); const double {} = cos({})",
                        reg(rs),
                        reg(a),
                        reg(c),
                        reg(a)
                    )
                }
                Op::Tan { dst, a } => format!("{} = tan({})", reg(dst), reg(a)),
                Op::Exp { dst, a } => format!("{} = exp({})", reg(dst), reg(a)),
                Op::Ln { dst, a } => format!("{} = log({})", reg(dst), reg(a)),
                Op::Abs { dst, a } => format!("{} = fabs({})", reg(dst), reg(a)),
            };
            let _ = writeln!(s, "    const double {line};");
        }
        for (i, &r) in self.outputs.iter().enumerate() {
            let _ = writeln!(s, "    out[{i}] = {};", reg(r));
        }
        s.push_str("}\n");
        s
    }
}

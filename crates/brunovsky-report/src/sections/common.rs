//! Helpers shared by the sections: expressions as formulas, time series as plot points.

use brunovsky_sym::Expr;

use crate::Math;

/// Whether brunovsky-sym's LaTeX and MathML printers are available. Until
/// they are, formulas built from expressions are shown in their text form.
pub const SYM_PRINTERS: bool = true;

/// An expression in the three forms (text only while [`SYM_PRINTERS`] is off).
pub fn ex(e: &Expr) -> Math {
    if SYM_PRINTERS {
        Math::raw(e.to_mathml(), e.to_latex(), e.to_text())
    } else {
        Math::text_only(e.to_text())
    }
}

/// A column vector of expressions.
pub fn column(v: &[Expr]) -> Math {
    Math::column(&v.iter().map(ex).collect::<Vec<_>>())
}

/// A matrix of expressions, `rows[i][j]`.
pub fn matrix(rows: &[Vec<Expr>]) -> Math {
    Math::matrix(
        &rows
            .iter()
            .map(|r| r.iter().map(ex).collect())
            .collect::<Vec<_>>(),
    )
}

/// `(t, y)` pairs of one component of a sampled trajectory.
pub fn series(t: &[f64], y: impl Iterator<Item = f64>) -> Vec<(f64, f64)> {
    t.iter().copied().zip(y).collect()
}

/// The verdict on a printed formula: our expression minus the printed one,
/// simplified, and whether it is zero (exactly, or by seeded sampling; the
/// method is named).
pub struct FormulaCheck {
    /// `ours - printed`, simplified.
    pub difference: Expr,
    /// Whether the difference is zero.
    pub equal: bool,
    /// `exact`, `randomized identity test (...)` or `sampled (N points, seed S)`.
    pub method: String,
}

/// Compares `ours` with a printed formula.
pub fn check_formula(ours: &Expr, printed: &Expr) -> FormulaCheck {
    let difference = (ours - printed).simplify();
    let verdict = difference.is_zero();
    let method = verdict.method().to_string();
    FormulaCheck {
        difference,
        equal: verdict.is_zero(),
        method,
    }
}

/// Appends a formula claim to a table of published numbers: the printed text,
/// ours, the simplified difference with the method that decided, and the verdict.
pub fn claim_row(t: &mut crate::Table, quantity: &str, printed_src: &str, printed: &Expr, ours: &Expr) {
    let c = check_formula(ours, printed);
    let diff = if c.equal {
        format!("0 ({})", c.method)
    } else {
        format!("{} ({})", c.difference, c.method)
    };
    let status = if c.equal {
        crate::Status::Reproduced
    } else {
        crate::Status::NotReproduced { ours: ours.to_text() }
    };
    t.claim(quantity, printed_src, &ours.to_text(), &diff, status);
}

/// Parses a printed formula (system-file syntax).
///
/// # Errors
/// The parser's error, with the formula quoted.
pub fn parse_printed(src: &str) -> Result<Expr, crate::BoxError> {
    brunovsky_sym::parse(src).map_err(|e| format!("printed formula `{src}`: {e}").into())
}

//! The cell grids of heat and category maps: edges from centres and the shape check.

use super::bad;
use crate::ReportError;

/// Cell edges from increasing cell centres (midpoints; the ends mirror the neighbours).
pub(super) fn edges(c: &[f64]) -> Vec<f64> {
    if c.len() == 1 {
        return vec![c[0] - 0.5, c[0] + 0.5];
    }
    let mut e = Vec::with_capacity(c.len() + 1);
    e.push(c[0] - 0.5 * (c[1] - c[0]));
    for w in c.windows(2) {
        e.push(0.5 * (w[0] + w[1]));
    }
    let n = c.len();
    e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
    e
}

/// Checks that `xs`, `ys` are finite, non-empty and strictly increasing and that the values are
/// `rows` rows (`lens` their lengths) of `xs.len()` each, i.e. `values[iy][ix]`.
pub(super) fn check_grid(
    id: &str,
    xs: &[f64],
    ys: &[f64],
    rows: usize,
    mut lens: impl Iterator<Item = usize>,
) -> Result<(), ReportError> {
    let increasing =
        |v: &[f64]| !v.is_empty() && v.iter().all(|x| x.is_finite()) && v.windows(2).all(|w| w[0] < w[1]);
    if !increasing(xs) || !increasing(ys) {
        return Err(bad(
            id,
            "grid centres must be finite, non-empty and strictly increasing",
        ));
    }
    if rows != ys.len() || lens.any(|l| l != xs.len()) {
        return Err(bad(
            id,
            &format!("values must be {} rows of {} (ys × xs)", ys.len(), xs.len()),
        ));
    }
    Ok(())
}

//! Clipping lines to the plotted ranges (plotters does not clip): Liang–Barsky
//! on each segment of a polyline.

/// Whether `p` lies in the closed box `xr × yr`.
pub(super) fn inside(p: (f64, f64), xr: (f64, f64), yr: (f64, f64)) -> bool {
    p.0 >= xr.0 && p.0 <= xr.1 && p.1 >= yr.0 && p.1 <= yr.1
}

/// Splits a polyline into the pieces inside the box (Liang–Barsky clipping of
/// each segment); non-finite points break the line.
pub fn clip_polyline(points: &[(f64, f64)], xr: (f64, f64), yr: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let finite = |p: (f64, f64)| p.0.is_finite() && p.1.is_finite();
    if points.len() == 1 && finite(points[0]) && inside(points[0], xr, yr) {
        return vec![points.to_vec()];
    }
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        let clipped = if finite(a) && finite(b) {
            clip_segment(a, b, xr, yr)
        } else {
            None
        };
        match clipped {
            Some((p, q, p_is_a, q_is_b)) => {
                if cur.is_empty() || !p_is_a {
                    if cur.len() > 1 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                    cur.push(p);
                }
                cur.push(q);
                if !q_is_b {
                    out.push(std::mem::take(&mut cur));
                }
            }
            None => {
                if cur.len() > 1 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() > 1 {
        out.push(cur);
    }
    out
}

/// The part of a segment inside a box, and whether its ends are the segment's own.
type Clipped = ((f64, f64), (f64, f64), bool, bool);

/// Liang–Barsky: the part of segment `a b` inside the box, and whether its ends are the originals.
fn clip_segment(a: (f64, f64), b: (f64, f64), xr: (f64, f64), yr: (f64, f64)) -> Option<Clipped> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-dx, a.0 - xr.0),
        (dx, xr.1 - a.0),
        (-dy, a.1 - yr.0),
        (dy, yr.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
    Some((
        if t0 == 0.0 { a } else { at(t0) },
        if t1 == 1.0 { b } else { at(t1) },
        t0 == 0.0,
        t1 == 1.0,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_splits_at_the_box() {
        let pts = vec![(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.5, 0.5)];
        let segs = clip_polyline(&pts, (-1.0, 1.0), (-1.0, 1.0));
        assert_eq!(segs.len(), 2);
        assert_eq!(segs[0], vec![(0.0, 0.0), (1.0, 0.0)]);
        assert_eq!(segs[1], vec![(1.0, 1.0), (0.5, 0.5)]);
        let gap = clip_polyline(
            &[(0.0, 0.0), (0.5, 0.0), (f64::NAN, 0.0), (0.1, 0.1), (0.2, 0.2)],
            (-1.0, 1.0),
            (-1.0, 1.0),
        );
        assert_eq!(gap.len(), 2);
    }
}

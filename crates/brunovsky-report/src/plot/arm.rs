//! Drawings of a planar two-link arm along a motion.

use plotters::prelude::*;

use super::frame::{Frame, draw_cartesian, equalize, plotting_dims};
use super::series::draw_polyline;
use super::{Legend, PALETTE, bad, finish};
use crate::ReportError;
use crate::model::{DataTable, Plot, Value};

/// A drawing of a planar two-link arm along a motion: each frame is
/// `[base, elbow, tip]`; earlier frames are lighter. The tip's path and the
/// target are drawn on top; the scale is equal on both axes.
#[derive(Clone, Debug)]
pub struct ArmDrawing {
    /// Title.
    pub title: String,
    /// The arm at successive times.
    pub frames: Vec<[(f64, f64); 3]>,
    /// The tip's path (all output times).
    pub path: Vec<(f64, f64)>,
    /// The target `r_d`.
    pub target: Option<(f64, f64)>,
    /// Half-width of the window (e.g. `l1 + l2 + 0.2`).
    pub reach: f64,
    /// Size in pixels (square is best).
    pub size: (u32, u32),
}

impl ArmDrawing {
    /// Draws the arm.
    ///
    /// # Errors
    /// [`ReportError::BadData`] without frames or with a non-positive reach;
    /// [`ReportError::Plot`] when drawing fails.
    pub fn render(&self, id: &str, caption: &str) -> Result<Plot, ReportError> {
        if self.frames.is_empty() || self.reach.is_nan() || self.reach <= 0.0 {
            return Err(bad(
                id,
                "an arm drawing needs at least one frame and a positive reach",
            ));
        }
        let r = self.reach;
        let dims = plotting_dims(self.size, &self.title, id)?;
        let (xr, yr) = equalize((-r, r), (-r, r), dims);
        let frame = Frame {
            id,
            size: self.size,
            title: &self.title,
            x_label: "x (m)",
            y_label: "y (m)",
            log_y: false,
            x_labels: None,
        };
        let svg = draw_cartesian(frame, xr, yr, (Legend::LowerLeft, 11), |chart| {
            let n = self.frames.len();
            for (k, fr) in self.frames.iter().enumerate() {
                let t = if n > 1 { k as f64 / (n - 1) as f64 } else { 1.0 };
                let c1 = PALETTE[0].mix(0.2 + 0.8 * t);
                let c2 = PALETTE[1].mix(0.2 + 0.8 * t);
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![fr[0], fr[1]],
                        c1.stroke_width(2),
                    )))
                    .map_err(|e| e.to_string())?;
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![fr[1], fr[2]],
                        c2.stroke_width(2),
                    )))
                    .map_err(|e| e.to_string())?;
            }
            let c = PALETTE[6];
            let last = self.frames[n - 1];
            chart
                .draw_series([last[0], last[1]].map(|p| Circle::new(p, 3, c.filled())))
                .map_err(|e| e.to_string())?;
            draw_polyline(chart, &self.path, PALETTE[2].stroke_width(2), xr, yr)?;
            if let Some(t) = self.target {
                let tc = PALETTE[1];
                chart
                    .draw_series(std::iter::once(Cross::new(t, 7, tc.stroke_width(2))))
                    .map_err(|e| e.to_string())?
                    .label("target r_d")
                    .legend(move |(x, y)| Cross::new((x + 7, y), 5, tc.stroke_width(2)));
            }
            let (l1, l2, p) = (PALETTE[0], PALETTE[1], PALETTE[2]);
            chart
                .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                .map_err(|e| e.to_string())?
                .label("link 1 (light: early)")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], l1.stroke_width(2)));
            chart
                .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                .map_err(|e| e.to_string())?
                .label("link 2")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], l2.stroke_width(2)));
            chart
                .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                .map_err(|e| e.to_string())?
                .label("tip path")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], p.stroke_width(2)));
            Ok(true)
        })?;
        let mut data = DataTable::new(&[
            "frame", "base_x", "base_y", "elbow_x", "elbow_y", "tip_x", "tip_y",
        ]);
        for (k, f) in self.frames.iter().enumerate() {
            let mut row = vec![Value::Num(k as f64)];
            for p in f {
                row.push(Value::Num(p.0));
                row.push(Value::Num(p.1));
            }
            data.rows.push(row);
        }
        Ok(finish(id, caption, svg, data))
    }
}

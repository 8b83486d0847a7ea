//! Phase portraits: trajectories in the plane with their start points, an
//! arrowhead for the direction of time, and the equilibria.

use plotters::prelude::*;

use super::clip::inside;
use super::frame::{Frame, draw_cartesian};
use super::series::{draw_markers, draw_polyline};
use super::{Chart, Legend, Marker, PALETTE, bad, finish};
use crate::ReportError;
use crate::model::{DataTable, Plot, Value};

/// A phase portrait: trajectories from a grid of initial states, their start
/// points, and the equilibria (filled: stable, open: unstable).
#[derive(Clone, Debug)]
pub struct PhasePortrait {
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Trajectories, each a polyline in the phase plane.
    pub trajectories: Vec<Vec<(f64, f64)>>,
    /// Equilibria.
    pub equilibria: Vec<Marker>,
    /// The window shown.
    pub x_range: (f64, f64),
    /// The window shown.
    pub y_range: (f64, f64),
}

impl PhasePortrait {
    /// Draws the portrait (720 × 440 px).
    ///
    /// # Errors
    /// [`ReportError::Plot`] when drawing fails, [`ReportError::BadData`] for an empty window.
    pub fn render(&self, id: &str, caption: &str) -> Result<Plot, ReportError> {
        let (xr, yr) = (self.x_range, self.y_range);
        if !(xr.0 < xr.1 && yr.0 < yr.1) {
            return Err(bad(id, "the window must have lo < hi on both axes"));
        }
        let frame = Frame {
            id,
            size: (720, 440),
            title: &self.title,
            x_label: &self.x_label,
            y_label: &self.y_label,
            log_y: false,
            x_labels: None,
        };
        let svg = draw_cartesian(frame, xr, yr, (Legend::UpperRight, 12), |chart| {
            let c = PALETTE[0];
            for tr in &self.trajectories {
                draw_polyline(chart, tr, c.mix(0.45).stroke_width(1), xr, yr)?;
                if let Some(&p) = tr.first()
                    && inside(p, xr, yr)
                {
                    chart
                        .draw_series(std::iter::once(Circle::new(p, 2, c.filled())))
                        .map_err(|e| e.to_string())?;
                }
                // An arrowhead a third of the way along shows the direction of time.
                if tr.len() > 6 {
                    let k = tr.len() / 3;
                    let (a, b) = (tr[k - 1], tr[k]);
                    if inside(a, xr, yr) && inside(b, xr, yr) {
                        chart
                            .draw_series(std::iter::once(arrowhead(chart, a, b, c)))
                            .map_err(|e| e.to_string())?;
                    }
                }
            }
            draw_markers(chart, &self.equilibria, xr, yr)?;
            Ok(false)
        })?;
        let mut data = DataTable::new(&["trajectory", "x", "y"]);
        for (k, tr) in self.trajectories.iter().enumerate() {
            for &(x, y) in tr {
                data.rows
                    .push(vec![Value::Num(k as f64), Value::Num(x), Value::Num(y)]);
            }
        }
        for m in &self.equilibria {
            data.rows.push(vec![
                Value::Text(format!("equilibrium: {}", m.label)),
                Value::Num(m.at.0),
                Value::Num(m.at.1),
            ]);
        }
        Ok(finish(id, caption, svg, data))
    }
}

fn arrowhead(chart: &Chart<'_, '_>, a: (f64, f64), b: (f64, f64), c: RGBColor) -> Polygon<(f64, f64)> {
    // Build the head in pixel space so it has the same shape whatever the axis scales.
    let pa = chart.backend_coord(&a);
    let pb = chart.backend_coord(&b);
    let (dx, dy) = ((pb.0 - pa.0) as f64, (pb.1 - pa.1) as f64);
    let len = (dx * dx + dy * dy).sqrt().max(1e-9);
    let (ux, uy) = (dx / len, dy / len);
    let (sx, sy) = (pixel_scale(chart, true), pixel_scale(chart, false));
    let tip = b;
    let back = |w: f64| {
        let px = -7.0 * ux + w * -uy;
        let py = -7.0 * uy + w * ux;
        (tip.0 + px * sx, tip.1 - py * sy)
    };
    Polygon::new(vec![tip, back(3.5), back(-3.5)], c.filled())
}

/// Data units per pixel along x (`true`) or y.
fn pixel_scale(chart: &Chart<'_, '_>, x: bool) -> f64 {
    let area = chart.plotting_area();
    let (w, h) = area.dim_in_pixel();
    let xr = area.get_x_range();
    let yr = area.get_y_range();
    if x {
        (xr.end - xr.start) / w.max(1) as f64
    } else {
        (yr.end - yr.start) / h.max(1) as f64
    }
}

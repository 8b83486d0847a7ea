//! Category maps: which of a few outcomes each cell of a grid of initial
//! states had, with a legend of the categories that occur.

use plotters::prelude::*;

use super::frame::{Frame, draw_cartesian};
use super::grid::{check_grid, edges};
use super::series::draw_markers;
use super::{Legend, Marker, PALETTE, bad, finish};
use crate::ReportError;
use crate::model::{DataTable, Plot, Value};

/// A map of categories (e.g. "converged", "stalled") over a grid of initial
/// states: `cells[iy][ix]` indexes `categories`.
#[derive(Clone, Debug)]
pub struct CategoryMap {
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Cell centres along x, increasing.
    pub xs: Vec<f64>,
    /// Cell centres along y, increasing.
    pub ys: Vec<f64>,
    /// `cells[iy][ix]`: index into `categories`.
    pub cells: Vec<Vec<usize>>,
    /// Category names and their palette colour (`None`: light grey).
    pub categories: Vec<(String, Option<usize>)>,
    /// Labelled points on top.
    pub markers: Vec<Marker>,
    /// Size in pixels.
    pub size: (u32, u32),
}

impl CategoryMap {
    /// Draws the map with a legend of the categories that occur.
    ///
    /// # Errors
    /// [`ReportError::BadData`] for a bad grid or a category index out of range;
    /// [`ReportError::Plot`] when drawing fails.
    pub fn render(&self, id: &str, caption: &str) -> Result<Plot, ReportError> {
        check_grid(
            id,
            &self.xs,
            &self.ys,
            self.cells.len(),
            self.cells.iter().map(Vec::len),
        )?;
        if let Some(&c) = self.cells.iter().flatten().find(|&&c| c >= self.categories.len()) {
            return Err(bad(
                id,
                &format!("category index {c} but only {} categories", self.categories.len()),
            ));
        }
        let color = |k: usize| match self.categories[k].1 {
            Some(p) => PALETTE[p % PALETTE.len()],
            None => RGBColor(215, 215, 215),
        };
        let xe = edges(&self.xs);
        let ye = edges(&self.ys);
        let (xr, yr) = ((xe[0], xe[xe.len() - 1]), (ye[0], ye[ye.len() - 1]));
        let frame = Frame {
            id,
            size: self.size,
            title: &self.title,
            x_label: &self.x_label,
            y_label: &self.y_label,
            log_y: false,
            x_labels: None,
        };
        let svg = draw_cartesian(frame, xr, yr, (Legend::UpperRight, 12), |chart| {
            let mut rects = Vec::new();
            for (iy, row) in self.cells.iter().enumerate() {
                for (ix, &k) in row.iter().enumerate() {
                    rects.push(Rectangle::new(
                        [(xe[ix], ye[iy]), (xe[ix + 1], ye[iy + 1])],
                        color(k).mix(0.85).filled(),
                    ));
                }
            }
            chart.draw_series(rects).map_err(|e| e.to_string())?;
            for (k, (name, _)) in self.categories.iter().enumerate() {
                let n = self.cells.iter().flatten().filter(|&&c| c == k).count();
                if n == 0 {
                    continue;
                }
                let c = color(k);
                chart
                    .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
                    .map_err(|e| e.to_string())?
                    .label(format!("{name} ({n})"))
                    .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], c.filled()));
            }
            draw_markers(chart, &self.markers, xr, yr)?;
            Ok(true)
        })?;
        let mut data = DataTable::new(&["x", "y", "category"]);
        for (iy, row) in self.cells.iter().enumerate() {
            for (ix, &k) in row.iter().enumerate() {
                data.rows.push(vec![
                    Value::Num(self.xs[ix]),
                    Value::Num(self.ys[iy]),
                    Value::Text(self.categories[k].0.clone()),
                ]);
            }
        }
        Ok(finish(id, caption, svg, data))
    }
}

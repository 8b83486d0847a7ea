//! Heat maps: a value per grid cell, coloured by [`viridis`](super::viridis)
//! (linear or by `log10`), with a colour bar; non-finite cells grey.

use plotters::prelude::*;

use super::colormap::viridis;
use super::grid::{check_grid, edges};
use super::series::draw_markers;
use super::{FONT, Marker, finish, perr};
use crate::ReportError;
use crate::model::{DataTable, Plot, Value};

/// A heat map of `values[iy][ix]` over cell centres `xs`, `ys`, with a colour bar.
/// Non-finite values are drawn grey and described by `missing`.
#[derive(Clone, Debug)]
pub struct HeatMap {
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Colour-bar label (with unit).
    pub value_label: String,
    /// Cell centres along x, increasing.
    pub xs: Vec<f64>,
    /// Cell centres along y, increasing.
    pub ys: Vec<f64>,
    /// `values[iy][ix]`.
    pub values: Vec<Vec<f64>>,
    /// Colour by `log10(value)` (values must be positive).
    pub log_color: bool,
    /// What a grey cell means ("did not settle").
    pub missing: String,
    /// Labelled points on top.
    pub markers: Vec<Marker>,
    /// Size in pixels (the colour bar takes 120 px on the right); `(760, 440)` is the usual.
    pub size: (u32, u32),
}

impl HeatMap {
    /// Draws the map.
    ///
    /// # Errors
    /// [`ReportError::BadData`] when the grid is empty, not increasing, or its
    /// shape differs from `values`; [`ReportError::Plot`] when drawing fails.
    pub fn render(&self, id: &str, caption: &str) -> Result<Plot, ReportError> {
        check_grid(
            id,
            &self.xs,
            &self.ys,
            self.values.len(),
            self.values.iter().map(Vec::len),
        )?;
        let tr = |v: f64| {
            if self.log_color {
                if v > 0.0 { v.log10() } else { f64::NAN }
            } else {
                v
            }
        };
        let finite: Vec<f64> = self
            .values
            .iter()
            .flatten()
            .map(|&v| tr(v))
            .filter(|v| v.is_finite())
            .collect();
        let (mut lo, mut hi) = finite
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        }
        if hi - lo < 1e-12 * (1.0 + lo.abs()) {
            (lo, hi) = (lo - 0.5, hi + 0.5);
        }
        let xe = edges(&self.xs);
        let ye = edges(&self.ys);
        let (xr, yr) = ((xe[0], xe[xe.len() - 1]), (ye[0], ye[ye.len() - 1]));
        let size = self.size;
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
            root.fill(&WHITE).map_err(|e| perr(id, e))?;
            let (left, right) = root.split_horizontally(size.0 - 120);
            let mut chart = ChartBuilder::on(&left)
                .caption(&self.title, (FONT, 17))
                .margin(10)
                .x_label_area_size(42)
                .y_label_area_size(64)
                .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
                .map_err(|e| perr(id, e))?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc(&self.x_label)
                .y_desc(&self.y_label)
                .label_style((FONT, 12))
                .axis_desc_style((FONT, 14))
                .draw()
                .map_err(|e| perr(id, e))?;
            let mut rects = Vec::new();
            for (iy, row) in self.values.iter().enumerate() {
                for (ix, &v) in row.iter().enumerate() {
                    let t = tr(v);
                    let color = if t.is_finite() {
                        viridis((t - lo) / (hi - lo))
                    } else {
                        RGBColor(200, 200, 200)
                    };
                    rects.push(Rectangle::new(
                        [(xe[ix], ye[iy]), (xe[ix + 1], ye[iy + 1])],
                        color.filled(),
                    ));
                }
            }
            chart.draw_series(rects).map_err(|e| perr(id, e))?;
            draw_markers(&mut chart, &self.markers, xr, yr).map_err(|m| ReportError::Plot {
                plot: id.into(),
                message: m,
            })?;
            // The colour bar.
            let label = if self.log_color {
                format!("log10 {}", self.value_label)
            } else {
                self.value_label.clone()
            };
            let mut bar = ChartBuilder::on(&right)
                .margin_top(40)
                .margin_bottom(52)
                .margin_right(8)
                .y_label_area_size(56)
                .build_cartesian_2d(0.0..1.0, lo..hi)
                .map_err(|e| perr(id, e))?;
            bar.configure_mesh()
                .disable_mesh()
                .disable_x_axis()
                .y_desc(label)
                .label_style((FONT, 11))
                .axis_desc_style((FONT, 12))
                .draw()
                .map_err(|e| perr(id, e))?;
            let n = 64;
            bar.draw_series((0..n).map(|k| {
                let a = lo + (hi - lo) * k as f64 / n as f64;
                let b = lo + (hi - lo) * (k + 1) as f64 / n as f64;
                Rectangle::new(
                    [(0.0, a), (1.0, b)],
                    viridis((k as f64 + 0.5) / n as f64).filled(),
                )
            }))
            .map_err(|e| perr(id, e))?;
            root.present().map_err(|e| perr(id, e))?;
        }
        let mut data = DataTable::new(&["x", "y", "value"]);
        for (iy, row) in self.values.iter().enumerate() {
            for (ix, &v) in row.iter().enumerate() {
                data.rows.push(vec![
                    Value::Num(self.xs[ix]),
                    Value::Num(self.ys[iy]),
                    Value::Num(v),
                ]);
            }
        }
        let caption = if self.values.iter().flatten().any(|v| !tr(*v).is_finite()) && !self.missing.is_empty()
        {
            format!("{caption} Grey cells: {}.", self.missing)
        } else {
            caption.to_string()
        };
        Ok(finish(id, &caption, svg, data))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heat_map_checks_its_shape() {
        let h = HeatMap {
            title: "h".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            value_label: "v".into(),
            xs: vec![0.0, 1.0],
            ys: vec![0.0],
            values: vec![vec![1.0]],
            log_color: false,
            missing: String::new(),
            markers: vec![],
            size: (760, 440),
        };
        assert!(matches!(h.render("h", "c"), Err(ReportError::BadData { .. })));
        let ok = HeatMap {
            values: vec![vec![1.0, f64::NAN]],
            missing: "failed".into(),
            ..h
        };
        let p = ok.render("h", "c").unwrap();
        assert!(p.caption.contains("Grey cells: failed."));
    }
}

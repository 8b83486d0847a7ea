//! Line plots: several series, a legend, optional fixed ranges, equal aspect
//! and a logarithmic y axis.

use super::frame::{Frame, data_ranges, draw_cartesian, equalize, plotting_dims};
use super::series::{Series, Style, draw_markers, draw_series};
use super::{Legend, Marker, PALETTE, bad, finish};
use crate::ReportError;
use crate::model::{DataTable, Plot, Value};

/// A line plot: several series, a legend, optional fixed ranges and equal aspect.
#[derive(Clone, Debug)]
pub struct LinePlot {
    /// Title drawn above the plot.
    pub title: String,
    /// x-axis label (with unit).
    pub x_label: String,
    /// y-axis label (with unit).
    pub y_label: String,
    /// The series.
    pub series: Vec<Series>,
    /// Labelled points.
    pub markers: Vec<Marker>,
    /// Fixed x range (default: the data's, padded).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range.
    pub y_range: Option<(f64, f64)>,
    /// Same scale on both axes (ranges are widened to fit).
    pub equal_aspect: bool,
    /// Legend position.
    pub legend: Legend,
    /// Size in pixels.
    pub size: (u32, u32),
    /// Logarithmic y axis (base 10): points with `y <= 0` are not drawn, ticks are labelled with
    /// the values (decades when the range spans two or more).
    pub log_y: bool,
    /// At most this many x tick labels (plotters picks round values), integers printed without
    /// decimals: `Some(k)` with `k` the number of integers in the range gives one label per integer.
    pub x_labels: Option<usize>,
}

impl LinePlot {
    /// An empty plot, 720 × 380 px.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        LinePlot {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            series: Vec::new(),
            markers: Vec::new(),
            x_range: None,
            y_range: None,
            equal_aspect: false,
            legend: Legend::UpperRight,
            size: (720, 380),
            log_y: false,
            x_labels: None,
        }
    }
    /// Adds a series drawn in `style`.
    #[allow(dead_code)] // the builder's vocabulary (the unit tests use it; the sections use add_colored)
    pub fn add(mut self, name: &str, points: Vec<(f64, f64)>, style: Style) -> Self {
        self.series.push(Series {
            name: name.to_string(),
            points,
            style,
            color: None,
        });
        self
    }
    /// Adds a series in a given palette colour.
    pub fn add_colored(mut self, name: &str, points: Vec<(f64, f64)>, style: Style, color: usize) -> Self {
        self.series.push(Series {
            name: name.to_string(),
            points,
            style,
            color: Some(color),
        });
        self
    }
    /// Adds a solid line.
    #[allow(dead_code)] // as `add`
    pub fn line(self, name: &str, points: Vec<(f64, f64)>) -> Self {
        self.add(name, points, Style::Line)
    }
    /// Adds a labelled marker.
    pub fn marker(mut self, at: (f64, f64), label: &str, filled: bool) -> Self {
        self.markers.push(Marker {
            at,
            label: label.to_string(),
            filled,
        });
        self
    }
    /// Fixes the x range.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }
    /// Fixes the y range.
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }
    /// Uses the same scale on both axes.
    pub fn equal_aspect(mut self) -> Self {
        self.equal_aspect = true;
        self
    }
    /// Sets the legend position.
    pub fn legend(mut self, at: Legend) -> Self {
        self.legend = at;
        self
    }
    /// Sets the size in pixels.
    pub fn size(mut self, w: u32, h: u32) -> Self {
        self.size = (w, h);
        self
    }
    /// Uses a logarithmic (base 10) y axis; a fixed y range is given in data units.
    pub fn log_y(mut self) -> Self {
        self.log_y = true;
        self
    }
    /// At most `k` x tick labels, integers printed without decimals (see [`LinePlot::x_labels`]).
    pub fn x_labels(mut self, k: usize) -> Self {
        self.x_labels = Some(k.max(2));
        self
    }

    /// Draws the plot.
    ///
    /// # Errors
    /// [`ReportError::BadData`] when no series has a finite point and no ranges
    /// are given; [`ReportError::Plot`] when drawing fails.
    pub fn render(&self, id: &str, caption: &str) -> Result<Plot, ReportError> {
        // On a log axis the chart is drawn in (x, log10 y); the data file keeps the values.
        let ty = |y: f64| {
            if !self.log_y {
                y
            } else if y > 0.0 {
                y.log10()
            } else {
                f64::NAN
            }
        };
        let series: Vec<Series> = self
            .series
            .iter()
            .map(|s| Series {
                points: s.points.iter().map(|&(x, y)| (x, ty(y))).collect(),
                ..s.clone()
            })
            .collect();
        let markers: Vec<Marker> = self
            .markers
            .iter()
            .map(|m| Marker {
                at: (m.at.0, ty(m.at.1)),
                ..m.clone()
            })
            .collect();
        let y_range = self.y_range.map(|(lo, hi)| (ty(lo), ty(hi)));
        if self.log_y && y_range.is_some_and(|(lo, hi)| !(lo.is_finite() && hi.is_finite())) {
            return Err(bad(id, "a logarithmic y range must be positive"));
        }
        let all = series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .chain(markers.iter().map(|m| m.at));
        let (mut xr, mut yr) = data_ranges(all, self.x_range, y_range)
            .ok_or_else(|| bad(id, "no finite point to draw and no ranges given"))?;
        if self.equal_aspect {
            let dims = plotting_dims(self.size, &self.title, id)?;
            (xr, yr) = equalize(xr, yr, dims);
        }
        let frame = Frame {
            id,
            size: self.size,
            title: &self.title,
            x_label: &self.x_label,
            y_label: &self.y_label,
            log_y: self.log_y,
            x_labels: self.x_labels,
        };
        let svg = draw_cartesian(frame, xr, yr, (self.legend, 13), |chart| {
            let mut any_label = false;
            for (i, s) in series.iter().enumerate() {
                let color = PALETTE[s.color.unwrap_or(i) % PALETTE.len()];
                any_label |= draw_series(chart, s, color, xr, yr)?;
            }
            draw_markers(chart, &markers, xr, yr)?;
            Ok(any_label)
        })?;
        let mut data = DataTable::new(&["series", "x", "y"]);
        for s in &self.series {
            for &(x, y) in &s.points {
                data.rows
                    .push(vec![Value::Text(s.name.clone()), Value::Num(x), Value::Num(y)]);
            }
        }
        for m in &self.markers {
            data.rows.push(vec![
                Value::Text(format!("marker: {}", m.label)),
                Value::Num(m.at.0),
                Value::Num(m.at.1),
            ]);
        }
        Ok(finish(id, caption, svg, data))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_plot_renders_svg_with_legend_and_data() {
        let p = LinePlot::new("t", "x", "y")
            .line("a & b", vec![(0.0, 0.0), (1.0, 1.0)])
            .add("ref", vec![(0.0, 1.0), (1.0, 0.0)], Style::Reference)
            .render("demo", "caption")
            .unwrap();
        assert!(p.svg.starts_with("<svg class=\"plot\""));
        assert!(p.svg.contains("a &amp; b"));
        assert_eq!(p.data.rows.len(), 4);
    }

    #[test]
    fn empty_plot_is_an_error() {
        let e = LinePlot::new("t", "x", "y")
            .line("a", vec![(f64::NAN, 1.0)])
            .render("demo", "c");
        assert!(matches!(e, Err(ReportError::BadData { .. })));
    }
}

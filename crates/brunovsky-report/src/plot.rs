//! Plots drawn with plotters' SVG backend into a `String` (inlined in the
//! HTML): line plots with several series and a legend (overlays), heat maps
//! (sweeps), category maps (convergence over a grid of initial states), phase
//! portraits and arm drawings.
//!
//! Every builder returns a [`Plot`] holding the SVG and, in long form, the
//! data drawn. Lines are clipped to the plotted ranges here (plotters does not
//! clip), and long series are thinned for drawing only: the data file keeps
//! every point.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::ReportError;
use crate::model::{DataTable, Plot, Value};

/// Colours of successive series (Okabe–Ito, readable by colour-blind readers).
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

const FONT: &str = "sans-serif";
/// Series longer than this are thinned for drawing (the data file keeps all points).
const MAX_DRAWN: usize = 800;

type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Style {
    /// A solid line, 2 px.
    Line,
    /// A wide translucent line: a reference another series is overlaid on.
    Reference,
    /// A dashed look, drawn as a thin line with dots at the data points.
    Thin,
    /// Markers only (a scatter).
    Points,
}

/// One named series of `(x, y)` points. Non-finite points break the line.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend entry (empty: no entry).
    pub name: String,
    /// The points.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub style: Style,
    /// Palette index (defaults to the series' position).
    pub color: Option<usize>,
}

/// Where the legend goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Legend {
    /// Upper right corner of the plotting area.
    UpperRight,
    /// Lower right corner.
    LowerRight,
    /// Upper left corner.
    UpperLeft,
    /// Lower left corner.
    LowerLeft,
}

impl Legend {
    fn position(self) -> SeriesLabelPosition {
        match self {
            Legend::UpperRight => SeriesLabelPosition::UpperRight,
            Legend::LowerRight => SeriesLabelPosition::LowerRight,
            Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
            Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
        }
    }
}

/// A labelled point drawn on top of a plot (an equilibrium, a target, a start).
#[derive(Clone, Debug)]
pub struct Marker {
    /// Where.
    pub at: (f64, f64),
    /// Its label (may be empty).
    pub label: String,
    /// Filled (`true`) or open circle.
    pub filled: bool,
}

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
                let s = Series {
                    name: String::new(),
                    points: tr.clone(),
                    style: Style::Line,
                    color: None,
                };
                draw_polyline(chart, &s.points, c.mix(0.45).stroke_width(1), xr, yr)?;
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
            let s = Series {
                name: "tip path".into(),
                points: self.path.clone(),
                style: Style::Line,
                color: None,
            };
            draw_polyline(chart, &s.points, PALETTE[2].stroke_width(2), xr, yr)?;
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

// ---------------------------------------------------------------------------
// helpers

fn perr(id: &str, e: impl std::fmt::Display) -> ReportError {
    ReportError::Plot {
        plot: id.to_string(),
        message: e.to_string(),
    }
}

fn bad(id: &str, reason: &str) -> ReportError {
    ReportError::BadData {
        what: format!("plot `{id}`"),
        reason: reason.to_string(),
    }
}

/// The frame of a Cartesian chart.
struct Frame<'s> {
    id: &'s str,
    size: (u32, u32),
    title: &'s str,
    x_label: &'s str,
    y_label: &'s str,
    /// The y coordinates are log10 of the values: label the ticks with the values.
    log_y: bool,
    /// At most this many x labels, integers without decimals.
    x_labels: Option<usize>,
}

/// Draws a titled Cartesian chart with a light mesh, calls `draw` on it and,
/// when `draw` returns `true` (it added labelled series), draws the legend.
fn draw_cartesian<F>(
    frame: Frame<'_>,
    xr: (f64, f64),
    yr: (f64, f64),
    (legend, legend_font): (Legend, u32),
    draw: F,
) -> Result<String, ReportError>
where
    F: FnOnce(&mut Chart<'_, '_>) -> Result<bool, String>,
{
    let Frame {
        id,
        size,
        title,
        x_label,
        y_label,
        log_y,
        x_labels,
    } = frame;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| perr(id, e))?;
        let mut chart = builder(&root, title)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(|e| perr(id, e))?;
        let log_label = |v: &f64| log_tick_label(*v);
        let x_label_text = |v: &f64| {
            if (v - v.round()).abs() < 1e-9 {
                format!("{:.0}", v.round())
            } else {
                format!("{v:.1}")
            }
        };
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(x_label)
            .y_desc(y_label)
            .label_style((FONT, 12))
            .axis_desc_style((FONT, 14))
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(215, 215, 215));
        if let Some(k) = x_labels {
            mesh.x_labels(k).x_label_formatter(&x_label_text);
        }
        if log_y {
            mesh.y_label_formatter(&log_label);
            let decades = yr.1 - yr.0;
            if decades >= 2.0 {
                // about one label per decade: the "nice" steps of the log10 range are then 1
                mesh.y_labels((decades.ceil() as usize + 1).min(12));
            }
        }
        mesh.draw().map_err(|e| perr(id, e))?;
        let labelled = draw(&mut chart).map_err(|m| ReportError::Plot {
            plot: id.to_string(),
            message: m,
        })?;
        if labelled {
            chart
                .configure_series_labels()
                .position(legend.position())
                .label_font((FONT, legend_font))
                .background_style(WHITE.mix(0.88))
                .border_style(BLACK.mix(0.4))
                .draw()
                .map_err(|e| perr(id, e))?;
        }
        root.present().map_err(|e| perr(id, e))?;
    }
    Ok(svg)
}

fn builder<'a, 'b>(
    root: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    title: &str,
) -> ChartBuilder<'a, 'b, SVGBackend<'b>> {
    let mut b = ChartBuilder::on(root);
    b.margin(12).x_label_area_size(44).y_label_area_size(66);
    if !title.is_empty() {
        b.caption(title, (FONT, 17));
    }
    b
}

/// The plotting area's size in pixels for a chart of this size and title.
fn plotting_dims(size: (u32, u32), title: &str, id: &str) -> Result<(u32, u32), ReportError> {
    let mut scratch = String::new();
    let root = SVGBackend::with_string(&mut scratch, size).into_drawing_area();
    let chart = builder(&root, title)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)
        .map_err(|e| perr(id, e))?;
    Ok(chart.plotting_area().dim_in_pixel())
}

/// Widens one of the ranges so one data unit has the same length in pixels on both axes.
fn equalize(xr: (f64, f64), yr: (f64, f64), (w, h): (u32, u32)) -> ((f64, f64), (f64, f64)) {
    let (w, h) = (w.max(1) as f64, h.max(1) as f64);
    let (sx, sy) = ((xr.1 - xr.0) / w, (yr.1 - yr.0) / h);
    if sx > sy {
        let c = 0.5 * (yr.0 + yr.1);
        let half = 0.5 * sx * h;
        (xr, (c - half, c + half))
    } else {
        let c = 0.5 * (xr.0 + xr.1);
        let half = 0.5 * sy * w;
        ((c - half, c + half), yr)
    }
}

/// The data's ranges, padded by 5 %, where no fixed range is given.
fn data_ranges(
    points: impl Iterator<Item = (f64, f64)>,
    fx: Option<(f64, f64)>,
    fy: Option<(f64, f64)>,
) -> Option<((f64, f64), (f64, f64))> {
    let inf = f64::INFINITY;
    let (mut x0, mut x1, mut y0, mut y1) = (inf, -inf, inf, -inf);
    for (x, y) in points {
        if !(x.is_finite() && y.is_finite()) {
            continue;
        }
        if fx.is_none_or(|(a, b)| x >= a && x <= b) {
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        x0 = x0.min(x);
        x1 = x1.max(x);
    }
    let pad = |lo: f64, hi: f64| {
        if !(lo.is_finite() && hi.is_finite()) {
            return None;
        }
        let span = hi - lo;
        if span <= 1e-12 * (1.0 + lo.abs().max(hi.abs())) {
            let d = 0.5 * (1.0 + lo.abs() * 0.1);
            Some((lo - d, hi + d))
        } else {
            Some((lo - 0.05 * span, hi + 0.05 * span))
        }
    };
    let xr = match fx {
        Some(r) => r,
        None => pad(x0, x1)?,
    };
    let yr = match fy {
        Some(r) => r,
        None => pad(y0, y1)?,
    };
    Some((xr, yr))
}

fn inside(p: (f64, f64), xr: (f64, f64), yr: (f64, f64)) -> bool {
    p.0 >= xr.0 && p.0 <= xr.1 && p.1 >= yr.0 && p.1 <= yr.1
}

/// The label of a tick at `v = log10(y)` on a logarithmic axis: `y` with two significant digits
/// (`0.001`, `0.032`, `10`, `1e-6`, `3.2e5`).
pub fn log_tick_label(v: f64) -> String {
    let y = 10f64.powf(v);
    if !y.is_finite() {
        return String::new();
    }
    let k = v.round();
    if (v - k).abs() < 1e-9 {
        // a decade
        return match k as i32 {
            k @ -3..=-1 => format!("{:.*}", (-k) as usize, y),
            k @ 0..=4 => format!("{:.0}", 10f64.powi(k)),
            k => format!("1e{k}"),
        };
    }
    if (1e-3..1e4).contains(&y) {
        let decimals = (1 - y.log10().floor() as i32).max(0) as usize;
        format!("{y:.decimals$}")
    } else {
        format!("{y:.1e}")
    }
}

/// Draws one series; returns whether it added a legend entry.
fn draw_series(
    chart: &mut Chart<'_, '_>,
    s: &Series,
    color: RGBColor,
    xr: (f64, f64),
    yr: (f64, f64),
) -> Result<bool, String> {
    let style = match s.style {
        Style::Line => color.stroke_width(2),
        Style::Reference => color.mix(0.3).stroke_width(7),
        Style::Thin => color.stroke_width(1),
        Style::Points => color.filled(),
    };
    let labelled = !s.name.is_empty();
    match s.style {
        Style::Points => {
            let pts = thin(&s.points).into_iter().filter(|&p| inside(p, xr, yr));
            let ann = chart
                .draw_series(pts.map(|p| Circle::new(p, 3, style)))
                .map_err(|e| e.to_string())?;
            if labelled {
                ann.label(&s.name)
                    .legend(move |(x, y)| Circle::new((x + 8, y), 3, style));
            }
        }
        _ => {
            draw_polyline(chart, &s.points, style, xr, yr)?;
            if s.style == Style::Thin {
                let pts: Vec<_> = thin(&s.points)
                    .into_iter()
                    .filter(|&p| inside(p, xr, yr))
                    .collect();
                let step = (pts.len() / 40).max(1);
                chart
                    .draw_series(
                        pts.iter()
                            .step_by(step)
                            .map(|&p| Circle::new(p, 2, color.filled())),
                    )
                    .map_err(|e| e.to_string())?;
            }
            if labelled {
                chart
                    .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                    .map_err(|e| e.to_string())?
                    .label(&s.name)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
        }
    }
    Ok(labelled)
}

fn draw_polyline(
    chart: &mut Chart<'_, '_>,
    points: &[(f64, f64)],
    style: ShapeStyle,
    xr: (f64, f64),
    yr: (f64, f64),
) -> Result<(), String> {
    for seg in clip_polyline(&thin(points), xr, yr) {
        chart
            .draw_series(std::iter::once(PathElement::new(seg, style)))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn draw_markers(
    chart: &mut Chart<'_, '_>,
    markers: &[Marker],
    xr: (f64, f64),
    yr: (f64, f64),
) -> Result<(), String> {
    for m in markers.iter().filter(|m| inside(m.at, xr, yr)) {
        let c = BLACK;
        let style = if m.filled { c.filled() } else { c.stroke_width(2) };
        chart
            .draw_series(std::iter::once(Circle::new(m.at, 5, style)))
            .map_err(|e| e.to_string())?;
        if !m.label.is_empty() {
            chart
                .draw_series(std::iter::once(Text::new(
                    m.label.clone(),
                    m.at,
                    (FONT, 12)
                        .into_font()
                        .color(&BLACK)
                        .pos(plotters::style::text_anchor::Pos::new(
                            plotters::style::text_anchor::HPos::Left,
                            plotters::style::text_anchor::VPos::Bottom,
                        )),
                )))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

/// Every k-th point so at most [`MAX_DRAWN`] are drawn (the last point is kept).
fn thin(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    if points.len() <= MAX_DRAWN {
        return points.to_vec();
    }
    let k = points.len().div_ceil(MAX_DRAWN);
    let mut out: Vec<_> = points.iter().copied().step_by(k).collect();
    if let Some(&l) = points.last()
        && out.last() != Some(&l)
    {
        out.push(l);
    }
    out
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

/// Cell edges from increasing cell centres (midpoints; the ends mirror the neighbours).
fn edges(c: &[f64]) -> Vec<f64> {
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

fn check_grid(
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

/// A perceptually uniform colour map (viridis, piecewise linear through 9 of its colours); `t` in [0, 1].
pub fn viridis(t: f64) -> RGBColor {
    const C: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * (C.len() - 1) as f64;
    let i = (x.floor() as usize).min(C.len() - 2);
    let f = x - i as f64;
    let lerp = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    RGBColor(
        lerp(C[i].0, C[i + 1].0),
        lerp(C[i].1, C[i + 1].1),
        lerp(C[i].2, C[i + 1].2),
    )
}

/// Wraps the SVG for inlining: a class for CSS and an accessible name.
fn finish(id: &str, caption: &str, svg: String, data: DataTable) -> Plot {
    let label: String = caption
        .chars()
        .map(|c| match c {
            '"' | '<' | '>' | '&' => ' ',
            c => c,
        })
        .collect();
    let svg = match svg.strip_prefix("<svg ") {
        Some(rest) => format!("<svg class=\"plot\" role=\"img\" aria-label=\"{label}\" {rest}"),
        None => svg,
    };
    Plot {
        id: crate::model::slug(id),
        caption: caption.to_string(),
        svg,
        data,
    }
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

    #[test]
    fn equal_aspect_matches_pixel_scales() {
        let (xr, yr) = equalize((-1.0, 1.0), (-1.0, 1.0), (400, 200));
        assert!(((xr.1 - xr.0) / 400.0 - (yr.1 - yr.0) / 200.0).abs() < 1e-12);
    }
}

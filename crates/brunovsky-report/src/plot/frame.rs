//! The frame shared by the Cartesian plots: title, axes, mesh, tick labels and
//! legend, drawn by plotters' SVG backend into a `String`; ranges from the data
//! and equal aspect.

use plotters::prelude::*;

use super::{Chart, FONT, Legend, perr};
use crate::ReportError;

/// The frame of a Cartesian chart.
pub(super) struct Frame<'s> {
    pub(super) id: &'s str,
    pub(super) size: (u32, u32),
    pub(super) title: &'s str,
    pub(super) x_label: &'s str,
    pub(super) y_label: &'s str,
    /// The y coordinates are log10 of the values: label the ticks with the values.
    pub(super) log_y: bool,
    /// At most this many x labels, integers without decimals.
    pub(super) x_labels: Option<usize>,
}

/// Draws a titled Cartesian chart with a light mesh, calls `draw` on it and,
/// when `draw` returns `true` (it added labelled series), draws the legend.
pub(super) fn draw_cartesian<F>(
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
pub(super) fn plotting_dims(size: (u32, u32), title: &str, id: &str) -> Result<(u32, u32), ReportError> {
    let mut scratch = String::new();
    let root = SVGBackend::with_string(&mut scratch, size).into_drawing_area();
    let chart = builder(&root, title)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)
        .map_err(|e| perr(id, e))?;
    Ok(chart.plotting_area().dim_in_pixel())
}

/// Widens one of the ranges so one data unit has the same length in pixels on both axes.
pub(super) fn equalize(xr: (f64, f64), yr: (f64, f64), (w, h): (u32, u32)) -> ((f64, f64), (f64, f64)) {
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
pub(super) fn data_ranges(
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_aspect_matches_pixel_scales() {
        let (xr, yr) = equalize((-1.0, 1.0), (-1.0, 1.0), (400, 200));
        assert!(((xr.1 - xr.0) / 400.0 - (yr.1 - yr.0) / 200.0).abs() < 1e-12);
    }
}

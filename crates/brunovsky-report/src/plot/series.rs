//! Series and markers: how a named series of points is drawn (thinned for
//! drawing, clipped to the plotted ranges) and the labelled points on top.

use plotters::prelude::*;

use super::clip::{clip_polyline, inside};
use super::{Chart, FONT, Marker};

/// Series longer than this are thinned for drawing (the data file keeps all points).
const MAX_DRAWN: usize = 800;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(dead_code)] // the plot vocabulary, whether or not a section uses each style today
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

/// Draws one series; returns whether it added a legend entry.
pub(super) fn draw_series(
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

pub(super) fn draw_polyline(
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

pub(super) fn draw_markers(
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

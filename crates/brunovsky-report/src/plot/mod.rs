//! Plots drawn with plotters' SVG backend into a `String` (inlined in the
//! HTML): line plots with several series and a legend (overlays), heat maps
//! (sweeps), category maps (convergence over a grid of initial states), phase
//! portraits and arm drawings.
//!
//! Every builder returns a [`Plot`] holding the SVG and, in long form, the
//! data drawn. Lines are clipped to the plotted ranges here (plotters does not
//! clip), and long series are thinned for drawing only: the data file keeps
//! every point.
//!
//! One file per plot kind — [`LinePlot`] (`line.rs`), [`PhasePortrait`]
//! (`phase.rs`), [`HeatMap`] (`heatmap.rs`, coloured by viridis from
//! `colormap.rs`), [`CategoryMap`] (`category.rs`) and [`ArmDrawing`]
//! (`arm.rs`) — over the shared parts: the Cartesian frame and the SVG writer
//! (`frame.rs`), series and markers (`series.rs`), Liang–Barsky clipping
//! (`clip.rs`) and the cell grids of the maps (`grid.rs`).

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::ReportError;
use crate::model::{DataTable, Plot};

mod arm;
mod category;
mod clip;
mod colormap;
mod frame;
mod grid;
mod heatmap;
mod line;
mod phase;
mod series;

pub use arm::ArmDrawing;
pub use category::CategoryMap;
#[cfg(test)] // the performance section's tests read the tick labels
pub use frame::log_tick_label;
pub use heatmap::HeatMap;
pub use line::LinePlot;
pub use phase::PhasePortrait;
pub use series::Style;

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

type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Where the legend goes.
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(dead_code)] // all four corners, whether or not a section uses each today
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

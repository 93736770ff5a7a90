//! Scatter plots with optional symmetric y error bars.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

use super::{
    DrawResult, PlotError, SERIES_COLORS, de, font_scale, invalid, rgb, text, to_png, to_rgb,
};

/// Points with optional symmetric y error bars.
#[derive(Debug, Clone, PartialEq)]
pub struct Scatter {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub points: Vec<(f64, f64)>,
    pub y_err: Option<Vec<f64>>,
}
fn validate_scatter(sc: &Scatter) -> Result<(), PlotError> {
    if sc.points.is_empty() {
        return Err(invalid("scatter points", "no points given"));
    }
    if let Some(i) = sc
        .points
        .iter()
        .position(|(x, y)| !x.is_finite() || !y.is_finite())
    {
        return Err(invalid(format!("scatter points[{i}]"), "is not finite"));
    }
    if let Some(err) = &sc.y_err {
        if err.len() != sc.points.len() {
            return Err(invalid(
                "scatter y_err",
                format!("has {} entries for {} points", err.len(), sc.points.len()),
            ));
        }
        if let Some(i) = err.iter().position(|e| !(e.is_finite() && *e >= 0.0)) {
            return Err(invalid(
                format!("scatter y_err[{i}]"),
                "must be finite and ≥ 0",
            ));
        }
    }
    Ok(())
}

/// A padded range around `lo..hi` (a degenerate range is widened).
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        (lo - 0.06 * span, hi + 0.06 * span)
    } else {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - d, hi + d)
    }
}

fn draw_scatter<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, sc: &Scatter) -> DrawResult {
    let (w, h) = root.dim_in_pixel();
    let s = font_scale(w as i32, h as i32);
    let px = |v: f64| (v * s).round() as i32;
    let err = |i: usize| sc.y_err.as_ref().map_or(0.0, |e| e[i]);
    let (mut xlo, mut xhi, mut ylo, mut yhi) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (i, &(x, y)) in sc.points.iter().enumerate() {
        xlo = xlo.min(x);
        xhi = xhi.max(x);
        ylo = ylo.min(y - err(i));
        yhi = yhi.max(y + err(i));
    }
    let (xlo, xhi) = padded(xlo, xhi);
    let (ylo, yhi) = padded(ylo, yhi);
    let area = root.margin(px(10.0), px(10.0), px(10.0), px(20.0));
    let mut chart = ChartBuilder::on(&area)
        .caption(&sc.title, text(20.0 * s))
        .x_label_area_size(px(50.0))
        .y_label_area_size(px(70.0))
        .margin(px(6.0))
        .build_cartesian_2d(xlo..xhi, ylo..yhi)
        .map_err(de)?;
    chart
        .configure_mesh()
        .x_desc(sc.x_label.as_str())
        .y_desc(sc.y_label.as_str())
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(225, 225, 225))
        .label_style(text(13.0 * s))
        .axis_desc_style(text(15.0 * s))
        .draw()
        .map_err(de)?;
    let color = rgb(SERIES_COLORS[0]);
    if sc.y_err.is_some() {
        let cap = 0.006 * (xhi - xlo);
        let line = BLACK.mix(0.7).stroke_width(1);
        for (i, &(x, y)) in sc.points.iter().enumerate() {
            let e = err(i);
            if e > 0.0 {
                chart
                    .draw_series([
                        PathElement::new(vec![(x, y - e), (x, y + e)], line),
                        PathElement::new(vec![(x - cap, y - e), (x + cap, y - e)], line),
                        PathElement::new(vec![(x - cap, y + e), (x + cap, y + e)], line),
                    ])
                    .map_err(de)?;
            }
        }
    }
    chart
        .draw_series(
            sc.points
                .iter()
                .map(|&p| Circle::new(p, px(4.0), color.filled())),
        )
        .map_err(de)?;
    Ok(())
}

/// Scatter plot with optional y error bars, as PNG.
pub fn scatter_png(path: &Path, scatter: &Scatter, size: (u32, u32)) -> Result<(), PlotError> {
    validate_scatter(scatter)?;
    to_png(path, size, |root| draw_scatter(root, scatter))
}

/// [`scatter_png`] into an RGB buffer.
pub fn scatter_rgb(scatter: &Scatter, size: (u32, u32)) -> Result<Vec<u8>, PlotError> {
    validate_scatter(scatter)?;
    to_rgb(size, |root| draw_scatter(root, scatter))
}

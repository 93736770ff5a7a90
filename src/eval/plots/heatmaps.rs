//! Heatmaps over base poses: one grid of values in metres with its colour bar, outlines of
//! the furniture and markers for robot base poses.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

use super::{DrawResult, PlotError, de, font_scale, invalid, rgb, text, to_png, to_rgb, viridis};

/// Axis label in metres with as many decimals as the axis span needs (a 0.3 m wide robustness
/// map gets centimetres, a room gets decimetres).
fn metres_label(v: f64, range: [f64; 2]) -> String {
    let span = (range[1] - range[0]).abs();
    let v = if v.abs() < 1e-12 { 0.0 } else { v };
    if span < 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.1}")
    }
}
/// One heatmap with its overlays.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatmapPlot<'a> {
    pub title: String,
    /// Extent of the grid in metres: `[min, max]`.
    pub x_range: [f64; 2],
    pub y_range: [f64; 2],
    pub nx: usize,
    pub ny: usize,
    /// Row-major values, `nx · ny` of them (see the module docs); NaN = no data.
    pub values: &'a [f64],
    /// Values at the two ends of the colour map (values outside are clamped).
    pub vmin: f64,
    pub vmax: f64,
    pub colorbar_label: String,
    /// What NaN cells mean, for the swatch under the colour bar ("no data", "base collides").
    pub nan_label: &'static str,
    /// Closed polygons (e.g. bed or wheelchair footprints).
    pub outlines: Vec<Outline>,
    /// Robot base poses.
    pub markers: Vec<Marker>,
}

/// A closed polyline in metres; a label puts it in the legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Outline {
    pub points: Vec<(f64, f64)>,
    pub label: Option<String>,
    pub color: [u8; 3],
}

/// A pose marker: a circle at (x, y) with a heading line along `yaw` (radians) and a label.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
    pub label: String,
}
/// A rectangle in pixels (origin top-left).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelRect {
    pub x: i32,
    pub y: i32,
    pub w: i32,
    pub h: i32,
}
/// The colour a heatmap gives `value` (light grey for NaN).
pub fn heatmap_color(value: f64, vmin: f64, vmax: f64) -> [u8; 3] {
    if value.is_nan() {
        NO_DATA
    } else {
        viridis((value - vmin) / (vmax - vmin))
    }
}

const NO_DATA: [u8; 3] = [217, 217, 217];

pub(super) fn validate_heatmap(p: &HeatmapPlot, what: &str) -> Result<(), PlotError> {
    let range_ok = |r: [f64; 2]| r[0].is_finite() && r[1].is_finite() && r[0] < r[1];
    if !range_ok(p.x_range) {
        return Err(invalid(
            format!("{what}.x_range"),
            format!("{:?} must be finite and increasing", p.x_range),
        ));
    }
    if !range_ok(p.y_range) {
        return Err(invalid(
            format!("{what}.y_range"),
            format!("{:?} must be finite and increasing", p.y_range),
        ));
    }
    if p.nx == 0 || p.ny == 0 {
        return Err(invalid(
            format!("{what}.nx/ny"),
            format!("{}×{} grid is empty", p.nx, p.ny),
        ));
    }
    if p.values.len() != p.nx * p.ny {
        return Err(invalid(
            format!("{what}.values"),
            format!(
                "has {} values, the {}×{} grid needs {}",
                p.values.len(),
                p.nx,
                p.ny,
                p.nx * p.ny
            ),
        ));
    }
    if let Some(i) = p.values.iter().position(|v| v.is_infinite()) {
        return Err(invalid(
            format!("{what}.values[{i}]"),
            "is infinite (use NaN for no data)",
        ));
    }
    if !(p.vmin.is_finite() && p.vmax.is_finite() && p.vmin < p.vmax) {
        return Err(invalid(
            format!("{what}.vmin/vmax"),
            format!("{} .. {} must be finite with vmin < vmax", p.vmin, p.vmax),
        ));
    }
    for (k, o) in p.outlines.iter().enumerate() {
        if o.points.len() < 2 {
            return Err(invalid(
                format!("{what}.outlines[{k}]"),
                "needs at least 2 points",
            ));
        }
        if o.points
            .iter()
            .any(|(x, y)| !x.is_finite() || !y.is_finite())
        {
            return Err(invalid(
                format!("{what}.outlines[{k}]"),
                "has a non-finite point",
            ));
        }
    }
    for (k, m) in p.markers.iter().enumerate() {
        if !(m.x.is_finite() && m.y.is_finite() && m.yaw.is_finite()) {
            return Err(invalid(
                format!("{what}.markers[{k}]"),
                "has a non-finite pose",
            ));
        }
    }
    Ok(())
}

/// Where the parts of a heatmap panel go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeatmapLayout {
    /// The data area (equal metres per pixel in x and y).
    pub plot: PixelRect,
    /// The colour bar itself (without its tick labels).
    pub colorbar: PixelRect,
    scale: f64,
    y_label_w: i32,
    x_label_h: i32,
    title_h: i32,
}

impl HeatmapLayout {
    /// Pixel position of a point in metres (y up in the data, down in the image).
    pub fn to_pixel(&self, plot: &HeatmapPlot, x: f64, y: f64) -> (f64, f64) {
        let u = (x - plot.x_range[0]) / (plot.x_range[1] - plot.x_range[0]);
        let v = (y - plot.y_range[0]) / (plot.y_range[1] - plot.y_range[0]);
        (
            self.plot.x as f64 + u * self.plot.w as f64,
            self.plot.y as f64 + (1.0 - v) * self.plot.h as f64,
        )
    }
}

/// Lays out one heatmap inside `panel` (pixels of the whole image).
pub fn heatmap_layout(plot: &HeatmapPlot, panel: PixelRect) -> HeatmapLayout {
    let s = font_scale(panel.w, panel.h);
    let px = |v: f64| (v * s).round() as i32;
    let margin = px(12.0);
    let title_h = px(34.0);
    let y_label_w = px(62.0);
    let x_label_h = px(48.0);
    let cb_gap = px(18.0);
    let cb_w = px(20.0);
    let cb_labels = px(66.0);
    let avail_w = (panel.w - 2 * margin - y_label_w - cb_gap - cb_w - cb_labels).max(8);
    let avail_h = (panel.h - 2 * margin - title_h - x_label_h).max(8);
    let aspect = (plot.x_range[1] - plot.x_range[0]) / (plot.y_range[1] - plot.y_range[0]);
    let (w, h) = if avail_w as f64 / avail_h as f64 > aspect {
        (((avail_h as f64) * aspect).round() as i32, avail_h)
    } else {
        (avail_w, ((avail_w as f64) / aspect).round() as i32)
    };
    let (w, h) = (w.max(1), h.max(1));
    let block_w = y_label_w + w + cb_gap + cb_w + cb_labels;
    let x = panel.x + margin + (panel.w - 2 * margin - block_w).max(0) / 2 + y_label_w;
    let y = panel.y + margin + title_h + (avail_h - h) / 2;
    HeatmapLayout {
        plot: PixelRect { x, y, w, h },
        colorbar: PixelRect {
            x: x + w + cb_gap,
            y,
            w: cb_w,
            h,
        },
        scale: s,
        y_label_w,
        x_label_h,
        title_h,
    }
}

pub(super) fn draw_heatmap<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    p: &HeatmapPlot,
    panel: PixelRect,
) -> DrawResult {
    let lay = heatmap_layout(p, panel);
    let s = lay.scale;
    let [x0, x1] = p.x_range;
    let [y0, y1] = p.y_range;

    // Title, centred over the panel.
    let title_style = text(20.0 * s).pos(Pos::new(HPos::Center, VPos::Center));
    root.draw_text(
        &p.title,
        &title_style,
        (
            panel.x + panel.w / 2,
            lay.plot.y - lay.title_h / 2 - (6.0 * s) as i32,
        ),
    )
    .map_err(de)?;

    let chart_area = root.clone().shrink(
        (lay.plot.x - lay.y_label_w, lay.plot.y),
        (lay.plot.w + lay.y_label_w, lay.plot.h + lay.x_label_h),
    );
    let mut chart = ChartBuilder::on(&chart_area)
        .x_label_area_size(lay.x_label_h)
        .y_label_area_size(lay.y_label_w)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(de)?;

    let dx = (x1 - x0) / p.nx as f64;
    let dy = (y1 - y0) / p.ny as f64;
    chart
        .draw_series((0..p.ny).flat_map(|iy| {
            (0..p.nx).map(move |ix| {
                let c = heatmap_color(p.values[iy * p.nx + ix], p.vmin, p.vmax);
                let a = (x0 + ix as f64 * dx, y0 + iy as f64 * dy);
                let b = (x0 + (ix + 1) as f64 * dx, y0 + (iy + 1) as f64 * dy);
                Rectangle::new([a, b], rgb(c).filled())
            })
        }))
        .map_err(de)?;

    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .label_style(text(13.0 * s))
        .axis_desc_style(text(15.0 * s))
        .x_labels(8)
        .y_labels(8)
        .x_label_formatter(&|v| metres_label(*v, p.x_range))
        .y_label_formatter(&|v| metres_label(*v, p.y_range))
        .draw()
        .map_err(de)?;

    // Outlines, closed, with a dark halo so light colours stay visible on yellow.
    let mut any_label = false;
    for o in &p.outlines {
        let mut pts = o.points.clone();
        pts.push(o.points[0]);
        let color = rgb(o.color);
        let width = (2.0 * s).round().max(1.0) as u32;
        let halo = RGBColor(20, 20, 20).mix(0.6);
        chart
            .draw_series(std::iter::once(PathElement::new(
                pts.clone(),
                halo.stroke_width(width + 2),
            )))
            .map_err(de)?;
        let series = chart
            .draw_series(std::iter::once(PathElement::new(
                pts,
                color.stroke_width(width),
            )))
            .map_err(de)?;
        if let Some(label) = &o.label {
            any_label = true;
            series.label(label.clone()).legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (18, 0)], halo.stroke_width(width + 2))
                    + PathElement::new(vec![(0, 0), (18, 0)], color.stroke_width(width))
            });
        }
    }
    if any_label {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(text(13.0 * s))
            .draw()
            .map_err(de)?;
    }

    // Markers: white disc, black rim, heading line, label on a light box.
    let r = (7.0 * s).round() as i32;
    let line_len = 3.2 * r as f64;
    for m in &p.markers {
        let (cx, cy) = lay.to_pixel(p, m.x, m.y);
        let c = (cx.round() as i32, cy.round() as i32);
        let tip = (
            (cx + line_len * m.yaw.cos()).round() as i32,
            (cy - line_len * m.yaw.sin()).round() as i32,
        );
        let w = (2.5 * s).round().max(1.0) as u32;
        root.draw(&PathElement::new(vec![c, tip], BLACK.stroke_width(w + 2)))
            .map_err(de)?;
        root.draw(&PathElement::new(vec![c, tip], WHITE.stroke_width(w)))
            .map_err(de)?;
        root.draw(&Circle::new(c, r, WHITE.filled())).map_err(de)?;
        root.draw(&Circle::new(c, r, BLACK.stroke_width(w)))
            .map_err(de)?;
        if !m.label.is_empty() {
            let style = text(13.0 * s).pos(Pos::new(HPos::Left, VPos::Center));
            let (tw, th) = root.estimate_text_size(&m.label, &style).map_err(de)?;
            // Put the label on the side away from the heading line.
            let left = m.yaw.cos() > 0.3;
            let pad = (3.0 * s) as i32;
            let lx = if left {
                c.0 - r - pad * 3 - tw as i32
            } else {
                c.0 + r + pad * 3
            };
            let ly = c.1;
            root.draw(&Rectangle::new(
                [
                    (lx - pad, ly - th as i32 / 2 - pad),
                    (lx + tw as i32 + pad, ly + th as i32 / 2 + pad),
                ],
                WHITE.mix(0.85).filled(),
            ))
            .map_err(de)?;
            root.draw_text(&m.label, &style, (lx, ly)).map_err(de)?;
        }
    }

    // Frame around the data area.
    root.draw(&Rectangle::new(
        [
            (lay.plot.x, lay.plot.y),
            (lay.plot.x + lay.plot.w, lay.plot.y + lay.plot.h),
        ],
        BLACK.stroke_width(1),
    ))
    .map_err(de)?;

    draw_colorbar(root, p, &lay)?;
    Ok(())
}

fn draw_colorbar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    p: &HeatmapPlot,
    lay: &HeatmapLayout,
) -> DrawResult {
    let s = lay.scale;
    let cb = lay.colorbar;
    let label_w = (66.0 * s).round() as i32;
    let area = root.clone().shrink((cb.x, cb.y), (cb.w + label_w, cb.h));
    let mut chart = ChartBuilder::on(&area)
        .right_y_label_area_size(label_w)
        .build_cartesian_2d(0.0..1.0, p.vmin..p.vmax)
        .map_err(de)?;
    let steps = 256;
    let dv = (p.vmax - p.vmin) / steps as f64;
    chart
        .draw_series((0..steps).map(|k| {
            let v0 = p.vmin + k as f64 * dv;
            let c = viridis((k as f64 + 0.5) / steps as f64);
            Rectangle::new([(0.0, v0), (1.0, v0 + dv)], rgb(c).filled())
        }))
        .map_err(de)?;
    let decimals = if p.vmax - p.vmin >= 10.0 {
        0
    } else if p.vmax - p.vmin >= 1.0 {
        1
    } else {
        2
    };
    let fmt = move |v: &f64| format!("{v:.decimals$}");
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .set_tick_mark_size(LabelAreaPosition::Right, (5.0 * s).round() as i32)
        .y_labels(6)
        .y_label_formatter(&fmt)
        .y_desc(p.colorbar_label.as_str())
        .label_style(text(13.0 * s))
        .axis_desc_style(text(15.0 * s))
        .draw()
        .map_err(de)?;
    root.draw(&Rectangle::new(
        [(cb.x, cb.y), (cb.x + cb.w, cb.y + cb.h)],
        BLACK.stroke_width(1),
    ))
    .map_err(de)?;
    if p.values.iter().any(|v| v.is_nan()) {
        // A "no data" swatch under the bar.
        let y = cb.y + cb.h + (10.0 * s) as i32;
        let sw = (12.0 * s) as i32;
        if y + sw < lay.plot.y + lay.plot.h + lay.x_label_h {
            root.draw(&Rectangle::new(
                [(cb.x, y), (cb.x + cb.w, y + sw)],
                rgb(NO_DATA).filled(),
            ))
            .map_err(de)?;
            root.draw(&Rectangle::new(
                [(cb.x, y), (cb.x + cb.w, y + sw)],
                BLACK.stroke_width(1),
            ))
            .map_err(de)?;
            let style = text(12.0 * s).pos(Pos::new(HPos::Left, VPos::Center));
            root.draw_text(
                p.nan_label,
                &style,
                (cb.x + cb.w + (5.0 * s) as i32, y + sw / 2),
            )
            .map_err(de)?;
        }
    }
    Ok(())
}

/// One heatmap with colour bar, axes in metres (equal aspect), outlines and markers, as PNG.
pub fn heatmap_png(path: &Path, plot: &HeatmapPlot, size: (u32, u32)) -> Result<(), PlotError> {
    validate_heatmap(plot, "heatmap")?;
    to_png(path, size, |root| draw_heatmap(root, plot, full_rect(size)))
}

/// [`heatmap_png`] into an RGB buffer.
pub fn heatmap_rgb(plot: &HeatmapPlot, size: (u32, u32)) -> Result<Vec<u8>, PlotError> {
    validate_heatmap(plot, "heatmap")?;
    to_rgb(size, |root| draw_heatmap(root, plot, full_rect(size)))
}

fn full_rect(size: (u32, u32)) -> PixelRect {
    PixelRect {
        x: 0,
        y: 0,
        w: size.0 as i32,
        h: size.1 as i32,
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::*;
    use super::*;

    #[test]
    fn viridis_endpoints_match_the_published_map() {
        assert_eq!(viridis(0.0), [0x44, 0x01, 0x54]);
        assert_eq!(viridis(1.0), [0xfd, 0xe7, 0x25]);
        // Mid-point entry 128 of matplotlib's table: #21918c.
        assert_eq!(viridis(128.0 / 255.0), [0x21, 0x91, 0x8c]);
        assert_eq!(viridis(-3.0), viridis(0.0));
        assert_eq!(viridis(7.0), viridis(1.0));
        // Perceptual order: luminance increases monotonically.
        let lum = |c: [u8; 3]| 0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64;
        for k in 0..100 {
            assert!(lum(viridis(k as f64 / 100.0)) <= lum(viridis((k + 1) as f64 / 100.0)) + 1e-9);
        }
    }

    #[test]
    fn heatmap_cell_has_the_colour_map_colour() {
        // A 4×3 grid with big cells; sample each cell centre.
        let (nx, ny) = (4, 3);
        let values: Vec<f64> = vec![
            0.0,
            0.1,
            0.2,
            0.3,
            0.4,
            0.5,
            0.6,
            0.7,
            0.8,
            0.9,
            1.0,
            f64::NAN,
        ];
        let mut plot = demo_heatmap(&values, nx, ny, "cells");
        plot.outlines.clear();
        plot.markers.clear();
        plot.x_range = [0.0, 4.0];
        plot.y_range = [0.0, 3.0];
        let size = (800, 600);
        let buf = heatmap_rgb(&plot, size).unwrap();
        assert_eq!(buf.len(), 800 * 600 * 3);
        let lay = heatmap_layout(&plot, full_rect(size));
        // Equal aspect: metres per pixel agree in x and y within a pixel.
        let mx = 4.0 / lay.plot.w as f64;
        let my = 3.0 / lay.plot.h as f64;
        assert!((mx - my).abs() / mx < 0.01, "{mx} vs {my}");
        for iy in 0..ny {
            for ix in 0..nx {
                let (px, py) = lay.to_pixel(&plot, ix as f64 + 0.5, iy as f64 + 0.5);
                let got = pixel(&buf, size, px as u32, py as u32);
                let want = heatmap_color(values[iy * nx + ix], 0.0, 1.0);
                assert_eq!(got, want, "cell ({ix},{iy}) at pixel ({px},{py})");
            }
        }
        assert_eq!(heatmap_color(f64::NAN, 0.0, 1.0), NO_DATA);
        // The colour bar: bottom is the low end, top the high end.
        let cb = lay.colorbar;
        let bottom = pixel(
            &buf,
            size,
            (cb.x + cb.w / 2) as u32,
            (cb.y + cb.h - 3) as u32,
        );
        let top = pixel(&buf, size, (cb.x + cb.w / 2) as u32, (cb.y + 3) as u32);
        let near = |a: [u8; 3], b: [u8; 3]| {
            a.iter()
                .zip(b)
                .all(|(x, y)| (*x as i32 - y as i32).abs() <= 6)
        };
        assert!(near(bottom, viridis(0.0)), "{bottom:?}");
        assert!(near(top, viridis(1.0)), "{top:?}");
    }
}

//! PNG plots of evaluation results: base-pose heatmaps, per-task bar charts, scatter plots and
//! side-by-side heatmap panels.
//!
//! Every function takes plain data and either writes a PNG (`*_png`) or returns the RGB pixels
//! (`*_rgb`, 3 bytes per pixel, row-major, for on-screen display). Text uses the Ubuntu Light
//! font bundled with `epaint_default_fonts`, registered once with plotters, so output does not
//! depend on the fonts installed on the machine. Glyphs are placed by [`TextBackend`], a thin
//! wrapper over plotters' bitmap backend: plotters 0.3.7's own ab_glyph path drops each glyph's
//! left side bearing, which makes letter spacing visibly uneven.
//!
//! Heatmap convention: `values[iy * nx + ix]` is the cell spanning
//! `x_range[0] + ix·dx .. + dx` and `y_range[0] + iy·dy .. + dy` (row 0 at the bottom,
//! `dx = (x_range[1] − x_range[0]) / nx`); NaN means "no data" and is drawn light grey.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendTextStyle, DrawingErrorKind, FontStyle as BackendFontStyle,
};
use std::path::Path;
use std::sync::OnceLock;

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

/// Why a plot could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    #[error("the plot font could not be loaded: {0}")]
    Font(String),
    #[error("plot input {what}: {reason}")]
    Invalid { what: String, reason: String },
    #[error("drawing the plot {target}: {message}")]
    Draw { target: String, message: String },
}

fn invalid(what: impl Into<String>, reason: impl Into<String>) -> PlotError {
    PlotError::Invalid {
        what: what.into(),
        reason: reason.into(),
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

/// Grouped bars (e.g. success rate per task and method) with error bars.
#[derive(Debug, Clone, PartialEq)]
pub struct BarChart {
    pub title: String,
    pub y_label: String,
    /// One group per task, along x.
    pub groups: Vec<String>,
    /// One series per method, side by side within a group.
    pub series: Vec<String>,
    /// `values[group][series]`, expected in 0..1.
    pub values: Vec<Vec<f64>>,
    /// Standard deviations, same shape; drawn as ± error bars.
    pub errors: Vec<Vec<f64>>,
    /// Significance flags, same shape (e.g. p < 0.01): a star over the bar, value in bold.
    pub significant: Vec<Vec<bool>>,
    /// What the star means (e.g. "p < 0.01 vs TOC, rank-sum test"); shown after the legend.
    pub significance_note: Option<String>,
}

/// Points with optional symmetric y error bars.
#[derive(Debug, Clone, PartialEq)]
pub struct Scatter {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub points: Vec<(f64, f64)>,
    pub y_err: Option<Vec<f64>>,
}

/// A rectangle in pixels (origin top-left).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelRect {
    pub x: i32,
    pub y: i32,
    pub w: i32,
    pub h: i32,
}

pub use crate::colormap::viridis;

/// The colour a heatmap gives `value` (light grey for NaN).
pub fn heatmap_color(value: f64, vmin: f64, vmax: f64) -> [u8; 3] {
    if value.is_nan() {
        NO_DATA
    } else {
        viridis((value - vmin) / (vmax - vmin))
    }
}

const NO_DATA: [u8; 3] = [217, 217, 217];

/// Okabe–Ito colour-blind-safe palette for bar series.
const SERIES_COLORS: [[u8; 3]; 8] = [
    [0, 114, 178],
    [230, 159, 0],
    [0, 158, 115],
    [204, 121, 167],
    [86, 180, 233],
    [213, 94, 0],
    [240, 228, 66],
    [0, 0, 0],
];

const FONT_FAMILY: &str = "sans-serif";

/// Registers the font with plotters (for any layout it does itself) and returns it for
/// [`TextBackend`].
fn ensure_font() -> Result<&'static FontRef<'static>, PlotError> {
    static FONT: OnceLock<Result<FontRef<'static>, String>> = OnceLock::new();
    FONT.get_or_init(|| {
        plotters::style::register_font(
            FONT_FAMILY,
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        )
        .map_err(|_| "Ubuntu Light is not a valid font file".to_string())?;
        FontRef::try_from_slice(epaint_default_fonts::UBUNTU_LIGHT).map_err(|e| e.to_string())
    })
    .as_ref()
    .map_err(|e| PlotError::Font(e.clone()))
}

/// Plotters' bitmap backend with its own text rendering: glyphs are positioned with their
/// side bearings, kerning and sub-pixel offsets. Everything else is passed through.
struct TextBackend<'a> {
    inner: BitMapBackend<'a>,
    font: &'static FontRef<'static>,
}

type BackendResult<E> = Result<(), DrawingErrorKind<E>>;

impl TextBackend<'_> {
    /// Advance width, ascent and full height (ascent − descent) of `text` in pixels.
    fn measure(&self, text: &str, size: f64) -> (f32, f32, f32) {
        let sf = self.font.as_scaled(PxScale::from(size as f32));
        let mut width = 0.0;
        let mut prev = None;
        for c in text.chars() {
            let id = sf.glyph_id(c);
            if let Some(p) = prev {
                width += sf.kern(p, id);
            }
            width += sf.h_advance(id);
            prev = Some(id);
        }
        (width, sf.ascent(), sf.ascent() - sf.descent())
    }
}

impl<'a> DrawingBackend for TextBackend<'a> {
    type ErrorType = <BitMapBackend<'a> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }
    fn ensure_prepared(&mut self) -> BackendResult<Self::ErrorType> {
        self.inner.ensure_prepared()
    }
    fn present(&mut self) -> BackendResult<Self::ErrorType> {
        self.inner.present()
    }
    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.draw_pixel(point, color)
    }
    fn draw_line<S: plotters_backend::BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.draw_line(from, to, style)
    }
    fn draw_rect<S: plotters_backend::BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }
    fn draw_path<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.draw_path(path, style)
    }
    fn draw_circle<S: plotters_backend::BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.draw_circle(center, radius, style, fill)
    }
    fn fill_polygon<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.fill_polygon(vert, style)
    }
    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> BackendResult<Self::ErrorType> {
        self.inner.blit_bitmap(pos, size, src)
    }

    fn estimate_text_size<TStyle: BackendTextStyle>(
        &self,
        text: &str,
        style: &TStyle,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        let (w, _, h) = self.measure(text, style.size());
        Ok((w.ceil() as u32, h.ceil() as u32))
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> BackendResult<Self::ErrorType> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let size = style.size();
        let (width, ascent, height) = self.measure(text, size);
        let anchor = style.anchor();
        let dx = match anchor.h_pos {
            HPos::Left => 0.0,
            HPos::Right => -width,
            HPos::Center => -width / 2.0,
        };
        let dy = match anchor.v_pos {
            VPos::Top => 0.0,
            VPos::Center => -height / 2.0,
            VPos::Bottom => -height,
        };
        let trans = style.transform();
        // Bold: a second pass shifted by ~1/24 em (the bundled font has one weight).
        let passes: &[f32] = match style.style() {
            BackendFontStyle::Bold => &[0.0, (size as f32 / 24.0).max(1.0)],
            _ => &[0.0],
        };
        let (w, h) = self.inner.get_size();
        let scale = PxScale::from(size as f32);
        let sf = self.font.as_scaled(scale);
        let mut result = Ok(());
        for &shift in passes {
            let mut caret = dx + shift;
            let mut prev = None;
            for c in text.chars() {
                let id = sf.glyph_id(c);
                if let Some(p) = prev {
                    caret += sf.kern(p, id);
                }
                prev = Some(id);
                let glyph = id.with_scale_and_position(scale, point(caret, dy + ascent));
                caret += sf.h_advance(id);
                let Some(outline) = self.font.outline_glyph(glyph) else {
                    continue;
                };
                let b = outline.px_bounds();
                let inner = &mut self.inner;
                outline.draw(|gx, gy, coverage| {
                    if coverage <= 0.0 || result.is_err() {
                        return;
                    }
                    let (x, y) =
                        trans.transform(b.min.x as i32 + gx as i32, b.min.y as i32 + gy as i32);
                    let (x, y) = (pos.0 + x, pos.1 + y);
                    if x >= 0 && y >= 0 && (x as u32) < w && (y as u32) < h {
                        let c = BackendColor {
                            alpha: color.alpha * coverage.min(1.0) as f64,
                            rgb: color.rgb,
                        };
                        result = inner.draw_pixel((x, y), c);
                    }
                });
            }
        }
        result
    }
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

fn text(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, size).into_font()).color(&BLACK)
}

fn check_size(size: (u32, u32)) -> Result<(), PlotError> {
    let ok = |v: u32| (64..=16384).contains(&v);
    if ok(size.0) && ok(size.1) {
        Ok(())
    } else {
        Err(invalid(
            "size",
            format!(
                "{}×{} pixels is outside 64..=16384 per side",
                size.0, size.1
            ),
        ))
    }
}

/// Font scale for an image or panel: 1 at 600 px height.
fn font_scale(w: i32, h: i32) -> f64 {
    (w.min(h) as f64 / 600.0).clamp(0.7, 2.5)
}

type DrawResult = Result<(), String>;

fn de<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Renders into a PNG file (drawn into memory, encoded with the `image` crate).
fn to_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<TextBackend<'_>, Shift>) -> DrawResult,
) -> Result<(), PlotError> {
    let buf = to_rgb(size, draw)?;
    image::save_buffer_with_format(
        path,
        &buf,
        size.0,
        size.1,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| PlotError::Draw {
        target: path.display().to_string(),
        message: e.to_string(),
    })
}

/// Renders into an RGB buffer.
fn to_rgb(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<TextBackend<'_>, Shift>) -> DrawResult,
) -> Result<Vec<u8>, PlotError> {
    check_size(size)?;
    let font = ensure_font()?;
    let fail = |message: String| PlotError::Draw {
        target: "into an RGB buffer".to_string(),
        message,
    };
    let mut buf = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = TextBackend {
            inner: BitMapBackend::with_buffer(&mut buf, size),
            font,
        }
        .into_drawing_area();
        root.fill(&WHITE).map_err(de).map_err(fail)?;
        draw(&root).map_err(fail)?;
        root.present().map_err(de).map_err(fail)?;
    }
    Ok(buf)
}

// ---------------------------------------------------------------------------------------------
// Heatmaps

fn validate_heatmap(p: &HeatmapPlot, what: &str) -> Result<(), PlotError> {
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

fn draw_heatmap<DB: DrawingBackend>(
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

/// The panel rectangles [`grid_panels_png`] uses: equal columns across the image.
pub fn grid_panel_rects(count: usize, size: (u32, u32)) -> Vec<PixelRect> {
    let w = size.0 as i32;
    let n = count.max(1) as i32;
    (0..n)
        .map(|k| {
            let x = k * w / n;
            let x_end = (k + 1) * w / n;
            PixelRect {
                x,
                y: 0,
                w: x_end - x,
                h: size.1 as i32,
            }
        })
        .collect()
}

/// Several heatmaps side by side (e.g. robustness per configuration and combined).
pub fn grid_panels_png(
    path: &Path,
    plots: &[HeatmapPlot],
    size: (u32, u32),
) -> Result<(), PlotError> {
    validate_panels(plots)?;
    to_png(path, size, |root| draw_panels(root, plots, size))
}

/// [`grid_panels_png`] into an RGB buffer.
pub fn grid_panels_rgb(plots: &[HeatmapPlot], size: (u32, u32)) -> Result<Vec<u8>, PlotError> {
    validate_panels(plots)?;
    to_rgb(size, |root| draw_panels(root, plots, size))
}

fn validate_panels(plots: &[HeatmapPlot]) -> Result<(), PlotError> {
    if plots.is_empty() {
        return Err(invalid("panels", "no heatmaps given"));
    }
    for (k, p) in plots.iter().enumerate() {
        validate_heatmap(p, &format!("panels[{k}]"))?;
    }
    Ok(())
}

fn draw_panels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    plots: &[HeatmapPlot],
    size: (u32, u32),
) -> DrawResult {
    for (p, rect) in plots.iter().zip(grid_panel_rects(plots.len(), size)) {
        draw_heatmap(root, p, rect)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Bar charts

fn validate_bars(b: &BarChart) -> Result<(), PlotError> {
    if b.groups.is_empty() {
        return Err(invalid("bar chart groups", "no groups given"));
    }
    if b.series.is_empty() {
        return Err(invalid("bar chart series", "no series given"));
    }
    let (g, s) = (b.groups.len(), b.series.len());
    let shape = |name: &str, rows: usize, cols: &dyn Fn(usize) -> usize| -> Result<(), PlotError> {
        if rows != g {
            return Err(invalid(
                format!("bar chart {name}"),
                format!("has {rows} rows, expected {g} (one per group)"),
            ));
        }
        for r in 0..rows {
            if cols(r) != s {
                return Err(invalid(
                    format!("bar chart {name}[{r}]"),
                    format!("has {} entries, expected {s} (one per series)", cols(r)),
                ));
            }
        }
        Ok(())
    };
    shape("values", b.values.len(), &|r| b.values[r].len())?;
    shape("errors", b.errors.len(), &|r| b.errors[r].len())?;
    shape("significant", b.significant.len(), &|r| {
        b.significant[r].len()
    })?;
    for r in 0..g {
        for c in 0..s {
            if !b.values[r][c].is_finite() {
                return Err(invalid(
                    format!("bar chart values[{r}][{c}]"),
                    "is not finite",
                ));
            }
            if !(b.errors[r][c].is_finite() && b.errors[r][c] >= 0.0) {
                return Err(invalid(
                    format!("bar chart errors[{r}][{c}]"),
                    "must be finite and ≥ 0",
                ));
            }
        }
    }
    Ok(())
}

/// Splits `label` into lines no wider than `max_w` pixels (at word boundaries).
fn wrap_words<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    label: &str,
    style: &TextStyle,
    max_w: u32,
) -> Result<Vec<String>, String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in label.split_whitespace() {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        let (w, _) = root.estimate_text_size(&candidate, style).map_err(de)?;
        if w > max_w && !line.is_empty() {
            lines.push(std::mem::replace(&mut line, word.to_string()));
        } else {
            line = candidate;
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    Ok(lines)
}

fn draw_bars<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, b: &BarChart) -> DrawResult {
    let (w, h) = root.dim_in_pixel();
    let s = font_scale(w as i32, h as i32);
    let px = |v: f64| (v * s).round() as i32;
    let area = root.margin(px(10.0), px(10.0), px(10.0), px(16.0));
    let area = area.titled(&b.title, text(20.0 * s)).map_err(de)?;

    // Legend row under the title.
    let legend_h = px(28.0);
    let (legend, body) = area.split_vertically(legend_h);
    let sw = px(14.0);
    let style = text(14.0 * s).pos(Pos::new(HPos::Left, VPos::Center));
    let note = b
        .significance_note
        .as_ref()
        .map(|n| format!("* / bold: {n}"));
    let mut widths = Vec::new();
    for name in b.series.iter().chain(note.iter()) {
        widths.push(legend.estimate_text_size(name, &style).map_err(de)?.0 as i32);
    }
    let item_gap = px(22.0);
    let swatch = sw + px(6.0);
    let total: i32 =
        widths.iter().map(|tw| swatch + tw).sum::<i32>() + item_gap * (widths.len() as i32 - 1);
    let (lw, _) = legend.dim_in_pixel();
    let mut x = ((lw as i32 - total) / 2).max(0);
    let cy = legend_h / 2;
    for (k, name) in b.series.iter().enumerate() {
        let color = rgb(SERIES_COLORS[k % SERIES_COLORS.len()]);
        legend
            .draw(&Rectangle::new(
                [(x, cy - sw / 2), (x + sw, cy + sw / 2)],
                color.filled(),
            ))
            .map_err(de)?;
        legend
            .draw_text(name, &style, (x + swatch, cy))
            .map_err(de)?;
        x += swatch + widths[k] + item_gap;
    }
    if let Some(note) = &note {
        legend
            .draw_text(note, &style, (x + swatch, cy))
            .map_err(de)?;
    }

    let n_groups = b.groups.len();
    let x_label_h = px(56.0);
    let mut chart = ChartBuilder::on(&body)
        .x_label_area_size(x_label_h)
        .y_label_area_size(px(64.0))
        .margin_top(px(6.0))
        .build_cartesian_2d(0.0..n_groups as f64, 0.0..1.12)
        .map_err(de)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .x_labels(0)
        .y_labels(7)
        .y_label_formatter(&|v| {
            if *v <= 1.0 + 1e-9 {
                format!("{v:.1}")
            } else {
                String::new()
            }
        })
        .y_desc(b.y_label.as_str())
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(225, 225, 225))
        .label_style(text(13.0 * s))
        .axis_desc_style(text(15.0 * s))
        .draw()
        .map_err(de)?;

    let n_series = b.series.len();
    let slot = 0.8 / n_series as f64;
    let bar_px = chart.backend_coord(&(slot, 0.0)).0 - chart.backend_coord(&(0.0, 0.0)).0;
    let cap = slot * 0.25;
    let value_size = (11.5 * s).min(bar_px as f64 * 0.45);
    let value_style = text(value_size).pos(Pos::new(HPos::Center, VPos::Bottom));
    let bold_value_style =
        TextStyle::from((FONT_FAMILY, value_size).into_font().style(FontStyle::Bold))
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Bottom));
    let star_style = text(18.0 * s).pos(Pos::new(HPos::Center, VPos::Bottom));
    for (g, row) in b.values.iter().enumerate() {
        for (k, &v) in row.iter().enumerate() {
            let color = rgb(SERIES_COLORS[k % SERIES_COLORS.len()]);
            let x0 = g as f64 + 0.1 + k as f64 * slot;
            let x1 = x0 + slot * 0.92;
            let xm = 0.5 * (x0 + x1);
            let top = v.clamp(0.0, 1.12);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0, 0.0), (x1, top)],
                    color.filled(),
                )))
                .map_err(de)?;
            let e = b.errors[g][k];
            let (lo, hi) = ((v - e).max(0.0), (v + e).min(1.12));
            if e > 0.0 {
                let line = BLACK.stroke_width(1);
                chart
                    .draw_series([
                        PathElement::new(vec![(xm, lo), (xm, hi)], line),
                        PathElement::new(vec![(xm - cap, lo), (xm + cap, lo)], line),
                        PathElement::new(vec![(xm - cap, hi), (xm + cap, hi)], line),
                    ])
                    .map_err(de)?;
            }
            // Value label (bold when significant) and a star over the error bar.
            let (tx, ty) = chart.backend_coord(&(xm, hi.max(top)));
            let label = format!("{v:.2}");
            let (tw, _) = root.estimate_text_size(&label, &value_style).map_err(de)?;
            let mut y = ty - px(2.0);
            if (tw as i32) <= bar_px + px(2.0) {
                let style = if b.significant[g][k] {
                    bold_value_style.clone()
                } else {
                    value_style.clone()
                };
                root.draw_text(&label, &style, (tx, y)).map_err(de)?;
                y -= px(12.0);
            }
            if b.significant[g][k] {
                root.draw_text("*", &star_style, (tx, y + px(6.0)))
                    .map_err(de)?;
            }
        }
    }

    // Group names under the groups, wrapped to the group width.
    let name_style = text(13.0 * s).pos(Pos::new(HPos::Center, VPos::Top));
    let group_px =
        (chart.backend_coord(&(1.0, 0.0)).0 - chart.backend_coord(&(0.0, 0.0)).0).max(10);
    let line_h = px(15.0);
    for (g, name) in b.groups.iter().enumerate() {
        let (cx, base_y) = chart.backend_coord(&(g as f64 + 0.5, 0.0));
        let lines = wrap_words(root, name, &name_style, (group_px as f64 * 0.95) as u32)?;
        for (i, line) in lines.iter().enumerate() {
            root.draw_text(
                line,
                &name_style,
                (cx, base_y + px(6.0) + i as i32 * line_h),
            )
            .map_err(de)?;
        }
    }
    // Baseline.
    let (l, base) = chart.backend_coord(&(0.0, 0.0));
    let (r, _) = chart.backend_coord(&(n_groups as f64, 0.0));
    root.draw(&PathElement::new(
        vec![(l, base), (r, base)],
        BLACK.stroke_width(1),
    ))
    .map_err(de)?;
    Ok(())
}

/// Grouped bar chart with error bars, legend and significance marks, as PNG.
pub fn bar_chart_png(path: &Path, chart: &BarChart, size: (u32, u32)) -> Result<(), PlotError> {
    validate_bars(chart)?;
    to_png(path, size, |root| draw_bars(root, chart))
}

/// [`bar_chart_png`] into an RGB buffer.
pub fn bar_chart_rgb(chart: &BarChart, size: (u32, u32)) -> Result<Vec<u8>, PlotError> {
    validate_bars(chart)?;
    to_rgb(size, |root| draw_bars(root, chart))
}

// ---------------------------------------------------------------------------------------------
// Scatter plots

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

#[cfg(test)]
mod tests {
    use super::*;

    fn demo_values(nx: usize, ny: usize) -> Vec<f64> {
        (0..nx * ny)
            .map(|k| {
                let (ix, iy) = ((k % nx) as f64, (k / nx) as f64);
                if ix < 2.0 && iy < 2.0 {
                    f64::NAN
                } else {
                    ((ix * 0.37).sin() * (iy * 0.23).cos() + 1.0) / 2.0
                }
            })
            .collect()
    }

    fn demo_heatmap<'a>(values: &'a [f64], nx: usize, ny: usize, title: &str) -> HeatmapPlot<'a> {
        HeatmapPlot {
            title: title.to_string(),
            x_range: [-0.5, 3.0],
            y_range: [-1.7, 1.7],
            nx,
            ny,
            values,
            vmin: 0.0,
            vmax: 1.0,
            colorbar_label: "TC-reachability".to_string(),
            nan_label: "no data",
            outlines: vec![Outline {
                points: vec![(-0.04, -0.47), (2.16, -0.47), (2.16, 0.47), (-0.04, 0.47)],
                label: Some("bed".to_string()),
                color: [255, 255, 255],
            }],
            markers: vec![
                Marker {
                    x: 0.9,
                    y: -0.85,
                    yaw: std::f64::consts::FRAC_PI_2,
                    label: "config 1".to_string(),
                },
                Marker {
                    x: 1.8,
                    y: 0.9,
                    yaw: -2.5,
                    label: "config 2".to_string(),
                },
            ],
        }
    }

    fn pixel(buf: &[u8], size: (u32, u32), x: u32, y: u32) -> [u8; 3] {
        let i = ((y * size.0 + x) * 3) as usize;
        [buf[i], buf[i + 1], buf[i + 2]]
    }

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

    #[test]
    fn png_files_are_written_with_the_requested_size() {
        let dir = tempfile::tempdir().unwrap();
        let values = demo_values(35, 34);
        let plot = demo_heatmap(&values, 35, 34, "Shaving, bed");
        let p1 = dir.path().join("heat.png");
        heatmap_png(&p1, &plot, (900, 700)).unwrap();
        let img = image::open(&p1).unwrap();
        assert_eq!((img.width(), img.height()), (900, 700));
        // The PNG holds the same pixels as the RGB path.
        let rgb_buf = heatmap_rgb(&plot, (900, 700)).unwrap();
        assert_eq!(img.to_rgb8().into_raw(), rgb_buf);

        let p2 = dir.path().join("panels.png");
        let combined = demo_heatmap(&values, 35, 34, "combined");
        grid_panels_png(&p2, &[plot.clone(), combined], (1400, 600)).unwrap();
        let img = image::open(&p2).unwrap();
        assert_eq!((img.width(), img.height()), (1400, 600));

        let p3 = dir.path().join("bars.png");
        bar_chart_png(&p3, &demo_bars(), (1000, 500)).unwrap();
        assert_eq!(image::image_dimensions(&p3).unwrap(), (1000, 500));

        let p4 = dir.path().join("scatter.png");
        scatter_png(&p4, &demo_scatter(), (640, 480)).unwrap();
        assert_eq!(image::image_dimensions(&p4).unwrap(), (640, 480));
    }

    #[test]
    fn panels_put_each_heatmap_in_its_column() {
        let a = vec![0.0; 4];
        let b = vec![1.0; 4];
        let mut pa = demo_heatmap(&a, 2, 2, "a");
        let mut pb = demo_heatmap(&b, 2, 2, "b");
        for p in [&mut pa, &mut pb] {
            p.outlines.clear();
            p.markers.clear();
        }
        let size = (1200, 500);
        let buf = grid_panels_rgb(&[pa.clone(), pb.clone()], size).unwrap();
        let rects = grid_panel_rects(2, size);
        for (p, rect, want) in [(&pa, rects[0], viridis(0.0)), (&pb, rects[1], viridis(1.0))] {
            let lay = heatmap_layout(p, rect);
            assert!(lay.plot.x >= rect.x && lay.plot.x + lay.plot.w <= rect.x + rect.w);
            let (x, y) = lay.to_pixel(p, 0.5, 0.0);
            assert_eq!(pixel(&buf, size, x as u32, y as u32), want);
        }
    }

    #[test]
    fn bad_input_is_a_clear_error() {
        let values = vec![0.5; 5];
        let plot = demo_heatmap(&values, 2, 3, "bad");
        let err = heatmap_rgb(&plot, (400, 300)).unwrap_err();
        assert!(err.to_string().contains("heatmap.values"), "{err}");
        let ok = vec![0.5; 6];
        let mut plot = demo_heatmap(&ok, 2, 3, "bad");
        plot.vmin = 1.0;
        assert!(heatmap_rgb(&plot, (400, 300)).is_err());
        plot.vmin = 0.0;
        assert!(matches!(
            heatmap_rgb(&plot, (10, 300)),
            Err(PlotError::Invalid { .. })
        ));
        let mut bars = demo_bars();
        bars.errors[1].pop();
        let err = bar_chart_rgb(&bars, (600, 400)).unwrap_err();
        assert!(err.to_string().contains("errors[1]"), "{err}");
        let mut sc = demo_scatter();
        sc.y_err = Some(vec![0.1]);
        assert!(scatter_rgb(&sc, (600, 400)).is_err());
        assert!(grid_panels_rgb(&[], (600, 400)).is_err());
        let missing = Path::new("/nonexistent-dir/x.png");
        let err = scatter_png(missing, &demo_scatter(), (300, 200)).unwrap_err();
        assert!(err.to_string().contains("/nonexistent-dir/x.png"), "{err}");
    }

    #[test]
    fn bars_use_the_series_colours() {
        let mut bars = demo_bars();
        bars.errors
            .iter_mut()
            .for_each(|r| r.iter_mut().for_each(|e| *e = 0.0));
        let size = (1000, 500);
        let buf = bar_chart_rgb(&bars, size).unwrap();
        // Every series colour appears in the image.
        for (k, &c) in SERIES_COLORS.iter().enumerate().take(bars.series.len()) {
            let found = buf.chunks_exact(3).any(|p| p == c);
            assert!(found, "series {k} colour {c:?} not drawn");
        }
    }

    fn demo_bars() -> BarChart {
        let groups: Vec<String> = [
            "shaving",
            "feeding",
            "bathing",
            "scratching knee left",
            "cleaning arms",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let series: Vec<String> = [
            "TOC",
            "IK search",
            "capability map",
            "capability map + collision",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let values = vec![
            vec![0.98, 0.85, 0.40, 0.62],
            vec![1.00, 0.97, 0.55, 0.80],
            vec![0.91, 0.70, 0.33, 0.50],
            vec![0.88, 0.88, 0.10, 0.45],
            vec![0.76, 0.41, 0.05, 0.30],
        ];
        let errors = vec![
            vec![0.03, 0.10, 0.25, 0.2],
            vec![0.0, 0.05, 0.3, 0.1],
            vec![0.08, 0.2, 0.3, 0.3],
            vec![0.1, 0.1, 0.1, 0.2],
            vec![0.2, 0.3, 0.1, 0.25],
        ];
        let significant = values
            .iter()
            .map(|r| {
                r.iter()
                    .enumerate()
                    .map(|(k, v)| k > 0 && (r[0] - v) > 0.1)
                    .collect()
            })
            .collect();
        BarChart {
            title: "Success rate, robotic bed (200 Monte-Carlo samples)".to_string(),
            y_label: "success rate".to_string(),
            groups,
            series,
            values,
            errors,
            significant,
            significance_note: Some("p < 0.01 vs TOC (rank-sum test)".to_string()),
        }
    }

    fn demo_scatter() -> Scatter {
        let points: Vec<(f64, f64)> = (0..25)
            .map(|i| (i as f64 * 0.02, 0.9 - (i as f64 * 0.02).powi(2) * 2.0))
            .collect();
        Scatter {
            title: "Success vs localisation noise".to_string(),
            x_label: "position noise std [m]".to_string(),
            y_label: "success rate".to_string(),
            y_err: Some(points.iter().map(|p| 0.02 + p.0 * 0.2).collect()),
            points,
        }
    }

    /// Writes every plot type to $TOC_PLOT_DIR (for looking at them); not run by default.
    #[test]
    #[ignore]
    fn render_examples() {
        let dir = std::env::var("TOC_PLOT_DIR").unwrap_or_else(|_| "/tmp/toc-plots".to_string());
        let dir = Path::new(&dir);
        std::fs::create_dir_all(dir).unwrap();
        let values = demo_values(35, 34);
        let plot = demo_heatmap(&values, 35, 34, "Shaving, robotic bed");
        heatmap_png(&dir.join("heatmap.png"), &plot, (900, 700)).unwrap();
        let combined = demo_heatmap(&values, 35, 34, "combined");
        grid_panels_png(
            &dir.join("panels.png"),
            &[plot.clone(), plot.clone(), combined],
            (1800, 600),
        )
        .unwrap();
        bar_chart_png(&dir.join("bars.png"), &demo_bars(), (1100, 550)).unwrap();
        scatter_png(&dir.join("scatter.png"), &demo_scatter(), (700, 500)).unwrap();
        let mut small = demo_heatmap(&values, 35, 34, "small, wide range");
        small.vmin = -20.0;
        small.vmax = 40.0;
        heatmap_png(&dir.join("heatmap_small.png"), &small, (420, 300)).unwrap();
    }
}

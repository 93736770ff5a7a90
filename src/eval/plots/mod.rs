//! PNG plots of evaluation results: base-pose heatmaps, per-task bar charts, scatter plots and
//! side-by-side heatmap panels.
//!
//! Every function takes plain data and either writes a PNG (`*_png`) or returns the RGB pixels
//! (`*_rgb`, 3 bytes per pixel, row-major, for on-screen display). Text uses the Ubuntu Light
//! font bundled with `epaint_default_fonts`, registered once with plotters, so output does not
//! depend on the fonts installed on the machine. Glyphs are placed by `TextBackend`, a thin
//! wrapper over plotters' bitmap backend: plotters 0.3.7's own ab_glyph path drops each glyph's
//! left side bearing, which makes letter spacing visibly uneven.
//!
//! Heatmap convention: `values[iy * nx + ix]` is the cell spanning
//! `x_range[0] + ix·dx .. + dx` and `y_range[0] + iy·dy .. + dy` (row 0 at the bottom,
//! `dx = (x_range[1] − x_range[0]) / nx`); NaN means "no data" and is drawn light grey.
//!
//! One file per kind of figure: `heatmaps` (one heatmap: [`HeatmapPlot`], [`heatmap_layout`],
//! [`heatmap_png`]), `panels` (heatmaps side by side: [`grid_panels_png`]), `bars`
//! ([`BarChart`], [`bar_chart_png`]) and `scatter` ([`Scatter`], [`scatter_png`]); this file
//! holds what they share: the errors, the series colours, the font, `TextBackend`, and the
//! PNG and RGB output.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendTextStyle, DrawingErrorKind, FontStyle as BackendFontStyle,
};
use std::path::Path;
use std::sync::OnceLock;

mod bars;
#[cfg(test)]
mod fixtures;
mod heatmaps;
mod panels;
mod scatter;

pub use bars::{BarChart, bar_chart_png, bar_chart_rgb};
pub use heatmaps::{
    HeatmapLayout, HeatmapPlot, Marker, Outline, PixelRect, heatmap_color, heatmap_layout,
    heatmap_png, heatmap_rgb,
};
pub use panels::{grid_panel_rects, grid_panels_png, grid_panels_rgb};
pub use scatter::{Scatter, scatter_png, scatter_rgb};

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
pub use crate::colormap::viridis;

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
/// `TextBackend`.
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

#[cfg(test)]
mod tests {
    use super::fixtures::*;
    use super::*;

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

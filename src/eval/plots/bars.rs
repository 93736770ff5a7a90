//! Grouped bar charts (e.g. success rate per task and method) with error bars, a legend and
//! significance marks.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

use super::{
    DrawResult, FONT_FAMILY, PlotError, SERIES_COLORS, de, font_scale, invalid, rgb, text, to_png,
    to_rgb,
};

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

#[cfg(test)]
mod tests {
    use super::super::fixtures::*;
    use super::*;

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
}

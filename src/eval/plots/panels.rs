//! Several heatmaps side by side in equal columns (e.g. robustness per configuration and
//! combined).

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

use super::heatmaps::{HeatmapPlot, PixelRect, draw_heatmap, validate_heatmap};
use super::{DrawResult, PlotError, invalid, to_png, to_rgb};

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

#[cfg(test)]
mod tests {
    use super::super::fixtures::*;
    use super::super::{heatmap_layout, viridis};
    use super::*;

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
}

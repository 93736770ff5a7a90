//! 2-D annotations drawn on a rendered image on the CPU: the heatmap legend and captions.
//!
//! Text uses the Ubuntu Light font bundled with `epaint_default_fonts` (never system fonts),
//! so images are the same on every machine.

use super::FloorHeatmap;
use crate::colormap::viridis;
use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use image::{Rgba, RgbaImage};

fn font() -> Option<FontRef<'static>> {
    FontRef::try_from_slice(epaint_default_fonts::UBUNTU_LIGHT).ok()
}

/// Blends `color` (straight alpha scaled by `coverage`) onto pixel (x, y) if inside.
fn blend(img: &mut RgbaImage, x: i64, y: i64, color: [u8; 4], coverage: f32) {
    if x < 0 || y < 0 || x >= img.width() as i64 || y >= img.height() as i64 {
        return;
    }
    let a = (color[3] as f32 / 255.0) * coverage.clamp(0.0, 1.0);
    let p = img.get_pixel_mut(x as u32, y as u32);
    for (dst, &src) in p.0.iter_mut().zip(&color).take(3) {
        *dst = (*dst as f32 * (1.0 - a) + src as f32 * a).round() as u8;
    }
    p.0[3] = 255;
}

fn fill_rect(img: &mut RgbaImage, x0: i64, y0: i64, x1: i64, y1: i64, color: [u8; 4]) {
    for y in y0..y1 {
        for x in x0..x1 {
            blend(img, x, y, color, 1.0);
        }
    }
}

/// Width in pixels of `text` at `size` px.
pub fn text_width(text: &str, size: f32) -> f32 {
    let Some(font) = font() else { return 0.0 };
    let f = font.as_scaled(PxScale::from(size));
    let mut w = 0.0;
    let mut prev = None;
    for c in text.chars() {
        let id = f.glyph_id(c);
        if let Some(p) = prev {
            w += f.kern(p, id);
        }
        w += f.h_advance(id);
        prev = Some(id);
    }
    w
}

/// Draws `text` with its top-left corner at (x, y), `size` px high.
pub fn draw_text(img: &mut RgbaImage, text: &str, x: f32, y: f32, size: f32, color: [u8; 4]) {
    let Some(font) = font() else { return };
    let f = font.as_scaled(PxScale::from(size));
    let baseline = y + f.ascent();
    let mut caret = x;
    let mut prev = None;
    for c in text.chars() {
        let id = f.glyph_id(c);
        if let Some(p) = prev {
            caret += f.kern(p, id);
        }
        let glyph = id.with_scale_and_position(size, point(caret, baseline));
        caret += f.h_advance(id);
        prev = Some(id);
        if let Some(outlined) = font.outline_glyph(glyph) {
            let b = outlined.px_bounds();
            outlined.draw(|gx, gy, cov| {
                blend(
                    img,
                    b.min.x as i64 + gx as i64,
                    b.min.y as i64 + gy as i64,
                    color,
                    cov,
                );
            });
        }
    }
}

/// Compact number for legend labels: 3 significant digits, no trailing noise.
pub fn format_value(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        format!("{v:.2e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

/// The heatmap legend: a vertical viridis bar at the right edge with the max value at its
/// top, the min at its bottom and the label above, on a translucent white panel.
pub fn draw_legend(img: &mut RgbaImage, heat: &FloorHeatmap) {
    let (w, h) = (img.width() as f32, img.height() as f32);
    let font_px = (h * 0.032).clamp(10.0, 28.0);
    let bar_h = (h * 0.42).round();
    let bar_w = (h * 0.028).clamp(8.0, 24.0).round();
    let pad = (font_px * 0.6).round();
    let hi = format_value(heat.vmax);
    let lo = format_value(heat.vmin);
    let label_w = text_width(&heat.label, font_px);
    let num_w = text_width(&hi, font_px).max(text_width(&lo, font_px));
    let blocked = heat.blocked.iter().any(|b| *b);
    let swatch = "base collides";
    let swatch_w = if blocked {
        bar_w + pad * 0.6 + text_width(swatch, font_px)
    } else {
        0.0
    };
    let panel_w = (bar_w + pad + num_w).max(label_w).max(swatch_w) + 2.0 * pad;
    let swatch_h = if blocked { font_px * 1.5 } else { 0.0 };
    let panel_h = font_px * 1.4 + bar_h + 2.0 * pad + font_px * 0.2 + swatch_h;
    let x0 = (w - panel_w - pad).max(0.0);
    let y0 = pad;
    fill_rect(
        img,
        x0 as i64,
        y0 as i64,
        (x0 + panel_w) as i64,
        (y0 + panel_h) as i64,
        [255, 255, 255, 200],
    );
    let ink = [30, 33, 38, 255];
    draw_text(img, &heat.label, x0 + pad, y0 + pad * 0.6, font_px, ink);
    let bx = x0 + pad;
    let by = y0 + pad + font_px * 1.4;
    for row in 0..bar_h as i64 {
        let t = 1.0 - row as f64 / (bar_h as f64 - 1.0).max(1.0);
        let c = viridis(t);
        fill_rect(
            img,
            bx as i64,
            by as i64 + row,
            (bx + bar_w) as i64,
            by as i64 + row + 1,
            [c[0], c[1], c[2], 255],
        );
    }
    let tx = bx + bar_w + pad * 0.6;
    draw_text(img, &hi, tx, by - font_px * 0.15, font_px, ink);
    draw_text(img, &lo, tx, by + bar_h - font_px * 0.95, font_px, ink);
    if blocked {
        let sy = by + bar_h + font_px * 0.5;
        let c = super::BLOCKED_COLOR;
        fill_rect(
            img,
            bx as i64,
            sy as i64,
            (bx + bar_w) as i64,
            (sy + font_px) as i64,
            [c[0], c[1], c[2], 255],
        );
        draw_text(img, swatch, tx, sy - font_px * 0.1, font_px, ink);
    }
}

/// A caption in the top-left corner on a translucent white band (README pictures).
pub fn draw_caption(img: &mut RgbaImage, text: &str) {
    let h = img.height() as f32;
    let font_px = (h * 0.034).clamp(10.0, 30.0);
    let pad = (font_px * 0.5).round();
    let tw = text_width(text, font_px);
    fill_rect(
        img,
        pad as i64,
        pad as i64,
        (3.0 * pad + tw) as i64,
        (pad * 2.6 + font_px) as i64,
        [255, 255, 255, 200],
    );
    draw_text(img, text, 2.0 * pad, pad * 1.6, font_px, [30, 33, 38, 255]);
}

/// Plain pixel colour helper for tests and callers.
pub fn pixel(img: &RgbaImage, x: u32, y: u32) -> [u8; 4] {
    let Rgba(p) = *img.get_pixel(x.min(img.width() - 1), y.min(img.height() - 1));
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn font_loads_and_text_has_width() {
        assert!(font().is_some());
        let w1 = text_width("0.5", 14.0);
        let w2 = text_width("0.55", 14.0);
        assert!(w1 > 5.0 && w2 > w1);
    }

    #[test]
    fn text_changes_pixels_inside_its_box_only() {
        let mut img = RgbaImage::from_pixel(80, 30, Rgba([255, 255, 255, 255]));
        draw_text(&mut img, "Hi", 10.0, 5.0, 16.0, [0, 0, 0, 255]);
        let dark = img.pixels().filter(|p| p.0[0] < 128).count();
        assert!(dark > 10, "{dark}");
        for (x, _y, p) in img.enumerate_pixels() {
            if !(8..=40).contains(&x) {
                assert_eq!(p.0, [255, 255, 255, 255]);
            }
        }
    }

    #[test]
    fn values_format_compactly() {
        assert_eq!(format_value(0.0), "0");
        assert_eq!(format_value(1.0), "1.00");
        assert_eq!(format_value(0.25), "0.250");
        assert_eq!(format_value(42.0), "42.0");
        assert_eq!(format_value(1234.0), "1234");
        assert_eq!(format_value(1e-6), "1.00e-6");
    }
}

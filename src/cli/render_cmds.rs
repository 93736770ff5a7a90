//! `render` (scene → PNG, headless) and `bench render`.

use crate::render::{CameraPreset, DrawList, OffscreenRenderer};
use anyhow::{Context, Result};
use std::time::Instant;

#[derive(clap::Args, Debug, Clone)]
pub struct BenchRenderArgs {
    /// Frames to time per measurement (`bench render`).
    #[arg(long, default_value_t = 60)]
    pub frames: usize,
    /// Image size of `bench render`, WIDTHxHEIGHT.
    #[arg(long = "render-size", default_value = "1280x720", value_parser = parse_size)]
    pub render_size: (u32, u32),
}

/// Parses "1280x720".
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X', '×'])
        .ok_or_else(|| format!("size '{s}' must look like 1280x720"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|&n| (1..=16384).contains(&n))
            .ok_or_else(|| format!("size '{s}': '{v}' is not a whole number in 1..=16384"))
    };
    Ok((p(w)?, p(h)?))
}

/// The draw list `bench render` times.
fn bench_scene() -> DrawList {
    crate::render::demo::demo_list()
}

/// Frame rate of the iso view with and without read-back, and the time of one headless
/// render including adapter/device start-up.
pub fn bench_render(a: &BenchRenderArgs) -> Result<()> {
    let (w, h) = a.render_size;
    let frames = a.frames.max(1);
    let list = bench_scene();
    let bounds = list.bounds().context("empty bench scene")?;
    let cam = CameraPreset::Iso.camera(&bounds, w as f64 / h as f64, None);

    let t0 = Instant::now();
    let mut r = OffscreenRenderer::new()?;
    let startup = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let first = r.render(&list, &cam, w, h)?;
    let first_frame = t1.elapsed().as_secs_f64();
    let one_render = t0.elapsed().as_secs_f64();
    drop(first);

    let t = Instant::now();
    for _ in 0..frames {
        r.draw(&list, &cam, w, h)?;
    }
    let draw_fps = frames as f64 / t.elapsed().as_secs_f64();
    let t = Instant::now();
    for _ in 0..frames {
        let _img = r.render_scene(&list, &cam, w, h)?;
    }
    let readback_fps = frames as f64 / t.elapsed().as_secs_f64();

    let out = serde_json::json!({
        "adapter": r.adapter_name(),
        "backend": format!("{:?}", r.adapter_info().backend),
        "device_type": format!("{:?}", r.adapter_info().device_type),
        "size": [w, h],
        "msaa": r.sample_count(),
        "items": list.items.len(),
        "frames": frames,
        "fps_render_to_texture": draw_fps,
        "fps_with_readback": readback_fps,
        "startup_seconds": startup,
        "first_frame_seconds": first_frame,
        "one_headless_render_seconds": one_render,
    });
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_clear_errors() {
        assert_eq!(parse_size("1280x720"), Ok((1280, 720)));
        assert_eq!(parse_size("320×240"), Ok((320, 240)));
        assert!(parse_size("1280").unwrap_err().contains("1280x720"));
        assert!(parse_size("0x10").is_err());
        assert!(parse_size("axb").is_err());
    }
}

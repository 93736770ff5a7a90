//! Exports: the viewport as a PNG (rendered offscreen at any size) and the result as JSON.
//! Files are written atomically: a temporary file in the same directory, then a rename.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::render::{Camera, DrawList, OffscreenRenderer};

/// Writes `bytes` to `path` through a temporary sibling file and a rename, so a crash never
/// leaves a half-written file behind.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "export".into());
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.with_context(|| format!("writing {}", path.display()))
}

/// Encodes an image as PNG bytes.
pub fn png_bytes(img: &image::RgbaImage) -> Result<Vec<u8>> {
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .context("encoding the PNG")?;
    Ok(out.into_inner())
}

/// Renders `list` from `camera` at `width`×`height` (with the heatmap legend) and saves it.
pub fn export_png(
    renderer: &mut OffscreenRenderer,
    list: &DrawList,
    camera: &Camera,
    width: u32,
    height: u32,
    path: &Path,
) -> Result<()> {
    let img = renderer
        .render(list, camera, width, height)
        .context("rendering the view")?;
    write_atomic(path, &png_bytes(&img)?)
}

/// Adds `ext` to a path without one (dialogs on some desktops return bare names).
pub fn with_extension(path: PathBuf, ext: &str) -> PathBuf {
    if path.extension().is_some() {
        path
    } else {
        path.with_extension(ext)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1);
        assert!(write_atomic(&dir.path().join("no/such/dir/x.png"), b"x").is_err());
    }

    #[test]
    fn png_round_trip() {
        let img = image::RgbaImage::from_pixel(3, 2, image::Rgba([10, 20, 30, 255]));
        let bytes = png_bytes(&img).unwrap();
        let back = image::load_from_memory(&bytes).unwrap().to_rgba8();
        assert_eq!(back, img);
        assert_eq!(with_extension("a".into(), "png"), PathBuf::from("a.png"));
        assert_eq!(
            with_extension("a.PNG".into(), "png"),
            PathBuf::from("a.PNG")
        );
    }
}

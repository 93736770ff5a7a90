//! Golden-image comparison for render tests.
//!
//! **The tolerance (the only place it is defined):** a pixel differs when any of its RGBA
//! channels differs from the golden by more than [`GoldenTolerance::channel_threshold`]
//! (default 2 of 255); an image passes when at most [`GoldenTolerance::max_fraction`]
//! (default 0.1 %) of its pixels differ. On the canonical rasterizer (Mesa lavapipe through
//! Vulkan, `WGPU_BACKEND=vulkan`) renders are bit-identical run after run, so this only
//! absorbs the 1-LSB noise other Mesa/LLVM versions produce; an object moving by a few
//! centimetres changes far more than 0.1 % of a 320×240 image (tests prove it). Tests compare
//! only on that rasterizer and skip loudly on any other adapter (llvmpipe through GL differs
//! in ~0.15 % of pixels of a scene with ghosts), unless `REQUIRE_GPU=1` makes that a failure.
//!
//! Files: `screenshots/golden/{name}.png`. `UPDATE_SNAPSHOTS=1` (re)writes it. On a
//! mismatch `{name}.new.png` (the actual image) and `{name}.diff.png` (differences in
//! magenta over a faded copy) are written next to it and the error names both.

use image::{Rgba, RgbaImage};
use std::path::{Path, PathBuf};

/// How different two images may be and still match. See the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoldenTolerance {
    /// Largest per-channel difference (0–255) that still counts as the same pixel.
    pub channel_threshold: u8,
    /// Largest fraction of differing pixels (0–1) that still passes.
    pub max_fraction: f64,
}

impl Default for GoldenTolerance {
    fn default() -> Self {
        GoldenTolerance {
            channel_threshold: 2,
            max_fraction: 0.001,
        }
    }
}

/// The result of comparing two images.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoldenDiff {
    pub differing_pixels: usize,
    /// `differing_pixels` / pixel count (1.0 when the sizes differ).
    pub fraction: f64,
    /// Largest channel difference seen.
    pub max_channel_delta: u8,
    pub size_matches: bool,
    pub passed: bool,
}

/// Compares `actual` with `golden` under `tol`. Images of different sizes never match.
pub fn compare(actual: &RgbaImage, golden: &RgbaImage, tol: GoldenTolerance) -> GoldenDiff {
    if actual.dimensions() != golden.dimensions() {
        return GoldenDiff {
            differing_pixels: (actual.width() * actual.height()) as usize,
            fraction: 1.0,
            max_channel_delta: 255,
            size_matches: false,
            passed: false,
        };
    }
    let mut differing = 0usize;
    let mut max_delta = 0u8;
    for (a, g) in actual.pixels().zip(golden.pixels()) {
        let d = channel_delta(a, g);
        max_delta = max_delta.max(d);
        if d > tol.channel_threshold {
            differing += 1;
        }
    }
    let total = (actual.width() as usize * actual.height() as usize).max(1);
    let fraction = differing as f64 / total as f64;
    GoldenDiff {
        differing_pixels: differing,
        fraction,
        max_channel_delta: max_delta,
        size_matches: true,
        passed: fraction <= tol.max_fraction,
    }
}

fn channel_delta(a: &Rgba<u8>, b: &Rgba<u8>) -> u8 {
    (0..4).map(|k| a.0[k].abs_diff(b.0[k])).max().unwrap_or(0)
}

/// A picture of the differences: `a` faded toward white, pixels that differ from `b` in
/// magenta (brighter for larger differences). Sized like `a`; pixels outside `b` count as
/// maximally different.
pub fn diff_image(a: &RgbaImage, b: &RgbaImage) -> RgbaImage {
    RgbaImage::from_fn(a.width(), a.height(), |x, y| {
        let pa = a.get_pixel(x, y);
        let d = if x < b.width() && y < b.height() {
            channel_delta(pa, b.get_pixel(x, y))
        } else {
            255
        };
        if d == 0 {
            let fade = |c: u8| (c as u16 / 4 + 191) as u8;
            Rgba([fade(pa.0[0]), fade(pa.0[1]), fade(pa.0[2]), 255])
        } else {
            let s = 96 + (d as u16 * 159 / 255) as u8;
            Rgba([s, 0, s, 255])
        }
    })
}

/// `screenshots/golden/` of this crate.
pub fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("screenshots")
        .join("golden")
}

/// True when `UPDATE_SNAPSHOTS=1`: goldens are rewritten instead of compared.
pub fn update_requested() -> bool {
    std::env::var("UPDATE_SNAPSHOTS").is_ok_and(|v| v == "1" || v.eq_ignore_ascii_case("true"))
}

/// True when `REQUIRE_GPU=1` (CI): a missing adapter is a failure, not a skip.
pub fn gpu_required() -> bool {
    std::env::var("REQUIRE_GPU").is_ok_and(|v| v == "1" || v.eq_ignore_ascii_case("true"))
}

#[derive(Debug, Clone, PartialEq)]
pub enum GoldenOutcome {
    /// Compared and within tolerance.
    Matched(GoldenDiff),
    /// `UPDATE_SNAPSHOTS=1`: the golden was written.
    Written(PathBuf),
}

#[derive(Debug, thiserror::Error)]
pub enum GoldenError {
    #[error(
        "golden image {path} is missing; run with UPDATE_SNAPSHOTS=1 (on lavapipe: WGPU_BACKEND=vulkan) to create it. Actual image written to {new}"
    )]
    Missing { path: PathBuf, new: PathBuf },
    #[error("{0}")]
    Mismatch(Box<GoldenMismatch>),
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
}

/// What a failed comparison found and where it put the evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct GoldenMismatch {
    pub name: String,
    pub diff: GoldenDiff,
    pub tolerance: GoldenTolerance,
    pub golden: PathBuf,
    pub new: PathBuf,
    pub diff_path: PathBuf,
}

impl std::fmt::Display for GoldenMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let d = &self.diff;
        write!(
            f,
            "golden image {} differs: {} pixels ({:.3} %, max channel delta {}, sizes match: {}) \
             exceed the tolerance (channel > {}, at most {:.3} % of pixels). Actual: {}, diff: {}, \
             golden: {}. If the change is intended, rerun with UPDATE_SNAPSHOTS=1",
            self.name,
            d.differing_pixels,
            d.fraction * 100.0,
            d.max_channel_delta,
            d.size_matches,
            self.tolerance.channel_threshold,
            self.tolerance.max_fraction * 100.0,
            self.new.display(),
            self.diff_path.display(),
            self.golden.display()
        )
    }
}

/// Compares `image` with `screenshots/golden/{name}.png` under the default tolerance
/// (or writes it when [`update_requested`]). See the module docs for the files written.
pub fn check_golden(name: &str, image: &RgbaImage) -> Result<GoldenOutcome, GoldenError> {
    check_golden_in(
        &golden_dir(),
        name,
        image,
        GoldenTolerance::default(),
        update_requested(),
    )
}

/// [`check_golden`] with an explicit directory, tolerance and update flag.
pub fn check_golden_in(
    dir: &Path,
    name: &str,
    image: &RgbaImage,
    tolerance: GoldenTolerance,
    update: bool,
) -> Result<GoldenOutcome, GoldenError> {
    let golden = dir.join(format!("{name}.png"));
    let new = dir.join(format!("{name}.new.png"));
    let diff_path = dir.join(format!("{name}.diff.png"));
    let io = |path: &Path, e: &dyn std::fmt::Display| GoldenError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    std::fs::create_dir_all(dir).map_err(|e| io(dir, &e))?;
    let remove_stale = || {
        let _ = std::fs::remove_file(&new);
        let _ = std::fs::remove_file(&diff_path);
    };
    if update {
        image.save(&golden).map_err(|e| io(&golden, &e))?;
        remove_stale();
        return Ok(GoldenOutcome::Written(golden));
    }
    if !golden.exists() {
        image.save(&new).map_err(|e| io(&new, &e))?;
        return Err(GoldenError::Missing { path: golden, new });
    }
    let expected = image::open(&golden)
        .map_err(|e| io(&golden, &e))?
        .to_rgba8();
    let diff = compare(image, &expected, tolerance);
    if diff.passed {
        remove_stale();
        return Ok(GoldenOutcome::Matched(diff));
    }
    image.save(&new).map_err(|e| io(&new, &e))?;
    diff_image(image, &expected)
        .save(&diff_path)
        .map_err(|e| io(&diff_path, &e))?;
    Err(GoldenError::Mismatch(Box::new(GoldenMismatch {
        name: name.to_string(),
        diff,
        tolerance,
        golden,
        new,
        diff_path,
    })))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(w: u32, h: u32, c: [u8; 4]) -> RgbaImage {
        RgbaImage::from_pixel(w, h, Rgba(c))
    }

    #[test]
    fn threshold_and_fraction() {
        let a = img(100, 10, [100, 100, 100, 255]);
        let mut b = a.clone();
        // A 2-LSB change everywhere passes.
        for p in b.pixels_mut() {
            p.0[0] = 102;
        }
        assert!(compare(&a, &b, GoldenTolerance::default()).passed);
        // One pixel (0.1 %) off by 3 passes; two do not.
        let mut c = a.clone();
        c.put_pixel(0, 0, Rgba([103, 100, 100, 255]));
        let d = compare(&a, &c, GoldenTolerance::default());
        assert_eq!(d.differing_pixels, 1);
        assert!(d.passed);
        c.put_pixel(1, 0, Rgba([100, 100, 0, 255]));
        let d = compare(&a, &c, GoldenTolerance::default());
        assert_eq!((d.differing_pixels, d.max_channel_delta), (2, 100));
        assert!(!d.passed);
        let e = compare(
            &a,
            &img(10, 100, [100, 100, 100, 255]),
            GoldenTolerance::default(),
        );
        assert!(!e.passed && !e.size_matches);
    }

    #[test]
    fn diff_image_marks_changes() {
        let a = img(4, 4, [10, 200, 10, 255]);
        let mut b = a.clone();
        b.put_pixel(2, 1, Rgba([255, 0, 0, 255]));
        let d = diff_image(&a, &b);
        assert_eq!(d.get_pixel(2, 1).0[1], 0);
        assert!(d.get_pixel(2, 1).0[0] > 200);
        assert!(d.get_pixel(0, 0).0[1] > 191);
    }

    #[test]
    fn check_writes_new_and_diff_on_mismatch() {
        let dir = tempfile::tempdir().unwrap();
        let a = img(20, 20, [50, 60, 70, 255]);
        let tol = GoldenTolerance::default();
        // Missing golden: error, actual written.
        let e = check_golden_in(dir.path(), "x", &a, tol, false).unwrap_err();
        assert!(matches!(e, GoldenError::Missing { .. }));
        assert!(dir.path().join("x.new.png").exists());
        // Update writes the golden and clears the stale .new.
        let w = check_golden_in(dir.path(), "x", &a, tol, true).unwrap();
        assert!(matches!(w, GoldenOutcome::Written(_)));
        assert!(!dir.path().join("x.new.png").exists());
        assert!(matches!(
            check_golden_in(dir.path(), "x", &a, tol, false).unwrap(),
            GoldenOutcome::Matched(_)
        ));
        let b = img(20, 20, [90, 60, 70, 255]);
        let e = check_golden_in(dir.path(), "x", &b, tol, false).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("x.new.png") && msg.contains("x.diff.png"),
            "{msg}"
        );
        assert!(dir.path().join("x.diff.png").exists());
    }
}

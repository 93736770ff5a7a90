//! wgpu drawing of a plain draw list, on screen or offscreen to an image.
//!
//! The renderer knows nothing about tasks, scores or the app: callers hand it a [`DrawList`]
//! (placed primitive shapes with colours, arrows, an optional floor heatmap) and a [`Camera`].
//! [`Renderer`] owns the pipelines and GPU buffers and can draw into any render pass with a
//! Depth32Float attachment; [`OffscreenRenderer`] adds a device of its own (lavapipe on a
//! machine without a GPU), an MSAA target and a read-back to an [`image::RgbaImage`].
//!
//! Colours in a draw list are sRGB with straight alpha; alpha < 1 marks a translucent item
//! (a "ghost"), drawn after the opaque ones and depth-tested against them, back to front.
//! Among translucent items only the nearest surface of each pixel is blended (a depth
//! pre-pass), so a ghost robot reads as one body rather than a stack of overlapping links.

mod camera;
pub mod demo;
pub mod golden;
mod mesh;
mod offscreen;
pub mod overlay;
mod renderer;
pub mod scene;

pub use camera::{Bounds, Camera, CameraPreset, OrbitCamera};
pub use offscreen::{OFFSCREEN_FORMAT, OFFSCREEN_SAMPLES, OffscreenRenderer, RenderTarget};
pub use renderer::{DEPTH_FORMAT, Renderer, texture_sampler_layout};

use crate::geometry::PlacedShape;
use glam::DVec3;

/// Everything one frame shows, in world coordinates (metres, floor at z = 0, z up).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DrawList {
    pub items: Vec<DrawItem>,
    /// Triangle meshes (a robot's URDF meshes).
    pub meshes: Vec<MeshItem>,
    pub arrows: Vec<Arrow>,
    pub floor_heatmap: Option<FloorHeatmap>,
    /// The floor to draw (e.g. a scene's room); `None`: the items' footprint plus a margin.
    pub floor: Option<FloorRect>,
}

/// A rectangle of floor at z = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorRect {
    pub x: [f64; 2],
    pub y: [f64; 2],
}

/// One primitive solid with an sRGB colour; `color[3] < 1` draws it as a translucent ghost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrawItem {
    pub shape: PlacedShape,
    pub color: [f32; 4],
}

/// A triangle mesh placed in the world with an sRGB colour (`color[3] < 1`: a ghost).
/// `bounds` is a box around it (its pose included), for the camera's framing.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshItem {
    pub mesh: std::sync::Arc<crate::robot::mesh::TriMesh>,
    pub pose: crate::geometry::Pose,
    pub color: [f32; 4],
    pub bounds: PlacedShape,
}

/// An arrow (shaft and cone) from `from` to `to`, e.g. a goal pose's approach direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arrow {
    pub from: DVec3,
    pub to: DVec3,
    pub color: [f32; 4],
}

/// A grid of scores drawn on the floor: cell (i, j) covers
/// `x[0] + i·dx .. x[0] + (i+1)·dx` × `y[0] + j·dy ..`, value `values[j·nx + i]`.
/// NaN cells are left transparent. Colours: viridis from `vmin` to `vmax`.
#[derive(Debug, Clone, PartialEq)]
pub struct FloorHeatmap {
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub nx: usize,
    pub ny: usize,
    pub values: Vec<f64>,
    pub vmin: f64,
    pub vmax: f64,
    pub label: String,
    /// Cells where the robot's base collides at every yaw, drawn in [`BLOCKED_COLOR`] so they
    /// differ from cells that reach nothing; empty = none marked.
    pub blocked: Vec<bool>,
}

/// Colour (sRGB, alpha) of heatmap cells where the base cannot stand: a muted red.
pub const BLOCKED_COLOR: [u8; 4] = [190, 80, 80, 210];

impl FloorHeatmap {
    /// Checks sizes, ranges and finiteness; the renderer refuses a heatmap that fails this.
    pub fn validate(&self) -> Result<(), RenderError> {
        let bad = |m: String| Err(RenderError::InvalidDrawList(format!("heatmap: {m}")));
        if self.nx == 0 || self.ny == 0 {
            return bad(format!(
                "nx and ny must be positive (got {}×{})",
                self.nx, self.ny
            ));
        }
        // checked: nx and ny come from files, and their product can overflow.
        if self.nx.checked_mul(self.ny) != Some(self.values.len()) {
            return bad(format!(
                "{} values for a {}×{} grid",
                self.values.len(),
                self.nx,
                self.ny
            ));
        }
        let range_ok = |r: [f64; 2]| r[0].is_finite() && r[1].is_finite() && r[1] > r[0];
        if !range_ok(self.x) || !range_ok(self.y) {
            return bad(format!(
                "x {:?} and y {:?} must be finite with min < max",
                self.x, self.y
            ));
        }
        if !self.vmin.is_finite() || !self.vmax.is_finite() || self.vmax < self.vmin {
            return bad(format!(
                "vmin {} and vmax {} must be finite with vmin <= vmax",
                self.vmin, self.vmax
            ));
        }
        if !self.blocked.is_empty() && self.blocked.len() != self.values.len() {
            return bad(format!(
                "{} blocked flags for {} values",
                self.blocked.len(),
                self.values.len()
            ));
        }
        if self.values.iter().any(|v| v.is_infinite()) {
            return bad("values must be finite or NaN (no data)".into());
        }
        Ok(())
    }

    /// The value mapped to [0, 1] for the colour map (NaN stays NaN).
    pub fn normalized(&self, v: f64) -> f64 {
        let span = self.vmax - self.vmin;
        if span <= 0.0 {
            return if v.is_nan() { f64::NAN } else { 0.5 };
        }
        ((v - self.vmin) / span).clamp(0.0, 1.0)
    }
}

impl DrawList {
    /// Appends one item.
    pub fn push(&mut self, shape: PlacedShape, color: [f32; 4]) {
        self.items.push(DrawItem { shape, color });
    }

    /// Axis-aligned bounds of every item, arrow and the heatmap; `None` for an empty list.
    pub fn bounds(&self) -> Option<Bounds> {
        let mut b = Bounds::EMPTY;
        for item in &self.items {
            b.include_shape(&item.shape);
        }
        for m in &self.meshes {
            b.include_shape(&m.bounds);
        }
        for a in &self.arrows {
            b.include_point(a.from);
            b.include_point(a.to);
        }
        if let Some(h) = &self.floor_heatmap {
            b.include_point(DVec3::new(h.x[0], h.y[0], 0.0));
            b.include_point(DVec3::new(h.x[1], h.y[1], 0.0));
        }
        b.is_valid().then_some(b)
    }

    /// [`DrawList::bounds`] plus the floor rectangle, if any.
    pub fn bounds_with_floor(&self) -> Option<Bounds> {
        let mut b = self.bounds().unwrap_or(Bounds::EMPTY);
        if let Some(f) = &self.floor {
            b.include_point(DVec3::new(f.x[0], f.y[0], 0.0));
            b.include_point(DVec3::new(f.x[1], f.y[1], 0.0));
        }
        b.is_valid().then_some(b)
    }

    /// Rejects non-finite poses, invalid shapes and colours outside [0, 1], naming the item.
    pub fn validate(&self) -> Result<(), RenderError> {
        let color_ok = |c: &[f32; 4]| c.iter().all(|v| v.is_finite() && (0.0..=1.0).contains(v));
        for (i, item) in self.items.iter().enumerate() {
            if !item.shape.pose.is_finite() || !item.shape.shape.is_valid() {
                return Err(RenderError::InvalidDrawList(format!(
                    "item {i}: invalid pose or shape {:?}",
                    item.shape
                )));
            }
            if !color_ok(&item.color) {
                return Err(RenderError::InvalidDrawList(format!(
                    "item {i}: colour {:?} outside [0, 1]",
                    item.color
                )));
            }
        }
        for (i, m) in self.meshes.iter().enumerate() {
            if !m.pose.is_finite() || !color_ok(&m.color) {
                return Err(RenderError::InvalidDrawList(format!(
                    "mesh {i}: non-finite pose or colour outside [0, 1]"
                )));
            }
        }
        for (i, a) in self.arrows.iter().enumerate() {
            if !a.from.is_finite() || !a.to.is_finite() || !color_ok(&a.color) {
                return Err(RenderError::InvalidDrawList(format!(
                    "arrow {i}: non-finite end points or bad colour {a:?}"
                )));
            }
        }
        if let Some(h) = &self.floor_heatmap {
            h.validate()?;
        }
        if let Some(f) = &self.floor {
            let ok = |r: [f64; 2]| r[0].is_finite() && r[1].is_finite() && r[1] > r[0];
            if !ok(f.x) || !ok(f.y) {
                return Err(RenderError::InvalidDrawList(format!(
                    "floor x {:?}, y {:?} must be finite with min < max",
                    f.x, f.y
                )));
            }
        }
        Ok(())
    }
}

/// Errors of the render layer.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No graphics adapter at all (no GPU driver and no software Vulkan).
    #[error(
        "no graphics adapter found ({0}). For headless rendering without a GPU install Mesa's \
software Vulkan driver (lavapipe): `apt-get install mesa-vulkan-drivers libvulkan1` on Debian/Ubuntu \
(scripts/setup.sh does this)"
    )]
    NoAdapter(String),
    #[error("could not create the graphics device on {adapter}: {message}")]
    Device { adapter: String, message: String },
    #[error("invalid image size {width}×{height} (each side must be 1..={max})")]
    InvalidSize { width: u32, height: u32, max: u32 },
    #[error("invalid draw list: {0}")]
    InvalidDrawList(String),
    #[error("GPU error: {0}")]
    Gpu(String),
}

/// sRGB-encoded component → linear light.
pub(crate) fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocked_flags_must_match_the_cells() {
        let mut h = FloorHeatmap {
            x: [0.0, 1.0],
            y: [0.0, 1.0],
            nx: 3,
            ny: 1,
            values: vec![0.0; 3],
            vmin: 0.0,
            vmax: 1.0,
            label: "s".into(),
            blocked: vec![true],
        };
        assert!(h.validate().is_err(), "one flag for three cells");
        h.blocked = vec![true, false, false];
        assert!(h.validate().is_ok());
        h.blocked.clear();
        assert!(h.validate().is_ok(), "no flags: none marked");
    }
}

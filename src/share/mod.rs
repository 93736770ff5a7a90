//! Sharing a placement with people who install nothing: the scene as glTF 2.0 binary
//! ([`gltf`]), tape-measure placement instructions ([`mod@instructions`]) and one self-contained
//! HTML page with the 3D view, the task's table and the instructions ([`page`]).
//!
//! Everything here is built from the core's own geometry (the world's obstacles and person,
//! the robot model's visuals and forward kinematics, the task's goals), never from the
//! renderer's draw list: the export must not need a GPU, and what the page shows must be
//! what the scoring saw.
//!
//! - [`view`]: a result placed in its scene ([`ShareScene`]): the world, each configuration's
//!   link poses, the goals, the motions; it refuses a result from another scene or robot.
//! - [`gltf`]: [`ShareScene`] → GLB (`gltf-json` types), with meshes stored once.
//! - [`mod@instructions`]: each base pose as distances from named edges of the person's bed or
//!   chair, and back (the test of the instructions).
//! - [`page`]: the HTML page (viewer inlined, GLB embedded, every name escaped).

pub mod gltf;
pub mod instructions;
pub mod page;
pub mod view;

pub use gltf::{GlbOptions, write_glb};
pub use instructions::{BaseInstruction, Edge, EdgeMeasure, instructions};
pub use page::{PageInputs, page_html, viewer_script, web_dir};
pub use view::{ShareScene, SharedHeatmap};

/// Sharing failed: the message names the file or field at fault.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct ShareError(pub String);

impl ShareError {
    pub fn new(message: impl Into<String>) -> Self {
        Self(message.into())
    }
}

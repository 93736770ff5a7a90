//! The document an undo step restores: the scene and the person's state used for viewing and
//! runs.

use glam::DVec2;

use crate::world::Scene;

/// What an undo step restores: the scene plus the person's state used for viewing and runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Document {
    pub scene: Scene,
    /// The person's offset on the bed or chair (m), the uncontrollable parameter h of a run.
    pub person_offset: DVec2,
    /// Neck yaw shown in the viewport (rad). With a single free-parameter sample the slider
    /// also sets that sample, so the run uses what is shown.
    pub view_neck_yaw: f64,
}

impl Document {
    pub fn new(scene: Scene) -> Document {
        let view_neck_yaw = scene.free_neck_yaw.first().copied().unwrap_or(0.0);
        let s = scene.default_state();
        Document {
            person_offset: s.person_offset,
            view_neck_yaw,
            scene,
        }
    }

    /// The scene as written to a file: it carries the person's offset when that differs from
    /// what the file gives, so the offset survives a save and an untouched file is written
    /// back unchanged.
    pub fn file_scene(&self) -> Scene {
        let mut scene = self.scene.clone();
        if scene.default_state().person_offset != self.person_offset {
            scene.person.offset = Some([self.person_offset.x, self.person_offset.y]);
        }
        scene
    }
}

//! The world around the robot: scene files, furniture, the person, and collision checking.
//!
//! - [`scene`]: the RON scene format ([`Scene`]), the controllable DoF ([`DofSpec`]) and the
//!   environment state ([`EnvState`]) that turns a scene into geometry; its validation is in
//!   `scene_check`, reading and writing the files in `scene_file`, and the instantiation into a
//!   [`WorldInstance`] in `instance`.
//! - [`furniture`]: the bed (Autobed), the wheelchair with its overlap table, walls, boxes.
//! - [`body`]: body dimensions, the authors' 50th-percentile male and bodies scaled from it
//!   with ANSUR II anthropometry (presets Female5, Female50, Male95, or measurements).
//! - [`person`]: a body as a jointed skeleton of capsules and boxes, lying on the bed (supine
//!   or turned on a bolster) or sitting in the wheelchair, with named [`BodyFrame`]s for goals.
//! - [`room`]: a triangle mesh (a scan, a CAD room) read from OBJ, STL, PLY or glTF and made
//!   solid ([`room::RoomSolid`]: voxels, flood fill from the room's air, distance fields,
//!   exact triangle tests near surfaces), for the `Mesh` object kind.
//! - [`room_gen`]: test rooms: a scene's fixed furniture as a triangle mesh (optionally
//!   subdivided, noisy and holed like a scan) and the scene that reads it.
//! - [`collision`]: [`CollisionWorld`] (environment + person, inflated by a safety margin) and
//!   [`Collider`] (a prebuilt query shape).
//! - [`robot_collision`]: [`RobotCollision`], the robot's links against the world and itself.
//! - [`engine`]: [`Engine`], a robot made ready for queries: IK, FK, Jacobian and collision
//!   in the frames that place it; what TOC, the arm-motion planner and the exporters share.
//!
//! World frame: floor z = 0, metres and radians (the scene file uses degrees where people type
//! angles, and says so in the field name).

pub mod body;
pub mod collision;
pub mod engine;
pub mod furniture;
mod instance;
pub mod person;
pub mod robot_collision;
pub mod room;
mod room_file;
pub mod room_gen;
pub mod scene;
mod scene_check;
mod scene_file;

pub use body::Body;
pub use collision::{Collider, CollisionWorld};
pub use engine::{Engine, EngineError};
pub use furniture::{Category, Obstacle};
pub use person::{BodyFrame, PersonInstance, Posture};
pub use robot_collision::{DEFAULT_PARKED_RIGHT_ARM, RobotCollision};
pub use scene::{
    BodyModel, Control, DofBounds, DofSpec, EnvState, FloorPose, ObjectKind, PersonSpec, Placement,
    PostureOption, RobotPlacement, Room, SCENE_VERSION, Scene, SceneObject, WorldInstance,
};

/// Default safety margin (m) added around the environment and the person for planning.
pub const DEFAULT_MARGIN: f64 = 0.03;

/// A scene file could not be read, parsed or validated.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{file}: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// Malformed RON; line and column are 1-based.
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },
    #[error(
        "{file}: version = {found} is not supported (this build reads version {SCENE_VERSION})"
    )]
    Version { file: String, found: u32 },
    /// A value is out of range or inconsistent; `message` starts with the field's path.
    #[error("{file}: {message}")]
    Invalid { file: String, message: String },
}

/// A scene could not be turned into geometry for a given state.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    #[error("invalid scene: {0}")]
    Scene(#[from] SceneError),
    #[error("environment state: {0}")]
    State(String),
    #[error("robot model: {0}")]
    Robot(String),
}

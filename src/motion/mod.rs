//! Arm motions for a robot placed in a world: what makes an answer executable.
//!
//! - [`edge`]: an arm at a fixed base in one world ([`ArmSpace`]), its states and straight
//!   joint-space edges, checked densely enough that no point of the robot moves more than the
//!   resolution (1 cm) between two checked states (the bound is derived in the module docs).
//! - [`plan`](mod@plan): RRT-Connect between a start set and a goal set (the solutions of the
//!   goal left and every IK solution of the next goal), a straight edge first, then
//!   shortcutting; seeded.
//! - [`sequence`](mod@sequence): a configuration's motion ready → goals → ready, the solutions chosen over
//!   the whole sequence by a lazy layered graph, with a straight Cartesian approach into each goal.
//! - [`trajectory`]: time from each joint's velocity limit and a speed scale, and the motion as
//!   result files carry it ([`ConfigMotion`]).
//!
//! It uses the robot engine ([`crate::world::Engine`]) and the collision world only: tasks,
//! scores and searches are the TOC layer's, which calls it.

pub mod edge;
pub mod plan;
pub mod sequence;
pub mod stroke;
pub mod trajectory;

pub use edge::{ArmSpace, DEFAULT_RESOLUTION, EdgeHit};
pub use plan::{Planned, PlannerParams, Unreached, plan, plan_remembering};
pub use sequence::{Leg, Sequence, SequenceParams, Stop, sequence};
pub use stroke::{MAX_JOINT_STEP, StrokeFollow, StrokeLoss, StrokeScratch};
pub use trajectory::{ConfigMotion, TrajectoryPoint, waypoint_times};

use serde::{Deserialize, Serialize};

/// Settings of the arm motions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MotionParams {
    /// Largest point motion (m) between two checked states.
    pub resolution: f64,
    /// The straight Cartesian approach into each goal (m; 0: none).
    pub approach: f64,
    /// Fraction of each joint's velocity limit.
    pub speed: f64,
    pub planner: PlannerParams,
    pub seed: u64,
}

impl Default for MotionParams {
    fn default() -> Self {
        Self {
            resolution: DEFAULT_RESOLUTION,
            approach: 0.05,
            speed: 0.3,
            planner: PlannerParams::default(),
            seed: 1,
        }
    }
}

impl MotionParams {
    /// Checks the settings a user gives, naming the flag.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.speed > 0.0 && self.speed <= 1.0) {
            return Err(format!(
                "--speed {}: the speed scale must be in (0, 1] (a fraction of each joint's velocity limit)",
                self.speed
            ));
        }
        if !(self.resolution > 0.0 && self.resolution <= 0.1) {
            return Err(format!(
                "--path-resolution {}: must be in (0, 0.1] m",
                self.resolution
            ));
        }
        if !(self.approach >= 0.0 && self.approach <= 0.3) {
            return Err(format!(
                "--approach {}: must be in [0, 0.3] m",
                self.approach
            ));
        }
        Ok(())
    }
}

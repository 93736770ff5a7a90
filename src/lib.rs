//! TOC Studio: task-centric optimization of robot configurations (TOC) for assistive robots.
//!
//! # Layers and data flow
//!
//! ```text
//!  scenes/*.ron ──► world::Scene ──instantiate(EnvState)──► world::WorldInstance
//!                                                          (obstacles, person + body frames)
//!  room meshes (OBJ/STL/PLY/glTF) ──► world::room::RoomSolid (voxels, flood fill, distance
//!      fields, triangles) ── a scene's `Mesh` objects, checked by world::CollisionWorld
//!  assets/tasks/*.ron ──► task::Task (goals relative to body frames; strokes: paths on the body)
//!  assets/robots/<name>/robot.ron ──► robot::Robot (profile, RobotModel from its URDF and
//!      meshes, ArmChain, ArmSolver: PR2 analytic | closed-form 6R | sampled 7R |
//!      translations + 3R wrist | numerical) ──► world::Engine, world::RobotCollision
//!                                  │
//!  toc::Problem (scene + task + h) ─┴─► toc::scoring: per configuration, IK set (of every
//!      sample of a goal's freedom) → JLWKI → collision check in JLWKI order (× clearance
//!      factor with --clearance) → W, F per goal → P_R, P_M, objective; a stroke: its placed
//!      waypoints followed by motion::stroke (W: to the end; F: the worst JLWKI along it)
//!  world::Engine (robot + IK + collision in the frames that place it) ──► motion: edge checks
//!      with a point-travel bound, RRT-Connect with goal sets, a task's motion over layered IK
//!      sets, strokes followed over layers of IK sets ──► toc::paths (path-aware TOC, motions in results)
//!  toc::starts (coarse map in the support's frame → diverse singles, complementary pairs)
//!  toc::search (CMA-ES over 1 or 2 configurations from those starts) ──► toc::OptimizeResult
//!  toc::robust (error models; success under sampled errors, warm-started from TOC)
//!  toc::people (one set for several bodies: reached only if reached for every body)
//!  toc::offline (grid over h, 1-NN)          eval (baselines, Monte-Carlo, paired statistics,
//!                                                  heatmaps, plots, exhaustive grid check,
//!                                                  task survey, layout design)
//!  render (wgpu draw list → PNG)             app (egui editor; runs toc::job in the background)
//! ```
//!
//! Each layer imports only those above it:
//! - [`geometry`]: poses, primitive shapes and mesh hulls shared by everyone; [`colormap`]: viridis and the scene palette;
//!   [`util`]: atomic writes, the shard files of split sweeps, seeds and the outward order.
//! - [`robot`]: robot profiles, URDF model with its meshes, forward kinematics, Jacobians,
//!   the arm of any profile, and its IK: the PR2's analytic solver, closed-form subproblem
//!   solvers (`ik`), the seeded multi-start numerical solver.
//! - [`world`]: scene files, the bed, the wheelchair, the person and its body dimensions
//!   (presets from ANSUR II, measurements), scanned or CAD rooms as solids (`room`, and
//!   `room_gen` for test rooms), collision checking (parry), and the robot engine
//!   ([`world::Engine`]: a robot profile ready for IK, FK and collision queries).
//! - [`motion`]: arm motions on the engine alone (no tasks or scores): edges checked so that no
//!   point moves more than 1 cm between checked states, RRT-Connect with goal sets, a
//!   configuration's motion ready → goals → ready, strokes followed without reconfiguring
//!   (a lazy chain of least joint motion over the waypoints' IK sets), timing from velocity
//!   limits.
//! - [`task`]: task goal poses relative to the person's body frames, each optionally leaving
//!   the tool's roll, its axis within a cone, or its whole orientation free; strokes (lines,
//!   waypoints, arcs in body frames) placed on a person at most 1 cm and 5° apart.
//! - [`toc`]: the paper's formulas, scoring, the search's starts and CMA-ES, robust TOC and the
//!   error models, plans for several bodies, path-aware TOC (`paths`), result files,
//!   offline/online, background jobs.
//! - [`eval`]: baselines, Monte-Carlo robustness, heatmaps, statistics (rank-sum, McNemar,
//!   Wilson), plots, reports, the exhaustive grid that checks the search, the task survey and
//!   the words for unreached goals, and the layout optimiser (`design`: placements, coarse to
//!   fine, shards, cache).
//! - [`share`]: a result for people who install nothing: the scene as glTF binary, tape-measure
//!   placement instructions, one self-contained HTML page (core geometry only, no renderer).
//! - [`render`]: wgpu drawing of a plain draw list, on screen or offscreen to PNG; it never sees
//!   `toc`, `eval` or the GUI.
//! - [`cli`]: the headless commands (and `merge` of sharded sweeps); `app` (feature `gui`): the
//!   desktop editor with live re-scoring and the survey and design windows, the only place egui
//!   lives.
//!
//! The core (robot, world, motion, task, toc, eval) runs without a display or GPU.

#[cfg(feature = "gui")]
pub mod app;
pub mod cli;
pub mod colormap;
pub mod eval;
pub mod geometry;
pub mod motion;
pub mod render;
pub mod robot;
pub mod share;
pub mod task;
pub mod toc;
pub mod util;
pub mod world;

//! TOC Studio: task-centric optimization of robot configurations.
//!
//! Layers (each imports only those above it):
//! - [`geometry`]: poses and primitive shapes shared by everyone.
//! - [`robot`]: URDF model, forward kinematics, Jacobians, analytic and numerical IK.
//! - [`world`]: scene files, bed, wheelchair, person, collision checking.
//! - [`task`]: task goal poses relative to the person's body frames.
//! - [`toc`]: scoring (TC-reachability, TC-manipulability), CMA-ES search, offline/online.
//! - [`eval`]: baselines, Monte-Carlo robustness, heatmaps, statistics, plots, reports.
//! - [`render`]: wgpu drawing of a plain draw list, on screen or offscreen to PNG.
//! - [`cli`]: the headless commands; `app` (feature `gui`): the desktop editor.

pub mod geometry;
pub mod util;
pub mod robot;
pub mod world;
pub mod task;
pub mod toc;
pub mod eval;
pub mod render;
pub mod cli;
#[cfg(feature = "gui")]
pub mod app;

//! The app's window onto the TOC engine: task goals, background optimisation runs and
//! background heatmaps. Everything here runs off the GUI thread and reports over channels
//! that the UI drains with `try_recv` once per frame.
//!
//! This build does not contain the TOC engine yet: the types mirror `toc::search`'s, and
//! starting a run reports that the engine is missing.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::mpsc::Receiver;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::geometry::Pose;
use crate::world::{BodyFrame, Scene};

/// Search settings (the same fields as `toc::SearchParams`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SearchParams {
    pub max_configs: usize,
    pub seed: u64,
    pub population: usize,
    pub max_iter: usize,
    pub max_restarts: usize,
    pub tolfun: f64,
    pub tolx: f64,
}

impl Default for SearchParams {
    fn default() -> Self {
        Self {
            max_configs: 2,
            seed: 1234,
            population: 40,
            max_iter: 1000,
            max_restarts: 2,
            tolfun: 1e-3,
            tolx: 5e-4,
        }
    }
}

/// One configuration of a result (the same fields as `toc::search::ConfigResult`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfigResult {
    pub base: [f64; 3],
    pub torso: f64,
    pub dofs: BTreeMap<String, f64>,
    pub goals_reached: Vec<usize>,
    pub jlwki: Vec<f64>,
    pub arm: Vec<Option<[f64; 7]>>,
}

/// A finished search (the fields of `toc::OptimizeResult` the app shows).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimizeResult {
    pub task: String,
    pub scene: String,
    pub seed: u64,
    pub person_offset: [f64; 2],
    pub configs: Vec<ConfigResult>,
    pub objective: f64,
    pub reachability: f64,
    pub manipulability: f64,
    pub evaluations: u64,
    pub seconds: f64,
}

/// Progress of a search (the same fields as `toc::Progress`).
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    pub stage: String,
    pub stage_index: usize,
    pub stages: usize,
    pub generation: usize,
    pub evaluations: u64,
    pub best_objective: f64,
}

/// The names of the shipped tasks.
pub fn task_names() -> Vec<String> {
    [
        "shaving",
        "feeding",
        "wiping-mouth",
        "cleaning-arms",
        "cleaning-legs",
        "scratch-left-upper-arm",
        "scratch-right-upper-arm",
        "scratch-left-knee",
        "scratch-right-knee",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

/// A task's goals relative to body frames.
pub fn task_goals(_task: &str) -> Result<Vec<(BodyFrame, Pose)>, String> {
    Err(ENGINE_MISSING.into())
}

const ENGINE_MISSING: &str = "the TOC engine is not part of this build";

/// What to optimise.
#[derive(Debug, Clone)]
pub struct RunRequest {
    pub scene: Scene,
    /// The scene file (resolves a relative robot URDF path); None for an unsaved scene.
    pub scene_path: Option<PathBuf>,
    pub task: String,
    pub person_offset: DVec2,
    pub params: SearchParams,
}

/// What a run reports.
#[derive(Debug, Clone)]
pub enum RunEvent {
    Progress(Progress),
    Finished(Result<Box<OptimizeResult>, String>),
}

/// A background optimisation. Dropping it cancels the run.
pub struct RunJob {
    events: Receiver<RunEvent>,
}

impl RunJob {
    /// Starts the run on a background thread; `wake` is called after every event.
    pub fn spawn(
        _request: RunRequest,
        _wake: Box<dyn Fn() + Send + Sync>,
    ) -> Result<RunJob, String> {
        Err(ENGINE_MISSING.into())
    }

    /// Every event that has arrived, without waiting.
    pub fn poll(&mut self) -> Vec<RunEvent> {
        self.events.try_iter().collect()
    }

    pub fn cancel(&self) {}
}

/// What a heatmap covers.
#[derive(Debug, Clone)]
pub struct HeatmapRequest {
    pub scene: Scene,
    pub scene_path: Option<PathBuf>,
    pub task: String,
    pub person_offset: DVec2,
    /// Cell size (m).
    pub resolution: f64,
    pub torso: f64,
    /// Controllable DoF values, in `scene.controllable_dofs()` order and units.
    pub dofs: Vec<f64>,
}

/// A finished heatmap: TOC score per floor cell (`values[j * nx + i]`).
#[derive(Debug, Clone, PartialEq)]
pub struct HeatmapData {
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub nx: usize,
    pub ny: usize,
    pub values: Vec<f64>,
    pub vmin: f64,
    pub vmax: f64,
    pub label: String,
}

pub enum HeatmapEvent {
    /// Rows done, rows in total.
    Progress(usize, usize),
    Finished(Result<HeatmapData, String>),
}

/// A background heatmap computation. Dropping it cancels it.
pub struct HeatmapJob {
    events: Receiver<HeatmapEvent>,
}

impl HeatmapJob {
    pub fn spawn(
        _request: HeatmapRequest,
        _wake: Box<dyn Fn() + Send + Sync>,
    ) -> Result<HeatmapJob, String> {
        Err(ENGINE_MISSING.into())
    }

    pub fn poll(&mut self) -> Vec<HeatmapEvent> {
        self.events.try_iter().collect()
    }

    pub fn cancel(&self) {}
}

/// The result as pretty JSON (what "Export result JSON" writes).
pub fn result_json(result: &OptimizeResult) -> Result<String, String> {
    serde_json::to_string_pretty(result).map_err(|e| e.to_string())
}

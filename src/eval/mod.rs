//! Evaluation: the paper's baselines, Monte-Carlo robustness, heatmaps over base poses,
//! robustness maps, statistics and plots.

pub mod baselines;
pub mod capmap;
pub mod experiment;
pub mod heatmap;
pub mod monte_carlo;
pub mod plots;
pub mod report;
pub mod stats;

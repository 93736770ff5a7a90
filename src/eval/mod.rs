//! Evaluation: the paper's baselines, Monte-Carlo robustness, heatmaps over base poses,
//! robustness maps, statistics and plots, and an exhaustive grid that checks the search.

pub mod baselines;
pub mod capmap;
pub mod design;
pub mod experiment;
pub mod grid;
pub mod heatmap;
pub mod monte_carlo;
pub mod plots;
pub mod reasons;
pub mod report;
pub mod stats;
pub mod survey;

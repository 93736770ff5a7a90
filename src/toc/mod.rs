//! The TOC engine: scoring (TC-reachability, JLWKI TC-manipulability), CMA-ES search over one
//! or two configurations, offline training over the uncontrollable parameters and online
//! 1-NN lookup, robust TOC (success under sampled errors), and background jobs for the app.

pub mod cmaes;
pub mod formulas;
pub mod ik_check;
pub mod job;
pub mod offline;
pub mod paths;
pub mod people;
pub mod result_file;
pub mod robust;
pub mod scoring;
pub mod search;
pub mod starts;

pub use formulas::FormulaParams;
pub use scoring::{Config, ConfigScore, Problem, ScoringParams, SetScore, TocError};
pub use search::{OptimizeResult, Progress, SearchParams, optimize};

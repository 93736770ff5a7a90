//! (in progress)

pub mod cmaes;

//! (in progress)

pub mod plots;
pub mod stats;

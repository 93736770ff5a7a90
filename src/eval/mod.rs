//! (in progress)

pub mod stats;

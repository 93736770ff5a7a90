//! `check`, `bench collision`.

use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Scene file (RON).
    pub scene: PathBuf,
}

pub fn check(_a: &CheckArgs) -> anyhow::Result<()> {
    anyhow::bail!("check: not implemented yet")
}

pub fn bench_collision() -> anyhow::Result<()> {
    anyhow::bail!("bench collision: not implemented yet")
}

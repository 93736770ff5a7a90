//! `fk`, `ik`, `bench ik`.

use std::path::PathBuf;

/// Which robot file and chain to use (default: the shipped PR2 left arm).
#[derive(clap::Args, Debug, Clone)]
pub struct RobotSelect {
    /// Robot URDF file (default: the shipped PR2).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Base link of the chain.
    #[arg(long, default_value = "base_link")]
    pub base: String,
    /// Tip link of the chain.
    #[arg(long, default_value = "l_gripper_tool_frame")]
    pub tip: String,
}

#[derive(clap::Args, Debug)]
pub struct FkArgs {
    #[command(flatten)]
    pub robot: RobotSelect,
}

#[derive(clap::Args, Debug)]
pub struct IkArgs {
    #[command(flatten)]
    pub robot: RobotSelect,
}

pub fn fk(_a: &FkArgs) -> anyhow::Result<()> {
    anyhow::bail!("fk: not implemented yet")
}

pub fn ik(_a: &IkArgs) -> anyhow::Result<()> {
    anyhow::bail!("ik: not implemented yet")
}

pub fn bench_ik(_r: &RobotSelect) -> anyhow::Result<()> {
    anyhow::bail!("bench ik: not implemented yet")
}

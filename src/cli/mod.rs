//! Headless command-line interface: `toc-studio <command>`.
//!
//! Every command prints its result (JSON) on stdout, progress and errors on stderr, and
//! returns a non-zero exit code on error. Each command group lives in its own file.

use clap::{Parser, Subcommand};

pub mod robot_cmds;
pub mod world_cmds;
pub mod toc_cmds;
pub mod eval_cmds;
pub mod render_cmds;

#[derive(Parser, Debug)]
#[command(
    name = "toc-studio",
    version,
    about = "Where should an assistive robot stand? Task-centric optimization of robot configurations (TOC).",
    long_about = "TOC Studio finds one or two robot configurations (PR2 base x, y, yaw and torso height, plus \
the bed's height and head-rest angle) from which the robot's left arm reaches every goal pose of a care \
task without collision, with dexterity to spare.\n\nWith no command, the desktop app opens on \
scenes/bed_wall.ron (when built with the `gui` feature)."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Forward kinematics of the left arm: joint values → tool pose in base_link.
    Fk(robot_cmds::FkArgs),
    /// Inverse kinematics of the left arm: tool pose → every joint solution.
    Ik(robot_cmds::IkArgs),
    /// Benchmarks: `bench ik`, `bench collision`, `bench toc`, `bench render`.
    Bench(BenchArgs),
    /// Validate a scene file and print a summary of its objects, DoF and body frames.
    Check(world_cmds::CheckArgs),
    /// Render a scene (with a result and a heatmap) to a PNG, headless.
    Render(render_cmds::RenderArgs),
}

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// What to measure.
    #[arg(value_enum)]
    pub what: BenchKind,
    #[command(flatten)]
    pub robot: robot_cmds::RobotSelect,
    #[command(flatten)]
    pub render: render_cmds::BenchRenderArgs,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum BenchKind {
    Ik,
    Collision,
    Render,
}

/// Entry point: parses arguments, runs the command, returns the process exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    let result = match cli.command {
        None => run_app(),
        Some(Command::Fk(a)) => robot_cmds::fk(&a),
        Some(Command::Ik(a)) => robot_cmds::ik(&a),
        Some(Command::Check(a)) => world_cmds::check(&a),
        Some(Command::Render(a)) => render_cmds::render_cmd(&a),
        Some(Command::Bench(b)) => match b.what {
            BenchKind::Ik => robot_cmds::bench_ik(&b.robot),
            BenchKind::Collision => world_cmds::bench_collision(&b.robot),
            BenchKind::Render => render_cmds::bench_render(&b.render),
        },
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e:#}");
            1
        }
    }
}

fn run_app() -> anyhow::Result<()> {
    anyhow::bail!("the desktop app is not built yet; run `toc-studio --help` for the commands")
}

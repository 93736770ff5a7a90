//! Headless command-line interface: `toc-studio <command>`.
//!
//! Every command prints its result (JSON) on stdout, progress and errors on stderr, and
//! returns a non-zero exit code on error. Each command group lives in its own file.

use clap::{Parser, Subcommand};

pub mod design_cmds;
pub mod eval_cmds;
pub mod flags;
pub mod fuzz;
pub mod motion_cmds;
pub mod render_cmds;
pub mod robot_cmds;
pub mod room_cmds;
pub mod share_cmds;
pub mod toc_cmds;
/// Why goals are not reached (shared with the app, so it lives in `eval`).
pub use crate::eval::reasons as unreachable;
pub mod world_cmds;

#[derive(Parser, Debug)]
#[command(
    name = "toc-studio",
    version,
    about = "Where should an assistive robot stand? Task-centric optimization of robot configurations (TOC).",
    long_about = "TOC Studio finds one or two robot configurations (base x, y, yaw and torso height, or a \
mounted arm's place and height, plus the bed's height and head-rest angle) from which the robot's arm \
reaches every goal pose of a care task without collision, with dexterity to spare. The robot is the \
PR2 unless a scene's robot.profile or --robot names another: stretch3, panda_base, jaco2_wheelchair \
(their files: scripts/fetch-robots.sh) or any robot.ron.\n\nWith no command, the desktop app opens on \
scenes/bed_wall.ron (when built with the `gui` feature)."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Forward kinematics: joint values → tool pose (the PR2's left arm in base_link, a URDF chain, or a profile's arm with --robot).
    Fk(robot_cmds::FkArgs),
    /// Inverse kinematics: tool pose → every joint solution (the PR2's left arm, a URDF chain, or a profile's arm with --robot).
    Ik(robot_cmds::IkArgs),
    /// Benchmarks: `bench ik`, `bench collision`, `bench toc`, `bench render`, `bench grid`, `bench frames`, `bench fuzz`, `bench live`, `bench paths`, `bench tasks`, `bench rooms`.
    Bench(BenchArgs),
    /// Validate a scene file and print a summary of its objects, DoF and body frames.
    Check(world_cmds::CheckArgs),
    /// Find the best set of one or two robot configurations for a task in a scene.
    Optimize(toc_cmds::OptimizeArgs),
    /// Offline: optimise over a grid of person offsets and save a model for online lookup.
    Train(toc_cmds::TrainArgs),
    /// Online: the configurations of the trained offset nearest the observed one (1-NN).
    Query(toc_cmds::QueryArgs),
    /// List the shipped tasks with their goal counts and body frames.
    Tasks(toc_cmds::TasksArgs),
    /// Why each goal is or is not reached from a configuration: IK solutions, collisions.
    Explain(toc_cmds::ExplainArgs),
    /// Score a grid of base poses (best over yaw): reach fraction and TOC score, JSON and PNG.
    Heatmap(eval_cmds::HeatmapArgs),
    /// Percentage of goals reached as the person moves on a 1 cm grid, per configuration.
    Robustness(eval_cmds::RobustnessArgs),
    /// The paper's evaluation on your scenes: TOC vs baselines under Monte-Carlo error.
    Evaluate(eval_cmds::EvaluateArgs),
    /// One body's plan against a plan for several bodies, scored on each body.
    People(eval_cmds::PeopleArgs),
    /// Every task in one room: configurations, P_R, P_M, success, failing goals and why.
    Survey(eval_cmds::SurveyArgs),
    /// Where should the furniture go? Search the layouts the scene allows for the best room score.
    #[command(long_about = design_cmds::DESIGN_LONG_ABOUT)]
    Design(design_cmds::DesignArgs),
    /// Combine the shard files of a `design` or `train` sweep into what one run writes.
    Merge(design_cmds::MergeArgs),
    /// Two layouts side by side for one task: configurations, scores, success, heatmaps.
    Compare(eval_cmds::CompareArgs),
    /// Write a result for a real robot (`R.json --ros2 DIR`: ROS 2 YAML) or as glTF (`SCENE --result R.json --glb OUT.glb`).
    #[command(long_about = motion_cmds::EXPORT_LONG_ABOUT)]
    Export(motion_cmds::ExportArgs),
    /// One HTML file for people who install nothing: the 3D scene, the task's table, placement instructions (`--pdf`: printed).
    Share(share_cmds::ShareArgs),
    /// Write a scene's fixed furniture as a triangle mesh (OBJ, PLY, GLB), clean or scan-like, and the scene that reads it.
    #[command(long_about = room_cmds::ROOM_MESH_LONG_ABOUT)]
    RoomMesh(room_cmds::RoomMeshArgs),
    /// Render a scene (with a result and a heatmap) to a PNG, headless.
    Render(render_cmds::RenderArgs),
    /// Open the desktop app (the default with no command) on a scene file.
    App(AppArgs),
}

#[derive(clap::Args, Debug)]
pub struct AppArgs {
    /// The scene to open (default: scenes/bed_wall.ron).
    pub scene: Option<std::path::PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// What to measure.
    #[arg(value_enum)]
    pub what: BenchKind,
    #[command(flatten)]
    pub robot: robot_cmds::RobotSelect,
    #[command(flatten)]
    pub toc: toc_cmds::BenchTocArgs,
    #[command(flatten)]
    pub render: render_cmds::BenchRenderArgs,
    #[command(flatten)]
    pub fuzz: fuzz::BenchFuzzArgs,
    #[command(flatten)]
    pub paths: motion_cmds::BenchPathsArgs,
    #[command(flatten)]
    pub rooms: room_cmds::BenchRoomsArgs,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum BenchKind {
    Ik,
    Collision,
    Toc,
    Render,
    /// Exhaustive grid check of the single-configuration optimum (slow: minutes per scene).
    Grid,
    /// Every scene and task turned and moved: the same answer (slow: minutes).
    Frames,
    /// Every loader under generated bad input (`--cases` per loader).
    Fuzz,
    /// What the app does after an edit: re-score, heatmaps, warm re-optimisation.
    Live,
    /// Arm motions: planning time per leg over the shipped results, straight and planner
    /// shares, `optimize --paths` against `optimize`; `--census`: the paper's answers checked.
    Paths,
    /// Goals with freedom: scoring one candidate for a task with a free roll (15° steps) and
    /// with cone goals, against its 6-DoF version.
    Tasks,
    /// Mesh rooms: a 100k- and a 1M-triangle room (load, build, memory, collision-checked
    /// candidates per second against the primitive scene, heatmap, optimize);
    /// `--equivalence`: the shipped scenes with their furniture as a mesh, same answers.
    Rooms,
}

/// Entry point: parses arguments, runs the command, returns the process exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    let result = match cli.command {
        None => run_app(None),
        Some(Command::App(a)) => run_app(a.scene),
        Some(Command::Fk(a)) => robot_cmds::fk(&a),
        Some(Command::Ik(a)) => robot_cmds::ik(&a),
        Some(Command::Check(a)) => world_cmds::check(&a),
        Some(Command::Render(a)) => render_cmds::render_cmd(&a),
        Some(Command::Bench(b)) => match b.what {
            BenchKind::Ik => robot_cmds::bench_ik(&b.robot),
            BenchKind::Collision => world_cmds::bench_collision(&b.robot),
            BenchKind::Toc => toc_cmds::bench_toc(&b.toc),
            BenchKind::Grid => toc_cmds::bench_grid(&b.toc),
            BenchKind::Frames => toc_cmds::bench_frames(&b.toc),
            BenchKind::Render => render_cmds::bench_render(&b.render),
            BenchKind::Fuzz => fuzz::bench_fuzz(&b.fuzz),
            BenchKind::Live => toc_cmds::bench_live(&b.toc),
            BenchKind::Tasks => toc_cmds::bench_tasks(&b.toc),
            BenchKind::Paths => motion_cmds::bench_paths(&b.paths, &b.toc.scenes, &b.toc.tasks),
            BenchKind::Rooms => room_cmds::bench_rooms(&b.rooms),
        },
        Some(Command::Optimize(a)) => toc_cmds::optimize_cmd(&a),
        Some(Command::Export(a)) => motion_cmds::export_cmd(&a),
        Some(Command::Share(a)) => share_cmds::share_cmd(&a),
        Some(Command::Train(a)) => toc_cmds::train_cmd(&a),
        Some(Command::Query(a)) => toc_cmds::query_cmd(&a),
        Some(Command::Tasks(a)) => toc_cmds::tasks_cmd(&a),
        Some(Command::Explain(a)) => toc_cmds::explain_cmd(&a),
        Some(Command::Heatmap(a)) => eval_cmds::heatmap_cmd(&a),
        Some(Command::Robustness(a)) => eval_cmds::robustness_cmd(&a),
        Some(Command::Evaluate(a)) => eval_cmds::evaluate_cmd(&a),
        Some(Command::People(a)) => eval_cmds::people_cmd(&a),
        Some(Command::Survey(a)) => eval_cmds::survey_cmd(&a),
        Some(Command::Compare(a)) => eval_cmds::compare_cmd(&a),
        Some(Command::Design(a)) => design_cmds::design_cmd(&a),
        Some(Command::Merge(a)) => design_cmds::merge_cmd(&a),
        Some(Command::RoomMesh(a)) => room_cmds::room_mesh_cmd(&a),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {}", error_text(&e));
            match e.downcast_ref::<unreachable::Unreachable>() {
                Some(_) => unreachable::Unreachable::EXIT_CODE,
                None => 1,
            }
        }
    }
}

/// The error and its causes joined by ": ", leaving out a cause whose text the message already
/// contains (many errors print their source themselves; it would otherwise appear twice).
pub fn error_text(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !text.contains(&c) {
            text.push_str(": ");
            text.push_str(&c);
        }
    }
    text
}

#[cfg(feature = "gui")]
fn run_app(scene: Option<std::path::PathBuf>) -> anyhow::Result<()> {
    crate::app::run(scene)
}

#[cfg(not(feature = "gui"))]
fn run_app(_scene: Option<std::path::PathBuf>) -> anyhow::Result<()> {
    anyhow::bail!(
        "this toc-studio was built without the desktop app (feature `gui`); rebuild with \
         `cargo build --features gui`, or run `toc-studio --help` for the headless commands"
    )
}

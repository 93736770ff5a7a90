//! Flag groups several commands share, each written once: the task a command works on, the
//! task list of a sweep, and the output folder of a report. (The search budget, scoring,
//! Monte-Carlo and motion groups live beside the code that reads them: `toc_cmds` and
//! `eval_cmds`.)
//!
//! A command that needs another default or a more precise help than the group's says so on its
//! own struct with `#[command(mut_arg("tasks", |a| a.default_value(...)))]` (or `.help(...)`),
//! so the flag's name, parser and meaning stay in one place.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

/// `--task`: the one task a command works on.
#[derive(clap::Args, Debug, Clone)]
pub struct TaskOpt {
    /// Task name (see `toc-studio tasks`) or the path of a task file.
    #[arg(long)]
    pub task: String,
}

impl TaskOpt {
    /// The task name or file, as given.
    pub fn as_str(&self) -> &str {
        &self.task
    }
}

/// `--tasks`: the tasks a sweep runs, "all" or a comma-separated list (default "all"; `design`
/// and `people` default to "shaving,feeding").
#[derive(clap::Args, Debug, Clone)]
pub struct TaskListOpts {
    /// "all" (the nine shipped tasks) or a comma-separated list of task names (see `toc-studio
    /// tasks`) or task files.
    #[arg(long, default_value = "all")]
    pub tasks: String,
}

impl TaskListOpts {
    /// Whether every shipped task was asked for.
    pub fn is_all(&self) -> bool {
        self.tasks == "all"
    }

    /// The task names (or files) in order; empty entries are skipped.
    pub fn names(&self) -> Vec<String> {
        task_list(&self.tasks)
    }
}

/// A task list as `--tasks` reads it: "all" is every shipped task, otherwise the comma-separated
/// names, trimmed, empty ones skipped.
pub fn task_list(spec: &str) -> Vec<String> {
    if spec == "all" {
        crate::task::builtin_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    } else {
        spec.split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect()
    }
}

/// `--out DIR`: the folder a command writes its report, tables and figures into (required). The
/// command's own struct names what it writes there with `mut_arg("out", |a| a.help(...))`.
#[derive(clap::Args, Debug, Clone)]
pub struct OutDir {
    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

impl OutDir {
    /// Creates the folder (and its parents) and returns it.
    pub fn create(&self) -> Result<&Path> {
        std::fs::create_dir_all(&self.out)
            .with_context(|| format!("creating {}", self.out.display()))?;
        Ok(&self.out)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.out
    }

    /// A file in the folder.
    pub fn join(&self, file: impl AsRef<Path>) -> PathBuf {
        self.out.join(file)
    }

    /// The folder, for messages.
    pub fn display(&self) -> std::path::Display<'_> {
        self.out.display()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn task_list_reads_all_and_lists() {
        assert_eq!(task_list("all").len(), crate::task::builtin_names().len());
        assert_eq!(task_list(" shaving, ,feeding,"), ["shaving", "feeding"]);
        assert!(task_list("").is_empty());
    }
}

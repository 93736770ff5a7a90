//! What the autosave keeps: its settings, its bookkeeping and a recovery file found at start-up
//! (`autosave` writes and reads them).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use crate::world::Scene;

/// Autosave settings (off unless the app, or a test, turns them on).
#[derive(Debug, Clone)]
pub struct AutosaveConfig {
    /// How often unsaved changes are written.
    pub interval: Duration,
    /// Where untitled layouts are kept (None: they are not autosaved).
    pub untitled_dir: Option<PathBuf>,
}

impl AutosaveConfig {
    /// The app's settings: every 10 s; untitled scenes in `$XDG_STATE_HOME/toc-studio` (or
    /// `~/.local/state/toc-studio`).
    pub fn standard() -> AutosaveConfig {
        let state = std::env::var_os("XDG_STATE_HOME")
            .map(PathBuf::from)
            .filter(|p| p.is_absolute())
            .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/state")));
        AutosaveConfig {
            interval: Duration::from_secs(10),
            untitled_dir: state.map(|d| d.join("toc-studio")),
        }
    }
}

/// Autosave bookkeeping of the app.
#[derive(Debug, Clone)]
pub struct Autosave {
    pub config: AutosaveConfig,
    pub(crate) last: Instant,
}

/// A recovery file found at start-up, waiting for the user's answer.
#[derive(Debug, Clone)]
pub struct Recovery {
    /// The layout it belongs to.
    pub layout: usize,
    pub file: PathBuf,
    pub scene: Scene,
    pub modified: Option<SystemTime>,
}

/// The recovery file of a scene file: `dir/scene.ron` → `dir/.scene.ron.autosave`.
pub fn autosave_path_for(scene_path: &Path) -> PathBuf {
    let name = scene_path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scene.ron".into());
    let dir = match scene_path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    dir.join(format!(".{name}.autosave"))
}

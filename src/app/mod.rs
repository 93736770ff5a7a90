//! The desktop app (feature `gui`): an eframe window with a 3-D viewport, a scene tree, an
//! inspector, the TOC run panel and results, and A/B layout comparison.
//!
//! - [`state`]: everything the app knows, without UI ([`AppState`]): layouts, undo history,
//!   selection, file operations, background runs; tests drive it directly.
//! - [`studio`]: the UI ([`StudioApp`]), drawn each frame from the state.
//! - [`viewport`] and [`gpu`]: the 3-D view (orbit / pan / zoom, picking, dragging) and its
//!   bridge to egui's wgpu renderer.
//! - [`engine`]: background TOC runs, live re-scoring and heatmaps; [`analysis`]: the room
//!   survey and layout design windows, [`analysis_jobs`]: their background jobs.
//! - [`document`]: what an undo step restores; [`autosave`] and [`recovery`]: recovery files.
//! - [`draw`], [`edits`], [`history`], [`export`]: draw lists, editing helpers, undo, exports.
//!
//! Files of this module import each other without circles (tests/layering.rs): the state holds
//! the documents, jobs and recovery bookkeeping; the windows and the autosave act on the state.

pub mod analysis;
pub mod analysis_jobs;
pub mod autosave;
pub mod document;
pub mod draw;
pub mod edits;
pub mod engine;
pub mod export;
pub mod gpu;
pub mod history;
mod panels;
pub mod recovery;
mod run_panel;
pub mod state;
pub mod studio;
pub mod viewport;

pub use state::{AppState, Document, Layout, Selection};
pub use studio::{Dialogs, NoDialogs, StudioApp};

use std::path::PathBuf;

/// Opens the window on `scene` (None: scenes/bed_wall.ron) and runs until it is closed.
pub fn run(scene: Option<PathBuf>) -> anyhow::Result<()> {
    if let Some(message) = missing_display(|k| std::env::var_os(k)) {
        anyhow::bail!("{message}");
    }
    ensure_runtime_dir();
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("TOC Studio")
            .with_inner_size([1600.0, 1000.0])
            .with_min_inner_size([900.0, 600.0]),
        renderer: eframe::Renderer::Wgpu,
        multisampling: 0,
        depth_buffer: 0,
        ..Default::default()
    };
    eframe::run_native(
        "TOC Studio",
        options,
        Box::new(move |cc| {
            let app = StudioApp::from_creation_context(cc, scene.as_deref());
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| {
        // winit's own text names its source files; say what the user can do instead.
        anyhow::anyhow!(
            "could not open the window ({}); {NO_DISPLAY_HINT}",
            e.to_string().lines().next().unwrap_or_default()
        )
    })
}

/// What to do without a usable display.
const NO_DISPLAY_HINT: &str = "to run the app without a screen use `xvfb-run -a toc-studio`, or use the headless commands (`toc-studio optimize`, `heatmap`, `render`…; see `toc-studio --help`)";

/// On Linux and the BSDs a window needs an X11 or Wayland display; without one, a plain
/// message instead of the windowing library's error. `env` reads a variable (a parameter
/// so tests need not change the process environment).
pub fn missing_display(env: impl Fn(&str) -> Option<std::ffi::OsString>) -> Option<String> {
    if !cfg!(any(
        target_os = "linux",
        target_os = "freebsd",
        target_os = "openbsd",
        target_os = "netbsd",
        target_os = "dragonfly"
    )) {
        return None;
    }
    let set = |k: &str| env(k).is_some_and(|v| !v.is_empty());
    if set("DISPLAY") || set("WAYLAND_DISPLAY") || set("WAYLAND_SOCKET") {
        return None;
    }
    Some(format!(
        "there is no display (neither DISPLAY nor WAYLAND_DISPLAY is set); {NO_DISPLAY_HINT}"
    ))
}

/// Minimal sessions (CI, Xvfb, containers) may lack XDG_RUNTIME_DIR; the graphics and
/// windowing libraries then print errors at start-up. Give them a private directory.
fn ensure_runtime_dir() {
    let valid = std::env::var_os("XDG_RUNTIME_DIR")
        .map(PathBuf::from)
        .is_some_and(|p| p.is_dir());
    if valid {
        return;
    }
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
        let Ok(uid) = std::fs::metadata("/proc/self").map(|m| m.uid()) else {
            return;
        };
        let dir = std::env::temp_dir().join(format!("toc-studio-runtime-{uid}"));
        let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
        let ours = std::fs::metadata(&dir)
            .is_ok_and(|m| m.is_dir() && m.uid() == uid && m.permissions().mode() & 0o077 == 0);
        if ours {
            // SAFETY: called first thing in `run`, before this process starts any thread.
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_display_is_named_with_what_to_do_instead() {
        let none = |_: &str| None;
        let msg = missing_display(none);
        if cfg!(target_os = "linux") {
            let msg = msg.expect("no display on Linux");
            assert!(msg.contains("there is no display"), "{msg}");
            assert!(msg.contains("xvfb-run -a toc-studio"), "{msg}");
        }
        let x11 = |k: &str| (k == "DISPLAY").then(|| std::ffi::OsString::from(":0"));
        assert_eq!(missing_display(x11), None);
        let wayland = |k: &str| (k == "WAYLAND_DISPLAY").then(|| "wayland-0".into());
        assert_eq!(missing_display(wayland), None);
        // An empty DISPLAY is no display.
        let empty = |k: &str| (k == "DISPLAY").then(std::ffi::OsString::new);
        assert_eq!(missing_display(empty).is_some(), cfg!(target_os = "linux"));
    }
}

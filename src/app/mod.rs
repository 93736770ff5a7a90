//! The desktop app (feature `gui`): an eframe window with a 3-D viewport, a scene tree, an
//! inspector, the TOC run panel and results, and A/B layout comparison.
//!
//! - [`state`]: everything the app knows, without UI ([`AppState`]): layouts, undo history,
//!   selection, file operations, background runs; tests drive it directly.
//! - [`studio`]: the UI ([`StudioApp`]), drawn each frame from the state.
//! - [`viewport`] and [`gpu`]: the 3-D view (orbit / pan / zoom, picking, dragging) and its
//!   bridge to egui's wgpu renderer.
//! - [`engine`]: background TOC runs and heatmaps.
//! - [`draw`], [`edits`], [`history`], [`export`]: draw lists, editing helpers, undo, exports.

pub mod draw;
pub mod edits;
pub mod engine;
pub mod export;
pub mod gpu;
pub mod history;
mod panels;
mod run_panel;
pub mod state;
pub mod studio;
pub mod viewport;

pub use state::{AppState, Document, Layout, Selection};
pub use studio::{Dialogs, NoDialogs, StudioApp};

use std::path::PathBuf;

/// Opens the window on `scene` (None: scenes/bed_wall.ron) and runs until it is closed.
pub fn run(scene: Option<PathBuf>) -> anyhow::Result<()> {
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
    .map_err(|e| anyhow::anyhow!("could not open the window: {e}"))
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

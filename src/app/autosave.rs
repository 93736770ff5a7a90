//! Never lose work: while a layout has unsaved changes its scene is written, every so often,
//! to a recovery file next to the scene file (`.<name>.autosave`, atomically: temporary file
//! and rename). A clean save, or discarding the changes, removes it; after a crash it is
//! still there, and the next start on that scene offers to recover it.
//!
//! Untitled layouts are kept in a per-user directory when one is configured.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::document::Document;
pub use super::recovery::{Autosave, AutosaveConfig, Recovery, autosave_path_for};
use super::state::{AppState, Layout};
use crate::world::Scene;

impl AppState {
    /// Turns autosave on and looks for recovery files of the open layouts (a crash earlier).
    pub fn enable_autosave(&mut self, config: AutosaveConfig) {
        self.autosave = Some(Autosave {
            config,
            last: Instant::now(),
        });
        self.recovery = None;
        for i in 0..self.layouts.len() {
            if self.recovery.is_none() {
                self.find_recovery(i);
            }
        }
    }

    /// Where layout `i` is autosaved (None: autosave is off, or it is untitled and untitled
    /// layouts are not kept).
    pub fn autosave_path(&self, i: usize) -> Option<PathBuf> {
        let a = self.autosave.as_ref()?;
        let layout = self.layouts.get(i)?;
        match &layout.path {
            Some(p) => Some(autosave_path_for(p)),
            None => a
                .config
                .untitled_dir
                .as_ref()
                .map(|d| d.join(format!("untitled-{}.ron.autosave", layout.label))),
        }
    }

    fn find_recovery(&mut self, i: usize) {
        let Some(file) = self.autosave_path(i) else {
            return;
        };
        if !file.is_file() {
            return;
        }
        let name = file.display().to_string();
        let text = match std::fs::read_to_string(&file) {
            Ok(t) => t,
            Err(e) => {
                self.warn(format!("Could not read the recovery file {name}: {e}"));
                return;
            }
        };
        match Scene::from_ron_str(&text, &name) {
            Ok(scene) if scene == self.layouts[i].doc.file_scene() => {
                // Nothing that is not in the file already.
                let _ = std::fs::remove_file(&file);
            }
            Ok(scene) => {
                let modified = std::fs::metadata(&file).and_then(|m| m.modified()).ok();
                self.recovery = Some(Recovery {
                    layout: i,
                    file,
                    scene,
                    modified,
                });
            }
            Err(e) => self.warn(format!(
                "The recovery file is damaged and was left in place: {e}"
            )),
        }
    }

    /// Takes the recovered scene into its layout as one undoable edit (the file on disk is
    /// unchanged until saved).
    pub fn recover(&mut self) -> bool {
        let Some(r) = self.recovery.take() else {
            return false;
        };
        let previous = self.active;
        self.set_active(r.layout);
        let doc = Document::new(r.scene);
        let ok = self.edit("Recover unsaved changes", None, |d| *d = doc);
        if ok {
            self.info(format!(
                "Recovered the unsaved changes from {}",
                r.file.display()
            ));
        }
        if previous != r.layout {
            self.set_active(previous);
        }
        ok
    }

    /// Drops the recovery file the user did not want.
    pub fn discard_recovery(&mut self) {
        if let Some(r) = self.recovery.take() {
            let _ = std::fs::remove_file(&r.file);
            self.info("Discarded the recovered changes".into());
        }
    }

    /// Called every frame: writes the layouts with unsaved changes once the interval has
    /// passed, and removes the recovery files of layouts that are clean again.
    pub fn autosave_tick(&mut self) {
        let Some(a) = &self.autosave else {
            return;
        };
        // While recovery is offered, its file must not be overwritten.
        if a.last.elapsed() < a.config.interval || self.recovery.is_some() {
            return;
        }
        self.autosave_now();
    }

    /// Writes every layout with unsaved changes now (atomically); returns how many were
    /// written. Errors go to the status bar, never stop the app.
    pub fn autosave_now(&mut self) -> usize {
        if self.autosave.is_none() {
            return 0;
        }
        let mut written = 0;
        let mut errors = Vec::new();
        for i in 0..self.layouts.len() {
            let Some(file) = self.autosave_path(i) else {
                continue;
            };
            let layout = &self.layouts[i];
            // An untitled layout is never "saved": only its edits are worth keeping.
            let nothing_to_keep =
                !layout.is_dirty() || (layout.path.is_none() && !layout.history.can_undo());
            if nothing_to_keep {
                if layout.autosaved_revision.is_some() {
                    let _ = std::fs::remove_file(&file);
                    self.layouts[i].autosaved_revision = None;
                }
                continue;
            }
            if layout.autosaved_revision == Some(layout.revision) {
                continue;
            }
            match write_scene(&file, &layout.doc) {
                Ok(()) => {
                    written += 1;
                    self.layouts[i].autosaved_revision = Some(self.layouts[i].revision);
                }
                Err(e) => errors.push(format!("Autosave to {} failed: {e}", file.display())),
            }
        }
        if let Some(a) = &mut self.autosave {
            a.last = Instant::now();
        }
        if let Some(e) = errors.pop() {
            self.warn(e);
        }
        written
    }

    /// Removes layout `i`'s recovery file (after a save, or when its changes are discarded).
    pub(crate) fn remove_autosave(&mut self, i: usize) {
        if let Some(file) = self.autosave_path(i) {
            let _ = std::fs::remove_file(file);
        }
        if let Some(l) = self.layouts.get_mut(i) {
            l.autosaved_revision = None;
        }
    }

    /// The user chose to drop every unsaved change (quit without saving).
    pub fn discard_autosaves(&mut self) {
        for i in 0..self.layouts.len() {
            self.remove_autosave(i);
        }
    }
}

fn write_scene(file: &Path, doc: &Document) -> Result<(), String> {
    let mut text = doc
        .file_scene()
        .to_ron_string()
        .map_err(|e| e.to_string())?;
    text.push('\n');
    if let Some(dir) = file.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    }
    crate::util::write_atomic(file, text.as_bytes()).map_err(|e| e.to_string())
}

impl Layout {
    /// True when layout has been autosaved at its current revision.
    pub fn autosaved(&self) -> bool {
        self.autosaved_revision == Some(self.revision)
    }
}

/// "12 s", "5 min", "3 h", "2 days".
pub fn human_age(d: Duration) -> String {
    let s = d.as_secs();
    match s {
        0..120 => format!("{s} s"),
        120..7200 => format!("{} min", s / 60),
        7200..172_800 => format!("{} h", s / 3600),
        _ => format!("{} days", s / 86_400),
    }
}

//! Reading and writing scene files: RON text in, a validated [`Scene`] out, and back (atomically).

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::SceneError;
use super::scene::{SCENE_VERSION, Scene};

impl Scene {
    /// Reads, parses and validates a scene file, and checks that its URDF (if any) exists.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            file: file.clone(),
            source,
        })?;
        let mut scene = Scene::from_ron_str(&text, &file)?;
        scene.resolve_mesh_files(path);
        scene
            .resolve_base_region()
            .map_err(|e| SceneError::Invalid {
                file: file.clone(),
                message: e.to_string(),
            })?;
        // Mesh rooms are read and made solid now, so that their errors name the scene.
        for i in 0..scene.objects.len() {
            if let Some(params) = scene.room_params(i) {
                crate::world::room::load(&params).map_err(|message| SceneError::Invalid {
                    file: file.clone(),
                    message: format!("objects[{i}] \"{}\": {message}", scene.objects[i].name),
                })?;
            }
        }
        if let Some(urdf) = scene.urdf_path(path)
            && !urdf.is_file()
        {
            return Err(SceneError::Invalid {
                file,
                message: format!(
                    "robot.urdf = {:?}: no such file ({} relative to the scene)",
                    scene.robot.urdf.as_deref().unwrap_or_default(),
                    urdf.display()
                ),
            });
        }
        Ok(scene)
    }

    /// Parses and validates scene text; `source_name` names it in error messages.
    pub fn from_ron_str(text: &str, source_name: &str) -> Result<Scene, SceneError> {
        let options = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
        let parse_error = |e: ron::error::SpannedError| SceneError::Parse {
            file: source_name.to_string(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        };
        // Read the version first, so a future file gets a version error, not a field error.
        #[derive(Deserialize)]
        struct VersionOnly {
            version: Option<u32>,
        }
        if let Ok(v) = options.from_str::<VersionOnly>(text) {
            match v.version {
                Some(SCENE_VERSION) => {}
                Some(found) => {
                    return Err(SceneError::Version {
                        file: source_name.to_string(),
                        found,
                    });
                }
                None => {
                    return Err(SceneError::Invalid {
                        file: source_name.to_string(),
                        message: format!("version is missing (write `version: {SCENE_VERSION}`)"),
                    });
                }
            }
        }
        let scene: Scene = options.from_str(text).map_err(parse_error)?;
        scene.validate_as(source_name)?;
        Ok(scene)
    }

    /// The scene as RON text (what [`Scene::save`] writes).
    pub fn to_ron_string(&self) -> Result<String, SceneError> {
        let config = ron::ser::PrettyConfig::new()
            .struct_names(false)
            .depth_limit(3)
            .separate_tuple_members(false)
            .indentor("    ".to_string());
        ron::ser::to_string_pretty(self, config).map_err(|e| SceneError::Invalid {
            file: self.display_name(),
            message: format!("cannot serialise: {e}"),
        })
    }

    /// Validates, then writes atomically: a temporary file in the same directory, fsync, rename.
    pub fn save(&self, path: &Path) -> Result<(), SceneError> {
        let file = path.display().to_string();
        self.validate_as(&file)?;
        let mut text = self.to_ron_string()?;
        text.push('\n');
        let io = |source| SceneError::Io {
            file: file.clone(),
            source,
        };
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let base = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene.ron".to_string());
        let tmp = dir.join(format!(".{base}.tmp{}", std::process::id()));
        let result = (|| {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(text.as_bytes())?;
            f.sync_all()?;
            drop(f);
            std::fs::rename(&tmp, path)?;
            // Make the rename itself durable where the platform allows opening a directory.
            if let Ok(d) = std::fs::File::open(&dir) {
                let _ = d.sync_all();
            }
            Ok(())
        })();
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        result.map_err(io)
    }
}

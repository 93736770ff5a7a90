//! Offline / online TOC (paper, "Framework" and "Approximate Function"): optimise for samples
//! of the uncontrollable parameters h (the person's offset on the bed or chair), save the
//! (h, r) table as a versioned model, and answer online queries by 1-nearest-neighbour.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::scoring::{Problem, TocError};
use super::search::{ConfigResult, SearchParams, optimize};

/// Version of the model file format; bumped on any incompatible change.
pub const MODEL_VERSION: u32 = 1;

/// Where a model came from, so a stale model is recognised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    pub program: String,
    pub program_version: String,
    pub scene: String,
    /// FNV-1a 64 of the scene's canonical serialisation, in hex.
    pub scene_hash: String,
    pub task: String,
    pub seed: u64,
    pub search: SearchParams,
}

/// One trained sample: the offset h, the discrete layout, and the configurations optimised
/// for them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelEntry {
    pub offset: [f64; 2],
    /// Pose variant of each uncontrollable object (see `Scene::uncontrollable_objects`).
    #[serde(default)]
    pub layout: Vec<usize>,
    pub configs: Vec<ConfigResult>,
    pub objective: f64,
    pub reachability: f64,
    pub manipulability: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TocModel {
    pub version: u32,
    pub provenance: Provenance,
    pub entries: Vec<ModelEntry>,
}

#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: line {line}, column {column}: {message}")]
    Parse {
        path: String,
        line: usize,
        column: usize,
        message: String,
    },
    #[error(
        "{path}: model version {found} is not supported (this program reads version {MODEL_VERSION}); train it again"
    )]
    Version { path: String, found: u32 },
    #[error("{path}: the model has no entries")]
    Empty { path: String },
    /// Valid JSON of another kind (a result, a heatmap…): `what` says which, when known.
    #[error("{path}: not a trained model ({what}); write one with `toc-studio train`")]
    NotAModel { path: String, what: String },
    /// Parsed, but a value is unusable (e.g. a non-finite offset).
    #[error("{path}: {message}")]
    Invalid { path: String, message: String },
}

/// FNV-1a 64-bit: a stable content hash without a dependency.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Hash of a scene's canonical serialisation.
pub fn scene_hash(problem: &Problem) -> String {
    let text = ron::to_string(&problem.scene).unwrap_or_default();
    format!("{:016x}", fnv1a64(text.as_bytes()))
}

/// Optimises every offset in every discrete layout of the scene (in parallel) and builds the
/// model. `progress(done, total)` is called as samples finish.
pub fn train(
    problem: &Problem,
    offsets: &[DVec2],
    search: &SearchParams,
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<TocModel, TocError> {
    Ok(train_shard(problem, offsets, search, (1, 1), cancel, progress)?.0)
}

/// [`train`] on shard `k` of `n` of its samples (sample `i` when `i mod n = k−1`): the model
/// with only those entries, their indices in the whole sample list, and that list's length.
/// Every sample is optimised on its own, so the entries are the ones the whole run makes.
pub fn train_shard(
    problem: &Problem,
    offsets: &[DVec2],
    search: &SearchParams,
    (k, n): (usize, usize),
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(TocModel, Vec<usize>, usize), TocError> {
    if offsets.is_empty() {
        return Err(TocError::Invalid(
            "training needs at least one offset".into(),
        ));
    }
    let done = std::sync::atomic::AtomicUsize::new(0);
    let samples: Vec<(DVec2, Vec<usize>)> = problem
        .layouts()
        .into_iter()
        .flat_map(|l| offsets.iter().map(move |&h| (h, l.clone())))
        .collect();
    let total = samples.len();
    let indices: Vec<usize> = (0..total)
        .filter(|i| i % n.max(1) == k.max(1) - 1)
        .collect();
    let samples: Vec<(DVec2, Vec<usize>)> = indices.iter().map(|&i| samples[i].clone()).collect();
    let entries: Result<Vec<ModelEntry>, TocError> = samples
        .par_iter()
        .map(|(h, layout)| {
            let p = problem
                .with_person(*h, problem.params.margin)?
                .with_layout(layout)?;
            let r = optimize(&p, search, cancel, &mut |_| {})?;
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(n, samples.len());
            Ok(ModelEntry {
                offset: [h.x, h.y],
                layout: layout.clone(),
                configs: r.configs,
                objective: r.objective,
                reachability: r.reachability,
                manipulability: r.manipulability,
            })
        })
        .collect();
    let model = TocModel {
        version: MODEL_VERSION,
        provenance: Provenance {
            program: env!("CARGO_PKG_NAME").into(),
            program_version: env!("CARGO_PKG_VERSION").into(),
            scene: problem.scene.name.clone(),
            scene_hash: scene_hash(problem),
            task: problem.task.name.clone(),
            seed: search.seed,
            search: search.clone(),
        },
        entries: entries?,
    };
    Ok((model, indices, total))
}

impl TocModel {
    /// The entry whose offset is nearest to the observed ĥ (1-NN, Euclidean) in the nominal
    /// layout.
    pub fn query(&self, observed: DVec2) -> Option<&ModelEntry> {
        self.query_in(observed, &[])
    }

    /// 1-NN over the offset among the entries of one discrete layout (missing entries = 0).
    pub fn query_in(&self, observed: DVec2, layout: &[usize]) -> Option<&ModelEntry> {
        let same = |e: &&ModelEntry| {
            let n = e.layout.len().max(layout.len());
            (0..n).all(|i| {
                e.layout.get(i).copied().unwrap_or(0) == layout.get(i).copied().unwrap_or(0)
            })
        };
        self.entries.iter().filter(same).min_by(|a, b| {
            let da = DVec2::from_array(a.offset).distance_squared(observed);
            let db = DVec2::from_array(b.offset).distance_squared(observed);
            da.total_cmp(&db)
        })
    }

    /// Writes the model as JSON via a temporary file and a rename.
    pub fn save(&self, path: &Path) -> Result<(), ModelError> {
        let text = serde_json::to_string_pretty(self).map_err(|e| ModelError::Io {
            path: path.display().to_string(),
            source: std::io::Error::other(e),
        })?;
        crate::util::write_atomic(path, text.as_bytes()).map_err(|source| ModelError::Io {
            path: path.display().to_string(),
            source,
        })
    }

    pub fn load(path: &Path) -> Result<TocModel, ModelError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
            path: p.clone(),
            source,
        })?;
        TocModel::from_json_str(&text, &p)
    }

    /// Parses and checks model JSON; `p` names the source in errors.
    pub fn from_json_str(text: &str, p: &str) -> Result<TocModel, ModelError> {
        let p = p.to_string();
        // Check the version before the shape, so an old file gets the helpful message.
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| ModelError::Parse {
                path: p.clone(),
                line: e.line(),
                column: e.column(),
                message: e.to_string(),
            })?;
        let has = |k: &str| value.get(k).is_some();
        if !(has("version") && has("provenance") && has("entries")) {
            let what = if has("configs") && has("by_cardinality") {
                "it is a result written by `optimize`"
            } else if has("values") && has("nx") && has("ny") {
                "it is a heatmap written by `heatmap`"
            } else if value.is_object() {
                "it lacks the fields version, provenance and entries"
            } else {
                "it is not a JSON object"
            };
            return Err(ModelError::NotAModel {
                path: p,
                what: what.to_string(),
            });
        }
        let found = value.get("version").and_then(|v| v.as_u64());
        if found != Some(MODEL_VERSION as u64) {
            return match found.and_then(|f| u32::try_from(f).ok()) {
                Some(found) => Err(ModelError::Version { path: p, found }),
                None => Err(ModelError::Invalid {
                    path: p,
                    message: format!("version = {} is not a version number", value["version"]),
                }),
            };
        }
        let model: TocModel = serde_json::from_str(text).map_err(|e| ModelError::Parse {
            path: p.clone(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        if model.entries.is_empty() {
            return Err(ModelError::Empty { path: p });
        }
        for (i, e) in model.entries.iter().enumerate() {
            let finite = e.offset.iter().all(|v| v.is_finite())
                && [e.objective, e.reachability, e.manipulability]
                    .iter()
                    .all(|v| v.is_finite())
                && e.configs.iter().all(|c| {
                    c.base.iter().all(|v| v.is_finite())
                        && c.torso.is_finite()
                        && c.dofs.values().all(|v| v.is_finite())
                });
            if !finite {
                return Err(ModelError::Invalid {
                    path: p,
                    message: format!("entries[{i}]: every number must be finite"),
                });
            }
        }
        Ok(model)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(x: f64, y: f64, obj: f64) -> ModelEntry {
        ModelEntry {
            offset: [x, y],
            layout: vec![],
            configs: vec![],
            objective: obj,
            reachability: 1.0,
            manipulability: 0.0,
        }
    }

    fn model() -> TocModel {
        TocModel {
            version: MODEL_VERSION,
            provenance: Provenance {
                program: "toc-studio".into(),
                program_version: "0".into(),
                scene: "s".into(),
                scene_hash: "0".into(),
                task: "t".into(),
                seed: 1,
                search: SearchParams::default(),
            },
            entries: vec![
                entry(0.0, 0.0, 1.0),
                entry(0.1, 0.0, 2.0),
                entry(0.0, 0.1, 3.0),
            ],
        }
    }

    #[test]
    fn query_returns_nearest_offset() {
        let m = model();
        assert_eq!(m.query(DVec2::new(0.07, 0.01)).unwrap().objective, 2.0);
        assert_eq!(m.query(DVec2::new(0.01, 0.08)).unwrap().objective, 3.0);
        assert_eq!(m.query(DVec2::new(-1.0, -1.0)).unwrap().objective, 1.0);
        // Discrete layouts are matched exactly, offsets by nearest neighbour.
        let mut m = m;
        m.entries.push(ModelEntry {
            layout: vec![1],
            ..entry(0.0, 0.0, 4.0)
        });
        assert_eq!(
            m.query_in(DVec2::new(0.09, 0.0), &[1]).unwrap().objective,
            4.0
        );
        assert_eq!(
            m.query_in(DVec2::new(0.09, 0.0), &[0]).unwrap().objective,
            2.0
        );
        assert!(m.query_in(DVec2::ZERO, &[2]).is_none());
    }

    #[test]
    fn save_load_round_trip_and_version_check() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.json");
        let m = model();
        m.save(&path).unwrap();
        assert_eq!(TocModel::load(&path).unwrap(), m);
        let text = std::fs::read_to_string(&path)
            .unwrap()
            .replace("\"version\": 1", "\"version\": 7");
        std::fs::write(&path, text).unwrap();
        let e = TocModel::load(&path).unwrap_err().to_string();
        assert!(e.contains("version 7"), "{e}");
        std::fs::write(&path, "{ \"version\": 1, ").unwrap();
        assert!(matches!(
            TocModel::load(&path),
            Err(ModelError::Parse { .. })
        ));
    }

    #[test]
    fn a_result_or_other_json_is_not_a_trained_model() {
        let result = r#"{"task":"shaving","scene":"s","seed":1,"person_offset":[0.0,0.0],
            "configs":[],"objective":0.0,"reachability":0.0,"manipulability":0.0,
            "evaluations":0,"seconds":0.0,"by_cardinality":[]}"#;
        let e = TocModel::from_json_str(result, "r.json")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("r.json: not a trained model (it is a result written by `optimize`)"),
            "{e}"
        );
        assert!(!e.contains("version"), "{e}");
        let e = TocModel::from_json_str("[1, 2]", "x.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("x.json: not a trained model"), "{e}");
        let mut m = serde_json::to_value(model()).unwrap();
        m["version"] = serde_json::json!(-1);
        let e = TocModel::from_json_str(&m.to_string(), "m.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.json: version = -1"), "{e}");
    }

    #[test]
    fn fnv_known_values() {
        assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
    }
}

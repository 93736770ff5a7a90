//! Capability map (Zacharias et al.), the baselines' representation of reach: 3-D points on a
//! grid around the arm, each scored by the fraction of evenly spread tool orientations with an
//! IK solution, ignoring the environment. Built offline in the arm's mounting frame
//! (torso_lift_link), so one map serves every torso height; cached in a versioned binary file.

use std::io::Read;
use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};
use rayon::prelude::*;

use crate::geometry::Pose;
use crate::world::Engine;

const MAGIC: &[u8; 8] = b"TOCCMAP\0";
/// Version of the binary format.
pub const CAPMAP_VERSION: u32 = 1;

/// How to build a map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CapMapSpec {
    /// Grid spacing (m).
    pub resolution: f64,
    /// Number of approach directions (Fibonacci sphere); each is used with `rolls` roll angles.
    pub directions: usize,
    pub rolls: usize,
    /// IK free-joint step used while building (existence only, so coarser than scoring).
    pub ik_step: f64,
}

impl Default for CapMapSpec {
    fn default() -> Self {
        Self {
            resolution: 0.05,
            directions: 24,
            rolls: 3,
            ik_step: 0.1,
        }
    }
}

/// A built map: scores on a regular grid in torso_lift_link coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct CapMap {
    pub spec: CapMapSpec,
    /// Centre of cell (0, 0, 0).
    pub origin: DVec3,
    pub dims: [usize; 3],
    /// Fraction of orientations reachable, x fastest then y then z.
    pub scores: Vec<f32>,
}

/// Evenly spread tool orientations: approach (tool x) along Fibonacci-sphere directions, each
/// with `rolls` rotations about the approach axis.
pub fn orientations(directions: usize, rolls: usize) -> Vec<DQuat> {
    let mut out = Vec::with_capacity(directions * rolls);
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    for i in 0..directions {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / directions as f64;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = golden * i as f64;
        let dir = DVec3::new(r * phi.cos(), r * phi.sin(), z);
        let align = DQuat::from_rotation_arc(DVec3::X, dir);
        for k in 0..rolls {
            let roll = std::f64::consts::TAU * k as f64 / rolls as f64;
            out.push(align * DQuat::from_rotation_x(roll));
        }
    }
    out
}

impl CapMap {
    /// Builds the map in parallel over the grid's z-slices.
    pub fn build(
        engine: &Engine,
        spec: CapMapSpec,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> CapMap {
        let (lo, hi) = engine.reach_box();
        let dims = [0, 1, 2].map(|a| ((hi[a] - lo[a]) / spec.resolution).round() as usize + 1);
        let rots = orientations(spec.directions, spec.rolls);
        // Torso frame → base_link at torso 0: the IK takes targets in base_link.
        let torso = engine.torso_pose(0.0, 0.0, 0.0, 0.0);
        let base_link = engine.base_link_pose(0.0, 0.0, 0.0);
        let torso_in_base = base_link.inverse().mul_pose(&torso);
        let done = std::sync::atomic::AtomicUsize::new(0);
        let slices: Vec<Vec<f32>> = (0..dims[2])
            .into_par_iter()
            .map(|k| {
                let mut sols = Vec::new();
                let mut out = Vec::with_capacity(dims[0] * dims[1]);
                for j in 0..dims[1] {
                    for i in 0..dims[0] {
                        let p = lo + DVec3::new(i as f64, j as f64, k as f64) * spec.resolution;
                        let mut hit = 0usize;
                        for r in &rots {
                            let target = torso_in_base.mul_pose(&Pose::new(p, *r));
                            engine.solve(&target, 0.0, spec.ik_step, &mut sols);
                            hit += usize::from(!sols.is_empty());
                        }
                        out.push(hit as f32 / rots.len() as f32);
                    }
                }
                progress(
                    done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1,
                    dims[2],
                );
                out
            })
            .collect();
        CapMap {
            spec,
            origin: lo,
            dims,
            scores: slices.into_iter().flatten().collect(),
        }
    }

    /// Score of the grid point nearest `p` (torso_lift_link coordinates); 0 outside the grid.
    pub fn score_at(&self, p: DVec3) -> f64 {
        let rel = (p - self.origin) / self.spec.resolution;
        let idx = [rel.x, rel.y, rel.z].map(|v| v.round());
        if idx
            .iter()
            .zip(self.dims)
            .any(|(v, d)| *v < 0.0 || *v >= d as f64)
        {
            return 0.0;
        }
        let [i, j, k] = idx.map(|v| v as usize);
        self.scores[(k * self.dims[1] + j) * self.dims[0] + i] as f64
    }

    /// The file name a map with this spec is cached under.
    pub fn cache_file(dir: &Path, spec: &CapMapSpec, robot_key: &str) -> PathBuf {
        dir.join(format!(
            "capmap-v{CAPMAP_VERSION}-{robot_key}-{:.0}mm-{}x{}-step{:.0}mrad.bin",
            spec.resolution * 1000.0,
            spec.directions,
            spec.rolls,
            spec.ik_step * 1000.0
        ))
    }

    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(64 + 4 * self.scores.len());
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&CAPMAP_VERSION.to_le_bytes());
        for v in [
            self.spec.resolution,
            self.spec.ik_step,
            self.origin.x,
            self.origin.y,
            self.origin.z,
        ] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        for v in [
            self.spec.directions,
            self.spec.rolls,
            self.dims[0],
            self.dims[1],
            self.dims[2],
        ] {
            b.extend_from_slice(&(v as u64).to_le_bytes());
        }
        for s in &self.scores {
            b.extend_from_slice(&s.to_le_bytes());
        }
        b
    }

    pub fn from_bytes(bytes: &[u8], source: &str) -> Result<CapMap, String> {
        let mut r = bytes;
        let mut magic = [0u8; 8];
        r.read_exact(&mut magic)
            .map_err(|_| format!("{source}: too short"))?;
        if &magic != MAGIC {
            return Err(format!("{source}: not a capability map file"));
        }
        let mut u4 = [0u8; 4];
        r.read_exact(&mut u4)
            .map_err(|_| format!("{source}: too short"))?;
        let version = u32::from_le_bytes(u4);
        if version != CAPMAP_VERSION {
            return Err(format!(
                "{source}: capability map version {version}, expected {CAPMAP_VERSION}"
            ));
        }
        let mut f = [0f64; 5];
        let mut u = [0u64; 5];
        let mut b8 = [0u8; 8];
        for v in f.iter_mut() {
            r.read_exact(&mut b8)
                .map_err(|_| format!("{source}: truncated header"))?;
            *v = f64::from_le_bytes(b8);
        }
        for v in u.iter_mut() {
            r.read_exact(&mut b8)
                .map_err(|_| format!("{source}: truncated header"))?;
            *v = u64::from_le_bytes(b8);
        }
        let dims = [u[2] as usize, u[3] as usize, u[4] as usize];
        let n = dims
            .iter()
            .try_fold(1usize, |a, d| a.checked_mul(*d))
            .ok_or_else(|| format!("{source}: bad dimensions"))?;
        if r.len() != 4 * n {
            return Err(format!(
                "{source}: expected {n} scores, found {} bytes",
                r.len()
            ));
        }
        let scores = r
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        Ok(CapMap {
            spec: CapMapSpec {
                resolution: f[0],
                ik_step: f[1],
                directions: u[0] as usize,
                rolls: u[1] as usize,
            },
            origin: DVec3::new(f[2], f[3], f[4]),
            dims,
            scores,
        })
    }

    /// Loads the cached map for `spec`, or builds and caches it.
    pub fn load_or_build(
        engine: &Engine,
        spec: CapMapSpec,
        cache_dir: &Path,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<CapMap, String> {
        // The PR2 keeps its key; another robot's map is keyed by its whole profile and the
        // kinematics (joint names, origins, limits) of its model.
        let id = if engine.robot_name() == "pr2" {
            engine.robot.name.clone()
        } else {
            format!("{:?}|{:?}", engine.spec.profile, engine.robot.joints)
        };
        let key = format!("{:08x}", crate::toc::offline::fnv1a64(id.as_bytes()) as u32);
        let path = CapMap::cache_file(cache_dir, &spec, &key);
        if let Ok(bytes) = std::fs::read(&path)
            && let Ok(map) = CapMap::from_bytes(&bytes, &path.display().to_string())
            && map.spec == spec
        {
            return Ok(map);
        }
        let map = CapMap::build(engine, spec, progress);
        std::fs::create_dir_all(cache_dir).map_err(|e| format!("{}: {e}", cache_dir.display()))?;
        crate::util::write_atomic(&path, &map.to_bytes())
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(map)
    }
}

/// The default cache directory: $XDG_CACHE_HOME/toc-studio, else ~/.cache/toc-studio, else
/// ./.toc-cache.
pub fn default_cache_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(d).join("toc-studio");
    }
    if let Some(h) = std::env::var_os("HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(h).join(".cache").join("toc-studio");
    }
    PathBuf::from(".toc-cache")
}

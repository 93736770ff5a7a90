//! Small helpers shared by every layer.

use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` through a temporary file in the same directory, flushed to disk
/// and renamed over the target, so a crash never leaves a truncated file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| std::io::Error::other("the path names no file"))?
        .to_string_lossy();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Parses `K/N` (1 ≤ K ≤ N): shard K of a work list split N ways.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--shard '{s}': write K/N with 1 ≤ K ≤ N, e.g. 2/4");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let k: usize = k.trim().parse().map_err(|_| bad())?;
    let n: usize = n.trim().parse().map_err(|_| bad())?;
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// File name of shard K of N in a sweep's output folder.
pub fn shard_file_name(k: usize, n: usize) -> String {
    format!("shard-{k}-of-{n}.json")
}

/// One shard's output: what command made it, its part of the work list, and a header that
/// every shard of the sweep must share (the settings), checked by `merge`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ShardFile<H, I> {
    /// Always [`SHARD_FORMAT`].
    pub format: String,
    pub command: String,
    pub shard: usize,
    pub of: usize,
    /// Items in the whole work list.
    pub total: usize,
    pub header: H,
    pub items: Vec<I>,
}

/// The `format` tag of shard files.
pub const SHARD_FORMAT: &str = "toc-studio shard 1";

/// Mixes a seed with an index (splitmix64), so every run, stage or query has its own stream.
pub fn mix_seed(seed: u64, index: u64) -> u64 {
    let mut z = seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The indices `0..n` from `h` outward: h, h + 1, h − 1, h + 2, h − 2, ... (each once; `h` is
/// clamped into the range). For trying first what worked last time, then its neighbours.
pub fn outward(h: usize, n: usize) -> impl Iterator<Item = usize> {
    let h = h.min(n.saturating_sub(1));
    (0..n).flat_map(move |d| {
        let up = (h + d < n).then_some(h + d);
        let down = (d > 0 && d <= h).then(|| h - d);
        up.into_iter().chain(down)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outward_visits_every_index_once_from_the_hint() {
        assert_eq!(outward(2, 5).collect::<Vec<_>>(), [2, 3, 1, 4, 0]);
        assert_eq!(outward(0, 3).collect::<Vec<_>>(), [0, 1, 2]);
        assert_eq!(outward(9, 3).collect::<Vec<_>>(), [2, 1, 0]);
        assert_eq!(outward(0, 0).count(), 0);
    }

    #[test]
    fn shard_specs_parse_or_explain() {
        assert_eq!(parse_shard("2/4"), Ok((2, 4)));
        assert_eq!(parse_shard(" 1 / 1 "), Ok((1, 1)));
        for bad in ["0/4", "5/4", "4", "a/b", "1/0", ""] {
            assert!(parse_shard(bad).unwrap_err().contains("K/N"), "{bad}");
        }
    }

    #[test]
    fn atomic_write_replaces_content_and_leaves_no_temp() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        assert!(write_atomic(&dir.path().join("missing/x.txt"), b"x").is_err());
    }
}

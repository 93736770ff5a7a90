//! A sharded `design` sweep through a real single-node Slurm (scripts/slurm/test-sweep.sh:
//! installs slurm-wlm and munge if missing, starts the daemons, submits a 4-shard array, merges,
//! compares with the single run byte for byte, stops what it started). Needs root (apt, the
//! daemons) or a Slurm already up; CI sets REQUIRE_SLURM=1 so it never skips there.

use std::process::Command;

#[test]
fn a_four_shard_slurm_sweep_merges_to_the_single_run() {
    let root = Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false);
    let slurm_up = Command::new("sinfo")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !root && !slurm_up {
        assert!(
            std::env::var("REQUIRE_SLURM").is_err(),
            "REQUIRE_SLURM is set, but this is not root and no Slurm answers"
        );
        eprintln!("skipped: needs root (to install and start Slurm) or a running Slurm");
        return;
    }
    let o = Command::new("scripts/slurm/test-sweep.sh")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("TOC_STUDIO", env!("CARGO_BIN_EXE_toc-studio"))
        .env(
            "TEST_SWEEP_COMMAND",
            "design scenes/bed_away_from_wall.ron --tasks scratch-left-knee",
        )
        .env(
            "SWEEP_ARGS",
            "--finalists 2 --trials 10 --population 12 --max-iter 40 --max-restarts 0 --no-pictures",
        )
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    eprintln!("{err}");
    assert!(o.status.success(), "the Slurm sweep test failed:\n{err}");
    assert!(err.contains("PASS"), "{err}");
}

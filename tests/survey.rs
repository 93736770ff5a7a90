//! `survey`: every task of a room in one table, with the goals that fail and why.

#[test]
fn the_survey_lists_every_task_and_says_why_goals_fail() {
    let dir = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_toc-studio"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "survey",
            "scenes/wheelchair.ron",
            "--tasks",
            "feeding,cleaning-legs",
            "--trials",
            "10",
            "--max-iter",
            "80",
            "--no-pictures",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.path().join("survey.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    assert!(lines[0].starts_with("task,configs,reachability"));
    // Feeding reaches every goal; the overlap table keeps the thighs out of reach.
    assert!(lines[1].starts_with("feeding,1,1.0000"), "{}", lines[1]);
    assert!(lines[1].ends_with(",\"\""), "{}", lines[1]);
    assert!(lines[2].starts_with("cleaning-legs,"), "{}", lines[2]);
    assert!(lines[2].contains("goal "), "{}", lines[2]);
    let md = std::fs::read_to_string(dir.path().join("survey.md")).unwrap();
    assert!(md.contains("| feeding |") && md.contains("| cleaning-legs |"));
    for name in ["result__feeding.json", "result__cleaning-legs.json"] {
        assert!(dir.path().join(name).is_file(), "{name}");
    }
}

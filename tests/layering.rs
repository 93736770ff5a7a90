//! The layering rules, checked on the source: the core never imports the renderer, the GUI
//! or a GPU crate; the renderer never imports the search, the evaluation or the GUI.

use std::path::Path;

fn sources(dir: &str) -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src").join(dir);
    let mut out = Vec::new();
    let mut stack = vec![root];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push((
                    p.display().to_string(),
                    std::fs::read_to_string(&p).unwrap(),
                ));
            }
        }
    }
    assert!(!out.is_empty(), "no sources under src/{dir}");
    out
}

fn forbid(dir: &str, words: &[&str]) {
    for (path, text) in sources(dir) {
        for (i, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for w in words {
                assert!(
                    !code.contains(w),
                    "{path}:{}: `{w}` is not allowed in src/{dir}: {line}",
                    i + 1
                );
            }
        }
    }
}

#[test]
fn the_core_runs_without_renderer_gui_or_gpu() {
    for dir in ["robot", "world", "motion", "task", "toc", "eval"] {
        forbid(
            dir,
            &[
                "crate::render",
                "crate::app",
                "crate::cli",
                "egui",
                "eframe",
                "wgpu",
            ],
        );
    }
}

#[test]
fn lower_layers_do_not_import_higher_ones() {
    forbid(
        "robot",
        &["crate::world", "crate::task", "crate::toc", "crate::eval"],
    );
    forbid(
        "world",
        &["crate::motion", "crate::task", "crate::toc", "crate::eval"],
    );
    // The arm-motion planner stands on the robot engine alone: no tasks, scores or searches.
    forbid("motion", &["crate::task", "crate::toc", "crate::eval"]);
    forbid("task", &["crate::toc", "crate::eval"]);
    forbid("toc", &["crate::eval"]);
}

#[test]
fn the_renderer_sees_only_plain_data() {
    forbid(
        "render",
        &[
            "crate::toc",
            "crate::eval",
            "crate::app",
            "crate::cli",
            "egui",
            "eframe",
        ],
    );
}

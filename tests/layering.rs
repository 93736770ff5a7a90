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
    for dir in ["robot", "world", "motion", "task", "toc", "eval", "share"] {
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
    // Sharing stands on the whole core (it shows a result with its evaluation), nothing
    // above it: the GUI calls it, not the other way round.
    forbid("eval", &["crate::share"]);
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

/// The files of each module (`src/<module>/*.rs`, `mod.rs` aside, tests aside) and which of
/// them each one names: `super::file`, `crate::<module>::file`, or an item the module's `mod.rs` re-exports
/// from a file (`pub use file::{Item, ...}`), named as `super::Item` or `super::{Item, ...}`.
fn file_graph(dir: &str) -> Vec<(String, Vec<String>)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src").join(dir);
    let files: Vec<String> = std::fs::read_dir(&root)
        .unwrap_or_else(|e| panic!("{}: {e}", root.display()))
        .filter_map(|e| {
            let p = e.ok()?.path();
            let stem = p.file_stem()?.to_str()?.to_string();
            (p.extension().is_some_and(|x| x == "rs") && stem != "mod").then_some(stem)
        })
        .collect();
    // Items mod.rs re-exports, by the file they come from.
    let mut reexported: Vec<(String, String)> = Vec::new();
    if let Ok(m) = std::fs::read_to_string(root.join("mod.rs")) {
        for stmt in m.split(';') {
            let stmt = stmt.trim();
            let Some(rest) = stmt.strip_prefix("pub use ") else {
                continue;
            };
            let Some((file, items)) = rest.split_once("::") else {
                continue;
            };
            if !files.iter().any(|f| f == file) {
                continue;
            }
            for item in items.trim_matches(|c| c == '{' || c == '}').split(',') {
                let item = item.trim().rsplit(" as ").next().unwrap_or("").trim();
                if !item.is_empty() && item != "self" {
                    reexported.push((item.to_string(), file.to_string()));
                }
            }
        }
    }
    let word = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    files
        .iter()
        .map(|f| {
            let text = std::fs::read_to_string(root.join(format!("{f}.rs"))).unwrap();
            // A file's own tests may use any sibling.
            let text = text.split("#[cfg(test)]").next().unwrap_or("");
            let mut names = Vec::new();
            for line in text.lines() {
                let code = line.split("//").next().unwrap_or("");
                for prefix in [
                    "super::".to_string(),
                    format!("crate::{}::", dir.replace('/', "::")),
                ] {
                    for (i, _) in code.match_indices(&prefix) {
                        let after = &code[i + prefix.len()..];
                        if let Some(group) = after.strip_prefix('{') {
                            let group = group.split('}').next().unwrap_or("");
                            names.extend(group.split(',').map(|g| word(g.trim())));
                        } else {
                            names.push(word(after));
                        }
                    }
                }
            }
            let mut deps: Vec<String> = names
                .iter()
                .filter_map(|n| {
                    if files.contains(n) {
                        Some(n.clone())
                    } else {
                        reexported
                            .iter()
                            .find(|(item, _)| item == n)
                            .map(|(_, file)| file.clone())
                    }
                })
                .filter(|d| d != f)
                .collect();
            deps.sort();
            deps.dedup();
            (f.clone(), deps)
        })
        .collect()
}

/// A circle in a file graph, if any (depth-first search).
fn find_cycle(graph: &[(String, Vec<String>)]) -> Option<Vec<String>> {
    fn visit(
        g: &[(String, Vec<String>)],
        node: &str,
        stack: &mut Vec<String>,
        done: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = stack.iter().position(|s| s == node) {
            let mut c = stack[i..].to_vec();
            c.push(node.to_string());
            return Some(c);
        }
        if done.iter().any(|d| d == node) {
            return None;
        }
        stack.push(node.to_string());
        let deps = g.iter().find(|(f, _)| f == node).map(|(_, d)| d.clone());
        for d in deps.unwrap_or_default() {
            if let Some(c) = visit(g, &d, stack, done) {
                return Some(c);
            }
        }
        stack.pop();
        done.push(node.to_string());
        None
    }
    let mut done = Vec::new();
    for (f, _) in graph {
        if let Some(c) = visit(graph, f, &mut Vec::new(), &mut done) {
            return Some(c);
        }
    }
    None
}

#[test]
fn no_module_has_a_circle_between_its_files() {
    for dir in [
        "robot",
        "robot/ik",
        "world",
        "motion",
        "task",
        "toc",
        "eval",
        "eval/plots",
        "render",
        "share",
        "cli",
        "app",
    ] {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src").join(dir);
        if !root.is_dir() {
            continue;
        }
        let g = file_graph(dir);
        if let Some(c) = find_cycle(&g) {
            panic!(
                "src/{dir}: the files import each other in a circle: {}",
                c.join(" → ")
            );
        }
    }
}

#[test]
fn the_circle_check_finds_a_planted_circle() {
    let g = vec![
        ("a".to_string(), vec!["b".to_string()]),
        ("b".to_string(), vec!["c".to_string()]),
        ("c".to_string(), vec!["a".to_string()]),
        ("d".to_string(), vec!["a".to_string()]),
    ];
    assert_eq!(
        find_cycle(&g).map(|c| c.len()),
        Some(4),
        "{:?}",
        find_cycle(&g)
    );
    let acyclic = vec![
        ("a".to_string(), vec!["b".to_string()]),
        ("b".to_string(), vec![]),
    ];
    assert_eq!(find_cycle(&acyclic), None);
}

//! Turning evaluation results into pictures a person can look at: floor outlines of the
//! scene, heatmap and robustness panels, success-rate bar charts, and the Markdown report.

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;

use super::baselines::Method;
use super::experiment::{EvalRow, MethodSummary};
use super::heatmap::Heatmap;
use super::monte_carlo::RobustnessMap;
use super::plots::{self, BarChart, HeatmapPlot, Marker, Outline, PlotError};
use crate::geometry::{PlacedShape, Shape};
use crate::toc::search::ConfigResult;
use crate::world::{Category, WorldInstance};

/// Floor footprint corners of a shape (its 3-D corners or rim points, projected on z = 0).
fn footprint_points(p: &PlacedShape, out: &mut Vec<(f64, f64)>) {
    let mut push = |v: DVec3| {
        let w = p.pose.transform_point(v);
        out.push((w.x, w.y));
    };
    match p.shape {
        Shape::Cuboid { half_extents: h }
        | Shape::Hull {
            half_extents: h, ..
        } => {
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        push(DVec3::new(sx * h.x, sy * h.y, sz * h.z));
                    }
                }
            }
        }
        Shape::Sphere { radius: r } => {
            for k in 0..12 {
                let a = k as f64 * std::f64::consts::TAU / 12.0;
                push(DVec3::new(r * a.cos(), r * a.sin(), 0.0));
            }
        }
        Shape::Cylinder {
            radius: r,
            half_height: h,
        }
        | Shape::Capsule {
            radius: r,
            half_height: h,
        } => {
            for z in [-h, h] {
                for k in 0..12 {
                    let a = k as f64 * std::f64::consts::TAU / 12.0;
                    push(DVec3::new(r * a.cos(), r * a.sin(), z));
                }
            }
        }
    }
}

/// Convex hull (Andrew's monotone chain), counter-clockwise.
pub fn convex_hull(mut pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut lower: Vec<(f64, f64)> = Vec::new();
    for &p in &pts {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0.0 {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<(f64, f64)> = Vec::new();
    for &p in pts.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0.0 {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// One outline per obstacle and one for the person: what a floor plan shows.
pub fn floor_outlines(world: &WorldInstance) -> Vec<Outline> {
    let mut out = Vec::new();
    for o in &world.obstacles {
        let mut pts = Vec::new();
        for p in &o.parts {
            footprint_points(p, &mut pts);
        }
        let color = match o.category {
            Category::Wall => [250, 250, 250],
            Category::Bed => [255, 255, 255],
            Category::Wheelchair => [255, 255, 255],
            Category::Furniture | Category::Room => [255, 200, 140],
        };
        // A mesh room has no parts: a floor plan of a scan is not one outline.
        if pts.len() < 2 {
            continue;
        }
        out.push(Outline {
            points: convex_hull(pts),
            label: Some(o.name.clone()),
            color,
        });
    }
    let mut pts = Vec::new();
    for (_, p) in &world.person.parts {
        footprint_points(p, &mut pts);
    }
    if !pts.is_empty() {
        out.push(Outline {
            points: convex_hull(pts),
            label: Some("person".into()),
            color: [255, 120, 120],
        });
    }
    out
}

/// Markers for a result's configurations.
pub fn config_markers(configs: &[ConfigResult]) -> Vec<Marker> {
    configs
        .iter()
        .enumerate()
        .map(|(i, c)| Marker {
            x: c.base[0],
            y: c.base[1],
            yaw: c.base[2],
            label: format!("config {}", i + 1),
        })
        .collect()
}

/// The paper's Fig. 3 for a heatmap: reach fraction (left) and TOC score (right).
/// Cells where the base collides become NaN, drawn apart from cells that reach nothing.
pub fn blocked_as_nan(values: &[f64], blocked: &[bool]) -> Vec<f64> {
    values
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            if blocked.get(i).copied().unwrap_or(false) {
                f64::NAN
            } else {
                v
            }
        })
        .collect()
}

fn heatmap_panels(h: &Heatmap) -> [(String, Vec<f64>, f64, f64, String); 2] {
    [
        (
            format!(
                "{} · {}: goals with a collision-free IK solution",
                h.scene, h.task
            ),
            blocked_as_nan(&h.reach, &h.blocked),
            0.0,
            1.0,
            "fraction of goals".into(),
        ),
        (
            format!("{} · {}: TOC score", h.scene, h.task),
            blocked_as_nan(&h.values, &h.blocked),
            h.vmin,
            h.vmax,
            "TOC score (≥ 1: all goals)".into(),
        ),
    ]
}

/// Writes the two-panel heatmap PNG.
pub fn heatmap_png(
    path: &Path,
    h: &Heatmap,
    outlines: &[Outline],
    markers: &[Marker],
    size: (u32, u32),
) -> Result<(), PlotError> {
    let panels = heatmap_panels(h);
    let plots: Vec<HeatmapPlot> = panels
        .iter()
        .map(|(title, values, vmin, vmax, label)| HeatmapPlot {
            title: title.clone(),
            x_range: h.x,
            y_range: h.y,
            nx: h.nx,
            ny: h.ny,
            values,
            vmin: *vmin,
            vmax: *vmax,
            colorbar_label: label.clone(),
            nan_label: "base collides",
            outlines: outlines.to_vec(),
            markers: markers.to_vec(),
        })
        .collect();
    plots::grid_panels_png(path, &plots, size)
}

/// Robustness panels (paper Figs. 10–12): each configuration, then the set combined.
pub fn robustness_png(
    path: &Path,
    title: &str,
    m: &RobustnessMap,
    size: (u32, u32),
) -> Result<(), PlotError> {
    let mut grids: Vec<(String, &[f64])> = m
        .per_config
        .iter()
        .enumerate()
        .map(|(i, g)| (format!("{title}: config {}", i + 1), g.as_slice()))
        .collect();
    if m.per_config.len() > 1 {
        grids.push((format!("{title}: combined"), m.combined.as_slice()));
    }
    let half = m.step / 2.0;
    let plots: Vec<HeatmapPlot> = grids
        .iter()
        .map(|(t, values)| HeatmapPlot {
            title: t.clone(),
            x_range: [m.dx[0] - half, m.dx[1] + half],
            y_range: [m.dy[0] - half, m.dy[1] + half],
            nx: m.nx,
            ny: m.ny,
            values,
            vmin: 0.0,
            vmax: 100.0,
            colorbar_label: "% goals reached".into(),
            nan_label: "no data",
            outlines: vec![],
            markers: vec![Marker {
                x: 0.0,
                y: 0.0,
                yaw: 0.0,
                label: "nominal".into(),
            }],
        })
        .collect();
    plots::grid_panels_png(path, &plots, size)
}

/// Success-rate bar chart of one scene: a group per task, a bar per method.
pub fn success_chart(
    path: &Path,
    scene: &str,
    rows: &[EvalRow],
    size: (u32, u32),
) -> Result<(), PlotError> {
    let mut tasks: Vec<String> = Vec::new();
    let mut methods: Vec<Method> = Vec::new();
    for r in rows.iter().filter(|r| r.scene == scene) {
        if !tasks.contains(&r.task) {
            tasks.push(r.task.clone());
        }
        if !methods.contains(&r.method) {
            methods.push(r.method);
        }
    }
    methods.sort();
    let find = |t: &str, m: Method| {
        rows.iter()
            .find(|r| r.scene == scene && r.task == t && r.method == m)
    };
    let chart = BarChart {
        title: format!("{scene}: success rate over Monte-Carlo trials"),
        y_label: "success rate".into(),
        groups: tasks.clone(),
        series: methods.iter().map(|m| m.to_string()).collect(),
        values: tasks
            .iter()
            .map(|t| {
                methods
                    .iter()
                    .map(|&m| find(t, m).map_or(0.0, |r| r.success_rate))
                    .collect()
            })
            .collect(),
        errors: tasks
            .iter()
            .map(|t| {
                methods
                    .iter()
                    .map(|&m| find(t, m).map_or(0.0, |r| r.success_std))
                    .collect()
            })
            .collect(),
        significant: tasks
            .iter()
            .map(|t| {
                methods
                    .iter()
                    .map(|&m| {
                        find(t, m)
                            .and_then(|r| r.p_paired)
                            .is_some_and(|p| p < 0.01)
                    })
                    .collect()
            })
            .collect(),
        significance_note: Some("* p < 0.01 vs TOC (McNemar, paired trials)".into()),
    };
    plots::bar_chart_png(path, &chart, size)
}

/// Figures the report links to, relative to the report's folder.
#[derive(Debug, Default, Clone)]
pub struct ReportFigures {
    pub charts: Vec<(String, String)>,
    pub heatmaps: Vec<(String, String)>,
    pub robustness: Vec<(String, String)>,
    pub score_vs_accuracy: Option<(String, String)>,
}

/// The Markdown report: summary, the per-task table, and the figures.
pub fn markdown(
    rows: &[EvalRow],
    summary: &[MethodSummary],
    figures: &ReportFigures,
    notes: &[String],
    error_model: &str,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# TOC evaluation report\n");
    let _ = writeln!(s, "Error model: {error_model}.\n");
    let _ = writeln!(
        s,
        "## Overall\n\n| method | mean success rate | task/scene pairs | p vs TOC (rank-sum, all trials) |\n|---|---|---|---|"
    );
    for m in summary {
        let _ = writeln!(
            s,
            "| {} | {:.1} % | {} | {} |",
            m.method,
            100.0 * m.mean_success_rate,
            m.pairs,
            m.p_value.map_or("–".into(), |p| format!("{p:.2e}"))
        );
    }
    let _ = writeln!(
        s,
        "\n## By scene and task\n\n| scene | task | method | configs | objective | P_R | P_M | success | 95 % CI | p vs TOC (rank-sum) | p vs TOC (paired) | vs robust TOC (paired p, ± trials) |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    let p = |v: Option<f64>| v.map_or("–".into(), |p| format!("{p:.2e}"));
    for r in rows {
        let sig = r.p_paired.is_some_and(|p| p < 0.01);
        let rate = format!("{:.1} %", 100.0 * r.success_rate);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.4} | {:.3} | {:.3} | {} | {:.1}–{:.1} % | {} | {} | {} |",
            r.scene,
            r.task,
            r.method,
            r.configs,
            r.objective,
            r.reachability,
            r.manipulability,
            if sig { format!("**{rate}**") } else { rate },
            100.0 * r.ci.0,
            100.0 * r.ci.1,
            p(r.p_value),
            p(r.p_paired),
            r.vs_robust
                .map_or("–".into(), |(pv, d)| format!("{pv:.2e}, {d:+}"))
        );
    }
    let _ = writeln!(
        s,
        "\nBold: significantly different from TOC on the same trials (McNemar, p < 0.01). \
         The rank-sum p is the paper's unpaired test. Per-trial outcomes: trials.csv."
    );
    let section = |s: &mut String, title: &str, figs: &[(String, String)]| {
        if figs.is_empty() {
            return;
        }
        let _ = writeln!(s, "\n## {title}\n");
        for (caption, file) in figs {
            let _ = writeln!(s, "**{caption}**\n\n![{caption}]({file})\n");
        }
    };
    section(&mut s, "Success rates (paper Figs. 7–8)", &figures.charts);
    section(
        &mut s,
        "Heatmaps over base poses (paper Fig. 3)",
        &figures.heatmaps,
    );
    section(
        &mut s,
        "Robustness to the person's position (paper Figs. 10–12)",
        &figures.robustness,
    );
    if let Some(f) = &figures.score_vs_accuracy {
        section(
            &mut s,
            "TOC score vs accuracy (paper Fig. 9)",
            std::slice::from_ref(f),
        );
    }
    if !notes.is_empty() {
        let _ = writeln!(s, "\n## Notes\n");
        for n in notes {
            let _ = writeln!(s, "- {n}");
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocked_cells_are_drawn_apart_from_cells_that_reach_nothing() {
        let v = blocked_as_nan(&[0.0, 0.0, 0.5], &[true, false, false]);
        assert!(v[0].is_nan(), "a collided cell is 'base collides'");
        assert_eq!(
            v[1], 0.0,
            "a free cell reaching nothing keeps the colour map's 0"
        );
        assert_eq!(v[2], 0.5);
    }

    #[test]
    fn hull_of_a_square_with_inner_points() {
        let h = convex_hull(vec![
            (0.0, 0.0),
            (1.0, 0.0),
            (1.0, 1.0),
            (0.0, 1.0),
            (0.5, 0.5),
            (0.2, 0.7),
        ]);
        assert_eq!(h.len(), 4);
        let area: f64 = (0..h.len())
            .map(|i| {
                let (a, b) = (h[i], h[(i + 1) % h.len()]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum::<f64>()
            / 2.0;
        assert!(
            (area - 1.0).abs() < 1e-12,
            "counter-clockwise unit square, got {area}"
        );
    }
}

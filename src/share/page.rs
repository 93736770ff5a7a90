//! One self-contained HTML page: the 3D model (the GLB embedded as base64 and handed to the
//! inlined `@google/model-viewer` as a Blob URL, because Chromium blocks a neighbouring file
//! from `file://`), the task's table, the heatmap, the placement instructions and a print
//! stylesheet that makes it one A4 sheet. Every name from a scene or result is escaped: a
//! scene file is data, not markup.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use base64::Engine as _;

use super::ShareError;
use super::instructions::BaseInstruction;
use super::view::ShareScene;

/// The npm package that draws the model, and the version the lock file pins.
pub const VIEWER_PACKAGE: &str = "@google/model-viewer";
pub const VIEWER_VERSION: &str = "4.4.0";
/// The script inside the package: the UMD build, a classic script (it works from `file://`,
/// where module scripts of a page are subject to CORS).
pub const VIEWER_FILE: &str = "node_modules/@google/model-viewer/dist/model-viewer-umd.min.js";
/// What installs the web components.
pub const INSTALL_COMMAND: &str = "scripts/fetch-web.sh";

/// Where the web components are installed: `$TOC_STUDIO_WEB_DIR`, else
/// `$XDG_CACHE_HOME/toc-studio/web`, else `~/.cache/toc-studio/web` (the same rule as
/// `scripts/fetch-web.sh`).
pub fn web_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("TOC_STUDIO_WEB_DIR").filter(|d| !d.is_empty()) {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(d).join("toc-studio").join("web");
    }
    match std::env::var_os("HOME").filter(|d| !d.is_empty()) {
        Some(h) => PathBuf::from(h)
            .join(".cache")
            .join("toc-studio")
            .join("web"),
        None => PathBuf::from(".cache").join("toc-studio").join("web"),
    }
}

/// The viewer's script from the web folder, made safe to inline in a `<script>` element.
pub fn viewer_script(dir: &Path) -> Result<String, ShareError> {
    let path = dir.join(VIEWER_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        ShareError::new(format!(
            "the 3D viewer ({VIEWER_PACKAGE} {VIEWER_VERSION}) is not installed: {}: {e}; \
             install it with `{INSTALL_COMMAND}` (or `scripts/setup.sh`), or set \
             TOC_STUDIO_WEB_DIR to a folder that has {VIEWER_FILE}",
            path.display()
        ))
    })?;
    Ok(inline_script(&text))
}

/// A script's text that cannot end its `<script>` element early: every `</script` becomes
/// `<\/script` (the same string to JavaScript).
pub fn inline_script(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let lower = text.to_ascii_lowercase();
    let mut last = 0;
    for (i, _) in lower.match_indices("</script") {
        out.push_str(&text[last..i]);
        out.push_str("<\\/");
        last = i + 2;
    }
    out.push_str(&text[last..]);
    out
}

/// Text for HTML element content and quoted attribute values.
pub fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// One row of the task's table.
#[derive(Debug, Clone, PartialEq)]
pub struct TableRow {
    /// 0-based.
    pub config: usize,
    pub base: [f64; 3],
    pub torso: f64,
    pub goals_reached: Vec<usize>,
}

/// What the page shows beside the scene.
#[derive(Debug, Clone)]
pub struct PageInputs<'a> {
    pub scene: &'a ShareScene,
    /// The result file's name as the page mentions it.
    pub result_name: String,
    pub reachability: f64,
    pub manipulability: f64,
    pub objective: f64,
    /// Monte-Carlo success: rate, Wilson 95 % interval, trials.
    pub success: Option<(f64, (f64, f64), usize)>,
    /// One line per goal not reached, and why.
    pub unreached: Vec<String>,
    pub glb: &'a [u8],
    /// The heatmap picture (PNG).
    pub heatmap_png: Option<Vec<u8>>,
    /// A still picture of the scene for print (PNG).
    pub picture_png: Option<Vec<u8>>,
    pub instructions: &'a [BaseInstruction],
    /// The viewer's script (from [`viewer_script`]).
    pub viewer_js: &'a str,
}

const STYLE: &str = r#"
:root { font-family: system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; color: #1d1f24; }
body { margin: 0 auto; max-width: 1100px; padding: 16px; line-height: 1.4; }
h1 { font-size: 1.5rem; margin: 0 0 4px; }
h2 { font-size: 1.1rem; margin: 18px 0 6px; }
.sub { color: #555; margin: 0 0 12px; }
model-viewer { width: 100%; height: 520px; background: #eef1f5; border-radius: 6px; display: block; }
.controls { margin: 6px 0; }
.controls button { font: inherit; margin-right: 6px; padding: 4px 10px; }
table { border-collapse: collapse; width: 100%; font-variant-numeric: tabular-nums; }
th, td { border: 1px solid #ccd; padding: 4px 6px; text-align: left; vertical-align: top; }
th { background: #f0f2f6; }
ol.steps li { margin-bottom: 6px; }
.pictures { display: flex; gap: 12px; flex-wrap: wrap; }
.pictures figure { margin: 0; flex: 1 1 320px; }
.pictures img { max-width: 100%; border: 1px solid #ccd; }
figcaption { font-size: 0.85rem; color: #555; }
.print-only { display: none; }
footer { margin-top: 16px; font-size: 0.8rem; color: #666; }
@media print {
  @page { size: A4; margin: 10mm; }
  body { max-width: none; padding: 0; font-size: 9pt; line-height: 1.25; }
  h1 { font-size: 13pt; } h2 { font-size: 10.5pt; margin: 8px 0 3px; }
  model-viewer, .controls, .screen-only { display: none !important; }
  .print-only { display: block; }
  .pictures { flex-wrap: nowrap; }
  .pictures img { max-height: 62mm; }
  th, td { padding: 2px 4px; }
  table, ol.steps, figure { break-inside: avoid; }
}
"#;

/// The light the 3D view is lit by: a small sky-over-floor panorama (Radiance RGBE,
/// equirectangular, 64 × 32) with a brighter patch where a window would be. The viewer's
/// default lighting renders a room and filters it on the GPU, which in software WebGL (a
/// machine without a GPU) takes seconds before the first picture; this small image takes a
/// fraction of that. (The viewer reads it as HDR only when the URL ends in `.hdr`, hence the
/// fragment; an 8-bit PNG would go through its gain-map decoder and light nothing.)
fn environment_hdr() -> Vec<u8> {
    let (w, h) = (64usize, 32usize);
    let mut out = format!("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n").into_bytes();
    let rgbe = |v: [f64; 3]| -> [u8; 4] {
        let m = v[0].max(v[1]).max(v[2]);
        if m < 1e-30 {
            return [0; 4];
        }
        // m = f · 2^e with f in [0.5, 1).
        let e = m.log2().floor() as i32 + 1;
        let scale = 256.0 / 2f64.powi(e);
        [
            (v[0] * scale).min(255.0) as u8,
            (v[1] * scale).min(255.0) as u8,
            (v[2] * scale).min(255.0) as u8,
            (e + 128).clamp(0, 255) as u8,
        ]
    };
    let (wa, we) = (0.8f64, 0.75f64);
    for y in 0..h {
        for x in 0..w {
            let azimuth = (x as f64 + 0.5) / w as f64 * std::f64::consts::TAU;
            let elevation =
                std::f64::consts::FRAC_PI_2 - (y as f64 + 0.5) / h as f64 * std::f64::consts::PI;
            let sky = if elevation > 0.0 {
                0.75 + 0.6 * elevation.sin()
            } else {
                0.4 + 0.15 * (1.0 + elevation.sin())
            };
            let d = (elevation.sin() * we.sin()
                + elevation.cos() * we.cos() * (azimuth - wa).cos())
            .clamp(-1.0, 1.0)
            .acos();
            let v = sky + 1.2 * (-(d / 0.45).powi(2)).exp();
            out.extend_from_slice(&rgbe([v * 0.98, v * 0.97, v * 0.94]));
        }
    }
    out
}

/// Where the 3D view first looks (glTF's Y-up frame) and from how far: the furniture (walls
/// aside, they may run far beyond it), the person and the robots, framed by a 30° view.
fn camera_focus(s: &ShareScene) -> ([f64; 3], f64) {
    use glam::DVec3;
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    let mut add = |p: DVec3, r: f64| {
        lo = lo.min(p - DVec3::splat(r));
        hi = hi.max(p + DVec3::splat(r));
    };
    for o in &s.world.obstacles {
        if o.category == crate::world::Category::Wall {
            continue;
        }
        for part in &o.parts {
            add(part.pose.translation, part.shape.bounding_radius());
        }
    }
    for (_, part) in &s.world.person.parts {
        add(part.pose.translation, part.shape.bounding_radius());
    }
    for c in &s.configs {
        add(c.root.translation + DVec3::Z * 0.6, 0.6);
    }
    if !lo.x.is_finite() {
        return ([0.0, 0.5, 0.0], 5.0);
    }
    let c = 0.5 * (lo + hi);
    let r = (0.5 * (hi - lo).length()).max(0.5);
    ([c.x, c.z, -c.y], 0.95 * r / 15f64.to_radians().sin())
}

/// Seconds and metres as the page prints them.
fn m(v: f64) -> String {
    format!("{v:.3}")
}

/// The whole page.
pub fn page_html(p: &PageInputs<'_>) -> String {
    let s = p.scene;
    let b64 = base64::engine::general_purpose::STANDARD;
    let mut h = String::with_capacity(p.viewer_js.len() + p.glb.len() * 4 / 3 + 65536);
    let title = format!(
        "Where the robot stands for {} — {}",
        if s.task_title.is_empty() {
            &s.task
        } else {
            &s.task_title
        },
        s.scene_name
    );
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; script-src 'unsafe-inline' 'unsafe-eval'; style-src 'unsafe-inline'; img-src data: blob:; connect-src data: blob:; worker-src blob:\">\n\
         <title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body data-scene=\"{}\" data-task=\"{}\" data-robot=\"{}\">\n",
        esc(&title),
        esc(&s.scene_name),
        esc(&s.task),
        esc(s.robot.name())
    );
    let _ = writeln!(h, "<h1>{}</h1>", esc(&title));
    let _ = writeln!(
        h,
        "<p class=\"sub\">Robot: <b>{}</b> · task <b>{}</b> · scene <b>{}</b> · result <code>{}</code> · {} configuration(s), {} goals.</p>",
        esc(s.robot.name()),
        esc(&s.task),
        esc(&s.scene_name),
        esc(&p.result_name),
        s.configs.len(),
        s.goals.len()
    );
    // The 3D view.
    let (target, radius) = camera_focus(s);
    let _ = writeln!(
        h,
        "<model-viewer id=\"viewer\" camera-controls interaction-prompt=\"none\" \
         shadow-intensity=\"0\" exposure=\"1\" field-of-view=\"30deg\" \
         min-camera-orbit=\"auto auto 0.3m\" camera-target=\"{:.3}m {:.3}m {:.3}m\" \
         camera-orbit=\"40deg 60deg {:.2}m\" environment-image=\"data:image/vnd.radiance;base64,{}#.hdr\" \
         alt=\"{} in 3D\"></model-viewer>",
        target[0],
        target[1],
        target[2],
        radius,
        b64.encode(environment_hdr()),
        esc(&title)
    );
    h.push_str("<div class=\"controls screen-only\">Drag to turn, scroll or pinch to zoom. ");
    for mo in &s.motions {
        let _ = write!(
            h,
            "<button type=\"button\" data-animation=\"configuration {n} motion\">Play configuration {n}'s motion</button>",
            n = mo.config + 1
        );
    }
    h.push_str("</div>\n");
    // Placement instructions.
    h.push_str("<h2>Where to put the robot</h2>\n<ol class=\"steps\">\n");
    if s.configs.is_empty() {
        h.push_str("<li>This result has no configuration: the robot is not placed.</li>\n");
    }
    for ins in p.instructions {
        let _ = writeln!(
            h,
            "<li data-config=\"{}\"><b>Configuration {}.</b> {}</li>",
            ins.config + 1,
            ins.config + 1,
            esc(&ins.text())
        );
    }
    h.push_str("</ol>\n");
    // The task's table.
    h.push_str("<h2>The task</h2>\n<table id=\"summary\">\n<tr><th>P_R (goals reached)</th><th>P_M (manipulability)</th><th>objective</th><th>Monte-Carlo success (95 % interval)</th></tr>\n");
    let success = match p.success {
        Some((rate, (lo, hi), n)) => format!(
            "<td data-field=\"success\" data-value=\"{rate}\">{:.3} [{:.3}, {:.3}] over {n} trials</td>",
            rate, lo, hi
        ),
        None => "<td data-field=\"success\">not computed (run <code>toc-studio share … --survey</code>)</td>".to_string(),
    };
    let _ = writeln!(
        h,
        "<tr><td data-field=\"reachability\">{:.3}</td><td data-field=\"manipulability\">{:.3}</td><td data-field=\"objective\">{:.3}</td>{success}</tr>\n</table>",
        p.reachability, p.manipulability, p.objective
    );
    h.push_str("<table id=\"configs\">\n<tr><th>configuration</th><th>base x (m)</th><th>base y (m)</th><th>yaw (°)</th><th>torso / height (m)</th><th>goals reached</th><th>settings</th></tr>\n");
    for (k, c) in s.configs.iter().enumerate() {
        let settings: Vec<String> = c
            .settings
            .iter()
            .map(|(d, v)| {
                if d.unit == "rad" {
                    format!("{} {:.1}°", d.name, v.to_degrees())
                } else {
                    format!("{} {:.3} {}", d.name, v, d.unit)
                }
            })
            .collect();
        let goals: Vec<String> = c
            .goals_reached
            .iter()
            .map(|&g| match s.goals.get(g) {
                Some(gv) => format!("{g} ({})", gv.frame.name()),
                None => g.to_string(),
            })
            .collect();
        let _ = writeln!(
            h,
            "<tr data-config=\"{}\"><td>{}</td><td data-field=\"x\">{}</td><td data-field=\"y\">{}</td><td data-field=\"yaw_deg\">{:.1}</td><td data-field=\"torso\">{}</td><td data-field=\"goals\">{}</td><td>{}</td></tr>",
            k + 1,
            k + 1,
            m(c.base[0]),
            m(c.base[1]),
            c.base[2].to_degrees(),
            m(c.torso),
            esc(&goals.join(", ")),
            esc(&settings.join("; "))
        );
    }
    h.push_str("</table>\n");
    h.push_str("<h2>Goals not reached</h2>\n<ul id=\"unreached\">\n");
    if p.unreached.is_empty() {
        h.push_str("<li>None: every goal is reached.</li>\n");
    }
    for line in &p.unreached {
        let _ = writeln!(h, "<li>{}</li>", esc(line));
    }
    h.push_str("</ul>\n");
    // Pictures.
    h.push_str("<div class=\"pictures\">\n");
    if let Some(png) = &p.picture_png {
        let _ = writeln!(
            h,
            "<figure class=\"print-only\"><img alt=\"the scene\" src=\"data:image/png;base64,{}\"><figcaption>The scene with the robot's configurations.</figcaption></figure>",
            b64.encode(png)
        );
    }
    if let Some(png) = &p.heatmap_png {
        let _ = writeln!(
            h,
            "<figure><img id=\"heatmap\" alt=\"heatmap of base positions\" src=\"data:image/png;base64,{}\"><figcaption>Where the base could stand: the score of each floor cell (best over yaw); markers are the configurations.</figcaption></figure>",
            b64.encode(png)
        );
    }
    h.push_str("</div>\n");
    let _ = writeln!(
        h,
        "<footer>Made by TOC Studio {} from the result <code>{}</code>. The 3D view is drawn by {VIEWER_PACKAGE} {VIEWER_VERSION} (Apache-2.0), included in this file; the page needs no network.</footer>",
        env!("CARGO_PKG_VERSION"),
        esc(&p.result_name)
    );
    // The model, as base64 text no markup can break out of.
    let _ = writeln!(
        h,
        "<script type=\"application/octet-stream\" id=\"glb\">{}</script>",
        b64.encode(p.glb)
    );
    h.push_str("<script>\n");
    h.push_str(p.viewer_js);
    h.push_str("\n</script>\n");
    h.push_str(LOADER);
    h.push_str("</body>\n</html>\n");
    h
}

/// Hands the embedded GLB to the viewer and records when it has loaded (the tests wait for
/// `document.body.dataset.modelLoaded`).
const LOADER: &str = r#"<script>
(function () {
  var viewer = document.getElementById('viewer');
  var text = document.getElementById('glb').textContent.trim();
  var bin = atob(text);
  var bytes = new Uint8Array(bin.length);
  for (var i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  var url = URL.createObjectURL(new Blob([bytes], { type: 'model/gltf-binary' }));
  viewer.addEventListener('load', function () {
    document.body.dataset.modelLoaded = 'true';
    document.body.dataset.modelLoadedMs = String(Math.round(performance.now()));
  });
  viewer.addEventListener('error', function (e) {
    document.body.dataset.modelError = String((e.detail && e.detail.type) || 'error');
  });
  viewer.src = url;
  document.querySelectorAll('button[data-animation]').forEach(function (b) {
    b.addEventListener('click', function () {
      viewer.animationName = b.dataset.animation;
      viewer.currentTime = 0;
      viewer.play({ repetitions: 1 });
    });
  });
})();
</script>
"#;

/// The heatmap as the project plots it (viridis, colour bar, furniture outlines, the
/// configurations as markers), as PNG bytes.
pub fn heatmap_png(scene: &ShareScene, h: &super::SharedHeatmap) -> Result<Vec<u8>, ShareError> {
    use crate::eval::plots::{HeatmapPlot, Marker, heatmap_rgb};
    let values: Vec<f64> = h
        .values
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            if h.blocked.get(i).copied().unwrap_or(false) {
                f64::NAN
            } else {
                v
            }
        })
        .collect();
    let plot = HeatmapPlot {
        title: format!("{} · {}", scene.scene_name, scene.task),
        x_range: h.x,
        y_range: h.y,
        nx: h.nx,
        ny: h.ny,
        values: &values,
        vmin: h.vmin,
        vmax: h.vmax,
        colorbar_label: h.label.clone(),
        nan_label: if h.blocked.is_empty() {
            "no data"
        } else {
            "base collides"
        },
        outlines: crate::eval::report::floor_outlines(&scene.world),
        markers: scene
            .configs
            .iter()
            .enumerate()
            .map(|(i, c)| Marker {
                x: c.base[0],
                y: c.base[1],
                yaw: c.base[2],
                label: format!("config {}", i + 1),
            })
            .collect(),
    };
    let (w, ht) = (900u32, 640u32);
    let rgb = heatmap_rgb(&plot, (w, ht))
        .map_err(|e| ShareError::new(format!("drawing the heatmap: {e}")))?;
    let img = image::RgbImage::from_raw(w, ht, rgb)
        .ok_or_else(|| ShareError::new("drawing the heatmap: wrong buffer size"))?;
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| ShareError::new(format!("encoding the heatmap: {e}")))?;
    Ok(png)
}

/// The page and what went into it: shared by the `share` command and the app's File → Share….
pub struct PageParts {
    pub html: String,
    pub glb_bytes: usize,
    pub export_seconds: f64,
}

/// Builds the page of a result placed in its scene: the viewer from the web folder, the
/// heatmap (computed at `heatmap_resolution` when the scene has none; 0: none), the GLB, the
/// Monte-Carlo success when `survey_trials` is given, the goals not reached and why, the
/// placement instructions.
#[allow(clippy::too_many_arguments)]
pub fn build_page(
    problem: &crate::toc::Problem,
    result: &crate::toc::OptimizeResult,
    shared: &mut ShareScene,
    result_name: &str,
    opts: &super::GlbOptions,
    heatmap_resolution: f64,
    survey_trials: Option<usize>,
    picture_png: Option<Vec<u8>>,
) -> Result<PageParts, ShareError> {
    let viewer = viewer_script(&web_dir())?;
    if shared.heatmap.is_none() && heatmap_resolution > 0.0 {
        let at = result
            .configs
            .first()
            .map(|c| c.to_config(problem))
            .unwrap_or_else(|| crate::toc::Config {
                x: 0.0,
                y: 0.0,
                yaw: 0.0,
                torso: 0.5 * (problem.config_bounds().lower[3] + problem.config_bounds().upper[3]),
                dofs: problem.dofs.iter().map(|d| d.default).collect(),
            });
        let spec = crate::eval::heatmap::HeatmapSpec {
            resolution: heatmap_resolution,
            yaw_step_deg: 45.0,
            torso: at.torso,
            dofs: at.dofs.clone(),
            x: None,
            y: None,
        };
        let h = crate::eval::heatmap::base_heatmap(
            problem,
            &spec,
            &std::sync::atomic::AtomicBool::new(false),
            &|_, _| {},
        )
        .map_err(|e| ShareError::new(format!("heatmap: {e}")))?;
        shared.heatmap = Some(super::SharedHeatmap::from_heatmap(&h));
    }
    let t0 = std::time::Instant::now();
    let glb = super::write_glb(shared, opts)?;
    let export_seconds = t0.elapsed().as_secs_f64();
    let heatmap_png = shared
        .heatmap
        .as_ref()
        .map(|h| heatmap_png(shared, h))
        .transpose()?;
    let success = match survey_trials {
        Some(trials) if !result.configs.is_empty() => {
            let configs: Vec<_> = result
                .configs
                .iter()
                .map(|c| c.to_config(problem))
                .collect();
            let mc = crate::eval::monte_carlo::McParams {
                trials,
                ..Default::default()
            };
            let m = crate::eval::monte_carlo::monte_carlo(problem, &configs, &mc)
                .map_err(|e| ShareError::new(format!("Monte-Carlo evaluation: {e}")))?;
            let wins = m.successes.iter().filter(|s| **s).count();
            Some((
                m.success_rate,
                crate::eval::stats::wilson_interval(
                    wins,
                    m.successes.len(),
                    crate::eval::stats::Z95,
                ),
                m.successes.len(),
            ))
        }
        _ => None,
    };
    let unreached: Vec<String> =
        crate::eval::reasons::unreached_report(problem, result, result_name)
            .map(|(_, text)| {
                text.lines()
                    .filter(|l| l.trim_start().starts_with("goal "))
                    .map(|l| l.trim().to_string())
                    .collect()
            })
            .unwrap_or_default();
    let instructions = super::instructions(shared);
    let html = page_html(&PageInputs {
        scene: shared,
        result_name: result_name.to_string(),
        reachability: result.reachability,
        manipulability: result.manipulability,
        objective: result.objective,
        success,
        unreached,
        glb: &glb,
        heatmap_png,
        picture_png,
        instructions: &instructions,
        viewer_js: &viewer,
    });
    Ok(PageParts {
        html,
        glb_bytes: glb.len(),
        export_seconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_escaped_and_scripts_cannot_end_early() {
        assert_eq!(
            esc("<script>alert('x')</script> & \"q\" — Zoë"),
            "&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; &quot;q&quot; — Zoë"
        );
        assert_eq!(inline_script("a='</SCRIPT>';b"), "a='<\\/SCRIPT>';b");
        assert_eq!(inline_script("plain"), "plain");
    }
}

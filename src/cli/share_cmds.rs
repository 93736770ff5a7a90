//! `export SCENE --result R.json --glb OUT.glb` (the scene as glTF binary) and `share SCENE
//! --result R.json --out PLACEMENT.html [--pdf OUT.pdf]` (one page that needs nothing
//! installed).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};

use super::toc_cmds::{ScoringOpts, default_scoring, load_problem, load_result};
use crate::share::{self, GlbOptions, ShareScene, SharedHeatmap};
use crate::toc::{OptimizeResult, Problem};

/// The options `export` takes for a GLB.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct GlbArgs {
    /// With `--glb`: the result JSON whose configurations, goals and motions are drawn (the
    /// positional file is then the scene).
    #[arg(long)]
    pub result: Option<PathBuf>,
    /// With `--glb`: a heatmap JSON (`toc-studio heatmap --out-json`) drawn as one textured
    /// quad on the floor.
    #[arg(long)]
    pub heatmap: Option<PathBuf>,
    /// Write the scene as glTF 2.0 binary (Y-up, metres) to this file.
    #[arg(long)]
    pub glb: Option<PathBuf>,
    /// Draw the robot from its collision primitives instead of its meshes (for robots whose
    /// mesh licence forbids redistribution; the profile says which).
    #[arg(long)]
    pub boxes_only: bool,
}

#[derive(clap::Args, Debug)]
pub struct ShareArgs {
    /// Scene file (RON) the result was made in.
    pub scene: PathBuf,
    /// Result JSON of `optimize`.
    #[arg(long)]
    pub result: PathBuf,
    /// Heatmap JSON (`toc-studio heatmap --out-json`); default: computed now at
    /// `--heatmap-resolution` for the first configuration's settings.
    #[arg(long)]
    pub heatmap: Option<PathBuf>,
    /// Cell size (m) of the heatmap computed when `--heatmap` is not given; 0 draws none.
    #[arg(long, default_value_t = 0.1)]
    pub heatmap_resolution: f64,
    /// Also run the Monte-Carlo evaluation (the paper's error model) for the success rate and
    /// its 95 % interval.
    #[arg(long)]
    pub survey: bool,
    /// Monte-Carlo trials with `--survey`.
    #[arg(long, default_value_t = 200)]
    pub trials: usize,
    /// The robot profile the result was made with, if `optimize --robot` put it in the scene.
    #[arg(long)]
    pub robot: Option<String>,
    /// Draw the robot from its collision primitives (see `export --boxes-only`).
    #[arg(long)]
    pub boxes_only: bool,
    /// Leave out the still picture the printed sheet shows (drawn with the offscreen renderer).
    #[arg(long)]
    pub no_picture: bool,
    /// The page to write (one HTML file, works offline from file://).
    #[arg(long)]
    pub out: PathBuf,
    /// Also print the page to PDF through headless Chromium.
    #[arg(long)]
    pub pdf: Option<PathBuf>,
}

/// The folder `path` is to be written in must exist: checked before any work, so a typing
/// error costs nothing and leaves nothing behind.
fn check_folder(path: &Path, flag: &str) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        bail!(
            "{flag} {}: the folder {} does not exist (create it first)",
            path.display(),
            dir.display()
        );
    }
    if path.file_name().is_none() {
        bail!("{flag} {}: the path names no file", path.display());
    }
    Ok(())
}

/// The scene's problem for a result (its task, the scene's robot or `robot`) and the result
/// placed in it.
pub fn load_shared(
    scene: &Path,
    result_path: &Path,
    robot: Option<&str>,
    heatmap: Option<&Path>,
) -> Result<(Problem, OptimizeResult, ShareScene)> {
    let result = load_result(result_path)?;
    let source = result_path.display().to_string();
    let mut opts: ScoringOpts = default_scoring();
    opts.robot = robot.map(str::to_string);
    let problem = load_problem(scene, &result.task, &opts)
        .with_context(|| format!("{source}: task \"{}\"", result.task))?;
    let mut shared = ShareScene::new(&problem, &result, &source).map_err(|e| {
        if robot.is_none() && e.0.contains(": robot:") {
            anyhow::anyhow!(
                "{e} (if it was made with `optimize --robot {}`, pass --robot {} too)",
                result.robot,
                result.robot
            )
        } else {
            anyhow::anyhow!(e)
        }
    })?;
    if let Some(h) = heatmap {
        let text =
            std::fs::read_to_string(h).with_context(|| format!("reading {}", h.display()))?;
        shared.heatmap = Some(SharedHeatmap::from_json_str(
            &text,
            &h.display().to_string(),
        )?);
    }
    Ok((problem, result, shared))
}

/// Meshes whose licence forbids handing them on are never embedded.
fn glb_options(shared: &ShareScene, boxes_only: bool) -> Result<GlbOptions> {
    let p = &shared.robot.profile;
    if !boxes_only && !p.redistribute_meshes {
        bail!(
            "robot {}: its mesh licence ({}) does not allow redistributing the meshes; add --boxes-only to draw it from its collision primitives",
            p.name,
            if p.licence.is_empty() {
                "not stated"
            } else {
                &p.licence
            }
        );
    }
    Ok(GlbOptions { boxes_only })
}

/// `export SCENE --result R.json --glb OUT.glb`.
pub fn export_glb(scene: &Path, a: &GlbArgs, robot: Option<&str>) -> Result<()> {
    let Some(out) = &a.glb else {
        bail!("export: --glb OUT.glb is missing");
    };
    let Some(result) = &a.result else {
        bail!(
            "export {} --glb: --result R.json is missing (the positional file is the scene)",
            scene.display()
        );
    };
    check_folder(out, "--glb")?;
    let t0 = Instant::now();
    let (_, _, shared) = load_shared(scene, result, robot, a.heatmap.as_deref())?;
    let t_load = t0.elapsed().as_secs_f64();
    let opts = glb_options(&shared, a.boxes_only)?;
    let t1 = Instant::now();
    let glb = share::write_glb(&shared, &opts)?;
    crate::util::write_atomic(out, &glb).with_context(|| format!("writing {}", out.display()))?;
    let t_write = t1.elapsed().as_secs_f64();
    println!(
        "{}",
        serde_json::json!({
            "glb": out.display().to_string(),
            "bytes": glb.len(),
            "configurations": shared.configs.len(),
            "motions": shared.motions.len(),
            "boxes_only": a.boxes_only,
            "load_seconds": t_load,
            "export_seconds": t_write,
        })
    );
    Ok(())
}

/// Where Debian's Chromium is: `$TOC_STUDIO_CHROMIUM`, else `chromium` or
/// `chromium-browser` on the PATH.
pub fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("TOC_STUDIO_CHROMIUM").filter(|p| !p.is_empty()) {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    for dir in std::env::split_paths(&path) {
        for name in ["chromium", "chromium-browser"] {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// The page printed to PDF by headless Chromium (written next to `pdf`, then renamed).
pub fn print_pdf(page: &Path, pdf: &Path) -> Result<()> {
    let Some(exe) = chromium() else {
        bail!(
            "--pdf: Chromium is not installed (Debian package `chromium`; scripts/setup.sh installs it)"
        );
    };
    let page = page
        .canonicalize()
        .with_context(|| format!("finding {}", page.display()))?;
    let dir = match pdf.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = pdf
        .file_name()
        .map_or_else(|| "out.pdf".into(), |n| n.to_string_lossy().into_owned());
    let tmp = dir.join(format!(".{name}.tmp{}.pdf", std::process::id()));
    let profile = tempfile_dir()?;
    let status = std::process::Command::new(&exe)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-pdf-header-footer",
            "--run-all-compositor-stages-before-draw",
            "--virtual-time-budget=2000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--print-to-pdf={}", tmp.display()))
        .arg(format!("file://{}", page.display()))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .with_context(|| format!("running {}", exe.display()));
    let _ = std::fs::remove_dir_all(&profile);
    let status = status?;
    if !status.success() || !tmp.is_file() {
        let _ = std::fs::remove_file(&tmp);
        bail!(
            "--pdf: {} could not print {} ({status})",
            exe.display(),
            page.display()
        );
    }
    std::fs::rename(&tmp, pdf).with_context(|| format!("writing {}", pdf.display()))
}

/// A new empty folder for a browser profile.
fn tempfile_dir() -> Result<PathBuf> {
    let base = std::env::temp_dir();
    for k in 0..1000u32 {
        let d = base.join(format!("toc-studio-chromium-{}-{k}", std::process::id()));
        if std::fs::create_dir(&d).is_ok() {
            return Ok(d);
        }
    }
    bail!(
        "could not create a browser profile folder in {}",
        base.display()
    )
}

/// A still picture of the scene (the offscreen renderer), for the printed sheet; `None` with
/// a note when there is no GPU or software rasterizer.
fn picture(scene: &Path, result: &Path) -> Option<Vec<u8>> {
    let draw = || -> Result<Vec<u8>> {
        let d = super::render_cmds::scene_drawing(
            scene,
            &super::render_cmds::SceneInputs {
                result: Some(result),
                heatmap: None,
                task: None,
                no_robot: false,
            },
        )?;
        let (w, h) = (960, 600);
        let cam = super::render_cmds::scene_camera(&d, crate::render::CameraPreset::Iso, w, h)?;
        let mut r = crate::render::OffscreenRenderer::new()?;
        let img = r.render(&d.list, &cam, w, h)?;
        let mut png = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
        Ok(png)
    };
    match draw() {
        Ok(p) => Some(p),
        Err(e) => {
            eprintln!("note: the printed sheet has no picture of the scene: {e:#}");
            None
        }
    }
}

/// `share SCENE --result R.json --out PLACEMENT.html [--pdf OUT.pdf]`.
pub fn share_cmd(a: &ShareArgs) -> Result<()> {
    check_folder(&a.out, "--out")?;
    if let Some(p) = &a.pdf {
        check_folder(p, "--pdf")?;
        if chromium().is_none() {
            bail!(
                "--pdf: Chromium is not installed (Debian package `chromium`; scripts/setup.sh installs it)"
            );
        }
    }
    if !(a.heatmap_resolution.is_finite() && a.heatmap_resolution >= 0.0) {
        bail!(
            "--heatmap-resolution {} must be a cell size in metres (0: no heatmap)",
            a.heatmap_resolution
        );
    }
    if a.survey && a.trials == 0 {
        bail!("--trials 0: the Monte-Carlo evaluation needs at least one trial");
    }
    // Before any work: without the viewer there is no page.
    share::viewer_script(&share::web_dir())?;
    let t0 = Instant::now();
    let (problem, result, mut shared) = load_shared(
        &a.scene,
        &a.result,
        a.robot.as_deref(),
        a.heatmap.as_deref(),
    )?;
    let opts = glb_options(&shared, a.boxes_only)?;
    let picture = if a.no_picture {
        None
    } else {
        picture(&a.scene, &a.result)
    };
    let parts = share::page::build_page(
        &problem,
        &result,
        &mut shared,
        &a.result.file_name().map_or_else(
            || a.result.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        ),
        &opts,
        a.heatmap_resolution,
        a.survey.then_some(a.trials),
        picture,
    )?;
    crate::util::write_atomic(&a.out, parts.html.as_bytes())
        .with_context(|| format!("writing {}", a.out.display()))?;
    if let Some(pdf) = &a.pdf {
        print_pdf(&a.out, pdf)?;
    }
    println!(
        "{}",
        serde_json::json!({
            "page": a.out.display().to_string(),
            "page_bytes": parts.html.len(),
            "glb_bytes": parts.glb_bytes,
            "export_seconds": parts.export_seconds,
            "seconds": t0.elapsed().as_secs_f64(),
            "pdf": a.pdf.as_ref().map(|p| p.display().to_string()),
        })
    );
    Ok(())
}

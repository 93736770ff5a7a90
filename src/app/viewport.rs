//! The 3-D viewport widget: camera presets and orbit / pan / zoom, picking, and dragging
//! objects across the floor with grid and wall snapping.
//!
//! Mouse: a click selects; left-drag on the selected object moves it (Alt: no snapping);
//! left-drag elsewhere orbits; right- or middle-drag (or Shift + left-drag) pans; the wheel
//! zooms.

use std::sync::Arc;

use glam::{DVec2, DVec3};

use super::draw::{Ray, SceneView, pick};
use super::edits::{Snap, snap_position};
use super::gpu::{GpuContext, ViewportCallback, paint_viewport};
use super::state::{AppState, Selection};
use crate::render::{Camera, CameraPreset, DrawList, OrbitCamera};

/// Resolution factor of the 3-D view while the camera is being dragged or zoomed.
pub const INTERACTIVE_SCALE: f32 = 0.5;

/// How the viewport looks at the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ViewCamera {
    /// Free orbit around a target.
    Orbit(OrbitCamera, f64),
    /// A fixed look-at camera (a preset, the person's or a robot's view); panning and zooming
    /// keep it, orbiting turns it into an orbit camera.
    Fixed(Camera),
}

impl ViewCamera {
    pub fn camera(&self) -> Camera {
        match *self {
            ViewCamera::Orbit(o, fov) => o.camera(fov),
            ViewCamera::Fixed(c) => c,
        }
    }
}

/// What a viewport remembers between frames.
#[derive(Debug, Clone)]
pub struct ViewportState {
    pub camera: Option<ViewCamera>,
    /// The preset the camera came from (highlighted in the toolbar).
    pub preset: Option<CameraPreset>,
    /// Viewing from a result configuration's head.
    pub from_config: Option<usize>,
    pub snap: Snap,
    /// Dragging an object moves it (off: every drag moves the camera).
    pub drag_moves_objects: bool,
    drag: Option<Drag>,
    /// Frames rendered (for tests and the frame-time log).
    pub frames: u64,
}

impl Default for ViewportState {
    fn default() -> Self {
        ViewportState {
            camera: None,
            preset: Some(CameraPreset::Iso),
            from_config: None,
            snap: Snap::default(),
            drag_moves_objects: true,
            drag: None,
            frames: 0,
        }
    }
}

#[derive(Debug, Clone, Copy)]
enum Drag {
    Move { index: usize, offset: DVec2 },
    Orbit,
    Pan,
}

impl ViewportState {
    /// Follows a preset fitted to the scene (refitted as the scene changes, e.g. when a
    /// result adds robots) until the user moves the camera.
    pub fn apply_preset(&mut self, preset: CameraPreset) {
        self.camera = None;
        self.preset = Some(preset);
        self.from_config = None;
    }

    /// Looks from result configuration `i`'s head toward the goals.
    pub fn view_from_config(&mut self, i: usize, view: &SceneView) -> bool {
        match view.robot_eyes.get(i) {
            Some(&(eye, target)) => {
                self.camera = Some(ViewCamera::Fixed(Camera::look_at(
                    eye,
                    target,
                    DVec3::Z,
                    60.0,
                )));
                self.preset = None;
                self.from_config = Some(i);
                true
            }
            None => false,
        }
    }

    /// The camera this viewport shows `view` with, for an image of the given aspect.
    pub fn current_camera(&self, view: &SceneView, aspect: f64) -> Camera {
        match self.camera {
            Some(c) => c.camera(),
            None => self.preset.unwrap_or(CameraPreset::Iso).camera(
                &view.bounds,
                aspect,
                Some(&view.head),
            ),
        }
    }

    /// Takes ownership of the camera before the user moves it.
    fn materialize(&mut self, view: &SceneView, aspect: f64) {
        if self.camera.is_none() {
            self.camera = Some(ViewCamera::Fixed(self.current_camera(view, aspect)));
        }
    }

    fn orbit(&mut self, d_yaw: f64, d_pitch: f64) {
        let (mut orbit, fov) = match self.camera {
            Some(ViewCamera::Orbit(o, fov)) => (o, fov),
            Some(ViewCamera::Fixed(c)) => {
                let mut o = OrbitCamera::from_camera(&c);
                // Straight down: keep the image's up direction.
                if (c.target - c.eye).normalize().z < -0.999 {
                    o.yaw = (-c.up.y).atan2(-c.up.x);
                }
                (o, c.fov_y_deg)
            }
            None => return,
        };
        orbit.orbit(d_yaw, d_pitch);
        self.camera = Some(ViewCamera::Orbit(orbit, fov));
        self.preset = None;
        self.from_config = None;
    }

    fn pan(&mut self, right: f64, up: f64) {
        match &mut self.camera {
            Some(ViewCamera::Orbit(o, _)) => o.pan(right, up),
            Some(ViewCamera::Fixed(c)) => {
                let f = (c.target - c.eye).normalize();
                let r = f.cross(c.up).normalize_or_zero();
                let u = r.cross(f);
                let d = r * right + u * up;
                c.eye += d;
                c.target += d;
            }
            None => {}
        }
    }

    fn zoom(&mut self, factor: f64) {
        match &mut self.camera {
            Some(ViewCamera::Orbit(o, _)) => o.zoom(factor),
            Some(ViewCamera::Fixed(c)) => {
                let d = c.eye - c.target;
                if d.length() * factor > OrbitCamera::MIN_DISTANCE {
                    c.eye = c.target + d * factor;
                }
            }
            None => {}
        }
    }

    /// Distance from the eye to the target (scales pan speed).
    fn distance(&self) -> f64 {
        self.camera
            .map(|c| {
                let c = c.camera();
                (c.eye - c.target).length()
            })
            .unwrap_or(3.0)
    }
}

/// The world ray through a point of the viewport.
pub fn ray_through(cam: &Camera, rect: egui::Rect, pos: egui::Pos2) -> Ray {
    let f = (cam.target - cam.eye).normalize();
    let r = f.cross(cam.up).normalize();
    let u = r.cross(f);
    let aspect = (rect.width() / rect.height().max(1.0)) as f64;
    let tan_y = (cam.fov_y_deg.to_radians() * 0.5).tan();
    let nx = ((pos.x - rect.left()) / rect.width().max(1.0)) as f64 * 2.0 - 1.0;
    let ny = 1.0 - ((pos.y - rect.top()) / rect.height().max(1.0)) as f64 * 2.0;
    let dir = (f + r * (nx * tan_y * aspect) + u * (ny * tan_y)).normalize();
    Ray {
        origin: cam.eye,
        dir,
    }
}

/// Shows one viewport filling `rect`: handles input, then paints the scene (or a notice when
/// there is no GPU). `editable`: dragging may move objects of the active layout.
#[allow(clippy::too_many_arguments)]
pub fn show(
    ui: &mut egui::Ui,
    id: u64,
    state: &mut AppState,
    vp: &mut ViewportState,
    view: &SceneView,
    list: &Arc<DrawList>,
    list_revision: u64,
    gpu: Option<&GpuContext>,
    editable: bool,
) -> egui::Response {
    let (rect, response) =
        ui.allocate_exact_size(ui.available_size(), egui::Sense::click_and_drag());
    let aspect = (rect.width() / rect.height().max(1.0)) as f64;
    let mut cam = vp.current_camera(view, aspect);

    // --- input ---
    let (pointer_pos, press_origin, modifiers, scroll) = ui.input(|i| {
        (
            i.pointer.interact_pos(),
            i.pointer.press_origin(),
            i.modifiers,
            i.smooth_scroll_delta.y,
        )
    });
    if response.hovered() && scroll != 0.0 {
        vp.materialize(view, aspect);
        vp.zoom((-scroll as f64 * 0.0025).exp());
        vp.preset = None;
    }
    if response.drag_started() {
        let primary = response.dragged_by(egui::PointerButton::Primary);
        vp.drag = if primary && !modifiers.shift {
            let hit = press_origin.and_then(|p| pick(view, &ray_through(&cam, rect, p)));
            // Only the selected object moves: a drag elsewhere (even across another object)
            // orbits, so looking around never moves furniture by accident.
            let selected = state.selection();
            match (hit, editable && vp.drag_moves_objects) {
                (Some(Selection::Object(index)), true)
                    if selected == Some(Selection::Object(index)) =>
                {
                    let o = &state.scene().objects[index];
                    let here = press_origin
                        .and_then(|p| ray_through(&cam, rect, p).hit_plane_z(0.0))
                        .unwrap_or(DVec2::new(o.pose.x, o.pose.y));
                    Some(Drag::Move {
                        index,
                        offset: DVec2::new(o.pose.x, o.pose.y) - here,
                    })
                }
                _ => Some(Drag::Orbit),
            }
        } else {
            Some(Drag::Pan)
        };
    }
    if response.dragged() {
        let delta = response.drag_delta();
        match vp.drag {
            Some(Drag::Move { index, .. }) if index >= state.scene().objects.len() => {
                // The object went away mid-drag (undo): stop moving it.
                vp.drag = None;
            }
            Some(Drag::Move { index, offset }) => {
                if let Some(p) = pointer_pos
                    && let Some(floor) = ray_through(&cam, rect, p).hit_plane_z(0.0)
                {
                    let snap = if modifiers.alt {
                        Snap {
                            grid: 0.0,
                            wall: 0.0,
                        }
                    } else {
                        vp.snap
                    };
                    let target = snap_position(state.scene(), index, floor + offset, snap);
                    let name = state.scene().objects[index].name.clone();
                    state.edit(
                        &format!("Move {name}"),
                        Some(&format!("move:{name}")),
                        |d| {
                            let o = &mut d.scene.objects[index];
                            o.pose.x = target.x;
                            o.pose.y = target.y;
                        },
                    );
                }
            }
            Some(Drag::Orbit) => {
                vp.materialize(view, aspect);
                vp.orbit(-delta.x as f64 * 0.008, delta.y as f64 * 0.008);
            }
            Some(Drag::Pan) => {
                vp.materialize(view, aspect);
                let k = vp.distance() * (cam.fov_y_deg.to_radians() * 0.5).tan() * 2.0
                    / rect.height().max(1.0) as f64;
                vp.pan(-delta.x as f64 * k, delta.y as f64 * k);
                vp.preset = None;
            }
            None => {}
        }
    }
    if response.drag_stopped() {
        vp.drag = None;
        state.end_edit_group();
    }
    if response.clicked()
        && let Some(p) = pointer_pos
    {
        let hit = pick(view, &ray_through(&cam, rect, p));
        if editable {
            state.select(hit);
        }
    }
    cam = vp.current_camera(view, aspect);
    let interacting = (response.dragged() && !matches!(vp.drag, Some(Drag::Move { .. })))
        || (response.hovered() && scroll != 0.0);
    if interacting {
        // Come back for a sharp frame once the interaction stops.
        ui.ctx()
            .request_repaint_after(std::time::Duration::from_millis(120));
    }

    // --- paint ---
    let painter = ui.painter_at(rect);
    match gpu {
        Some(g) => {
            paint_viewport(
                &painter,
                ViewportCallback {
                    id,
                    list: list.clone(),
                    list_revision,
                    camera: cam,
                    rect,
                    scale: if interacting { INTERACTIVE_SCALE } else { 1.0 },
                    error: g.error.clone(),
                },
            );
        }
        None => {
            painter.rect_filled(rect, 0.0, egui::Color32::from_rgb(214, 219, 226));
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "3-D view unavailable (no GPU renderer)",
                egui::FontId::proportional(14.0),
                egui::Color32::from_gray(90),
            );
        }
    }
    vp.frames += 1;
    response
}

//! The scene tree (left) and the inspector (right).

use std::ops::RangeInclusive;

use egui::{Color32, RichText};

use super::state::{AppState, Document, Selection};
use crate::world::body::Segments;
use crate::world::furniture::{BED_HEADREST_MAX_DEG, BED_HEIGHT_MAX};
use crate::world::{BodyModel, Control, DofBounds, FloorPose, ObjectKind, PostureOption};

/// A letter on a coloured tile in the tree, one per kind.
fn kind_icon(kind: &ObjectKind) -> (&'static str, Color32) {
    match kind {
        ObjectKind::Wall { .. } => ("W", Color32::from_rgb(138, 134, 126)),
        ObjectKind::Bed { .. } => ("B", Color32::from_rgb(62, 120, 190)),
        ObjectKind::Wheelchair { .. } => ("C", Color32::from_rgb(52, 84, 140)),
        ObjectKind::Table { .. } => ("T", Color32::from_rgb(160, 112, 70)),
        ObjectKind::Nightstand { .. } => ("N", Color32::from_rgb(160, 112, 70)),
        ObjectKind::Dresser { .. } => ("D", Color32::from_rgb(128, 90, 60)),
        ObjectKind::Box { .. } => ("X", Color32::from_rgb(150, 132, 100)),
        ObjectKind::Mesh { .. } => ("M", Color32::from_rgb(120, 128, 120)),
    }
}

/// Paints a tree icon: a glyph, or (single ASCII letters) a letter on a rounded tile.
fn icon(ui: &mut egui::Ui, glyph: &str, color: Color32) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(18.0, 18.0), egui::Sense::hover());
    let p = ui.painter();
    if glyph.len() == 1 && glyph.is_ascii() {
        p.rect_filled(rect.shrink(1.0), 4.0, color);
        p.text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            glyph,
            egui::FontId::proportional(11.0),
            Color32::WHITE,
        );
    } else {
        p.text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            glyph,
            egui::FontId::proportional(14.0),
            color,
        );
    }
}

fn control_badge(c: &Control) -> (&'static str, Color32) {
    match c {
        Control::Fixed => ("fixed", Color32::from_gray(130)),
        Control::Controllable { .. } => ("controllable", Color32::from_rgb(30, 120, 60)),
        Control::Uncontrollable { .. } => ("uncontrollable", Color32::from_rgb(170, 95, 20)),
    }
}

fn tree_row(
    ui: &mut egui::Ui,
    state: &mut AppState,
    icon: (&str, Color32),
    name: &str,
    badge: Option<(&str, Color32)>,
    this: Selection,
) {
    ui.horizontal(|ui| {
        self::icon(ui, icon.0, icon.1);
        let selected = state.selection() == Some(this);
        if ui.selectable_label(selected, name).clicked() {
            state.select(if selected { None } else { Some(this) });
        }
        if let Some((text, color)) = badge {
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                ui.label(RichText::new(text).small().color(color));
            });
        }
    });
}

/// The scene tree: room, robot search region, person, objects.
pub fn scene_tree(ui: &mut egui::Ui, state: &mut AppState) {
    let scene = state.scene().clone();
    ui.add_space(4.0);
    ui.label(
        RichText::new("SCENE")
            .small()
            .strong()
            .color(Color32::from_gray(110)),
    );
    ui.label(RichText::new(&scene.name).heading().size(17.0));
    if !scene.description.is_empty() {
        ui.label(RichText::new(&scene.description).small().weak());
    }
    ui.add_space(6.0);
    ui.separator();
    tree_row(
        ui,
        state,
        ("🏠", Color32::from_rgb(110, 110, 110)),
        "Room",
        None,
        Selection::Room,
    );
    tree_row(
        ui,
        state,
        ("⌖", Color32::from_rgb(46, 115, 217)),
        "Robot",
        Some(("search region", Color32::from_gray(130))),
        Selection::Robot,
    );
    let on = scene.person.on.clone();
    tree_row(
        ui,
        state,
        ("👤", Color32::from_rgb(196, 128, 86)),
        "Person",
        Some((
            match scene.posture_kind() {
                Some("seated") => "seated",
                _ => "lying",
            },
            Color32::from_gray(130),
        )),
        Selection::Person,
    );
    ui.add_space(6.0);
    ui.label(
        RichText::new(format!("OBJECTS ({})", scene.objects.len()))
            .small()
            .strong()
            .color(Color32::from_gray(110)),
    );
    egui::ScrollArea::vertical()
        .auto_shrink([false, true])
        .show(ui, |ui| {
            for (i, o) in scene.objects.iter().enumerate() {
                let mut badge = control_badge(&o.control);
                if o.name == on {
                    badge = if matches!(o.control, Control::Controllable { .. }) {
                        ("person · controllable", badge.1)
                    } else {
                        ("person", badge.1)
                    };
                }
                tree_row(
                    ui,
                    state,
                    kind_icon(&o.kind),
                    &o.name,
                    Some(badge),
                    Selection::Object(i),
                );
            }
        });
}

/// One labelled numeric field in a grid; applies `apply` as an undoable edit on change.
#[allow(clippy::too_many_arguments)]
fn num_field(
    ui: &mut egui::Ui,
    state: &mut AppState,
    label: &str,
    value: f64,
    range: RangeInclusive<f64>,
    speed: f64,
    decimals: usize,
    merge_key: &str,
    apply: impl FnOnce(&mut Document, f64),
) {
    let l = ui.label(label);
    let mut v = value;
    let r = ui
        .add(
            egui::DragValue::new(&mut v)
                .range(range)
                .speed(speed)
                .fixed_decimals(decimals),
        )
        .labelled_by(l.id);
    ui.end_row();
    if r.changed() && v != value {
        state.edit(&format!("Set {label}"), Some(merge_key), |d| apply(d, v));
    }
}

/// A labelled slider row; applies `apply` as an undoable edit on change.
#[allow(clippy::too_many_arguments)]
fn slider_field(
    ui: &mut egui::Ui,
    state: &mut AppState,
    label: &str,
    value: f64,
    range: RangeInclusive<f64>,
    suffix: &str,
    decimals: usize,
    merge_key: &str,
    apply: impl FnOnce(&mut Document, f64),
) {
    let l = ui.label(label);
    let mut v = value;
    let r = ui
        .add(
            egui::Slider::new(&mut v, range)
                .suffix(suffix)
                .fixed_decimals(decimals),
        )
        .labelled_by(l.id);
    ui.end_row();
    if r.changed() && v != value {
        state.edit(&format!("Set {label}"), Some(merge_key), |d| apply(d, v));
    }
}

fn section(ui: &mut egui::Ui, title: &str) {
    ui.add_space(8.0);
    ui.label(
        RichText::new(title)
            .small()
            .strong()
            .color(Color32::from_gray(110)),
    );
    ui.add_space(2.0);
}

fn grid(ui: &mut egui::Ui, id: &str, add: impl FnOnce(&mut egui::Ui)) {
    egui::Grid::new(id)
        .num_columns(2)
        .spacing([10.0, 6.0])
        .min_col_width(96.0)
        .show(ui, add);
}

/// The inspector for the current selection.
pub fn inspector(
    ui: &mut egui::Ui,
    state: &mut AppState,
    rename: &mut Option<(usize, String, String)>,
) {
    ui.add_space(4.0);
    ui.label(
        RichText::new("INSPECTOR")
            .small()
            .strong()
            .color(Color32::from_gray(110)),
    );
    match state.selection() {
        None => {
            scene_summary(ui, state);
            ui.add_space(10.0);
            ui.label(RichText::new("Nothing selected").weak());
            ui.add_space(4.0);
            ui.label(
                RichText::new(
                    "Click an object in the scene tree or the 3-D view, then drag it on the \
                     floor to move it (it snaps to a 5 cm grid and against walls; hold Alt to \
                     place it freely).",
                )
                .small()
                .weak(),
            );
        }
        Some(Selection::Object(i)) if i < state.scene().objects.len() => {
            object_inspector(ui, state, i, rename)
        }
        Some(Selection::Object(_)) => {
            state.select(None);
        }
        Some(Selection::Person) => person_inspector(ui, state),
        Some(Selection::Room) => room_inspector(ui, state),
        Some(Selection::Robot) => robot_inspector(ui, state),
    }
}

fn object_inspector(
    ui: &mut egui::Ui,
    state: &mut AppState,
    i: usize,
    rename: &mut Option<(usize, String, String)>,
) {
    let o = state.scene().objects[i].clone();
    let person_on = state.scene().person.on == o.name;
    ui.horizontal(|ui| {
        let (g, c) = kind_icon(&o.kind);
        icon(ui, g, c);
        ui.label(RichText::new(&o.name).heading().size(17.0));
        ui.label(RichText::new(o.kind.kind_name()).weak());
    });

    section(ui, "NAME");
    // The buffer restarts whenever the selection or the name changes underneath (undo).
    if !matches!(rename, Some((k, orig, _)) if *k == i && *orig == o.name) {
        *rename = Some((i, o.name.clone(), o.name.clone()));
    }
    let buf = &mut rename.as_mut().expect("just set").2;
    let r = ui.add(
        egui::TextEdit::singleline(buf)
            .desired_width(f32::INFINITY)
            .hint_text("object name"),
    );
    if r.lost_focus() {
        let new = buf.trim().to_string();
        if new != o.name {
            let old = o.name.clone();
            let ok = state.edit(&format!("Rename {old}"), None, |d| {
                d.scene.objects[i].name = new.clone();
                if d.scene.person.on == old {
                    d.scene.person.on = new.clone();
                }
            });
            if !ok {
                *rename = None;
            }
        }
    }

    section(ui, "PLACEMENT");
    let key = |f: &str| format!("{}.{f}", o.name);
    grid(ui, "placement", |ui| {
        num_field(
            ui,
            state,
            "x (m)",
            o.pose.x,
            -50.0..=50.0,
            0.01,
            3,
            &key("x"),
            |d, v| d.scene.objects[i].pose.x = v,
        );
        num_field(
            ui,
            state,
            "y (m)",
            o.pose.y,
            -50.0..=50.0,
            0.01,
            3,
            &key("y"),
            |d, v| d.scene.objects[i].pose.y = v,
        );
        num_field(
            ui,
            state,
            "yaw (°)",
            o.pose.yaw_deg,
            -360.0..=360.0,
            1.0,
            1,
            &key("yaw"),
            |d, v| d.scene.objects[i].pose.yaw_deg = v,
        );
    });
    ui.horizontal(|ui| {
        let turn = |state: &mut AppState, by: f64| {
            state.edit(&format!("Rotate {}", o.name), None, |d| {
                let y = d.scene.objects[i].pose.yaw_deg + by;
                d.scene.objects[i].pose.yaw_deg = (y + 180.0).rem_euclid(360.0) - 180.0;
            });
        };
        if ui
            .button("⟲ 90°")
            .on_hover_text("Rotate 90° counter-clockwise")
            .clicked()
        {
            turn(state, 90.0);
        }
        if ui
            .button("⟳ 90°")
            .on_hover_text("Rotate 90° clockwise")
            .clicked()
        {
            turn(state, -90.0);
        }
        if ui.button("⟲ 15°").clicked() {
            turn(state, 15.0);
        }
        if ui.button("⟳ 15°").clicked() {
            turn(state, -15.0);
        }
    });

    section(ui, "SIZE AND SETTING");
    grid(ui, "size", |ui| match o.kind {
        ObjectKind::Wall {
            length,
            height,
            thickness,
        } => {
            let set = |d: &mut Document, f: &dyn Fn(&mut f64, &mut f64, &mut f64)| {
                if let ObjectKind::Wall {
                    length,
                    height,
                    thickness,
                } = &mut d.scene.objects[i].kind
                {
                    f(length, height, thickness);
                }
            };
            num_field(
                ui,
                state,
                "length (m)",
                length,
                0.05..=30.0,
                0.01,
                3,
                &key("len"),
                |d, v| set(d, &|l, _, _| *l = v),
            );
            num_field(
                ui,
                state,
                "height (m)",
                height,
                0.05..=5.0,
                0.01,
                3,
                &key("h"),
                |d, v| set(d, &|_, h, _| *h = v),
            );
            num_field(
                ui,
                state,
                "thickness (m)",
                thickness,
                0.005..=1.0,
                0.005,
                3,
                &key("t"),
                |d, v| set(d, &|_, _, t| *t = v),
            );
        }
        ObjectKind::Box { size }
        | ObjectKind::Nightstand { size }
        | ObjectKind::Dresser { size }
        | ObjectKind::Table { size } => {
            let names = if matches!(o.kind, ObjectKind::Table { .. }) {
                ["width x (m)", "depth y (m)", "top height (m)"]
            } else {
                ["width x (m)", "depth y (m)", "height (m)"]
            };
            for (k, name) in names.iter().enumerate() {
                num_field(
                    ui,
                    state,
                    name,
                    size[k],
                    0.02..=10.0,
                    0.01,
                    3,
                    &key(&format!("size{k}")),
                    |d, v| match &mut d.scene.objects[i].kind {
                        ObjectKind::Box { size }
                        | ObjectKind::Nightstand { size }
                        | ObjectKind::Dresser { size }
                        | ObjectKind::Table { size } => size[k] = v,
                        _ => {}
                    },
                );
            }
        }
        ObjectKind::Bed {
            height,
            headrest_deg,
        } => {
            slider_field(
                ui,
                state,
                "Bed height",
                height,
                0.0..=BED_HEIGHT_MAX,
                " m",
                3,
                &key("bed_h"),
                |d, v| {
                    if let ObjectKind::Bed { height, .. } = &mut d.scene.objects[i].kind {
                        *height = v;
                    }
                },
            );
            slider_field(
                ui,
                state,
                "Head-rest",
                headrest_deg,
                0.0..=BED_HEADREST_MAX_DEG,
                "°",
                1,
                &key("bed_a"),
                |d, v| {
                    if let ObjectKind::Bed { headrest_deg, .. } = &mut d.scene.objects[i].kind {
                        *headrest_deg = v;
                    }
                },
            );
        }
        ObjectKind::Wheelchair { overlap_table } => {
            ui.label("Overlap table");
            let mut t = overlap_table;
            if ui.checkbox(&mut t, "").changed() {
                state.edit("Toggle the overlap table", None, |d| {
                    if let ObjectKind::Wheelchair { overlap_table } = &mut d.scene.objects[i].kind {
                        *overlap_table = t;
                    }
                });
            }
            ui.end_row();
        }
        ObjectKind::Mesh {
            ref file,
            units,
            up,
            voxel,
            ..
        } => {
            ui.label("Mesh file");
            ui.label(file.as_str());
            ui.end_row();
            ui.label("Units, up");
            ui.label(format!("{units:?}, {up:?}"));
            ui.end_row();
            ui.label("Voxel");
            ui.label(format!("{:.0} mm", voxel * 1000.0));
            ui.end_row();
        }
    });
    if matches!(o.kind, ObjectKind::Bed { .. }) {
        ui.label(
            RichText::new(if matches!(o.control, Control::Controllable { .. }) {
                "Controllable: these are the optimisation's starting values."
            } else {
                "The bed stays at this setting."
            })
            .small()
            .weak(),
        );
    }

    section(ui, "CONTROL");
    control_editor(ui, state, i, &o);

    ui.add_space(12.0);
    ui.horizontal(|ui| {
        let del = ui.add_enabled(
            !person_on,
            egui::Button::new(RichText::new("🗑 Delete").color(Color32::from_rgb(180, 40, 30))),
        );
        if del.clicked() {
            state.delete_selected();
        }
        if person_on {
            ui.label(RichText::new("the person is on it").small().weak());
        }
    });
}

fn control_editor(
    ui: &mut egui::Ui,
    state: &mut AppState,
    i: usize,
    o: &crate::world::SceneObject,
) {
    let is_bed = matches!(o.kind, ObjectKind::Bed { .. });
    #[derive(PartialEq, Clone, Copy)]
    enum C {
        Fixed,
        Controllable,
        Uncontrollable,
    }
    let current = match o.control {
        Control::Fixed => C::Fixed,
        Control::Controllable { .. } => C::Controllable,
        Control::Uncontrollable { .. } => C::Uncontrollable,
    };
    let mut choice = current;
    ui.horizontal(|ui| {
        ui.radio_value(&mut choice, C::Fixed, "Fixed")
            .on_hover_text("Stays where it is");
        ui.add_enabled_ui(is_bed, |ui| {
            ui.radio_value(&mut choice, C::Controllable, "Controllable")
                .on_hover_text("Its DoF (bed height, head-rest) join the optimisation")
                .on_disabled_hover_text("Only a bed has controllable DoF");
        });
        ui.radio_value(&mut choice, C::Uncontrollable, "Uncontrollable")
            .on_hover_text("Not ours to place: it may stand at other poses too");
    });
    if choice != current {
        let pose = o.pose;
        let control = match choice {
            C::Fixed => Control::Fixed,
            C::Controllable => Control::Controllable {
                height: DofBounds::Full,
                headrest_deg: DofBounds::Full,
            },
            C::Uncontrollable => Control::Uncontrollable {
                poses: vec![FloorPose {
                    x: pose.x + 0.5,
                    y: pose.y,
                    yaw_deg: pose.yaw_deg,
                }],
            },
        };
        state.edit(&format!("Control of {}", o.name), None, |d| {
            d.scene.objects[i].control = control
        });
        return;
    }
    match &o.control {
        Control::Fixed => {}
        Control::Controllable {
            height,
            headrest_deg,
        } => {
            grid(ui, "dofs", |ui| {
                dof_bounds_row(
                    ui,
                    state,
                    i,
                    "Height range",
                    *height,
                    [0.0, BED_HEIGHT_MAX],
                    true,
                );
                dof_bounds_row(
                    ui,
                    state,
                    i,
                    "Head-rest range",
                    *headrest_deg,
                    [0.0, BED_HEADREST_MAX_DEG],
                    false,
                );
            });
        }
        Control::Uncontrollable { poses } => {
            ui.label(RichText::new("Alternative poses (x, y, yaw°):").small());
            let mut remove = None;
            for (k, p) in poses.iter().enumerate() {
                ui.horizontal(|ui| {
                    let mut q = *p;
                    let mut changed = false;
                    changed |= ui
                        .add(egui::DragValue::new(&mut q.x).speed(0.01).fixed_decimals(2))
                        .changed();
                    changed |= ui
                        .add(egui::DragValue::new(&mut q.y).speed(0.01).fixed_decimals(2))
                        .changed();
                    changed |= ui
                        .add(
                            egui::DragValue::new(&mut q.yaw_deg)
                                .speed(1.0)
                                .fixed_decimals(0),
                        )
                        .changed();
                    if changed {
                        state.edit(
                            &format!("Edit an alternative pose of {}", o.name),
                            Some(&format!("{}.alt{k}", o.name)),
                            |d| {
                                if let Control::Uncontrollable { poses } =
                                    &mut d.scene.objects[i].control
                                {
                                    poses[k] = q;
                                }
                            },
                        );
                    }
                    if poses.len() > 1 && ui.small_button("✖").clicked() {
                        remove = Some(k);
                    }
                });
            }
            if let Some(k) = remove {
                state.edit("Remove an alternative pose", None, |d| {
                    if let Control::Uncontrollable { poses } = &mut d.scene.objects[i].control {
                        poses.remove(k);
                    }
                });
            }
            if ui.small_button("➕ Add alternative pose").clicked() {
                let last = *poses.last().unwrap_or(&o.pose);
                state.edit("Add an alternative pose", None, |d| {
                    if let Control::Uncontrollable { poses } = &mut d.scene.objects[i].control {
                        poses.push(FloorPose {
                            x: last.x + 0.3,
                            ..last
                        });
                    }
                });
            }
        }
    }
}

fn dof_bounds_row(
    ui: &mut egui::Ui,
    state: &mut AppState,
    i: usize,
    label: &str,
    b: DofBounds,
    full: [f64; 2],
    is_height: bool,
) {
    let l = ui.label(label);
    ui.horizontal(|ui| {
        let mut kind = match b {
            DofBounds::Full => 0,
            DofBounds::Range(..) => 1,
            DofBounds::Fixed => 2,
        };
        let before = kind;
        egui::ComboBox::from_id_salt(label)
            .width(70.0)
            .selected_text(["Full", "Range", "Fixed"][kind])
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut kind, 0, "Full");
                ui.selectable_value(&mut kind, 1, "Range");
                ui.selectable_value(&mut kind, 2, "Fixed");
            })
            .response
            .labelled_by(l.id);
        let mut next = match (kind, b) {
            (0, _) => DofBounds::Full,
            (1, DofBounds::Range(a, c)) => DofBounds::Range(a, c),
            (1, _) => DofBounds::Range(full[0], full[1]),
            _ => DofBounds::Fixed,
        };
        if let DofBounds::Range(a, c) = &mut next {
            let step = if is_height { 0.005 } else { 1.0 };
            ui.add(egui::DragValue::new(a).range(full[0]..=full[1]).speed(step));
            ui.label("…");
            ui.add(egui::DragValue::new(c).range(full[0]..=full[1]).speed(step));
        }
        if next != b || kind != before {
            state.edit(&format!("Set {label}"), Some(label), |d| {
                if let Control::Controllable {
                    height,
                    headrest_deg,
                } = &mut d.scene.objects[i].control
                {
                    if is_height {
                        *height = next;
                    } else {
                        *headrest_deg = next;
                    }
                }
            });
        }
    });
    ui.end_row();
}

fn person_inspector(ui: &mut egui::Ui, state: &mut AppState) {
    let scene = state.scene().clone();
    let doc = state.doc().clone();
    ui.label(RichText::new("Person").heading().size(17.0));
    let body = scene.person.model.body();
    ui.label(
        RichText::new(format!(
            "{}: {:.2} m, {:.0} kg",
            scene.person.model.name(),
            body.stature,
            body.mass
        ))
        .weak(),
    );

    section(ui, "BODY");
    ui.horizontal(|ui| {
        let label = ui.label("Body");
        let current = match scene.person.model {
            BodyModel::Custom { .. } => "Custom".to_string(),
            m => m.name(),
        };
        let mut chosen = current.clone();
        egui::ComboBox::from_id_salt("person_body")
            .selected_text(&chosen)
            .show_ui(ui, |ui| {
                for (name, _) in BodyModel::PRESETS {
                    ui.selectable_value(&mut chosen, name.to_string(), name);
                }
                ui.selectable_value(&mut chosen, "Custom".to_string(), "Custom");
            })
            .response
            .labelled_by(label.id);
        if chosen != current {
            let model = BodyModel::preset(&chosen).unwrap_or(BodyModel::custom(
                body.stature,
                body.mass,
                &Segments::default(),
            ));
            state.edit("Change the body", None, |d| d.scene.person.model = model);
        }
    });
    if let Some((stature, mass, segments)) = scene.person.model.measurements() {
        // Measured segments: label, merge key, the field, and its range as shares of stature.
        type Field = fn(&mut Segments) -> &mut Option<f64>;
        let rows: [(&str, &str, Field, [f64; 2]); 4] = [
            (
                "Upper arm",
                "person.upper_arm",
                |s| &mut s.upper_arm,
                [0.14, 0.22],
            ),
            (
                "Forearm",
                "person.forearm",
                |s| &mut s.forearm,
                [0.11, 0.19],
            ),
            ("Thigh", "person.thigh", |s| &mut s.thigh, [0.18, 0.30]),
            ("Shin", "person.shin", |s| &mut s.shin, [0.18, 0.30]),
        ];
        let b = scene.person.model.body();
        let now = [b.upper_arm, b.forearm, b.thigh, b.shin];
        grid(ui, "person_body_custom", |ui| {
            slider_field(
                ui,
                state,
                "Stature",
                stature,
                1.3..=2.1,
                " m",
                3,
                "person.stature",
                move |d, v| d.scene.person.model = BodyModel::custom(v, mass, &segments),
            );
            slider_field(
                ui,
                state,
                "Mass",
                mass,
                35.0..=200.0,
                " kg",
                1,
                "person.mass",
                move |d, v| d.scene.person.model = BodyModel::custom(stature, v, &segments),
            );
            for ((label, key, field, share), value) in rows.into_iter().zip(now) {
                slider_field(
                    ui,
                    state,
                    label,
                    value,
                    share[0] * stature..=share[1] * stature,
                    " m",
                    3,
                    key,
                    move |d, v| {
                        let mut s = segments;
                        *field(&mut s) = Some(v);
                        d.scene.person.model = BodyModel::custom(stature, mass, &s);
                    },
                );
            }
        });
        ui.label(
            RichText::new("Segments you leave alone follow the stature.")
                .small()
                .weak(),
        );
    }
    if matches!(
        scene.support().map(|o| &o.kind),
        Some(ObjectKind::Bed { .. })
    ) {
        let turned = match scene.person.posture {
            PostureOption::Turned(d) => d,
            PostureOption::Default | PostureOption::ArmsOnArmrests => 0.0,
        };
        grid(ui, "person_posture", |ui| {
            slider_field(
                ui,
                state,
                "Turned (bolster)",
                turned,
                -30.0..=30.0,
                "°",
                0,
                "person.turned",
                |d, v| {
                    d.scene.person.posture = if v.abs() < 0.5 {
                        PostureOption::Default
                    } else {
                        PostureOption::Turned(v)
                    }
                },
            );
        });
    }
    if matches!(
        scene.support().map(|o| &o.kind),
        Some(ObjectKind::Wheelchair { .. })
    ) {
        let mut armrests = scene.person.posture == PostureOption::ArmsOnArmrests;
        if ui
            .checkbox(&mut armrests, "Forearms on the arm rests")
            .on_hover_text("Otherwise the forearms rest on the overlap table")
            .changed()
        {
            state.edit("Change the posture", None, |d| {
                d.scene.person.posture = if armrests {
                    PostureOption::ArmsOnArmrests
                } else {
                    PostureOption::Default
                }
            });
        }
    }
    if let Some(o) = state.layout().outcome.as_ref() {
        if ui
            .button("Check the result for other sizes")
            .on_hover_text("Goals the result's configurations reach for each preset body")
            .clicked()
        {
            let l = state.layout();
            state.size_check = Some(
                crate::app::engine::check_sizes(
                    &o.document.scene,
                    l.path.as_ref(),
                    &o.task,
                    o.document.person_offset,
                    &o.result,
                )
                .map(|rows| {
                    rows.iter()
                        .map(|b| {
                            format!(
                                "{}: {} of {} goals",
                                b.person,
                                b.goals_reached.len(),
                                o.result.configs.first().map_or(0, |c| c.jlwki.len())
                            )
                        })
                        .collect::<Vec<_>>()
                        .join("\n")
                }),
            );
        }
        match &state.size_check {
            Some(Ok(text)) => {
                ui.label(RichText::new(text).small());
            }
            Some(Err(e)) => {
                ui.colored_label(egui::Color32::LIGHT_RED, e);
            }
            None => {}
        }
    }

    section(ui, "SUPPORT");
    let supports: Vec<String> = scene
        .objects
        .iter()
        .filter(|o| {
            matches!(
                o.kind,
                ObjectKind::Bed { .. } | ObjectKind::Wheelchair { .. }
            )
        })
        .map(|o| o.name.clone())
        .collect();
    ui.horizontal(|ui| {
        let label = ui.label("Lies / sits on");
        let mut on = scene.person.on.clone();
        egui::ComboBox::from_id_salt("person_on")
            .selected_text(&on)
            .show_ui(ui, |ui| {
                for s in &supports {
                    ui.selectable_value(&mut on, s.clone(), s);
                }
            })
            .response
            .labelled_by(label.id);
        if on != scene.person.on {
            state.edit("Move the person", None, |d| d.scene.person.on = on);
        }
    });

    section(ui, "POSE (VIEW AND RUN)");
    grid(ui, "person_pose", |ui| {
        slider_field(
            ui,
            state,
            "Offset along",
            doc.person_offset.x,
            -0.3..=0.3,
            " m",
            3,
            "person.dx",
            |d, v| d.person_offset.x = v,
        );
        slider_field(
            ui,
            state,
            "Offset across",
            doc.person_offset.y,
            -0.2..=0.2,
            " m",
            3,
            "person.dy",
            |d, v| d.person_offset.y = v,
        );
        let [lo, hi] = scene.person.neck_yaw_deg;
        let single = scene.free_neck_yaw.len() <= 1;
        slider_field(
            ui,
            state,
            "Neck yaw",
            doc.view_neck_yaw.to_degrees(),
            lo.min(hi)..=hi.max(lo),
            "°",
            1,
            "person.neck",
            move |d, v| {
                d.view_neck_yaw = v.to_radians();
                if single {
                    d.scene.free_neck_yaw = vec![v.to_radians()];
                }
            },
        );
    });
    ui.label(
        RichText::new(if scene.free_neck_yaw.len() <= 1 {
            "The run uses this offset and neck yaw."
        } else {
            "The run uses this offset; the neck yaw samples below are all scored (the slider only turns the head in the view)."
        })
        .small()
        .weak(),
    );

    section(ui, "UNCERTAINTY (SCENE FILE)");
    // Each uncertainty range is a [min, max] pair of the person spec.
    struct RangeRow {
        name: &'static str,
        unit: &'static str,
        field: fn(&mut crate::world::PersonSpec) -> &mut [f64; 2],
        limits: RangeInclusive<f64>,
        speed: f64,
        decimals: usize,
        key: &'static str,
    }
    let rows = [
        RangeRow {
            name: "Offset along",
            unit: "m",
            field: |p| &mut p.offset_x,
            limits: -1.0..=1.0,
            speed: 0.005,
            decimals: 3,
            key: "ox",
        },
        RangeRow {
            name: "Offset across",
            unit: "m",
            field: |p| &mut p.offset_y,
            limits: -1.0..=1.0,
            speed: 0.005,
            decimals: 3,
            key: "oy",
        },
        RangeRow {
            name: "Neck yaw",
            unit: "°",
            field: |p| &mut p.neck_yaw_deg,
            limits: -90.0..=90.0,
            speed: 1.0,
            decimals: 1,
            key: "ny",
        },
    ];
    grid(ui, "person_ranges", |ui| {
        for row in rows {
            let current = *(row.field)(&mut scene.person.clone());
            for (idx, end) in [(0usize, "min"), (1, "max")] {
                let field = row.field;
                num_field(
                    ui,
                    state,
                    &format!("{} {end} ({})", row.name, row.unit),
                    current[idx],
                    row.limits.clone(),
                    row.speed,
                    row.decimals,
                    &format!("{}{idx}", row.key),
                    move |d, v| field(&mut d.scene.person)[idx] = v,
                );
            }
        }
    });
    let samples: Vec<String> = scene
        .free_neck_yaw
        .iter()
        .map(|r| format!("{:.0}°", r.to_degrees()))
        .collect();
    ui.label(
        RichText::new(format!(
            "Neck yaw samples scored by TOC: {}",
            samples.join(", ")
        ))
        .small(),
    );
}

fn room_inspector(ui: &mut egui::Ui, state: &mut AppState) {
    let scene = state.scene().clone();
    ui.label(RichText::new("Room").heading().size(17.0));
    section(ui, "FLOOR (m)");
    grid(ui, "room", |ui| {
        for (label, axis, idx) in [
            ("x min", 0usize, 0usize),
            ("x max", 0, 1),
            ("y min", 1, 0),
            ("y max", 1, 1),
        ] {
            let v = if axis == 0 {
                scene.room.floor_x[idx]
            } else {
                scene.room.floor_y[idx]
            };
            num_field(
                ui,
                state,
                label,
                v,
                -50.0..=50.0,
                0.05,
                2,
                &format!("room.{label}"),
                move |d, v| {
                    if axis == 0 {
                        d.scene.room.floor_x[idx] = v;
                    } else {
                        d.scene.room.floor_y[idx] = v;
                    }
                },
            );
        }
    });
    section(ui, "DESCRIPTION");
    let mut name = scene.name.clone();
    let r = ui.add(egui::TextEdit::singleline(&mut name).hint_text("scene name"));
    if r.changed() {
        state.edit("Rename the scene", Some("scene.name"), |d| {
            d.scene.name = name
        });
    }
    let mut desc = scene.description.clone();
    let r = ui.add(
        egui::TextEdit::multiline(&mut desc)
            .desired_rows(3)
            .hint_text("description"),
    );
    if r.changed() {
        state.edit("Edit the description", Some("scene.description"), |d| {
            d.scene.description = desc
        });
    }
}

fn robot_inspector(ui: &mut egui::Ui, state: &mut AppState) {
    let scene = state.scene().clone();
    ui.label(RichText::new("Robot").heading().size(17.0));
    let current = match (&scene.robot.profile, &scene.robot.urdf) {
        (Some(p), _) => p.clone(),
        (None, Some(u)) => format!("URDF: {u}"),
        (None, None) => "pr2".to_string(),
    };
    let mut picked = None;
    egui::ComboBox::from_label("profile")
        .selected_text(current.as_str())
        .width(170.0)
        .show_ui(ui, |ui| {
            for name in crate::robot::RobotProfile::builtin_names() {
                if ui.selectable_label(current == name, name).clicked() && current != name {
                    picked = Some(name);
                }
            }
        })
        .response
        .on_hover_text(
            "The robot TOC plans for: its profile (assets/robots/<name>/robot.ron). \
             Stretch, Panda and JACO2 need scripts/fetch-robots.sh once.",
        );
    if let Some(name) = picked {
        state.pick_robot(name);
    }
    if let Some((name, _)) = &state.robot_pick {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.label(RichText::new(format!("loading {name}…")).weak());
        });
    }
    if let Ok(p) =
        crate::robot::RobotProfile::resolve(scene.robot.profile.as_deref().unwrap_or("pr2"), None)
    {
        ui.label(RichText::new(p.profile.description).weak());
    }
    if scene.robot.mount.is_some() {
        ui.label(
            RichText::new(format!(
                "Mounted on the {}: the region below is in its frame, and the torso range is the mount's height.",
                scene.robot.mount.as_deref().unwrap_or_default()
            ))
            .small()
            .weak(),
        );
    }
    section(ui, "SEARCH REGION OF THE BASE (m)");
    grid(ui, "robot", |ui| {
        for (label, which, idx) in [
            ("base x min", 0usize, 0usize),
            ("base x max", 0, 1),
            ("base y min", 1, 0),
            ("base y max", 1, 1),
            ("torso min", 2, 0),
            ("torso max", 2, 1),
        ] {
            let v = match which {
                0 => scene.robot.base_x[idx],
                1 => scene.robot.base_y[idx],
                _ => scene.robot.torso[idx],
            };
            // The PR2's torso lift is 0…0.33 m; other robots' torso (or mount height) range
            // is checked against their profile when a run starts.
            let top = if scene.robot.profile.is_none() {
                0.33
            } else {
                2.0
            };
            let range = if which == 2 { 0.0..=top } else { -50.0..=50.0 };
            num_field(
                ui,
                state,
                label,
                v,
                range,
                0.01,
                2,
                &format!("robot.{label}"),
                move |d, v| match which {
                    0 => d.scene.robot.base_x[idx] = v,
                    1 => d.scene.robot.base_y[idx] = v,
                    _ => d.scene.robot.torso[idx] = v,
                },
            );
        }
    });
    ui.label(
        RichText::new("The blue outline on the floor: TOC searches base positions inside it.")
            .small()
            .weak(),
    );
}

/// What the optimisation will vary and what it cannot control, at a glance.
fn scene_summary(ui: &mut egui::Ui, state: &AppState) {
    let scene = state.scene();
    section(ui, "WHAT TOC MAY CHANGE");
    let r = &scene.robot;
    let mut rows: Vec<(String, String)> = vec![
        (
            "robot base".into(),
            format!(
                "x {:.1}…{:.1} m, y {:.1}…{:.1} m, any yaw",
                r.base_x[0], r.base_x[1], r.base_y[0], r.base_y[1]
            ),
        ),
        (
            "torso lift".into(),
            format!("{:.2}…{:.2} m", r.torso[0], r.torso[1]),
        ),
    ];
    for d in scene.controllable_dofs() {
        let range = if d.unit == "rad" {
            format!("{:.0}…{:.0}°", d.min.to_degrees(), d.max.to_degrees())
        } else {
            format!("{:.2}…{:.2} {}", d.min, d.max, d.unit)
        };
        rows.push((d.name.clone(), range));
    }
    egui::Grid::new("summary_dofs")
        .num_columns(2)
        .spacing([10.0, 3.0])
        .show(ui, |ui| {
            for (k, v) in rows {
                ui.label(RichText::new(k).small().strong());
                ui.label(RichText::new(v).small());
                ui.end_row();
            }
        });
    section(ui, "WHAT IT CANNOT");
    let p = &scene.person;
    let mut notes = vec![format!(
        "person on \"{}\", offset x {:.2}…{:.2} m, y {:.2}…{:.2} m",
        p.on, p.offset_x[0], p.offset_x[1], p.offset_y[0], p.offset_y[1]
    )];
    for (name, n) in scene.uncontrollable_objects() {
        notes.push(format!("\"{name}\" may stand at {n} places"));
    }
    let fixed = scene
        .objects
        .iter()
        .filter(|o| matches!(o.control, Control::Fixed))
        .count();
    notes.push(format!("{fixed} fixed object(s)"));
    for n in notes {
        ui.label(RichText::new(format!("• {n}")).small());
    }
}

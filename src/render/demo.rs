//! A fixed demo draw list (a room corner with a bed, a lying figure, a ghost, arrows and a
//! heatmap) for benchmarks and smoke tests that need no scene file.

use super::{Arrow, DrawList, FloorHeatmap};
use crate::geometry::{PlacedShape, Pose, Shape};
use glam::{DQuat, DVec3};

fn boxed(list: &mut DrawList, c: [f64; 3], size: [f64; 3], color: [f32; 4]) {
    list.push(
        PlacedShape {
            pose: Pose::from_translation(DVec3::from_array(c)),
            shape: Shape::cuboid(size[0], size[1], size[2]),
        },
        color,
    );
}

fn capsule(list: &mut DrawList, a: DVec3, b: DVec3, r: f64, color: [f32; 4]) {
    let d = b - a;
    list.push(
        PlacedShape {
            pose: Pose::new(
                (a + b) * 0.5,
                DQuat::from_rotation_arc(DVec3::Z, d.normalize()),
            ),
            shape: Shape::Capsule {
                radius: r,
                half_height: d.length() * 0.5,
            },
        },
        color,
    );
}

pub fn demo_list() -> DrawList {
    let mut l = DrawList::default();
    let wall = [0.93, 0.92, 0.89, 1.0];
    boxed(&mut l, [0.0, 1.55, 1.25], [4.0, 0.1, 2.5], wall);
    boxed(&mut l, [-2.05, 0.0, 1.25], [0.1, 3.2, 2.5], wall);
    // Bed: frame, mattress, legs.
    let grey = [0.55, 0.56, 0.58, 1.0];
    boxed(&mut l, [0.0, 0.95, 0.35], [2.0, 0.9, 0.12], grey);
    for (x, y) in [(-0.95, 0.55), (0.95, 0.55), (-0.95, 1.35), (0.95, 1.35)] {
        boxed(&mut l, [x, y, 0.15], [0.06, 0.06, 0.3], grey);
    }
    boxed(
        &mut l,
        [0.0, 0.95, 0.5],
        [1.95, 0.85, 0.18],
        [0.62, 0.76, 0.9, 1.0],
    );
    // A lying figure.
    let skin = [0.87, 0.68, 0.55, 1.0];
    let cloth = [0.35, 0.45, 0.62, 1.0];
    l.push(
        PlacedShape {
            pose: Pose::from_translation(DVec3::new(-0.75, 0.95, 0.7)),
            shape: Shape::Sphere { radius: 0.1 },
        },
        skin,
    );
    capsule(
        &mut l,
        DVec3::new(-0.55, 0.95, 0.7),
        DVec3::new(0.0, 0.95, 0.7),
        0.14,
        cloth,
    );
    for y in [0.85, 1.05] {
        capsule(
            &mut l,
            DVec3::new(0.1, y, 0.66),
            DVec3::new(0.85, y, 0.66),
            0.07,
            cloth,
        );
    }
    // A robot-sized block and its ghost.
    boxed(
        &mut l,
        [0.2, -0.4, 0.6],
        [0.65, 0.65, 1.2],
        [0.3, 0.32, 0.36, 1.0],
    );
    boxed(
        &mut l,
        [-0.9, -0.3, 0.6],
        [0.65, 0.65, 1.2],
        [0.35, 0.75, 0.95, 0.35],
    );
    for (i, ok) in [true, true, false].into_iter().enumerate() {
        let x = -0.7 + 0.08 * i as f64;
        l.arrows.push(Arrow {
            from: DVec3::new(x, 0.7, 0.95),
            to: DVec3::new(x, 0.85, 0.8),
            color: if ok {
                [0.15, 0.7, 0.25, 1.0]
            } else {
                [0.85, 0.15, 0.12, 1.0]
            },
        });
    }
    let (nx, ny) = (30, 10);
    l.floor_heatmap = Some(FloorHeatmap {
        x: [-1.5, 1.5],
        y: [-1.2, -0.2],
        nx,
        ny,
        values: (0..nx * ny)
            .map(|k| {
                let (i, j) = ((k % nx) as f64, (k / nx) as f64);
                (-(((i - 15.0) / 8.0).powi(2) + ((j - 7.0) / 4.0).powi(2))).exp()
            })
            .collect(),
        blocked: Vec::new(),
        vmin: 0.0,
        vmax: 1.0,
        label: "TOC score".into(),
    });
    l
}

//! Unit meshes, generated once per primitive type and scaled per instance.
//!
//! Every vertex carries a "cap" sign in `pos[3]`: the vertex shader moves it by
//! `cap · half_height` along z, so one unit capsule mesh (two hemispheres joined by a band)
//! serves capsules of any radius and length. Other meshes have cap = 0.

use bytemuck::{Pod, Zeroable};
use std::f32::consts::{PI, TAU};

#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    /// xyz position on the unit shape, w = cap sign (−1, 0, +1).
    pub pos: [f32; 4],
    /// Outward unit normal (w unused).
    pub normal: [f32; 4],
}

/// The primitive meshes, in the order of [`MeshKind`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MeshKind {
    /// Box from −1 to 1 on each axis (scale = half extents).
    Cube,
    /// Radius 1 (scale = radius).
    Sphere,
    /// Radius 1, z from −1 to 1 (scale = radius, radius, half height).
    Cylinder,
    /// Radius 1 hemispheres shifted by ±half height (scale = radius; shift per instance).
    Capsule,
    /// Base of radius 1 at z = 0, apex at z = 1 (arrow heads).
    Cone,
}

impl MeshKind {
    pub const ALL: [MeshKind; 5] = [
        MeshKind::Cube,
        MeshKind::Sphere,
        MeshKind::Cylinder,
        MeshKind::Capsule,
        MeshKind::Cone,
    ];
}

#[derive(Debug, Clone, Default)]
pub struct MeshData {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
}

impl MeshData {
    fn vertex(&mut self, p: [f32; 3], cap: f32, n: [f32; 3]) -> u32 {
        self.vertices.push(Vertex {
            pos: [p[0], p[1], p[2], cap],
            normal: [n[0], n[1], n[2], 0.0],
        });
        (self.vertices.len() - 1) as u32
    }

    fn quad(&mut self, a: u32, b: u32, c: u32, d: u32) {
        // Counter-clockwise a→b→c→d seen from outside.
        self.indices.extend_from_slice(&[a, b, c, a, c, d]);
    }
}

/// Segments around the axis of round meshes (smooth at 1280×720 room views).
const SEGMENTS: usize = 40;
/// Latitude rings of a sphere (even, so a capsule splits at the equator).
const RINGS: usize = 20;

pub fn build(kind: MeshKind) -> MeshData {
    match kind {
        MeshKind::Cube => cube(),
        MeshKind::Sphere => sphere(false),
        MeshKind::Cylinder => cylinder(),
        MeshKind::Capsule => sphere(true),
        MeshKind::Cone => cone(),
    }
}

fn cube() -> MeshData {
    let mut m = MeshData::default();
    // For each face: normal axis, sign; the two tangent axes chosen so (u × v) = normal.
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let mut n = [0.0; 3];
            n[axis] = sign;
            let (ua, va) = ((axis + 1) % 3, (axis + 2) % 3);
            let corner = |su: f32, sv: f32| {
                let mut p = [0.0; 3];
                p[axis] = sign;
                p[ua] = su * sign;
                p[va] = sv;
                p
            };
            let a = m.vertex(corner(-1.0, -1.0), 0.0, n);
            let b = m.vertex(corner(1.0, -1.0), 0.0, n);
            let c = m.vertex(corner(1.0, 1.0), 0.0, n);
            let d = m.vertex(corner(-1.0, 1.0), 0.0, n);
            m.quad(a, b, c, d);
        }
    }
    m
}

/// A UV sphere; as a capsule its upper half carries cap +1 and its lower half −1, with the
/// equator ring doubled so the band between the hemispheres stretches with the half height.
fn sphere(capsule: bool) -> MeshData {
    let mut m = MeshData::default();
    let mut rows: Vec<(f32, f32)> = Vec::new(); // (polar angle from +z, cap)
    for r in 0..=RINGS {
        let theta = PI * r as f32 / RINGS as f32;
        if capsule && r == RINGS / 2 {
            rows.push((theta, 1.0));
            rows.push((theta, -1.0));
        } else {
            let cap = if !capsule {
                0.0
            } else if r < RINGS / 2 {
                1.0
            } else {
                -1.0
            };
            rows.push((theta, cap));
        }
    }
    let cols = SEGMENTS + 1;
    for &(theta, cap) in &rows {
        let (st, ct) = theta.sin_cos();
        for s in 0..cols {
            let phi = TAU * s as f32 / SEGMENTS as f32;
            let (sp, cp) = phi.sin_cos();
            let p = [st * cp, st * sp, ct];
            m.vertex(p, cap, p);
        }
    }
    for r in 0..rows.len() - 1 {
        for s in 0..SEGMENTS {
            let a = (r * cols + s) as u32;
            let b = a + 1;
            let c = a + cols as u32 + 1;
            let d = a + cols as u32;
            // Row r is above row r+1; going +phi is counter-clockwise seen from outside.
            if r == 0 {
                m.indices.extend_from_slice(&[a, d, c]);
            } else if r == rows.len() - 2 {
                m.indices.extend_from_slice(&[a, d, b]);
            } else {
                m.quad(a, d, c, b);
            }
        }
    }
    m
}

fn cylinder() -> MeshData {
    let mut m = MeshData::default();
    let cols = SEGMENTS + 1;
    let base = m.vertices.len() as u32;
    for z in [1.0f32, -1.0] {
        for s in 0..cols {
            let phi = TAU * s as f32 / SEGMENTS as f32;
            let (sp, cp) = phi.sin_cos();
            m.vertex([cp, sp, z], 0.0, [cp, sp, 0.0]);
        }
    }
    for s in 0..SEGMENTS as u32 {
        let a = base + s;
        m.quad(a, a + cols as u32, a + cols as u32 + 1, a + 1);
    }
    for z in [1.0f32, -1.0] {
        disc(&mut m, z, z);
    }
    m
}

/// A flat disc of radius 1 at height `z` facing `facing` (±1 along z).
fn disc(m: &mut MeshData, z: f32, facing: f32) {
    let centre = m.vertex([0.0, 0.0, z], 0.0, [0.0, 0.0, facing]);
    let first = m.vertices.len() as u32;
    for s in 0..SEGMENTS {
        let phi = TAU * s as f32 / SEGMENTS as f32;
        let (sp, cp) = phi.sin_cos();
        m.vertex([cp, sp, z], 0.0, [0.0, 0.0, facing]);
    }
    for s in 0..SEGMENTS as u32 {
        let a = first + s;
        let b = first + (s + 1) % SEGMENTS as u32;
        if facing > 0.0 {
            m.indices.extend_from_slice(&[centre, a, b]);
        } else {
            m.indices.extend_from_slice(&[centre, b, a]);
        }
    }
}

fn cone() -> MeshData {
    let mut m = MeshData::default();
    // Side normal of a cone with radius 1 and height 1: (cos φ, sin φ, 1)/√2.
    let k = std::f32::consts::FRAC_1_SQRT_2;
    for s in 0..SEGMENTS as u32 {
        let phi0 = TAU * s as f32 / SEGMENTS as f32;
        let phi1 = TAU * (s + 1) as f32 / SEGMENTS as f32;
        let mid = 0.5 * (phi0 + phi1);
        let a = m.vertex(
            [phi0.cos(), phi0.sin(), 0.0],
            0.0,
            [phi0.cos() * k, phi0.sin() * k, k],
        );
        let b = m.vertex(
            [phi1.cos(), phi1.sin(), 0.0],
            0.0,
            [phi1.cos() * k, phi1.sin() * k, k],
        );
        let apex = m.vertex([0.0, 0.0, 1.0], 0.0, [mid.cos() * k, mid.sin() * k, k]);
        m.indices.extend_from_slice(&[a, b, apex]);
    }
    disc(&mut m, 0.0, -1.0);
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sub(a: [f32; 4], b: [f32; 4], h: f32) -> [f32; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] + a[3] * h - b[2] - b[3] * h]
    }

    /// Every triangle is wound counter-clockwise seen from outside (agrees with the vertex
    /// normals), so back-face culling keeps the outside, for capsules of any length.
    #[test]
    fn triangles_face_outward() {
        for kind in MeshKind::ALL {
            let m = build(kind);
            assert_eq!(m.indices.len() % 3, 0);
            for h in [0.0f32, 0.7] {
                for t in m.indices.chunks(3) {
                    let [a, b, c] = [t[0], t[1], t[2]].map(|i| m.vertices[i as usize]);
                    let (e1, e2) = (sub(b.pos, a.pos, h), sub(c.pos, a.pos, h));
                    let n = [
                        e1[1] * e2[2] - e1[2] * e2[1],
                        e1[2] * e2[0] - e1[0] * e2[2],
                        e1[0] * e2[1] - e1[1] * e2[0],
                    ];
                    let area2 = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                    if area2 < 1e-9 {
                        continue; // a degenerate band quad when h = 0
                    }
                    let avg: f32 = [a, b, c]
                        .iter()
                        .map(|v| v.normal[0] * n[0] + v.normal[1] * n[1] + v.normal[2] * n[2])
                        .sum();
                    assert!(avg > 0.0, "{kind:?}: inward triangle {t:?}");
                }
            }
        }
    }

    #[test]
    fn unit_extents() {
        for kind in MeshKind::ALL {
            let m = build(kind);
            let max = m
                .vertices
                .iter()
                .map(|v| v.pos[0].abs().max(v.pos[1].abs()).max(v.pos[2].abs()))
                .fold(0.0f32, f32::max);
            assert!((max - 1.0).abs() < 1e-5, "{kind:?}: {max}");
            for v in &m.vertices {
                let n = v.normal;
                assert!(((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() - 1.0).abs() < 1e-5);
            }
        }
        let cap = build(MeshKind::Capsule);
        assert!(cap.vertices.iter().any(|v| v.pos[3] == 1.0));
        assert!(cap.vertices.iter().any(|v| v.pos[3] == -1.0));
        assert!(cap.vertices.iter().all(|v| v.pos[3] * v.pos[2] >= -1e-6));
    }
}

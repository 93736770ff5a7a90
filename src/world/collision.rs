//! Collision checking against the environment and the person.
//!
//! [`CollisionWorld`] holds every obstacle part and body part, inflated by a safety margin, in a
//! bounding-volume hierarchy (parry's `Bvh`). A query shape is a [`Collider`], built once per
//! robot link; a query at a pose computes the shape's world AABB, walks the BVH, rejects by
//! bounding spheres, and only then runs an exact test. Sphere, capsule and box pairs use
//! closed-form distances (box–box: parry's SAT); a cylinder is first tested as the capsule that
//! contains it and the capsule inside it, and only the thin band between goes to parry's GJK.
//! Queries do not allocate.

use glam::{DMat3, DQuat, DVec3};
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::math::Pose as Iso;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry3d_f64::query;
use parry3d_f64::shape::{self as pshape};

use super::furniture::Category;
use super::person::BodyFrame;
use super::scene::WorldInstance;
use crate::geometry::{Pose, Shape};

/// A query shape prepared for collision tests (parry shape + bounds), built once and reused.
#[derive(Debug, Clone)]
pub struct Collider {
    prim: Prim,
    /// Half extents of the shape's AABB in its own frame.
    local_half: DVec3,
    /// Radius of a sphere about the shape's origin that contains it.
    radius: f64,
}

#[derive(Debug, Clone, Copy)]
enum Prim {
    Ball(pshape::Ball),
    /// Along z from −half_height to +half_height.
    Capsule(pshape::Capsule, f64),
    Cuboid(pshape::Cuboid),
    /// parry's cylinders run along y; ours along z.
    Cylinder(pshape::Cylinder),
    /// A mesh's convex hull (registered once, see [`crate::geometry::hulls`]): its id and
    /// the half extents of its box.
    Hull(&'static crate::geometry::hulls::Hull, u32, DVec3),
}

/// Turns parry's y-axis cylinder into our z-axis one.
fn cylinder_fix() -> DQuat {
    DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2)
}

impl Collider {
    pub fn new(shape: &Shape) -> Collider {
        match *shape {
            Shape::Sphere { radius } => Collider {
                prim: Prim::Ball(pshape::Ball::new(radius)),
                local_half: DVec3::splat(radius),
                radius,
            },
            Shape::Capsule {
                radius,
                half_height,
            } => Collider {
                prim: Prim::Capsule(pshape::Capsule::new_z(half_height, radius), half_height),
                local_half: DVec3::new(radius, radius, half_height + radius),
                radius: radius + half_height,
            },
            Shape::Cuboid { half_extents } => Collider {
                prim: Prim::Cuboid(pshape::Cuboid::new(half_extents)),
                local_half: half_extents,
                radius: half_extents.length(),
            },
            Shape::Cylinder {
                radius,
                half_height,
            } => Collider {
                prim: Prim::Cylinder(pshape::Cylinder::new(half_height, radius)),
                local_half: DVec3::new(radius, radius, half_height),
                radius: (radius * radius + half_height * half_height).sqrt(),
            },
            Shape::Hull { id, half_extents } => match crate::geometry::hulls::get(id) {
                Some(h) => Collider {
                    prim: Prim::Hull(h, id, half_extents),
                    local_half: half_extents,
                    radius: h.radius.min(half_extents.length()),
                },
                // Not registered (cannot happen for loaded robots): its box, conservative.
                None => Collider::new(&Shape::Cuboid { half_extents }),
            },
        }
    }

    /// The shape this collider was built from.
    pub fn shape(&self) -> Shape {
        match self.prim {
            Prim::Ball(b) => Shape::Sphere { radius: b.radius },
            Prim::Capsule(c, hh) => Shape::Capsule {
                radius: c.radius,
                half_height: hh,
            },
            Prim::Cuboid(c) => Shape::Cuboid {
                half_extents: c.half_extents,
            },
            Prim::Cylinder(c) => Shape::Cylinder {
                radius: c.radius,
                half_height: c.half_height,
            },
            Prim::Hull(_, id, half_extents) => Shape::Hull { id, half_extents },
        }
    }

    /// Radius of the bounding sphere about the shape's origin.
    pub fn bounding_radius(&self) -> f64 {
        self.radius
    }

    /// The collider placed at `pose`: bounds and exact-test data, on the stack.
    pub(crate) fn placed(&self, pose: &Pose) -> Placed {
        let m = DMat3::from_quat(pose.rotation);
        let abs = DMat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
        let e = abs * self.local_half;
        let c = pose.translation;
        let (seg_a, seg_b) = match self.prim {
            Prim::Capsule(_, hh) => (c - m.z_axis * hh, c + m.z_axis * hh),
            Prim::Cylinder(cy) => (c - m.z_axis * cy.half_height, c + m.z_axis * cy.half_height),
            _ => (c, c),
        };
        let rotation = match self.prim {
            Prim::Cylinder(_) => pose.rotation * cylinder_fix(),
            _ => pose.rotation,
        };
        Placed {
            prim: self.prim,
            rot_t: m.transpose(),
            iso: Iso::from_parts(c, rotation),
            center: c,
            radius: self.radius,
            min: c - e,
            max: c + e,
            seg_a,
            seg_b,
            local_half: self.local_half,
        }
    }
}

/// A collider at a pose, ready for tests.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Placed {
    prim: Prim,
    /// Transpose of the shape's rotation matrix: world → shape frame.
    rot_t: DMat3,
    iso: Iso,
    pub(crate) center: DVec3,
    pub(crate) radius: f64,
    pub(crate) min: DVec3,
    pub(crate) max: DVec3,
    /// Core segment of a sphere (a point) or capsule; axis of a cylinder (cap to cap).
    seg_a: DVec3,
    seg_b: DVec3,
    /// Half extents of the shape's box in its own frame (rotated by `rot_t`'s transpose).
    local_half: DVec3,
}

/// A shape reduced for closed-form tests: a swept sphere or a box.
#[derive(Clone, Copy)]
enum Core<'a> {
    Round {
        a: DVec3,
        b: DVec3,
        r: f64,
    },
    Box {
        center: DVec3,
        rot_t: &'a DMat3,
        half: DVec3,
    },
}

/// Two cores as (squared distance between their skeletons, sum of their radii): the
/// closed-form part of both the overlap test and the distance; `None` for two boxes.
#[inline]
fn core_separation(x: Core, y: Core) -> Option<(f64, f64)> {
    match (x, y) {
        (Core::Round { a, b, r }, Core::Round { a: c, b: d, r: s }) => {
            Some((segment_segment_distance_squared(a, b, c, d), r + s))
        }
        (
            Core::Round { a, b, r },
            Core::Box {
                center,
                rot_t,
                half,
            },
        )
        | (
            Core::Box {
                center,
                rot_t,
                half,
            },
            Core::Round { a, b, r },
        ) => Some((segment_box_distance_squared(a, b, center, rot_t, half), r)),
        (Core::Box { .. }, Core::Box { .. }) => None,
    }
}

/// Squared distance test between two cores: do they overlap (touching counts)?
#[inline]
fn cores_overlap(x: Core, y: Core) -> Option<bool> {
    core_separation(x, y).map(|(d2, r)| d2 <= r * r)
}

impl Placed {
    #[inline]
    fn aabb_overlaps(&self, o: &Placed) -> bool {
        self.min.cmple(o.max).all() && o.min.cmple(self.max).all()
    }

    #[inline]
    fn spheres_overlap(&self, o: &Placed) -> bool {
        let r = self.radius + o.radius;
        self.center.distance_squared(o.center) <= r * r
    }

    /// Exact overlap test (touching counts), after cheap rejections.
    #[inline]
    pub(crate) fn overlaps(&self, o: &Placed) -> bool {
        self.aabb_overlaps(o) && self.spheres_overlap(o) && self.exact(o)
    }

    fn exact(&self, o: &Placed) -> bool {
        // Outer cores contain the shapes, inner cores are contained in them; they coincide
        // except for cylinders.
        let (xo, xi) = self.cores();
        let (yo, yi) = o.cores();
        let hull = self.is_hull() || o.is_hull();
        match cores_overlap(xo, yo) {
            Some(false) => return false,
            Some(true) if !self.is_cylinder() && !o.is_cylinder() && !hull => return true,
            _ => {}
        }
        // A hull's core is its box, which is not inside it: only parry decides.
        if !hull && cores_overlap(xi, yi) == Some(true) {
            return true;
        }
        query::intersection_test(&self.iso, self.parry(), &o.iso, o.parry())
            .map(|r| r.intersecting)
            // Every pair of our primitives is supported; a refusal is treated as a hit.
            .unwrap_or(true)
    }

    /// Distance between the two shapes (0 when they overlap): closed form between swept
    /// spheres and boxes (a cylinder as its outer capsule, a little short of the truth),
    /// parry for two boxes or a hull.
    fn distance(&self, o: &Placed) -> f64 {
        let hull = self.is_hull() || o.is_hull();
        if !hull {
            let (x, _) = self.cores();
            let (y, _) = o.cores();
            if let Some((d2, r)) = core_separation(x, y) {
                return (d2.sqrt() - r).max(0.0);
            }
        }
        // Every pair of our primitives is supported; a refusal counts as touching.
        query::distance(&self.iso, self.parry(), &o.iso, o.parry())
            .map_or(0.0, |d| d.distance.max(0.0))
    }

    fn is_cylinder(&self) -> bool {
        matches!(self.prim, Prim::Cylinder(_))
    }

    fn is_hull(&self) -> bool {
        matches!(self.prim, Prim::Hull(..))
    }

    /// (outer, inner) closed-form stand-ins for the shape.
    #[inline]
    fn cores(&self) -> (Core<'_>, Core<'_>) {
        match self.prim {
            Prim::Ball(b) => {
                let c = Core::Round {
                    a: self.center,
                    b: self.center,
                    r: b.radius,
                };
                (c, c)
            }
            Prim::Capsule(cap, _) => {
                let c = Core::Round {
                    a: self.seg_a,
                    b: self.seg_b,
                    r: cap.radius,
                };
                (c, c)
            }
            Prim::Cuboid(cu) => {
                let c = Core::Box {
                    center: self.center,
                    rot_t: &self.rot_t,
                    half: cu.half_extents,
                };
                (c, c)
            }
            Prim::Hull(_, _, half) => {
                let c = Core::Box {
                    center: self.center,
                    rot_t: &self.rot_t,
                    half,
                };
                (c, c)
            }
            Prim::Cylinder(cy) => {
                let (r, hh) = (cy.radius, cy.half_height);
                let outer = Core::Round {
                    a: self.seg_a,
                    b: self.seg_b,
                    r,
                };
                // The capsule inside: radius min(r, hh), core shortened so its caps stay in.
                let k = if hh > r { (hh - r) / hh } else { 0.0 };
                let half = (self.seg_b - self.seg_a) * 0.5 * k;
                let inner = Core::Round {
                    a: self.center - half,
                    b: self.center + half,
                    r: r.min(hh),
                };
                (outer, inner)
            }
        }
    }

    fn parry(&self) -> &dyn pshape::Shape {
        match &self.prim {
            Prim::Ball(b) => b,
            Prim::Capsule(c, _) => c,
            Prim::Cuboid(c) => c,
            Prim::Cylinder(c) => c,
            Prim::Hull(h, ..) => &h.poly,
        }
    }
}

/// Squared distance from the segment [a, b] to a box at `center` whose world → box rotation
/// is `rot_t`.
///
/// In the box frame the squared distance along the segment, f(t), is a convex piecewise
/// quadratic; its pieces change where a coordinate crosses a face plane. The minimum of each
/// piece is found in closed form.
pub(crate) fn segment_box_distance_squared(
    a: DVec3,
    b: DVec3,
    center: DVec3,
    rot_t: &DMat3,
    half: DVec3,
) -> f64 {
    let p = *rot_t * (a - center);
    let d = *rot_t * (b - a);
    let (p, d, h) = (p.to_array(), d.to_array(), half.to_array());
    let f = |t: f64| -> f64 {
        let mut s = 0.0;
        for k in 0..3 {
            let e = (p[k] + t * d[k]).abs() - h[k];
            if e > 0.0 {
                s += e * e;
            }
        }
        s
    };
    // Breakpoints in (0, 1), sorted, bracketed by 0 and 1.
    let mut ts = [0.0f64; 8];
    let mut n = 1;
    for k in 0..3 {
        if d[k] != 0.0 {
            for plane in [-h[k], h[k]] {
                let t = (plane - p[k]) / d[k];
                if t > 0.0 && t < 1.0 {
                    ts[n] = t;
                    n += 1;
                }
            }
        }
    }
    ts[n] = 1.0;
    n += 1;
    ts[1..n - 1].sort_unstable_by(f64::total_cmp);
    let mut best = f(0.0).min(f(1.0));
    for w in 0..n - 1 {
        let (lo, hi) = (ts[w], ts[w + 1]);
        if hi <= lo {
            continue;
        }
        // On this piece each coordinate is either inside its slab or past one fixed face.
        let mid = 0.5 * (lo + hi);
        let (mut qa, mut qb) = (0.0, 0.0);
        for k in 0..3 {
            let x = p[k] + mid * d[k];
            if x.abs() > h[k] {
                let face = h[k].copysign(x);
                // (p + t d − face)²: t² d² + 2 t d (p − face) + …
                qa += d[k] * d[k];
                qb += 2.0 * d[k] * (p[k] - face);
            }
        }
        if qa > 0.0 {
            let t = (-qb / (2.0 * qa)).clamp(lo, hi);
            best = best.min(f(t));
        }
    }
    best
}

/// Squared distance between segments [p1, q1] and [p2, q2] (either may be a point).
pub(crate) fn segment_segment_distance_squared(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> f64 {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.length_squared();
    let e = d2.length_squared();
    let f = d2.dot(r);
    const EPS: f64 = 1e-18;
    let (s, t);
    if a <= EPS && e <= EPS {
        return r.length_squared();
    }
    if a <= EPS {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(r);
        if e <= EPS {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > EPS {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    let c1 = p1 + d1 * s;
    let c2 = p2 + d2 * t;
    c1.distance_squared(c2)
}

/// Does the shape `q`, grown by `m`, meet the room solid? See [`super::room`] for the method
/// and its guarantee. No allocation.
pub(crate) fn room_overlaps(room: &super::room::RoomSolid, q: &Placed, m: f64) -> bool {
    let r = q.radius + m;
    let cell = room.cell(q.center);
    if let Some(i) = cell {
        if room.is_interior(i) {
            return true;
        }
        if room.clear_any(i) > r {
            return false;
        }
    }
    let grow = DVec3::splat(m);
    let (lo, hi) = (q.min - grow, q.max + grow);
    if !(lo.cmple(room.max).all() && room.min.cmple(hi).all()) {
        return false;
    }
    let hit = room.any_triangle_near(lo, hi, |t| {
        // Outside the shape's box grown by m along one of its axes, or farther from its
        // centre than its bounding radius: not within m.
        if triangle_outside_box(q, t, m) || point_triangle_distance_squared(q.center, t) > r * r {
            return false;
        }
        let tri = pshape::Triangle::new(t[0], t[1], t[2]);
        match query::closest_points(&q.iso, q.parry(), &Iso::IDENTITY, &tri, m) {
            Ok(query::ClosestPoints::Disjoint) => false,
            // Touching, within the margin, or unsupported (counted as a hit).
            _ => true,
        }
    });
    if hit {
        return true;
    }
    let Some(i) = cell else {
        return false;
    };
    let near_interior = room.clear_interior(i) <= r;
    let check_voxels = room.in_band(i) || m < super::room::sealed_hole_width(room.voxel()) / 2.0;
    if near_interior && check_voxels {
        let half = room.voxel() / 2.0;
        let cube = Collider::new(&Shape::Cuboid {
            half_extents: DVec3::splat(half),
        });
        let reach = r + half * 3f64.sqrt();
        return room.any_interior_in(lo, hi, |c| {
            c.distance(q.center) <= reach
                && cube.placed(&Pose::from_translation(c)).distance(q) <= m
        });
    }
    false
}

/// Do all three corners of `t` lie beyond one face of `q`'s box grown by `grow` (a separating
/// axis: the triangle is farther than `grow` from the shape)?
#[inline]
fn triangle_outside_box(q: &Placed, t: &[DVec3; 3], grow: f64) -> bool {
    let h = q.local_half + DVec3::splat(grow);
    let a = q.rot_t * (t[0] - q.center);
    let b = q.rot_t * (t[1] - q.center);
    let c = q.rot_t * (t[2] - q.center);
    let lo = a.min(b).min(c);
    let hi = a.max(b).max(c);
    lo.cmpgt(h).any() || hi.cmplt(-h).any()
}

/// Squared distance from `p` to the triangle `t` (Ericson, Real-Time Collision Detection
/// 5.1.5: the closest point by Voronoi regions).
#[inline]
pub(crate) fn point_triangle_distance_squared(p: DVec3, t: &[DVec3; 3]) -> f64 {
    let [a, b, c] = *t;
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.length_squared();
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return bp.length_squared();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (p - (a + ab * v)).length_squared();
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return cp.length_squared();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (p - (a + ac * w)).length_squared();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (p - (b + (c - b) * w)).length_squared();
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    (p - (a + ab * v + ac * w)).length_squared()
}

/// Distance (m) from `q` to the room's surface grown by `m`, or `cap` if nothing is nearer.
fn room_distance(room: &super::room::RoomSolid, q: &Placed, m: f64, cap: f64) -> f64 {
    let r = q.radius + m;
    if let Some(i) = room.cell(q.center) {
        if room.is_interior(i) {
            return 0.0;
        }
        if room.clear_any(i) - r >= cap {
            return cap;
        }
    }
    let grow = DVec3::splat(m + cap);
    let (lo, hi) = (q.min - grow, q.max + grow);
    if !(lo.cmple(room.max).all() && room.min.cmple(hi).all()) {
        return cap;
    }
    let mut best = cap;
    room.any_triangle_near(lo, hi, |t| {
        let reach = r + best;
        if triangle_outside_box(q, t, m + best)
            || point_triangle_distance_squared(q.center, t) >= reach * reach
        {
            return false;
        }
        let tri = pshape::Triangle::new(t[0], t[1], t[2]);
        let d =
            query::distance(&q.iso, q.parry(), &Iso::IDENTITY, &tri).map_or(0.0, |d| d.distance);
        best = best.min((d - m).max(0.0));
        best <= 0.0
    });
    if best > 0.0 && room_overlaps(room, q, m) {
        return 0.0;
    }
    best
}

/// What a world item belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ItemOwner {
    /// Index into [`WorldInstance::obstacles`].
    Obstacle(usize),
    /// A body segment of the person.
    Person(BodyFrame),
}

/// The first world item a query overlaps, for messages and the editor.
#[derive(Debug, Clone, PartialEq)]
pub struct Hit {
    pub owner: ItemOwner,
    /// Obstacle name, or "person".
    pub name: String,
    pub category: Option<Category>,
}

/// The environment and the person as inflated solids, ready for queries.
#[derive(Debug, Clone)]
pub struct CollisionWorld {
    items: Vec<Placed>,
    /// Mesh rooms (obstacle index, solid), checked after the primitives; item index
    /// `items.len() + k`.
    rooms: Vec<(usize, std::sync::Arc<super::room::RoomSolid>)>,
    owners: Vec<ItemOwner>,
    names: Vec<(String, Category)>,
    bvh: Bvh,
    /// Union of every item's AABB (empty world: min > max).
    min: DVec3,
    max: DVec3,
    margin: f64,
}

impl CollisionWorld {
    /// A world with nothing in it: only the robot's own body can be hit.
    pub fn empty() -> CollisionWorld {
        CollisionWorld {
            items: Vec::new(),
            rooms: Vec::new(),
            owners: Vec::new(),
            names: Vec::new(),
            bvh: Bvh::from_leaves(BvhBuildStrategy::Binned, &[]),
            min: DVec3::splat(f64::INFINITY),
            max: DVec3::splat(f64::NEG_INFINITY),
            margin: 0.0,
        }
    }

    /// Every obstacle and body part inflated by `margin` (m).
    pub fn new(world: &WorldInstance, margin: f64) -> CollisionWorld {
        CollisionWorld::with_margins(world, margin, margin)
    }

    /// Separate margins for the environment and for the person (e.g. a smaller one near the
    /// face, where tools have to come close).
    pub fn with_margins(
        world: &WorldInstance,
        environment_margin: f64,
        person_margin: f64,
    ) -> CollisionWorld {
        CollisionWorld::with_part_margins(world, environment_margin, &|_| person_margin)
    }

    /// A margin per body segment: tasks that touch the face need the head at its true size
    /// while the rest of the body keeps its safety margin.
    pub fn with_part_margins(
        world: &WorldInstance,
        environment_margin: f64,
        person_margin: &dyn Fn(BodyFrame) -> f64,
    ) -> CollisionWorld {
        let mut items = Vec::new();
        let mut owners = Vec::new();
        for (i, o) in world.obstacles.iter().enumerate() {
            for p in &o.parts {
                items.push(Collider::new(&p.shape.inflated(environment_margin)).placed(&p.pose));
                owners.push(ItemOwner::Obstacle(i));
            }
        }
        for (f, p) in &world.person.parts {
            items.push(Collider::new(&p.shape.inflated(person_margin(*f))).placed(&p.pose));
            owners.push(ItemOwner::Person(*f));
        }
        let aabbs: Vec<Aabb> = items.iter().map(|it| Aabb::new(it.min, it.max)).collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &aabbs);
        let mut min = DVec3::splat(f64::INFINITY);
        let mut max = DVec3::splat(f64::NEG_INFINITY);
        for it in &items {
            min = min.min(it.min);
            max = max.max(it.max);
        }
        let mut rooms = Vec::new();
        for (i, o) in world.obstacles.iter().enumerate() {
            if let Some(m) = &o.mesh {
                owners.push(ItemOwner::Obstacle(i));
                min = min.min(m.0.min - DVec3::splat(environment_margin));
                max = max.max(m.0.max + DVec3::splat(environment_margin));
                rooms.push((i, m.0.clone()));
            }
        }
        CollisionWorld {
            items,
            rooms,
            owners,
            names: world
                .obstacles
                .iter()
                .map(|o| (o.name.clone(), o.category))
                .collect(),
            bvh,
            min,
            max,
            margin: environment_margin,
        }
    }

    /// The environment margin this world was built with.
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// Number of solids (obstacle parts + body parts + mesh rooms).
    pub fn len(&self) -> usize {
        self.items.len() + self.rooms.len()
    }

    pub fn is_empty(&self) -> bool {
        self.items.is_empty() && self.rooms.is_empty()
    }

    /// The mesh rooms in this world.
    pub fn rooms(&self) -> impl Iterator<Item = &super::room::RoomSolid> {
        self.rooms.iter().map(|(_, r)| r.as_ref())
    }

    /// Does the collider at `pose` overlap anything?
    pub fn intersects(&self, collider: &Collider, pose: &Pose) -> bool {
        self.first_item(&collider.placed(pose)).is_some()
    }

    /// Index of the first item the collider at `pose` overlaps (as fast as
    /// [`CollisionWorld::intersects`]); [`CollisionWorld::item_label`] names it.
    pub fn first_hit(&self, collider: &Collider, pose: &Pose) -> Option<usize> {
        self.first_item(&collider.placed(pose))
    }

    /// Which scene object or body part item `i` belongs to.
    pub fn item_owner(&self, i: usize) -> Option<ItemOwner> {
        self.owners.get(i).copied()
    }

    /// Item `i` in words, for messages: "the bed", "the person's left forearm".
    pub fn item_label(&self, i: usize) -> String {
        match self.owners.get(i) {
            Some(ItemOwner::Obstacle(o)) if i >= self.items.len() => {
                let file = &self.rooms[i - self.items.len()].1.file;
                let short = std::path::Path::new(file)
                    .file_name()
                    .map_or(file.clone(), |f| f.to_string_lossy().into_owned());
                format!("the room mesh {short} (\"{}\")", self.names[*o].0)
            }
            Some(ItemOwner::Obstacle(o)) => format!("the {}", self.names[*o].0),
            Some(ItemOwner::Person(f)) => format!("the person's {}", f.name().replace('_', " ")),
            None => "the room".to_string(),
        }
    }

    /// The first item the collider at `pose` overlaps (a slower, descriptive query).
    pub fn hit(&self, collider: &Collider, pose: &Pose) -> Option<Hit> {
        let i = self.first_item(&collider.placed(pose))?;
        let owner = self.owners[i];
        Some(match owner {
            ItemOwner::Obstacle(o) => Hit {
                owner,
                name: self.names[o].0.clone(),
                category: Some(self.names[o].1),
            },
            ItemOwner::Person(_) => Hit {
                owner,
                name: "person".to_string(),
                category: None,
            },
        })
    }

    /// Index of the first overlapping item, if any.
    #[inline]
    pub(crate) fn first_item(&self, q: &Placed) -> Option<usize> {
        if !(q.min.cmple(self.max).all() && self.min.cmple(q.max).all()) {
            return None;
        }
        let aabb = Aabb::new(q.min, q.max);
        if let Some(i) = self
            .bvh
            .intersect_aabb(&aabb)
            .map(|i| i as usize)
            .find(|&i| self.items[i].overlaps(q))
        {
            return Some(i);
        }
        self.rooms
            .iter()
            .position(|(_, r)| room_overlaps(r, q, self.margin + r.simplify_error))
            .map(|k| self.items.len() + k)
    }

    /// The closest distance (m) between the collider at `pose` and the world's items (their
    /// inflated surfaces), or `cap` when nothing is nearer than `cap`; 0 when they touch.
    /// Only items whose boxes come within `cap` are measured.
    pub fn distance(&self, collider: &Collider, pose: &Pose, cap: f64) -> f64 {
        self.placed_distance(&collider.placed(pose), cap)
    }

    pub(crate) fn placed_distance(&self, q: &Placed, cap: f64) -> f64 {
        let (lo, hi) = (q.min - DVec3::splat(cap), q.max + DVec3::splat(cap));
        if !(lo.cmple(self.max).all() && self.min.cmple(hi).all()) {
            return cap;
        }
        let mut best = cap;
        for i in self.bvh.intersect_aabb(&Aabb::new(lo, hi)) {
            let it = &self.items[i as usize];
            // Bounding spheres farther apart than the best so far cannot beat it.
            if it.center.distance(q.center) - it.radius - q.radius >= best {
                continue;
            }
            best = best.min(it.distance(q));
            if best <= 0.0 {
                return 0.0;
            }
        }
        for (_, r) in &self.rooms {
            best = best.min(room_distance(r, q, self.margin + r.simplify_error, best));
            if best <= 0.0 {
                return 0.0;
            }
        }
        best
    }

    /// Is a point-like sphere at `p` with radius `r` clear of everything? (For quick probes.)
    pub fn sphere_intersects(&self, p: DVec3, r: f64) -> bool {
        self.intersects(
            &Collider::new(&Shape::Sphere { radius: r }),
            &Pose::from_translation(p),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hull is tested as itself, not as its box: an octahedron's hull holds its centre and
    /// the inside of its faces, but not the corners of its bounding box.
    #[test]
    fn a_hull_collides_as_the_hull_not_its_box() {
        let pts: Vec<DVec3> = [
            DVec3::X,
            -DVec3::X,
            DVec3::Y,
            -DVec3::Y,
            DVec3::Z,
            -DVec3::Z,
        ]
        .map(|v| v * 0.2)
        .to_vec();
        let id = crate::geometry::hulls::register("test octahedron 0.2", &pts).unwrap();
        let hull = Collider::new(&Shape::Hull {
            id,
            half_extents: DVec3::splat(0.2),
        });
        let pose = Pose::from_xyz_rpy([0.5, -0.3, 1.0], [0.3, -0.2, 0.7]);
        let h = hull.placed(&pose);
        let probe = Collider::new(&Shape::Sphere { radius: 0.01 });
        let at = |local: DVec3| probe.placed(&Pose::from_translation(pose.transform_point(local)));
        assert!(h.overlaps(&at(DVec3::ZERO)), "centre");
        assert!(
            h.overlaps(&at(DVec3::new(0.06, 0.06, 0.06))),
            "inside a face"
        );
        // A box corner: inside the bounding box, 0.1 m from the hull.
        assert!(!h.overlaps(&at(DVec3::splat(0.18))), "box corner");
        assert!(
            !h.overlaps(&at(DVec3::new(0.1, 0.1, 0.1) * 1.2)),
            "just outside a face"
        );
        // The same key gives the same hull.
        assert_eq!(
            crate::geometry::hulls::register("test octahedron 0.2", &pts),
            Some(id)
        );
    }

    /// Deepest penetration (m, ≥ 0) of any body part into any of `parts`.
    fn deepest(
        person: &super::super::PersonInstance,
        parts: &[crate::geometry::PlacedShape],
    ) -> (f64, String) {
        let mut worst = (0.0, String::new());
        for (frame, part) in &person.parts {
            let a = Collider::new(&part.shape).placed(&part.pose);
            for p in parts {
                let b = Collider::new(&p.shape).placed(&p.pose);
                if let Ok(Some(c)) = query::contact(&a.iso, a.parry(), &b.iso, b.parry(), 0.0)
                    && -c.dist > worst.0
                {
                    worst = (-c.dist, frame.name().to_string());
                }
            }
        }
        worst
    }

    /// Every body size lies on the bed at every head-rest angle and sits in the chair without
    /// sinking into them: at most 5 mm into the bed, and 1 cm into the seat cushion (the
    /// authors' seated thigh slopes 6° down toward the knee).
    #[test]
    fn people_rest_on_their_support_not_inside_it() {
        use super::super::furniture::{bed_parts, wheelchair_parts};
        use super::super::{Body, Posture, person};
        use glam::DVec2;
        for row in 0..4 {
            let body = Body::preset(row);
            for deg in (0..=75).step_by(5) {
                let a = (deg as f64).to_radians();
                let p = person::build(
                    &body,
                    Posture::Supine { headrest: a },
                    &Pose::IDENTITY,
                    DVec2::ZERO,
                    0.0,
                    0.0,
                    0.0,
                );
                let (d, part) = deepest(&p, &bed_parts(0.0, a));
                assert!(
                    d < 0.005,
                    "preset {row}, head rest {deg}°: the {part} is {:.1} cm inside the bed",
                    d * 100.0
                );
            }
            for posture in [Posture::Seated, Posture::SeatedArmrests] {
                let p = person::build(&body, posture, &Pose::IDENTITY, DVec2::ZERO, 0.0, 0.0, 0.0);
                let (d, part) = deepest(&p, &wheelchair_parts(false));

                assert!(
                    d < 0.01,
                    "preset {row}, {posture:?}: the {part} is {:.1} cm inside the chair",
                    d * 100.0
                );
            }
        }
    }

    #[test]
    fn point_triangle_distance_matches_parry() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let v = |rng: &mut rand_chacha::ChaCha8Rng| {
            DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
        };
        for _ in 0..3000 {
            let t = [v(&mut rng), v(&mut rng), v(&mut rng)];
            let p = v(&mut rng) * 1.5;
            let ours = point_triangle_distance_squared(p, &t).sqrt();
            let tri = pshape::Triangle::new(t[0], t[1], t[2]);
            let ball = pshape::Ball::new(0.0);
            let theirs = query::distance(&Iso::from_translation(p), &ball, &Iso::IDENTITY, &tri)
                .unwrap()
                .distance;
            assert!((ours - theirs).abs() < 1e-7, "ours {ours} parry {theirs}");
        }
    }

    #[test]
    fn segment_distance_known_values() {
        let d = segment_segment_distance_squared(
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.5, 1.0, -1.0),
            DVec3::new(0.5, 1.0, 1.0),
        );
        assert!((d - 1.0).abs() < 1e-12);
        // Parallel, overlapping in x.
        let d = segment_segment_distance_squared(
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.5, 0.0, 2.0),
            DVec3::new(1.5, 0.0, 2.0),
        );
        assert!((d - 4.0).abs() < 1e-12);
        // Point to segment end.
        let d = segment_segment_distance_squared(
            DVec3::new(3.0, 0.0, 0.0),
            DVec3::new(3.0, 0.0, 0.0),
            DVec3::ZERO,
            DVec3::X,
        );
        assert!((d - 4.0).abs() < 1e-12);
    }

    /// Closed-form tests agree with parry on random sphere/capsule/box pairs.
    #[test]
    fn fast_paths_agree_with_parry() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let random_shape = |rng: &mut rand_chacha::ChaCha8Rng| match rng.random_range(0..4) {
            0 => Shape::Sphere {
                radius: rng.random_range(0.05..0.3),
            },
            1 => Shape::Capsule {
                radius: rng.random_range(0.05..0.2),
                half_height: rng.random_range(0.0..0.4),
            },
            2 => Shape::Cylinder {
                radius: rng.random_range(0.03..0.2),
                half_height: rng.random_range(0.02..0.4),
            },
            _ => Shape::cuboid(
                rng.random_range(0.05..0.5),
                rng.random_range(0.05..0.5),
                rng.random_range(0.05..0.5),
            ),
        };
        let mut hits = 0;
        for _ in 0..6000 {
            let a = Collider::new(&random_shape(&mut rng));
            let b = Collider::new(&random_shape(&mut rng));
            let pose = |rng: &mut rand_chacha::ChaCha8Rng| {
                let q = DQuat::from_euler(
                    glam::EulerRot::XYZ,
                    rng.random_range(-3.0..3.0),
                    rng.random_range(-3.0..3.0),
                    rng.random_range(-3.0..3.0),
                );
                let t = DVec3::new(
                    rng.random_range(-0.6..0.6),
                    rng.random_range(-0.6..0.6),
                    rng.random_range(-0.6..0.6),
                );
                Pose::new(t, q)
            };
            let pa = a.placed(&pose(&mut rng));
            let pb = b.placed(&pose(&mut rng));
            let fast = pa.overlaps(&pb);
            let slow = query::intersection_test(&pa.iso, pa.parry(), &pb.iso, pb.parry())
                .unwrap()
                .intersecting;
            if fast != slow {
                // Disagreement is only acceptable at grazing contact.
                let d = query::distance(&pa.iso, pa.parry(), &pb.iso, pb.parry())
                    .unwrap()
                    .distance;
                assert!(d < 1e-6, "fast {fast} parry {slow} distance {d}");
            }
            hits += fast as usize;
        }
        assert!(hits > 300 && hits < 5000, "{hits}");
    }

    #[test]
    fn segment_box_distance_matches_parry() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for _ in 0..3000 {
            let half = DVec3::new(
                rng.random_range(0.02..0.5),
                rng.random_range(0.02..0.5),
                rng.random_range(0.02..0.5),
            );
            let iso = Iso::from_parts(
                DVec3::new(rng.random_range(-0.3..0.3), 0.1, -0.2),
                DQuat::from_euler(glam::EulerRot::ZYX, rng.random_range(-3.0..3.0), 0.4, -1.1),
            );
            let p = |rng: &mut rand_chacha::ChaCha8Rng| {
                DVec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                )
            };
            let a = p(&mut rng);
            let b = if rng.random_bool(0.1) { a } else { p(&mut rng) };
            let rot_t = DMat3::from_quat(iso.rotation).transpose();
            let ours = segment_box_distance_squared(a, b, iso.translation, &rot_t, half).sqrt();
            let seg = pshape::Segment::new(a, b);
            let theirs = query::distance(&Iso::IDENTITY, &seg, &iso, &pshape::Cuboid::new(half))
                .unwrap()
                .distance;
            assert!((ours - theirs).abs() < 1e-7, "ours {ours} parry {theirs}");
        }
    }
}

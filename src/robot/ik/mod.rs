//! Inverse kinematics: closed form by subproblem decomposition (the items of this module, also
//! reachable as `robot::geo_ik`), beside the PR2's complete analytic solver (file `pr2`,
//! [`super::Pr2ArmIk`]) and the numerical solver for any chain (file `numeric`,
//! [`super::NumericIk`]), which [`crate::robot`] re-exports.
//!
//! # Closed-form inverse kinematics by subproblem decomposition
//!
//! This follows the geometric approach of IK-Geo (Elias & Wen, 2022): a
//! serial chain of revolute joints is written in product-of-exponentials
//! (POE) form, and for kinematic families with enough intersecting or
//! parallel axes the inverse kinematics reduces to a short sequence of
//! canonical geometric subproblems, each solvable in closed form with a
//! handful of dot/cross products and one or two `atan2` calls.
//!
//! Everything on the solving path is allocation-free: solutions are returned
//! in small fixed arrays with a count, so the solvers can be called from a
//! sampling loop (e.g. a 7R arm with one joint swept over a grid) at a rate of
//! hundreds of thousands of poses per second.
//!
//! ## Conventions
//!
//! A chain of `N` revolute joints in its zero configuration is described by
//! unit axes `h[i]` and offsets, all expressed in the base frame (see
//! [`Poe`]). Angles are radians, lengths are whatever unit the offsets use
//! (metres in the tests). `rot(k, θ)` is the right-handed rotation about the
//! unit vector `k` by `θ`.
//!
//! ## Supported 6R families
//!
//! [`solve6`] handles chains with a spherical wrist (axes 4, 5, 6 meet at one
//! point) and either
//! * [`Family::Parallel23`]: axes 2 and 3 parallel (JACO2 6-DoF spherical
//!   wrist, Puma, many industrial arms), or
//! * [`Family::Intersect12`]: axes 1 and 2 intersect (PR2-like shoulder with
//!   the upper-arm roll locked, Puma).
//!
//! Anything else makes [`classify`] return `None`, so that the caller can fall
//! back to a numerical solver.
//!
//! 7R arms are handled by locking one joint ([`fold`]) and solving the
//! resulting 6R chain ([`solve7_sampled`]); the caller samples the locked
//! angle over a grid. Arms whose spherical group is at the *shoulder*
//! (Franka Panda: axes 1–3 meet, 5 and 6 intersect, 7 offset) are solved
//! with the last joint locked by reading joints 6…1 backwards ([`reverse`],
//! [`Ik7LastLocked`]), prepared once and swept over q7 with
//! [`Ik7LastLocked::solve_sampled`], which can add the folds of the q7
//! parametrisation that lie between two samples, found from the arm's
//! subproblem discriminants ([`Ik6::arm_discriminants`]).
//!
//! ## Subproblems
//!
//! * [`sp1`]: `rot(k,θ) p1 = p2`, one angle (least squares if unreachable),
//! * [`sp2`]: `rot(k1,θ1) p1 = rot(k2,θ2) p2`, up to 2 pairs,
//! * [`sp3`]: `‖rot(k,θ) p1 − p2‖ = d`, up to 2 angles,
//! * [`sp4`]: `hᵀ rot(k,θ) p = d`, up to 2 angles,
//! * [`sp5`]: `p0 + rot(k1,θ1) p1 = rot(k2,θ2)(p2 + rot(k3,θ3) p3)`, up to 4
//!   triples via a quartic (not used by the 6R families here, provided for
//!   other decompositions).
//!
//! # Files
//!
//! `subproblems` (SP1–SP5, their solution lists and root finders), `chain` ([`Poe`],
//! [`UrdfJoint`], [`reverse`]), `six` ([`Family`], [`classify`], [`Ik6`], [`ArmDiscriminants`],
//! [`LimitArcs`], [`solve6`]), `seven` ([`fold`], [`solve7_sampled`], [`Ik7LastLocked`]),
//! `sweep` ([`Ik7LastLocked::solve_sampled`] and its folds), `bench` ([`bench_solve6`],
//! [`bench_ik7`]); `pr2` and `numeric` as above.

mod bench;
mod chain;
#[cfg(test)]
mod fixtures;
pub(super) mod numeric;
pub(super) mod pr2;
mod seven;
mod six;
mod subproblems;
mod sweep;

pub use bench::{Bench7, bench_ik7, bench_solve6};
pub use chain::{Poe, Poe6, Poe7, UrdfJoint, reverse, rpy_to_mat};
pub use seven::{Ik7LastLocked, fold, solve7_sampled};
pub use six::{
    ArmDiscriminants, Family, Ik6, LimitArcs, MAX_SOLUTIONS, POSE_TOL, classify, frobenius,
    pose_error, solve6,
};
pub use subproblems::{
    GEOM_TOL, Sc, Sols, rot, sp1, sp1_sc, sp2, sp2_sc, sp3, sp3_sc, sp4, sp4_sc, sp5, wrap_angle,
};
pub use sweep::FOLD_TOL;

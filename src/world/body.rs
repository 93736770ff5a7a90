//! Body dimensions of the person model: the 50th-percentile male of the authors' human model,
//! and other bodies scaled from it segment by segment with published anthropometry.
//!
//! Sources:
//! - Male50: the authors' capsule model (segment lengths and radii, see [`super::person`]).
//! - Female5, Female50, Male95: the ANSUR II survey (Gordon et al. 2014, NATICK/TR-15/007),
//!   "stature-matched" bodies: the mean of every subject within ±15 mm of that sex's 5th /
//!   50th / 95th-percentile stature, so each preset is one coherent body rather than a sum of
//!   percentiles. Each segment of Male50 is scaled by the ratio of the matching ANSUR
//!   dimension of the preset to that of the stature-matched Male50 ([`ANSUR`] holds them).
//! - Custom bodies: Male50 scaled by stature (lengths) and by √(mass / stature) (girths), with
//!   any segment length the user measured taking precedence.

use serde::{Deserialize, Serialize};

/// The stature-matched ANSUR II bodies (mm, kg): Female5, Female50, Male50, Male95.
/// Columns: stature, weight, biacromial breadth, hip breadth sitting, sitting height, head
/// length, head circumference, neck circumference, acromion–radiale (upper arm), radiale–
/// stylion (forearm), hand length, buttock–knee length, knee height sitting, foot length,
/// chest depth, chest breadth, biceps circumference flexed, forearm circumference flexed,
/// thigh circumference, calf circumference.
pub const ANSUR: [[f64; 20]; 4] = [
    [
        1527.0, 59.0, 350.0, 383.0, 815.0, 185.0, 552.0, 320.0, 288.0, 226.0, 171.0, 552.0, 475.0,
        233.0, 239.0, 261.0, 293.0, 253.0, 591.0, 357.0,
    ],
    [
        1625.0, 66.5, 365.0, 396.0, 858.0, 190.0, 561.0, 328.0, 310.0, 240.0, 180.0, 587.0, 509.0,
        246.0, 245.0, 268.0, 303.0, 262.0, 609.0, 371.0,
    ],
    [
        1754.0, 85.3, 416.0, 379.0, 919.0, 199.0, 575.0, 398.0, 335.0, 268.0, 193.0, 617.0, 553.0,
        272.0, 254.0, 290.0, 358.0, 310.0, 625.0, 394.0,
    ],
    [
        1867.0, 96.7, 432.0, 398.0, 966.0, 203.0, 582.0, 405.0, 358.0, 285.0, 204.0, 657.0, 593.0,
        285.0, 265.0, 300.0, 369.0, 321.0, 649.0, 406.0,
    ],
];

/// Column indices of [`ANSUR`].
mod col {
    pub const STATURE: usize = 0;
    pub const WEIGHT: usize = 1;
    pub const BIACROMIAL: usize = 2;
    pub const HIP_BREADTH: usize = 3;
    pub const SITTING_HEIGHT: usize = 4;
    pub const HEAD_LENGTH: usize = 5;
    pub const HEAD_CIRC: usize = 6;
    pub const NECK_CIRC: usize = 7;
    pub const UPPER_ARM: usize = 8;
    pub const FOREARM: usize = 9;
    pub const HAND: usize = 10;
    pub const BUTTOCK_KNEE: usize = 11;
    pub const KNEE_HEIGHT: usize = 12;
    pub const FOOT: usize = 13;
    pub const CHEST_DEPTH: usize = 14;
    pub const CHEST_BREADTH: usize = 15;
    pub const BICEPS_CIRC: usize = 16;
    pub const FOREARM_CIRC: usize = 17;
    pub const THIGH_CIRC: usize = 18;
    pub const CALF_CIRC: usize = 19;
}

/// Every dimension the person model is built from (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Body {
    pub stature: f64,
    pub mass: f64,
    // Trunk, along the spine.
    pub hip_to_lumbar: f64,
    pub lumbar_to_mid: f64,
    pub mid_to_neck_base: f64,
    pub shoulder_below_neck_base: f64,
    pub neck_base_to_neck: f64,
    /// Neck joint → head centre: (anterior, cranial).
    pub neck_to_head: [f64; 2],
    pub shoulder_half_width: f64,
    pub hip_half_width: f64,
    // Limbs, joint to joint.
    pub upper_arm: f64,
    pub forearm: f64,
    /// Hand capsule length (wrist to fingertips, less the tip's radius).
    pub hand: f64,
    pub thigh: f64,
    pub shin: f64,
    pub foot: f64,
    /// Mouth and chin surface points in the head frame.
    pub mouth_in_head: [f64; 3],
    pub chin_in_head: [f64; 3],
    // Solids.
    pub head_radius: f64,
    pub head_half_height: f64,
    pub neck_radius: f64,
    pub upper_arm_radius: f64,
    pub forearm_radius: f64,
    pub hand_radius: f64,
    pub thigh_radius: f64,
    pub shin_radius: f64,
    pub foot_radius: f64,
    /// Chest box half extents (depth, breadth, height) and its centre above the thorax frame.
    pub chest_half: [f64; 3],
    pub chest_centre: [f64; 2],
    /// Pelvis and lumbar capsules: radius and half length.
    pub hips_capsule: [f64; 2],
    pub lumbar_capsule: [f64; 2],
}

impl Body {
    /// The authors' 50th-percentile male, the numbers the first release used.
    pub const MALE50: Body = Body {
        stature: 1.754,
        mass: 85.3,
        hip_to_lumbar: 0.0515,
        lumbar_to_mid: 0.151,
        mid_to_neck_base: 0.351,
        shoulder_below_neck_base: 0.0965,
        neck_base_to_neck: 0.0724,
        neck_to_head: [0.0154, 0.0778],
        shoulder_half_width: 0.175,
        hip_half_width: 0.086,
        upper_arm: 0.286,
        forearm: 0.251,
        hand: 0.14,
        thigh: 0.427,
        shin: 0.414,
        foot: 0.13,
        mouth_in_head: [0.09, 0.0, -0.065],
        chin_in_head: [0.07, 0.0, -0.105],
        head_radius: 0.0975,
        head_half_height: 0.013,
        neck_radius: 0.05,
        upper_arm_radius: 0.045,
        forearm_radius: 0.035,
        hand_radius: 0.03,
        thigh_radius: 0.08,
        shin_radius: 0.055,
        foot_radius: 0.04,
        chest_half: [0.11, 0.155, 0.19],
        chest_centre: [0.045, 0.18],
        hips_capsule: [0.11, 0.06],
        lumbar_capsule: [0.10, 0.06],
    };

    /// Male50 scaled per dimension by `r(column)` (a preset's ANSUR value over Male50's).
    fn scaled(r: &dyn Fn(usize) -> f64) -> Body {
        let m = Body::MALE50;
        let trunk = r(col::SITTING_HEIGHT);
        let head = r(col::HEAD_LENGTH);
        let s3 = |v: [f64; 3], k: f64| [v[0] * k, v[1] * k, v[2] * k];
        Body {
            stature: m.stature * r(col::STATURE),
            mass: m.mass * r(col::WEIGHT),
            hip_to_lumbar: m.hip_to_lumbar * trunk,
            lumbar_to_mid: m.lumbar_to_mid * trunk,
            mid_to_neck_base: m.mid_to_neck_base * trunk,
            shoulder_below_neck_base: m.shoulder_below_neck_base * trunk,
            neck_base_to_neck: m.neck_base_to_neck * trunk,
            neck_to_head: [m.neck_to_head[0] * head, m.neck_to_head[1] * head],
            shoulder_half_width: m.shoulder_half_width * r(col::BIACROMIAL),
            hip_half_width: m.hip_half_width * r(col::HIP_BREADTH),
            upper_arm: m.upper_arm * r(col::UPPER_ARM),
            forearm: m.forearm * r(col::FOREARM),
            hand: m.hand * r(col::HAND),
            thigh: m.thigh * r(col::BUTTOCK_KNEE),
            shin: m.shin * r(col::KNEE_HEIGHT),
            foot: m.foot * r(col::FOOT),
            mouth_in_head: s3(m.mouth_in_head, head),
            chin_in_head: s3(m.chin_in_head, head),
            head_radius: m.head_radius * r(col::HEAD_CIRC),
            head_half_height: m.head_half_height * head,
            neck_radius: m.neck_radius * r(col::NECK_CIRC),
            upper_arm_radius: m.upper_arm_radius * r(col::BICEPS_CIRC),
            forearm_radius: m.forearm_radius * r(col::FOREARM_CIRC),
            hand_radius: m.hand_radius * r(col::HAND),
            thigh_radius: m.thigh_radius * r(col::THIGH_CIRC),
            shin_radius: m.shin_radius * r(col::CALF_CIRC),
            foot_radius: m.foot_radius * r(col::FOOT),
            chest_half: [
                m.chest_half[0] * r(col::CHEST_DEPTH),
                m.chest_half[1] * r(col::CHEST_BREADTH),
                m.chest_half[2] * trunk,
            ],
            chest_centre: [
                m.chest_centre[0] * r(col::CHEST_DEPTH),
                m.chest_centre[1] * trunk,
            ],
            hips_capsule: [
                m.hips_capsule[0] * r(col::HIP_BREADTH),
                m.hips_capsule[1] * r(col::HIP_BREADTH),
            ],
            lumbar_capsule: [
                m.lumbar_capsule[0] * r(col::CHEST_DEPTH),
                m.lumbar_capsule[1] * r(col::CHEST_BREADTH),
            ],
        }
    }

    /// A stature-matched ANSUR preset (row of [`ANSUR`]: 0 Female5, 1 Female50, 2 Male50,
    /// 3 Male95). Row 2 is the authors' Male50 itself.
    pub fn preset(row: usize) -> Body {
        if row == 2 {
            return Body::MALE50;
        }
        let a = ANSUR[row.min(3)];
        let m = ANSUR[2];
        Body::scaled(&|c| a[c] / m[c])
    }

    /// A body from a stature (m), a mass (kg) and any measured segment lengths (m).
    pub fn custom(stature: f64, mass: f64, segments: &Segments) -> Body {
        let m = Body::MALE50;
        let k = stature / m.stature;
        let girth = ((mass / m.mass) / k).sqrt();
        let mut b = Body::scaled(&|c| match c {
            col::WEIGHT => mass / m.mass,
            col::HEAD_CIRC
            | col::NECK_CIRC
            | col::BICEPS_CIRC
            | col::FOREARM_CIRC
            | col::THIGH_CIRC
            | col::CALF_CIRC
            | col::CHEST_DEPTH
            | col::CHEST_BREADTH
            | col::HIP_BREADTH => girth,
            _ => k,
        });
        b.stature = stature;
        b.mass = mass;
        if let Some(v) = segments.upper_arm {
            b.upper_arm = v;
        }
        if let Some(v) = segments.forearm {
            b.forearm = v;
        }
        if let Some(v) = segments.thigh {
            b.thigh = v;
        }
        if let Some(v) = segments.shin {
            b.shin = v;
        }
        b
    }
}

/// Segment lengths a user measured (m), joint centre to joint centre.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segments {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub upper_arm: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forearm: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thigh: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shin: Option<f64>,
}

/// Plausible adult ranges (m, kg), wide enough for the smallest and tallest adults; values
/// outside are taken for typing errors (centimetres for metres, a missing digit).
pub const STATURE_RANGE: [f64; 2] = [1.2, 2.2];
pub const MASS_RANGE: [f64; 2] = [30.0, 250.0];

impl Segments {
    /// Checks each length is finite and within a plausible share of the stature.
    pub fn validate(&self, stature: f64) -> Result<(), String> {
        for (name, v, lo, hi) in [
            ("upper_arm", self.upper_arm, 0.12, 0.24),
            ("forearm", self.forearm, 0.10, 0.20),
            ("thigh", self.thigh, 0.17, 0.32),
            ("shin", self.shin, 0.17, 0.32),
        ] {
            if let Some(v) = v
                && !(v.is_finite() && v >= lo * stature && v <= hi * stature)
            {
                return Err(format!(
                    "person.model.{name} = {v} m is not plausible for a stature of {stature} m \
                     (expected {:.3}…{:.3} m)",
                    lo * stature,
                    hi * stature
                ));
            }
        }
        Ok(())
    }
}

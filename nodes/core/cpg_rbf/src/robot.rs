//! What the network needs to know about a legged robot: its legs, their joints, the
//! initial static pose, joint limits, mirror signs and the leg phase relations.
//!
//! This is plain data. Reading it from a robot folder (YAML + URDF) is the job of the
//! `robot_model` crate; the network only consumes a validated [`RobotSpec`].

use serde::{Deserialize, Serialize};

use crate::error::CoreError;

/// Which side of the body a leg is on (REP-103: x forward, y left).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Left,
    Right,
}

/// Where along the body a leg is mounted. Contralateral legs share a position.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LegPosition {
    Front,
    Middle,
    Hind,
}

impl LegPosition {
    /// The name used for a semi-indirect weight group ("front", "middle", "hind").
    pub fn as_str(self) -> &'static str {
        match self {
            LegPosition::Front => "front",
            LegPosition::Middle => "middle",
            LegPosition::Hind => "hind",
        }
    }
}

/// One actuated joint of a leg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointSpec {
    /// Joint name as in the URDF (and on `joint_states` / `joint_trajectory`).
    pub name: String,
    /// Lower position limit (rad).
    pub lower_rad: f64,
    /// Upper position limit (rad).
    pub upper_rad: f64,
    /// Angle of the initial static pose (rad); network outputs are offsets from it.
    pub initial_rad: f64,
}

impl JointSpec {
    /// `angle_rad` clamped into `[lower_rad, upper_rad]`.
    pub fn clamp(&self, angle_rad: f64) -> f64 {
        angle_rad.clamp(self.lower_rad, self.upper_rad)
    }
}

/// One leg: its joints in the order of [`RobotSpec::joint_roles`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LegSpec {
    /// Leg name, e.g. "L1" (left front of a hexapod) or "RH" (right hind of a quadruped).
    pub name: String,
    pub side: Side,
    pub position: LegPosition,
    pub joints: Vec<JointSpec>,
    /// Phase of this leg in the gait, as a fraction of a CPG period in [0, 1): the leg's
    /// trajectory is that of a leg with offset 0, delayed by `phase_offset` periods.
    pub phase_offset: f64,
    /// `Some(pose)` when the leg is broken: it is held static at these angles (rad), and
    /// the network does not drive it (MORF-D's middle leg).
    #[serde(default)]
    pub broken_pose_rad: Option<Vec<f64>>,
}

impl LegSpec {
    pub fn is_broken(&self) -> bool {
        self.broken_pose_rad.is_some()
    }
}

/// A legged robot as the CPG-RBF network sees it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotSpec {
    /// Robot name, e.g. "morf", "morf_d", "laikago", "alpha".
    pub name: String,
    /// Names of the joints of one leg, proximal to distal (e.g. TC, CF, FT); policy weights
    /// are named by these roles.
    pub joint_roles: Vec<String>,
    /// Per joint role, the sign applied to the motor-neuron output of left legs, so that
    /// the same weights mean the same movement on both sides (e.g. the coxa of MORF).
    pub left_mirror_signs: Vec<f64>,
    /// Legs, in the order their joints appear in the joint vector.
    pub legs: Vec<LegSpec>,
}

impl RobotSpec {
    /// Number of actuated joints (all legs, broken ones included).
    pub fn num_joints(&self) -> usize {
        self.legs.iter().map(|l| l.joints.len()).sum()
    }

    /// Joint names in joint-vector order (leg by leg, role by role).
    pub fn joint_names(&self) -> Vec<&str> {
        self.legs
            .iter()
            .flat_map(|l| l.joints.iter().map(|j| j.name.as_str()))
            .collect()
    }

    /// Joints in joint-vector order.
    pub fn joints(&self) -> impl Iterator<Item = &JointSpec> {
        self.legs.iter().flat_map(|l| l.joints.iter())
    }

    /// Per joint in joint-vector order: whether its leg works (is not broken); the gait
    /// measures count only these joints.
    pub fn joint_leg_works(&self) -> Vec<bool> {
        self.legs
            .iter()
            .flat_map(|l| std::iter::repeat_n(!l.is_broken(), l.joints.len()))
            .collect()
    }

    /// The initial static pose (rad) in joint-vector order, broken legs at their held pose.
    pub fn initial_pose_rad(&self) -> Vec<f64> {
        self.legs
            .iter()
            .flat_map(|l| match &l.broken_pose_rad {
                Some(p) => p.clone(),
                None => l.joints.iter().map(|j| j.initial_rad).collect(),
            })
            .collect()
    }

    /// Index of a leg by name.
    pub fn leg_index(&self, name: &str) -> Option<usize> {
        self.legs.iter().position(|l| l.name == name)
    }

    /// Checks everything the network relies on; returns the first problem found.
    pub fn validate(&self) -> Result<(), CoreError> {
        let bad = |field: String, reason: String| CoreError::InvalidRobot {
            robot: self.name.clone(),
            field,
            reason,
        };
        let n_roles = self.joint_roles.len();
        if n_roles == 0 {
            return Err(bad("joint_roles".into(), "is empty".into()));
        }
        if self.left_mirror_signs.len() != n_roles {
            return Err(bad(
                "left_mirror_signs".into(),
                format!(
                    "has {} entries, joint_roles has {n_roles}",
                    self.left_mirror_signs.len()
                ),
            ));
        }
        if let Some(s) = self
            .left_mirror_signs
            .iter()
            .find(|s| **s != 1.0 && **s != -1.0)
        {
            return Err(bad(
                "left_mirror_signs".into(),
                format!("{s} is not +1 or -1"),
            ));
        }
        if self.legs.is_empty() {
            return Err(bad("legs".into(), "is empty".into()));
        }
        let mut seen_joints = std::collections::HashSet::new();
        for (i, leg) in self.legs.iter().enumerate() {
            let at = |f: &str| format!("legs[{i}] ({}).{f}", leg.name);
            if self.legs[..i].iter().any(|l| l.name == leg.name) {
                return Err(bad(at("name"), "duplicate leg name".into()));
            }
            if leg.joints.len() != n_roles {
                return Err(bad(
                    at("joints"),
                    format!("has {} joints, joint_roles has {n_roles}", leg.joints.len()),
                ));
            }
            if !(0.0..1.0).contains(&leg.phase_offset) {
                return Err(bad(
                    at("phase_offset"),
                    format!("{} is not in [0, 1)", leg.phase_offset),
                ));
            }
            for (j, joint) in leg.joints.iter().enumerate() {
                let at =
                    |f: &str| format!("legs[{i}] ({}).joints[{j}] ({}).{f}", leg.name, joint.name);
                if !seen_joints.insert(joint.name.as_str()) {
                    return Err(bad(at("name"), "joint used twice".into()));
                }
                let finite = [joint.lower_rad, joint.upper_rad, joint.initial_rad]
                    .iter()
                    .all(|v| v.is_finite());
                if !finite || joint.lower_rad >= joint.upper_rad {
                    return Err(bad(
                        at("limits"),
                        format!(
                            "lower {} rad must be finite and below upper {} rad",
                            joint.lower_rad, joint.upper_rad
                        ),
                    ));
                }
                if !(joint.lower_rad..=joint.upper_rad).contains(&joint.initial_rad) {
                    return Err(bad(
                        at("initial_rad"),
                        format!(
                            "{} rad is outside the limits [{}, {}]",
                            joint.initial_rad, joint.lower_rad, joint.upper_rad
                        ),
                    ));
                }
            }
            if let Some(pose) = &leg.broken_pose_rad {
                if pose.len() != n_roles {
                    return Err(bad(
                        at("broken_pose_rad"),
                        format!("has {} angles, the leg has {n_roles} joints", pose.len()),
                    ));
                }
                for (joint, a) in leg.joints.iter().zip(pose) {
                    if !a.is_finite() || !(joint.lower_rad..=joint.upper_rad).contains(a) {
                        return Err(bad(
                            at("broken_pose_rad"),
                            format!("{a} rad for {} is outside its limits", joint.name),
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

/// Standard leg phase relations (fraction of a period per leg).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Gait {
    /// Hexapod tripod: {L1, R2, L3} at 0, {R1, L2, R3} half a period later.
    Tripod,
    /// Quadruped trot: {LF, RH} at 0, {RF, LH} half a period later.
    Trot,
}

impl Gait {
    /// Phase offset of a leg: legs whose side flips with each position step alternate.
    /// Front-left is 0; a leg is in the other group when exactly one of "is right" and
    /// "position index is odd" holds (index counts front, middle, hind present on the robot).
    pub fn phase_offset(self, side: Side, position_index: usize) -> f64 {
        let right = side == Side::Right;
        let odd = position_index % 2 == 1;
        match self {
            Gait::Tripod | Gait::Trot => {
                if right ^ odd {
                    0.5
                } else {
                    0.0
                }
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A hexapod with MORF-like limits, for unit tests of the network.
    pub(crate) fn hexapod() -> RobotSpec {
        let mut legs = Vec::new();
        for (side, s) in [(Side::Left, "L"), (Side::Right, "R")] {
            for (k, position) in [LegPosition::Front, LegPosition::Middle, LegPosition::Hind]
                .into_iter()
                .enumerate()
            {
                let name = format!("{s}{}", k + 1);
                let joint = |role: &str, lo: f64, hi: f64, init: f64| JointSpec {
                    name: format!("{}_{role}", name.to_lowercase()),
                    lower_rad: lo,
                    upper_rad: hi,
                    initial_rad: init,
                };
                legs.push(LegSpec {
                    name: name.clone(),
                    side,
                    position,
                    joints: vec![
                        joint("tc", -0.8, 0.8, 0.0),
                        joint("cf", -1.0, 2.2, 0.5),
                        joint("ft", -3.0, 0.0, -1.5),
                    ],
                    phase_offset: Gait::Tripod.phase_offset(side, k),
                    broken_pose_rad: None,
                });
            }
        }
        RobotSpec {
            name: "hexapod".into(),
            joint_roles: vec!["TC".into(), "CF".into(), "FT".into()],
            left_mirror_signs: vec![-1.0, 1.0, 1.0],
            legs,
        }
    }

    pub(crate) fn quadruped() -> RobotSpec {
        let mut spec = hexapod();
        spec.name = "quadruped".into();
        spec.legs.retain(|l| l.position != LegPosition::Middle);
        for leg in &mut spec.legs {
            if leg.position == LegPosition::Hind {
                leg.position = LegPosition::Hind;
                leg.phase_offset = Gait::Trot.phase_offset(leg.side, 1);
            }
        }
        spec
    }

    #[test]
    fn tripod_groups_are_the_papers() {
        let spec = hexapod();
        let group0: Vec<_> = spec
            .legs
            .iter()
            .filter(|l| l.phase_offset == 0.0)
            .map(|l| l.name.as_str())
            .collect();
        assert_eq!(group0, ["L1", "L3", "R2"]);
    }

    #[test]
    fn trot_pairs_are_diagonal() {
        let spec = quadruped();
        let group0: Vec<_> = spec
            .legs
            .iter()
            .filter(|l| l.phase_offset == 0.0)
            .map(|l| (l.side, l.position))
            .collect();
        assert_eq!(
            group0,
            [
                (Side::Left, LegPosition::Front),
                (Side::Right, LegPosition::Hind)
            ]
        );
    }

    #[test]
    fn validate_names_the_field() {
        let mut spec = hexapod();
        spec.legs[2].joints[1].initial_rad = 9.0;
        let err = spec.validate().unwrap_err().to_string();
        assert!(
            err.contains("legs[2] (L3).joints[1] (l3_cf).initial_rad"),
            "{err}"
        );
        let mut spec = hexapod();
        spec.left_mirror_signs.pop();
        assert!(
            spec.validate()
                .unwrap_err()
                .to_string()
                .contains("left_mirror_signs")
        );
    }
}

//! From motor neuron to joint target: the output map.
//!
//! A motor neuron's output `x` (rad) is an offset of its joint from the initial static pose
//! (after the left-side mirror sign). Two maps turn it into the joint target:
//!
//! * [`OutputMap::Clamp`], the paper's form: `pose + x`, clamped to the joint's range. The
//!   weights are unbounded, so a learner that grows them drives the target into a limit and
//!   keeps it there (a bang-bang joint that the clamp hides).
//! * [`OutputMap::Tanh`]: a smooth squashing of `x` into the joint's *reach*, the part of
//!   its range within `max_excursion_rad` of the pose. Above the pose the target is
//!   `pose + up tanh(x / up)`, below it `pose - down tanh(-x / down)`, with `up` and `down`
//!   the reach on each side. Small outputs pass unchanged (slope 1 at the pose, as in the
//!   paper), the target never leaves the reach whatever the weights, and growing a weight
//!   has less and less effect as the target nears the edge, so a gait is not paid for
//!   pressing a joint against its limit.
//!
//! [`JointReach`] is one joint's pose and reach; [`JointReach::at_limit`] is the one
//! definition of "a target at a limit" that the gait report uses.

use serde::{Deserialize, Serialize};

use crate::error::CoreError;

/// How motor-neuron outputs become joint targets. Missing from a policy file: `Clamp`
/// (the paper's form).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "map", rename_all = "snake_case", deny_unknown_fields)]
pub enum OutputMap {
    /// Paper: target = pose + output, clamped to the joint range.
    #[default]
    Clamp,
    /// target = pose + output squashed by tanh into the range within `max_excursion_rad`
    /// of the pose (each side separately).
    Tanh {
        /// Largest offset from the pose a target can reach on either side, rad (the
        /// joint's range cuts it further where it is closer).
        max_excursion_rad: f64,
    },
}

impl OutputMap {
    /// Largest `max_excursion_rad` accepted (a full turn).
    pub const MAX_EXCURSION_RAD: f64 = std::f64::consts::TAU;

    /// The name used in messages and logs (`clamp`, `tanh`).
    pub fn as_str(&self) -> &'static str {
        match self {
            OutputMap::Clamp => "clamp",
            OutputMap::Tanh { .. } => "tanh",
        }
    }

    /// `max_excursion_rad` of a `Tanh` map, 0 for `Clamp` (the message form).
    pub fn max_excursion_rad(&self) -> f64 {
        match self {
            OutputMap::Clamp => 0.0,
            OutputMap::Tanh { max_excursion_rad } => *max_excursion_rad,
        }
    }

    /// The map named `name` (`clamp`, `tanh`) with its excursion (ignored for `clamp`).
    pub fn from_parts(name: &str, max_excursion_rad: f64) -> Result<OutputMap, CoreError> {
        let map = match name {
            "clamp" | "" => OutputMap::Clamp,
            "tanh" => OutputMap::Tanh { max_excursion_rad },
            other => {
                return Err(CoreError::InvalidSetting {
                    field: "network.output.map".into(),
                    reason: format!("unknown output map {other:?}: expected clamp or tanh"),
                });
            }
        };
        map.validate()?;
        Ok(map)
    }

    pub fn validate(&self) -> Result<(), CoreError> {
        if let OutputMap::Tanh { max_excursion_rad } = *self
            && !(max_excursion_rad.is_finite()
                && max_excursion_rad > 0.0
                && max_excursion_rad <= Self::MAX_EXCURSION_RAD)
        {
            return Err(CoreError::InvalidSetting {
                field: "network.output.max_excursion_rad".into(),
                reason: format!(
                    "{max_excursion_rad} must be in (0, {}] rad",
                    Self::MAX_EXCURSION_RAD
                ),
            });
        }
        Ok(())
    }

    /// The reach of a joint at `pose_rad` with range `[lower_rad, upper_rad]` under this map.
    pub fn reach(&self, pose_rad: f64, lower_rad: f64, upper_rad: f64) -> JointReach {
        let (lower, upper) = match *self {
            OutputMap::Clamp => (lower_rad, upper_rad),
            OutputMap::Tanh { max_excursion_rad } => (
                lower_rad.max(pose_rad - max_excursion_rad),
                upper_rad.min(pose_rad + max_excursion_rad),
            ),
        };
        JointReach {
            map: *self,
            pose_rad,
            lower_rad: lower.min(pose_rad),
            upper_rad: upper.max(pose_rad),
            range_lower_rad: lower_rad,
            range_upper_rad: upper_rad,
        }
    }
}

/// One joint under an output map: the pose the offsets start from and the targets the map
/// can produce, `[lower_rad, upper_rad]` (inside the joint range).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointReach {
    pub map: OutputMap,
    pub pose_rad: f64,
    /// Smallest target the map produces, rad.
    pub lower_rad: f64,
    /// Largest target the map produces, rad.
    pub upper_rad: f64,
    /// The joint range, rad (a final clamp: no target ever leaves it).
    range_lower_rad: f64,
    range_upper_rad: f64,
}

impl JointReach {
    /// A target at least this far (as a fraction of the way from the pose to the edge of
    /// the reach) towards an edge is "at a limit": for the tanh map, where tanh >= 0.95
    /// and the slope has fallen below 0.1; for the clamp map, within 5 % of the range
    /// left on that side.
    pub const AT_LIMIT_FRACTION: f64 = 0.95;

    /// The target (rad) for a motor-neuron offset `offset_rad` (mirror sign applied).
    /// Always inside `[lower_rad, upper_rad]`, for any finite offset; a non-finite offset
    /// gives the pose.
    pub fn target(&self, offset_rad: f64) -> f64 {
        if !offset_rad.is_finite() {
            return self.pose_rad;
        }
        let t = match self.map {
            OutputMap::Clamp => self.pose_rad + offset_rad,
            OutputMap::Tanh { .. } => {
                let side = if offset_rad >= 0.0 {
                    self.upper_rad - self.pose_rad
                } else {
                    self.pose_rad - self.lower_rad
                };
                if side <= 0.0 {
                    self.pose_rad
                } else {
                    self.pose_rad + side * (offset_rad / side).tanh()
                }
            }
        };
        t.clamp(self.lower_rad, self.upper_rad)
            .clamp(self.range_lower_rad, self.range_upper_rad)
    }

    /// Whether `target_rad` is at a limit of the reach (see [`Self::AT_LIMIT_FRACTION`]).
    pub fn at_limit(&self, target_rad: f64) -> bool {
        let (edge, side) = if target_rad >= self.pose_rad {
            (self.upper_rad, self.upper_rad - self.pose_rad)
        } else {
            (self.lower_rad, self.pose_rad - self.lower_rad)
        };
        if side <= 1e-9 {
            // No room on that side: the only target there is the pose itself.
            return false;
        }
        (target_rad - self.pose_rad).abs() >= Self::AT_LIMIT_FRACTION * side
            || (target_rad - edge).abs() <= 1e-12
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn tanh_map_never_leaves_the_reach_for_any_output() {
        // Property test over random joints and offsets up to the largest a policy can
        // produce (|weight| <= 1e6 rad, 200 kernels of activation <= 1).
        let mut s = 7u64;
        for _ in 0..20_000 {
            let lower = -3.0 * lcg(&mut s);
            let upper = 3.0 * lcg(&mut s) + 1e-3;
            let pose = lower + (upper - lower) * lcg(&mut s);
            let excursion = 0.01 + 2.0 * lcg(&mut s);
            let reach = OutputMap::Tanh {
                max_excursion_rad: excursion,
            }
            .reach(pose, lower, upper);
            let scale = 10f64.powf(-3.0 + 11.3 * lcg(&mut s)); // up to 2e8 rad
            let x = (2.0 * lcg(&mut s) - 1.0) * scale;
            for offset in [x, -x, 2e8, -2e8, 0.0, f64::NAN, f64::INFINITY] {
                let t = reach.target(offset);
                assert!(
                    t >= lower && t <= upper,
                    "target {t} outside [{lower}, {upper}] for offset {offset}"
                );
                assert!(
                    t >= pose - excursion - 1e-12 && t <= pose + excursion + 1e-12,
                    "target {t} beyond the excursion {excursion} of pose {pose}"
                );
            }
        }
    }

    #[test]
    fn tanh_map_is_the_identity_near_the_pose_and_smooth() {
        let reach = OutputMap::Tanh {
            max_excursion_rad: 0.5,
        }
        .reach(0.2, -1.0, 0.4);
        // slope 1 at the pose from both sides
        let h = 1e-6;
        assert!(((reach.target(h) - 0.2) / h - 1.0).abs() < 1e-6);
        assert!(((0.2 - reach.target(-h)) / h - 1.0).abs() < 1e-6);
        // upper side: reach 0.2 (joint limit), lower side: 0.5 (excursion)
        assert_eq!(reach.upper_rad, 0.4);
        assert!((reach.lower_rad - -0.3).abs() < 1e-12);
        assert!((reach.target(0.2) - (0.2 + 0.2 * 1f64.tanh())).abs() < 1e-12);
        assert!((reach.target(-0.5) - (0.2 - 0.5 * 1f64.tanh())).abs() < 1e-12);
    }

    #[test]
    fn clamp_map_is_the_papers() {
        let reach = OutputMap::Clamp.reach(0.2, -1.0, 0.4);
        assert_eq!(reach.target(0.1), 0.30000000000000004);
        assert_eq!(reach.target(5.0), 0.4);
        assert_eq!(reach.target(-5.0), -1.0);
    }

    #[test]
    fn at_limit_is_the_last_five_percent_of_the_way_to_an_edge() {
        let reach = OutputMap::Clamp.reach(0.0, -1.0, 0.2);
        assert!(!reach.at_limit(0.0));
        assert!(!reach.at_limit(0.18));
        assert!(reach.at_limit(0.19));
        assert!(reach.at_limit(0.2));
        assert!(!reach.at_limit(-0.9));
        assert!(reach.at_limit(-0.96));
        // tanh: at a limit exactly where tanh(x / side) >= 0.95
        let tanh = OutputMap::Tanh {
            max_excursion_rad: 1.0,
        }
        .reach(0.0, -1.0, 1.0);
        let x95 = 0.95f64.atanh();
        assert!(!tanh.at_limit(tanh.target(0.99 * x95)));
        assert!(tanh.at_limit(tanh.target(1.01 * x95)));
    }

    #[test]
    fn bad_excursion_is_refused_by_name() {
        for bad in [0.0, -1.0, f64::NAN, 100.0] {
            let e = OutputMap::from_parts("tanh", bad).unwrap_err().to_string();
            assert!(e.contains("network.output.max_excursion_rad"), "{e}");
        }
        let e = OutputMap::from_parts("sigmoid", 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown output map"), "{e}");
    }

    #[test]
    fn yaml_forms() {
        let m: OutputMap = serde_yaml::from_str("{map: tanh, max_excursion_rad: 0.6}").unwrap();
        assert_eq!(
            m,
            OutputMap::Tanh {
                max_excursion_rad: 0.6
            }
        );
        let c: OutputMap = serde_yaml::from_str("{map: clamp}").unwrap();
        assert_eq!(c, OutputMap::Clamp);
        assert!(serde_yaml::from_str::<OutputMap>("{map: tanh, max_excursion: 1}").is_err());
    }
}

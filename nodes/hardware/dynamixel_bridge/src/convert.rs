//! Joint angle (rad, the URDF's convention, as on `joint_states`) <-> servo position
//! (ticks), with direction and zero offset; clamping and rate limiting.
//!
//! `ticks = centre + zero_offset_ticks + direction * rad * ticks_per_rev / (2 pi)`, with
//! centre 2048 and 4096 ticks per revolution on the X-series. `zero_offset_ticks` is the
//! calibration: the servo reading at the joint's zero minus 2048.

use std::f64::consts::TAU;

use serde::{Deserialize, Serialize};

use crate::model::ServoModel;

/// Sense of rotation of a servo relative to its joint's axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "i8", into = "i8")]
pub enum Direction {
    /// Positive joint angle = increasing ticks.
    Forward,
    /// Positive joint angle = decreasing ticks (a mirrored servo).
    Reverse,
}

impl Direction {
    pub fn sign(self) -> f64 {
        match self {
            Direction::Forward => 1.0,
            Direction::Reverse => -1.0,
        }
    }
}

impl TryFrom<i8> for Direction {
    type Error = String;
    fn try_from(v: i8) -> Result<Self, String> {
        match v {
            1 => Ok(Direction::Forward),
            -1 => Ok(Direction::Reverse),
            _ => Err(format!("direction must be 1 or -1, not {v}")),
        }
    }
}

impl From<Direction> for i8 {
    fn from(d: Direction) -> i8 {
        match d {
            Direction::Forward => 1,
            Direction::Reverse => -1,
        }
    }
}

/// Everything needed to convert one joint's angles to its servo's positions and back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointCalibration {
    pub model: ServoModel,
    pub direction: Direction,
    pub zero_offset_ticks: i32,
    /// Joint limits (rad); `min_rad < max_rad`.
    pub min_rad: f64,
    pub max_rad: f64,
}

impl JointCalibration {
    fn ticks_per_rad(&self) -> f64 {
        self.model.ticks_per_rev() / TAU
    }

    /// Servo position (ticks, not rounded, not clamped) of a joint angle.
    pub fn rad_to_ticks_f64(&self, rad: f64) -> f64 {
        f64::from(self.model.centre_ticks() + self.zero_offset_ticks)
            + self.direction.sign() * rad * self.ticks_per_rad()
    }

    /// Joint angle of a servo position.
    pub fn ticks_to_rad(&self, ticks: i32) -> f64 {
        let rel = f64::from(ticks) - f64::from(self.model.centre_ticks() + self.zero_offset_ticks);
        self.direction.sign() * rel / self.ticks_per_rad()
    }

    /// Joint velocity (rad/s) from a Present Velocity value.
    pub fn velocity_rad_s(&self, raw: i32) -> f64 {
        self.direction.sign() * f64::from(raw) * self.model.velocity_unit_rad_s()
    }

    /// Joint current (A, signed like the joint) from a Present Current value.
    pub fn current_a(&self, raw: i16) -> f64 {
        self.direction.sign() * f64::from(raw) * self.model.current_unit_a()
    }

    /// The servo positions that lie within the joint limits: `(low, high)` ticks, sorted
    /// (a reversed servo maps `max_rad` to the low end), rounded inwards.
    pub fn limit_ticks(&self) -> (i32, i32) {
        let a = self.rad_to_ticks_f64(self.min_rad);
        let b = self.rad_to_ticks_f64(self.max_rad);
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        // Small epsilon so that a limit exactly on a tick is kept despite rounding noise.
        let lo = (lo - 1e-9).ceil() as i32;
        let hi = (hi + 1e-9).floor() as i32;
        (lo, hi.max(lo))
    }

    /// `rad` clamped into the limits. NaN has no place to go: it becomes `fallback_rad`
    /// (itself clamped; if that is NaN too, the middle of the limits).
    pub fn clamp_rad(&self, rad: f64, fallback_rad: f64) -> f64 {
        let pick = if rad.is_nan() {
            if fallback_rad.is_nan() {
                0.5 * (self.min_rad + self.max_rad)
            } else {
                fallback_rad
            }
        } else {
            rad
        };
        pick.clamp(self.min_rad, self.max_rad)
    }

    /// Goal position (ticks) for a joint angle: clamped to the limits in rad, converted,
    /// rounded and clamped again to [`Self::limit_ticks`]. Never outside the limits,
    /// whatever `rad` is (NaN goes to `fallback_rad`).
    pub fn goal_ticks(&self, rad: f64, fallback_rad: f64) -> i32 {
        let r = self.clamp_rad(rad, fallback_rad);
        let (lo, hi) = self.limit_ticks();
        let t = self.rad_to_ticks_f64(r).round();
        (t.clamp(f64::from(lo), f64::from(hi))) as i32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cal(direction: Direction, offset: i32) -> JointCalibration {
        JointCalibration {
            model: ServoModel::Xm430W350,
            direction,
            zero_offset_ticks: offset,
            min_rad: -1.0,
            max_rad: 2.0,
        }
    }

    #[test]
    fn zero_is_centre_plus_offset_and_a_quarter_turn_is_1024_ticks() {
        let c = cal(Direction::Forward, 0);
        assert_eq!(c.rad_to_ticks_f64(0.0), 2048.0);
        assert!((c.rad_to_ticks_f64(TAU / 4.0) - 3072.0).abs() < 1e-9);
        let r = cal(Direction::Reverse, 100);
        assert_eq!(r.rad_to_ticks_f64(0.0), 2148.0);
        assert!((r.rad_to_ticks_f64(TAU / 4.0) - (2148.0 - 1024.0)).abs() < 1e-9);
    }

    #[test]
    fn ticks_round_trip_with_direction_and_offset() {
        for c in [
            cal(Direction::Forward, 0),
            cal(Direction::Forward, -37),
            cal(Direction::Reverse, 0),
            cal(Direction::Reverse, 250),
        ] {
            for ticks in [1000, 2048, 2100, 3000] {
                let rad = c.ticks_to_rad(ticks);
                assert_eq!(
                    c.rad_to_ticks_f64(rad).round() as i32,
                    ticks,
                    "{c:?} {ticks}"
                );
            }
            // One tick is 2 pi / 4096 rad.
            let d = c.ticks_to_rad(2001) - c.ticks_to_rad(2000);
            assert!((d.abs() - TAU / 4096.0).abs() < 1e-12);
            assert_eq!(d.signum(), c.direction.sign());
        }
    }

    #[test]
    fn limit_ticks_are_sorted_for_a_reversed_servo() {
        let f = cal(Direction::Forward, 0).limit_ticks();
        let r = cal(Direction::Reverse, 0).limit_ticks();
        assert!(f.0 < f.1 && r.0 < r.1);
        // max_rad = 2.0 is the low end of a reversed servo.
        assert_eq!(r.0, (2048.0 - 2.0 * 4096.0 / TAU).ceil() as i32);
        assert_eq!(f.1, (2048.0 + 2.0 * 4096.0 / TAU).floor() as i32);
    }

    #[test]
    fn goal_ticks_stay_within_limits_for_any_input() {
        for c in [cal(Direction::Forward, 0), cal(Direction::Reverse, -300)] {
            let (lo, hi) = c.limit_ticks();
            for v in [
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                1e308,
                -1e308,
                f64::MIN_POSITIVE,
                -0.0,
                1.999_999_9,
                2.000_000_1,
            ] {
                let t = c.goal_ticks(v, f64::NAN);
                assert!((lo..=hi).contains(&t), "{v} -> {t} outside {lo}..={hi}");
            }
        }
    }
}

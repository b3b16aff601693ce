//! The last stage before the wire: every joint target moves at most `speed_limit x dt` per
//! tick and stays inside the joint's limits, whatever the network, a policy swap or a
//! frequency change asks for. Applied to every output of the controller, not only while
//! blending, so that no code path can make a servo jump.

use crate::error::ControllerError;

/// Per-joint slew-rate and position limiter (pure, no I/O).
///
/// Each [`RateLimiter::apply`] moves the output towards the target by at most
/// `max_step_rad[j]` and clamps it into `[lower_rad[j], upper_rad[j]]`. A target within
/// reach is copied exactly (no rounding drift), so a limiter that is not limiting is the
/// identity. A non-finite target keeps the previous output for that joint.
#[derive(Debug, Clone, PartialEq)]
pub struct RateLimiter {
    max_step_rad: Vec<f64>,
    lower_rad: Vec<f64>,
    upper_rad: Vec<f64>,
    output_rad: Vec<f64>,
}

/// What one [`RateLimiter::apply`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LimitReport {
    /// Joints whose step was cut to their speed limit x dt.
    pub rate_limited: usize,
    /// Joints whose target lay outside the joint limits.
    pub position_limited: usize,
    /// Joints whose target was NaN or infinite (the previous output was kept).
    pub non_finite: usize,
}

impl LimitReport {
    /// True if any joint did not get exactly its target.
    pub fn limited(&self) -> bool {
        self.rate_limited + self.position_limited + self.non_finite > 0
    }
}

impl RateLimiter {
    /// A limiter for joints with speed limits `speed_limit_rad_s`, position limits
    /// `lower_rad..=upper_rad`, ticking every `dt_s` seconds, starting at `start_rad`
    /// (clamped into the limits).
    pub fn new(
        speed_limit_rad_s: &[f64],
        dt_s: f64,
        lower_rad: &[f64],
        upper_rad: &[f64],
        start_rad: &[f64],
    ) -> Result<RateLimiter, ControllerError> {
        let n = speed_limit_rad_s.len();
        let bad = |field: &str, reason: String| ControllerError::BadSetting {
            name: format!("rate_limiter.{field}"),
            reason,
        };
        for (field, len) in [
            ("lower_rad", lower_rad.len()),
            ("upper_rad", upper_rad.len()),
            ("start_rad", start_rad.len()),
        ] {
            if len != n {
                return Err(bad(field, format!("has {len} joints, speed limits {n}")));
            }
        }
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(bad("dt_s", format!("{dt_s} must be finite and > 0")));
        }
        if let Some(j) = speed_limit_rad_s
            .iter()
            .position(|v| !(v.is_finite() && *v > 0.0))
        {
            return Err(bad(
                &format!("speed_limit_rad_s[{j}]"),
                format!("{} must be finite and > 0", speed_limit_rad_s[j]),
            ));
        }
        if let Some(j) = (0..n).find(|&j| {
            !(lower_rad[j].is_finite() && upper_rad[j].is_finite() && lower_rad[j] <= upper_rad[j])
        }) {
            return Err(bad(
                &format!("limits[{j}]"),
                format!("[{}, {}] is not a range", lower_rad[j], upper_rad[j]),
            ));
        }
        let output_rad = (0..n)
            .map(|j| {
                let s = if start_rad[j].is_finite() {
                    start_rad[j]
                } else {
                    0.0
                };
                s.clamp(lower_rad[j], upper_rad[j])
            })
            .collect();
        Ok(RateLimiter {
            max_step_rad: speed_limit_rad_s.iter().map(|v| v * dt_s).collect(),
            lower_rad: lower_rad.to_vec(),
            upper_rad: upper_rad.to_vec(),
            output_rad,
        })
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.output_rad.len()
    }

    /// True for a limiter of no joints.
    pub fn is_empty(&self) -> bool {
        self.output_rad.is_empty()
    }

    /// Largest step per tick of each joint, rad (speed limit x dt).
    pub fn max_step_rad(&self) -> &[f64] {
        &self.max_step_rad
    }

    /// The current (last) output, rad.
    pub fn output_rad(&self) -> &[f64] {
        &self.output_rad
    }

    /// Moves the output one tick towards `target_rad` (one value per joint; missing or
    /// extra values are ignored, as non-finite ones).
    pub fn apply(&mut self, target_rad: &[f64]) -> LimitReport {
        let mut report = LimitReport::default();
        for j in 0..self.output_rad.len() {
            let Some(&target) = target_rad.get(j).filter(|t| t.is_finite()) else {
                report.non_finite += 1;
                continue;
            };
            let (lo, hi) = (self.lower_rad[j], self.upper_rad[j]);
            let goal = target.clamp(lo, hi);
            if goal != target {
                report.position_limited += 1;
            }
            let last = self.output_rad[j];
            let step = self.max_step_rad[j];
            let next = if (goal - last).abs() <= step {
                goal
            } else {
                report.rate_limited += 1;
                last + step.copysign(goal - last)
            };
            self.output_rad[j] = next.clamp(lo, hi);
        }
        report
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limiter(start: &[f64]) -> RateLimiter {
        let n = start.len();
        RateLimiter::new(
            &vec![1.8; n],
            1.0 / 60.0,
            &vec![-1.0; n],
            &vec![1.0; n],
            start,
        )
        .expect("valid")
    }

    #[test]
    fn a_reachable_target_is_copied_exactly() {
        let mut l = limiter(&[0.0, 0.5]);
        let target = [0.01, 0.5 - 0.029_999];
        let r = l.apply(&target);
        assert!(!r.limited(), "{r:?}");
        assert_eq!(l.output_rad(), &target);
    }

    #[test]
    fn no_step_exceeds_speed_times_dt_and_the_target_is_reached() {
        let mut l = limiter(&[-0.9, 0.9]);
        let max = 1.8 / 60.0;
        let target = [0.9, -0.9];
        let mut last = l.output_rad().to_vec();
        let mut ticks = 0;
        while l.output_rad() != target {
            let r = l.apply(&target);
            for (a, b) in l.output_rad().iter().zip(&last) {
                assert!(
                    (a - b).abs() <= max + 1e-12,
                    "step {} > {max}",
                    (a - b).abs()
                );
            }
            last = l.output_rad().to_vec();
            ticks += 1;
            assert!(ticks < 100, "never reached the target ({r:?})");
        }
        // 1.8 rad at 0.03 rad per tick: 60 ticks, one second.
        assert_eq!(ticks, 60);
    }

    #[test]
    fn targets_outside_the_limits_are_clamped() {
        let mut l = limiter(&[0.99]);
        let r = l.apply(&[5.0]);
        assert_eq!(r.position_limited, 1);
        assert_eq!(l.output_rad(), &[1.0]);
        let mut l = limiter(&[7.0]);
        assert_eq!(l.output_rad(), &[1.0], "the start is clamped too");
        l.apply(&[-7.0]);
        assert!(l.output_rad()[0] >= -1.0);
    }

    #[test]
    fn nan_targets_never_reach_a_joint() {
        let mut l = limiter(&[0.2, 0.3]);
        let r = l.apply(&[f64::NAN, f64::INFINITY]);
        assert_eq!(r.non_finite, 2);
        assert_eq!(l.output_rad(), &[0.2, 0.3]);
        let r = l.apply(&[0.19]);
        assert_eq!(r.non_finite, 1, "a missing value counts as bad");
        assert_eq!(l.output_rad(), &[0.19, 0.3]);
    }

    #[test]
    fn a_sine_faster_than_the_servo_is_followed_at_the_servo_speed() {
        let mut l = limiter(&[0.0]);
        let max = 1.8 / 60.0;
        let mut last = 0.0;
        for k in 0..600 {
            let t = f64::from(k) / 60.0;
            l.apply(&[0.9 * (8.0 * t).sin()]); // 7.2 rad/s peak
            let out = l.output_rad()[0];
            assert!((out - last).abs() <= max + 1e-12);
            assert!((-1.0..=1.0).contains(&out));
            last = out;
        }
    }

    #[test]
    fn bad_settings_are_errors_naming_the_field() {
        let e = RateLimiter::new(&[0.0], 0.1, &[0.0], &[1.0], &[0.0]).unwrap_err();
        assert!(e.to_string().contains("speed_limit_rad_s[0]"), "{e}");
        let e = RateLimiter::new(&[1.0], 0.0, &[0.0], &[1.0], &[0.0]).unwrap_err();
        assert!(e.to_string().contains("dt_s"), "{e}");
        let e = RateLimiter::new(&[1.0, 1.0], 0.1, &[0.0], &[1.0], &[0.0]).unwrap_err();
        assert!(e.to_string().contains("lower_rad"), "{e}");
        let e = RateLimiter::new(&[1.0], 0.1, &[1.0], &[0.0], &[0.0]).unwrap_err();
        assert!(e.to_string().contains("limits[0]"), "{e}");
    }
}

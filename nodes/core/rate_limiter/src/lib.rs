#![doc = include_str!("../README.md")]

use std::time::Duration;

/// A setting of a [`RateLimiter`] that cannot be used; names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RateLimitError {
    #[error("rate_limiter.{field}: {reason}")]
    BadSetting { field: String, reason: String },
}

/// The largest step of a joint per period: `speed_limit_rad_s x period` (rad). Rule 2: the
/// nominal period, never the elapsed time.
pub fn max_step_rad(speed_limit_rad_s: f64, period: Duration) -> f64 {
    (speed_limit_rad_s * period.as_secs_f64()).abs()
}

/// One step from `previous` toward `target` by at most `max_step` (rad). A target within
/// reach is returned exactly; a NaN target (or step) keeps `previous`; an infinite target
/// moves by `max_step`.
pub fn step_towards(previous: f64, target: f64, max_step: f64) -> f64 {
    if target.is_nan() {
        return previous;
    }
    let step = max_step.abs();
    let delta = target - previous;
    if delta.abs() <= step {
        return target;
    }
    let next = previous + step.copysign(delta);
    if next.is_nan() { previous } else { next }
}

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
    ) -> Result<RateLimiter, RateLimitError> {
        let n = speed_limit_rad_s.len();
        let bad = |field: &str, reason: String| RateLimitError::BadSetting {
            field: field.to_string(),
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

    /// Rule 1, the start/restart: the output jumps (without a command: nothing is sent) to
    /// the measured pose, clamped into the limits, so that the next [`RateLimiter::apply`]
    /// moves from where each joint is. A joint whose measurement is `None` or not finite
    /// keeps its current output. Returns how many joints were taken from the measurement.
    pub fn restart_from(&mut self, measured_rad: &[Option<f64>]) -> usize {
        let mut taken = 0;
        for (j, m) in measured_rad.iter().enumerate().take(self.output_rad.len()) {
            if let Some(v) = m.filter(|v| v.is_finite()) {
                self.output_rad[j] = v.clamp(self.lower_rad[j], self.upper_rad[j]);
                taken += 1;
            }
        }
        taken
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
            let next = step_towards(last, goal, self.max_step_rad[j]);
            if next != goal {
                report.rate_limited += 1;
            }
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

    #[test]
    fn step_towards_moves_at_most_max_step_and_ignores_nan() {
        assert_eq!(step_towards(0.0, 1.0, 0.1), 0.1);
        assert_eq!(step_towards(0.0, -1.0, 0.1), -0.1);
        assert_eq!(step_towards(0.0, 0.05, 0.1), 0.05);
        assert_eq!(step_towards(0.3, f64::NAN, 0.1), 0.3);
        assert_eq!(step_towards(0.3, f64::INFINITY, 0.1), 0.4);
        assert_eq!(step_towards(0.3, 1.0, f64::NAN), 0.3);
    }

    #[test]
    fn the_step_is_speed_times_the_nominal_period() {
        let step = max_step_rad(1.8, Duration::from_millis(10));
        assert!((step - 0.018).abs() < 1e-12, "{step}");
    }

    /// A controller (re)started while a bridge holds the robot elsewhere: its first
    /// command must move from the measured pose, not from the initial pose.
    #[test]
    fn restart_from_the_measured_pose_then_steps_within_the_limit() {
        let mut l = limiter(&[0.0, 0.0, 0.0]);
        let taken = l.restart_from(&[Some(0.8), None, Some(f64::NAN)]);
        assert_eq!(taken, 1);
        assert_eq!(
            l.output_rad(),
            &[0.8, 0.0, 0.0],
            "unmeasured joints keep theirs"
        );
        let before = l.output_rad().to_vec();
        l.apply(&[0.0, 0.0, 0.0]);
        for (a, b) in l.output_rad().iter().zip(&before) {
            assert!((a - b).abs() <= 1.8 / 60.0 + 1e-12);
        }
        assert!((l.output_rad()[0] - (0.8 - 0.03)).abs() < 1e-12);
        l.restart_from(&[Some(5.0)]);
        assert_eq!(
            l.output_rad()[0],
            1.0,
            "a measurement outside the limits is clamped"
        );
    }
}

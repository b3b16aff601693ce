//! Checking `joint_trajectory` commands before anything reaches a joint. Pure code, no
//! DDS: the node counts what this returns.
//!
//! A `trajectory_msgs/JointTrajectory` is accepted when
//! - `joint_names` is not empty, every name is a joint of the robot and none repeats (any
//!   order; joints not named keep their last target);
//! - it has at least one point, and every point has one position per name (velocities,
//!   accelerations and efforts empty or one per name);
//! - every number of every point is finite;
//! - its `header.stamp` is not older than `max_age` against the bridge's clock (a zero
//!   stamp means "now" and is never stale; `max_age` zero disables the check), nor ahead
//!   of it by more than `max_future` (a stamp decades ahead was accepted; zero disables
//!   the check, e.g. for a sender stamping with the system clock while the bridge runs
//!   on simulated time).
//!
//! The first point is applied at once (a controller sends one point per tick); positions
//! outside a joint's limits are clamped to them and counted, not dropped.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use cpg_rbf_msgs::{builtin_interfaces::Time, trajectory_msgs::JointTrajectory};

use crate::backend::JointInfo;

/// Why a command was dropped. The names (`as_str`) are the diagnostics keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum DropReason {
    /// `joint_names` is empty.
    NoJoints,
    /// A name that is not a joint of the robot.
    UnknownJoint,
    /// A joint named twice.
    DuplicateJoint,
    /// No trajectory point.
    NoPoints,
    /// A point whose array lengths do not match `joint_names`.
    CountMismatch,
    /// NaN or infinity in a point.
    NonFinite,
    /// The header stamp is older than the configured age.
    Stale,
    /// Stamped ahead of the bridge's clock by more than the tolerance.
    Future,
}

impl DropReason {
    /// Every reason, in diagnostics order.
    pub const ALL: [DropReason; 8] = [
        DropReason::NoJoints,
        DropReason::UnknownJoint,
        DropReason::DuplicateJoint,
        DropReason::NoPoints,
        DropReason::CountMismatch,
        DropReason::NonFinite,
        DropReason::Stale,
        DropReason::Future,
    ];

    /// Snake-case name, the diagnostics key `dropped_<name>`.
    pub fn as_str(self) -> &'static str {
        match self {
            DropReason::NoJoints => "no_joints",
            DropReason::UnknownJoint => "unknown_joint",
            DropReason::DuplicateJoint => "duplicate_joint",
            DropReason::NoPoints => "no_points",
            DropReason::CountMismatch => "count_mismatch",
            DropReason::NonFinite => "non_finite",
            DropReason::Stale => "stale",
            DropReason::Future => "future",
        }
    }

    fn index(self) -> usize {
        DropReason::ALL
            .iter()
            .position(|&r| r == self)
            .unwrap_or_default()
    }
}

impl std::fmt::Display for DropReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A dropped command: why, and the detail for the log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rejected {
    pub reason: DropReason,
    pub detail: String,
}

/// A command that passed every check.
#[derive(Debug, Clone, PartialEq)]
pub struct AcceptedCommand {
    /// (joint index, target rad within the limits), in message order.
    pub targets: Vec<(usize, f64)>,
    /// Joint indices whose target was outside the limits and was clamped.
    pub clamped: Vec<usize>,
    /// The message's header stamp.
    pub stamp: Time,
}

/// Checks commands against one robot's joints.
#[derive(Debug, Clone)]
pub struct CommandChecker {
    index: HashMap<String, usize>,
    limits: Vec<(f64, f64)>,
    max_age_ns: i64,
    max_future_ns: i64,
}

impl CommandChecker {
    /// A checker for these joints; `max_age` zero disables the staleness check.
    pub fn new(joints: &[JointInfo], max_age: Duration) -> CommandChecker {
        CommandChecker {
            index: joints
                .iter()
                .enumerate()
                .map(|(i, j)| (j.name.clone(), i))
                .collect(),
            limits: joints.iter().map(|j| (j.lower_rad, j.upper_rad)).collect(),
            max_age_ns: i64::try_from(max_age.as_nanos()).unwrap_or(i64::MAX),
            max_future_ns: 0,
        }
    }

    /// The same, dropping commands stamped ahead of the bridge's clock by more than
    /// `max_future` (zero: no check).
    pub fn with_max_future(mut self, max_future: Duration) -> CommandChecker {
        self.max_future_ns = i64::try_from(max_future.as_nanos()).unwrap_or(i64::MAX);
        self
    }

    /// Checks `msg` at time `now` of the bridge's clock (`None`: no time yet, no staleness
    /// check).
    pub fn check(
        &self,
        msg: &JointTrajectory,
        now: Option<Time>,
    ) -> Result<AcceptedCommand, Rejected> {
        let reject = |reason, detail: String| Err(Rejected { reason, detail });
        if msg.joint_names.is_empty() {
            return reject(DropReason::NoJoints, "joint_names is empty".into());
        }
        let mut seen = vec![false; self.limits.len()];
        let mut indices = Vec::with_capacity(msg.joint_names.len());
        for name in &msg.joint_names {
            let Some(&i) = self.index.get(name) else {
                return reject(
                    DropReason::UnknownJoint,
                    format!("`{name}` is not a joint of the robot"),
                );
            };
            if seen[i] {
                return reject(
                    DropReason::DuplicateJoint,
                    format!("`{name}` is named twice"),
                );
            }
            seen[i] = true;
            indices.push(i);
        }
        let Some(first) = msg.points.first() else {
            return reject(DropReason::NoPoints, "no trajectory point".into());
        };
        let n = indices.len();
        for (k, p) in msg.points.iter().enumerate() {
            if p.positions.len() != n {
                return reject(
                    DropReason::CountMismatch,
                    format!(
                        "points[{k}] has {} positions for {n} joint names",
                        p.positions.len()
                    ),
                );
            }
            for (field, values) in [
                ("velocities", &p.velocities),
                ("accelerations", &p.accelerations),
                ("effort", &p.effort),
            ] {
                if !values.is_empty() && values.len() != n {
                    return reject(
                        DropReason::CountMismatch,
                        format!(
                            "points[{k}] has {} {field} for {n} joint names",
                            values.len()
                        ),
                    );
                }
            }
            for (field, values) in [
                ("positions", &p.positions),
                ("velocities", &p.velocities),
                ("accelerations", &p.accelerations),
                ("effort", &p.effort),
            ] {
                if let Some(j) = values.iter().position(|v| !v.is_finite()) {
                    return reject(
                        DropReason::NonFinite,
                        format!(
                            "points[{k}].{field}[{j}] ({}) is {}",
                            msg.joint_names[j], values[j]
                        ),
                    );
                }
            }
            if p.time_from_start.to_nanos() < 0 {
                return reject(
                    DropReason::NonFinite,
                    format!("points[{k}].time_from_start is negative"),
                );
            }
        }
        let stamp = msg.header.stamp;
        if let Some(now) = now
            && self.max_age_ns > 0
            && stamp != Time::default()
        {
            let age_ns = now.to_nanos().saturating_sub(stamp.to_nanos());
            if age_ns > self.max_age_ns {
                return reject(
                    DropReason::Stale,
                    format!(
                        "stamp {:.3} s is {:.3} s old (limit {:.3} s)",
                        stamp.as_secs_f64(),
                        age_ns as f64 * 1e-9,
                        self.max_age_ns as f64 * 1e-9
                    ),
                );
            }
        }
        if let Some(now) = now
            && self.max_future_ns > 0
            && stamp != Time::default()
        {
            let ahead_ns = stamp.to_nanos().saturating_sub(now.to_nanos());
            if ahead_ns > self.max_future_ns {
                return reject(
                    DropReason::Future,
                    format!(
                        "stamp {:.3} s is {:.3} s ahead of the bridge's time {:.3} s (limit {:.3} s)",
                        stamp.as_secs_f64(),
                        ahead_ns as f64 * 1e-9,
                        now.as_secs_f64(),
                        self.max_future_ns as f64 * 1e-9
                    ),
                );
            }
        }
        let mut clamped = Vec::new();
        let targets = indices
            .iter()
            .zip(&first.positions)
            .map(|(&i, &v)| {
                let (lo, hi) = self.limits[i];
                let c = v.clamp(lo, hi);
                if c != v {
                    clamped.push(i);
                }
                (i, c)
            })
            .collect();
        Ok(AcceptedCommand {
            targets,
            clamped,
            stamp,
        })
    }
}

/// Counters of the command input, published in diagnostics.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct InputCounters {
    /// Commands that passed the checks and were handed to the backend.
    pub accepted: u64,
    /// Accepted commands with at least one target clamped to a limit.
    pub clamped: u64,
    /// Accepted commands the backend refused (e.g. hardware not active, e-stop).
    pub refused_by_backend: u64,
    dropped: [u64; DropReason::ALL.len()],
    /// The latest drop.
    pub last_drop: Option<Rejected>,
}

impl InputCounters {
    /// Counts a dropped command.
    pub fn count_drop(&mut self, rejected: Rejected) {
        self.dropped[rejected.reason.index()] += 1;
        self.last_drop = Some(rejected);
    }

    /// Commands dropped for `reason`.
    pub fn dropped(&self, reason: DropReason) -> u64 {
        self.dropped[reason.index()]
    }

    /// Commands dropped for any reason.
    pub fn dropped_total(&self) -> u64 {
        self.dropped.iter().sum()
    }
}

/// Rate-limits a warning: at most one per key (e.g. a [`DropReason`]'s name) per `period`,
/// saying how many were left out since the last one.
#[derive(Debug, Clone)]
pub struct DropWarnings {
    period: Duration,
    last: HashMap<&'static str, (Instant, u64)>,
}

impl DropWarnings {
    pub fn new(period: Duration) -> DropWarnings {
        DropWarnings {
            period,
            last: HashMap::new(),
        }
    }

    /// `Some(n)`: log now, `n` events of this key were not logged since the last
    /// warning. `None`: stay silent (counted for the next warning).
    pub fn should_warn(&mut self, key: &'static str, now: Instant) -> Option<u64> {
        match self.last.get_mut(key) {
            Some((at, suppressed)) if now.saturating_duration_since(*at) < self.period => {
                *suppressed += 1;
                None
            }
            Some((at, suppressed)) => {
                let n = *suppressed;
                *at = now;
                *suppressed = 0;
                Some(n)
            }
            None => {
                self.last.insert(key, (now, 0));
                Some(0)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cpg_rbf_msgs::{std_msgs::Header, trajectory_msgs::JointTrajectoryPoint};

    fn joints() -> Vec<JointInfo> {
        crate::backend::unit_joints(&["a", "b", "c"])
    }

    fn msg(names: &[&str], positions: &[f64], stamp_s: i32) -> JointTrajectory {
        JointTrajectory {
            header: Header {
                stamp: Time {
                    sec: stamp_s,
                    nanosec: 0,
                },
                frame_id: String::new(),
            },
            joint_names: names.iter().map(|s| s.to_string()).collect(),
            points: vec![JointTrajectoryPoint {
                positions: positions.to_vec(),
                ..Default::default()
            }],
        }
    }

    fn reason(r: Result<AcceptedCommand, Rejected>) -> DropReason {
        r.expect_err("should be dropped").reason
    }

    #[test]
    fn a_good_command_maps_names_in_any_order_and_clamps() {
        let c = CommandChecker::new(&joints(), Duration::from_millis(500));
        let ok = c
            .check(
                &msg(&["c", "a"], &[0.5, 3.0], 10),
                Some(Time {
                    sec: 10,
                    nanosec: 0,
                }),
            )
            .expect("accepted");
        assert_eq!(ok.targets, vec![(2, 0.5), (0, 1.0)]);
        assert_eq!(ok.clamped, vec![0]);
    }

    #[test]
    fn every_bad_shape_has_its_reason() {
        let c = CommandChecker::new(&joints(), Duration::ZERO);
        let now = Some(Time::default());
        assert_eq!(
            reason(c.check(&msg(&[], &[], 0), now)),
            DropReason::NoJoints
        );
        assert_eq!(
            reason(c.check(&msg(&["a", "x"], &[0.0, 0.0], 0), now)),
            DropReason::UnknownJoint
        );
        assert_eq!(
            reason(c.check(&msg(&["a", "a"], &[0.0, 0.0], 0), now)),
            DropReason::DuplicateJoint
        );
        assert_eq!(
            reason(c.check(&msg(&["a", "b"], &[0.0], 0), now)),
            DropReason::CountMismatch
        );
        assert_eq!(
            reason(c.check(&msg(&["a", "b"], &[0.0, f64::NAN], 0), now)),
            DropReason::NonFinite
        );
        assert_eq!(
            reason(c.check(&msg(&["a"], &[f64::INFINITY], 0), now)),
            DropReason::NonFinite
        );
        let mut none = msg(&["a"], &[0.0], 0);
        none.points.clear();
        assert_eq!(reason(c.check(&none, now)), DropReason::NoPoints);
        let mut vel = msg(&["a", "b"], &[0.0, 0.0], 0);
        vel.points[0].velocities = vec![1.0];
        assert_eq!(reason(c.check(&vel, now)), DropReason::CountMismatch);
        let mut second = msg(&["a"], &[0.0], 0);
        second.points.push(JointTrajectoryPoint {
            positions: vec![f64::NAN],
            ..Default::default()
        });
        assert_eq!(reason(c.check(&second, now)), DropReason::NonFinite);
    }

    #[test]
    fn stale_stamps_are_dropped_zero_stamps_are_now() {
        let c = CommandChecker::new(&joints(), Duration::from_millis(500));
        let now = Some(Time {
            sec: 100,
            nanosec: 0,
        });
        assert_eq!(
            reason(c.check(&msg(&["a"], &[0.0], 99), now)),
            DropReason::Stale
        );
        assert!(c.check(&msg(&["a"], &[0.0], 0), now).is_ok(), "zero = now");
        assert!(c.check(&msg(&["a"], &[0.0], 100), now).is_ok());
        assert!(
            c.check(&msg(&["a"], &[0.0], 200), now).is_ok(),
            "future is fine"
        );
        assert!(
            c.check(&msg(&["a"], &[0.0], 99), None).is_ok(),
            "no clock yet"
        );
        let off = CommandChecker::new(&joints(), Duration::ZERO);
        assert!(
            off.check(&msg(&["a"], &[0.0], 1), now).is_ok(),
            "check disabled"
        );
    }

    /// A joint_trajectory stamped decades ahead was accepted by sim_bridge.
    #[test]
    fn stamps_ahead_by_more_than_the_tolerance_are_dropped() {
        let c = CommandChecker::new(&joints(), Duration::from_millis(500))
            .with_max_future(Duration::from_millis(500));
        let now = Some(Time {
            sec: 100,
            nanosec: 0,
        });
        let decades = msg(&["a"], &[0.0], 100 + 30 * 365 * 86_400);
        let r = c.check(&decades, now).unwrap_err();
        assert_eq!(r.reason, DropReason::Future);
        assert!(
            r.detail.contains("ahead") && r.detail.contains("limit 0.500"),
            "{}",
            r.detail
        );
        assert_eq!(
            reason(c.check(&msg(&["a"], &[0.0], 101), now)),
            DropReason::Future
        );
        let mut near = msg(&["a"], &[0.0], 100);
        near.header.stamp.nanosec = 400_000_000;
        assert!(c.check(&near, now).is_ok(), "within the tolerance");
        assert!(c.check(&msg(&["a"], &[0.0], 0), now).is_ok(), "zero = now");
        assert!(c.check(&decades, None).is_ok(), "no clock yet");
        let off = CommandChecker::new(&joints(), Duration::from_millis(500));
        assert!(off.check(&decades, now).is_ok(), "check disabled");
    }

    #[test]
    fn counters_and_rate_limited_warnings() {
        let mut k = InputCounters::default();
        k.count_drop(Rejected {
            reason: DropReason::Stale,
            detail: "x".into(),
        });
        k.count_drop(Rejected {
            reason: DropReason::Stale,
            detail: "y".into(),
        });
        assert_eq!(k.dropped(DropReason::Stale), 2);
        assert_eq!(k.dropped_total(), 2);
        assert_eq!(k.last_drop.as_ref().map(|r| r.detail.as_str()), Some("y"));

        let mut w = DropWarnings::new(Duration::from_secs(1));
        let t0 = Instant::now();
        assert_eq!(w.should_warn("stale", t0), Some(0));
        assert_eq!(w.should_warn("stale", t0), None);
        assert_eq!(w.should_warn("stale", t0), None);
        assert_eq!(w.should_warn("non_finite", t0), Some(0));
        assert_eq!(w.should_warn("stale", t0 + Duration::from_secs(2)), Some(2));
    }
}

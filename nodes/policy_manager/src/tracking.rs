//! Automatic leg-fault detection from joint tracking: a joint whose measured position
//! (`joint_states`) stays further than a tolerance from its latest command
//! (`joint_trajectory`) for a configured time makes its leg faulty.
//!
//! Only fresh data is compared: a command older than `stale_s` (no controller running) is
//! not. A joint is watched only once it has followed its command (error within the
//! tolerance) at least once: while a bridge is still moving the robot into its initial
//! pose and refusing commands (the hardware bridge's start-up), joints are far from the
//! controller's commands without being faulty. Legs already broken are not watched (their joints are held, and may legitimately
//! not follow). A detected fault is never cleared by tracking: once the controller runs a
//! policy holding the leg, the leg would "follow" again and swapping back would make it
//! fail again. Recovery comes from the service, the topic or a servo OK on diagnostics.

use std::collections::HashMap;

use cpg_rbf::RobotSpec;

use crate::faults::LegSet;

/// Settings of a [`TrackingMonitor`] (parameters `tracking.*`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingSettings {
    /// Largest tolerated |measured - commanded|, rad.
    pub tolerance_rad: f64,
    /// How long the error must stay above the tolerance, s.
    pub time_s: f64,
    /// Commands older than this are not compared, s.
    pub stale_s: f64,
}

impl Default for TrackingSettings {
    fn default() -> Self {
        TrackingSettings {
            tolerance_rad: 0.35,
            time_s: 0.5,
            stale_s: 0.5,
        }
    }
}

/// A leg found faulty.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingFault {
    /// The leg.
    pub leg: String,
    /// The joint that did not follow.
    pub joint: String,
    /// Its last tracking error, rad.
    pub error_rad: f64,
    /// For how long it was above the tolerance, s.
    pub for_s: f64,
}

#[derive(Debug, Clone, Default)]
struct JointWatch {
    leg: String,
    command_rad: Option<(f64, f64)>,
    off_since_s: Option<f64>,
    /// Has followed its command at least once.
    armed: bool,
}

/// Compares commands with measurements, joint by joint (pure: times are given).
#[derive(Debug, Clone)]
pub struct TrackingMonitor {
    settings: TrackingSettings,
    joints: HashMap<String, JointWatch>,
}

impl TrackingMonitor {
    /// A monitor for the joints of `spec`.
    pub fn new(spec: &RobotSpec, settings: TrackingSettings) -> TrackingMonitor {
        let joints = spec
            .legs
            .iter()
            .flat_map(|l| {
                l.joints.iter().map(|j| {
                    (
                        j.name.clone(),
                        JointWatch {
                            leg: l.name.clone(),
                            ..JointWatch::default()
                        },
                    )
                })
            })
            .collect();
        TrackingMonitor { settings, joints }
    }

    /// Changes the settings (timers carry on).
    pub fn set_settings(&mut self, settings: TrackingSettings) {
        self.settings = settings;
    }

    /// The settings.
    pub fn settings(&self) -> TrackingSettings {
        self.settings
    }

    /// Forgets that joints have followed (and any running timer): after a bridge stopped
    /// following commands, each joint must follow once again before it is watched.
    pub fn disarm(&mut self) {
        for w in self.joints.values_mut() {
            w.armed = false;
            w.off_since_s = None;
        }
    }

    /// Records the commanded positions (rad) of named joints at time `now_s`. Unknown
    /// names, missing or non-finite values are skipped.
    pub fn on_command(&mut self, names: &[String], positions_rad: &[f64], now_s: f64) {
        for (name, p) in names.iter().zip(positions_rad) {
            if let Some(w) = self.joints.get_mut(name)
                && p.is_finite()
            {
                w.command_rad = Some((*p, now_s));
            }
        }
    }

    /// Compares measured positions (rad) of named joints at `now_s` with their commands;
    /// returns the legs (not in `ignore`) found faulty now, one fault per leg.
    pub fn on_state(
        &mut self,
        names: &[String],
        positions_rad: &[f64],
        now_s: f64,
        ignore: &LegSet,
    ) -> Vec<TrackingFault> {
        let s = self.settings;
        let mut faults: Vec<TrackingFault> = Vec::new();
        for (name, measured) in names.iter().zip(positions_rad) {
            let Some(w) = self.joints.get_mut(name) else {
                continue;
            };
            let fresh = w
                .command_rad
                .filter(|(_, t)| now_s - t <= s.stale_s && now_s >= *t - s.stale_s);
            let (Some((command, _)), true) = (fresh, measured.is_finite()) else {
                w.off_since_s = None;
                continue;
            };
            if ignore.contains(&w.leg) {
                w.off_since_s = None;
                continue;
            }
            let error = (measured - command).abs();
            if error <= s.tolerance_rad {
                w.off_since_s = None;
                w.armed = true;
                continue;
            }
            if !w.armed {
                continue;
            }
            let since = *w.off_since_s.get_or_insert(now_s);
            if now_s - since >= s.time_s && !faults.iter().any(|f| f.leg == w.leg) {
                faults.push(TrackingFault {
                    leg: w.leg.clone(),
                    joint: name.clone(),
                    error_rad: error,
                    for_s: now_s - since,
                });
            }
        }
        for f in &faults {
            for w in self.joints.values_mut().filter(|w| w.leg == f.leg) {
                w.off_since_s = None;
            }
        }
        faults
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn morf() -> RobotSpec {
        robot_model::RobotModel::load_by_name("morf").unwrap().spec
    }

    fn names(spec: &RobotSpec) -> Vec<String> {
        spec.joint_names().into_iter().map(String::from).collect()
    }

    #[test]
    fn a_joint_that_does_not_follow_for_the_time_makes_its_leg_faulty() {
        let spec = morf();
        let n = names(&spec);
        let mut m = TrackingMonitor::new(&spec, TrackingSettings::default());
        let pose = spec.initial_pose_rad();
        let mut stuck = pose.clone();
        stuck[13] += 0.8; // r2_cf
        let none = LegSet::new();
        // It follows first, then gets stuck.
        m.on_command(&n, &pose, -0.1);
        assert!(m.on_state(&n, &pose, -0.095, &none).is_empty());
        let mut found = Vec::new();
        for k in 0..60 {
            let t = f64::from(k) / 60.0;
            m.on_command(&n, &pose, t);
            found = m.on_state(&n, &stuck, t + 0.005, &none);
            if !found.is_empty() {
                assert!(t >= 0.5, "faulty after only {t} s");
                break;
            }
        }
        assert_eq!(found.len(), 1, "R2 found faulty within 1 s");
        assert_eq!(found[0].leg, "R2");
        assert_eq!(found[0].joint, "r2_cf");
        assert!((found[0].error_rad - 0.8).abs() < 1e-9);
    }

    /// Regression: during the hardware bridge's start-up move (commands refused, joints
    /// still far from the controller's pose) every leg was found faulty.
    #[test]
    fn joints_that_have_not_yet_followed_are_not_faulty() {
        let spec = morf();
        let n = names(&spec);
        let mut m = TrackingMonitor::new(&spec, TrackingSettings::default());
        let pose = spec.initial_pose_rad();
        let none = LegSet::new();
        // Six seconds of moving in from far away: nothing found.
        for k in 0..360 {
            let t = f64::from(k) / 60.0;
            let far: Vec<f64> = pose.iter().map(|p| p + 1.0 * (1.0 - t / 6.0)).collect();
            m.on_command(&n, &pose, t);
            assert!(
                m.on_state(&n, &far, t + 0.005, &none).is_empty(),
                "fault at {t} s of the start-up"
            );
        }
        // Arrived and following; then r2_cf sticks: found.
        let mut stuck = pose.clone();
        m.on_command(&n, &pose, 6.0);
        assert!(m.on_state(&n, &pose, 6.005, &none).is_empty());
        stuck[13] += 0.8;
        let found = (1..60).find_map(|k| {
            let t = 6.0 + f64::from(k) / 60.0;
            m.on_command(&n, &pose, t);
            m.on_state(&n, &stuck, t + 0.005, &none).into_iter().next()
        });
        assert_eq!(found.map(|f| f.leg), Some("R2".to_string()));
    }

    #[test]
    fn small_errors_short_glitches_stale_commands_and_ignored_legs_are_no_fault() {
        let spec = morf();
        let n = names(&spec);
        let mut m = TrackingMonitor::new(&spec, TrackingSettings::default());
        let pose = spec.initial_pose_rad();
        let none = LegSet::new();
        for k in 0..120 {
            let t = f64::from(k) / 60.0;
            m.on_command(&n, &pose, t);
            let mut meas = pose.clone();
            meas[0] += 0.3; // l1_tc: within tolerance
            if k % 2 == 0 {
                meas[4] += 1.0; // l2_cf: a glitch every other sample, never 0.5 s in a row
            }
            assert!(m.on_state(&n, &meas, t, &none).is_empty(), "tick {k}");
        }
        // Stale command: nothing compared.
        let mut m = TrackingMonitor::new(&spec, TrackingSettings::default());
        m.on_command(&n, &pose, 0.0);
        for k in 0..120 {
            let mut far = pose.clone();
            far[13] += 1.0;
            assert!(
                m.on_state(&n, &far, 1.0 + f64::from(k) / 60.0, &none)
                    .is_empty()
            );
        }
        // Ignored (already broken) leg.
        let mut m = TrackingMonitor::new(&spec, TrackingSettings::default());
        let r2: LegSet = ["R2".to_string()].into();
        for k in 0..120 {
            let t = f64::from(k) / 60.0;
            m.on_command(&n, &pose, t);
            let mut far = pose.clone();
            far[13] += 1.0;
            assert!(m.on_state(&n, &far, t, &r2).is_empty());
        }
    }
}

//! Automatic leg-fault detection from joint tracking: each joint's measured position
//! (`joint_states`) is compared with its latest command (`joint_trajectory`) over a sliding
//! window of `time_s`, and its leg is faulty when, over a full window,
//!
//! - the mean |measured - commanded| is above `tolerance_rad` (the joint is off its
//!   command: stuck, jammed, pushed away), or
//! - the command swept at least [`MIN_EXCURSION_RAD`] but the joint moved less than
//!   `follow_ratio` of that sweep while being away from its command, a mean error of at
//!   least [`NOT_MOVING_MIN_ERROR_FRACTION`] of the sweep (the joint does not move: a held
//!   or dead leg; a joint that only misses a brief blip of its command is near it the rest
//!   of the window and is not judged by its sweep).
//!
//! Judging a window rather than each sample is what lets a healthy leg lag: in rapier, the
//! middle-leg CF/FT joints of the shipped MORF policies are 0.6-1.1 rad behind their
//! targets for half a second at a time under load, yet over two seconds their mean error
//! stays below 0.65 rad and they move at least 0.59 of what they are commanded to; a
//! virtually broken R2 has a mean CF error of 1.65 rad and moves 0.01 of it
//! (`tests/tracking_in_sim.rs` measures both).
//!
//! Each measurement is compared with the command in effect at its own time (both by their
//! header stamps when those are on this node's clock), not with whichever command arrived
//! last: a receiver that falls behind (the demo in lockstep runs ~10x real time and drops
//! samples) otherwise compares out-of-step pairs and flagged healthy legs (R1, R3, L2 in 2
//! of 5 lockstep demos; 0 of 6 since). Only fresh data is compared: a command older than
//! `stale_s` (no controller running) is not, and breaks the window, as does a gap of
//! `stale_s` between comparisons. After a fault every window starts again. A joint is watched only once it has followed its command
//! (error within the tolerance) at least once: while a bridge is still moving the robot
//! into its initial pose and refusing commands (the hardware bridge's start-up), joints are
//! far from the controller's commands without being faulty. Legs already broken are not
//! watched (their joints are held, and may legitimately not follow). A detected fault is
//! never cleared by tracking: once the controller runs a policy holding the leg, the leg
//! would "follow" again and swapping back would make it fail again. Recovery comes from the
//! service, the topic or a servo OK on diagnostics.

use std::collections::{HashMap, VecDeque};
use std::fmt;

use cpg_rbf::RobotSpec;

use crate::faults::LegSet;

/// Smallest commanded sweep (max - min over the window, rad) for which a joint is required
/// to move (`follow_ratio`); below it (a pose held still) only the mean error is judged.
pub const MIN_EXCURSION_RAD: f64 = 0.1;

/// A joint that does not move is faulty only if its mean error over the window is at least
/// this fraction of the commanded sweep. A joint stuck mid-way of a sinusoidal command is
/// 0.32 of the sweep away on average, one stuck at an end 0.5; laikago_direct's hips had a
/// mean error of 0.007 rad against a 0.2 rad commanded sweep (the command leaves their pose
/// for a few ticks and they do not follow): 0.035 of it.
pub const NOT_MOVING_MIN_ERROR_FRACTION: f64 = 0.2;

/// A joint that does not move is faulty only if its mean error over the window is at least
/// this too, rad: MORF-D's policy sweeps R3's TC by 0.10 rad, which the loaded joint follows
/// to within 0.022 rad on average while moving 0.017 rad of it; a leg held broken is
/// 0.17-1.65 rad off.
pub const NOT_MOVING_MIN_ERROR_RAD: f64 = 0.1;

/// Most commands kept per joint for matching measurements by time (600 at 60 Hz is 10 s,
/// far more than `stale_s` allows).
const MAX_COMMANDS: usize = 600;

/// Settings of a [`TrackingMonitor`] (parameters `tracking.*`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingSettings {
    /// Largest tolerated mean |measured - commanded| over the window, rad.
    pub tolerance_rad: f64,
    /// Length of the window a joint is judged over, s: a fault needs this long of fresh
    /// comparisons.
    pub time_s: f64,
    /// Smallest tolerated (measured sweep / commanded sweep) over the window when the
    /// command sweeps at least [`MIN_EXCURSION_RAD`]; 0 turns this test off.
    pub follow_ratio: f64,
    /// Commands older than this are not compared, s.
    pub stale_s: f64,
}

impl Default for TrackingSettings {
    fn default() -> Self {
        TrackingSettings {
            tolerance_rad: 0.8,
            time_s: 2.0,
            follow_ratio: 0.25,
            stale_s: 0.5,
        }
    }
}

/// Why a joint was found not to follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackingFaultKind {
    /// Mean error over the window above the tolerance.
    OffCommand,
    /// Commanded to move, moved less than `follow_ratio` of it.
    NotMoving,
}

/// A leg found faulty.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingFault {
    /// The leg.
    pub leg: String,
    /// The joint that did not follow.
    pub joint: String,
    /// Why.
    pub kind: TrackingFaultKind,
    /// Mean |measured - commanded| over the window, rad.
    pub mean_error_rad: f64,
    /// Commanded sweep (max - min) over the window, rad.
    pub commanded_sweep_rad: f64,
    /// Measured sweep over the window, rad.
    pub measured_sweep_rad: f64,
    /// Length of the window judged, s.
    pub window_s: f64,
}

impl fmt::Display for TrackingFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = match self.kind {
            TrackingFaultKind::OffCommand => "was off its command",
            TrackingFaultKind::NotMoving => "did not move with its command",
        };
        write!(
            f,
            "joint {} of leg {} {what} over {:.2} s (mean error {:.3} rad, moved {:.3} rad of \
             {:.3} rad commanded)",
            self.joint,
            self.leg,
            self.window_s,
            self.mean_error_rad,
            self.measured_sweep_rad,
            self.commanded_sweep_rad
        )
    }
}

/// One comparison: time (s), commanded and measured position (rad).
#[derive(Debug, Clone, Copy)]
struct Sample {
    t_s: f64,
    command_rad: f64,
    measured_rad: f64,
}

#[derive(Debug, Clone, Default)]
struct JointWatch {
    leg: String,
    /// Recent commands (time s, position rad), oldest first: a measurement is compared with
    /// the command in effect at its own time, not with whichever arrived last (a receiver
    /// that falls behind, e.g. the demo in lockstep at ~10x real time, gets commands and
    /// measurements out of step).
    commands: VecDeque<(f64, f64)>,
    /// Comparisons of the last `time_s`.
    window: VecDeque<Sample>,
    /// Start of the current unbroken run of comparisons.
    since_s: Option<f64>,
    /// Has followed its command at least once.
    armed: bool,
}

impl JointWatch {
    fn restart(&mut self) {
        self.window.clear();
        self.since_s = None;
    }

    /// Adds a comparison at `now_s` and judges the window once it is full.
    fn judge(
        &mut self,
        joint: &str,
        now_s: f64,
        command_rad: f64,
        measured_rad: f64,
        s: &TrackingSettings,
    ) -> Option<TrackingFault> {
        if self
            .window
            .back()
            .is_some_and(|b| now_s < b.t_s || now_s - b.t_s > s.stale_s)
        {
            // Time went back (a simulation reset), or a gap in the comparisons (samples
            // dropped): the window is no longer an unbroken run; start again.
            self.restart();
        }
        let since = *self.since_s.get_or_insert(now_s);
        self.window.push_back(Sample {
            t_s: now_s,
            command_rad,
            measured_rad,
        });
        while self
            .window
            .front()
            .is_some_and(|f| f.t_s < now_s - s.time_s)
        {
            self.window.pop_front();
        }
        if now_s - since < s.time_s {
            return None;
        }
        let n = self.window.len() as f64;
        let mean_error = self
            .window
            .iter()
            .map(|x| (x.measured_rad - x.command_rad).abs())
            .sum::<f64>()
            / n;
        let sweep = |f: fn(&Sample) -> f64| {
            let (lo, hi) = self
                .window
                .iter()
                .map(f)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(v), hi.max(v))
                });
            hi - lo
        };
        let commanded = sweep(|x| x.command_rad);
        let measured = sweep(|x| x.measured_rad);
        let kind = if mean_error > s.tolerance_rad {
            TrackingFaultKind::OffCommand
        } else if s.follow_ratio > 0.0
            && commanded >= MIN_EXCURSION_RAD
            && measured < s.follow_ratio * commanded
            && mean_error
                >= (NOT_MOVING_MIN_ERROR_FRACTION * commanded).max(NOT_MOVING_MIN_ERROR_RAD)
        {
            TrackingFaultKind::NotMoving
        } else {
            return None;
        };
        Some(TrackingFault {
            leg: self.leg.clone(),
            joint: joint.to_string(),
            kind,
            mean_error_rad: mean_error,
            commanded_sweep_rad: commanded,
            measured_sweep_rad: measured,
            window_s: now_s - self.window[0].t_s,
        })
    }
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

    /// Changes the settings (windows carry on; a longer window fills up first).
    pub fn set_settings(&mut self, settings: TrackingSettings) {
        self.settings = settings;
    }

    /// The settings.
    pub fn settings(&self) -> TrackingSettings {
        self.settings
    }

    /// Forgets that joints have followed (and their windows): after a bridge stopped
    /// following commands, each joint must follow once again before it is watched.
    pub fn disarm(&mut self) {
        for w in self.joints.values_mut() {
            w.armed = false;
            w.restart();
        }
    }

    /// Records the commanded positions (rad) of named joints at time `t_s` (the time the
    /// command is for). Unknown names, missing or non-finite values are skipped. Commands
    /// older than `stale_s` before the newest are forgotten; a time before the newest
    /// (a simulation reset) forgets them all.
    pub fn on_command(&mut self, names: &[String], positions_rad: &[f64], t_s: f64) {
        let keep_s = self.settings.stale_s;
        for (name, p) in names.iter().zip(positions_rad) {
            if let Some(w) = self.joints.get_mut(name)
                && p.is_finite()
            {
                if w.commands.back().is_some_and(|&(t, _)| t_s < t) {
                    w.commands.clear();
                }
                w.commands.push_back((t_s, *p));
                while w.commands.len() > MAX_COMMANDS
                    || w.commands.front().is_some_and(|&(t, _)| t < t_s - keep_s)
                {
                    w.commands.pop_front();
                }
            }
        }
    }

    /// Compares measured positions (rad) of named joints at `now_s` with their commands;
    /// returns the leg (not in `ignore`) found faulty now, if any: at most one per call.
    ///
    /// A fault changes what the robot does (a swap to the policy for the broken leg), so
    /// every joint's window starts again after one: a window that spans the break judges
    /// the other legs under a load they will not carry on the new policy. Measured in the
    /// demo: with R2 hanging, R1's TC moved 0.22 rad of 0.91 commanded in the window that
    /// found R2, and both were reported broken at once; R1 followed again on MORF-D's
    /// policy. When several legs fail the same window, the worst is reported (off its
    /// command before not moving, then the larger mean error); a leg that really fails too
    /// is found one window later.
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
            // The command in effect at `now_s`: the latest one not after it.
            let in_effect = w.commands.iter().rev().find(|&&(t, _)| t <= now_s + 1e-9);
            let command = match in_effect {
                Some(&(t, c)) if now_s - t <= s.stale_s && measured.is_finite() => c,
                // A measurement older than every command kept (it arrived late): skipped.
                None if w
                    .commands
                    .front()
                    .is_some_and(|&(t, _)| t - now_s <= s.stale_s) =>
                {
                    continue;
                }
                _ => {
                    w.restart();
                    continue;
                }
            };
            if ignore.contains(&w.leg) {
                w.restart();
                continue;
            }
            if (measured - command).abs() <= s.tolerance_rad {
                w.armed = true;
            }
            if !w.armed {
                continue;
            }
            if let Some(f) = w.judge(name, now_s, command, *measured, &s) {
                faults.push(f);
            }
        }
        let worst = faults.into_iter().max_by(|a, b| {
            let rank = |f: &TrackingFault| match f.kind {
                TrackingFaultKind::OffCommand => 1,
                TrackingFaultKind::NotMoving => 0,
            };
            rank(a)
                .cmp(&rank(b))
                .then(a.mean_error_rad.total_cmp(&b.mean_error_rad))
        });
        if worst.is_some() {
            for w in self.joints.values_mut() {
                w.restart();
            }
        }
        worst.into_iter().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const R2_CF: usize = 13;

    fn morf() -> RobotSpec {
        robot_model::RobotModel::load_by_name("morf").unwrap().spec
    }

    fn names(spec: &RobotSpec) -> Vec<String> {
        spec.joint_names().into_iter().map(String::from).collect()
    }

    /// MORF, its joint names, a monitor on the default settings, the initial pose (rad), no
    /// ignored leg.
    fn fixture() -> (RobotSpec, Vec<String>, TrackingMonitor, Vec<f64>, LegSet) {
        let spec = morf();
        (
            spec.clone(),
            names(&spec),
            TrackingMonitor::new(&spec, TrackingSettings::default()),
            spec.initial_pose_rad(),
            LegSet::new(),
        )
    }

    /// Runs `monitor` at 60 Hz from `from_s` to `to_s` with the command and measurement
    /// given by `at(t)`; returns the first fault and its time.
    fn run(
        m: &mut TrackingMonitor,
        n: &[String],
        (from_s, to_s): (f64, f64),
        ignore: &LegSet,
        at: impl Fn(f64) -> (Vec<f64>, Vec<f64>),
    ) -> Option<(f64, TrackingFault)> {
        let ticks = ((to_s - from_s) * 60.0).round() as u32;
        (0..ticks).find_map(|k| {
            let t = from_s + f64::from(k) / 60.0;
            let (command, measured) = at(t);
            m.on_command(n, &command, t);
            let found = m.on_state(n, &measured, t + 0.005, ignore);
            assert!(found.len() <= 1, "{found:?}");
            found.into_iter().next().map(|f| (t, f))
        })
    }

    #[test]
    fn a_joint_off_its_command_over_the_window_makes_its_leg_faulty() {
        let (_, n, mut m, pose, none) = fixture();
        // Three seconds following, then r2_cf sticks 1.2 rad off: the 2 s window's mean
        // error passes 0.8 rad once two thirds of it are stuck, 1.33 s later.
        let found = run(&mut m, &n, (0.0, 6.0), &none, |t| {
            let mut measured = pose.clone();
            if t >= 3.0 {
                measured[R2_CF] += 1.2;
            }
            (pose.clone(), measured)
        });
        let (t, f) = found.expect("R2 found faulty");
        assert!((4.25..4.45).contains(&t), "found at {t} s");
        assert_eq!((f.leg.as_str(), f.joint.as_str()), ("R2", "r2_cf"));
        assert_eq!(f.kind, TrackingFaultKind::OffCommand);
        assert!(f.mean_error_rad > 0.8 && f.mean_error_rad < 0.85, "{f:?}");
        assert!((f.window_s - 2.0).abs() < 0.02, "{f:?}");
        assert!(
            f.to_string()
                .contains("r2_cf of leg R2 was off its command"),
            "{f}"
        );
    }

    #[test]
    fn a_joint_that_does_not_move_with_its_command_makes_its_leg_faulty() {
        let (_, n, mut m, pose, none) = fixture();
        let w = std::f64::consts::TAU / 3.33;
        // Every joint swings +-0.5 rad; r2_cf follows for 4 s, then stays at the middle of
        // its swing: its mean error (0.32 rad) is within the tolerance, but it does not move.
        let found = run(&mut m, &n, (0.0, 8.0), &none, |t| {
            let command: Vec<f64> = pose.iter().map(|p| p + 0.5 * (w * t).sin()).collect();
            let mut measured = command.clone();
            if t >= 4.0 {
                measured[R2_CF] = pose[R2_CF];
            }
            (command, measured)
        });
        let (t, f) = found.expect("R2 found faulty");
        assert!((5.5..6.05).contains(&t), "found at {t} s");
        assert_eq!((f.leg.as_str(), f.joint.as_str()), ("R2", "r2_cf"));
        assert_eq!(f.kind, TrackingFaultKind::NotMoving);
        assert!(f.mean_error_rad < 0.8, "{f:?}");
        assert!(f.measured_sweep_rad < 0.25 * f.commanded_sweep_rad, "{f:?}");
    }

    /// R2 hangs 1.3 rad off its command and R1's TC, loaded by the hanging leg, sticks 1.2
    /// rad off: R2 is found first, every window starts again, and R1, following again after
    /// the swap, is never reported (with only R2's windows restarted it was found 0.1 s
    /// after R2). Had R1 kept failing, it would be found one window later.
    #[test]
    fn after_a_fault_every_window_starts_again() {
        let (spec, n, mut m, pose, _) = fixture();
        let r1_tc = n.iter().position(|j| j == "r1_tc").unwrap();
        let walk = |m: &mut TrackingMonitor, r1_back_s: f64| {
            let mut found: Vec<(f64, TrackingFault)> = Vec::new();
            for k in 0..(9 * 60) {
                let t = f64::from(k) / 60.0;
                let mut measured = pose.clone();
                if t >= 3.0 {
                    measured[R2_CF] += 1.3;
                    if t < r1_back_s {
                        measured[r1_tc] += 1.2;
                    }
                }
                // A leg found broken is ignored from then on, as policy_manager does.
                let ignore: LegSet = found.iter().map(|(_, f)| f.leg.clone()).collect();
                m.on_command(&n, &pose, t);
                let now = m.on_state(&n, &measured, t + 0.005, &ignore);
                assert!(now.len() <= 1, "{now:?}");
                found.extend(now.into_iter().map(|f| (t, f)));
            }
            found
        };
        let found = walk(&mut m, 4.6);
        let legs: Vec<&str> = found.iter().map(|(_, f)| f.leg.as_str()).collect();
        assert_eq!(legs, ["R2"], "{found:?}");
        let mut m = TrackingMonitor::new(&spec, TrackingSettings::default());
        let found = walk(&mut m, f64::INFINITY);
        let legs: Vec<&str> = found.iter().map(|(_, f)| f.leg.as_str()).collect();
        assert_eq!(legs, ["R2", "R1"], "{found:?}");
        let gap = found[1].0 - found[0].0;
        assert!((1.9..2.1).contains(&gap), "R1 found {gap:.3} s after R2");
    }

    /// Two legs failing the same comparison give one fault, the worse (off its command
    /// before not moving, then the larger error): after R2 is found, both windows fill
    /// again together and R2 (1.3 rad off) is reported again, not R1 (1.2 rad off).
    #[test]
    fn two_legs_failing_one_comparison_report_the_worse() {
        let (_, n, mut m, pose, none) = fixture();
        let r1_tc = n.iter().position(|j| j == "r1_tc").unwrap();
        let mut found = Vec::new();
        for k in 0..(7 * 60) {
            let t = f64::from(k) / 60.0;
            let mut measured = pose.clone();
            if t >= 3.0 {
                measured[R2_CF] += 1.3;
                measured[r1_tc] += 1.2;
            }
            m.on_command(&n, &pose, t);
            let now = m.on_state(&n, &measured, t + 0.005, &none);
            assert!(now.len() <= 1, "{now:?}");
            found.extend(now.into_iter().map(|f| (t, f.leg)));
        }
        let legs: Vec<&str> = found.iter().map(|(_, l)| l.as_str()).collect();
        assert_eq!(legs, ["R2", "R2"], "{found:?}");
        assert!((1.9..2.1).contains(&(found[1].0 - found[0].0)), "{found:?}");
    }

    /// Regression: laikago_direct's hips hold a pose whose command leaves it for a few ticks
    /// (0.2 rad); the joint does not follow the blip, but it is on its command otherwise.
    #[test]
    fn a_joint_that_misses_a_brief_blip_of_its_command_is_no_fault() {
        let (_, n, mut m, pose, none) = fixture();
        let found = run(&mut m, &n, (0.0, 8.0), &none, |t| {
            let mut command = pose.clone();
            if t % 2.0 < 0.1 {
                command[R2_CF] += 0.2;
            }
            (command, pose.clone())
        });
        assert!(found.is_none(), "{found:?}");
    }

    /// Regression: the shipped policies' middle legs lag their targets by up to 1.1 rad for
    /// half a second at a time in rapier, and a per-sample rule (0.35 rad for 0.5 s) found
    /// every middle leg faulty within seconds of walking.
    #[test]
    fn a_healthy_joint_that_lags_and_undershoots_is_no_fault() {
        let (_, n, mut m, pose, none) = fixture();
        let w = std::f64::consts::TAU / 3.33;
        let at = |t: f64| {
            let command: Vec<f64> = pose.iter().map(|p| p + 1.2 * (w * t).sin()).collect();
            let measured: Vec<f64> = pose.iter().map(|p| p + 0.8 * (w * t - 0.8).sin()).collect();
            (command, measured)
        };
        // Far off for long stretches, sample by sample ...
        let (mut worst_rad, mut off_s, mut longest_off_s) = (0.0_f64, 0.0, 0.0_f64);
        for k in 0..600 {
            let (c, me) = at(f64::from(k) / 60.0);
            let e = (c[R2_CF] - me[R2_CF]).abs();
            worst_rad = worst_rad.max(e);
            off_s = if e > 0.35 { off_s + 1.0 / 60.0 } else { 0.0 };
            longest_off_s = longest_off_s.max(off_s);
        }
        assert!(
            worst_rad > 0.85 && longest_off_s > 0.8,
            "{worst_rad} {longest_off_s}"
        );
        // ... but following over each window.
        assert_eq!(run(&mut m, &n, (0.0, 20.0), &none, at), None);
    }

    /// Regression: during the hardware bridge's start-up move (commands refused, joints
    /// still far from the controller's pose) every leg was found faulty.
    #[test]
    fn joints_that_have_not_yet_followed_are_not_faulty() {
        let (_, n, mut m, pose, none) = fixture();
        // Six seconds of moving in from far away: nothing found.
        let start_up = run(&mut m, &n, (0.0, 6.0), &none, |t| {
            let far: Vec<f64> = pose.iter().map(|p| p + 1.5 * (1.0 - t / 6.0)).collect();
            (pose.clone(), far)
        });
        assert_eq!(start_up, None);
        // Arrived and following; then r2_cf sticks: found.
        let found = run(&mut m, &n, (6.0, 12.0), &none, |t| {
            let mut measured = pose.clone();
            if t >= 7.0 {
                measured[R2_CF] += 1.2;
            }
            (pose.clone(), measured)
        });
        assert_eq!(found.map(|(_, f)| f.leg), Some("R2".to_string()));
    }

    #[test]
    fn small_errors_glitches_held_poses_stale_commands_and_ignored_legs_are_no_fault() {
        let (spec, n, mut m, pose, none) = fixture();
        // A held pose (nothing to sweep), one joint 0.3 rad off, another glitching 1.5 rad
        // every other sample (mean 0.75 rad).
        let found = run(&mut m, &n, (0.0, 10.0), &none, |t| {
            let mut measured = pose.clone();
            measured[0] += 0.3;
            if (t * 60.0).round() as i64 % 2 == 0 {
                measured[4] += 1.5;
            }
            (pose.clone(), measured)
        });
        assert_eq!(found, None);
        // Followed, then the commands stop (stale) while r2_cf drifts away: not compared.
        let mut m = TrackingMonitor::new(&spec, TrackingSettings::default());
        assert_eq!(
            run(&mut m, &n, (0.0, 1.0), &none, |_| (
                pose.clone(),
                pose.clone()
            )),
            None
        );
        for k in 0..300 {
            let mut far = pose.clone();
            far[R2_CF] += 1.2;
            assert!(
                m.on_state(&n, &far, 1.0 + f64::from(k) / 60.0, &none)
                    .is_empty()
            );
        }
        // An ignored (already broken) leg.
        let mut m = TrackingMonitor::new(&spec, TrackingSettings::default());
        let r2: LegSet = ["R2".to_string()].into();
        let found = run(&mut m, &n, (0.0, 10.0), &r2, |t| {
            let mut measured = pose.clone();
            if t >= 1.0 {
                measured[R2_CF] += 1.2;
            }
            (pose.clone(), measured)
        });
        assert_eq!(found, None);
    }
}

//! What the goals should be: the first phase of [`crate::Bridge::cycle`], pure and I/O-free.
//!
//! [`Goals`] holds, per joint, the goal sent to the servo and the target it moves towards,
//! the start-up move, the joints rejoining after a recovery, and the command watchdog.
//! [`Goals::step`] is one cycle of it at time `now` (passed in, so tests use synthetic
//! time), given the bridge's lifecycle state and the positions measured in the previous
//! cycle:
//!
//! - `Activating`: one step of the start-up move, a straight line in joint space from the
//!   start pose to the initial pose, every joint arriving together. It advances by cycles,
//!   not by wall time: each cycle moves every joint by at most `startup_speed_rad_s x
//!   period`, so neither the configure time before it nor a stall during it makes a step
//!   bigger. On arrival the bridge is `Active` ([`GoalStep::started_up`]).
//! - `Active`: the watchdog first: no command for `hold_after_ms` holds the position
//!   measured then (the goal where a joint was not read), no command for
//!   `torque_off_after_ms` asks for torque off ([`GoalStep::torque_off`]). Then every goal
//!   steps towards its target by at most `speed x dt`, `dt` the time since the previous
//!   cycle capped at the period (a late cycle is one step, never a catch-up; a joint
//!   rejoining after a recovery moves at `startup_speed_rad_s` until it reaches its
//!   target, the others at `max_speed_rad_s`).
//! - Every state: each goal is clamped into its joint's limits (a NaN goal goes to the
//!   limits' point nearest 0 rad).
//!
//! The step rule is `rate_limiter`'s ([`max_step_rad`], [`step_towards`]), the clamp is
//! [`JointCalibration::clamp_rad`].

use std::time::{Duration, Instant};

use serde::Serialize;

use crate::bridge::BridgeState;
use crate::config::WatchdogConfig;
use crate::convert::JointCalibration;
use rate_limiter::{max_step_rad, step_towards};

/// Watchdog state (meaningful while `Active`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WatchdogState {
    /// Commands arrive in time.
    Fed,
    /// No command for `hold_after_ms`: holding the position reached then.
    Holding,
    /// No command for `torque_off_after_ms`: torque was turned off (state `Inactive`).
    TorqueOff,
}

/// The settings the goals follow (from `hardware.yaml`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalRules {
    /// The control period (s): the largest `dt` of one step.
    pub period: Duration,
    /// Speed of the start-up move and of a joint rejoining after a recovery (rad/s).
    pub startup_speed_rad_s: f64,
    /// Rate limit of the goals while following commands (rad/s).
    pub max_speed_rad_s: f64,
    pub watchdog: WatchdogConfig,
}

/// The start-up move under way.
#[derive(Debug, Clone)]
struct StartupMove {
    to: Vec<f64>,
    /// Per joint, the step of one cycle (rad): its share of the straight line.
    step_rad: Vec<f64>,
}

/// What one [`Goals::step`] asks of the cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GoalStep {
    /// The start-up move arrived this cycle: the bridge is `Active` from now on.
    pub started_up: bool,
    /// No command for `torque_off_after_ms`: turn torque off instead of writing goals
    /// (then [`Goals::torque_turned_off`]).
    pub torque_off: bool,
}

/// Goals, targets, start-up move and watchdog of every joint (configuration order).
#[derive(Debug, Clone)]
pub struct Goals {
    limits: Vec<JointCalibration>,
    rules: GoalRules,
    goal_rad: Vec<f64>,
    target_rad: Vec<f64>,
    rejoining: Vec<bool>,
    startup: Option<StartupMove>,
    watchdog: WatchdogState,
    last_command_at: Option<Instant>,
    last_cycle_at: Option<Instant>,
}

impl Goals {
    /// Goals for joints with these limits (`limits[i].min_rad..=max_rad`), every goal and
    /// target at the limits' point nearest 0 rad, the watchdog fed.
    pub fn new(limits: Vec<JointCalibration>, rules: GoalRules) -> Self {
        let zero: Vec<f64> = limits.iter().map(|c| c.clamp_rad(0.0, 0.0)).collect();
        Self {
            rejoining: vec![false; limits.len()],
            goal_rad: zero.clone(),
            target_rad: zero,
            limits,
            rules,
            startup: None,
            watchdog: WatchdogState::Fed,
            last_command_at: None,
            last_cycle_at: None,
        }
    }

    /// The goal of each joint (rad), within its limits after every [`Self::step`].
    pub fn goal_rad(&self) -> &[f64] {
        &self.goal_rad
    }

    /// The target of each joint (rad): where its goal is heading.
    pub fn target_rad(&self) -> &[f64] {
        &self.target_rad
    }

    pub fn watchdog(&self) -> WatchdogState {
        self.watchdog
    }

    /// Whether a start-up move is under way.
    pub fn starting_up(&self) -> bool {
        self.startup.is_some()
    }

    /// Starts the move from `start_rad` (the pose the servos hold now) to `to_rad` (both
    /// within the limits, one value per joint): each cycle moves joint `i` by `step x
    /// |start_i - to_i| / max_j |start_j - to_j|`, `step = startup_speed_rad_s x period`.
    /// `now` is the watchdog's reference until the move arrives; no joint is rejoining.
    pub fn start_up(&mut self, start_rad: Vec<f64>, to_rad: &[f64], now: Instant) {
        let max_delta = start_rad
            .iter()
            .zip(to_rad)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let cycle_step = max_step_rad(self.rules.startup_speed_rad_s, self.rules.period);
        self.startup = Some(StartupMove {
            to: to_rad.to_vec(),
            step_rad: start_rad
                .iter()
                .zip(to_rad)
                .map(|(a, b)| {
                    if max_delta > 0.0 {
                        cycle_step * (a - b).abs() / max_delta
                    } else {
                        0.0
                    }
                })
                .collect(),
        });
        self.goal_rad = start_rad;
        self.target_rad = to_rad.to_vec();
        self.last_command_at = Some(now);
        self.rejoining.iter_mut().for_each(|r| *r = false);
        self.watchdog = WatchdogState::Fed;
    }

    /// Drops a start-up move under way (deactivate, e-stop, shutdown).
    pub fn cancel_start_up(&mut self) {
        self.startup = None;
    }

    /// A command at `now`: `(joint index, target rad)` pairs (not NaN: the caller refuses
    /// those); each target is clamped into its joint's limits. Feeds the watchdog. Returns
    /// the indices whose value was clamped, in the order given.
    pub fn command(
        &mut self,
        now: Instant,
        targets: impl IntoIterator<Item = (usize, f64)>,
    ) -> Vec<usize> {
        let mut clamped = Vec::new();
        for (i, v) in targets {
            let t = self.limits[i].clamp_rad(v, self.target_rad[i]);
            if t != v {
                clamped.push(i);
            }
            self.target_rad[i] = t;
        }
        self.last_command_at = Some(now);
        self.watchdog = WatchdogState::Fed;
        clamped
    }

    /// The goal of joint `i` is `rad` (clamped into its limits): what its servo holds now
    /// (torque kept on by configure, a recovered servo left with torque off).
    pub fn set_goal(&mut self, i: usize, rad: f64) {
        let c = &self.limits[i];
        self.goal_rad[i] = c.clamp_rad(rad, c.clamp_rad(0.0, 0.0));
    }

    /// Joint `i` rejoins from `start_rad` (its servo's torque was turned back on there):
    /// its goal moves to its target at the start-up speed.
    pub fn rejoin(&mut self, i: usize, start_rad: f64) {
        self.set_goal(i, start_rad);
        self.rejoining[i] = true;
    }

    /// The torque-off that [`GoalStep::torque_off`] asked for was sent.
    pub fn torque_turned_off(&mut self) {
        self.watchdog = WatchdogState::TorqueOff;
    }

    /// One cycle at `now` in lifecycle state `state`; `measured_rad[i]` is joint `i`'s
    /// position read in the previous cycle (`None`: not read). See the module doc.
    pub fn step(
        &mut self,
        state: BridgeState,
        now: Instant,
        measured_rad: &[Option<f64>],
    ) -> GoalStep {
        let period = self.rules.period;
        let dt = match self.last_cycle_at {
            Some(t) => now.saturating_duration_since(t).min(period),
            None => period,
        };
        self.last_cycle_at = Some(now);
        let mut out = GoalStep::default();
        match state {
            BridgeState::Activating => out.started_up = self.start_up_step(now),
            BridgeState::Active => {
                out.torque_off = self.watch(now, measured_rad);
                self.follow(dt);
            }
            _ => {}
        }
        for (g, c) in self.goal_rad.iter_mut().zip(&self.limits) {
            *g = c.clamp_rad(*g, c.clamp_rad(0.0, 0.0));
        }
        out
    }

    /// One cycle of the start-up move (never more, however late); true when it arrived.
    fn start_up_step(&mut self, now: Instant) -> bool {
        let Some(m) = &self.startup else {
            return false;
        };
        for (i, g) in self.goal_rad.iter_mut().enumerate() {
            *g = step_towards(*g, m.to[i], m.step_rad[i]);
        }
        if !self.goal_rad.iter().zip(&m.to).all(|(g, t)| g == t) {
            return false;
        }
        self.target_rad.clone_from(&m.to);
        self.startup = None;
        self.last_command_at = Some(now);
        self.watchdog = WatchdogState::Fed;
        true
    }

    /// The watchdog: holds the measured pose after `hold_after_ms` without a command;
    /// true (torque off) after `torque_off_after_ms`.
    fn watch(&mut self, now: Instant, measured_rad: &[Option<f64>]) -> bool {
        let since = self
            .last_command_at
            .map_or(Duration::ZERO, |t| now.saturating_duration_since(t));
        let wd = self.rules.watchdog;
        if since >= Duration::from_millis(wd.torque_off_after_ms) {
            return true;
        }
        if since >= Duration::from_millis(wd.hold_after_ms) && self.watchdog == WatchdogState::Fed {
            self.watchdog = WatchdogState::Holding;
            for (i, c) in self.limits.iter().enumerate() {
                let hold = measured_rad
                    .get(i)
                    .copied()
                    .flatten()
                    .unwrap_or(self.goal_rad[i]);
                self.target_rad[i] = c.clamp_rad(hold, self.goal_rad[i]);
            }
        }
        false
    }

    /// Every goal one step of at most `speed x dt` towards its target.
    fn follow(&mut self, dt: Duration) {
        for i in 0..self.goal_rad.len() {
            let v = if self.rejoining[i] {
                self.rules.startup_speed_rad_s
            } else {
                self.rules.max_speed_rad_s
            };
            self.goal_rad[i] =
                step_towards(self.goal_rad[i], self.target_rad[i], max_step_rad(v, dt));
            if self.rejoining[i] && (self.goal_rad[i] - self.target_rad[i]).abs() < 1e-9 {
                self.rejoining[i] = false;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::convert::Direction;
    use crate::model::ServoModel;

    /// 64 Hz: the period (1/64 s), the speeds and the poses below are exact in binary, so
    /// that the counts of cycles are exact too.
    const PERIOD: Duration = Duration::from_micros(15_625);
    const STARTUP_SPEED: f64 = 0.5;
    const MAX_SPEED: f64 = 2.0;
    const HOLD_MS: u64 = 200;
    const OFF_MS: u64 = 2000;

    fn joint(min_rad: f64, max_rad: f64) -> JointCalibration {
        JointCalibration {
            model: ServoModel::Xm430W350,
            direction: Direction::Forward,
            zero_offset_ticks: 0,
            min_rad,
            max_rad,
        }
    }

    /// Three joints: [-1, 1], [-0.5, 2], [-2, -0.25] rad (the last excludes 0).
    fn goals() -> Goals {
        Goals::new(
            vec![joint(-1.0, 1.0), joint(-0.5, 2.0), joint(-2.0, -0.25)],
            GoalRules {
                period: PERIOD,
                startup_speed_rad_s: STARTUP_SPEED,
                max_speed_rad_s: MAX_SPEED,
                watchdog: WatchdogConfig {
                    hold_after_ms: HOLD_MS,
                    torque_off_after_ms: OFF_MS,
                },
            },
        )
    }

    /// Synthetic time: cycle `k` at `t0 + k x period`.
    fn at(t0: Instant, k: u32) -> Instant {
        t0 + PERIOD * k
    }

    fn within_limits(g: &Goals) -> bool {
        g.goal_rad()
            .iter()
            .zip(&g.limits)
            .all(|(v, c)| v.is_finite() && (c.min_rad..=c.max_rad).contains(v))
    }

    /// A bridge that finished its start-up move at `t0`: `Active`, goals and targets at
    /// `pose`.
    fn active_at(pose: &[f64], t0: Instant) -> Goals {
        let mut g = goals();
        g.start_up(pose.to_vec(), pose, t0);
        assert!(g.step(BridgeState::Activating, t0, &[None; 3]).started_up);
        g
    }

    #[test]
    fn new_goals_are_the_limits_point_nearest_zero() {
        let g = goals();
        assert_eq!(g.goal_rad(), &[0.0, 0.0, -0.25]);
        assert_eq!(g.target_rad(), &[0.0, 0.0, -0.25]);
        assert_eq!(g.watchdog(), WatchdogState::Fed);
        assert!(!g.starting_up());
    }

    #[test]
    fn start_up_reaches_the_pose_in_distance_over_step_cycles_all_joints_together() {
        let t0 = Instant::now();
        let mut g = goals();
        let start = vec![0.5, -0.5, -2.0];
        let to = [0.0, 0.0, -1.0];
        g.start_up(start.clone(), &to, t0);
        assert!(g.starting_up());
        // step 0.5 rad/s x 1/64 s = 1/128 rad; the longest way is joint 2's 1 rad: 128
        // cycles; joint 0 (0.5 rad) and joint 1 (0.5 rad) take half steps.
        let step = STARTUP_SPEED * PERIOD.as_secs_f64();
        assert_eq!(step, 1.0 / 128.0);
        let mut prev = start.clone();
        let mut cycles = 0;
        loop {
            cycles += 1;
            let out = g.step(BridgeState::Activating, at(t0, cycles), &[None; 3]);
            assert!(!out.torque_off);
            for (i, (&p, &now)) in prev.iter().zip(g.goal_rad()).enumerate() {
                let limit = step * (start[i] - to[i]).abs();
                assert!((now - p).abs() <= limit + 1e-15, "joint {i}: {p} -> {now}");
                // Every joint on the straight line: the same fraction of its way.
                let frac = (now - start[i]) / (to[i] - start[i]);
                assert!(
                    (frac - f64::from(cycles) / 128.0).abs() < 1e-12,
                    "joint {i} at cycle {cycles}: {frac}"
                );
            }
            prev = g.goal_rad().to_vec();
            if out.started_up {
                break;
            }
            assert!(cycles < 1000, "never arrived");
        }
        assert_eq!(cycles, 128);
        assert_eq!(g.goal_rad(), &to);
        assert_eq!(g.target_rad(), &to);
        assert!(!g.starting_up());
        assert_eq!(g.watchdog(), WatchdogState::Fed);
    }

    #[test]
    fn start_up_of_any_distance_never_steps_more_than_its_step_and_arrives() {
        let t0 = Instant::now();
        let step = STARTUP_SPEED * PERIOD.as_secs_f64();
        for (start, to) in [
            ([0.3, 1.7, -0.3], [-0.9, -0.1, -1.9]),
            ([0.0, 0.0, -0.25], [0.0, 0.0, -0.25]),
            ([0.123, 0.456, -0.789], [0.124, 0.456, -0.79]),
        ] {
            let mut g = goals();
            g.start_up(start.to_vec(), &to, t0);
            let longest = start
                .iter()
                .zip(&to)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            let expected = ((longest / step).ceil() as u32).max(1);
            let mut prev = start.to_vec();
            let mut cycles = 0;
            while !g
                .step(BridgeState::Activating, at(t0, cycles + 1), &[None; 3])
                .started_up
            {
                cycles += 1;
                for (p, n) in prev.iter().zip(g.goal_rad()) {
                    assert!((n - p).abs() <= step * (1.0 + 1e-12), "{p} -> {n}");
                }
                prev = g.goal_rad().to_vec();
                assert!(
                    cycles <= expected,
                    "{start:?} -> {to:?}: not there after {cycles}"
                );
            }
            cycles += 1;
            // Rounding may add one last tiny step.
            assert!(
                (expected..=expected + 1).contains(&cycles),
                "{start:?} -> {to:?}: {cycles} cycles, {expected} expected"
            );
            assert_eq!(g.goal_rad(), &to);
        }
    }

    #[test]
    fn a_late_start_up_cycle_is_one_step_not_a_catch_up() {
        let t0 = Instant::now();
        let mut g = goals();
        g.start_up(vec![0.0, 0.0, -1.0], &[1.0, 0.0, -1.0], t0);
        g.step(BridgeState::Activating, at(t0, 1), &[None; 3]);
        assert_eq!(g.goal_rad()[0], 1.0 / 128.0);
        // Five seconds late (a stalled loop): one more step.
        g.step(
            BridgeState::Activating,
            at(t0, 1) + Duration::from_secs(5),
            &[None; 3],
        );
        assert_eq!(g.goal_rad()[0], 2.0 / 128.0);
        // The stall fed nothing either: the watchdog does not run while activating.
        assert_eq!(g.watchdog(), WatchdogState::Fed);
    }

    #[test]
    fn a_command_moves_the_goals_at_the_rate_limit_and_a_late_cycle_is_one_step() {
        let t0 = Instant::now();
        let mut g = active_at(&[0.0, 0.0, -1.0], t0);
        let step = MAX_SPEED * PERIOD.as_secs_f64(); // 1/32 rad
        assert!(g.command(t0, [(0, 1.0), (1, -0.25)]).is_empty());
        assert_eq!(g.target_rad(), &[1.0, -0.25, -1.0]);
        g.step(BridgeState::Active, at(t0, 1), &[None; 3]);
        assert_eq!(g.goal_rad(), &[step, -step, -1.0]);
        // 150 ms late (below hold_after_ms): still one step of the period, not 150 ms'
        // worth (that would be 0.3 rad).
        let late = at(t0, 1) + Duration::from_millis(150);
        g.command(late, [(0, 1.0)]);
        g.step(BridgeState::Active, late, &[None; 3]);
        assert_eq!(g.goal_rad()[0], 2.0 * step);
        // A cycle that comes early (half a period) steps by speed x its own time.
        let early = late + PERIOD / 2;
        g.step(BridgeState::Active, early, &[None; 3]);
        assert_eq!(g.goal_rad()[0], 2.5 * step);
        // The target within reach is reached exactly.
        for k in 1..40 {
            let t = early + PERIOD * k;
            g.command(t, [(0, 1.0)]);
            g.step(BridgeState::Active, t, &[None; 3]);
        }
        assert_eq!(g.goal_rad(), &[1.0, -0.25, -1.0]);
    }

    #[test]
    fn a_command_is_clamped_into_the_limits_and_reported() {
        let t0 = Instant::now();
        let mut g = active_at(&[0.0, 0.0, -1.0], t0);
        let clamped = g.command(
            t0,
            [
                (2, 0.0),
                (0, 0.5),
                (1, f64::INFINITY),
                (0, f64::NEG_INFINITY),
            ],
        );
        assert_eq!(clamped, vec![2, 1, 0]);
        assert_eq!(g.target_rad(), &[-1.0, 2.0, -0.25]);
    }

    #[test]
    fn the_watchdog_holds_the_measured_pose_then_asks_for_torque_off() {
        let t0 = Instant::now();
        let mut g = active_at(&[0.0, 0.0, -1.0], t0);
        g.command(t0, [(0, 1.0), (1, 1.0), (2, -2.0)]);
        let measured = [Some(0.1), None, Some(-5.0)];
        let mut k = 0;
        // Fed until hold_after_ms: the goals head for the command.
        while PERIOD * (k + 1) < Duration::from_millis(HOLD_MS) {
            k += 1;
            let out = g.step(BridgeState::Active, at(t0, k), &measured);
            assert_eq!(out, GoalStep::default());
            assert_eq!(g.watchdog(), WatchdogState::Fed, "cycle {k}");
            assert_eq!(g.target_rad(), &[1.0, 1.0, -2.0]);
        }
        let goal_before = g.goal_rad().to_vec();
        k += 1;
        assert!(PERIOD * k >= Duration::from_millis(HOLD_MS));
        let out = g.step(BridgeState::Active, at(t0, k), &measured);
        assert!(!out.torque_off);
        assert_eq!(g.watchdog(), WatchdogState::Holding);
        // Held where each joint was measured; where it was not read, at its goal; a
        // reading outside the limits is held at the limit.
        assert_eq!(g.target_rad(), &[0.1, goal_before[1], -2.0]);
        // The goals go there at the rate limit, and the hold is not renewed by later
        // readings.
        let step = MAX_SPEED * PERIOD.as_secs_f64();
        assert_eq!(g.goal_rad()[0], goal_before[0] - step);
        while PERIOD * (k + 1) < Duration::from_millis(OFF_MS) {
            k += 1;
            let out = g.step(BridgeState::Active, at(t0, k), &[Some(0.9); 3]);
            assert!(!out.torque_off, "cycle {k}");
            assert_eq!(g.watchdog(), WatchdogState::Holding);
        }
        assert_eq!(g.goal_rad(), &[0.1, goal_before[1], -2.0]);
        k += 1;
        let out = g.step(BridgeState::Active, at(t0, k), &measured);
        assert!(out.torque_off);
        assert!(!out.started_up);
        g.torque_turned_off();
        assert_eq!(g.watchdog(), WatchdogState::TorqueOff);
        // Inactive now: nothing moves.
        let before = g.goal_rad().to_vec();
        g.command(at(t0, k), [(0, -1.0)]);
        g.step(BridgeState::Inactive, at(t0, k + 1), &measured);
        assert_eq!(g.goal_rad(), before.as_slice());
    }

    #[test]
    fn a_command_feeds_the_watchdog_and_ends_a_hold() {
        let t0 = Instant::now();
        let mut g = active_at(&[0.0, 0.0, -1.0], t0);
        // Commands every 150 ms for 3 s: never held, never torque off.
        let mut t = t0;
        for k in 1..=200u32 {
            t = at(t0, k);
            if k.is_multiple_of(10) {
                g.command(t, [(0, 0.5)]);
            }
            assert_eq!(
                g.step(BridgeState::Active, t, &[None; 3]),
                GoalStep::default()
            );
            assert_eq!(g.watchdog(), WatchdogState::Fed, "cycle {k}");
        }
        assert_eq!(g.goal_rad()[0], 0.5);
        // Silence: held...
        let held_at = t + Duration::from_millis(HOLD_MS);
        g.step(BridgeState::Active, held_at, &[Some(0.25), None, None]);
        assert_eq!(g.watchdog(), WatchdogState::Holding);
        assert_eq!(g.target_rad()[0], 0.25);
        // ...until a command: fed, its target followed, and the torque-off time counts
        // from it.
        let fed_at = held_at + Duration::from_millis(1500);
        g.command(fed_at, [(0, -0.5)]);
        assert_eq!(g.watchdog(), WatchdogState::Fed);
        let out = g.step(
            BridgeState::Active,
            fed_at + Duration::from_millis(OFF_MS - 1),
            &[None; 3],
        );
        assert!(!out.torque_off);
        assert_eq!(g.watchdog(), WatchdogState::Holding);
        let out = g.step(
            BridgeState::Active,
            fed_at + Duration::from_millis(OFF_MS),
            &[None; 3],
        );
        assert!(out.torque_off);
    }

    #[test]
    fn a_rejoining_joint_moves_at_the_start_up_speed_until_it_is_back() {
        let t0 = Instant::now();
        let mut g = active_at(&[0.0, 0.0, -1.0], t0);
        g.command(t0, [(0, 0.0), (1, 1.0)]);
        // Joint 0's servo was recovered at 0.5 rad: it rejoins from there.
        g.rejoin(0, 0.5);
        assert_eq!(g.goal_rad()[0], 0.5);
        let slow = STARTUP_SPEED * PERIOD.as_secs_f64(); // 1/128 rad
        let fast = MAX_SPEED * PERIOD.as_secs_f64(); // 1/32 rad
        for k in 1..=64u32 {
            g.command(at(t0, k), [(0, 0.0)]);
            g.step(BridgeState::Active, at(t0, k), &[None; 3]);
            assert_eq!(g.goal_rad()[0], 0.5 - f64::from(k) * slow, "cycle {k}");
            assert_eq!(g.goal_rad()[1], (f64::from(k) * fast).min(1.0));
        }
        assert_eq!(g.goal_rad()[0], 0.0);
        // Back: the next command is followed at the full rate.
        g.command(at(t0, 65), [(0, 1.0)]);
        g.step(BridgeState::Active, at(t0, 65), &[None; 3]);
        assert_eq!(g.goal_rad()[0], fast);
    }

    #[test]
    fn a_new_start_up_clears_rejoining() {
        let t0 = Instant::now();
        let mut g = active_at(&[0.0, 0.0, -1.0], t0);
        g.rejoin(0, 0.5);
        let mut g2 = g.clone();
        g2.start_up(vec![0.5, 0.0, -1.0], &[0.5, 0.0, -1.0], t0);
        assert!(g2.step(BridgeState::Activating, t0, &[None; 3]).started_up);
        g2.command(at(t0, 1), [(0, 0.0)]);
        g2.step(BridgeState::Active, at(t0, 1), &[None; 3]);
        assert_eq!(g2.goal_rad()[0], 0.5 - MAX_SPEED * PERIOD.as_secs_f64());
    }

    #[test]
    fn a_cancelled_start_up_moves_nothing() {
        let t0 = Instant::now();
        let mut g = goals();
        g.start_up(vec![0.0, 0.0, -1.0], &[1.0, 1.0, -1.0], t0);
        g.step(BridgeState::Activating, at(t0, 1), &[None; 3]);
        g.cancel_start_up();
        let before = g.goal_rad().to_vec();
        for state in [
            BridgeState::Activating,
            BridgeState::Inactive,
            BridgeState::EStopped,
        ] {
            let out = g.step(state, at(t0, 2), &[None; 3]);
            assert_eq!(out, GoalStep::default());
            assert_eq!(g.goal_rad(), before.as_slice());
        }
    }

    /// A small deterministic generator (xorshift64*), for the fuzz below.
    struct Xorshift(u64);
    impl Xorshift {
        fn next_u64(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
        }
        fn value(&mut self) -> f64 {
            match self.next_u64() % 8 {
                0 => f64::NAN,
                1 => f64::INFINITY,
                2 => f64::NEG_INFINITY,
                3 => {
                    1e300
                        * if self.next_u64().is_multiple_of(2) {
                            1.0
                        } else {
                            -1.0
                        }
                }
                _ => (self.next_u64() % 10_000) as f64 / 1000.0 - 5.0,
            }
        }
    }

    #[test]
    fn no_goal_ever_leaves_its_joints_limits_whatever_the_input() {
        let t0 = Instant::now();
        let mut rng = Xorshift(0x5EED_1234_ABCD_0001);
        let mut g = goals();
        let states = [
            BridgeState::Inactive,
            BridgeState::Activating,
            BridgeState::Active,
            BridgeState::EStopped,
        ];
        let mut t = t0;
        for k in 0..20_000u32 {
            // Time goes forward by 0..3 periods, sometimes by seconds, sometimes not at all.
            t += match rng.next_u64() % 10 {
                0 => Duration::ZERO,
                1 => Duration::from_secs(3),
                _ => PERIOD * (rng.next_u64() % 3) as u32,
            };
            match rng.next_u64() % 12 {
                0 => {
                    // A start-up from within the limits (as activate checks it).
                    let start: Vec<f64> = g
                        .limits
                        .iter()
                        .map(|c| c.clamp_rad(rng.value(), 0.0))
                        .collect();
                    let to: Vec<f64> = g
                        .limits
                        .iter()
                        .map(|c| c.clamp_rad(rng.value(), 0.0))
                        .collect();
                    g.start_up(start, &to, t);
                }
                1 => {
                    let i = (rng.next_u64() % 3) as usize;
                    g.rejoin(i, rng.value());
                }
                2 => {
                    let i = (rng.next_u64() % 3) as usize;
                    g.set_goal(i, rng.value());
                }
                3..=6 => {
                    let v = rng.value();
                    if !v.is_nan() {
                        g.command(t, [((rng.next_u64() % 3) as usize, v)]);
                    }
                }
                _ => {}
            }
            let state = states[(rng.next_u64() % 4) as usize];
            let measured: Vec<Option<f64>> = (0..3)
                .map(|_| (!rng.next_u64().is_multiple_of(4)).then(|| rng.value()))
                .collect();
            let out = g.step(state, t, &measured);
            if out.torque_off {
                g.torque_turned_off();
            }
            assert!(within_limits(&g), "step {k}: {:?}", g.goal_rad());
            assert!(
                g.target_rad()
                    .iter()
                    .zip(&g.limits)
                    .all(|(v, c)| (c.min_rad..=c.max_rad).contains(v)),
                "step {k}: targets {:?}",
                g.target_rad()
            );
        }
    }
}

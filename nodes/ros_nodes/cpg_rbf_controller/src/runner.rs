//! The controller without the middleware: a [`LocomotionNetwork`] ticking at the control
//! rate, policy swaps that keep the CPG phase, a cross-fade from the old policy's targets
//! to the new one's, live frequency changes, and the [`RateLimiter`] on every output. The
//! node ([`crate::run`]) only feeds it messages and publishes what it returns; the tests and
//! the benchmark drive the same code.

use std::f64::consts::PI;

use cpg_rbf::{ControllerKind, Encoding, LocomotionNetwork, NetworkSettings, Policy, RobotSpec};
use robot_model::RobotModel;

use crate::error::ControllerError;
use rate_limiter::{LimitReport, RateLimiter};

/// Run-time settings of a [`PolicyRunner`] (the node's parameters of the same names).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunnerSettings {
    /// Control rate, Hz (one CPG update and one joint command per tick).
    pub rate_hz: f64,
    /// Duration of the cross-fade from the old policy's targets to the new one's after a
    /// swap between two policies, seconds (0 = none; the rate limiter still applies). The
    /// first policy after standing starts at once, as training starts it (its targets
    /// rate-limited from the standing pose).
    pub blend_s: f64,
    /// CPG phi, rad per update; 0 = the active policy's own `network.phi_rad`.
    pub phi_rad: f64,
    /// Factor on phi (and so on the stepping frequency), applied after `phi_rad`.
    pub phi_scale: f64,
}

impl Default for RunnerSettings {
    fn default() -> Self {
        RunnerSettings {
            rate_hz: 60.0,
            blend_s: 1.0,
            phi_rad: 0.0,
            phi_scale: 1.0,
        }
    }
}

impl RunnerSettings {
    /// Range of `rate_hz`.
    pub const RATE_HZ: (f64, f64) = (1.0, 1000.0);
    /// Range of `blend_s`.
    pub const BLEND_S: (f64, f64) = (0.0, 10.0);
    /// Range of `phi_rad` (0 = the policy's own; 1 rad per update is 9.5 Hz at 60 Hz).
    pub const PHI_RAD: (f64, f64) = (0.0, 1.0);
    /// Range of `phi_scale`; with `PHI_RAD` the product stays below pi.
    pub const PHI_SCALE: (f64, f64) = (0.1, 3.0);

    /// Checks every field against its range; the error names the parameter.
    pub fn validate(&self) -> Result<(), ControllerError> {
        for (name, v, (lo, hi)) in [
            ("rate_hz", self.rate_hz, Self::RATE_HZ),
            ("blend_s", self.blend_s, Self::BLEND_S),
            ("phi_rad", self.phi_rad, Self::PHI_RAD),
            ("phi_scale", self.phi_scale, Self::PHI_SCALE),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(ControllerError::BadSetting {
                    name: name.into(),
                    reason: format!("{v} is outside [{lo}, {hi}]"),
                });
            }
        }
        Ok(())
    }

    /// The CPG phi (rad per update) these settings give a policy whose own phi is
    /// `policy_phi_rad`.
    pub fn effective_phi_rad(&self, policy_phi_rad: f64) -> f64 {
        let base = if self.phi_rad > 0.0 {
            self.phi_rad
        } else {
            policy_phi_rad
        };
        base * self.phi_scale
    }

    /// Seconds per tick.
    pub fn dt_s(&self) -> f64 {
        1.0 / self.rate_hz
    }

    fn blend_ticks(&self) -> u64 {
        (self.blend_s * self.rate_hz).round() as u64
    }
}

/// What the controller reports every tick (the `~/state` message).
#[derive(Debug, Clone, PartialEq)]
pub struct RunnerState {
    /// Name of the policy whose targets are sent ("" while standing before any policy).
    pub active_policy: String,
    /// Robot the active policy is for (e.g. `morf_d` holds its broken leg).
    pub robot: String,
    /// CPG phase atan2(o1, o0), rad.
    pub phase_rad: f64,
    /// CPG outputs (o0, o1).
    pub cpg_outputs: [f64; 2],
    /// CPG phi, rad per update.
    pub phi_rad: f64,
    /// Stepping frequency, Hz.
    pub frequency_hz: f64,
    /// Ticks since start.
    pub tick: u64,
    /// True while cross-fading after a swap or while the rate limiter holds a joint back.
    pub blending: bool,
}

/// A swap in progress: the previous network keeps running for the cross-fade.
#[derive(Debug, Clone)]
struct Blend {
    from: LocomotionNetwork,
    done_ticks: u64,
    total_ticks: u64,
}

/// A swap offered while a cross-fade runs: checked, waiting for the fade to end.
#[derive(Debug, Clone)]
struct Queued {
    name: String,
    policy: Policy,
    spec: RobotSpec,
}

/// What [`PolicyRunner::offer`] did with an accepted policy.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Offered {
    /// It runs from the next tick (cross-faded from the running policy, if any).
    Now,
    /// A cross-fade is running: the policy waits for it to end, then runs. A later offer
    /// replaces it (the latest request wins, the fades never overlap).
    Queued,
    /// It is the policy running now: nothing to do (and any queued swap is dropped).
    AlreadyActive,
}

/// The CPG-RBF controller as a pure state machine; see the module docs.
#[derive(Debug, Clone)]
pub struct PolicyRunner {
    base: RobotSpec,
    settings: RunnerSettings,
    network: LocomotionNetwork,
    active: String,
    blend: Option<Blend>,
    queued: Option<Queued>,
    limiter: RateLimiter,
    target_rad: Vec<f64>,
    from_rad: Vec<f64>,
    tick: u64,
    last_limits: LimitReport,
}

/// The zero-weight policy that stands still in the robot's initial pose while the CPG runs
/// (so that the first real policy starts at a running phase).
pub fn standing_policy(spec: &RobotSpec, rate_hz: f64) -> Policy {
    Policy::initial(
        spec,
        ControllerKind::CpgRbf,
        Encoding::Indirect,
        NetworkSettings {
            rate_hz,
            ..NetworkSettings::default()
        },
    )
}

impl PolicyRunner {
    /// A controller of `robot` standing still in its initial pose until a policy is
    /// offered. Speed limits come from the robot's servos, joint limits from its spec.
    pub fn new(
        robot: &RobotModel,
        settings: RunnerSettings,
    ) -> Result<PolicyRunner, ControllerError> {
        let speed: Vec<f64> = robot
            .actuators
            .iter()
            .map(|a| a.speed_limit_rad_s)
            .collect();
        PolicyRunner::with_spec(&robot.spec, &speed, settings)
    }

    /// As [`PolicyRunner::new`], from a spec and per-joint speed limits (rad/s).
    pub fn with_spec(
        spec: &RobotSpec,
        speed_limit_rad_s: &[f64],
        settings: RunnerSettings,
    ) -> Result<PolicyRunner, ControllerError> {
        settings.validate()?;
        let misfit = |reason: String| ControllerError::Misfit {
            policy: String::new(),
            robot: spec.name.clone(),
            reason,
        };
        let standing = standing_policy(spec, settings.rate_hz);
        let mut network =
            LocomotionNetwork::new(spec, &standing).map_err(|e| misfit(e.to_string()))?;
        let phi = settings.effective_phi_rad(standing.network.phi_rad);
        network
            .set_phi(phi)
            .map_err(|e| ControllerError::BadSetting {
                name: "phi_rad".into(),
                reason: e.to_string(),
            })?;
        let lower: Vec<f64> = spec.joints().map(|j| j.lower_rad).collect();
        let upper: Vec<f64> = spec.joints().map(|j| j.upper_rad).collect();
        let limiter = RateLimiter::new(
            speed_limit_rad_s,
            settings.dt_s(),
            &lower,
            &upper,
            &spec.initial_pose_rad(),
        )?;
        let n = spec.num_joints();
        Ok(PolicyRunner {
            base: spec.clone(),
            settings,
            network,
            active: String::new(),
            blend: None,
            queued: None,
            limiter,
            target_rad: vec![0.0; n],
            from_rad: vec![0.0; n],
            tick: 0,
            last_limits: LimitReport::default(),
        })
    }

    /// Checks that `policy` (named `name`, for the robot `spec`) can drive this robot,
    /// without changing anything: its layout fits `spec`, `spec` has the running robot's
    /// joints, it was trained at this rate, and the resulting phi is valid.
    pub fn check(
        &self,
        name: &str,
        policy: &Policy,
        spec: &RobotSpec,
    ) -> Result<(), ControllerError> {
        let misfit = |reason: String| ControllerError::Misfit {
            policy: name.to_string(),
            robot: policy.robot.clone(),
            reason,
        };
        if policy.robot != spec.name {
            return Err(misfit(format!(
                "it names robot {} but was offered with the spec of {}",
                policy.robot, spec.name
            )));
        }
        if spec.joint_names() != self.base.joint_names() {
            return Err(misfit(format!(
                "robot {} has joints {:?}, the running robot {} has {:?}",
                spec.name,
                spec.joint_names(),
                self.base.name,
                self.base.joint_names()
            )));
        }
        policy.validate().map_err(|e| misfit(e.to_string()))?;
        policy.layout_on(spec).map_err(|e| misfit(e.to_string()))?;
        let rate = self.settings.rate_hz;
        if (policy.network.rate_hz - rate).abs() > 1e-9 * rate {
            return Err(ControllerError::RateMismatch {
                policy: name.to_string(),
                policy_rate_hz: policy.network.rate_hz,
                rate_hz: rate,
            });
        }
        let phi = self.settings.effective_phi_rad(policy.network.phi_rad);
        if !(phi.is_finite() && phi > 0.0 && phi < PI) {
            return Err(ControllerError::BadSetting {
                name: "phi_rad".into(),
                reason: format!(
                    "phi {phi} rad for policy {name} (phi_rad x phi_scale) is not in (0, pi)"
                ),
            });
        }
        Ok(())
    }

    /// Makes `policy` the active one at the next tick, keeping the CPG phase, and starts
    /// the cross-fade from the current policy's targets (none from standing: a gait is
    /// learned from an abrupt start, and a leaping Laikago gait faded in from standing
    /// flips the robot). Swaps are serialised: while a cross-fade runs, an accepted policy
    /// is queued and starts when the fade ends ([`Offered::Queued`]; a later offer replaces
    /// it). On error nothing changes.
    pub fn offer(
        &mut self,
        name: &str,
        policy: &Policy,
        spec: &RobotSpec,
    ) -> Result<Offered, ControllerError> {
        self.check(name, policy, spec)?;
        if self.active == name && self.network.policy() == policy {
            self.queued = None;
            return Ok(Offered::AlreadyActive);
        }
        if self.blend.is_some() {
            // Built now so that a misfit is refused now, not when the fade ends.
            self.swapped_network(name, policy, spec)?;
            self.queued = Some(Queued {
                name: name.to_string(),
                policy: policy.clone(),
                spec: spec.clone(),
            });
            return Ok(Offered::Queued);
        }
        self.swap_now(name, policy, spec)?;
        Ok(Offered::Now)
    }

    /// The running network swapped to `policy` (phase kept), not yet installed.
    fn swapped_network(
        &self,
        name: &str,
        policy: &Policy,
        spec: &RobotSpec,
    ) -> Result<LocomotionNetwork, ControllerError> {
        let mut next = self.network.clone();
        next.swap(spec, policy)
            .map_err(|e| ControllerError::Misfit {
                policy: name.to_string(),
                robot: policy.robot.clone(),
                reason: e.to_string(),
            })?;
        let phi = self.settings.effective_phi_rad(policy.network.phi_rad);
        next.set_phi(phi).map_err(|e| ControllerError::BadSetting {
            name: "phi_rad".into(),
            reason: e.to_string(),
        })?;
        Ok(next)
    }

    fn swap_now(
        &mut self,
        name: &str,
        policy: &Policy,
        spec: &RobotSpec,
    ) -> Result<(), ControllerError> {
        let next = self.swapped_network(name, policy, spec)?;
        let from = std::mem::replace(&mut self.network, next);
        let total_ticks = if self.active.is_empty() {
            0
        } else {
            self.settings.blend_ticks()
        };
        self.blend = (total_ticks > 0).then_some(Blend {
            from,
            done_ticks: 0,
            total_ticks,
        });
        self.active = name.to_string();
        self.queued = None;
        Ok(())
    }

    /// The policy waiting for the running cross-fade to end ("" if none).
    pub fn queued_policy(&self) -> &str {
        self.queued.as_ref().map(|q| q.name.as_str()).unwrap_or("")
    }

    /// The start/restart rule (see the `rate_limiter` crate): the next tick moves from
    /// `measured_rad` (robot joint order; `None` = not measured, keeps the last command)
    /// within the speed limit, e.g. a controller started while a bridge holds the robot
    /// in another pose, or after the simulation restarted. The CPG and the policy go on.
    /// Returns how many joints were taken from the measurement.
    pub fn restart_from(&mut self, measured_rad: &[Option<f64>]) -> usize {
        self.limiter.restart_from(measured_rad)
    }

    /// Starts from `policy` as if the network had been built for it (the phase of a fresh
    /// [`LocomotionNetwork::new`]): for the initial policy file, before the first tick.
    pub fn start_with(
        &mut self,
        name: &str,
        policy: &Policy,
        spec: &RobotSpec,
    ) -> Result<(), ControllerError> {
        self.check(name, policy, spec)?;
        let mut net =
            LocomotionNetwork::new(spec, policy).map_err(|e| ControllerError::Misfit {
                policy: name.to_string(),
                robot: policy.robot.clone(),
                reason: e.to_string(),
            })?;
        let phi = self.settings.effective_phi_rad(policy.network.phi_rad);
        net.set_phi(phi).map_err(|e| ControllerError::BadSetting {
            name: "phi_rad".into(),
            reason: e.to_string(),
        })?;
        self.network = net;
        self.blend = None;
        self.queued = None;
        self.active = name.to_string();
        Ok(())
    }

    /// Changes the live settings (phi, phi scale, blend time; the rate is fixed). Phi takes
    /// effect at the next tick without a jump in the CPG outputs. On error nothing changes.
    pub fn set_settings(&mut self, settings: RunnerSettings) -> Result<(), ControllerError> {
        settings.validate()?;
        if settings.rate_hz != self.settings.rate_hz {
            return Err(ControllerError::BadSetting {
                name: "rate_hz".into(),
                reason: "is fixed at start-up".into(),
            });
        }
        let phi = settings.effective_phi_rad(self.network.policy().network.phi_rad);
        if !(phi.is_finite() && phi > 0.0 && phi < PI) {
            return Err(ControllerError::BadSetting {
                name: "phi_rad".into(),
                reason: format!("phi {phi} rad (phi_rad x phi_scale) is not in (0, pi)"),
            });
        }
        let from_phi = self
            .blend
            .as_ref()
            .map(|b| settings.effective_phi_rad(b.from.policy().network.phi_rad));
        if let Some(p) = from_phi
            && !(p.is_finite() && p > 0.0 && p < PI)
        {
            return Err(ControllerError::BadSetting {
                name: "phi_rad".into(),
                reason: format!("phi {p} rad of the policy being blended out is not in (0, pi)"),
            });
        }
        self.network
            .set_phi(phi)
            .map_err(|e| ControllerError::BadSetting {
                name: "phi_rad".into(),
                reason: e.to_string(),
            })?;
        if let (Some(b), Some(p)) = (self.blend.as_mut(), from_phi) {
            // Validated above: cannot fail.
            let _ = b.from.set_phi(p);
        }
        self.settings = settings;
        Ok(())
    }

    /// One control tick: advances the CPG, computes the targets (cross-faded while a swap
    /// blends), and returns the rate- and position-limited joint positions (rad, joint
    /// order of the robot).
    pub fn tick(&mut self) -> &[f64] {
        self.network.step(&mut self.target_rad);
        if let Some(b) = self.blend.as_mut() {
            b.from.step(&mut self.from_rad);
            b.done_ticks += 1;
            let x = (b.done_ticks as f64 / b.total_ticks as f64).min(1.0);
            let s = x * x * (3.0 - 2.0 * x);
            for (t, f) in self.target_rad.iter_mut().zip(&self.from_rad) {
                *t = (1.0 - s) * f + s * *t;
            }
            if b.done_ticks >= b.total_ticks {
                self.blend = None;
            }
        }
        if self.blend.is_none()
            && let Some(q) = self.queued.take()
        {
            // The queued swap starts with the next tick (checked when offered; a failure
            // here, e.g. phi retuned out of range meanwhile, keeps the running policy).
            if let Err(e) = self.swap_now(&q.name, &q.policy, &q.spec) {
                log::warn!("queued policy {} not started: {e}", q.name);
            }
        }
        self.last_limits = self.limiter.apply(&self.target_rad);
        self.tick += 1;
        self.limiter.output_rad()
    }

    /// The joint positions (rad) of the last tick (the initial pose before the first).
    pub fn positions_rad(&self) -> &[f64] {
        self.limiter.output_rad()
    }

    /// The network's targets of the last tick before the rate limiter (rad).
    pub fn targets_rad(&self) -> &[f64] {
        &self.target_rad
    }

    /// What the rate limiter did at the last tick.
    pub fn last_limits(&self) -> LimitReport {
        self.last_limits
    }

    /// Largest step per tick of each joint (speed limit x dt), rad.
    pub fn max_step_rad(&self) -> &[f64] {
        self.limiter.max_step_rad()
    }

    /// Joint names (the running robot's, from its URDF), in command order.
    pub fn joint_names(&self) -> Vec<String> {
        self.base
            .joint_names()
            .into_iter()
            .map(String::from)
            .collect()
    }

    /// The robot the controller was started for.
    pub fn base_robot(&self) -> &RobotSpec {
        &self.base
    }

    /// The running network (active policy and robot spec).
    pub fn network(&self) -> &LocomotionNetwork {
        &self.network
    }

    /// Name of the active policy ("" while standing).
    pub fn active_policy(&self) -> &str {
        &self.active
    }

    /// The current settings.
    pub fn settings(&self) -> RunnerSettings {
        self.settings
    }

    /// Ticks since start.
    pub fn ticks(&self) -> u64 {
        self.tick
    }

    /// True while cross-fading or rate limiting.
    pub fn blending(&self) -> bool {
        self.blend.is_some() || self.last_limits.rate_limited > 0
    }

    /// The state to publish.
    pub fn state(&self) -> RunnerState {
        let cpg = self.network.cpg();
        RunnerState {
            active_policy: self.active.clone(),
            robot: self.network.spec().name.clone(),
            phase_rad: cpg.phase_rad(),
            cpg_outputs: cpg.outputs(),
            phi_rad: cpg.phi_rad(),
            frequency_hz: self.network.frequency_hz(),
            tick: self.tick,
            blending: self.blending(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ros_glue::testing::gentle;

    fn morf() -> RobotModel {
        RobotModel::load_by_name("morf").expect("robots/morf")
    }

    fn morf_d() -> RobotModel {
        RobotModel::load_by_name("morf_d").expect("robots/morf_d")
    }

    fn settings() -> RunnerSettings {
        RunnerSettings::default()
    }

    /// Large weights: the rate limiter has work to do.
    fn wild(spec: &RobotSpec, encoding: Encoding, seed: u64) -> Policy {
        Policy::random(
            spec,
            ControllerKind::CpgRbf,
            encoding,
            NetworkSettings::default(),
            1.0,
            seed,
        )
    }

    fn max_step(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn standing_before_any_policy_is_the_initial_pose() {
        let robot = morf();
        let mut r = PolicyRunner::new(&robot, settings()).unwrap();
        let pose = robot.spec.initial_pose_rad();
        for _ in 0..30 {
            assert_eq!(r.tick(), pose.as_slice());
        }
        let s = r.state();
        assert_eq!(s.active_policy, "");
        assert_eq!(s.tick, 30);
        assert!(!s.blending);
        assert_eq!(r.joint_names()[0], "l1_tc");
        assert_eq!(r.joint_names().len(), 18);
    }

    #[test]
    fn outputs_equal_the_core_network_for_the_same_policy_and_phase() {
        let robot = morf();
        let p = gentle(&robot.spec, Encoding::Indirect, 1);
        let mut r = PolicyRunner::new(&robot, settings()).unwrap();
        r.start_with("gentle", &p, &robot.spec).unwrap();
        let mut core = LocomotionNetwork::new(&robot.spec, &p).unwrap();
        let mut want = vec![0.0; 18];
        for k in 0..400 {
            core.step(&mut want);
            assert_eq!(r.tick(), want.as_slice(), "tick {k}");
            assert!(!r.blending(), "tick {k}");
        }
        assert_eq!(r.state().phase_rad, core.cpg().phase_rad());
    }

    #[test]
    fn a_swap_keeps_the_phase_and_never_exceeds_speed_times_dt() {
        let (morf, morf_d) = (morf(), morf_d());
        let a = wild(&morf.spec, Encoding::Indirect, 2);
        let b = wild(&morf_d.spec, Encoding::SemiIndirect, 3);
        let mut r = PolicyRunner::new(&morf, settings()).unwrap();
        let max: Vec<f64> = r.max_step_rad().to_vec();
        assert!((max[0] - 1.8 / 60.0).abs() < 1e-12, "{max:?}");
        let mut last = r.positions_rad().to_vec();
        let mut check = |r: &mut PolicyRunner, ticks: usize| {
            for _ in 0..ticks {
                let out = r.tick().to_vec();
                for j in 0..18 {
                    assert!(
                        (out[j] - last[j]).abs() <= max[j] + 1e-12,
                        "joint {j} stepped"
                    );
                    let joint = r.base_robot().joints().nth(j).unwrap();
                    assert!(out[j] >= joint.lower_rad && out[j] <= joint.upper_rad);
                }
                last = out;
            }
        };
        r.offer("a", &a, &morf.spec).unwrap();
        check(&mut r, 200);
        let before = r.state();
        let cpg_before = r.network().cpg().clone();
        r.offer("b", &b, &morf_d.spec).unwrap();
        assert_eq!(
            r.network().cpg().outputs(),
            cpg_before.outputs(),
            "the swap keeps the CPG state"
        );
        check(&mut r, 1);
        let after = r.state();
        assert_eq!(after.active_policy, "b");
        assert_eq!(after.robot, "morf_d");
        assert!(after.blending);
        // One CPG update at phi after the swap.
        let mut next = cpg_before;
        next.step();
        assert!(
            (after.phase_rad - next.phase_rad()).abs() < 1e-12,
            "{before:?} -> {after:?}"
        );
        check(&mut r, 300);
        // Blend over: MORF-D holds R2 at its broken pose.
        let held = &morf_d.spec.legs[4].broken_pose_rad.clone().unwrap();
        assert_eq!(&r.positions_rad()[12..15], held.as_slice());
        assert_eq!(&r.targets_rad()[12..15], held.as_slice());
    }

    #[test]
    fn a_misfit_policy_is_refused_and_nothing_changes() {
        let morf = morf();
        let laikago = RobotModel::load_by_name("laikago").expect("robots/laikago");
        let good = gentle(&morf.spec, Encoding::Indirect, 4);
        let mut r = PolicyRunner::new(&morf, settings()).unwrap();
        r.offer("good", &good, &morf.spec).unwrap();
        for _ in 0..100 {
            r.tick();
        }
        let mut twin = r.clone();
        let quad = gentle(&laikago.spec, Encoding::Indirect, 5);
        let semi_on_indirect_groups = {
            // A semi-indirect MORF policy whose groups were renamed: does not lay out.
            let p = gentle(&morf.spec, Encoding::SemiIndirect, 6);
            let mut m = ros_glue::convert::policy_to_msg("renamed", &p);
            m.groups = vec!["a".into(), "b".into(), "c".into()];
            ros_glue::convert::policy_from_msg(&m).unwrap().1
        };
        let mut at_100_hz = good.clone();
        at_100_hz.network.rate_hz = 100.0;
        let errors = [
            r.offer("quad", &quad, &laikago.spec).unwrap_err(),
            r.offer("quad_on_morf", &quad, &morf.spec).unwrap_err(),
            r.offer("renamed", &semi_on_indirect_groups, &morf.spec)
                .unwrap_err(),
            r.offer("fast", &at_100_hz, &morf.spec).unwrap_err(),
        ];
        let texts: Vec<String> = errors.iter().map(ToString::to_string).collect();
        assert!(texts[0].contains("joints"), "{}", texts[0]);
        assert!(texts[1].contains("laikago"), "{}", texts[1]);
        assert!(texts[2].contains("groups"), "{}", texts[2]);
        assert!(texts[3].contains("rate_hz"), "{}", texts[3]);
        assert_eq!(r.active_policy(), "good");
        for k in 0..50 {
            assert_eq!(
                r.tick(),
                twin.tick(),
                "tick {k}: a refusal changed the output"
            );
        }
        assert_eq!(r.state(), twin.state());
    }

    #[test]
    fn phi_is_tunable_live_without_a_jump() {
        let morf = morf();
        let p = gentle(&morf.spec, Encoding::Indirect, 7);
        let mut r = PolicyRunner::new(&morf, settings()).unwrap();
        r.start_with("p", &p, &morf.spec).unwrap();
        for _ in 0..50 {
            r.tick();
        }
        let f0 = r.state().frequency_hz;
        let mut s = r.settings();
        s.phi_scale = 2.0;
        r.set_settings(s).unwrap();
        let st = r.state();
        assert!((st.phi_rad - 2.0 * p.network.phi_rad).abs() < 1e-12);
        assert!(
            (st.frequency_hz - 2.0 * f0).abs() < 1e-9,
            "{} vs {f0}",
            st.frequency_hz
        );
        s.phi_rad = 0.05;
        s.phi_scale = 1.0;
        r.set_settings(s).unwrap();
        assert_eq!(r.state().phi_rad, 0.05);
        let bad = RunnerSettings {
            phi_scale: 50.0,
            ..s
        };
        let e = r.set_settings(bad).unwrap_err();
        assert!(e.to_string().contains("phi_scale"), "{e}");
        assert_eq!(r.state().phi_rad, 0.05, "a refused setting changes nothing");
        let e = r
            .set_settings(RunnerSettings {
                rate_hz: 100.0,
                ..s
            })
            .unwrap_err();
        assert!(e.to_string().contains("rate_hz"), "{e}");
    }

    /// Training starts a policy abruptly from the standing pose: so does the controller's
    /// first policy; only a swap between two policies is cross-faded.
    #[test]
    fn the_first_policy_starts_at_once_a_swap_is_cross_faded() {
        let morf = morf();
        let a = wild(&morf.spec, Encoding::Indirect, 4);
        let b = wild(&morf.spec, Encoding::SemiIndirect, 5);
        let mut r = PolicyRunner::new(&morf, settings()).unwrap();
        let mut plain = r.clone();
        plain
            .set_settings(RunnerSettings {
                blend_s: 0.0,
                ..settings()
            })
            .unwrap();
        r.offer("a", &a, &morf.spec).unwrap();
        plain.offer("a", &a, &morf.spec).unwrap();
        assert!(r.blend.is_none(), "no cross-fade from standing");
        for k in 0..120 {
            assert_eq!(r.tick(), plain.tick(), "tick {k}: as with blend_s 0");
        }
        r.offer("b", &b, &morf.spec).unwrap();
        let blend = r.blend.as_ref().expect("a swap is cross-faded");
        assert_eq!(blend.total_ticks, 60, "blend_s 1 s at 60 Hz");
    }

    #[test]
    fn no_blend_means_rate_limiting_only() {
        let morf = morf();
        let a = wild(&morf.spec, Encoding::Indirect, 8);
        let mut r = PolicyRunner::new(
            &morf,
            RunnerSettings {
                blend_s: 0.0,
                ..settings()
            },
        )
        .unwrap();
        let mut last = r.positions_rad().to_vec();
        r.offer("a", &a, &morf.spec).unwrap();
        for _ in 0..100 {
            let out = r.tick().to_vec();
            assert!(max_step(&out, &last) <= 1.8 / 60.0 + 1e-12);
            last = out;
        }
    }

    /// 100 swap requests in 2 s: a swap during a cross-fade waits for it (the fades never
    /// overlap), the latest request wins, every step stays within speed x dt.
    #[test]
    fn swaps_during_a_cross_fade_are_queued_and_the_latest_wins() {
        let morf = morf();
        let morf_d = morf_d();
        let policies: Vec<(String, Policy, RobotSpec)> = (0..4)
            .map(|k| {
                let spec = if k % 2 == 0 { &morf.spec } else { &morf_d.spec };
                let enc = if k % 2 == 0 {
                    Encoding::Indirect
                } else {
                    Encoding::SemiIndirect
                };
                (format!("p{k}"), wild(spec, enc, 20 + k), spec.clone())
            })
            .collect();
        let mut r = PolicyRunner::new(&morf, settings()).unwrap();
        let (n0, p0, s0) = &policies[0];
        assert_eq!(r.offer(n0, p0, s0).unwrap(), Offered::Now);
        let mut last = r.positions_rad().to_vec();
        let max = 1.8 / 60.0 + 1e-12;
        let mut requested = n0.clone();
        for k in 0..120u64 {
            if k % 2 == 0 && k < 120 {
                let (n, p, s) = &policies[(k as usize / 2) % 4];
                let offered = r.offer(n, p, s).unwrap();
                requested = n.clone();
                if r.blend.is_some() && r.active_policy() != n {
                    assert_eq!(offered, Offered::Queued, "request {k} during a fade");
                }
            }
            let out = r.tick().to_vec();
            assert!(
                max_step(&out, &last) <= max,
                "tick {k}: step {}",
                max_step(&out, &last)
            );
            last = out;
        }
        for _ in 0..200 {
            let out = r.tick().to_vec();
            assert!(max_step(&out, &last) <= max);
            last = out;
        }
        assert_eq!(
            r.active_policy(),
            requested,
            "the last request runs in the end"
        );
        assert_eq!(r.queued_policy(), "");
        assert!(r.blend.is_none());
    }

    #[test]
    fn a_start_from_the_measured_pose_steps_within_the_limit() {
        let morf = morf();
        let mut r = PolicyRunner::new(&morf, settings()).unwrap();
        let held: Vec<Option<f64>> = morf
            .spec
            .initial_pose_rad()
            .iter()
            .enumerate()
            .map(|(j, q)| Some(q + if j % 3 == 1 { 0.6 } else { -0.4 }))
            .collect();
        assert_eq!(r.restart_from(&held), held.len());
        let mut last: Vec<f64> = r.positions_rad().to_vec();
        for ((a, b), j) in last.iter().zip(&held).zip(morf.spec.joints()) {
            let want = b.unwrap().clamp(j.lower_rad, j.upper_rad);
            assert_eq!(*a, want, "{}: starts at the measured pose", j.name);
        }
        for _ in 0..10 {
            let out = r.tick().to_vec();
            assert!(max_step(&out, &last) <= 1.8 / 60.0 + 1e-12);
            last = out;
        }
    }
}

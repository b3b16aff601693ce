//! The CPG-RBF network (Fig. 1): CPG -> RBF layer -> motor neurons -> joint targets.
//!
//! Motor neuron j of leg l outputs `M = sum_h w[g(l), j, h] R_h(o_l)`, a joint-angle offset
//! (rad) from the initial static pose; left legs multiply it by the robot's mirror sign for
//! the joint role; the policy's [`OutputMap`](crate::output::OutputMap) turns the offset into
//! a target inside the joint range (the paper's clamp, or a smooth bounded map). Broken legs
//! are held at their broken pose.
//!
//! Leg phase relations: leg l reads the CPG outputs rotated by `2 pi phase_offset(l)`,
//! which is where the CPG was `phase_offset` periods ago. For the half-period offsets of
//! tripod and trot this is exactly `-o` (the oscillator is odd-symmetric), so the second
//! group plays the first group's trajectory half a period later. Unlike a delay line, a
//! rotation has no start-up transient and stays a fixed fraction of a period when the
//! frequency `phi` is changed at run time, so phase relations never jump.

use std::f64::consts::PI;

use crate::cpg::{LimitCycle, So2Cpg};
use crate::encoding::{ControllerKind, WeightLayout};
use crate::error::CoreError;
use crate::output::JointReach;
use crate::policy::Policy;
use crate::rbf::RbfLayer;
use crate::robot::{RobotSpec, Side};

/// Per-leg wiring, precomputed from the robot and the policy.
#[derive(Debug, Clone, PartialEq)]
struct LegDrive {
    group: usize,
    /// cos, sin of the phase rotation.
    rotation: (f64, f64),
    first_joint: usize,
    broken: bool,
}

/// A robot's CPG-RBF network (or CPG-only baseline) running a policy.
#[derive(Debug, Clone)]
pub struct LocomotionNetwork {
    spec: RobotSpec,
    policy: Policy,
    layout: WeightLayout,
    cpg: So2Cpg,
    cycle: LimitCycle,
    rbf: RbfLayer,
    legs: Vec<LegDrive>,
    /// Per joint: mirror sign, and pose and reach under the policy's output map (rad).
    sign: Vec<f64>,
    reach: Vec<JointReach>,
    /// Scratch: kernel activations of one leg.
    activations: Vec<f64>,
    /// Last motor-neuron outputs (rad, before mirror sign, pose and clamp).
    motor_rad: Vec<f64>,
    ticks: u64,
}

impl LocomotionNetwork {
    /// Builds the network; fails if the policy does not fit the robot.
    pub fn new(spec: &RobotSpec, policy: &Policy) -> Result<LocomotionNetwork, CoreError> {
        spec.validate()?;
        policy.validate()?;
        let layout = policy.layout_on(spec)?;
        let s = policy.network;
        let cycle = LimitCycle::measure(s.alpha, s.phi_rad);
        let rbf = RbfLayer::from_cycle(&cycle, s.rbf_kernels, s.rbf_variance);
        let mut cpg = So2Cpg::from_settings(&s);
        cpg.run(LimitCycle::PRERUN_UPDATES);
        let mut net = LocomotionNetwork {
            spec: spec.clone(),
            policy: policy.clone(),
            layout,
            cpg,
            cycle,
            rbf,
            legs: Vec::new(),
            sign: Vec::new(),
            reach: Vec::new(),
            activations: vec![0.0; s.rbf_kernels],
            motor_rad: vec![0.0; spec.num_joints()],
            ticks: 0,
        };
        net.wire();
        Ok(net)
    }

    /// (Re)computes the per-leg and per-joint tables from `spec` and `layout`.
    fn wire(&mut self) {
        let mut first_joint = 0;
        self.legs.clear();
        self.sign.clear();
        self.reach.clear();
        let map = self.policy.network.output;
        for (l, leg) in self.spec.legs.iter().enumerate() {
            let angle = 2.0 * PI * leg.phase_offset;
            self.legs.push(LegDrive {
                group: self.layout.leg_group[l],
                rotation: (angle.cos(), angle.sin()),
                first_joint,
                broken: leg.is_broken(),
            });
            for (r, joint) in leg.joints.iter().enumerate() {
                let held = leg.broken_pose_rad.as_ref().map(|p| p[r]);
                let pose = held.unwrap_or(joint.initial_rad);
                self.sign.push(match leg.side {
                    Side::Left => self.spec.left_mirror_signs[r],
                    Side::Right => 1.0,
                });
                self.reach
                    .push(map.reach(pose, joint.lower_rad, joint.upper_rad));
            }
            first_joint += leg.joints.len();
        }
        self.motor_rad.resize(first_joint, 0.0);
    }

    pub fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    pub fn policy(&self) -> &Policy {
        &self.policy
    }

    pub fn cpg(&self) -> &So2Cpg {
        &self.cpg
    }

    pub fn rbf(&self) -> &RbfLayer {
        &self.rbf
    }

    /// The converged cycle the RBF centres were taken from.
    pub fn limit_cycle(&self) -> &LimitCycle {
        &self.cycle
    }

    /// Number of joint targets written by [`step`](Self::step).
    pub fn num_joints(&self) -> usize {
        self.reach.len()
    }

    /// Per joint (joint-vector order): its pose and the targets the policy's output map can
    /// produce (a broken leg's joints: its held pose).
    pub fn reach(&self) -> &[JointReach] {
        &self.reach
    }

    /// Control ticks (CPG updates) since construction.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Current CPG frequency, Hz, at the network's update rate.
    pub fn frequency_hz(&self) -> f64 {
        // The period scales as 1/phi to well within 1 % over the useful range.
        self.cycle.frequency_hz(self.policy.network.rate_hz) * self.cpg.phi_rad()
            / self.policy.network.phi_rad
    }

    /// Back to the CPG state right after construction (on the limit cycle at phase ~0,
    /// the policy's phi), tick count 0: every episode can start from the same state.
    pub fn reset(&mut self) {
        self.cpg = So2Cpg::from_settings(&self.policy.network);
        self.cpg.run(LimitCycle::PRERUN_UPDATES);
        self.ticks = 0;
    }

    /// Runs the CPG `updates` updates without producing targets (e.g. to a random phase).
    pub fn prerun(&mut self, updates: usize) {
        self.cpg.run(updates);
    }

    /// Changes the CPG frequency parameter at run time (no jump in the outputs).
    pub fn set_phi(&mut self, phi_rad: f64) -> Result<(), CoreError> {
        if !(phi_rad.is_finite() && phi_rad > 0.0 && phi_rad < PI) {
            return Err(CoreError::InvalidSetting {
                field: "phi_rad".into(),
                reason: format!("{phi_rad} must be in (0, pi)"),
            });
        }
        self.cpg.set_phi(phi_rad);
        Ok(())
    }

    /// Replaces the parameters (same layout), e.g. for the next PI^BB rollout.
    pub fn set_params(&mut self, params: &[f64]) -> Result<(), CoreError> {
        self.policy.set_params(params)
    }

    /// Swaps in another policy (and the robot it was made for, e.g. MORF-D with a broken
    /// leg), keeping the CPG state: the phase carries on. Nothing changes on error.
    pub fn swap(&mut self, spec: &RobotSpec, policy: &Policy) -> Result<(), CoreError> {
        spec.validate()?;
        policy.validate()?;
        let layout = policy.layout_on(spec)?;
        if spec.num_joints() != self.num_joints() || spec.joint_names() != self.spec.joint_names() {
            return Err(CoreError::InvalidPolicy {
                field: "robot".into(),
                reason: format!(
                    "robot {} has other joints than the running robot {}",
                    spec.name, self.spec.name
                ),
            });
        }
        let s = policy.network;
        if s.alpha != self.policy.network.alpha
            || s.rbf_kernels != self.policy.network.rbf_kernels
            || s.rbf_variance != self.policy.network.rbf_variance
        {
            self.cycle = LimitCycle::measure(s.alpha, s.phi_rad);
            self.rbf = RbfLayer::from_cycle(&self.cycle, s.rbf_kernels, s.rbf_variance);
            self.activations = vec![0.0; s.rbf_kernels];
        }
        let alpha_changed = s.alpha != self.policy.network.alpha;
        self.spec = spec.clone();
        self.policy = policy.clone();
        self.layout = layout;
        if alpha_changed {
            let o = self.cpg.outputs();
            self.cpg = So2Cpg::from_settings(&s);
            self.cpg.set_outputs(o);
        } else {
            self.cpg.set_phi(s.phi_rad);
        }
        self.wire();
        Ok(())
    }

    /// One control tick: updates the CPG once and writes the joint targets (rad, joint
    /// order of the robot spec) into `targets_rad`.
    pub fn step(&mut self, targets_rad: &mut [f64]) {
        self.cpg.step();
        self.ticks += 1;
        self.targets(targets_rad);
    }

    /// The joint targets (rad) for the CPG's current outputs, without advancing it.
    pub fn targets(&mut self, targets_rad: &mut [f64]) {
        assert_eq!(targets_rad.len(), self.num_joints(), "one target per joint");
        let o = self.cpg.outputs();
        let roles = self.layout.roles.len();
        let params = self.policy.params();
        let per_joint = self.layout.per_joint;
        for leg in &self.legs {
            let range = leg.first_joint..leg.first_joint + roles;
            if leg.broken {
                for j in range {
                    self.motor_rad[j] = 0.0;
                    targets_rad[j] = self.reach[j].pose_rad;
                }
                continue;
            }
            let (c, s) = leg.rotation;
            let shifted = [c * o[0] - s * o[1], s * o[0] + c * o[1]];
            match self.policy.controller {
                ControllerKind::CpgRbf => {
                    self.rbf.activate(shifted, &mut self.activations);
                    for r in 0..roles {
                        let start = self.layout.offset(leg.group, r);
                        let w = &params[start..start + per_joint];
                        self.motor_rad[leg.first_joint + r] =
                            w.iter().zip(&self.activations).map(|(w, a)| w * a).sum();
                    }
                }
                ControllerKind::CpgOnly => {
                    for r in 0..roles {
                        let start = self.layout.offset(leg.group, r);
                        let (gain, offset_rad) = (params[start], params[start + 1]);
                        let wave = if r == 0 { shifted[0] } else { shifted[1] };
                        self.motor_rad[leg.first_joint + r] = offset_rad + gain * wave;
                    }
                }
            }
            for j in range {
                targets_rad[j] = self.reach[j].target(self.sign[j] * self.motor_rad[j]);
            }
        }
    }

    /// Motor-neuron outputs (rad offsets before mirror sign, pose and clamp) of the last
    /// [`targets`](Self::targets) call, joint order.
    pub fn motor_outputs_rad(&self) -> &[f64] {
        &self.motor_rad
    }
}

/// The motor-neuron outputs (rad) of every weight group over one CPG period, as the
/// weights alone encode them (no leg phase relations, mirror signs, pose or limits): what
/// Fig. 8 of the paper plots. Returns `(time in updates from phase 0, outputs per (group,
/// role) in layout order)` for `samples` equally spaced times.
pub fn motor_neuron_cycle(
    policy: &Policy,
    samples: usize,
) -> Result<Vec<(f64, Vec<f64>)>, CoreError> {
    policy.validate()?;
    let s = policy.network;
    let cycle = LimitCycle::measure(s.alpha, s.phi_rad);
    let rbf = RbfLayer::from_cycle(&cycle, s.rbf_kernels, s.rbf_variance);
    let mut act = vec![0.0; s.rbf_kernels];
    let (groups, roles) = (policy.groups.len(), policy.roles.len());
    Ok((0..samples.max(2))
        .map(|i| {
            let t = cycle.period_updates * i as f64 / (samples.max(2) - 1) as f64;
            let o = cycle.at(t);
            rbf.activate(o, &mut act);
            let mut out = Vec::with_capacity(groups * roles);
            for g in 0..groups {
                for r in 0..roles {
                    let w = policy.weights(g, r);
                    out.push(match policy.controller {
                        ControllerKind::CpgRbf => w.iter().zip(&act).map(|(w, a)| w * a).sum(),
                        ControllerKind::CpgOnly => w[1] + w[0] * if r == 0 { o[0] } else { o[1] },
                    });
                }
            }
            (t, out)
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cpg::NetworkSettings;
    use crate::encoding::Encoding;
    use crate::robot::tests::{hexapod, quadruped};

    fn run(net: &mut LocomotionNetwork, ticks: usize) -> Vec<Vec<f64>> {
        let mut t = vec![0.0; net.num_joints()];
        (0..ticks)
            .map(|_| {
                net.step(&mut t);
                t.clone()
            })
            .collect()
    }

    /// Lag (fraction of a period) that best aligns series b with series a.
    fn lag_periods(a: &[f64], b: &[f64], period: f64) -> f64 {
        let n = a.len();
        let max_lag = period.ceil() as usize;
        let mut best = (f64::MAX, 0usize);
        for lag in 0..max_lag {
            let err: f64 = (0..n - max_lag).map(|i| (a[i] - b[i + lag]).powi(2)).sum();
            if err < best.0 {
                best = (err, lag);
            }
        }
        best.1 as f64 / period
    }

    fn varied_policy(spec: &RobotSpec, encoding: Encoding) -> Policy {
        let mut p = Policy::initial(
            spec,
            ControllerKind::CpgRbf,
            encoding,
            NetworkSettings::default(),
        );
        // A lopsided trajectory (one big kernel, smaller neighbours) so that lags are
        // unambiguous.
        let w: Vec<f64> = (0..p.params().len())
            .map(|i| match i % 20 {
                3 => 0.15,
                4 => 0.1,
                12 => -0.05,
                _ => 0.0,
            })
            .collect();
        p.set_params(&w).unwrap();
        p
    }

    #[test]
    fn tripod_groups_are_half_a_period_apart() {
        let spec = hexapod();
        let mut net =
            LocomotionNetwork::new(&spec, &varied_policy(&spec, Encoding::Indirect)).unwrap();
        let period = net.limit_cycle().period_updates;
        let trace = run(&mut net, 700);
        let cf = |leg: usize| trace.iter().map(|t| t[leg * 3 + 1]).collect::<Vec<_>>();
        // L1 (group 0), R1 (group 1), L2 (group 1), R2 (group 0)
        let (l1, l2, r1, r2) = (cf(0), cf(1), cf(3), cf(4));
        let lag = lag_periods(&l1, &r1, period);
        assert!((lag - 0.5).abs() < 0.01, "R1 lags L1 by {lag} periods");
        assert!((lag_periods(&l1, &l2, period) - 0.5).abs() < 0.01);
        assert!(
            lag_periods(&l1, &r2, period) < 0.01,
            "L1 and R2 are in one tripod"
        );
    }

    #[test]
    fn trot_pairs_are_half_a_period_apart() {
        let spec = quadruped();
        let mut net =
            LocomotionNetwork::new(&spec, &varied_policy(&spec, Encoding::Indirect)).unwrap();
        let period = net.limit_cycle().period_updates;
        let trace = run(&mut net, 700);
        let cf = |leg: usize| trace.iter().map(|t| t[leg * 3 + 1]).collect::<Vec<_>>();
        // legs: LF, LH, RF, RH
        let lag = lag_periods(&cf(0), &cf(2), period);
        assert!((lag - 0.5).abs() < 0.01, "RF lags LF by {lag}");
        assert!(
            lag_periods(&cf(0), &cf(3), period) < 0.01,
            "LF and RH trot together"
        );
    }

    #[test]
    fn any_phase_offset_is_a_pure_delay() {
        let mut spec = hexapod();
        spec.legs[3].phase_offset = 0.3;
        let mut net =
            LocomotionNetwork::new(&spec, &varied_policy(&spec, Encoding::Indirect)).unwrap();
        let period = net.limit_cycle().period_updates;
        let trace = run(&mut net, 700);
        let cf = |leg: usize| trace.iter().map(|t| t[leg * 3 + 1]).collect::<Vec<_>>();
        let lag = lag_periods(&cf(0), &cf(3), period);
        assert!((lag - 0.3).abs() < 0.01, "lag {lag}");
    }

    #[test]
    fn zero_weights_stand_still_in_the_initial_pose() {
        let spec = hexapod();
        let p = Policy::initial(
            &spec,
            ControllerKind::CpgRbf,
            Encoding::Direct,
            NetworkSettings::default(),
        );
        let mut net = LocomotionNetwork::new(&spec, &p).unwrap();
        for t in run(&mut net, 50) {
            assert_eq!(t, spec.initial_pose_rad());
        }
    }

    #[test]
    fn left_legs_are_mirrored_and_targets_clamped() {
        let spec = hexapod();
        let mut p = Policy::initial(
            &spec,
            ControllerKind::CpgRbf,
            Encoding::Indirect,
            NetworkSettings::default(),
        );
        let w: Vec<f64> = (0..60)
            .map(|i| {
                if i < 20 {
                    0.05
                } else if i < 40 {
                    10.0
                } else {
                    0.0
                }
            })
            .collect();
        p.set_params(&w).unwrap();
        let mut net = LocomotionNetwork::new(&spec, &p).unwrap();
        for t in run(&mut net, 250) {
            // TC: left = -right (initial 0, mirror -1); L1 and R2 share a phase.
            assert!((t[0] + t[4 * 3]).abs() < 1e-12);
            for (j, joint) in spec.joints().enumerate() {
                assert!(
                    t[j] >= joint.lower_rad && t[j] <= joint.upper_rad,
                    "{} = {}",
                    joint.name,
                    t[j]
                );
            }
            assert_eq!(t[1], 2.2, "CF driven far beyond its limit is clamped");
        }
    }

    #[test]
    fn tanh_output_stays_in_the_reach_for_huge_weights() {
        use crate::output::OutputMap;
        let spec = hexapod();
        let network = NetworkSettings {
            output: OutputMap::Tanh {
                max_excursion_rad: 0.4,
            },
            ..NetworkSettings::default()
        };
        for (k, scale) in [1e-3, 1.0, 1e3, 1e6].into_iter().enumerate() {
            let mut p = Policy::initial(&spec, ControllerKind::CpgRbf, Encoding::Direct, network);
            let w: Vec<f64> = (0..p.params().len())
                .map(|i| scale * if (i * 7 + k) % 3 == 0 { 1.0 } else { -1.0 })
                .collect();
            p.set_params(&w).unwrap();
            let mut net = LocomotionNetwork::new(&spec, &p).unwrap();
            for t in run(&mut net, 400) {
                for (j, joint) in spec.joints().enumerate() {
                    let lo = joint.lower_rad.max(joint.initial_rad - 0.4);
                    let hi = joint.upper_rad.min(joint.initial_rad + 0.4);
                    assert!(
                        t[j] >= lo && t[j] <= hi,
                        "weights {scale}: {} = {} outside [{lo}, {hi}]",
                        joint.name,
                        t[j]
                    );
                }
            }
        }
    }

    #[test]
    fn direct_encoding_moves_each_leg_on_its_own() {
        let spec = hexapod();
        let mut p = Policy::initial(
            &spec,
            ControllerKind::CpgRbf,
            Encoding::Direct,
            NetworkSettings::default(),
        );
        let mut w = vec![0.0; 360];
        w[2 * 60 + 20 + 5] = 0.1; // leg L3, CF, kernel 5
        p.set_params(&w).unwrap();
        let mut net = LocomotionNetwork::new(&spec, &p).unwrap();
        let init = spec.initial_pose_rad();
        let moved: Vec<usize> = (0..18)
            .filter(|&j| {
                run(&mut net, 210)
                    .iter()
                    .any(|t| (t[j] - init[j]).abs() > 1e-6)
            })
            .collect();
        assert_eq!(moved, [7], "only L3's CF moves");
    }

    #[test]
    fn broken_leg_is_held_at_its_pose() {
        let mut spec = hexapod();
        spec.legs[1].broken_pose_rad = Some(vec![0.0, 2.0, -0.5]);
        let spec = spec;
        let p = Policy::random(
            &spec,
            ControllerKind::CpgRbf,
            Encoding::SemiIndirect,
            NetworkSettings::default(),
            0.03,
            3,
        );
        let mut net = LocomotionNetwork::new(&spec, &p).unwrap();
        for t in run(&mut net, 100) {
            assert_eq!(&t[3..6], &[0.0, 2.0, -0.5]);
        }
    }

    #[test]
    fn cpg_only_moves_with_the_cpg_amplitude() {
        let spec = hexapod();
        let p = Policy::initial(
            &spec,
            ControllerKind::CpgOnly,
            Encoding::Indirect,
            NetworkSettings::default(),
        );
        let mut net = LocomotionNetwork::new(&spec, &p).unwrap();
        let trace = run(&mut net, 400);
        let r1_tc: Vec<f64> = trace.iter().map(|t| t[9]).collect();
        let amp = r1_tc.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!((amp - 0.198).abs() < 0.003, "amplitude {amp}");
    }

    #[test]
    fn swap_keeps_the_phase_and_refuses_misfits() {
        let spec = hexapod();
        let a = varied_policy(&spec, Encoding::Indirect);
        let mut net = LocomotionNetwork::new(&spec, &a).unwrap();
        run(&mut net, 77);
        let phase = net.cpg().phase_rad();
        let b = a.to_encoding(&spec, Encoding::SemiIndirect).unwrap();
        net.swap(&spec, &b).unwrap();
        assert_eq!(net.cpg().phase_rad(), phase);
        let quad = quadruped();
        let misfit = varied_policy(&quad, Encoding::SemiIndirect);
        let before = net.policy().clone();
        assert!(net.swap(&quad, &misfit).is_err());
        assert!(net.swap(&spec, &misfit).is_err());
        assert_eq!(net.policy(), &before, "a refused swap changes nothing");
    }

    #[test]
    fn motor_neuron_cycle_is_what_an_unshifted_leg_plays() {
        // Leg L1 has phase offset 0, mirror sign -1 on TC and initial pose 0 there: its TC
        // target is minus group 0's TC motor neuron, at the same phase.
        let spec = hexapod();
        let p = varied_policy(&spec, Encoding::Indirect);
        let cycle = motor_neuron_cycle(&p, 5).unwrap();
        assert_eq!(cycle.len(), 5);
        assert_eq!(cycle[0].1.len(), 3);
        let first = &cycle[0].1;
        let last = &cycle[4].1;
        for (a, b) in first.iter().zip(last) {
            assert!(
                (a - b).abs() < 1e-3,
                "one full period returns to the start: {a} vs {b}"
            );
        }
        // Kernel 3 (weight 0.15) peaks at 3/20 of the period: the output is largest near there.
        let fine = motor_neuron_cycle(&p, 201).unwrap();
        let peak = fine
            .iter()
            .max_by(|a, b| a.1[0].total_cmp(&b.1[0]))
            .unwrap()
            .0;
        let period = LimitCycle::measure(1.01, 0.01 * PI).period_updates;
        assert!(
            (peak / period - 0.17).abs() < 0.05,
            "peak at {} of a period",
            peak / period
        );
    }

    #[test]
    fn reset_returns_to_the_constructed_state() {
        let spec = hexapod();
        let p = varied_policy(&spec, Encoding::Indirect);
        let fresh = run(&mut LocomotionNetwork::new(&spec, &p).unwrap(), 30);
        let mut net = LocomotionNetwork::new(&spec, &p).unwrap();
        run(&mut net, 123);
        net.set_phi(0.02 * PI).unwrap();
        net.reset();
        assert_eq!(run(&mut net, 30), fresh);
    }

    #[test]
    fn phi_change_keeps_targets_continuous() {
        let spec = hexapod();
        let mut net =
            LocomotionNetwork::new(&spec, &varied_policy(&spec, Encoding::Indirect)).unwrap();
        let before = run(&mut net, 100);
        net.set_phi(0.02 * PI).unwrap();
        let after = run(&mut net, 2);
        let step_before: f64 = before[99]
            .iter()
            .zip(&before[98])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let step_at: f64 = after[0]
            .iter()
            .zip(&before[99])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            step_at < 3.0 * step_before + 1e-9,
            "jump {step_at} vs normal step {step_before}"
        );
        assert!(net.set_phi(f64::NAN).is_err());
        assert!(
            (net.frequency_hz() - 0.60).abs() < 0.02,
            "{}",
            net.frequency_hz()
        );
    }
}

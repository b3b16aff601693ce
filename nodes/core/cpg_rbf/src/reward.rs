//! The paper's reward, eq. (5), and cost of transport, as pure functions over an
//! [`EpisodeTrace`] that a simulator (or a real robot's estimators) fills in tick by tick.
//!
//! ```text
//! R = w1 distance - (w2 instability + collision + w4 slippage)
//!     - w5 body_contact - w6 at_limit - w7 attitude - w8 rate_limited - w9 height_sd
//!     - w10 gait_shortfall
//! ```
//!
//! * distance: displacement of the body along x (the walking axis, REP-103), m.
//! * instability: var(z) (m^2) + |mean yaw| + |mean pitch| + |mean roll| (rad) over the
//!   episode, thresholded at 1.5 (paper).
//! * collision: eq. (5) writes `((1 - collision)/max_dist)^w3`, "the exponential inverse
//!   distance between the legs", zero influence from `max_dist` on, thresholded at 1. We
//!   compute, per tick, `min(1, (max_dist / d)^w3)` with `d` the smallest distance between
//!   two legs, and average it over the episode: 1 when legs touch or come closer than
//!   `max_dist`, falling off as the 20th power beyond (1 % at 1.26 max_dist).
//! * slippage: fraction of foot-ground contact ticks in which the foot moves horizontally
//!   faster than a threshold (0.025 m/s, the authors' code); 1 = always slipping.
//! * body_contact (not in the paper, weight 0 reproduces eq. (5) exactly): fraction of
//!   ticks in which the body touches the ground. Without it PI^BB learned to throw MORF
//!   onto its belly and push (body on the ground 33-85 % of ticks, joints slamming between
//!   their limits), which eq. (5) pays for as distance.
//! * at_limit (not in the paper, weight 0 by default): fraction of joint-ticks whose target
//!   is at a limit of what the network can command (saturated output map or clamped
//!   joint): pays for keeping joints off their limits (no bang-bang gaits).
//! * attitude (not in the paper, weight 0 by default): mean of |roll| + |pitch| over the
//!   ticks, rad. The paper's instability takes |mean roll| and |mean pitch|, which are zero
//!   for a body that rocks from side to side symmetrically.
//! * rate_limited (not in the paper, weight 0 by default): fraction of joint-ticks whose
//!   target the servo's speed limit cut: pays for targets the servo can follow, not the
//!   speed-limited triangle waves of a target swinging faster than the servo.
//! * height_sd (not in the paper, weight 0 by default): standard deviation of the body
//!   height, m. The paper's var(z) in m^2 is ~1e-3 for a body bobbing 8 cm between strides;
//!   the authors' later code weighted the deviation (120 sd(z)).
//! * gait_shortfall (not in the paper, weight 0 by default): how far the episode is from
//!   the "real gait" verdict ([`GaitReport::shortfall`]): per criterion of
//!   [`GaitCriteria`] (body off the ground, p95 roll and pitch, joint-ticks at a limit and
//!   rate-limited, every leg's duty factor, every left/right pair's phase offset, speed,
//!   the body's backslide) its
//!   distance past the threshold as a share of the threshold, capped at 1, summed; 0 for a
//!   real gait. Computed from the episode's gait report ([`score_episode`]). The other
//!   terms pay for the gait's parts linearly, so PI^BB trades them for distance: on
//!   semi-indirect MORF it lifted the middle legs (duty factors down to 0.12) and sped the
//!   targets up until 29 % of joint-ticks were rate-limited, in all five repeats.
//! * cost of transport: `P / (m g v)`, `P` the mean of `sum_j |tau_j omega_j|` (W), m the
//!   robot mass (kg), g = 9.82 m/s^2 (paper), v the mean forward velocity (m/s).

use serde::{Deserialize, Serialize};

use crate::error::CoreError;
use crate::gait::{GaitCriteria, GaitLayout, GaitReport, MAX_SHORTFALL};

/// Weights and thresholds of the reward. Defaults are the paper's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardSettings {
    /// w1, weight of the distance (per m).
    pub distance_weight: f64,
    /// w2, weight of the instability.
    pub instability_weight: f64,
    /// w3, exponent of the collision term.
    pub collision_exponent: f64,
    /// w4, weight of the slippage.
    pub slippage_weight: f64,
    /// Weight of the body-ground contact fraction (0 = paper).
    pub body_contact_weight: f64,
    /// Weight of the fraction of joint-ticks at a limit (0 = paper).
    pub limit_weight: f64,
    /// Weight of the mean |roll| + |pitch| (per rad; 0 = paper).
    pub attitude_weight: f64,
    /// Weight of the fraction of joint-ticks whose target the speed limit cut (0 = paper).
    pub rate_limit_weight: f64,
    /// Weight of the standard deviation of the body height (per m; 0 = paper).
    pub height_sd_weight: f64,
    /// Weight of the gait's shortfall from the "real gait" verdict (0 = paper).
    pub gait_weight: f64,
    /// Instability is capped at this value (paper: 1.5).
    pub instability_threshold: f64,
    /// The collision term is capped at this value (paper: 1).
    pub collision_threshold: f64,
    /// Leg-to-leg distance (m) from which collision has (almost) no influence.
    pub collision_max_dist_m: f64,
    /// A foot in contact moving horizontally faster than this (m/s) is slipping.
    pub slip_speed_threshold_m_s: f64,
    /// Gravity used by the cost of transport (m/s^2; the paper uses 9.82).
    pub gravity_m_s2: f64,
}

impl Default for RewardSettings {
    fn default() -> Self {
        RewardSettings {
            distance_weight: 3.0,
            instability_weight: 1.0,
            collision_exponent: 20.0,
            slippage_weight: 1.0,
            body_contact_weight: 0.0,
            limit_weight: 0.0,
            attitude_weight: 0.0,
            rate_limit_weight: 0.0,
            height_sd_weight: 0.0,
            gait_weight: 0.0,
            instability_threshold: 1.5,
            collision_threshold: 1.0,
            collision_max_dist_m: 0.02,
            slip_speed_threshold_m_s: 0.025,
            gravity_m_s2: 9.82,
        }
    }
}

impl RewardSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        let checks: [(&str, f64, bool); 15] = [
            ("distance_weight", self.distance_weight, true),
            ("instability_weight", self.instability_weight, true),
            ("collision_exponent", self.collision_exponent, true),
            ("slippage_weight", self.slippage_weight, true),
            ("body_contact_weight", self.body_contact_weight, true),
            ("limit_weight", self.limit_weight, true),
            ("attitude_weight", self.attitude_weight, true),
            ("rate_limit_weight", self.rate_limit_weight, true),
            ("height_sd_weight", self.height_sd_weight, true),
            ("gait_weight", self.gait_weight, true),
            ("instability_threshold", self.instability_threshold, false),
            ("collision_threshold", self.collision_threshold, false),
            ("collision_max_dist_m", self.collision_max_dist_m, false),
            (
                "slip_speed_threshold_m_s",
                self.slip_speed_threshold_m_s,
                false,
            ),
            ("gravity_m_s2", self.gravity_m_s2, false),
        ];
        for (field, v, zero_ok) in checks {
            let ok = v.is_finite() && if zero_ok { v >= 0.0 } else { v > 0.0 };
            if !ok {
                return Err(CoreError::InvalidSetting {
                    field: format!("reward.{field}"),
                    reason: format!(
                        "{v} must be finite and {}",
                        if zero_ok { ">= 0" } else { "> 0" }
                    ),
                });
            }
        }
        Ok(())
    }
}

/// One control tick of measurements, borrowed from the simulator's buffers.
#[derive(Debug, Clone, Copy)]
pub struct TickRecord<'a> {
    /// Body (base_link) position in the world, m.
    pub body_position_m: [f64; 3],
    /// Body roll, pitch, yaw (rad), ZYX convention.
    pub body_rpy_rad: [f64; 3],
    /// Per foot: touching the ground.
    pub foot_in_contact: &'a [bool],
    /// Per foot: world-frame velocity, m/s.
    pub foot_velocity_m_s: &'a [[f64; 3]],
    /// Smallest distance between two different legs, m.
    pub min_leg_distance_m: f64,
    /// Two different legs touch each other (the engine's contact distance, as for feet).
    pub legs_touching: bool,
    /// Per joint: measured torque, N m.
    pub joint_torque_nm: &'a [f64],
    /// Per joint: measured speed, rad/s.
    pub joint_velocity_rad_s: &'a [f64],
    /// The body (not a foot or leg) touches the ground.
    pub body_ground_contact: bool,
    /// Per joint: the target is at a limit of what the controller can command
    /// ([`JointReach::at_limit`](crate::output::JointReach::at_limit)).
    pub joint_at_limit: &'a [bool],
    /// Per joint: the servo's speed limit cut the target during the tick.
    pub joint_rate_limited: &'a [bool],
}

/// The record of an episode that the reward needs. Per-tick values are stored flat and
/// preallocated, so recording a tick never allocates once the capacity is reserved.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeTrace {
    pub num_feet: usize,
    /// Duration of one tick, s.
    pub tick_s: f64,
    /// Total robot mass, kg.
    pub mass_kg: f64,
    /// Per tick: body position, m.
    pub body_position_m: Vec<[f64; 3]>,
    /// Per tick: roll, pitch, yaw, rad.
    pub body_rpy_rad: Vec<[f64; 3]>,
    /// Per tick x foot: in contact.
    pub foot_in_contact: Vec<bool>,
    /// Per tick x foot: horizontal speed, m/s.
    pub foot_speed_xy_m_s: Vec<f64>,
    /// Per tick: smallest leg-to-leg distance, m.
    pub min_leg_distance_m: Vec<f64>,
    /// Per tick: two different legs touch each other.
    pub legs_touching: Vec<bool>,
    /// Per tick: mechanical power sum_j |tau_j omega_j|, W.
    pub power_w: Vec<f64>,
    /// Per tick: body touches the ground.
    pub body_ground_contact: Vec<bool>,
    /// Per joint: counted in the joint measures (false for a broken leg's held joints).
    pub joint_counted: Vec<bool>,
    /// Per tick x joint: target at a limit.
    pub joint_at_limit: Vec<bool>,
    /// Per tick x joint: target cut by the speed limit.
    pub joint_rate_limited: Vec<bool>,
}

impl EpisodeTrace {
    pub fn new(num_feet: usize, tick_s: f64, mass_kg: f64, capacity_ticks: usize) -> Self {
        EpisodeTrace {
            num_feet,
            tick_s,
            mass_kg,
            body_position_m: Vec::with_capacity(capacity_ticks),
            body_rpy_rad: Vec::with_capacity(capacity_ticks),
            foot_in_contact: Vec::with_capacity(capacity_ticks * num_feet),
            foot_speed_xy_m_s: Vec::with_capacity(capacity_ticks * num_feet),
            min_leg_distance_m: Vec::with_capacity(capacity_ticks),
            legs_touching: Vec::with_capacity(capacity_ticks),
            power_w: Vec::with_capacity(capacity_ticks),
            body_ground_contact: Vec::with_capacity(capacity_ticks),
            joint_counted: Vec::new(),
            joint_at_limit: Vec::new(),
            joint_rate_limited: Vec::new(),
        }
    }

    /// Declares the joints (which ones count in the joint measures) and reserves their
    /// per-tick flags; call before the first [`push`](Self::push).
    pub fn set_joints(&mut self, counted: &[bool]) {
        self.joint_counted = counted.to_vec();
        let cap = self.body_position_m.capacity() * counted.len();
        self.joint_at_limit.reserve(cap);
        self.joint_rate_limited.reserve(cap);
    }

    /// Forgets the recorded ticks, keeping the buffers (reuse between episodes).
    pub fn clear(&mut self) {
        self.body_position_m.clear();
        self.body_rpy_rad.clear();
        self.foot_in_contact.clear();
        self.foot_speed_xy_m_s.clear();
        self.min_leg_distance_m.clear();
        self.legs_touching.clear();
        self.power_w.clear();
        self.body_ground_contact.clear();
        self.joint_at_limit.clear();
        self.joint_rate_limited.clear();
    }

    pub fn num_ticks(&self) -> usize {
        self.body_position_m.len()
    }

    /// Records one tick. Slices must hold `num_feet` entries (feet) and one per joint.
    pub fn push(&mut self, tick: &TickRecord<'_>) {
        debug_assert_eq!(tick.foot_in_contact.len(), self.num_feet);
        debug_assert_eq!(tick.foot_velocity_m_s.len(), self.num_feet);
        debug_assert_eq!(tick.joint_torque_nm.len(), tick.joint_velocity_rad_s.len());
        debug_assert_eq!(tick.joint_at_limit.len(), self.joint_counted.len());
        debug_assert_eq!(tick.joint_rate_limited.len(), self.joint_counted.len());
        self.body_position_m.push(tick.body_position_m);
        self.body_rpy_rad.push(tick.body_rpy_rad);
        self.foot_in_contact.extend_from_slice(tick.foot_in_contact);
        self.foot_speed_xy_m_s
            .extend(tick.foot_velocity_m_s.iter().map(|v| v[0].hypot(v[1])));
        self.min_leg_distance_m.push(tick.min_leg_distance_m);
        self.legs_touching.push(tick.legs_touching);
        self.power_w.push(
            tick.joint_torque_nm
                .iter()
                .zip(tick.joint_velocity_rad_s)
                .map(|(t, w)| (t * w).abs())
                .sum(),
        );
        self.body_ground_contact.push(tick.body_ground_contact);
        self.joint_at_limit.extend_from_slice(tick.joint_at_limit);
        self.joint_rate_limited
            .extend_from_slice(tick.joint_rate_limited);
    }
}

/// How an episode ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Termination {
    /// Ran for the full episode length.
    Completed,
    /// Ended early: the body flipped over (|roll| or |pitch| beyond the limit).
    Flipped { time_s: f64 },
    /// Ended early: the physics state became non-finite.
    NonFinite { time_s: f64 },
}

impl Termination {
    pub fn is_failure(&self) -> bool {
        !matches!(self, Termination::Completed)
    }
}

/// Distance, each sub-reward, the return and the cost of transport of one episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeScore {
    /// Body displacement along x, m.
    pub distance_m: f64,
    /// Mean forward velocity, m/s.
    pub velocity_m_s: f64,
    pub instability: f64,
    /// Collision term after the exponent and threshold (what enters the return).
    pub collision: f64,
    pub slippage: f64,
    pub body_contact: f64,
    /// Fraction of (counted) joint-ticks with the target at a limit.
    #[serde(default)]
    pub at_limit: f64,
    /// Mean |roll| + |pitch| over the episode, rad (pi for a failed episode).
    #[serde(default)]
    pub attitude: f64,
    /// Fraction of (counted) joint-ticks whose target the speed limit cut (1 for a failed
    /// episode).
    #[serde(default)]
    pub rate_limited: f64,
    /// Standard deviation of the body height, m (at least 0.1 for a failed episode).
    #[serde(default)]
    pub height_sd_m: f64,
    /// The gait's shortfall from the verdict, 0 to [`MAX_SHORTFALL`] (the most for a
    /// failed episode); 0 from [`score`], which does not see the gait report.
    #[serde(default)]
    pub gait_shortfall: f64,
    /// P / (m g v); `None` when the robot did not move forward (v <= 1 mm/s).
    pub cost_of_transport: Option<f64>,
    /// Mean mechanical power, W.
    pub mean_power_w: f64,
    /// The return R of eq. (5) (finite, also for failed episodes).
    #[serde(rename = "return")]
    pub return_value: f64,
    pub termination: Termination,
}

/// Mean of the values, 0 for an empty slice.
fn mean(values: impl ExactSizeIterator<Item = f64>) -> f64 {
    let n = values.len();
    if n == 0 {
        0.0
    } else {
        values.sum::<f64>() / n as f64
    }
}

/// Scores an episode, all terms but the gait term (which needs the gait report:
/// [`score_episode`]). A failed episode (flip, non-finite physics) gets every penalty at
/// its threshold and no credit for forward distance, so its return is finite and below
/// any completed episode that did not move backwards.
pub fn score(trace: &EpisodeTrace, s: &RewardSettings, termination: Termination) -> EpisodeScore {
    let n = trace.num_ticks();
    let duration_s = n as f64 * trace.tick_s;
    let finite_or_zero = |v: f64| if v.is_finite() { v } else { 0.0 };
    let distance_m = if n >= 2 {
        finite_or_zero(trace.body_position_m[n - 1][0] - trace.body_position_m[0][0])
    } else {
        0.0
    };
    let velocity_m_s = if duration_s > 0.0 {
        distance_m / duration_s
    } else {
        0.0
    };

    let mean_z = mean(trace.body_position_m.iter().map(|p| p[2]));
    let var_z = mean(
        trace
            .body_position_m
            .iter()
            .map(|p| (p[2] - mean_z).powi(2)),
    );
    let mean_abs = |axis: usize| mean(trace.body_rpy_rad.iter().map(|r| r[axis])).abs();
    let instability = finite_or_zero(var_z + mean_abs(2) + mean_abs(1) + mean_abs(0))
        .min(s.instability_threshold);

    // Touching or NaN: the full term; no other leg in reach (infinitely far): none.
    let collision = mean(trace.min_leg_distance_m.iter().map(|&d| {
        if d <= 0.0 || d.is_nan() {
            s.collision_threshold
        } else {
            (s.collision_max_dist_m / d)
                .powf(s.collision_exponent)
                .min(s.collision_threshold)
        }
    }));

    let (mut contact_ticks, mut slip_ticks) = (0usize, 0usize);
    for (&c, &v) in trace.foot_in_contact.iter().zip(&trace.foot_speed_xy_m_s) {
        if c {
            contact_ticks += 1;
            // A non-finite speed counts as slipping.
            if v.is_nan() || v > s.slip_speed_threshold_m_s {
                slip_ticks += 1;
            }
        }
    }
    let slippage = if contact_ticks == 0 {
        1.0
    } else {
        slip_ticks as f64 / contact_ticks as f64
    };
    let body_contact = mean(
        trace
            .body_ground_contact
            .iter()
            .map(|&c| f64::from(u8::from(c))),
    );
    let nj = trace.joint_counted.len();
    let counted = trace.joint_counted.iter().filter(|&&c| c).count();
    let joint_fraction = |flags: &[bool]| {
        if n == 0 || counted == 0 {
            0.0
        } else {
            flags
                .iter()
                .enumerate()
                .filter(|&(i, &f)| f && trace.joint_counted[i % nj])
                .count() as f64
                / (n * counted) as f64
        }
    };
    let at_limit = joint_fraction(&trace.joint_at_limit);
    let rate_limited = joint_fraction(&trace.joint_rate_limited);
    let height_sd_m = finite_or_zero(var_z.sqrt());
    let attitude = finite_or_zero(mean(
        trace.body_rpy_rad.iter().map(|r| r[0].abs() + r[1].abs()),
    ));
    let mean_power_w = finite_or_zero(mean(trace.power_w.iter().copied()));
    let cost_of_transport = (velocity_m_s > 1e-3)
        .then(|| mean_power_w / (trace.mass_kg * s.gravity_m_s2 * velocity_m_s));

    let failed = termination.is_failure();
    // A failed episode's attitude is pi, more than any completed one can have (each of
    // |roll| and |pitch| stays below the flip limit, < pi/2).
    let (instability, collision, slippage, body_contact, at_limit, attitude, credited_distance) =
        if failed {
            (
                s.instability_threshold,
                s.collision_threshold,
                1.0,
                1.0,
                1.0,
                std::f64::consts::PI,
                distance_m.min(0.0),
            )
        } else {
            (
                instability,
                collision,
                slippage,
                body_contact,
                at_limit,
                attitude,
                distance_m,
            )
        };
    let (rate_limited, height_sd_m) = if failed {
        (1.0, height_sd_m.max(0.1))
    } else {
        (rate_limited, height_sd_m)
    };
    let return_value = s.distance_weight * credited_distance
        - (s.instability_weight * instability + collision + s.slippage_weight * slippage)
        - s.body_contact_weight * body_contact
        - s.limit_weight * at_limit
        - s.attitude_weight * attitude
        - s.rate_limit_weight * rate_limited
        - s.height_sd_weight * height_sd_m;

    EpisodeScore {
        distance_m,
        velocity_m_s,
        instability,
        collision,
        slippage,
        body_contact,
        at_limit,
        attitude,
        rate_limited,
        height_sd_m,
        gait_shortfall: 0.0,
        cost_of_transport,
        mean_power_w,
        return_value,
        termination,
    }
}

/// The gait term's shortfall of an episode: its gait report's, the most for a failed
/// episode (0 with no report).
pub fn gait_shortfall(termination: &Termination, gait: Option<&GaitReport>) -> f64 {
    if termination.is_failure() {
        MAX_SHORTFALL
    } else {
        gait.map_or(0.0, |g| g.shortfall)
    }
}

/// Scores an episode and reports its gait: [`score`] with the gait term, which needs the
/// gait report. What every simulation's episode uses.
pub fn score_episode(
    trace: &EpisodeTrace,
    s: &RewardSettings,
    termination: Termination,
    layout: &GaitLayout,
    criteria: &GaitCriteria,
) -> (EpisodeScore, GaitReport) {
    let mut sc = score(trace, s, termination);
    let gait = crate::gait::report(trace, layout, criteria);
    sc.gait_shortfall = gait_shortfall(&sc.termination, Some(&gait));
    sc.return_value -= s.gait_weight * sc.gait_shortfall;
    (sc, gait)
}

/// Smallest distance (m) between two segments `[p0, p1]` and `[q0, q1]`, e.g. two leg
/// segments' axes (subtract their radii for the surface distance).
pub fn segment_distance(p0: [f64; 3], p1: [f64; 3], q0: [f64; 3], q1: [f64; 3]) -> f64 {
    use nalgebra::Vector3;
    let (p0, p1, q0, q1) = (
        Vector3::from(p0),
        Vector3::from(p1),
        Vector3::from(q0),
        Vector3::from(q1),
    );
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    const EPS: f64 = 1e-12;
    let (s, t) = if a <= EPS && e <= EPS {
        (0.0, 0.0)
    } else if a <= EPS {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= EPS {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > EPS {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p0 + d1 * s) - (q0 + d2 * t)).norm()
}

#[cfg(test)]
mod tests {
    use super::*;

    const TICK_S: f64 = 1.0 / 60.0;

    /// A 5-s, 60 Hz trace of a body moving at `v` m/s with two feet.
    fn walking_trace(v: f64, slip_every: usize, leg_distance_m: f64) -> EpisodeTrace {
        let mut t = EpisodeTrace::new(2, TICK_S, 2.0, 300);
        for i in 0..300 {
            let x = v * i as f64 * TICK_S;
            let slipping = slip_every > 0 && i % slip_every == 0;
            let foot_v = if slipping {
                [0.1, 0.0, 0.0]
            } else {
                [0.0, 0.001, 0.0]
            };
            t.push(&TickRecord {
                body_position_m: [x, 0.0, 0.1],
                body_rpy_rad: [0.0, 0.0, 0.0],
                foot_in_contact: &[true, false],
                foot_velocity_m_s: &[foot_v, [1.0, 0.0, 0.0]],
                min_leg_distance_m: leg_distance_m,
                legs_touching: false,
                joint_torque_nm: &[1.0, -2.0],
                joint_velocity_rad_s: &[0.5, 0.5],
                body_ground_contact: false,
                joint_at_limit: &[],
                joint_rate_limited: &[],
            });
        }
        t
    }

    #[test]
    fn straight_walk_scores_distance_and_cot() {
        let s = RewardSettings::default();
        let score = score(&walking_trace(0.1, 0, 1.0), &s, Termination::Completed);
        // 299 ticks of motion: the first and last samples are 299/60 s apart.
        let d = 0.1 * 299.0 / 60.0;
        assert!((score.distance_m - d).abs() < 1e-12, "{}", score.distance_m);
        assert!(score.instability < 1e-20, "{}", score.instability);
        assert!(
            score.collision < 1e-30,
            "legs 1 m apart: {}",
            score.collision
        );
        assert_eq!(
            score.slippage, 0.0,
            "the airborne foot at 1 m/s must not count"
        );
        // P = |1*0.5| + |-2*0.5| = 1.5 W, v = d / 5 s.
        let cot = 1.5 / (2.0 * 9.82 * (d / 5.0));
        assert!((score.cost_of_transport.unwrap() - cot).abs() < 1e-9);
        assert!((score.return_value - 3.0 * d).abs() < 1e-12);
    }

    #[test]
    fn slippage_is_the_fraction_of_contact_time_slipping() {
        let s = RewardSettings::default();
        let score = score(&walking_trace(0.1, 4, 1.0), &s, Termination::Completed);
        assert!((score.slippage - 0.25).abs() < 1e-12, "{}", score.slippage);
    }

    #[test]
    fn collision_is_one_at_and_below_max_dist_and_vanishes_beyond() {
        let s = RewardSettings::default();
        let at = |d| score(&walking_trace(0.0, 0, d), &s, Termination::Completed).collision;
        assert_eq!(at(s.collision_max_dist_m), 1.0);
        assert_eq!(at(0.0), 1.0);
        assert!((at(1.26 * s.collision_max_dist_m) - 1.26f64.powf(-20.0)).abs() < 1e-12);
        assert!(at(2.0 * s.collision_max_dist_m) < 1e-6);
        // No leg within reach (MuJoCo's replay past its measuring margin): none; NaN: all.
        assert_eq!(at(f64::INFINITY), 0.0);
        assert_eq!(at(f64::NAN), 1.0);
    }

    #[test]
    fn instability_is_thresholded_at_one_and_a_half() {
        let s = RewardSettings::default();
        let mut t = EpisodeTrace::new(0, TICK_S, 1.0, 10);
        for i in 0..10 {
            t.push(&TickRecord {
                body_position_m: [0.0, 0.0, if i % 2 == 0 { 0.0 } else { 0.2 }],
                body_rpy_rad: [0.1, -0.2, 0.3],
                foot_in_contact: &[],
                foot_velocity_m_s: &[],
                min_leg_distance_m: 1.0,
                legs_touching: false,
                joint_torque_nm: &[],
                joint_velocity_rad_s: &[],
                body_ground_contact: true,
                joint_at_limit: &[],
                joint_rate_limited: &[],
            });
        }
        let sc = score(&t, &s, Termination::Completed);
        // var(z) = 0.01, |roll| + |pitch| + |yaw| = 0.6
        assert!((sc.instability - 0.61).abs() < 1e-12, "{}", sc.instability);
        assert_eq!(sc.body_contact, 1.0);
        for r in &mut t.body_rpy_rad {
            r[2] = 3.0;
        }
        assert_eq!(score(&t, &s, Termination::Completed).instability, 1.5);
    }

    #[test]
    fn limit_and_attitude_terms_count_what_they_say() {
        let s = RewardSettings {
            limit_weight: 2.0,
            attitude_weight: 3.0,
            ..RewardSettings::default()
        };
        let mut t = EpisodeTrace::new(0, TICK_S, 1.0, 4);
        // joint 1 is a held (broken) joint: its flags do not count.
        t.set_joints(&[true, false]);
        for i in 0..4 {
            t.push(&TickRecord {
                body_position_m: [0.0, 0.0, 0.1],
                body_rpy_rad: [if i % 2 == 0 { 0.2 } else { -0.2 }, 0.1, 0.0],
                foot_in_contact: &[],
                foot_velocity_m_s: &[],
                min_leg_distance_m: 1.0,
                legs_touching: false,
                joint_torque_nm: &[],
                joint_velocity_rad_s: &[],
                body_ground_contact: false,
                joint_at_limit: &[i == 0, true],
                joint_rate_limited: &[false, false],
            });
        }
        let sc = score(&t, &s, Termination::Completed);
        assert_eq!(sc.at_limit, 0.25);
        assert!((sc.attitude - 0.3).abs() < 1e-12, "{}", sc.attitude);
        // |mean roll| is 0: the paper's instability does not see the rocking.
        assert!((sc.instability - 0.1).abs() < 1e-12, "{}", sc.instability);
        let expected = -(sc.instability + sc.collision + sc.slippage) - 2.0 * 0.25 - 3.0 * 0.3;
        assert!((sc.return_value - expected).abs() < 1e-12);
    }

    #[test]
    fn failed_episode_has_finite_worst_penalties() {
        let s = RewardSettings::default();
        let mut t = walking_trace(0.3, 0, 1.0);
        t.body_position_m[299][2] = f64::NAN;
        t.power_w[10] = f64::INFINITY;
        let sc = score(&t, &s, Termination::NonFinite { time_s: 4.9 });
        assert!(sc.return_value.is_finite());
        assert_eq!(sc.return_value, -(1.5 + 1.0 + 1.0));
        let ok = score(&walking_trace(0.0, 0, 1.0), &s, Termination::Completed);
        assert!(ok.return_value > sc.return_value);
    }

    #[test]
    fn the_gait_term_is_the_gait_reports_shortfall() {
        let s = RewardSettings {
            gait_weight: 2.0,
            ..RewardSettings::default()
        };
        let layout = GaitLayout {
            legs: Vec::new(),
            period_s: 1.0,
        };
        let criteria = GaitCriteria::default();
        let t = walking_trace(0.1, 0, 1.0);
        let plain = score(&t, &s, Termination::Completed);
        assert_eq!(plain.gait_shortfall, 0.0);
        let (sc, gait) = score_episode(&t, &s, Termination::Completed, &layout, &criteria);
        // Foot 0 never lifts and foot 1 never touches down (duty 1 and 0: the whole duty
        // criterion), and no pair is declared; all else holds.
        assert!(!gait.real_gait);
        assert_eq!(gait.shortfall, 1.0, "{:?}", gait.failures);
        assert_eq!(sc.gait_shortfall, 1.0);
        assert!((sc.return_value - (plain.return_value - 2.0)).abs() < 1e-12);
        let failed = Termination::Flipped { time_s: 1.0 };
        let (sc, _) = score_episode(&t, &s, failed, &layout, &criteria);
        assert_eq!(sc.gait_shortfall, MAX_SHORTFALL);
        let bad = RewardSettings {
            gait_weight: -1.0,
            ..RewardSettings::default()
        };
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("reward.gait_weight"), "{e}");
    }

    #[test]
    fn segment_distance_cases() {
        // parallel, 1 m apart
        let d = segment_distance([0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [1., 1., 0.]);
        assert!((d - 1.0).abs() < 1e-12);
        // crossing at distance 0.5 in z
        let d = segment_distance([-1., 0., 0.], [1., 0., 0.], [0., -1., 0.5], [0., 1., 0.5]);
        assert!((d - 0.5).abs() < 1e-12);
        // end points closest
        let d = segment_distance([0., 0., 0.], [1., 0., 0.], [2., 0., 0.], [3., 0., 0.]);
        assert!((d - 1.0).abs() < 1e-12);
        // degenerate point vs segment
        let d = segment_distance([0.5, 2., 0.], [0.5, 2., 0.], [0., 0., 0.], [1., 0., 0.]);
        assert!((d - 2.0).abs() < 1e-12);
    }
}

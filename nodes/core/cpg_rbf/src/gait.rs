//! The gait report of an episode, and the one verdict "real gait".
//!
//! Distance and return alone do not say that a policy walks: a body thrown forward onto its
//! belly, joints slammed between their limits, or a robot rolling from side to side can all
//! score well. The report measures what a gait is made of, from an [`EpisodeTrace`]:
//!
//! * body: fraction of ticks it touches the ground, its height (min, mean), the 95th
//!   percentile of |roll| and |pitch|;
//! * joints: fraction of joint-ticks whose target is at a limit of what the network can
//!   command ([`JointReach::at_limit`](crate::output::JointReach::at_limit)), and whose
//!   target the servo's speed limit cut;
//! * feet: duty factor per leg (fraction of ticks in contact), the phase offset between the
//!   two legs of every left/right pair measured from their contacts (the lag of one foot's
//!   stride component behind the other's, in CPG periods), the median horizontal foot
//!   speed in stance;
//! * forward speed.
//!
//! [`GaitCriteria`] turns it into a verdict; its defaults are the thresholds the README
//! states. Legs that are broken (held up) are left out of every leg and joint measure.

use std::cmp::Ordering::{Equal, Greater, Less};
use std::f64::consts::TAU;

use serde::{Deserialize, Serialize};

use crate::error::CoreError;
use crate::reward::EpisodeTrace;
use crate::robot::{LegPosition, RobotSpec, Side};

/// What the report needs to know about one leg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaitLeg {
    pub name: String,
    pub side: Side,
    pub position: LegPosition,
    /// False for a broken (held) leg: it is left out of the report.
    pub counted: bool,
}

/// The legs of a robot as the gait report sees them, and the CPG period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaitLayout {
    pub legs: Vec<GaitLeg>,
    /// One CPG period, s (the stride period of a CPG-driven gait).
    pub period_s: f64,
}

impl GaitLayout {
    /// The layout of `spec` (broken legs not counted) with CPG period `period_s`.
    pub fn of(spec: &RobotSpec, period_s: f64) -> GaitLayout {
        GaitLayout {
            legs: spec
                .legs
                .iter()
                .map(|l| GaitLeg {
                    name: l.name.clone(),
                    side: l.side,
                    position: l.position,
                    counted: !l.is_broken(),
                })
                .collect(),
            period_s,
        }
    }

    /// Left/right pairs of counted legs at the same position, front to hind.
    pub fn pairs(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for pos in [LegPosition::Front, LegPosition::Middle, LegPosition::Hind] {
            let find = |side| {
                self.legs
                    .iter()
                    .position(|l| l.counted && l.side == side && l.position == pos)
            };
            if let (Some(l), Some(r)) = (find(Side::Left), find(Side::Right)) {
                out.push((l, r));
            }
        }
        out
    }
}

/// Thresholds of the "real gait" verdict. Defaults: see each field (and the README).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GaitCriteria {
    /// The body is off the ground in at least this fraction of ticks (0.95).
    pub min_body_off_ground: f64,
    /// 95th percentile of |roll| and of |pitch| at most this, rad (0.25).
    pub max_tilt_p95_rad: f64,
    /// At most this fraction of joint-ticks with the target at a limit (0.05).
    pub max_at_limit: f64,
    /// At most this fraction of joint-ticks whose target the servo's speed limit cut
    /// (0.2): smooth targets that the servo follows, not speed-limited triangle waves.
    pub max_rate_limited: f64,
    /// Every counted leg's duty factor in this range (0.35..0.85).
    pub duty_factor_range: [f64; 2],
    /// Every left/right pair's touchdowns this far apart, CPG periods (0.5, what tripod and
    /// trot prescribe) ...
    pub pair_phase_offset: f64,
    /// ... within this tolerance, periods (0.15).
    pub pair_phase_tolerance: f64,
    /// Mean forward speed at least this, m/s (0.05: 0.25 m in a 5-s episode).
    pub min_speed_m_s: f64,
    /// Steady progress: the body never falls back more than this behind the farthest
    /// point it had reached, m (0.05). A walk's body sways forward and back within its
    /// steps by millimetres to a few centimetres; one that lurches forward and slides back
    /// (pass 6's Laikago RBF policies, 0.06-0.26 m) is no walk, whatever its mean speed.
    pub max_backslide_m: f64,
    /// ... counted from this long after the episode's start, s (0.5): the first steps
    /// from the standing pose may rock the body back (Alpha's CPG-only gait, 0.05 m).
    pub backslide_startup_s: f64,
    /// Two legs touch each other in at most this fraction of ticks (0.01, 3 ticks of a 5-s
    /// episode: a graze). A gait whose legs knock together each stride (pass 7's Laikago
    /// indirect policy: a front and a hind leg of a side touch in 30-35 % of ticks, in
    /// rapier and in MuJoCo) would hurt a real robot, whatever the collision term charged.
    pub max_legs_touching: f64,
}

impl Default for GaitCriteria {
    fn default() -> Self {
        GaitCriteria {
            min_body_off_ground: 0.95,
            max_tilt_p95_rad: 0.25,
            max_at_limit: 0.05,
            max_rate_limited: 0.2,
            duty_factor_range: [0.35, 0.85],
            pair_phase_offset: 0.5,
            pair_phase_tolerance: 0.15,
            min_speed_m_s: 0.05,
            max_backslide_m: 0.05,
            backslide_startup_s: 0.5,
            max_legs_touching: 0.01,
        }
    }
}

impl GaitCriteria {
    pub fn validate(&self) -> Result<(), CoreError> {
        let bad = |field: &str, reason: String| CoreError::InvalidSetting {
            field: format!("gait_criteria.{field}"),
            reason,
        };
        let fraction = |field: &str, v: f64| {
            if v.is_finite() && (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(bad(field, format!("{v} must be in [0, 1]")))
            }
        };
        fraction("min_body_off_ground", self.min_body_off_ground)?;
        fraction("max_at_limit", self.max_at_limit)?;
        fraction("max_rate_limited", self.max_rate_limited)?;
        fraction("max_legs_touching", self.max_legs_touching)?;
        fraction("pair_phase_offset", self.pair_phase_offset)?;
        fraction("pair_phase_tolerance", self.pair_phase_tolerance)?;
        let [lo, hi] = self.duty_factor_range;
        if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi && hi <= 1.0) {
            return Err(bad(
                "duty_factor_range",
                format!("[{lo}, {hi}] must satisfy 0 <= lower <= upper <= 1"),
            ));
        }
        if !(self.max_tilt_p95_rad.is_finite() && self.max_tilt_p95_rad > 0.0) {
            return Err(bad(
                "max_tilt_p95_rad",
                format!("{} must be > 0", self.max_tilt_p95_rad),
            ));
        }
        if !(self.max_backslide_m.is_finite() && self.max_backslide_m > 0.0) {
            return Err(bad(
                "max_backslide_m",
                format!("{} must be > 0", self.max_backslide_m),
            ));
        }
        if !(self.backslide_startup_s.is_finite() && self.backslide_startup_s >= 0.0) {
            return Err(bad(
                "backslide_startup_s",
                format!("{} must be >= 0", self.backslide_startup_s),
            ));
        }
        if !self.min_speed_m_s.is_finite() {
            return Err(bad(
                "min_speed_m_s",
                format!("{} must be finite", self.min_speed_m_s),
            ));
        }
        Ok(())
    }
}

/// One leg's duty factor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LegDuty {
    pub leg: String,
    /// Fraction of ticks the foot touches the ground.
    pub duty_factor: f64,
    /// Touchdowns counted (contact onsets after the episode start).
    pub touchdowns: usize,
}

/// The phase offset of a left/right pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairPhase {
    pub left: String,
    pub right: String,
    /// How far the right foot's stance lags the left's, periods in [0, 1) (the phase
    /// difference of their contact signals' components at the stride frequency); `None`
    /// when a leg never touched down during the episode or has no rhythm.
    pub offset_periods: Option<f64>,
}

/// Everything the report measured, and the verdict.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaitReport {
    /// Fraction of ticks the body touched the ground.
    pub body_ground_contact: f64,
    pub body_height_min_m: f64,
    pub body_height_mean_m: f64,
    pub roll_p95_rad: f64,
    pub pitch_p95_rad: f64,
    /// Fraction of (counted) joint-ticks whose target is at a limit of its reach.
    pub at_limit: f64,
    /// Fraction of (counted) joint-ticks whose target the servo speed limit cut.
    pub rate_limited: f64,
    /// Per counted leg.
    pub duty_factors: Vec<LegDuty>,
    /// Per left/right pair of counted legs, front to hind.
    pub pair_phases: Vec<PairPhase>,
    /// Median horizontal speed of the feet in contact, m/s (`None`: no contact at all).
    pub stance_foot_speed_median_m_s: Option<f64>,
    /// Mean forward speed, m/s.
    pub speed_m_s: f64,
    /// The largest distance the body fell back behind the farthest forward point it had
    /// reached after the start-up ([`GaitCriteria::backslide_startup_s`]), m: 0 for a body
    /// that never moved backwards, millimetres to centimetres for a walk whose body sways
    /// within its steps, the length of the slide for one that lurches and slides back.
    #[serde(default)]
    pub max_backslide_m: f64,
    /// Fraction of ticks in which two different legs touch each other.
    #[serde(default)]
    pub legs_touching: f64,
    /// The body's heading at the end minus at the start, rad (+ to the left, unwrapped):
    /// measured, not judged (the verdict asks for no heading).
    #[serde(default)]
    pub heading_change_rad: f64,
    /// The body's sideways displacement over the episode, m (+ to the left): measured, not
    /// judged.
    #[serde(default)]
    pub sideways_m: f64,
    /// True when every criterion holds.
    pub real_gait: bool,
    /// The criteria that failed, each with its measured value (empty for a real gait).
    pub failures: Vec<String>,
    /// How far the gait is from the verdict: the sum over the criteria of each one's
    /// distance past its threshold as a share of the threshold (capped at 1; the legs'
    /// duty factors and the pairs' phase offsets count as one criterion each, their mean),
    /// from 0 for a real gait to [`MAX_SHORTFALL`]. What the reward's gait term pays
    /// ([`RewardSettings::gait_weight`](crate::reward::RewardSettings::gait_weight)).
    #[serde(default)]
    pub shortfall: f64,
}

/// The largest [`GaitReport::shortfall`]: ten criteria (body off the ground, roll,
/// pitch, at a limit, rate-limited, duty factors, phase offsets, speed, backslide, legs
/// touching), each at most 1.
pub const MAX_SHORTFALL: f64 = 10.0;

/// The words that name each criterion in a [`GaitReport::failures`] message, for
/// grouping failures by criterion ("never touched down" is the phase criterion's message
/// for a pair without a phase).
pub const CRITERION_WORDS: [&str; 11] = [
    "body off the ground",
    "roll",
    "pitch",
    "at a limit",
    "rate-limited",
    "duty factor",
    "phase offset",
    "never touched down",
    "speed",
    "slid back",
    "legs touch",
];

/// The criterion a failure message is about (one of [`CRITERION_WORDS`]).
pub fn criterion_of(failure: &str) -> Option<&'static str> {
    CRITERION_WORDS
        .iter()
        .copied()
        .find(|w| failure.contains(w))
}

/// Contact intervals of one foot, `[start, end)` in ticks, with gaps of at most
/// `MAX_GAP_TICKS` closed and intervals shorter than `MIN_CONTACT_TICKS` dropped (a foot
/// grazing the ground in swing, or a bounce at touchdown, is not a step).
fn contact_intervals(contact: impl Iterator<Item = bool>) -> Vec<(usize, usize)> {
    const MAX_GAP_TICKS: usize = 3;
    const MIN_CONTACT_TICKS: usize = 3;
    let mut raw: Vec<(usize, usize)> = Vec::new();
    let mut start = None;
    let mut n = 0;
    for (i, c) in contact.enumerate() {
        match (c, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                raw.push((s, i));
                start = None;
            }
            _ => {}
        }
        n = i + 1;
    }
    if let Some(s) = start {
        raw.push((s, n));
    }
    let mut merged: Vec<(usize, usize)> = Vec::new();
    for (s, e) in raw {
        match merged.last_mut() {
            Some(last) if s - last.1 <= MAX_GAP_TICKS => last.1 = e,
            _ => merged.push((s, e)),
        }
    }
    merged.retain(|(s, e)| e - s >= MIN_CONTACT_TICKS);
    merged
}

/// Touchdown ticks: starts of contact intervals, except one at the episode's first tick
/// (the feet start on the ground).
fn touchdowns(intervals: &[(usize, usize)]) -> Vec<usize> {
    intervals
        .iter()
        .map(|&(s, _)| s)
        .filter(|&s| s > 0)
        .collect()
}

/// The phase (rad) and amplitude of a contact signal's component at the stride frequency:
/// `sum_t (c_t - mean c) e^(-i 2 pi t / period)`, normalised by the ticks. For a foot that
/// steps once per period this is the phase of the middle of its stance; it uses every tick,
/// so a blip or an early touchdown shifts it a little, not by a whole stance.
fn stride_phase(contact: &[bool], period_ticks: f64) -> (f64, f64) {
    let n = contact.len().max(1) as f64;
    let mean = contact.iter().filter(|&&c| c).count() as f64 / n;
    let (mut re, mut im) = (0.0, 0.0);
    for (t, &c) in contact.iter().enumerate() {
        let v = f64::from(u8::from(c)) - mean;
        let angle = TAU * t as f64 / period_ticks;
        re += v * angle.cos();
        im -= v * angle.sin();
    }
    (im.atan2(re), re.hypot(im) / n)
}

/// A contact signal's stride component below this amplitude is no rhythm (a square wave
/// of duty 0.5 has 1/pi = 0.32).
const MIN_STRIDE_AMPLITUDE: f64 = 0.05;

/// How far the right foot's stride lags the left's, periods in [0, 1): the difference of
/// their stride phases (see [`stride_phase`]); `None` when a foot has no rhythm or never
/// touched down.
fn phase_offset(
    left: &[bool],
    right: &[bool],
    touchdowns: (usize, usize),
    period_ticks: f64,
) -> Option<f64> {
    if touchdowns.0 == 0 || touchdowns.1 == 0 || period_ticks.partial_cmp(&0.0) != Some(Greater) {
        return None;
    }
    let (pl, al) = stride_phase(left, period_ticks);
    let (pr, ar) = stride_phase(right, period_ticks);
    if al < MIN_STRIDE_AMPLITUDE || ar < MIN_STRIDE_AMPLITUDE {
        return None;
    }
    // A later stance has a more negative phase (e^(-i w t)).
    Some(((pl - pr) / TAU).rem_euclid(1.0))
}

/// The p-th quantile (0..1) of `values` (nearest rank), 0 for none.
fn quantile(mut values: Vec<f64>, p: f64) -> f64 {
    values.retain(|v| !v.is_nan());
    if values.is_empty() {
        return 0.0;
    }
    values.sort_by(f64::total_cmp);
    let rank = ((p * values.len() as f64).ceil() as usize).clamp(1, values.len());
    values[rank - 1]
}

/// The largest fall of `x` below its running maximum (0 for a sequence that never
/// decreases); non-finite samples are skipped.
fn max_backslide(x: impl Iterator<Item = f64>) -> f64 {
    let mut farthest = f64::NEG_INFINITY;
    let mut worst: f64 = 0.0;
    for v in x.filter(|v| v.is_finite()) {
        farthest = farthest.max(v);
        worst = worst.max(farthest - v);
    }
    worst
}

/// The yaw at the end minus the yaw at the start of `yaw_rad`, unwrapped (each step taken
/// the short way round), rad; 0 for fewer than two finite samples.
fn heading_change(yaw_rad: impl Iterator<Item = f64>) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut last: Option<f64> = None;
    let mut turned = 0.0;
    for y in yaw_rad.filter(|y| y.is_finite()) {
        if let Some(prev) = last {
            turned += (y - prev + PI).rem_euclid(TAU) - PI;
        }
        last = Some(y);
    }
    turned
}

/// Distance between two phases on the unit circle of periods, in [0, 0.5].
pub fn phase_distance(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(1.0);
    d.min(1.0 - d)
}

/// Measures an episode and judges it. `layout` names the trace's feet (same order).
pub fn report(trace: &EpisodeTrace, layout: &GaitLayout, criteria: &GaitCriteria) -> GaitReport {
    let n = trace.num_ticks();
    let nf = trace.num_feet;
    let frac = |count: usize, of: usize| {
        if of == 0 {
            0.0
        } else {
            count as f64 / of as f64
        }
    };
    let body_ground_contact = frac(trace.body_ground_contact.iter().filter(|&&c| c).count(), n);
    let heights = trace.body_position_m.iter().map(|p| p[2]);
    let body_height_min_m = heights.clone().fold(f64::INFINITY, f64::min);
    let body_height_mean_m = if n == 0 {
        0.0
    } else {
        heights.sum::<f64>() / n as f64
    };
    let roll_p95_rad = quantile(
        trace.body_rpy_rad.iter().map(|r| r[0].abs()).collect(),
        0.95,
    );
    let pitch_p95_rad = quantile(
        trace.body_rpy_rad.iter().map(|r| r[1].abs()).collect(),
        0.95,
    );

    let counted_joints = trace.joint_counted.iter().filter(|&&c| c).count();
    let nj = trace.joint_counted.len();
    let count_flags = |flags: &[bool]| {
        flags
            .iter()
            .enumerate()
            .filter(|&(i, &f)| f && nj > 0 && trace.joint_counted[i % nj])
            .count()
    };
    let at_limit = frac(count_flags(&trace.joint_at_limit), n * counted_joints);
    let rate_limited = frac(count_flags(&trace.joint_rate_limited), n * counted_joints);

    let counted_leg = |l: usize| layout.legs.get(l).is_none_or(|g| g.counted);
    let name = |l: usize| {
        layout
            .legs
            .get(l)
            .map_or_else(|| format!("foot{l}"), |g| g.name.clone())
    };
    let foot = |l: usize| (0..n).map(move |t| trace.foot_in_contact[t * nf + l]);
    let mut duty_factors = Vec::new();
    let mut touch: Vec<Vec<usize>> = vec![Vec::new(); nf];
    for (l, td) in touch.iter_mut().enumerate() {
        *td = touchdowns(&contact_intervals(foot(l)));
        if counted_leg(l) {
            duty_factors.push(LegDuty {
                leg: name(l),
                duty_factor: frac(foot(l).filter(|&c| c).count(), n),
                touchdowns: td.len(),
            });
        }
    }
    let period_ticks = layout.period_s / trace.tick_s;
    let pair_phases: Vec<PairPhase> = layout
        .pairs()
        .into_iter()
        .filter(|&(l, r)| l < nf && r < nf)
        .map(|(l, r)| {
            let (cl, cr): (Vec<bool>, Vec<bool>) = (foot(l).collect(), foot(r).collect());
            PairPhase {
                left: name(l),
                right: name(r),
                offset_periods: phase_offset(
                    &cl,
                    &cr,
                    (touch[l].len(), touch[r].len()),
                    period_ticks,
                ),
            }
        })
        .collect();
    let mut stance_speeds = Vec::new();
    for t in 0..n {
        for l in (0..nf).filter(|&l| counted_leg(l)) {
            if trace.foot_in_contact[t * nf + l] {
                stance_speeds.push(trace.foot_speed_xy_m_s[t * nf + l]);
            }
        }
    }
    let stance_foot_speed_median_m_s =
        (!stance_speeds.is_empty()).then(|| quantile(stance_speeds, 0.5));
    let duration_s = n as f64 * trace.tick_s;
    let speed_m_s = if n >= 2 && duration_s > 0.0 {
        let d = trace.body_position_m[n - 1][0] - trace.body_position_m[0][0];
        if d.is_finite() { d / duration_s } else { 0.0 }
    } else {
        0.0
    };

    let startup_ticks = if trace.tick_s > 0.0 && criteria.backslide_startup_s.is_finite() {
        (criteria.backslide_startup_s / trace.tick_s)
            .round()
            .max(0.0) as usize
    } else {
        0
    };
    let max_backslide_m = max_backslide(
        trace
            .body_position_m
            .iter()
            .skip(startup_ticks)
            .map(|p| p[0]),
    );

    // Every criterion as (its failure, how far it is from holding): a hinge at the
    // threshold, scaled so that 1 is far outside (and NaN counts as 1). The verdict and
    // the shortfall come from the same checks, so a policy is a real gait exactly when
    // its shortfall is 0.
    let mut checks: Vec<(Option<String>, f64)> = Vec::new();
    let hinge = |excess: f64, scale: f64| {
        if excess.is_nan() {
            1.0
        } else if excess <= 0.0 {
            0.0
        } else if scale > 0.0 {
            (excess / scale).min(1.0)
        } else {
            1.0
        }
    };
    let c = criteria;
    let off = 1.0 - body_ground_contact;
    checks.push((
        (off < c.min_body_off_ground).then(|| {
            format!(
                "body off the ground {:.0} % of ticks (< {:.0} %)",
                100.0 * off,
                100.0 * c.min_body_off_ground
            )
        }),
        hinge(c.min_body_off_ground - off, c.min_body_off_ground),
    ));
    for (what, v) in [("roll", roll_p95_rad), ("pitch", pitch_p95_rad)] {
        // NaN fails too.
        let fails = !matches!(v.partial_cmp(&c.max_tilt_p95_rad), Some(Less | Equal));
        checks.push((
            fails.then(|| format!("p95 |{what}| {v:.2} rad (> {:.2})", c.max_tilt_p95_rad)),
            hinge(v - c.max_tilt_p95_rad, c.max_tilt_p95_rad),
        ));
    }
    for (what, v, max) in [
        ("at a limit", at_limit, c.max_at_limit),
        ("rate-limited", rate_limited, c.max_rate_limited),
    ] {
        checks.push((
            (v > max).then(|| {
                format!(
                    "{:.1} % of joint-ticks {what} (> {:.0} %)",
                    100.0 * v,
                    100.0 * max
                )
            }),
            hinge(v - max, max),
        ));
    }
    // The legs' and the pairs' shortfalls are means: each criterion weighs 1 however
    // many legs the robot has.
    let [dlo, dhi] = c.duty_factor_range;
    let legs = duty_factors.len().max(1) as f64;
    for d in &duty_factors {
        let v = d.duty_factor;
        checks.push((
            (!(dlo..=dhi).contains(&v))
                .then(|| format!("{} duty factor {v:.2} (not in {dlo:.2}..{dhi:.2})", d.leg)),
            hinge(dlo - v, dlo).max(hinge(v - dhi, 1.0 - dhi)) / legs,
        ));
    }
    let pairs = pair_phases.len().max(1) as f64;
    for p in &pair_phases {
        checks.push(match p.offset_periods {
            None => (
                Some(format!("{}/{}: a leg never touched down", p.left, p.right)),
                1.0 / pairs,
            ),
            Some(o) => {
                let off_by = phase_distance(o, c.pair_phase_offset) - c.pair_phase_tolerance;
                (
                    (off_by > 0.0).then(|| {
                        format!(
                            "{}/{} phase offset {o:.2} periods (not {:.2} +- {:.2})",
                            p.left, p.right, c.pair_phase_offset, c.pair_phase_tolerance
                        )
                    }),
                    hinge(off_by, 0.5 - c.pair_phase_tolerance) / pairs,
                )
            }
        });
    }
    // NaN fails too.
    let slow = !matches!(
        speed_m_s.partial_cmp(&c.min_speed_m_s),
        Some(Greater | Equal)
    );
    checks.push((
        slow.then(|| format!("speed {speed_m_s:.3} m/s (< {:.3})", c.min_speed_m_s)),
        hinge(c.min_speed_m_s - speed_m_s, c.min_speed_m_s.abs()),
    ));
    checks.push((
        (max_backslide_m > c.max_backslide_m).then(|| {
            format!(
                "body slid back {max_backslide_m:.3} m (> {:.3})",
                c.max_backslide_m
            )
        }),
        hinge(max_backslide_m - c.max_backslide_m, c.max_backslide_m),
    ));
    // A touch for a tick or two is a graze; full shortfall at 10 % of ticks past the bound.
    let legs_touching = frac(trace.legs_touching.iter().filter(|&&t| t).count(), n);
    checks.push((
        (legs_touching > c.max_legs_touching).then(|| {
            format!(
                "legs touch each other in {:.1} % of ticks (> {:.0} %)",
                100.0 * legs_touching,
                100.0 * c.max_legs_touching
            )
        }),
        hinge(legs_touching - c.max_legs_touching, 0.1),
    ));
    let shortfall = checks.iter().map(|(_, s)| s).sum();
    let failures: Vec<String> = checks.into_iter().filter_map(|(f, _)| f).collect();
    GaitReport {
        body_ground_contact,
        body_height_min_m: if body_height_min_m.is_finite() {
            body_height_min_m
        } else {
            0.0
        },
        body_height_mean_m,
        roll_p95_rad,
        pitch_p95_rad,
        at_limit,
        rate_limited,
        duty_factors,
        pair_phases,
        stance_foot_speed_median_m_s,
        speed_m_s,
        max_backslide_m,
        legs_touching,
        heading_change_rad: heading_change(trace.body_rpy_rad.iter().map(|r| r[2])),
        sideways_m: match (trace.body_position_m.first(), trace.body_position_m.last()) {
            (Some(a), Some(b)) if (b[1] - a[1]).is_finite() => b[1] - a[1],
            _ => 0.0,
        },
        real_gait: failures.is_empty(),
        failures,
        shortfall,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reward::TickRecord;

    const TICK_S: f64 = 1.0 / 60.0;

    fn layout(period_s: f64) -> GaitLayout {
        let leg = |name: &str, side, position| GaitLeg {
            name: name.into(),
            side,
            position,
            counted: true,
        };
        GaitLayout {
            legs: vec![
                leg("LF", Side::Left, LegPosition::Front),
                leg("RF", Side::Right, LegPosition::Front),
                leg("LH", Side::Left, LegPosition::Hind),
                leg("RH", Side::Right, LegPosition::Hind),
            ],
            period_s,
        }
    }

    /// A trace of `ticks` ticks in which foot `l` is in stance when the phase
    /// `(t / period + offsets[l]) mod 1` is below `duty`, walking at 0.1 m/s.
    fn synthetic(ticks: usize, period_ticks: f64, duty: f64, offsets: [f64; 4]) -> EpisodeTrace {
        let mut trace = EpisodeTrace::new(4, TICK_S, 10.0, ticks);
        trace.set_joints(&[true, true]);
        for t in 0..ticks {
            let contact: Vec<bool> = offsets
                .iter()
                .map(|o| (t as f64 / period_ticks - o).rem_euclid(1.0) < duty)
                .collect();
            trace.push(&TickRecord {
                body_position_m: [0.1 * t as f64 * TICK_S, 0.0, 0.3],
                body_rpy_rad: [0.05 * (t as f64 * 0.1).sin(), 0.0, 0.0],
                foot_in_contact: &contact,
                foot_velocity_m_s: &[[0.01, 0.0, 0.0]; 4],
                min_leg_distance_m: 1.0,
                legs_touching: false,
                joint_torque_nm: &[0.0, 0.0],
                joint_velocity_rad_s: &[0.0, 0.0],
                body_ground_contact: false,
                joint_at_limit: &[t % 50 == 0, false],
                joint_rate_limited: &[false, t % 10 == 0],
            });
        }
        trace
    }

    #[test]
    fn a_synthetic_trot_has_its_duty_factor_and_phase_offsets() {
        // 0.3 Hz at 60 Hz: 200 ticks per period, 800 ticks (4 periods), duty 0.6; the
        // right legs half a period behind the left ones (trot: LF with RH).
        let trace = synthetic(800, 200.0, 0.6, [0.0, 0.5, 0.5, 0.0]);
        let r = report(&trace, &layout(200.0 * TICK_S), &GaitCriteria::default());
        for d in &r.duty_factors {
            assert!((d.duty_factor - 0.6).abs() < 0.01, "{d:?}");
            assert!(
                d.touchdowns >= 3,
                "a touchdown per period after the first: {d:?}"
            );
        }
        assert_eq!(r.pair_phases.len(), 2);
        for p in &r.pair_phases {
            let o = p.offset_periods.unwrap();
            assert!(phase_distance(o, 0.5) < 0.01, "{p:?}");
        }
        assert!((r.at_limit - 16.0 / 1600.0).abs() < 1e-12, "{}", r.at_limit);
        assert!((r.rate_limited - 80.0 / 1600.0).abs() < 1e-12);
        assert!((r.roll_p95_rad - 0.05).abs() < 0.002, "{}", r.roll_p95_rad);
        assert_eq!(r.stance_foot_speed_median_m_s, Some(0.01));
        assert!(r.real_gait, "{:?}", r.failures);
    }

    #[test]
    fn the_backslide_is_the_largest_fall_behind_the_farthest_point_reached() {
        let trot = [0.0, 0.5, 0.5, 0.0];
        let mut t = synthetic(800, 200.0, 0.6, trot);
        let r = report(&t, &layout(200.0 * TICK_S), &GaitCriteria::default());
        assert_eq!(r.max_backslide_m, 0.0, "a steady walk never falls back");
        // Forward to 0.5 m by tick 400, back to 0.3 m by tick 500, forward again past
        // 0.5 m: the slide of 0.2 m counts, the later progress does not undo it.
        for (tick, p) in t.body_position_m.iter_mut().enumerate() {
            let x = tick as f64 / 800.0;
            p[0] = if tick <= 400 {
                x
            } else if tick <= 500 {
                0.5 - 0.2 * (tick - 400) as f64 / 100.0
            } else {
                0.3 + (tick - 500) as f64 / 200.0
            };
        }
        t.body_position_m[600][0] = f64::NAN;
        let r = report(&t, &layout(200.0 * TICK_S), &GaitCriteria::default());
        assert!(
            (r.max_backslide_m - 0.2).abs() < 1e-12,
            "{}",
            r.max_backslide_m
        );
        // Four times the 0.05-m bound: the whole criterion, and the only failure.
        assert!(!r.real_gait);
        assert_eq!(r.failures.len(), 1, "{:?}", r.failures);
        assert!(
            r.failures[0].contains("slid back 0.200 m"),
            "{:?}",
            r.failures
        );
        assert!((r.shortfall - 1.0).abs() < 1e-9, "{}", r.shortfall);

        // A rock back of 0.04 m in the start-up (the first 0.5 s, 30 ticks) is not
        // counted; the same one later is, and is within the bound.
        let rock = |from: usize| {
            let mut t = synthetic(800, 200.0, 0.6, trot);
            for p in &mut t.body_position_m[from..from + 20] {
                p[0] -= 0.04;
            }
            report(&t, &layout(200.0 * TICK_S), &GaitCriteria::default())
        };
        let early = rock(5);
        assert_eq!(early.max_backslide_m, 0.0);
        let late = rock(300);
        assert!((late.max_backslide_m - 0.04).abs() < 0.003, "{late:?}");
        assert!(early.real_gait && late.real_gait, "{:?}", late.failures);
    }

    #[test]
    fn the_shortfall_is_zero_exactly_for_a_real_gait_and_grows_past_each_threshold() {
        let criteria = GaitCriteria::default();
        let of = |duty: f64, offsets: [f64; 4]| {
            report(
                &synthetic(800, 200.0, duty, offsets),
                &layout(200.0 * TICK_S),
                &criteria,
            )
        };
        let trot = [0.0, 0.5, 0.5, 0.0];
        let real = of(0.6, trot);
        assert!(real.real_gait);
        assert_eq!(real.shortfall, 0.0);
        // Duty 0.9 on every leg (0.904 counted in whole ticks) is 0.054 past 0.85, 0.36
        // of the room above it.
        let r = of(0.9, trot);
        assert!(!r.real_gait);
        let d = r.duty_factors[0].duty_factor;
        assert!(
            (r.shortfall - (d - 0.85) / 0.15).abs() < 1e-9,
            "{} {r:?}",
            r.shortfall
        );
        // Duty 0.175 is half way from 0.35 down to 0.
        assert!((of(0.175, trot).shortfall - 0.5).abs() < 0.02);
        // A pace-like quarter period between left and right: 0.25 from 0.5, 0.1 past the
        // tolerance of 0.15, out of the 0.35 room up to 0.5.
        let pace = of(0.6, [0.0, 0.25, 0.0, 0.25]);
        assert!(!pace.real_gait);
        assert!(
            (pace.shortfall - 0.1 / 0.35).abs() < 0.03,
            "{}",
            pace.shortfall
        );
        // A foot that never lifts: duty 1 (1/4 of the duty criterion) and its pair has no
        // phase (1/2 of the phase criterion).
        let mut t = synthetic(800, 200.0, 0.6, trot);
        for tick in 0..800 {
            t.foot_in_contact[tick * 4 + 2] = true;
        }
        let r = report(&t, &layout(200.0 * TICK_S), &criteria);
        assert!(
            (r.shortfall - 0.75).abs() < 1e-9,
            "{} {:?}",
            r.shortfall,
            r.failures
        );
        // Twice the tilt bound is the whole tilt criterion; NaN too.
        let mut t = synthetic(800, 200.0, 0.6, trot);
        for r in &mut t.body_rpy_rad {
            r[1] = 0.6;
        }
        let r = report(&t, &layout(200.0 * TICK_S), &criteria);
        assert!(
            (r.shortfall - 1.0).abs() < 1e-9,
            "{} {:?}",
            r.shortfall,
            r.failures
        );
        t.body_rpy_rad[0][1] = f64::NAN;
        let r = report(&t, &layout(200.0 * TICK_S), &criteria);
        assert!(r.shortfall >= 1.0 && r.shortfall <= MAX_SHORTFALL);
    }

    #[test]
    fn heading_and_sideways_drift_are_measured_not_judged() {
        let mut t = synthetic(800, 200.0, 0.6, [0.0, 0.5, 0.5, 0.0]);
        // Turning left by 4 rad in all, through the -pi/pi seam, drifting 0.3 m left.
        for (k, (r, p)) in t
            .body_rpy_rad
            .iter_mut()
            .zip(t.body_position_m.iter_mut())
            .enumerate()
        {
            let a = 4.0 * k as f64 / 799.0;
            r[2] =
                (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
            p[1] = 0.3 * k as f64 / 799.0;
        }
        let r = report(&t, &layout(200.0 * TICK_S), &GaitCriteria::default());
        assert!(
            (r.heading_change_rad - 4.0).abs() < 1e-9,
            "{}",
            r.heading_change_rad
        );
        assert!((r.sideways_m - 0.3).abs() < 1e-12, "{}", r.sideways_m);
        assert!(r.real_gait, "{:?}", r.failures);
        assert_eq!(heading_change([].into_iter()), 0.0);
    }

    #[test]
    fn legs_that_knock_together_are_no_real_gait() {
        let criteria = GaitCriteria::default();
        let with_touches = |ticks: usize| {
            let mut t = synthetic(800, 200.0, 0.6, [0.0, 0.5, 0.5, 0.0]);
            // One touch every 800 / ticks ticks, spread over the episode as a stride's
            // knock would be.
            for k in 0..ticks {
                t.legs_touching[k * 800 / ticks] = true;
            }
            report(&t, &layout(200.0 * TICK_S), &criteria)
        };
        let clean = with_touches(0);
        assert!(clean.real_gait && clean.legs_touching == 0.0);
        // 8 of 800 ticks is 1 %: a graze, still a real gait.
        let graze = with_touches(8);
        assert!(graze.real_gait, "{:?}", graze.failures);
        assert_eq!(graze.shortfall, 0.0);
        // 10 % of ticks: 0.09 past the bound, 0.9 of the criterion's shortfall.
        let knock = with_touches(80);
        assert!(!knock.real_gait);
        assert!((knock.legs_touching - 0.1).abs() < 1e-12);
        assert_eq!(
            knock.failures,
            vec!["legs touch each other in 10.0 % of ticks (> 1 %)".to_string()]
        );
        assert_eq!(criterion_of(&knock.failures[0]), Some("legs touch"));
        assert!((knock.shortfall - 0.9).abs() < 1e-9, "{}", knock.shortfall);
        // Every tick: capped at 1.
        assert!((with_touches(800).shortfall - 1.0).abs() < 1e-9);
    }

    #[test]
    fn other_offsets_and_duties_are_measured_and_judged() {
        // Pace-like quarter offset, duty 0.9: both fail, with the numbers in the message.
        let trace = synthetic(800, 200.0, 0.9, [0.0, 0.25, 0.0, 0.25]);
        let r = report(&trace, &layout(200.0 * TICK_S), &GaitCriteria::default());
        for p in &r.pair_phases {
            assert!(
                phase_distance(p.offset_periods.unwrap(), 0.25) < 0.01,
                "{p:?}"
            );
        }
        assert!(!r.real_gait);
        assert!(
            r.failures.iter().any(|f| f.contains("duty factor 0.90")),
            "{:?}",
            r.failures
        );
        assert!(
            r.failures.iter().any(|f| f.contains("phase offset 0.25")),
            "{:?}",
            r.failures
        );
    }

    #[test]
    fn an_early_touchdown_or_a_blip_moves_the_phase_a_little() {
        //! Touchdown-based phases jumped by a whole stance when one foot touched down a few
        //! ticks early or grazed the ground in swing; 1.5 periods per episode, as at 0.3 Hz.
        let mut trace = synthetic(300, 200.0, 0.5, [0.0, 0.5, 0.5, 0.0]);
        for t in 0..300 {
            if (60..64).contains(&t) {
                trace.foot_in_contact[t * 4 + 1] = true; // RF blip in swing
            }
            if (190..200).contains(&t) {
                trace.foot_in_contact[t * 4] = true; // LF down 10 ticks early
            }
        }
        let r = report(&trace, &layout(200.0 * TICK_S), &GaitCriteria::default());
        for p in &r.pair_phases {
            let o = p.offset_periods.unwrap();
            assert!(phase_distance(o, 0.5) < 0.06, "{p:?}");
        }
    }

    #[test]
    fn a_foot_that_never_lifts_has_no_phase() {
        let trace = synthetic(600, 200.0, 1.0, [0.0; 4]);
        let r = report(&trace, &layout(200.0 * TICK_S), &GaitCriteria::default());
        assert!(r.pair_phases.iter().all(|p| p.offset_periods.is_none()));
        assert!(r.failures.iter().any(|f| f.contains("never touched down")));
    }

    #[test]
    fn short_gaps_and_blips_are_not_steps() {
        let mut c = vec![true; 100];
        c[40] = false; // 1-tick gap: same stance
        c[41] = false;
        for v in &mut c[60..90] {
            *v = false;
        }
        c[75] = true; // 1-tick blip in swing: not a touchdown
        let iv = contact_intervals(c.into_iter());
        assert_eq!(iv, vec![(0, 60), (90, 100)]);
        assert_eq!(touchdowns(&iv), vec![90]);
    }

    #[test]
    fn broken_legs_are_left_out() {
        let trace = synthetic(900, 200.0, 0.6, [0.0, 0.5, 0.5, 0.0]);
        let mut lay = layout(200.0 * TICK_S);
        lay.legs[1].counted = false; // RF held up
        let r = report(&trace, &lay, &GaitCriteria::default());
        assert_eq!(r.duty_factors.len(), 3);
        assert_eq!(r.pair_phases.len(), 1, "only LH/RH is a pair");
    }

    #[test]
    fn every_failure_message_names_its_criterion() {
        // Everything wrong at once: body on the floor, tilted, at the limits, rate-limited,
        // one foot never lifting, the others in phase, backwards and sliding, legs touching.
        let mut t = synthetic(800, 200.0, 0.6, [0.0, 0.0, 0.0, 0.0]);
        for tick in 0..800 {
            t.foot_in_contact[tick * 4 + 2] = true;
            t.body_ground_contact[tick] = true;
            t.legs_touching[tick] = true;
            t.body_rpy_rad[tick] = [0.5, 0.5, 0.0];
            t.body_position_m[tick][0] = -(tick as f64) / 800.0;
        }
        t.joint_at_limit.iter_mut().for_each(|f| *f = true);
        t.joint_rate_limited.iter_mut().for_each(|f| *f = true);
        let r = report(&t, &layout(200.0 * TICK_S), &GaitCriteria::default());
        let named: Vec<_> = r.failures.iter().map(|f| criterion_of(f)).collect();
        assert!(named.iter().all(Option::is_some), "{:?}", r.failures);
        for w in CRITERION_WORDS
            .iter()
            .filter(|&&w| w != "never touched down" && w != "phase offset")
        {
            assert!(
                named.contains(&Some(w)),
                "{w} missing from {:?}",
                r.failures
            );
        }
        assert!(r.shortfall > MAX_SHORTFALL - 1.0 && r.shortfall <= MAX_SHORTFALL);
    }

    #[test]
    fn criteria_are_checked_by_name() {
        let c = GaitCriteria {
            duty_factor_range: [0.9, 0.2],
            ..GaitCriteria::default()
        };
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("gait_criteria.duty_factor_range"), "{e}");
        for (c, field) in [
            (
                GaitCriteria {
                    max_backslide_m: 0.0,
                    ..GaitCriteria::default()
                },
                "max_backslide_m",
            ),
            (
                GaitCriteria {
                    backslide_startup_s: f64::NAN,
                    ..GaitCriteria::default()
                },
                "backslide_startup_s",
            ),
        ] {
            let e = c.validate().unwrap_err().to_string();
            assert!(e.contains(&format!("gait_criteria.{field}")), "{e}");
        }
    }
}

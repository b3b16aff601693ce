//! The report of a run, computed from its bag alone (not from anything the demo saw live):
//! the moments of the break, the detection, the swaps, the repair and the clearing of the
//! fault; distance and body height per phase; each leg's joint targets against measured
//! angles around every swap, with the largest step between ticks against the servo's
//! speed x dt; the policies used with their training returns; per-topic counts, rates and
//! bytes. Written as `report.md`, `report.json` and PNG + SVG figures.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use bag_recorder::{Bag, BagError};
use cpg_rbf_msgs::{
    builtin_interfaces::Time,
    diagnostic_msgs::DiagnosticArray,
    msg::{ControllerState, LegFaults, Policy},
    nav_msgs::Odometry,
    rosgraph_msgs::Clock,
    sensor_msgs::JointState,
    trajectory_msgs::JointTrajectory,
};
use cpg_rbf_plots::{Figure, PALETTE, Panel, Series};
use serde::Serialize;

/// Topics the report reads.
pub mod topics {
    /// Body pose.
    pub const ODOM: &str = "/odom";
    /// Measured joint angles.
    pub const JOINT_STATES: &str = "/joint_states";
    /// Joint targets.
    pub const JOINT_TRAJECTORY: &str = "/joint_trajectory";
    /// Policies published by policy_manager.
    pub const ACTIVE_POLICY: &str = "/active_policy";
    /// Broken legs.
    pub const LEG_FAULTS: &str = "/leg_faults";
    /// The bridge's `broken_legs` (the simulated breakage) and others.
    pub const DIAGNOSTICS: &str = "/diagnostics";
    /// The policy each controller tick ran.
    pub const CONTROLLER_STATE: &str = "/cpg_rbf_controller/state";
    /// Sim time.
    pub const CLOCK: &str = "/clock";
}

/// Smallest forward speed, m/s, that counts as "keeps walking" (the shipped MORF-D policy
/// walks 0.07 m/s in its 5-s episodes; standing still or drifting stays far below).
pub const MIN_WALK_SPEED_M_S: f64 = 0.03;

/// Errors of the report.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// The bag cannot be read.
    #[error(transparent)]
    Bag(#[from] BagError),
    /// A topic the report needs is not in the bag.
    #[error("the bag has no {topic} messages: the report needs {why}")]
    Missing {
        /// The topic.
        topic: &'static str,
        /// What it is needed for.
        why: &'static str,
    },
    /// The robot of the policies cannot be loaded.
    #[error("robot {name}: {reason}")]
    Robot {
        /// Robot name.
        name: String,
        /// Why.
        reason: String,
    },
    /// A figure could not be drawn.
    #[error("figure: {0}")]
    Plot(#[from] cpg_rbf_plots::PlotError),
    /// A report file could not be written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// Tilt of the body, degrees: the angle between its z axis and the world's (0 upright, 180
/// on its back), from the orientation quaternion's x and y (unit quaternion).
pub fn tilt_deg(qx: f64, qy: f64) -> f64 {
    (1.0 - 2.0 * (qx * qx + qy * qy))
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

/// Tilt beyond which the body is on its side or back (it cannot walk on).
pub const FLIPPED_TILT_DEG: f64 = 90.0;

/// One odometry sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OdomSample {
    /// Sim time, s.
    pub t_s: f64,
    /// Position in the odom frame, m.
    pub x_m: f64,
    /// m.
    pub y_m: f64,
    /// Body height, m.
    pub z_m: f64,
    /// Heading, rad.
    pub yaw_rad: f64,
    /// Tilt from upright, degrees.
    pub tilt_deg: f64,
    /// Distance walked along the heading since the first sample, m.
    pub walked_m: f64,
}

fn secs(t: &Time) -> f64 {
    f64::from(t.sec) + f64::from(t.nanosec) * 1e-9
}

/// The fault found by policy_manager.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Detection {
    /// Sim time of the `leg_faults` sample, s.
    pub t_s: f64,
    /// Legs found broken.
    pub legs: Vec<String>,
    /// Who found them (`joint_tracking`).
    pub source: String,
}

/// A change of the policy the controller runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Switch {
    /// Sim time of the first controller tick on the new policy, s.
    pub t_s: f64,
    /// Policy before ("" = standing).
    pub from: String,
    /// Policy after.
    pub to: String,
}

/// The moments of the experiment, sim time s.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Events {
    /// First tick on a policy (walking starts).
    pub start_s: Option<f64>,
    /// The simulation broke a leg (the bridge's `broken_legs`).
    pub break_s: Option<f64>,
    /// Legs the simulation broke.
    pub broken_legs: String,
    /// policy_manager found the fault.
    pub detected: Option<Detection>,
    /// First tick on the policy for the broken leg.
    pub swapped: Option<Switch>,
    /// The simulation repaired the leg.
    pub repair_s: Option<f64>,
    /// policy_manager's fault set became empty again.
    pub cleared_s: Option<f64>,
    /// First tick back on the first policy.
    pub swapped_back: Option<Switch>,
    /// Leg faults reported while all legs were healthy in the simulation (false faults).
    pub false_faults: Vec<Detection>,
    /// Every switch of the controller's policy.
    pub switches: Vec<Switch>,
    /// Last odometry sample, s.
    pub end_s: f64,
    /// First moment the body tilted past [`FLIPPED_TILT_DEG`] (fell on its side or back).
    pub flipped_s: Option<f64>,
}

impl Events {
    /// Detection minus break, s.
    pub fn detection_delay_s(&self) -> Option<f64> {
        Some(self.detected.as_ref()?.t_s - self.break_s?)
    }

    /// Swap minus detection, s.
    pub fn swap_delay_s(&self) -> Option<f64> {
        Some(self.swapped.as_ref()?.t_s - self.detected.as_ref()?.t_s)
    }
}

/// One stretch of the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Phase {
    /// What happened in it.
    pub name: String,
    /// The policy the controller ran for most of it.
    pub policy: String,
    /// Start, sim s.
    pub start_s: f64,
    /// End, sim s.
    pub end_s: f64,
    /// Displacement along the odom frame's x, m.
    pub distance_m: f64,
    /// Walked along the body's heading, m (the body turns; its x displacement then says
    /// little about walking).
    pub walked_m: f64,
    /// walked / duration, m/s.
    pub speed_m_s: f64,
    /// Mean body height (odom z), m.
    pub mean_height_m: f64,
    /// Lowest body height, m.
    pub min_height_m: f64,
    /// Largest body tilt, degrees (over 90: on its side or back).
    pub max_tilt_deg: f64,
}

/// One joint around a swap.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointTrace {
    /// URDF joint name.
    pub joint: String,
    /// Leg name.
    pub leg: String,
    /// Joint role (TC, CF, FT).
    pub role: String,
    /// (sim s, rad) targets.
    #[serde(skip)]
    pub target: Vec<(f64, f64)>,
    /// (sim s, rad) measured.
    #[serde(skip)]
    pub measured: Vec<(f64, f64)>,
    /// Largest change of the target between consecutive ticks, rad.
    pub max_target_step_rad: f64,
    /// Largest change of the measured angle between consecutive samples, rad.
    pub max_measured_step_rad: f64,
    /// The servo's speed limit x the tick period, rad.
    pub step_limit_rad: f64,
}

/// The joints around one swap.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SwapWindow {
    /// The swap.
    pub switch: Switch,
    /// Window start, sim s.
    pub from_s: f64,
    /// Window end, sim s.
    pub to_s: f64,
    /// Tick period of the targets in the window (median), s.
    pub tick_s: f64,
    /// Every joint, robot order.
    pub joints: Vec<JointTrace>,
}

impl SwapWindow {
    /// The largest target step over the window as a fraction of its joint's limit.
    pub fn max_step_ratio(&self) -> f64 {
        self.joints
            .iter()
            .map(|j| j.max_target_step_rad / j.step_limit_rad)
            .fold(0.0, f64::max)
    }
}

/// A policy seen on `active_policy`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PolicyUse {
    /// Name.
    pub name: String,
    /// Robot trained on.
    pub robot: String,
    /// Controller.
    pub controller: String,
    /// Encoding.
    pub encoding: String,
    /// Training return of these weights (eq. 5).
    pub return_value: f64,
    /// PI^BB iteration of these weights.
    pub iteration: u32,
    /// Training seed.
    pub seed: u64,
}

/// A topic of the bag.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TopicRate {
    /// Name.
    pub name: String,
    /// Type.
    pub type_name: String,
    /// Messages.
    pub count: u64,
    /// Messages per second of receive time (first to last).
    pub rate_hz: f64,
    /// Payload bytes.
    pub bytes: u64,
    /// Payload bytes per second of the whole bag.
    pub bytes_per_s: f64,
}

/// One pass/fail criterion.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    /// What is checked.
    pub what: String,
    /// Whether it holds.
    pub ok: bool,
    /// The numbers.
    pub detail: String,
}

/// Everything the report says, from the bag.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    /// The bag folder.
    pub bag: PathBuf,
    /// Robot (of the first policy).
    pub robot: String,
    /// Forward distance over the whole bag: last odom x minus first, m.
    pub distance_m: f64,
    /// Odometry samples.
    pub odom_samples: usize,
    /// The moments.
    pub events: Events,
    /// The stretches.
    pub phases: Vec<Phase>,
    /// Around every swap after the start.
    pub swaps: Vec<SwapWindow>,
    /// Largest target step of the whole run as a fraction of its limit.
    pub max_step_ratio_all: f64,
    /// Policies seen.
    pub policies: Vec<PolicyUse>,
    /// Topics.
    pub topics: Vec<TopicRate>,
    /// Bag length, s (receive time).
    pub bag_duration_s: f64,
    /// The criteria.
    pub checks: Vec<Check>,
    /// (sim s, x m, z m) of every odom sample.
    #[serde(skip)]
    pub odom: Vec<OdomSample>,
}

impl Analysis {
    /// Walked along the body's heading over the whole bag, m.
    pub fn walked_m(&self) -> f64 {
        self.odom.last().map_or(0.0, |o| o.walked_m)
    }

    /// Whether every check holds.
    pub fn passed(&self) -> bool {
        !self.checks.is_empty() && self.checks.iter().all(|c| c.ok)
    }
}

/// What the analysis is told besides the bag.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisOptions {
    /// Seconds of sim time before a swap in its window.
    pub before_s: f64,
    /// Seconds after.
    pub after_s: f64,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            before_s: 2.0,
            after_s: 3.0,
        }
    }
}

/// Index of the first odom sample at or after `t` (the last one if none).
fn odom_at(odom: &[OdomSample], t: f64) -> usize {
    odom.partition_point(|o| o.t_s < t)
        .min(odom.len().saturating_sub(1))
}

fn phase(odom: &[OdomSample], name: String, policy: String, a: f64, b: f64) -> Phase {
    let (i, j) = (odom_at(odom, a), odom_at(odom, b));
    let slice = &odom[i..=j.max(i)];
    let heights: Vec<f64> = slice.iter().map(|o| o.z_m).collect();
    let (start_s, end_s) = (odom[i].t_s, odom[j.max(i)].t_s);
    let distance_m = odom[j.max(i)].x_m - odom[i].x_m;
    let walked_m = odom[j.max(i)].walked_m - odom[i].walked_m;
    let duration = end_s - start_s;
    Phase {
        name,
        policy,
        start_s,
        end_s,
        distance_m,
        speed_m_s: if duration > 0.0 {
            walked_m / duration
        } else {
            0.0
        },
        mean_height_m: heights.iter().sum::<f64>() / heights.len().max(1) as f64,
        min_height_m: heights.iter().copied().fold(f64::INFINITY, f64::min),
        max_tilt_deg: slice.iter().map(|o| o.tilt_deg).fold(0.0, f64::max),
        walked_m,
    }
}

/// Maps receive times to sim time through the recorded `/clock`.
struct ClockMap(Vec<(u64, f64)>);

impl ClockMap {
    fn sim_at(&self, log_ns: u64) -> Option<f64> {
        let i = self.0.partition_point(|c| c.0 <= log_ns);
        self.0.get(i.checked_sub(1)?).map(|c| c.1)
    }
}

/// Analyses a demo bag.
pub fn analyze(bag: &Bag, options: &AnalysisOptions) -> Result<Analysis, ReportError> {
    let mut odom: Vec<OdomSample> = bag
        .decoded::<Odometry>(topics::ODOM)?
        .into_iter()
        .map(|(_, o)| {
            let q = &o.pose.pose.orientation;
            let p = &o.pose.pose.position;
            OdomSample {
                t_s: secs(&o.header.stamp),
                x_m: p.x,
                y_m: p.y,
                z_m: p.z,
                yaw_rad: (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z)),
                tilt_deg: tilt_deg(q.x, q.y),
                walked_m: 0.0,
            }
        })
        .collect();
    if odom.len() < 2 {
        return Err(ReportError::Missing {
            topic: topics::ODOM,
            why: "the body's path",
        });
    }
    // Distance over the bag in receive order (what any reader of the bag computes).
    let distance_m = odom[odom.len() - 1].x_m - odom[0].x_m;
    odom.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    // Walked: each step of the body projected on its heading, summed (turning does not
    // count as backwards, walking backwards does).
    for k in 1..odom.len() {
        let (a, b) = (&odom[k - 1], &odom[k]);
        let step = (b.x_m - a.x_m) * a.yaw_rad.cos() + (b.y_m - a.y_m) * a.yaw_rad.sin();
        odom[k].walked_m = odom[k - 1].walked_m + step;
    }
    let clock = ClockMap(
        bag.decoded::<Clock>(topics::CLOCK)?
            .into_iter()
            .map(|(t, c)| (t, secs(&c.clock)))
            .collect(),
    );
    let policies_seen = bag.decoded::<Policy>(topics::ACTIVE_POLICY)?;
    if policies_seen.is_empty() {
        return Err(ReportError::Missing {
            topic: topics::ACTIVE_POLICY,
            why: "the policies used",
        });
    }
    let mut policies: Vec<PolicyUse> = Vec::new();
    for (_, p) in &policies_seen {
        if !policies.iter().any(|u| u.name == p.name) {
            policies.push(PolicyUse {
                name: p.name.clone(),
                robot: p.robot.clone(),
                controller: p.controller.clone(),
                encoding: p.encoding.clone(),
                return_value: p.return_value,
                iteration: p.iteration,
                seed: p.seed,
            });
        }
    }
    let robot = policies_seen[0].1.robot.clone();

    // Policy switches: from the controller's own ticks if recorded, else the policy
    // samples' receive times on sim time.
    let mut switches = Vec::new();
    let states = bag.decoded::<ControllerState>(topics::CONTROLLER_STATE)?;
    let mut current = String::new();
    if states.is_empty() {
        for (log_ns, p) in &policies_seen {
            if p.name != current {
                let t_s = clock.sim_at(*log_ns).unwrap_or(odom[0].t_s);
                switches.push(Switch {
                    t_s,
                    from: current.clone(),
                    to: p.name.clone(),
                });
                current = p.name.clone();
            }
        }
    } else {
        let known: Vec<&str> = policies.iter().map(|p| p.name.as_str()).collect();
        for (_, s) in &states {
            if s.active_policy != current && known.contains(&s.active_policy.as_str()) {
                switches.push(Switch {
                    t_s: secs(&s.header.stamp),
                    from: current.clone(),
                    to: s.active_policy.clone(),
                });
                current = s.active_policy.clone();
            }
        }
    }

    let mut events = Events {
        start_s: switches.first().map(|s| s.t_s),
        end_s: odom[odom.len() - 1].t_s,
        flipped_s: odom
            .iter()
            .find(|o| o.tilt_deg > FLIPPED_TILT_DEG)
            .map(|o| o.t_s),
        switches: switches.clone(),
        ..Events::default()
    };
    // The simulation's breakage, from the bridge's loop status.
    let mut broken_now = String::new();
    for (_, a) in bag.decoded::<DiagnosticArray>(topics::DIAGNOSTICS)? {
        for s in a.status.iter().filter(|s| s.name.ends_with(": loop")) {
            let Some(v) = s.values.iter().find(|kv| kv.key == "broken_legs") else {
                continue;
            };
            if v.value != broken_now {
                let t = secs(&a.header.stamp);
                if broken_now.is_empty() && events.break_s.is_none() {
                    events.break_s = Some(t);
                    events.broken_legs = v.value.clone();
                } else if v.value.is_empty()
                    && events.break_s.is_some()
                    && events.repair_s.is_none()
                {
                    events.repair_s = Some(t);
                }
                broken_now = v.value.clone();
            }
        }
    }
    for (_, f) in bag.decoded::<LegFaults>(topics::LEG_FAULTS)? {
        let t = secs(&f.header.stamp);
        let d = Detection {
            t_s: t,
            legs: f.broken_legs.clone(),
            source: f.source.clone(),
        };
        let healthy_sim = events.break_s.is_none_or(|b| t < b);
        if !f.broken_legs.is_empty() && healthy_sim {
            events.false_faults.push(d);
        } else if !f.broken_legs.is_empty() && events.detected.is_none() {
            events.detected = Some(d);
        } else if f.broken_legs.is_empty()
            && events.detected.is_some()
            && events.cleared_s.is_none()
        {
            events.cleared_s = Some(t);
        }
    }
    let first_policy = switches.first().map(|s| s.to.clone()).unwrap_or_default();
    if let Some(d) = &events.detected {
        events.swapped = switches
            .iter()
            .find(|s| s.t_s >= d.t_s && s.to != first_policy)
            .cloned();
    }
    if let Some(c) = events.cleared_s {
        events.swapped_back = switches
            .iter()
            .find(|s| s.t_s >= c && s.to == first_policy)
            .cloned();
    }

    // Phases.
    let mut phases = Vec::new();
    let start = events.start_s.unwrap_or(odom[0].t_s);
    let end = events.end_s;
    let morf_d = events
        .swapped
        .as_ref()
        .map(|s| s.to.clone())
        .unwrap_or_default();
    let leg = events.broken_legs.clone();
    let mut marks: Vec<(f64, String, String)> =
        vec![(start, "six legs".into(), first_policy.clone())];
    if let Some(b) = events.break_s {
        marks.push((
            b,
            format!("{leg} broken, not yet found"),
            first_policy.clone(),
        ));
    }
    if let Some(s) = &events.swapped {
        marks.push((
            s.t_s,
            format!("{leg} broken, {} running", s.to),
            morf_d.clone(),
        ));
    }
    if let Some(r) = events.repair_s {
        marks.push((
            r,
            format!("{leg} repaired, fault not yet cleared"),
            morf_d.clone(),
        ));
    }
    if let Some(s) = &events.swapped_back {
        marks.push((
            s.t_s,
            "repaired, back on the first policy".into(),
            s.to.clone(),
        ));
    }
    marks.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (k, (a, name, policy)) in marks.iter().enumerate() {
        let b = marks.get(k + 1).map_or(end, |m| m.0);
        phases.push(phase(&odom, name.clone(), policy.clone(), *a, b));
    }

    // Joints around each swap.
    let model =
        robot_model::RobotModel::load_by_name(if robot.is_empty() { "morf" } else { &robot })
            .or_else(|_| robot_model::RobotModel::load_by_name("morf"))
            .map_err(|e| ReportError::Robot {
                name: robot.clone(),
                reason: e.to_string(),
            })?;
    let targets: Vec<(f64, JointTrajectory)> = bag
        .decoded::<JointTrajectory>(topics::JOINT_TRAJECTORY)?
        .into_iter()
        .map(|(_, m)| (secs(&m.header.stamp), m))
        .collect();
    let measured: Vec<(f64, JointState)> = bag
        .decoded::<JointState>(topics::JOINT_STATES)?
        .into_iter()
        .map(|(_, m)| (secs(&m.header.stamp), m))
        .collect();
    let mut joint_info = Vec::new();
    let mut k = 0;
    for l in &model.spec.legs {
        for (r, j) in l.joints.iter().enumerate() {
            let limit = model
                .actuators
                .get(k)
                .map_or(f64::INFINITY, |a| a.speed_limit_rad_s);
            let role = model.spec.joint_roles.get(r).cloned().unwrap_or_default();
            joint_info.push((j.name.clone(), l.name.clone(), role, limit));
            k += 1;
        }
    }
    let tick_s = median_step(targets.iter().map(|t| t.0));
    let series_of = |name: &str, from: f64, to: f64| {
        let t: Vec<(f64, f64)> = targets
            .iter()
            .filter(|(t, _)| (from..=to).contains(t))
            .filter_map(|(t, m)| {
                let i = m.joint_names.iter().position(|n| n == name)?;
                Some((*t, *m.points.first()?.positions.get(i)?))
            })
            .collect();
        let m: Vec<(f64, f64)> = measured
            .iter()
            .filter(|(t, _)| (from..=to).contains(t))
            .filter_map(|(t, m)| {
                let i = m.name.iter().position(|n| n == name)?;
                Some((*t, *m.position.get(i)?))
            })
            .collect();
        (t, m)
    };
    let max_step = |v: &[(f64, f64)]| {
        v.windows(2)
            .map(|w| (w[1].1 - w[0].1).abs())
            .fold(0.0, f64::max)
    };
    let mut swaps = Vec::new();
    for s in switches.iter().skip(1) {
        let (from_s, to_s) = (s.t_s - options.before_s, s.t_s + options.after_s);
        let joints = joint_info
            .iter()
            .map(|(name, leg, role, limit)| {
                let (target, measured) = series_of(name, from_s, to_s);
                JointTrace {
                    joint: name.clone(),
                    leg: leg.clone(),
                    role: role.clone(),
                    max_target_step_rad: max_step(&target),
                    max_measured_step_rad: max_step(&measured),
                    step_limit_rad: limit * tick_s,
                    target,
                    measured,
                }
            })
            .collect();
        swaps.push(SwapWindow {
            switch: s.clone(),
            from_s,
            to_s,
            tick_s,
            joints,
        });
    }
    let max_step_ratio_all = joint_info
        .iter()
        .map(|(name, _, _, limit)| {
            let (t, _) = series_of(name, f64::NEG_INFINITY, f64::INFINITY);
            max_step(&t) / (limit * tick_s)
        })
        .fold(0.0, f64::max);

    // Topics.
    let bag_duration_s = bag.info.duration.nanoseconds as f64 * 1e-9;
    let mut per_topic: BTreeMap<&str, (u64, u64, u64, u64)> = BTreeMap::new();
    for m in bag.messages() {
        let e = per_topic
            .entry(m.topic.as_str())
            .or_insert((0, 0, m.log_time_ns, m.log_time_ns));
        e.0 += 1;
        e.1 += m.data.len() as u64;
        e.3 = m.log_time_ns;
    }
    let topics_out = bag
        .info
        .topics_with_message_count
        .iter()
        .map(|t| {
            let (count, bytes, a, b) = per_topic
                .get(t.topic_metadata.name.as_str())
                .copied()
                .unwrap_or_default();
            let span = (b.saturating_sub(a)) as f64 * 1e-9;
            TopicRate {
                name: t.topic_metadata.name.clone(),
                type_name: t.topic_metadata.type_name.clone(),
                count,
                rate_hz: if span > 0.0 && count > 1 {
                    (count - 1) as f64 / span
                } else {
                    0.0
                },
                bytes,
                bytes_per_s: if bag_duration_s > 0.0 {
                    bytes as f64 / bag_duration_s
                } else {
                    0.0
                },
            }
        })
        .collect();

    let mut analysis = Analysis {
        bag: bag.dir.clone(),
        robot,
        distance_m,
        odom_samples: odom.len(),
        events,
        phases,
        swaps,
        max_step_ratio_all,
        policies,
        topics: topics_out,
        bag_duration_s,
        checks: Vec::new(),
        odom,
    };
    analysis.checks = checks(&analysis);
    Ok(analysis)
}

fn median_step(times: impl Iterator<Item = f64>) -> f64 {
    let t: Vec<f64> = times.collect();
    let mut d: Vec<f64> = t
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .collect();
    if d.is_empty() {
        return 1.0 / 60.0;
    }
    d.sort_by(f64::total_cmp);
    d[d.len() / 2]
}

fn checks(a: &Analysis) -> Vec<Check> {
    let e = &a.events;
    let mut out = Vec::new();
    let phase_named = |needle: &str| a.phases.iter().find(|p| p.name.contains(needle));
    out.push(Check {
        what: "no leg found faulty while all six legs worked".into(),
        ok: e.false_faults.is_empty(),
        detail: if e.false_faults.is_empty() {
            "none".into()
        } else {
            format!("{:?}", e.false_faults)
        },
    });
    out.push(Check {
        what: "MORF stayed upright".into(),
        ok: e.flipped_s.is_none(),
        detail: match e.flipped_s {
            None => format!(
                "largest tilt {:.0} deg",
                a.odom.iter().map(|o| o.tilt_deg).fold(0.0, f64::max)
            ),
            Some(t) => format!("tilted past {FLIPPED_TILT_DEG:.0} deg (fell over) at {t:.2} s"),
        },
    });
    out.push(Check {
        what: "the broken leg was found by joint tracking".into(),
        ok: e.detected.as_ref().is_some_and(|d| {
            d.source == LegFaults::SOURCE_JOINT_TRACKING
                && d.legs.join(",") == e.broken_legs
                && !e.broken_legs.is_empty()
        }),
        detail: match (&e.detected, e.detection_delay_s()) {
            (Some(d), Some(dt)) => format!(
                "{} by {} {dt:.2} s after the break (broken in sim: {})",
                d.legs.join(","),
                d.source,
                e.broken_legs
            ),
            _ => format!("nothing found (broken in sim: {:?})", e.broken_legs),
        },
    });
    out.push(Check {
        what: "the controller swapped to the policy for the broken leg".into(),
        ok: e.swapped.is_some(),
        detail: match (&e.swapped, e.swap_delay_s()) {
            (Some(s), Some(dt)) => format!("{} -> {} {:.3} s after detection", s.from, s.to, dt),
            _ => "no swap".into(),
        },
    });
    let walks = |p: Option<&Phase>, what: &str| {
        let ok = p.is_some_and(|p| p.speed_m_s >= MIN_WALK_SPEED_M_S);
        Check {
            what: format!("MORF kept walking forward {what}"),
            ok,
            detail: p.map_or("no such phase".into(), |p| {
                format!(
                    "{:.2} m along its heading in {:.1} s = {:.3} m/s (at least \
                     {MIN_WALK_SPEED_M_S} m/s; {:.2} m along x)",
                    p.walked_m,
                    p.end_s - p.start_s,
                    p.speed_m_s,
                    p.distance_m
                )
            }),
        }
    };
    out.push(walks(
        e.swapped
            .as_ref()
            .and_then(|s| phase_named(&format!("{} running", s.to))),
        "on the MORF-D policy",
    ));
    out.push(Check {
        what: "repaired and cleared, it swapped back".into(),
        ok: e.swapped_back.is_some(),
        detail: match (&e.swapped_back, e.cleared_s) {
            (Some(s), Some(c)) => {
                format!("{} -> {} {:.3} s after the clear", s.from, s.to, s.t_s - c)
            }
            (None, Some(_)) => "cleared, no swap back".into(),
            _ => "not cleared".into(),
        },
    });
    out.push(walks(
        phase_named("back on the first policy"),
        "after the swap back",
    ));
    let worst = a
        .swaps
        .iter()
        .map(SwapWindow::max_step_ratio)
        .fold(0.0, f64::max);
    out.push(Check {
        what: "every joint target step around the swaps within servo speed x dt".into(),
        ok: !a.swaps.is_empty() && worst <= 1.0 + 1e-6,
        detail: format!(
            "largest step {:.3} of the limit (whole run {:.3})",
            worst, a.max_step_ratio_all
        ),
    });
    out
}

/// The files a report consists of.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportFiles {
    /// report.md.
    pub markdown: PathBuf,
    /// report.json.
    pub json: PathBuf,
    /// Figures (PNG and SVG).
    pub figures: Vec<PathBuf>,
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-3);
    (lo - pad, hi + pad)
}

/// The events drawn on a panel with y range `r`: the simulated breakage as a shaded band,
/// the detection and swap (one line when they are close), the clearing and swap back.
fn event_series(e: &Events, (lo, hi): (f64, f64)) -> Vec<Series> {
    let mut out = Vec::new();
    if let Some(b) = e.break_s {
        let r = e.repair_s.unwrap_or(e.end_s);
        let mut band = Series::new(
            format!("{} broken in the sim {b:.1}-{r:.1} s", e.broken_legs),
            vec![(b, lo), (r, lo)],
            PALETTE[1],
        )
        .with_band(vec![(lo, hi), (lo, hi)])
        .with_width(1);
        band.opacity = 0.8;
        out.push(band);
    }
    let line = |label: String, t: f64, c: usize| {
        Series::new(label, vec![(t, lo), (t, hi)], PALETTE[c % PALETTE.len()]).with_width(2)
    };
    match (&e.detected, &e.swapped) {
        (Some(d), Some(s)) if (s.t_s - d.t_s).abs() < 0.25 => out.push(line(
            format!("found {:.2} s, swap {:.2} s", d.t_s, s.t_s),
            s.t_s,
            4,
        )),
        (d, s) => {
            if let Some(d) = d {
                out.push(line(format!("found {:.2} s", d.t_s), d.t_s, 3));
            }
            if let Some(s) = s {
                out.push(line(format!("swap {:.2} s", s.t_s), s.t_s, 4));
            }
        }
    }
    if let Some(s) = &e.swapped_back {
        out.push(line(format!("cleared, swap back {:.2} s", s.t_s), s.t_s, 2));
    }
    out
}

/// `r` with room above the data for the legend.
fn with_legend_room((lo, hi): (f64, f64), share: f64) -> (f64, f64) {
    (lo, hi + (hi - lo) * share)
}

/// Writes `report.md`, `report.json` and the figures into `out`.
pub fn write_report(a: &Analysis, out: &Path) -> Result<ReportFiles, ReportError> {
    std::fs::create_dir_all(out).map_err(|source| ReportError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let mut figures = Vec::new();
    let x0 = a.odom.first().map_or(0.0, |o| o.x_m);
    let dist: Vec<(f64, f64)> = a.odom.iter().map(|o| (o.t_s, o.x_m - x0)).collect();
    let walked: Vec<(f64, f64)> = a.odom.iter().map(|o| (o.t_s, o.walked_m)).collect();
    let height: Vec<(f64, f64)> = a.odom.iter().map(|o| (o.t_s, o.z_m)).collect();
    let rd = with_legend_room(range(dist.iter().chain(&walked).map(|p| p.1)), 0.45);
    let rh = with_legend_room(range(height.iter().map(|p| p.1)), 0.45);
    let mut p1 = Panel::new(
        "distance: walked along the heading, and along odom x",
        "sim time (s)",
        "distance (m)",
    )
    .line(Series::new("walked along heading", walked, PALETTE[0]))
    .line(Series::new("along x", dist, PALETTE[7]).with_width(1))
    .y_range(rd.0, rd.1);
    let mut p2 = Panel::new("body height (odom z)", "sim time (s)", "height (m)")
        .line(Series::new("height", height, PALETTE[0]))
        .y_range(rh.0, rh.1);
    for m in event_series(&a.events, rd) {
        p1 = p1.line(m);
    }
    for m in event_series(&a.events, rh) {
        p2 = p2.line(m);
    }
    let tilt: Vec<(f64, f64)> = a.odom.iter().map(|o| (o.t_s, o.tilt_deg)).collect();
    let rt = with_legend_room(range(tilt.iter().map(|p| p.1).chain([0.0, 30.0])), 0.45);
    let mut p3 = Panel::new(
        "body tilt from upright (over 90 deg: fallen over)",
        "sim time (s)",
        "tilt (deg)",
    )
    .line(Series::new("tilt", tilt, PALETTE[0]))
    .y_range(rt.0, rt.1);
    for m in event_series(&a.events, rt) {
        p3 = p3.line(m);
    }
    let e = &a.events;
    let title = match (e.break_s, e.detection_delay_s(), e.repair_s) {
        (Some(b), Some(d), Some(r)) => format!(
            "{}: walked {:.1} m; {} broken {b:.1} s, found by joint tracking {d:.2} s later; repaired {r:.1} s",
            a.robot,
            a.walked_m(),
            e.broken_legs
        ),
        _ => format!("{}: walked {:.1} m", a.robot, a.walked_m()),
    };
    let walk = Figure::new(title, 1)
        .panel_size(1100, 300)
        .panel(p1)
        .panel(p2)
        .panel(p3);
    figures.extend(walk.save(&out.join("walk"))?);

    for (n, s) in a.swaps.iter().enumerate() {
        let mut legs: Vec<String> = Vec::new();
        for j in &s.joints {
            if !legs.contains(&j.leg) {
                legs.push(j.leg.clone());
            }
        }
        let mut fig = Figure::new(
            format!(
                "swap {} -> {} at {:.2} s: joint targets (thin) and measured angles (thick)",
                s.switch.from, s.switch.to, s.switch.t_s
            ),
            3,
        )
        .panel_size(520, 320);
        for (n_leg, leg) in legs.iter().enumerate() {
            let joints: Vec<&JointTrace> = s.joints.iter().filter(|j| &j.leg == leg).collect();
            let r = range(
                joints
                    .iter()
                    .flat_map(|j| j.target.iter().chain(&j.measured).map(|p| p.1)),
            );
            // One legend, in the first panel, with room above the data.
            let first = n_leg == 0;
            let r = if first { with_legend_room(r, 0.6) } else { r };
            let worst = joints
                .iter()
                .map(|j| j.max_target_step_rad / j.step_limit_rad)
                .fold(0.0, f64::max);
            let mut p = Panel::new(
                format!("{leg}: largest target step {worst:.2} x speed x dt"),
                "sim time (s)",
                "angle (rad)",
            )
            .y_range(r.0, r.1);
            for (k, j) in joints.iter().enumerate() {
                let c = PALETTE[k % PALETTE.len()];
                let mut m = Series::new(j.role.clone(), j.measured.clone(), c);
                let mut t = Series::faint(j.target.clone(), c, 0.6);
                if first {
                    t.label = Some(format!("{} target", j.role));
                    m.label = Some(format!("{} measured", j.role));
                } else {
                    m.label = None;
                }
                p = p.line(m).line(t);
            }
            let mut swap = Series::new(
                format!("swap {:.2} s", s.switch.t_s),
                vec![(s.switch.t_s, r.0), (s.switch.t_s, r.1)],
                PALETTE[7],
            )
            .with_width(1);
            if !first {
                swap.label = None;
            }
            p = p.line(swap);
            fig = fig.panel(p);
        }
        figures.extend(fig.save(&out.join(format!("swap_{}_{}", n + 1, s.switch.to)))?);
    }

    let json = out.join("report.json");
    let text = serde_json::to_string_pretty(a).unwrap_or_default();
    std::fs::write(&json, text).map_err(|source| ReportError::Io {
        path: json.clone(),
        source,
    })?;
    let markdown = out.join("report.md");
    let figure_names: Vec<String> = figures
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "png"))
        .filter_map(|f| f.file_name().map(|n| n.to_string_lossy().to_string()))
        .collect();
    std::fs::write(&markdown, markdown_text(a, &figure_names)).map_err(|source| {
        ReportError::Io {
            path: markdown.clone(),
            source,
        }
    })?;
    Ok(ReportFiles {
        markdown,
        json,
        figures,
    })
}

fn opt(t: Option<f64>) -> String {
    t.map_or("-".into(), |t| format!("{t:.2}"))
}

/// The markdown text of the report.
pub fn markdown_text(a: &Analysis, figures: &[String]) -> String {
    use std::fmt::Write as _;
    let e = &a.events;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Online damage compensation over ROS 2: {} ({})\n",
        a.robot,
        if a.passed() { "PASS" } else { "FAIL" }
    );
    let _ = writeln!(
        s,
        "Computed from the bag `{}` alone ({} messages, {:.1} s). Times are sim time (the \
         bridge's `/clock`, in the messages' header stamps).\n",
        a.bag.display(),
        a.topics.iter().map(|t| t.count).sum::<u64>(),
        a.bag_duration_s
    );
    let _ = writeln!(s, "| check | result | numbers |\n|---|---|---|");
    for c in &a.checks {
        let _ = writeln!(
            s,
            "| {} | {} | {} |",
            c.what,
            if c.ok { "ok" } else { "**FAILED**" },
            c.detail
        );
    }
    let _ = writeln!(s, "\n## Moments (sim time, s)\n");
    let _ = writeln!(s, "| event | t (s) | |\n|---|---|---|");
    let _ = writeln!(
        s,
        "| walking starts ({}) | {} | |",
        e.switches.first().map_or("-", |w| &w.to),
        opt(e.start_s)
    );
    let _ = writeln!(
        s,
        "| {} broken in the simulation | {} | the bridge's `broken_legs` on `/diagnostics` |",
        e.broken_legs,
        opt(e.break_s)
    );
    let _ = writeln!(
        s,
        "| fault found: {} | {} | {} s after the break |",
        e.detected.as_ref().map_or("-".into(), |d| format!(
            "{} by {}",
            d.legs.join(","),
            d.source
        )),
        opt(e.detected.as_ref().map(|d| d.t_s)),
        opt(e.detection_delay_s())
    );
    let _ = writeln!(
        s,
        "| first tick on {} | {} | {} s after detection |",
        e.swapped.as_ref().map_or("-", |w| &w.to),
        opt(e.swapped.as_ref().map(|w| w.t_s)),
        opt(e.swap_delay_s())
    );
    let _ = writeln!(
        s,
        "| leg repaired in the simulation | {} | |",
        opt(e.repair_s)
    );
    let _ = writeln!(
        s,
        "| fault cleared (`~/set_leg_fault` broken: false) | {} | |",
        opt(e.cleared_s)
    );
    let _ = writeln!(
        s,
        "| first tick back on {} | {} | |",
        e.swapped_back.as_ref().map_or("-", |w| &w.to),
        opt(e.swapped_back.as_ref().map(|w| w.t_s))
    );
    let _ = writeln!(s, "\n## Phases\n");
    let _ = writeln!(
        s,
        "Distance over the whole bag along odom x (last `/odom` x minus first): **{:.3} m**; \
         walked along the body's heading: **{:.3} m**.\n",
        a.distance_m,
        a.walked_m()
    );
    let _ = writeln!(
        s,
        "| phase | policy | from (s) | to (s) | walked along heading (m) | speed (m/s) | along x (m) | mean height (m) | min height (m) | max tilt (deg) |\n|---|---|---|---|---|---|---|---|---|---|"
    );
    for p in &a.phases {
        let _ = writeln!(
            s,
            "| {} | {} | {:.2} | {:.2} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.0} |",
            p.name,
            p.policy,
            p.start_s,
            p.end_s,
            p.walked_m,
            p.speed_m_s,
            p.distance_m,
            p.mean_height_m,
            p.min_height_m,
            p.max_tilt_deg
        );
    }
    let _ = writeln!(s, "\n## Policies used\n");
    let _ = writeln!(
        s,
        "| policy | robot | controller | encoding | training return | iteration | seed |\n|---|---|---|---|---|---|---|"
    );
    for p in &a.policies {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.3} | {} | {} |",
            p.name, p.robot, p.controller, p.encoding, p.return_value, p.iteration, p.seed
        );
    }
    let _ = writeln!(s, "\n## Around each swap\n");
    for w in &a.swaps {
        let _ = writeln!(
            s,
            "### {} -> {} at {:.2} s (window {:.2}..{:.2} s, tick {:.4} s)\n",
            w.switch.from, w.switch.to, w.switch.t_s, w.from_s, w.to_s, w.tick_s
        );
        let _ = writeln!(
            s,
            "Largest target step between ticks: **{:.3}** of the servo's speed x dt.\n",
            w.max_step_ratio()
        );
        let _ = writeln!(
            s,
            "| leg | joint | largest target step (rad) | speed x dt (rad) | ratio | largest measured step (rad) |\n|---|---|---|---|---|---|"
        );
        for j in &w.joints {
            let _ = writeln!(
                s,
                "| {} | {} ({}) | {:.4} | {:.4} | {:.2} | {:.4} |",
                j.leg,
                j.joint,
                j.role,
                j.max_target_step_rad,
                j.step_limit_rad,
                j.max_target_step_rad / j.step_limit_rad,
                j.max_measured_step_rad
            );
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "## Topics in the bag\n");
    let _ = writeln!(
        s,
        "| topic | type | messages | rate (Hz) | bytes/s |\n|---|---|---|---|---|"
    );
    for t in &a.topics {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.1} | {:.0} |",
            t.name, t.type_name, t.count, t.rate_hz, t.bytes_per_s
        );
    }
    let _ = writeln!(s, "\n## Figures\n");
    for f in figures {
        let _ = writeln!(s, "![{f}]({f})\n");
    }
    s
}

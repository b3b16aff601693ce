//! The episode runner: settle in the initial pose, then a fixed number of control ticks
//! driven by a [`Controller`], recording the core's [`EpisodeTrace`] and scoring it with
//! the paper's reward. Also many episodes in parallel, bit-identical whatever the threads.

use std::time::Instant;

use cpg_rbf::gait::{GaitCriteria, GaitLayout, GaitReport};
use cpg_rbf::output::{JointReach, OutputMap};
use cpg_rbf::reward::{
    EpisodeScore, EpisodeTrace, RewardSettings, Termination, TickRecord, score_episode,
};
use rayon::prelude::*;
use robot_model::RobotModel;
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::sim::{Sensors, SimSettings, Simulation};

/// Anything that produces joint targets (rad, joint-vector order) once per control tick.
pub trait Controller {
    /// Called once before an episode (before the settle period) with the episode's seed.
    fn reset(&mut self, _seed: u64) {}
    /// Writes one target per joint into `targets_rad` (pre-filled with the last targets).
    fn targets(&mut self, sensors: &Sensors, targets_rad: &mut [f64]);
    /// Per joint: the pose and the targets this controller can command, for the gait
    /// report's "at a limit". `None`: the joint range around the initial pose.
    fn reach(&self) -> Option<&[JointReach]> {
        None
    }
    /// The controller's stride period (a CPG period), s, for the gait report's phase
    /// offsets. `None`: 3.36 s, the paper's CPG at 60 Hz.
    fn period_s(&self) -> Option<f64> {
        None
    }
}

/// The stride period assumed for a controller that does not say: the paper's CPG (phi =
/// 0.01 pi) at 60 Hz, 201.7 updates.
pub const DEFAULT_PERIOD_S: f64 = 201.7 / 60.0;

impl<F: FnMut(&Sensors, &mut [f64])> Controller for F {
    fn targets(&mut self, sensors: &Sensors, targets_rad: &mut [f64]) {
        self(sensors, targets_rad)
    }
}

/// Episode settings. Defaults: the paper's 5 s at the simulation's control rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EpisodeSettings {
    /// Counted episode length, s.
    pub duration_s: f64,
    /// Time held in the initial pose before the episode, not counted, s.
    pub settle_s: f64,
    /// The episode ends early (and is penalised) when the body tilts beyond this, rad.
    pub flip_tilt_rad: f64,
    /// The reward. `collision_max_dist_m` is replaced by the robot's unless
    /// `keep_collision_max_dist` is set.
    pub reward: RewardSettings,
    pub keep_collision_max_dist: bool,
    /// Thresholds of the gait report's "real gait" verdict.
    pub gait_criteria: GaitCriteria,
}

impl Default for EpisodeSettings {
    fn default() -> Self {
        EpisodeSettings {
            duration_s: 5.0,
            settle_s: 0.25,
            flip_tilt_rad: 75f64.to_radians(),
            reward: RewardSettings::default(),
            keep_collision_max_dist: false,
            gait_criteria: GaitCriteria::default(),
        }
    }
}

/// The longest episode (and settle time), s: an hour of simulated time, 216,000 ticks at
/// 60 Hz (its trace a few tens of MB). `--duration 1e12` tried to allocate 1.4 PB.
pub const MAX_EPISODE_S: f64 = 3600.0;

impl EpisodeSettings {
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |field: &str, reason: String| SimError::InvalidSetting {
            field: format!("episode.{field}"),
            reason,
        };
        if !(self.duration_s.is_finite()
            && self.duration_s > 0.0
            && self.duration_s <= MAX_EPISODE_S)
        {
            return Err(bad(
                "duration_s",
                format!("{} must be in (0, {MAX_EPISODE_S}]", self.duration_s),
            ));
        }
        if !(self.settle_s.is_finite() && self.settle_s >= 0.0 && self.settle_s <= MAX_EPISODE_S) {
            return Err(bad(
                "settle_s",
                format!("{} must be in [0, {MAX_EPISODE_S}]", self.settle_s),
            ));
        }
        if !(self.flip_tilt_rad.is_finite() && self.flip_tilt_rad > 0.0) {
            return Err(bad(
                "flip_tilt_rad",
                format!("{} must be > 0", self.flip_tilt_rad),
            ));
        }
        self.reward
            .validate()
            .map_err(|e| bad("reward", e.to_string()))?;
        self.gait_criteria
            .validate()
            .map_err(|e| bad("gait_criteria", e.to_string()))
    }
}

/// The result of one episode (serialisable: the `episode` command prints it as JSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpisodeResult {
    pub robot: String,
    pub seed: u64,
    /// Distance, sub-rewards, return, cost of transport, termination.
    #[serde(flatten)]
    pub score: EpisodeScore,
    /// Counted simulated time, s.
    pub sim_time_s: f64,
    /// Wall-clock time of the whole episode (settle included), s. Not deterministic.
    pub wall_time_s: f64,
    pub ticks: u64,
    pub physics_steps: u64,
    /// Mean body height over the episode, m.
    pub mean_body_height_m: f64,
    /// Fraction of ticks in which the body touched the ground.
    pub body_ground_contact_fraction: f64,
    /// Controller targets rejected (non-finite) during the episode.
    pub rejected_targets: u64,
    /// What the gait is made of, and the "real gait" verdict.
    pub gait: GaitReport,
}

impl EpisodeResult {
    /// The result without the wall time, for bit-identity comparisons.
    pub fn deterministic_part(&self) -> EpisodeResult {
        EpisodeResult {
            wall_time_s: 0.0,
            ..self.clone()
        }
    }
}

/// Reusable buffers of an episode (the trace is preallocated for the whole episode).
#[derive(Debug)]
pub struct EpisodeRunner {
    settings: EpisodeSettings,
    reward: RewardSettings,
    trace: EpisodeTrace,
    targets: Vec<f64>,
    /// Per joint: counted in the joint measures (not a broken leg's).
    counted: Vec<bool>,
    /// Per joint: the reach assumed for a controller that gives none.
    default_reach: Vec<JointReach>,
    /// Scratch: per joint, at a limit this tick.
    at_limit: Vec<bool>,
    settle_ticks: usize,
    episode_ticks: usize,
}

impl EpisodeRunner {
    pub fn new(sim: &Simulation, settings: EpisodeSettings) -> Result<EpisodeRunner, SimError> {
        settings.validate()?;
        let model = sim.model();
        let mut reward = settings.reward.clone();
        if !settings.keep_collision_max_dist {
            reward.collision_max_dist_m = model.collision_max_dist_m;
        }
        let tick_s = sim.tick_s();
        let episode_ticks = (settings.duration_s / tick_s).round().max(1.0) as usize;
        let settle_ticks = (settings.settle_s / tick_s).round() as usize;
        let mut trace =
            EpisodeTrace::new(model.spec.legs.len(), tick_s, model.mass_kg, episode_ticks);
        let counted = model.spec.joint_leg_works();
        trace.set_joints(&counted);
        let pose = model.spec.initial_pose_rad();
        let default_reach = model
            .spec
            .joints()
            .zip(&pose)
            .map(|(j, &p)| OutputMap::Clamp.reach(p, j.lower_rad, j.upper_rad))
            .collect();
        Ok(EpisodeRunner {
            trace,
            targets: vec![0.0; sim.num_joints()],
            at_limit: vec![false; sim.num_joints()],
            counted,
            default_reach,
            reward,
            settings,
            settle_ticks,
            episode_ticks,
        })
    }

    pub fn settings(&self) -> &EpisodeSettings {
        &self.settings
    }

    /// The trace of the last episode.
    pub fn trace(&self) -> &EpisodeTrace {
        &self.trace
    }

    /// Runs one episode from a reset simulation. Never panics on bad targets or physics: a
    /// flip or a non-finite state ends the episode with a finite, penalised return.
    pub fn run(
        &mut self,
        sim: &mut Simulation,
        controller: &mut dyn Controller,
        seed: u64,
    ) -> EpisodeResult {
        self.run_observed(sim, controller, seed, &mut |_| {})
    }

    /// As [`run`](Self::run), calling `observe` with the sensors after every counted tick.
    pub fn run_observed(
        &mut self,
        sim: &mut Simulation,
        controller: &mut dyn Controller,
        seed: u64,
        observe: &mut dyn FnMut(&Sensors),
    ) -> EpisodeResult {
        let start = Instant::now();
        sim.reset();
        controller.reset(seed);
        self.trace.clear();
        for _ in 0..self.settle_ticks {
            sim.step();
        }
        let t0 = sim.ticks();
        let steps0 = sim.physics_steps();
        self.targets.copy_from_slice(sim.servo_commands_rad());
        let mut rejected = 0u64;
        let mut termination = Termination::Completed;
        let mut height_sum = 0.0;
        let mut contact_ticks = 0u64;
        for _ in 0..self.episode_ticks {
            controller.targets(sim.sensors(), &mut self.targets);
            rejected +=
                sim.set_targets(&self.targets)
                    .expect("the runner's buffer has one entry per joint") as u64;
            let reach = controller
                .reach()
                .filter(|r| r.len() == self.targets.len())
                .unwrap_or(&self.default_reach);
            for (j, flag) in self.at_limit.iter_mut().enumerate() {
                *flag = self.counted[j] && reach[j].at_limit(self.targets[j]);
            }
            sim.step();
            let s = sim.sensors();
            let time_s = (sim.ticks() - t0) as f64 * sim.tick_s();
            if !s.is_physical() {
                termination = Termination::NonFinite { time_s };
                break;
            }
            self.trace.push(&TickRecord {
                body_position_m: s.body_position_m,
                body_rpy_rad: s.body_rpy_rad,
                foot_in_contact: &s.foot_in_contact,
                foot_velocity_m_s: &s.foot_velocity_m_s,
                min_leg_distance_m: s.min_leg_distance_m,
                legs_touching: s.legs_touching,
                joint_torque_nm: &s.joint_effort_nm,
                joint_velocity_rad_s: &s.joint_velocity_rad_s,
                body_ground_contact: s.body_ground_contact,
                joint_at_limit: &self.at_limit,
                joint_rate_limited: sim.rate_limited(),
            });
            height_sum += s.body_position_m[2];
            contact_ticks += u64::from(s.body_ground_contact);
            observe(s);
            if s.tilt_rad() > self.settings.flip_tilt_rad {
                termination = Termination::Flipped { time_s };
                break;
            }
        }
        let n = self.trace.num_ticks().max(1) as f64;
        let layout = GaitLayout::of(
            &sim.model().spec,
            controller.period_s().unwrap_or(DEFAULT_PERIOD_S),
        );
        let (score, gait) = score_episode(
            &self.trace,
            &self.reward,
            termination,
            &layout,
            &self.settings.gait_criteria,
        );
        EpisodeResult {
            robot: sim.model().spec.name.clone(),
            seed,
            score,
            sim_time_s: (sim.ticks() - t0) as f64 * sim.tick_s(),
            wall_time_s: start.elapsed().as_secs_f64(),
            ticks: sim.ticks() - t0,
            physics_steps: sim.physics_steps() - steps0,
            mean_body_height_m: height_sum / n,
            body_ground_contact_fraction: contact_ticks as f64 / n,
            rejected_targets: rejected,
            gait,
        }
    }
}

/// Everything besides the policy and seed that decides a rollout's result: what a remote
/// episode server (sim_bridge's `run_episode`) needs to reproduce an in-process rollout.
/// Parts left out of the YAML take the defaults (`sim`: the robot's recommended settings).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RolloutSettings {
    pub episode: EpisodeSettings,
    pub sim: Option<SimSettings>,
    pub prerun: crate::gait::Prerun,
}

impl RolloutSettings {
    /// Parses the YAML form (empty text = all defaults) and validates it.
    pub fn from_yaml(text: &str) -> Result<RolloutSettings, SimError> {
        let s: RolloutSettings = if text.trim().is_empty() {
            RolloutSettings::default()
        } else {
            serde_yaml::from_str(text).map_err(|e| SimError::InvalidSetting {
                field: "settings_yaml".into(),
                reason: e.to_string(),
            })?
        };
        s.episode.validate()?;
        if let Some(sim) = &s.sim {
            sim.validate()?;
        }
        s.prerun.validate()?;
        Ok(s)
    }

    pub fn to_yaml(&self) -> String {
        serde_yaml::to_string(self).expect("settings serialise")
    }

    /// Runs one episode of `policy` on a fresh simulation of `model`.
    pub fn run(
        &self,
        model: &RobotModel,
        policy: &cpg_rbf::Policy,
        seed: u64,
    ) -> Result<EpisodeResult, SimError> {
        let sim_settings = self
            .sim
            .clone()
            .unwrap_or_else(|| SimSettings::for_robot(model));
        let mut controller = crate::gait::NetworkController::new(model, policy, self.prerun)?;
        run_episode(model, &sim_settings, &self.episode, &mut controller, seed)
    }
}

/// Builds a simulation and runs one episode.
pub fn run_episode(
    model: &RobotModel,
    sim_settings: &SimSettings,
    settings: &EpisodeSettings,
    controller: &mut dyn Controller,
    seed: u64,
) -> Result<EpisodeResult, SimError> {
    let mut sim = Simulation::new(model, sim_settings.clone())?;
    let mut runner = EpisodeRunner::new(&sim, settings.clone())?;
    Ok(runner.run(&mut sim, controller, seed))
}

/// Runs one episode per `(controller, seed)` job on `threads` threads (0 = all cores),
/// each worker reusing its simulation between episodes (reset). Results are in job order and bit-identical whatever
/// the number of threads (except `wall_time_s`).
pub fn run_parallel<C: Controller + Send>(
    model: &RobotModel,
    sim_settings: &SimSettings,
    settings: &EpisodeSettings,
    jobs: Vec<(C, u64)>,
    threads: usize,
) -> Result<Vec<EpisodeResult>, SimError> {
    // Validate once, so that the workers cannot fail.
    let probe = Simulation::new(model, sim_settings.clone())?;
    EpisodeRunner::new(&probe, settings.clone())?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SimError::InvalidSetting {
            field: "threads".into(),
            reason: e.to_string(),
        })?;
    Ok(pool.install(|| {
        jobs.into_par_iter()
            .map_init(
                // once per rayon work split; building costs ~0.1 ms, an episode ~40-80 ms
                || {
                    let sim =
                        Simulation::new(model, sim_settings.clone()).expect("validated above");
                    let runner =
                        EpisodeRunner::new(&sim, settings.clone()).expect("validated above");
                    (sim, runner)
                },
                |(sim, runner), (mut controller, seed)| runner.run(sim, &mut controller, seed),
            )
            .collect()
    }))
}

//! The same robot in a second engine: MuJoCo (from PyPI) on the same URDF, servo model and
//! declared physics, driven with the same open-loop joint targets, and scored by the same
//! reward and gait report as a rapier episode.
//!
//! [`MujocoJob`] is the job file of the Python side (`tests/python/mujoco_replay.py`, which
//! builds the model with `tests/python/mujoco_robot.py`); [`replay`] runs it and returns one
//! [`ReplayTrace`] per episode; [`ReplayTrace::score`] turns a trace into the core's
//! [`EpisodeScore`] and [`GaitReport`]. The CPG-RBF network is open loop (it reads no
//! sensor), so replaying its targets is running the policy.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use cpg_rbf::gait::{GaitLayout, GaitReport};
use cpg_rbf::output::JointReach;
use cpg_rbf::reward::{EpisodeScore, EpisodeTrace, Termination, TickRecord, score_episode};
use robot_model::RobotModel;
use serde::{Deserialize, Serialize};

use crate::episode::{Controller, EpisodeSettings};
use crate::error::SimError;
use crate::gait::NetworkController;
use crate::sim::{SimSettings, Simulation};

/// MuJoCo's physics step for replays, s (fine enough that its result does not depend on
/// it).
pub const REPLAY_DT_S: f64 = 1.0 / 480.0;

/// The environment variable naming a Python that imports `mujoco` and `numpy`.
pub const PYTHON_ENV: &str = "CPG_RBF_SIM_PYTHON";

/// The workspace's `tests/python` folder, where the MuJoCo scripts live.
pub fn scripts_dir() -> PathBuf {
    cpg_rbf::workspace_root().join("tests/python")
}

/// A Python with `mujoco` and `numpy`: `$CPG_RBF_SIM_PYTHON`, else `<repo>/.venv-sim`,
/// else `python3`; `None` if none imports them.
pub fn python() -> Option<PathBuf> {
    let repo = cpg_rbf::workspace_root();
    [
        std::env::var_os(PYTHON_ENV).map(PathBuf::from),
        Some(repo.join(".venv-sim/bin/python")),
        Some(PathBuf::from("python3")),
    ]
    .into_iter()
    .flatten()
    .find(|p| {
        Command::new(p)
            .args(["-c", "import mujoco, numpy"])
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

/// What to say when [`python`] finds none: where it looked and what to install.
pub fn python_not_found() -> String {
    format!(
        "no Python with mujoco and numpy (${PYTHON_ENV}, <repo>/.venv-sim or python3; \
         install tests/python/sim_requirements.txt, as tests/run_all.sh does)"
    )
}

/// One episode to replay: its seed and one target row (rad, joint order) per tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplayEpisode {
    pub seed: u64,
    pub targets_rad: Vec<Vec<f64>>,
}

/// The job file of the MuJoCo scripts (field meanings: tests/python/mujoco_robot.py).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MujocoJob {
    pub urdf: PathBuf,
    pub base_link: String,
    pub control_hz: f64,
    pub physics_dt_s: f64,
    pub settle_ticks: usize,
    /// The base's spawn height: rapier's (lowest shape `spawn_clearance_m` above the floor).
    pub base_z_m: f64,
    pub joints: Vec<String>,
    pub initial_rad: Vec<f64>,
    pub kp: Vec<f64>,
    pub kd: Vec<f64>,
    pub torque_nm: Vec<f64>,
    pub no_load_rad_s: Vec<f64>,
    pub speed_rad_s: Vec<f64>,
    pub armature_kg_m2: Vec<f64>,
    pub friction: f64,
    pub joint_damping_nm_s_per_rad: f64,
    pub base_angular_damping_nm_s_per_rad: f64,
    pub contact_distance_m: f64,
    /// Two legs' shapes closer than this are measured (the leg-to-leg distance of the
    /// collision term and of "legs touching"), m: twice the robot's `collision_max_dist_m`,
    /// where the term is down to 1e-6.
    pub leg_distance_margin_m: f64,
    pub flip_tilt_rad: f64,
    /// Link name -> leg index, for every link below a leg joint (collision filtering).
    pub leg_of_body: BTreeMap<String, usize>,
    /// Per leg: its foot link and the radius of the foot's sphere, m.
    pub feet: Vec<String>,
    pub foot_radius_m: Vec<f64>,
    /// The links welded to the base (body-ground contact).
    pub body_links: Vec<String>,
    pub episodes: Vec<ReplayEpisode>,
}

impl MujocoJob {
    /// The job for `model` with rapier's `settings` (friction, damping, contact distance),
    /// the episode's settle time and flip limit, MuJoCo stepping at `physics_dt_s`.
    pub fn new(
        model: &RobotModel,
        settings: &SimSettings,
        episode: &EpisodeSettings,
        physics_dt_s: f64,
    ) -> Result<MujocoJob, SimError> {
        let sim = Simulation::new(model, settings.clone())?;
        let joint_child: BTreeMap<&str, &str> = model
            .urdf
            .joints
            .iter()
            .map(|j| (j.name.as_str(), j.child.link.as_str()))
            .collect();
        let children_of = |link: &str| -> Vec<String> {
            model
                .urdf
                .joints
                .iter()
                .filter(|j| j.parent.link == link)
                .map(|j| j.child.link.clone())
                .collect()
        };
        let mut leg_of_body = BTreeMap::new();
        for (i, leg) in model.spec.legs.iter().enumerate() {
            // Everything below the leg's first joint belongs to the leg.
            let mut stack = vec![joint_child[leg.joints[0].name.as_str()].to_string()];
            while let Some(link) = stack.pop() {
                stack.extend(children_of(&link));
                leg_of_body.insert(link, i);
            }
        }
        let body_links = model
            .urdf
            .links
            .iter()
            .map(|l| l.name.clone())
            .filter(|l| !leg_of_body.contains_key(l))
            .collect();
        let foot_radius_m = model
            .foot_links
            .iter()
            .map(|f| {
                model
                    .urdf
                    .links
                    .iter()
                    .find(|l| &l.name == f)
                    .and_then(|l| {
                        l.collision.iter().find_map(|c| match c.geometry {
                            robot_model::urdf_rs::Geometry::Sphere { radius } => Some(radius),
                            _ => None,
                        })
                    })
                    .unwrap_or(0.0)
            })
            .collect();
        let a = &model.actuators;
        Ok(MujocoJob {
            urdf: model
                .urdf_path
                .canonicalize()
                .unwrap_or_else(|_| model.urdf_path.clone()),
            base_link: model.base_link.clone(),
            control_hz: settings.control_hz,
            physics_dt_s,
            settle_ticks: (episode.settle_s * settings.control_hz).round() as usize,
            base_z_m: sim.sensors().body_position_m[2],
            joints: model
                .spec
                .joint_names()
                .into_iter()
                .map(String::from)
                .collect(),
            initial_rad: model.spec.initial_pose_rad(),
            kp: a.iter().map(|a| a.stiffness_nm_per_rad).collect(),
            kd: a.iter().map(|a| a.damping_nm_s_per_rad).collect(),
            torque_nm: a.iter().map(|a| a.torque_limit_nm).collect(),
            no_load_rad_s: a.iter().map(|a| a.no_load_speed_rad_s).collect(),
            speed_rad_s: a.iter().map(|a| a.speed_limit_rad_s).collect(),
            armature_kg_m2: a.iter().map(|a| a.armature_kg_m2).collect(),
            friction: settings.ground_friction,
            joint_damping_nm_s_per_rad: settings.joint_damping_nm_s_per_rad,
            base_angular_damping_nm_s_per_rad: settings.base_angular_damping_nm_s_per_rad,
            contact_distance_m: settings.contact_distance_m,
            leg_distance_margin_m: 2.0 * model.collision_max_dist_m,
            flip_tilt_rad: episode.flip_tilt_rad,
            leg_of_body,
            feet: model.foot_links.clone(),
            foot_radius_m,
            body_links,
            episodes: Vec::new(),
        })
    }
}

/// What MuJoCo recorded of one episode, per counted tick.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ReplayTrace {
    pub seed: u64,
    pub ticks: usize,
    /// Simulated time at which the body tilted past the flip limit (or the state became
    /// non-finite), s; `None` for a full episode.
    pub flipped_at_s: Option<f64>,
    pub body_position_m: Vec<[f64; 3]>,
    pub body_rpy_rad: Vec<[f64; 3]>,
    pub foot_in_contact: Vec<Vec<bool>>,
    pub foot_velocity_m_s: Vec<Vec<[f64; 3]>>,
    pub body_ground_contact: Vec<bool>,
    pub power_w: Vec<f64>,
    pub joint_rate_limited: Vec<Vec<bool>>,
    /// Smallest distance between two different legs' shapes, m; `None` when none are
    /// closer than the job's `leg_distance_margin_m`.
    pub min_leg_distance_m: Vec<Option<f64>>,
    /// Two different legs touch (at most the job's `contact_distance_m` apart).
    pub legs_touching: Vec<bool>,
}

#[derive(Debug, Deserialize)]
struct ReplayOutput {
    mujoco_version: String,
    episodes: Vec<ReplayTrace>,
}

/// Runs the job with `python` (see [`python`]); the MuJoCo version and one trace per episode.
pub fn replay(python: &Path, job: &MujocoJob) -> Result<(String, Vec<ReplayTrace>), SimError> {
    let fail = |reason: String| SimError::InvalidSetting {
        field: "mujoco".into(),
        reason,
    };
    // One file per call: calls may run in parallel (threads of one process, processes).
    static CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = std::env::temp_dir().join(format!("mujoco_job_{}_{n}.json", std::process::id()));
    std::fs::write(&path, serde_json::to_vec(job).expect("a job serialises"))
        .map_err(|e| fail(format!("writing {}: {e}", path.display())))?;
    let script = scripts_dir().join("mujoco_replay.py");
    let out = Command::new(python)
        .arg(&script)
        .arg(&path)
        .output()
        .map_err(|e| fail(format!("running {}: {e}", python.display())))?;
    let _ = std::fs::remove_file(&path);
    if !out.status.success() {
        return Err(fail(format!(
            "{} failed: {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr)
        )));
    }
    let r: ReplayOutput = serde_json::from_slice(&out.stdout)
        .map_err(|e| fail(format!("{} printed no trace: {e}", script.display())))?;
    if r.episodes.len() != job.episodes.len() {
        return Err(fail(format!(
            "{} episodes back for {} sent",
            r.episodes.len(),
            job.episodes.len()
        )));
    }
    Ok((r.mujoco_version, r.episodes))
}

impl ReplayTrace {
    /// Scores the trace with the core's reward and gait report, as the rapier runner scores
    /// an episode: `targets_rad` the replayed targets (for "at a limit", with the
    /// controller's `reach`), `layout` the robot's legs and stride period. The leg-to-leg
    /// distance is MuJoCo's exact one between the shapes (rapier's collision term takes
    /// each link as a capsule).
    pub fn score(
        &self,
        model: &RobotModel,
        episode: &EpisodeSettings,
        targets_rad: &[Vec<f64>],
        reach: &[JointReach],
        layout: &GaitLayout,
        tick_s: f64,
    ) -> (EpisodeScore, GaitReport) {
        let nf = model.spec.legs.len();
        let nj = model.spec.num_joints();
        let mut trace = EpisodeTrace::new(nf, tick_s, model.mass_kg, self.ticks);
        let counted = model.spec.joint_leg_works();
        trace.set_joints(&counted);
        for t in 0..self.ticks {
            let at_limit: Vec<bool> = (0..nj)
                .map(|j| counted[j] && targets_rad.get(t).is_some_and(|r| reach[j].at_limit(r[j])))
                .collect();
            let leg_distance_m = self
                .min_leg_distance_m
                .get(t)
                .copied()
                .flatten()
                .unwrap_or(f64::INFINITY);
            // The trace records power, not torque and speed: one "joint" carrying it.
            trace.push(&TickRecord {
                body_position_m: self.body_position_m[t],
                body_rpy_rad: self.body_rpy_rad[t],
                foot_in_contact: &self.foot_in_contact[t],
                foot_velocity_m_s: &self.foot_velocity_m_s[t],
                min_leg_distance_m: leg_distance_m,
                legs_touching: self.legs_touching.get(t).copied().unwrap_or(false),
                joint_torque_nm: &[self.power_w[t]],
                joint_velocity_rad_s: &[1.0],
                body_ground_contact: self.body_ground_contact[t],
                joint_at_limit: &at_limit,
                joint_rate_limited: &self.joint_rate_limited[t],
            });
        }
        let mut reward = episode.reward.clone();
        if !episode.keep_collision_max_dist {
            reward.collision_max_dist_m = model.collision_max_dist_m;
        }
        let termination = match self.flipped_at_s {
            None => Termination::Completed,
            Some(time_s) => Termination::Flipped { time_s },
        };
        score_episode(&trace, &reward, termination, layout, &episode.gait_criteria)
    }
}

/// The targets (rad, joint order) `controller` gives over `ticks` ticks after `reset(seed)`
/// (it must be open loop: it is given the standing simulation's sensors throughout).
pub fn record_targets(
    model: &RobotModel,
    controller: &mut dyn Controller,
    seed: u64,
    ticks: usize,
) -> Result<Vec<Vec<f64>>, SimError> {
    let sim = Simulation::new(model, SimSettings::default())?;
    controller.reset(seed);
    let mut t = model.spec.initial_pose_rad();
    Ok((0..ticks)
        .map(|_| {
            controller.targets(sim.sensors(), &mut t);
            t.clone()
        })
        .collect())
}

/// `controller`'s episodes of `seeds` in MuJoCo: the targets it gives in rapier's
/// standing simulation (open loop, [`record_targets`]) replayed at [`REPLAY_DT_S`] with
/// `settings`' physics, scored by the same reward and gait report as a rapier episode.
/// One Python process for all seeds; results in the order of `seeds`.
pub fn replay_episodes(
    python: &Path,
    model: &RobotModel,
    controller: &NetworkController,
    settings: &SimSettings,
    episode: &EpisodeSettings,
    seeds: &[u64],
) -> Result<Vec<(EpisodeScore, GaitReport)>, SimError> {
    let mut job = MujocoJob::new(model, settings, episode, REPLAY_DT_S)?;
    let ticks = (episode.duration_s * settings.control_hz).round() as usize;
    for &seed in seeds {
        let mut c = controller.clone();
        job.episodes.push(ReplayEpisode {
            seed,
            targets_rad: record_targets(model, &mut c, seed, ticks)?,
        });
    }
    let (_, traces) = replay(python, &job)?;
    let net = controller.network();
    let layout = GaitLayout::of(&model.spec, 1.0 / net.frequency_hz());
    let tick_s = 1.0 / settings.control_hz;
    Ok(traces
        .iter()
        .zip(&job.episodes)
        .map(|(trace, e)| trace.score(model, episode, &e.targets_rad, net.reach(), &layout, tick_s))
        .collect())
}

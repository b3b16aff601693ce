//! `~/run_episode` (cpg_rbf_msgs/srv/RunEpisode): one headless episode of a policy on a
//! simulation of its own (never the live one), with legged_sim's `EpisodeRunner` and
//! `NetworkController`, exactly as the in-process trainer runs it. This is what the PI^BB
//! trainer node calls over DDS:
//! `ros2 service call /sim_bridge/run_episode cpg_rbf_msgs/srv/RunEpisode "{policy: {...}, seed: 1, duration_s: 5.0}"`.
//!
//! The request's `settings_yaml` (legged_sim's `RolloutSettings`: `episode`, `sim`,
//! `prerun`; parts left out take the defaults, `sim` left out = this node's `physics.*`
//! parameters, whose `substeps` and `pgs_iterations` 0 are the robot's recommendation)
//! decides the rollout, so that a DDS rollout equals the in-process one; a non-zero
//! `duration_s` overrides the episode length. The episode's robot is the policy's (`policy.robot`, a robot folder: a
//! `morf_d` policy runs on MORF-D whatever robot the live simulation shows). Simulations
//! are built once per robot and physics and reset between episodes (bit-identical to a
//! fresh build). Bad requests (policy, settings, duration) answer `success: false` with
//! the reason and `termination: error`.

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use cpg_rbf_msgs::srv::{RunEpisode, RunEpisodeRequest, RunEpisodeResponse};
use legged_sim::{
    EpisodeResult, EpisodeRunner, RobotModel, RolloutSettings, SimSettings, Simulation,
    gait::NetworkController,
};
use robot_bridge::ServiceCall;
use tokio::sync::mpsc;

/// Settings of `~/run_episode` (parameters `physics.*`, `episode.*`).
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeServiceSettings {
    /// Physics when a request's settings give no `sim` part: the live simulation's,
    /// `substeps` and `pgs_iterations` 0 = the episode robot's recommendation.
    pub physics: SimSettings,
    /// Longest episode a request may ask for, s (keeps one request from holding the
    /// server for hours).
    pub max_duration_s: f64,
    /// Episodes run at the same time (each on its own thread and simulation).
    pub workers: usize,
}

impl Default for EpisodeServiceSettings {
    fn default() -> Self {
        EpisodeServiceSettings {
            physics: SimSettings {
                substeps: 0,
                pgs_iterations: 0,
                ..SimSettings::default()
            },
            max_duration_s: 120.0,
            workers: 1,
        }
    }
}

/// Models and simulations reused across episodes (keyed by robot and physics).
#[derive(Default)]
struct Pool {
    models: HashMap<String, RobotModel>,
    sims: HashMap<String, Vec<Simulation>>,
}

/// Longest `settings_yaml` a request may carry, bytes (the shipped experiments send about
/// 1 kB; a bound keeps one request from costing a large YAML parse).
pub const MAX_SETTINGS_YAML_BYTES: usize = 64 * 1024;

/// The sizes in a request, checked before anything in it is copied or parsed: the policy
/// (`ros_glue::convert::check_policy_msg_size`: names, groups, roles, weights) and
/// `settings_yaml` ([`MAX_SETTINGS_YAML_BYTES`]). The error names the field and the limit.
pub fn check_request_size(request: &RunEpisodeRequest) -> Result<(), String> {
    ros_glue::convert::check_policy_msg_size(&request.policy).map_err(|e| e.to_string())?;
    let n = request.settings_yaml.len();
    if n > MAX_SETTINGS_YAML_BYTES {
        return Err(format!(
            "settings_yaml: {n} bytes, longer than the limit {MAX_SETTINGS_YAML_BYTES}"
        ));
    }
    Ok(())
}

/// The rollout settings of a request: its `settings_yaml` (legged_sim::RolloutSettings:
/// `episode`, `sim`, `prerun`; empty = defaults), `duration_s` overriding the episode
/// length unless 0.
pub fn request_settings(
    request: &RunEpisodeRequest,
    max_duration_s: f64,
) -> Result<RolloutSettings, String> {
    let mut settings =
        RolloutSettings::from_yaml(&request.settings_yaml).map_err(|e| e.to_string())?;
    if request.duration_s != 0.0 {
        if !(request.duration_s.is_finite() && request.duration_s > 0.0) {
            return Err(format!(
                "duration_s {} must be > 0 (or 0: as in settings_yaml)",
                request.duration_s
            ));
        }
        settings.episode.duration_s = request.duration_s;
    }
    if settings.episode.duration_s > max_duration_s {
        return Err(format!(
            "duration_s {} is longer than this server's limit {max_duration_s} s (parameter episode.max_duration_s)",
            settings.episode.duration_s
        ));
    }
    settings.episode.validate().map_err(|e| e.to_string())?;
    Ok(settings)
}

/// Runs one episode for a request; `Err` is the reason for `success: false`.
fn run_one(
    pool: &Mutex<Pool>,
    service: &EpisodeServiceSettings,
    request: &RunEpisodeRequest,
) -> Result<EpisodeResult, String> {
    check_request_size(request)?;
    let settings = request_settings(request, service.max_duration_s)?;
    let (name, policy) = ros_glue::convert::policy_from_msg(&request.policy).map_err(|e| {
        format!(
            "policy `{}`: {e}",
            ros_glue::names::shown(&request.policy.name)
        )
    })?;
    let robot = policy.robot.clone();
    let model = {
        let mut p = pool.lock().unwrap_or_else(|e| e.into_inner());
        match p.models.get(&robot) {
            Some(m) => m.clone(),
            None => {
                let m = RobotModel::load_by_name(&robot)
                    .map_err(|e| format!("policy `{name}` is for robot `{robot}`: {e}"))?;
                p.models.insert(robot.clone(), m.clone());
                m
            }
        }
    };
    let mut controller = NetworkController::new(&model, &policy, settings.prerun)
        .map_err(|e| format!("policy `{name}` does not fit robot `{robot}`: {e}"))?;
    let sim_settings = match &settings.sim {
        Some(s) => s.clone(),
        None => episode_sim_settings(&service.physics, &model),
    };
    let key = format!("{robot} {sim_settings:?}");
    let pooled = pool
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .sims
        .get_mut(&key)
        .and_then(Vec::pop);
    let mut sim = match pooled {
        Some(s) => s,
        None => Simulation::new(&model, sim_settings).map_err(|e| e.to_string())?,
    };
    let result = EpisodeRunner::new(&sim, settings.episode)
        .map(|mut runner| runner.run(&mut sim, &mut controller, request.seed))
        .map_err(|e| e.to_string());
    pool.lock()
        .unwrap_or_else(|e| e.into_inner())
        .sims
        .entry(key)
        .or_default()
        .push(sim);
    result
}

/// The physics an episode of `model` runs with: the node's, with `substeps` and
/// `pgs_iterations` 0 replaced by the robot's recommendation (as `SimSettings::for_robot`).
pub fn episode_sim_settings(physics: &SimSettings, model: &RobotModel) -> SimSettings {
    let mut s = physics.clone();
    let recommended = SimSettings::for_robot(model);
    if s.substeps == 0 {
        s.substeps = recommended.substeps;
    }
    if s.pgs_iterations == 0 {
        s.pgs_iterations = recommended.pgs_iterations;
    }
    s
}

/// The response for a result (ros_glue's conversion, with a summary message).
pub fn response(result: &EpisodeResult) -> RunEpisodeResponse {
    let s = &result.score;
    let mut r = ros_glue::convert::episode_response(
        s,
        Some(&result.gait),
        result.sim_time_s,
        result.wall_time_s,
    );
    r.message = format!(
        "{}: {:.3} m in {:.2} s, return {:.4} ({})",
        result.robot, s.distance_m, result.sim_time_s, s.return_value, r.termination
    );
    r
}

fn failure(message: String) -> RunEpisodeResponse {
    RunEpisodeResponse {
        success: false,
        message,
        termination: "error".into(),
        ..RunEpisodeResponse::default()
    }
}

/// Requests waiting for a free slot, at most (the rest are refused at once, so that a
/// flood of requests cannot grow the queue without bound).
pub const MAX_QUEUED: usize = 4096;

/// Waiting items of several callers, handed out in turn: one of each caller with items
/// waiting, then again (round-robin; first come first served within a caller). Callers
/// that share a worker (several trainers on one pool) each get an equal part of its slots
/// while they all wait, whatever number of requests each sends.
#[derive(Debug)]
pub struct FairQueue<K, T> {
    waiting: HashMap<K, std::collections::VecDeque<T>>,
    /// Callers with items waiting, in the order they are served next.
    turn: std::collections::VecDeque<K>,
    len: usize,
}

impl<K: Clone + Eq + std::hash::Hash, T> Default for FairQueue<K, T> {
    fn default() -> Self {
        FairQueue {
            waiting: HashMap::new(),
            turn: std::collections::VecDeque::new(),
            len: 0,
        }
    }
}

impl<K: Clone + Eq + std::hash::Hash, T> FairQueue<K, T> {
    /// Adds `item` of `caller`; a caller with nothing waiting goes to the end of the turn.
    pub fn push(&mut self, caller: K, item: T) {
        let queue = self.waiting.entry(caller.clone()).or_default();
        if queue.is_empty() {
            self.turn.push_back(caller);
        }
        queue.push_back(item);
        self.len += 1;
    }

    /// The oldest item of the caller whose turn it is.
    pub fn pop(&mut self) -> Option<T> {
        let caller = self.turn.pop_front()?;
        let queue = self.waiting.get_mut(&caller)?;
        let item = queue.pop_front();
        if queue.is_empty() {
            self.waiting.remove(&caller);
        } else {
            self.turn.push_back(caller);
        }
        self.len -= usize::from(item.is_some());
        item
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// Serves the calls arriving on `calls` until the channel closes: each on a blocking
/// thread, at most `settings.workers` at once.
pub async fn serve(
    calls: mpsc::Receiver<ServiceCall<RunEpisode>>,
    settings: EpisodeServiceSettings,
) {
    serve_counting(calls, settings, Arc::new(AtomicUsize::new(0))).await
}

/// [`serve`], keeping in `busy` the number of episodes running. Calls beyond the free
/// slots wait in a [`FairQueue`] by caller (the client that sent them): when a slot frees,
/// the next caller in turn gets it, so trainers sharing this worker get equal parts of it.
/// More than [`MAX_QUEUED`] waiting: refused at once.
pub async fn serve_counting(
    mut calls: mpsc::Receiver<ServiceCall<RunEpisode>>,
    settings: EpisodeServiceSettings,
    busy: Arc<AtomicUsize>,
) {
    let pool = Arc::new(Mutex::new(Pool::default()));
    let settings = Arc::new(settings);
    let slots = settings.workers.max(1);
    let mut queue = FairQueue::default();
    let (done_tx, mut done_rx) = mpsc::unbounded_channel::<()>();
    let mut running = 0usize;
    loop {
        while running < slots {
            let Some(call) = queue.pop() else { break };
            running += 1;
            start_episode(call, &pool, &settings, done_tx.clone());
        }
        // Only here, so that a slot handed from one episode to the next is never seen free.
        busy.store(running, Ordering::SeqCst);
        tokio::select! {
            call = calls.recv() => {
                let Some(call) = call else { break };
                // Too large, or too many waiting: refused at once, without copying it.
                let refused = check_request_size(&call.request).err().or_else(|| {
                    (queue.len() >= MAX_QUEUED)
                        .then(|| format!("{MAX_QUEUED} requests already wait for this worker"))
                });
                if let Some(reason) = refused {
                    log::warn!("run_episode refused: {reason}");
                    let mut response = failure(reason);
                    response.policy_name = ros_glue::names::shown(&call.request.policy.name);
                    response.seed = call.request.seed;
                    call.reply(response);
                    continue;
                }
                queue.push(call.caller(), call);
            }
            Some(()) = done_rx.recv() => running -= 1,
        }
    }
}

/// Runs `call` on a blocking thread, answers it and says so on `done`.
fn start_episode(
    call: ServiceCall<RunEpisode>,
    pool: &Arc<Mutex<Pool>>,
    settings: &Arc<EpisodeServiceSettings>,
    done: mpsc::UnboundedSender<()>,
) {
    let (pool, settings) = (Arc::clone(pool), Arc::clone(settings));
    tokio::spawn(async move {
        let request = call.request.clone();
        let (policy_name, seed, robot) = (
            request.policy.name.clone(),
            request.seed,
            request.policy.robot.clone(),
        );
        let outcome =
            tokio::task::spawn_blocking(move || run_one(&pool, &settings, &request)).await;
        let _ = done.send(());
        let mut response = match outcome {
            // Ran on the policy's robot folder (run_one loads that one).
            Ok(Ok(result)) => RunEpisodeResponse {
                robot,
                ..response(&result)
            },
            Ok(Err(reason)) => {
                log::warn!("run_episode refused: {reason}");
                failure(reason)
            }
            Err(e) => failure(format!("the episode failed: {e}")),
        };
        response.policy_name = policy_name;
        response.seed = seed;
        call.reply(response);
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fair_queue_serves_callers_in_turn_and_each_in_order() {
        let mut q = FairQueue::default();
        // a sends 4 before b sends 2 and c 1: served a b c a b a a, not a a a a b b c.
        for k in 0..4 {
            q.push("a", ("a", k));
        }
        q.push("b", ("b", 0));
        q.push("b", ("b", 1));
        q.push("c", ("c", 0));
        assert_eq!(q.len(), 7);
        let mut order = Vec::new();
        for _ in 0..3 {
            order.push(q.pop().unwrap());
        }
        // A caller that comes back after emptying its queue waits for its turn.
        q.push("c", ("c", 1));
        while let Some(x) = q.pop() {
            order.push(x);
        }
        assert_eq!(
            order,
            [
                ("a", 0),
                ("b", 0),
                ("c", 0),
                ("a", 1),
                ("b", 1),
                ("c", 1),
                ("a", 2),
                ("a", 3)
            ]
        );
        assert!(q.is_empty());
        assert_eq!(q.pop(), None);
    }

    #[test]
    fn zero_substeps_and_sweeps_take_the_robots_recommendation_others_are_kept() {
        let laikago = RobotModel::load_by_name("laikago").expect("shipped robot");
        let node_default = EpisodeServiceSettings::default().physics;
        let s = episode_sim_settings(&node_default, &laikago);
        assert_eq!(s, SimSettings::for_robot(&laikago));
        assert_eq!((s.substeps, s.pgs_iterations), (1, 16));
        let given = SimSettings {
            substeps: 4,
            pgs_iterations: 3,
            ..SimSettings::default()
        };
        assert_eq!(episode_sim_settings(&given, &laikago), given);
    }
}

//! The `pibb_trainer` node: PI^BB training (the `pibb_training` library) as a ROS 2 action,
//! with the rollouts of each iteration run by episode servers over DDS (sim_bridge's
//! `~/run_episode`, cpg_rbf_msgs/srv/RunEpisode) or in-process.
//!
//! ```text
//! ros2 action send_goal /pibb_trainer/train cpg_rbf_msgs/action/Train \
//!     "{experiment_yaml_path: config/experiments/morf_indirect.yaml, iterations: 20}" --feedback
//! ```
//!
//! Parameters: `runs_dir` (runs), `backend` (`dds` or `local`), `episode_servers` (RunEpisode
//! service names, default `[/sim_bridge/run_episode]`; several servers share the rollouts
//! of an iteration), `episode_timeout_s` (60: a rollout not answered by then is sent again,
//! once), `threads` (local backend; 0 = all cores), `experiment` (a file to train at start
//! without waiting for a goal; empty = wait for goals). Results are bit-identical whatever
//! the backend: the servers get the experiment's `legged_sim::RolloutSettings`.

pub mod scheduler;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use cpg_rbf_msgs::action::{Train, TrainFeedback, TrainGoal, TrainResult};
use cpg_rbf_msgs::srv::{RunEpisode, RunEpisodeRequest, RunEpisodeResponse};
use pibb_training::{
    EpisodeBackend, EpisodeJob, Experiment, IterationEvent, LocalBackend, ProgressMode, Rollout,
    RunOptions, TrainError,
};
use ros_glue::RosNode;
use ros_glue::convert::{episode_from_response, policy_to_msg};
use ros_glue::ros2_client::action::{AsyncActionServer, GoalEndStatus};
use ros_glue::ros2_client::service::Client;

type EpisodeClient = Client<RunEpisodeRequest, RunEpisodeResponse>;

/// Rollouts over DDS: each job is a RunEpisode request to one of the servers (round
/// robin); all of an iteration's requests are in flight at once and answered replies are
/// matched by request id. Unanswered requests are sent again once after the timeout.
pub struct DdsBackend {
    handle: tokio::runtime::Handle,
    servers: Vec<(String, EpisodeClient)>,
    settings_yaml: String,
    timeout: Duration,
}

impl std::fmt::Debug for DdsBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names: Vec<&str> = self.servers.iter().map(|(n, _)| n.as_str()).collect();
        f.debug_struct("DdsBackend")
            .field("servers", &names)
            .field("timeout", &self.timeout)
            .finish()
    }
}

impl DdsBackend {
    /// `servers`: (service name, client); `settings_yaml`: the experiment's
    /// `RolloutSettings`. Must be used from a blocking thread of `handle`'s runtime.
    pub fn new(
        handle: tokio::runtime::Handle,
        servers: Vec<(String, EpisodeClient)>,
        settings_yaml: String,
        timeout: Duration,
    ) -> DdsBackend {
        DdsBackend {
            handle,
            servers,
            settings_yaml,
            timeout,
        }
    }

    async fn run_async(&self, jobs: &[EpisodeJob]) -> Result<Vec<Rollout>, TrainError> {
        let backend_error = |reason: String| TrainError::InvalidSetting {
            field: "episode_servers".into(),
            reason,
        };
        if self.servers.is_empty() {
            return Err(backend_error("no episode server configured".into()));
        }
        let mut results: Vec<Option<Rollout>> = vec![None; jobs.len()];
        for attempt in 0..2 {
            // (server index, request id, job index) of the requests in flight
            let mut pending = Vec::new();
            for (j, job) in jobs
                .iter()
                .enumerate()
                .filter(|(j, _)| results[*j].is_none())
            {
                let s = (j + attempt) % self.servers.len();
                let request = RunEpisodeRequest {
                    policy: policy_to_msg(&format!("rollout_{j}"), &job.policy),
                    seed: job.seed,
                    duration_s: 0.0,
                    settings_yaml: self.settings_yaml.clone(),
                };
                let id = self.servers[s]
                    .1
                    .async_send_request(request)
                    .await
                    .map_err(|e| {
                        backend_error(format!("{}: cannot send: {e:?}", self.servers[s].0))
                    })?;
                pending.push((s, id, j));
            }
            let deadline = Instant::now() + self.timeout;
            while !pending.is_empty() && Instant::now() < deadline {
                let mut got_any = false;
                for (s, (name, client)) in self.servers.iter().enumerate() {
                    while let Some((id, response)) = client
                        .receive_response()
                        .map_err(|e| backend_error(format!("{name}: {e:?}")))?
                    {
                        got_any = true;
                        if let Some(k) = pending.iter().position(|p| p.0 == s && p.1 == id) {
                            let j = pending.swap_remove(k).2;
                            let (score, gait, sim_time_s) = episode_from_response(&response)
                                .map_err(|reason| {
                                    backend_error(format!("{name}: rollout {j}: {reason}"))
                                })?;
                            results[j] = Some(Rollout {
                                score,
                                gait,
                                sim_time_s,
                            });
                        }
                    }
                }
                if !got_any {
                    tokio::time::sleep(Duration::from_millis(1)).await;
                }
            }
            if pending.is_empty() {
                break;
            }
            log::warn!(
                "{} rollouts unanswered after {:?}; sending them again",
                pending.len(),
                self.timeout
            );
        }
        results
            .into_iter()
            .enumerate()
            .map(|(j, r)| r.ok_or_else(|| backend_error(format!("rollout {j} was never answered"))))
            .collect()
    }
}

impl EpisodeBackend for DdsBackend {
    fn run_batch(&mut self, jobs: &[EpisodeJob]) -> Result<Vec<Rollout>, TrainError> {
        self.handle.block_on(self.run_async(jobs))
    }
}

/// How rollouts are run.
#[derive(Debug, Clone, PartialEq)]
pub enum Backend {
    Dds {
        servers: Vec<String>,
        timeout: Duration,
    },
    Local {
        threads: usize,
    },
}

/// What a training request produced.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainOutcome {
    pub best_return: f64,
    pub best_policy_path: PathBuf,
    pub iterations: u64,
}

/// Trains every repeat of the experiment at `path` (iterations overridden when non-zero),
/// on a blocking thread; `on_iteration` sees every committed iteration.
pub async fn train(
    node: &mut RosNode,
    backend: &Backend,
    runs_dir: PathBuf,
    path: PathBuf,
    iterations: u64,
    on_iteration: pibb_training::Observer,
) -> Result<TrainOutcome> {
    let mut exp = Experiment::load(&path)?;
    if iterations > 0 {
        exp.iterations = iterations;
        exp.validate().map_err(|e| e.in_file(&path))?;
    }
    let robot = exp.load_robot()?;
    let opts = RunOptions {
        runs_dir,
        progress: ProgressMode::Plain,
        stop_after: None,
        observer: Some(on_iteration),
    };
    let mut boxed: Box<dyn EpisodeBackend + Send> = match backend {
        Backend::Local { threads } => Box::new(LocalBackend::new(
            robot.clone(),
            exp.sim_settings(&robot),
            exp.episode.clone(),
            exp.prerun.clone(),
            *threads,
        )?),
        Backend::Dds { servers, timeout } => {
            let mut clients = Vec::new();
            for name in servers {
                let client = node.client::<RunEpisode>(name)?;
                // Discovery takes well under a second on one host; wait up to the episode
                // timeout (5..30 s) before calling a server missing.
                let wait = (*timeout).clamp(Duration::from_secs(5), Duration::from_secs(30));
                node.wait_for_service(&client, wait)
                    .await
                    .with_context(|| format!("episode server {name}"))?;
                clients.push((name.clone(), client));
            }
            let yaml = exp.rollout_settings(&robot).to_yaml();
            Box::new(DdsBackend::new(
                tokio::runtime::Handle::current(),
                clients,
                yaml,
                *timeout,
            ))
        }
    };
    let exp2 = exp.clone();
    let summaries = tokio::task::spawn_blocking(move || {
        pibb_training::train_with(&exp2, boxed.as_mut(), &robot, &opts)
    })
    .await
    .context("the training thread")??;
    let best = summaries
        .iter()
        .filter(|s| s.best_return.is_some())
        .max_by(|a, b| {
            a.best_return
                .unwrap_or(f64::MIN)
                .total_cmp(&b.best_return.unwrap_or(f64::MIN))
        })
        .context("no run produced a policy")?;
    Ok(TrainOutcome {
        best_return: best.best_return.unwrap_or(f64::NAN),
        best_policy_path: best.dir.join("best_policy.yaml"),
        iterations: best.iterations_done,
    })
}

/// The node: `pibb_trainer [--ros-args ...]`.
pub async fn run() -> Result<()> {
    let mut node = RosNode::builder("pibb_trainer")
        .build()
        .context("starting the node")?;
    let p = node.params();
    let runs_dir: String = p
        .declare(
            "runs_dir",
            "runs".to_string(),
            "where training runs are written",
        )
        .get()?;
    let backend_name: String = p
        .declare(
            "backend",
            "dds".to_string(),
            "dds (episode servers over DDS) or local (in-process)",
        )
        .read_only()
        .validate(|v: &String| {
            if v == "dds" || v == "local" {
                Ok(())
            } else {
                Err(format!("{v:?} is not dds or local"))
            }
        })
        .get()?;
    let servers: Vec<String> = p
        .declare(
            "episode_servers",
            vec!["/sim_bridge/run_episode".to_string()],
            "RunEpisode services that run the rollouts (dds backend)",
        )
        .read_only()
        .get()?;
    let timeout_s: f64 = p
        .declare(
            "episode_timeout_s",
            60.0,
            "seconds before an unanswered rollout is sent again",
        )
        .range(0.1, 3600.0)
        .get()?;
    let threads: i64 = p
        .declare(
            "threads",
            0i64,
            "threads of the local backend (0 = all cores)",
        )
        .range(0.0, 1024.0)
        .get()?;
    let experiment: String = p
        .declare(
            "experiment",
            String::new(),
            "experiment file to train at start (empty = wait for goals)",
        )
        .get()?;
    p.check_all_used()?;
    let backend = match backend_name.as_str() {
        "local" => Backend::Local {
            threads: threads as usize,
        },
        _ => Backend::Dds {
            servers,
            timeout: Duration::from_secs_f64(timeout_s),
        },
    };
    let runs_dir = PathBuf::from(runs_dir);
    let quiet: pibb_training::Observer = Arc::new(|_e: &IterationEvent| {});

    if !experiment.is_empty() {
        let out = train(
            &mut node,
            &backend,
            runs_dir,
            PathBuf::from(&experiment),
            0,
            quiet,
        )
        .await?;
        log::info!(
            "{experiment}: best return {:.3} after {} iterations: {}",
            out.best_return,
            out.iterations,
            out.best_policy_path.display()
        );
        return Ok(());
    }

    // ros2 action send_goal /pibb_trainer/train cpg_rbf_msgs/action/Train "{...}" --feedback
    let server = AsyncActionServer::new(node.action_server::<Train>("~/train")?);
    log::info!(
        "{} waiting for goals on {}",
        node.fully_qualified_name(),
        node.resolve("~/train")?
    );
    let stop = ros_glue::shutdown_signal();
    tokio::pin!(stop);
    loop {
        let handle = tokio::select! {
            goal = server.receive_new_goal() => match goal {
                Ok(h) => h,
                Err(e) => {
                    log::warn!("train goal: {e:?}");
                    continue;
                }
            },
            which = &mut stop => {
                log::info!("{which}, stopping");
                return Ok(());
            }
        };
        let Some(goal): Option<TrainGoal> = server.get_new_goal(handle.clone()) else {
            continue;
        };
        let path = PathBuf::from(&goal.experiment_yaml_path);
        if let Err(e) = Experiment::load(&path) {
            log::warn!("rejecting goal: {e}");
            let _ = server.reject_goal(handle).await;
            continue;
        }
        let accepted = match server.accept_goal(handle).await {
            Ok(a) => a,
            Err(e) => {
                log::warn!("accepting goal: {e:?}");
                continue;
            }
        };
        let executing = match server.start_executing_goal(accepted).await {
            Ok(x) => x,
            Err(e) => {
                log::warn!("starting goal: {e:?}");
                continue;
            }
        };
        let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel::<IterationEvent>();
        let observer: pibb_training::Observer = Arc::new(move |e: &IterationEvent| {
            let _ = tx.send(e.clone());
        });
        let training = train(
            &mut node,
            &backend,
            runs_dir.clone(),
            path,
            u64::from(goal.iterations),
            observer,
        );
        futures::pin_mut!(training);
        let outcome = loop {
            tokio::select! {
                out = &mut training => break out,
                Some(e) = rx.recv() => {
                    let fb = TrainFeedback {
                        iteration: e.iteration.min(u64::from(u32::MAX)) as u32,
                        mean_return: e.mean_return,
                        best_return: e.best_return,
                        exploration_variance: e.exploration_variance,
                    };
                    if let Err(err) = server.publish_feedback(executing.clone(), fb).await {
                        log::warn!("feedback: {err:?}");
                    }
                }
            }
        };
        let (status, result) = match outcome {
            Ok(o) => (
                GoalEndStatus::Succeeded,
                TrainResult {
                    success: true,
                    message: format!("{} iterations", o.iterations),
                    best_return: o.best_return,
                    best_policy_path: o.best_policy_path.display().to_string(),
                },
            ),
            Err(e) => (
                GoalEndStatus::Aborted,
                TrainResult {
                    success: false,
                    message: format!("{e:#}"),
                    best_return: f64::NAN,
                    best_policy_path: String::new(),
                },
            ),
        };
        if let Err(e) = server.send_result_response(executing, status, result).await {
            log::warn!("train result: {e:?}");
        }
    }
}

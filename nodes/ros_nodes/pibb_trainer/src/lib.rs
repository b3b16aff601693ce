#![doc = include_str!("../README.md")]

mod error;
pub mod scheduler;

pub use error::TrainerError;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use cpg_rbf_msgs::action::{Train, TrainFeedback, TrainGoal, TrainResult};
use cpg_rbf_msgs::msg::EpisodeWorkerStatus;
use cpg_rbf_msgs::srv::{RunEpisode, RunEpisodeRequest, RunEpisodeResponse};
use pibb_training::{
    EpisodeBackend, EpisodeJob, Experiment, IterationEvent, LocalBackend, ProgressMode, Rollout,
    RunOptions, TrainError,
};
use ros_glue::convert::{episode_from_response, policy_to_msg};
use ros_glue::ros2_client::action::{AsyncActionServer, GoalEndStatus};
use ros_glue::ros2_client::service::{Client, RmwRequestId};
use ros_glue::{NodeBuilder, RosNode};
use scheduler::{PoolEvent, Scheduler, SchedulerSettings, Verdict, WorkerInfo};
use tokio::sync::{mpsc, oneshot};

type EpisodeClient = Client<RunEpisodeRequest, RunEpisodeResponse>;

/// A request to the async side for a client of a worker's service (clients are made on
/// the node, which the training thread does not hold): the service name and where the
/// matched client (or why there is none) goes.
pub type ClientRequest = (String, oneshot::Sender<Result<EpisodeClient, String>>);

/// The default topic of the workers' status.
pub const WORKER_STATUS_TOPIC: &str = "/episode_workers";

/// Settings of the pool (dds backend).
#[derive(Debug, Clone, PartialEq)]
pub struct PoolSettings {
    pub status_topic: String,
    pub scheduler: SchedulerSettings,
}

impl Default for PoolSettings {
    fn default() -> Self {
        PoolSettings {
            status_topic: WORKER_STATUS_TOPIC.into(),
            scheduler: SchedulerSettings::default(),
        }
    }
}

/// The rollout of a RunEpisode answer, or why it is not valid for the episode asked: a
/// failed call, another robot, another episode (policy name or seed), a non-finite return
/// or metric (a cost of transport may be NaN: the robot did not move forward).
pub fn check_reply(
    r: &RunEpisodeResponse,
    robot: &str,
    policy_name: &str,
    seed: u64,
) -> Result<Rollout, String> {
    if !r.success {
        return Err(format!("episode failed: {}", r.message));
    }
    if r.robot != robot {
        return Err(format!("ran robot {:?}, asked {robot:?}", r.robot));
    }
    if r.policy_name != policy_name || r.seed != seed {
        return Err(format!(
            "answer for episode {:?} seed {}, asked {policy_name:?} seed {seed}",
            r.policy_name, r.seed
        ));
    }
    let metrics = [
        ("return_value", r.return_value),
        ("distance_m", r.distance_m),
        ("instability", r.instability),
        ("collision", r.collision),
        ("slippage", r.slippage),
        ("body_contact", r.body_contact),
        ("at_limit", r.at_limit),
        ("attitude", r.attitude),
        ("rate_limited", r.rate_limited),
        ("height_sd_m", r.height_sd_m),
        ("mean_power_w", r.mean_power_w),
        ("sim_time_s", r.sim_time_s),
    ];
    if let Some((name, v)) = metrics.iter().find(|(_, v)| !v.is_finite()) {
        return Err(format!("{name} is {v}"));
    }
    let (score, gait, sim_time_s) = episode_from_response(r)?;
    Ok(Rollout {
        score,
        gait,
        sim_time_s,
    })
}

/// What one worker did for a run (dds backend).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct WorkerTally {
    /// Episodes whose result came from it.
    pub episodes: u64,
    /// Batch (1 = the first `run_batch` of the run) it joined in, and the first one it
    /// delivered a result in.
    pub joined_batch: u64,
    pub first_result_batch: Option<u64>,
}

/// Per worker name, shared between the backend and [`train`]'s outcome.
pub type PoolTally = Arc<std::sync::Mutex<BTreeMap<String, WorkerTally>>>;

/// A worker seen on the status topic.
struct Link {
    service: String,
    info: WorkerInfo,
    client: Option<EpisodeClient>,
    /// A client being made.
    making: Option<oneshot::Receiver<Result<EpisodeClient, String>>>,
}

/// Rollouts over DDS on the pool of workers that announce themselves on the status topic,
/// scheduled by [`Scheduler`]: each episode is one RunEpisode request to one worker.
pub struct DdsBackend {
    handle: tokio::runtime::Handle,
    status: mpsc::Receiver<EpisodeWorkerStatus>,
    clients: mpsc::UnboundedSender<ClientRequest>,
    links: BTreeMap<String, Link>,
    scheduler: Scheduler<Rollout>,
    /// (worker, request id) -> attempt
    in_flight: BTreeMap<(String, RmwRequestId), u64>,
    /// The experiment's rollout settings, and their YAML as requests carry it.
    settings: legged_sim::RolloutSettings,
    settings_yaml: String,
    robot: String,
    status_topic: String,
    start: Instant,
    batch: u64,
    tally: PoolTally,
}

impl std::fmt::Debug for DdsBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DdsBackend")
            .field("workers", &self.scheduler.workers())
            .field("robot", &self.robot)
            .finish()
    }
}

impl DdsBackend {
    /// `status`: the workers' status samples; `clients`: where client requests go (served
    /// by [`make_client`] on the node, see [`train`]); `settings`: the experiment's rollout settings
    /// (a job's own physics replaces their `sim`);
    /// `robot`: the robot folder of its policies. Must be used from a blocking thread of
    /// `handle`'s runtime.
    pub fn new(
        handle: tokio::runtime::Handle,
        status: mpsc::Receiver<EpisodeWorkerStatus>,
        clients: mpsc::UnboundedSender<ClientRequest>,
        settings: legged_sim::RolloutSettings,
        robot: String,
        pool: &PoolSettings,
    ) -> DdsBackend {
        let settings_yaml = settings.to_yaml();
        DdsBackend {
            handle,
            status,
            clients,
            links: BTreeMap::new(),
            scheduler: Scheduler::new(pool.scheduler.clone()),
            in_flight: BTreeMap::new(),
            settings,
            settings_yaml,
            robot,
            status_topic: pool.status_topic.clone(),
            start: Instant::now(),
            batch: 0,
            tally: PoolTally::default(),
        }
    }

    /// What each worker did so far.
    pub fn tally(&self) -> PoolTally {
        Arc::clone(&self.tally)
    }

    fn now(&self) -> Duration {
        self.start.elapsed()
    }

    fn log_events(&mut self, events: Vec<PoolEvent>) {
        for e in events {
            match e {
                PoolEvent::Joined { worker, capacity } => {
                    log::info!("episode worker {worker} joined ({capacity} at once)");
                    let mut t = self.tally.lock().unwrap_or_else(|e| e.into_inner());
                    t.entry(worker).or_default().joined_batch = self.batch.max(1);
                }
                PoolEvent::Lost {
                    worker,
                    reason,
                    requeued,
                    answers_kept,
                } => {
                    if answers_kept {
                        // Perhaps only late (a loaded host): its client stays, so an answer
                        // still coming is taken if first, and a heartbeat that resumes
                        // brings it back at once.
                        log::warn!(
                            "episode worker {worker} lost ({reason}): {requeued} episode(s) go to \
                             others; an answer it still sends is taken if it comes first"
                        );
                    } else {
                        log::warn!(
                            "episode worker {worker} lost ({reason}): {requeued} episode(s) go to others"
                        );
                        self.in_flight.retain(|(w, _), _| *w != worker);
                        // If it comes back, its client is made (and matched) again.
                        if let Some(link) = self.links.get_mut(&worker) {
                            link.client = None;
                            link.making = None;
                        }
                    }
                }
                PoolEvent::NeverReceived { worker, episode } => {
                    log::warn!("episode {episode} never reached {worker}: sent again")
                }
                PoolEvent::TimedOut { worker, episode } => log::warn!(
                    "episode {episode} not answered by {worker} within {:.1} s: sent again",
                    self.scheduler.settings().episode_timeout.as_secs_f64()
                ),
            }
        }
    }

    /// Reads the status samples and the clients made; true if anything came.
    fn poll_pool(&mut self) -> bool {
        let mut any = false;
        while let Ok(s) = self.status.try_recv() {
            any = true;
            let info = WorkerInfo {
                name: s.name.clone(),
                instance: s.instance,
                capacity: s.capacity as usize,
                robots: s.robots.clone(),
                busy: Some(s.busy as usize),
            };
            let link = self.links.entry(s.name.clone()).or_insert_with(|| Link {
                service: s.service.clone(),
                info: info.clone(),
                client: None,
                making: None,
            });
            // A new service or a new instance: a new client, matched with it before use (a
            // request written before the match is lost).
            if link.service != s.service || link.info.instance != s.instance {
                link.service = s.service.clone();
                link.client = None;
                link.making = None;
            }
            link.info = info.clone();
            if link.client.is_some() {
                let events = self.scheduler.heartbeat(self.now(), info);
                self.log_events(events);
            } else if link.making.is_none() {
                let (tx, rx) = oneshot::channel();
                if self.clients.send((s.service.clone(), tx)).is_ok() {
                    link.making = Some(rx);
                }
            }
        }
        let now = self.now();
        let mut joined = Vec::new();
        for (name, link) in self.links.iter_mut() {
            let Some(rx) = link.making.as_mut() else {
                continue;
            };
            match rx.try_recv() {
                Ok(Ok(client)) => {
                    link.client = Some(client);
                    link.making = None;
                    joined.push(link.info.clone());
                }
                Ok(Err(reason)) => {
                    log::warn!("episode worker {name}: {reason}");
                    link.making = None;
                }
                Err(oneshot::error::TryRecvError::Empty) => {}
                Err(oneshot::error::TryRecvError::Closed) => link.making = None,
            }
        }
        for info in joined {
            any = true;
            let events = self.scheduler.heartbeat(now, info);
            self.log_events(events);
        }
        any
    }

    async fn run_async(&mut self, jobs: &[EpisodeJob]) -> Result<Vec<Rollout>, TrainError> {
        self.batch += 1;
        let batch = self.batch;
        let name = |j: usize| format!("b{batch}_rollout_{j}");
        self.scheduler
            .start_batch(jobs.len(), &self.robot, self.now());
        let mut last_wait_note: Option<Instant> = None;
        let waiting_since = Instant::now();
        loop {
            let mut any = self.poll_pool();
            let events = self.scheduler.expire(self.now());
            self.log_events(events);
            // Answers.
            let mut answers = Vec::new();
            for (worker, link) in &self.links {
                let Some(client) = &link.client else { continue };
                loop {
                    match client.receive_response() {
                        Ok(Some((id, response))) => answers.push((worker.clone(), id, response)),
                        Ok(None) => break,
                        Err(e) => {
                            log::warn!("episode worker {worker}: undecodable answer: {e:?}");
                            break;
                        }
                    }
                }
            }
            for (worker, id, response) in answers {
                any = true;
                let Some(attempt) = self.in_flight.remove(&(worker.clone(), id)) else {
                    continue;
                };
                let Some((_, j)) = self.scheduler.attempt(attempt) else {
                    continue;
                };
                let checked = check_reply(&response, &self.robot, &name(j), jobs[j].seed);
                match self.scheduler.complete(attempt, checked) {
                    Verdict::Rejected(reason) => {
                        log::warn!("episode {j} from {worker} rejected: {reason}; run again")
                    }
                    Verdict::Accepted => {
                        let mut t = self.tally.lock().unwrap_or_else(|e| e.into_inner());
                        let w = t.entry(worker).or_default();
                        w.episodes += 1;
                        w.first_result_batch.get_or_insert(batch);
                    }
                    Verdict::Duplicate | Verdict::Unknown => {}
                }
            }
            if let Some(reason) = self.scheduler.failure(self.now()) {
                return Err(TrainError::Episodes { reason });
            }
            if let Some(results) = self.scheduler.take_results() {
                return Ok(results);
            }
            // Requests.
            for a in self.scheduler.assign(self.now()) {
                any = true;
                let request = RunEpisodeRequest {
                    policy: policy_to_msg(&name(a.episode), &jobs[a.episode].policy),
                    seed: jobs[a.episode].seed,
                    duration_s: 0.0,
                    settings_yaml: match &jobs[a.episode].physics {
                        None => self.settings_yaml.clone(),
                        Some(physics) => legged_sim::RolloutSettings {
                            sim: Some(physics.clone()),
                            ..self.settings.clone()
                        }
                        .to_yaml(),
                    },
                };
                let client = self
                    .links
                    .get(&a.worker)
                    .and_then(|l| l.client.as_ref())
                    .expect("the scheduler only knows workers with a client");
                match client.async_send_request(request).await {
                    Ok(id) => {
                        self.in_flight.insert((a.worker.clone(), id), a.attempt);
                    }
                    Err(e) => {
                        let reason = format!("cannot send: {e:?}");
                        self.scheduler.complete(a.attempt, Err(reason));
                    }
                }
            }
            if self.scheduler.waiting_for_workers()
                && last_wait_note.is_none_or(|t| t.elapsed() >= Duration::from_secs(5))
            {
                last_wait_note = Some(Instant::now());
                log::warn!(
                    "waiting for episode workers on {} that run {} ({} of {} episodes queued, {:.0} s so far)",
                    self.status_topic,
                    self.robot,
                    self.scheduler.queued(),
                    jobs.len(),
                    waiting_since.elapsed().as_secs_f64()
                );
            } else if !self.scheduler.waiting_for_workers() && last_wait_note.take().is_some() {
                log::info!("episode workers are back: {:?}", self.scheduler.workers());
            }
            if !any {
                tokio::time::sleep(Duration::from_millis(1)).await;
            }
        }
    }
}

impl EpisodeBackend for DdsBackend {
    fn run_batch(&mut self, jobs: &[EpisodeJob]) -> Result<Vec<Rollout>, TrainError> {
        let handle = self.handle.clone();
        handle.block_on(self.run_async(jobs))
    }
}

/// Serves one [`ClientRequest`]: a client of `service` on `node`, once matched (waits up
/// to `wait`).
pub async fn make_client(node: &mut RosNode, (service, reply): ClientRequest, wait: Duration) {
    let made = match node.client::<RunEpisode>(&service) {
        Ok(c) => match node.wait_for_service(&c, wait).await {
            Ok(()) => Ok(c),
            Err(e) => Err(format!("{service}: {e}")),
        },
        Err(e) => Err(format!("{service}: {e}")),
    };
    let _ = reply.send(made);
}

/// How rollouts are run.
#[derive(Debug, Clone, PartialEq)]
pub enum Backend {
    Dds(PoolSettings),
    Local { threads: usize },
}

/// What a training request produced.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainOutcome {
    pub best_return: f64,
    pub best_policy_path: PathBuf,
    pub iterations: u64,
    /// What each worker of the pool did (empty for the local backend).
    pub pool: BTreeMap<String, WorkerTally>,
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
) -> Result<TrainOutcome, TrainerError> {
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
    let mut client_requests: Option<mpsc::UnboundedReceiver<ClientRequest>> = None;
    let tally = PoolTally::default();
    let mut boxed: Box<dyn EpisodeBackend + Send> = match backend {
        Backend::Local { threads } => Box::new(LocalBackend::new(
            robot.clone(),
            exp.sim_settings(&robot),
            exp.episode.clone(),
            exp.prerun.clone(),
            *threads,
        )?),
        Backend::Dds(pool) => {
            let status = node.subscribe_channel::<EpisodeWorkerStatus>(
                &pool.status_topic,
                ros_glue::qos::STATUS_READER,
                4096,
            )?;
            let (tx, rx) = mpsc::unbounded_channel();
            client_requests = Some(rx);
            let robot_folder = exp.robot.clone();
            let mut backend = DdsBackend::new(
                tokio::runtime::Handle::current(),
                status,
                tx,
                exp.rollout_settings(&robot),
                robot_folder,
                pool,
            );
            backend.tally = Arc::clone(&tally);
            Box::new(backend)
        }
    };
    let exp2 = exp.clone();
    let training = tokio::task::spawn_blocking(move || {
        pibb_training::train_with(&exp2, boxed.as_mut(), &robot, &opts)
    });
    tokio::pin!(training);
    // Clients of the workers' services are made here, on the node, while training runs.
    let summaries = loop {
        let next_request = async {
            match client_requests.as_mut() {
                Some(rx) => rx.recv().await,
                None => std::future::pending().await,
            }
        };
        tokio::select! {
            out = &mut training => break out??,
            Some(request) = next_request => {
                make_client(node, request, Duration::from_secs(5)).await;
            }
        }
    };
    let best = summaries
        .iter()
        .filter(|s| s.best_return.is_some())
        .max_by(|a, b| {
            a.best_return
                .unwrap_or(f64::MIN)
                .total_cmp(&b.best_return.unwrap_or(f64::MIN))
        })
        .ok_or_else(|| TrainerError::NoPolicy {
            experiment: path.clone(),
        })?;
    Ok(TrainOutcome {
        best_return: best.best_return.unwrap_or(f64::NAN),
        best_policy_path: best.dir.join("best_policy.yaml"),
        iterations: best.iterations_done,
        pool: tally.lock().unwrap_or_else(|e| e.into_inner()).clone(),
    })
}

/// The node's default name.
pub const NODE_NAME: &str = "pibb_trainer";

/// A builder for this node with its default name (add `.args(..)`, `.domain_id(..)`...).
pub fn builder() -> NodeBuilder {
    RosNode::builder(NODE_NAME)
}

/// Runs the node (built from `builder`): trains parameter `experiment` and ends, or serves
/// `~/train` goals until SIGINT (Ctrl-C) or SIGTERM.
pub async fn run(builder: NodeBuilder) -> Result<(), TrainerError> {
    let mut node = builder.build()?;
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
    let d = PoolSettings::default();
    let status_topic: String = p
        .declare(
            "worker_status_topic",
            d.status_topic.clone(),
            "topic the episode workers announce themselves on (dds backend)",
        )
        .read_only()
        .get()?;
    let heartbeat_s: f64 = p
        .declare(
            "worker_heartbeat_timeout_s",
            d.scheduler.heartbeat_timeout.as_secs_f64(),
            "seconds without a status after which a worker is dead and its episodes go to others",
        )
        .range(0.05, 3600.0)
        .get()?;
    let timeout_s: f64 = p
        .declare(
            "episode_timeout_s",
            d.scheduler.episode_timeout.as_secs_f64(),
            "seconds after its worker took it before an unanswered episode is sent again",
        )
        .range(0.1, 3600.0)
        .get()?;
    let max_rejections: i64 = p
        .declare(
            "max_rejections",
            i64::from(d.scheduler.max_rejections),
            "invalid answers to one episode that end the run",
        )
        .range(1.0, 1000.0)
        .get()?;
    let wait_s: f64 = p
        .declare(
            "worker_wait_s",
            0.0,
            "seconds an iteration may wait with no worker alive (0 = forever)",
        )
        .range(0.0, 1.0e9)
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
    let start_iterations: i64 = p
        .declare(
            "iterations",
            0i64,
            "iterations of the `experiment` trained at start (0 = the experiment file's)",
        )
        .range(0.0, 100000.0)
        .read_only()
        .get()?;
    p.check_all_used()?;
    let backend = match backend_name.as_str() {
        "local" => Backend::Local {
            threads: threads as usize,
        },
        _ => Backend::Dds(PoolSettings {
            status_topic,
            scheduler: SchedulerSettings {
                heartbeat_timeout: Duration::from_secs_f64(heartbeat_s),
                episode_timeout: Duration::from_secs_f64(timeout_s),
                max_rejections: max_rejections as u32,
                max_wait_without_workers: (wait_s > 0.0).then(|| Duration::from_secs_f64(wait_s)),
            },
        }),
    };
    let runs_dir = PathBuf::from(runs_dir);
    let quiet: pibb_training::Observer = Arc::new(|_e: &IterationEvent| {});

    if !experiment.is_empty() {
        let out = train(
            &mut node,
            &backend,
            runs_dir,
            PathBuf::from(&experiment),
            start_iterations as u64,
            quiet,
        )
        .await?;
        log::info!(
            "{experiment}: best return {:.3} after {} iterations: {}",
            out.best_return,
            out.iterations,
            out.best_policy_path.display()
        );
        for (worker, t) in &out.pool {
            log::info!(
                "episode worker {worker}: {} episode(s), joined in batch {}, first result in batch {:?}",
                t.episodes,
                t.joined_batch,
                t.first_result_batch
            );
        }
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

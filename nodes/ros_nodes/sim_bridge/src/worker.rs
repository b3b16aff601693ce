//! The episode worker (`episode_worker` executable): `~/run_episode` and nothing else, for
//! a trainer's pool. No live simulation, no `/clock`, no robot topics; it runs as many
//! episodes at once as it has `capacity` (each on its own thread and reused simulation,
//! as [`crate::episode`] serves them) and announces itself on a latched status topic that
//! is also its heartbeat:
//!
//! ```text
//! episode_worker --ros-args -r __node:=worker_a -p capacity:=2
//! ros2 topic echo --qos-durability transient_local --qos-reliability reliable /episode_workers
//! ```
//!
//! Parameters (read-only): `capacity` (episodes at once; 0 = every core, counts above the
//! cores are capped at them: an episode keeps a core busy), `status_topic`
//! (`/episode_workers`), `status_period_s` (0.1: the heartbeat, 10 Hz), `robots` (robot
//! folders announced; empty = every shipped one), `episode.max_duration_s`, and the
//! `physics.*` parameters of sim_bridge (the physics of requests whose settings give none).
//! A trainer addresses each request to one worker's service (`<node>/run_episode`), so a
//! worker sees only its own requests. Requests beyond the free slots wait, by caller (each
//! trainer's client), and a freed slot goes to the next caller in turn
//! ([`crate::run_episode::FairQueue`]): several trainers on one pool get equal parts of every
//! worker while they all have work waiting, whatever number of requests each sends.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use cpg_rbf_msgs::msg::EpisodeWorkerStatus;
use cpg_rbf_msgs::std_msgs::Header;
use robot_bridge::BridgeError;
use ros_glue::{NodeBuilder, Params, RosNode};

use crate::run_episode::{self, EpisodeServiceSettings};

/// The executable's default node name.
pub const NODE_NAME: &str = "episode_worker";

/// The topic the workers announce themselves on.
pub const STATUS_TOPIC: &str = "/episode_workers";

/// Everything the worker reads from its parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkerConfig {
    /// Episodes at once, 1..=cores.
    pub capacity: usize,
    pub status_topic: String,
    pub status_period: Duration,
    pub robots: Vec<String>,
    pub episode: EpisodeServiceSettings,
}

/// The cores of this machine (at least 1).
pub fn cores() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

/// The capacity for a requested count: 0 and counts above the cores give the cores.
pub fn capacity_for(requested: usize, cores: usize) -> usize {
    if requested == 0 || requested > cores {
        cores.max(1)
    } else {
        requested
    }
}

impl WorkerConfig {
    /// Declares the worker's parameters (read-only) and checks them.
    pub fn declare(params: &Params) -> Result<WorkerConfig, BridgeError> {
        let requested: usize = params
            .declare(
                "capacity",
                0usize,
                "episodes run at the same time (0 = every core; capped at the cores)",
            )
            .range(0.0, 1024.0)
            .read_only()
            .get()?;
        let status_topic: String = params
            .declare(
                "status_topic",
                STATUS_TOPIC.to_string(),
                "latched topic the worker's status and heartbeat go to",
            )
            .read_only()
            .get()?;
        let period_s: f64 = params
            .declare(
                "status_period_s",
                0.1,
                "seconds between two status heartbeats",
            )
            .range(0.01, 1.0)
            .read_only()
            .get()?;
        let mut robots: Vec<String> = params
            .declare(
                "robots",
                Vec::<String>::new(),
                "robot folders announced (empty = every shipped robot)",
            )
            .read_only()
            .get()?;
        if robots.is_empty() {
            robots = robot_model::available_robots();
        }
        for r in &robots {
            crate::load_robot(r).map_err(|e| BridgeError::BadParameter {
                name: "robots".into(),
                reason: format!("{r}: {e}"),
            })?;
        }
        let physics = crate::declare_physics(params)?;
        let max_duration_s = params
            .declare(
                "episode.max_duration_s",
                EpisodeServiceSettings::default().max_duration_s,
                "longest episode a request may ask for, s",
            )
            .range(0.01, 3600.0)
            .read_only()
            .get()?;
        let capacity = capacity_for(requested, cores());
        if requested > capacity {
            log::warn!(
                "capacity {requested} is more than the {capacity} cores of this machine: capped at {capacity}"
            );
        }
        Ok(WorkerConfig {
            capacity,
            status_topic,
            status_period: Duration::from_secs_f64(period_s),
            robots,
            episode: EpisodeServiceSettings {
                physics,
                max_duration_s,
                workers: capacity,
            },
        })
    }
}

/// The host name (`/proc/sys/kernel/hostname`, else `$HOSTNAME`, else `unknown`).
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

/// A number that differs between two starts of a worker (start time in ns and the pid).
fn instance_id() -> u64 {
    let ns = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0);
    ns ^ (u64::from(std::process::id()) << 40)
}

/// A started worker: its node (which owns the service and status tasks).
#[derive(Debug)]
pub struct RunningWorker {
    pub node: RosNode,
    pub config: WorkerConfig,
}

/// Declares the parameters on `node`, starts `~/run_episode` and the status heartbeat.
pub fn start(mut node: RosNode) -> Result<RunningWorker, BridgeError> {
    let config = WorkerConfig::declare(node.params())?;
    node.params().check_all_used()?;
    let service = node.resolve("~/run_episode")?;
    let calls =
        robot_bridge::service_channel::<cpg_rbf_msgs::srv::RunEpisode>(&mut node, "~/run_episode")?;
    let busy = Arc::new(AtomicUsize::new(0));
    let task = tokio::spawn(run_episode::serve_counting(
        calls,
        config.episode.clone(),
        Arc::clone(&busy),
    ));
    node.attach_task(task);
    let publisher =
        node.publisher::<EpisodeWorkerStatus>(&config.status_topic, ros_glue::qos::LATCHED)?;
    let mut status = EpisodeWorkerStatus {
        header: Header::default(),
        name: node.fully_qualified_name().to_string(),
        host: host_name(),
        instance: instance_id(),
        service: service.clone(),
        capacity: config.capacity as u32,
        busy: 0,
        robots: config.robots.clone(),
        sequence: 0,
    };
    log::info!(
        "episode worker {} on {}: {} episode(s) at once, robots {:?}, service {service}, status on {} every {:.2} s",
        status.name,
        status.host,
        config.capacity,
        config.robots,
        config.status_topic,
        config.status_period.as_secs_f64()
    );
    let clock = node.clock().clone();
    let period = config.status_period;
    let beat = tokio::spawn(async move {
        let mut ticker = tokio::time::interval(period);
        ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        loop {
            ticker.tick().await;
            status.header.stamp = clock.now();
            status.busy = busy.load(Ordering::SeqCst) as u32;
            if let Err(e) = publisher.async_publish(status.clone()).await {
                log::warn!("status: {e:?}");
            }
            status.sequence += 1;
        }
    });
    node.attach_task(beat);
    Ok(RunningWorker { node, config })
}

/// A builder for this node with its default name (add `.args(..)`, `.domain_id(..)`...).
pub fn builder() -> NodeBuilder {
    RosNode::builder(NODE_NAME)
}

/// Runs the worker (built from `builder`) until SIGINT (Ctrl-C) or SIGTERM.
pub async fn run(builder: NodeBuilder) -> Result<(), BridgeError> {
    let running = start(builder.build()?)?;
    let which = ros_glue::shutdown_signal().await;
    log::info!("{which}, stopping");
    drop(running);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capacity_defaults_to_the_cores_and_is_capped_at_them() {
        assert_eq!(capacity_for(0, 2), 2);
        assert_eq!(capacity_for(1, 2), 1);
        assert_eq!(capacity_for(2, 2), 2);
        assert_eq!(capacity_for(64, 2), 2);
        assert_eq!(capacity_for(0, 0), 1);
    }
}

//! PI^BB driven over DDS: two RunEpisode servers (each running legged_sim rollouts from the
//! request's settings, as sim_bridge's `run_episode` does) share the rollouts, and the run
//! ends bit-identical to the same experiment trained in-process.

use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use cpg_rbf_msgs::srv::{RunEpisode, RunEpisodeResponse};
use pibb_trainer::{Backend, train};
use pibb_training::IterationEvent;
use ros_glue::RosNode;
use ros_glue::convert::{episode_response, policy_from_msg};

const EXPERIMENT: &str = "\
name: dds_test
robot: morf
controller: cpg_rbf
encoding: indirect
iterations: 3
repeats: 1
seed: 5
evaluate_every: 2
episode: { duration_s: 0.5, settle_s: 0.05, reward: { body_contact_weight: 2.0 } }
";

fn episode_server(domain: u16, name: &str) -> RosNode {
    let mut node = RosNode::builder(name).domain_id(domain).build().unwrap();
    let robot = robot_model::RobotModel::load_by_name("morf").unwrap();
    node.serve::<RunEpisode, _>("~/run_episode", move |req| {
        let run = || -> Result<RunEpisodeResponse, String> {
            let (_, policy) = policy_from_msg(&req.policy).map_err(|e| e.to_string())?;
            let settings = legged_sim::RolloutSettings::from_yaml(&req.settings_yaml)
                .map_err(|e| e.to_string())?;
            let r = settings
                .run(&robot, &policy, req.seed)
                .map_err(|e| e.to_string())?;
            Ok(episode_response(
                &r.score,
                Some(&r.gait),
                r.sim_time_s,
                r.wall_time_s,
            ))
        };
        run().unwrap_or_else(|message| RunEpisodeResponse {
            success: false,
            message,
            ..Default::default()
        })
    })
    .unwrap();
    node
}

fn files(runs: &Path) -> (String, String) {
    let dir = runs.join("dds_test/seed_5");
    let policy = std::fs::read_to_string(dir.join("latest_policy.yaml")).unwrap();
    let mut ck: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("checkpoint.json")).unwrap())
            .unwrap();
    ck["wall_time_s"] = serde_json::Value::Null;
    (policy, ck.to_string())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn training_over_dds_equals_training_in_process() {
    let dir = tempfile::tempdir().unwrap();
    let exp = dir.path().join("dds_test.yaml");
    std::fs::write(&exp, EXPERIMENT).unwrap();
    let domain = ros_glue::private_domain_id(150);
    let _a = episode_server(domain, "episodes_a");
    let _b = episode_server(domain, "episodes_b");
    let mut trainer = RosNode::builder("pibb_trainer")
        .domain_id(domain)
        .build()
        .unwrap();

    let events = Arc::new(std::sync::Mutex::new(Vec::<IterationEvent>::new()));
    let seen = events.clone();
    let dds = Backend::Dds {
        servers: vec![
            "/episodes_a/run_episode".into(),
            "/episodes_b/run_episode".into(),
        ],
        timeout: Duration::from_secs(60),
    };
    let out = tokio::time::timeout(
        Duration::from_secs(300),
        train(
            &mut trainer,
            &dds,
            dir.path().join("dds"),
            exp.clone(),
            0,
            Arc::new(move |e| seen.lock().unwrap().push(e.clone())),
        ),
    )
    .await
    .expect("training over DDS finished in time")
    .unwrap();
    assert_eq!(out.iterations, 3);
    assert!(out.best_policy_path.is_file());
    let iterations: Vec<u64> = events.lock().unwrap().iter().map(|e| e.iteration).collect();
    assert_eq!(
        iterations,
        [1, 2, 3],
        "one observer call per committed iteration"
    );

    let local = Backend::Local { threads: 2 };
    let quiet = Arc::new(|_: &IterationEvent| {});
    train(
        &mut trainer,
        &local,
        dir.path().join("local"),
        exp,
        0,
        quiet,
    )
    .await
    .unwrap();
    assert_eq!(
        files(&dir.path().join("dds")),
        files(&dir.path().join("local")),
        "DDS and in-process runs differ"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_missing_episode_server_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let exp = dir.path().join("dds_test.yaml");
    std::fs::write(&exp, EXPERIMENT).unwrap();
    let domain = ros_glue::private_domain_id(150);
    let mut trainer = RosNode::builder("pibb_trainer")
        .domain_id(domain)
        .build()
        .unwrap();
    let dds = Backend::Dds {
        servers: vec!["/nobody/run_episode".into()],
        timeout: Duration::from_secs(1),
    };
    let err = train(
        &mut trainer,
        &dds,
        dir.path().join("runs"),
        exp,
        0,
        Arc::new(|_: &IterationEvent| {}),
    )
    .await
    .unwrap_err();
    assert!(
        format!("{err:#}").contains("/nobody/run_episode"),
        "{err:#}"
    );
}

//! Restarts under the running suite (real executables over loopback DDS): policy_manager
//! SIGKILLed while R2 is broken comes back with R2 broken and MORF-D's policy, and the
//! controller never runs MORF's healthy policy in between (it ran it for 2.6 s before:
//! the restarted manager forgot the fault). A fresh launch (controller and manager
//! started anew) does not take the old saved state for the running one.

mod common;

use std::time::{Duration, Instant};

use common::{
    NodeProcess, drain, services, start_on_sim_time, start_sim_suite, test_node, topics,
    watch_restarted_manager,
};
use cpg_rbf_msgs::msg::ControllerState;

use futures::StreamExt;
use ros_glue::testing::set_leg_fault;

/// Waits (bounded) until the controller reports running `policy`; returns its tick then.
async fn controller_runs<S, I, E>(
    states: &mut S,
    policy: &str,
    limit: Duration,
    nodes: &mut [&mut NodeProcess],
) -> u64
where
    S: futures::Stream<Item = Result<(ControllerState, I), E>> + Unpin,
{
    let start = Instant::now();
    let mut last = String::new();
    while start.elapsed() < limit {
        for n in nodes.iter_mut() {
            n.assert_running();
        }
        if let Ok(Some(Ok((s, _)))) =
            tokio::time::timeout(Duration::from_millis(500), states.next()).await
        {
            if s.active_policy == policy {
                return s.tick;
            }
            last = s.active_policy;
        }
    }
    panic!("the controller does not run {policy} within {limit:?} (runs {last:?})");
}

/// Waits until the controller runs morf_indirect (within 60 s), then `ticks` ticks more.
async fn walk_ticks<S, I, E>(states: &mut S, ticks: u64, nodes: &mut [&mut NodeProcess])
where
    S: futures::Stream<Item = Result<(ControllerState, I), E>> + Unpin,
    E: std::fmt::Debug,
{
    let tick = controller_runs(states, "morf_indirect", Duration::from_secs(60), nodes).await;
    loop {
        let (s, _) = states.next().await.unwrap().unwrap();
        if s.tick > tick + ticks {
            break;
        }
    }
}

/// The positions (rad) of `joints` for `names`, in that order.
fn positions_by_name(joints: &cpg_rbf_msgs::sensor_msgs::JointState, names: &[&str]) -> Vec<f64> {
    names
        .iter()
        .map(|n| joints.position[joints.name.iter().position(|h| h == n).unwrap()])
        .collect()
}

/// The newest `joint_states` sample: the queued ones dropped, then the next (within 5 s).
async fn newest_sample<S, I, E>(joints: &mut S) -> cpg_rbf_msgs::sensor_msgs::JointState
where
    S: futures::Stream<Item = Result<(cpg_rbf_msgs::sensor_msgs::JointState, I), E>> + Unpin,
    E: std::fmt::Debug,
{
    drain(joints);
    tokio::time::timeout(Duration::from_secs(5), joints.next())
        .await
        .expect("joint_states")
        .unwrap()
        .unwrap()
        .0
}

/// The joints' largest change (rad) that counts as settled over [`SETTLE_WINDOW`].
const SETTLED_RAD: f64 = 0.002;
const SETTLE_WINDOW: Duration = Duration::from_millis(500);

/// Waits (bounded) until two `joint_states` samples [`SETTLE_WINDOW`] apart differ by
/// less than [`SETTLED_RAD`] in every joint; returns the later one.
async fn settled_joint_states<S, I, E>(
    joints: &mut S,
    limit: Duration,
) -> cpg_rbf_msgs::sensor_msgs::JointState
where
    S: futures::Stream<Item = Result<(cpg_rbf_msgs::sensor_msgs::JointState, I), E>> + Unpin,
    E: std::fmt::Debug,
{
    let start = Instant::now();
    let mut before = newest_sample(joints).await;
    let mut moved = f64::INFINITY;
    while start.elapsed() < limit {
        tokio::time::sleep(SETTLE_WINDOW).await;
        let now = newest_sample(joints).await;
        moved = before
            .position
            .iter()
            .zip(&now.position)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if moved < SETTLED_RAD {
            return now;
        }
        before = now;
    }
    panic!("the held joints do not settle within {limit:?}: {moved:.4} rad in {SETTLE_WINDOW:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_restarted_policy_manager_resumes_the_broken_leg_and_the_policy_it_ran() {
    let logs = tempfile::tempdir().unwrap();
    let domain = ros_glue::private_domain_id(80);
    let (mut sim, mut controller, mut manager) =
        start_sim_suite(domain, &["--ros-args", "-p", "mode:=lockstep"], logs.path());
    let mut me = test_node("restart_test", domain);
    let states = topics::CONTROLLER_STATE.subscribe(&mut me);
    let active = topics::ACTIVE_POLICY.subscribe(&mut me);
    let faults = topics::LEG_FAULTS.subscribe(&mut me);
    let fault = services::SET_LEG_FAULT.client(&mut me);
    let states = states.async_stream();
    let active = active.async_stream();
    let faults = faults.async_stream();
    futures::pin_mut!(states, active, faults);

    controller_runs(
        &mut states,
        "morf_indirect",
        Duration::from_secs(60),
        &mut [&mut sim, &mut controller, &mut manager],
    )
    .await;
    // R2 declared broken (the operator; joint tracking would do the same, slower).
    let r = set_leg_fault(&me, &fault, &["R2"], true).await;
    assert!(r.success, "{}", r.message);
    assert_eq!(r.active_policy, "morf_d_semi_indirect");
    controller_runs(
        &mut states,
        "morf_d_semi_indirect",
        Duration::from_secs(30),
        &mut [&mut sim, &mut controller, &mut manager],
    )
    .await;
    // Drain what the first manager latched.
    tokio::time::sleep(Duration::from_millis(500)).await;
    drain(&mut active);
    drain(&mut faults);

    // SIGKILL: no clean-up, the saved state is whatever the last change wrote.
    manager.signal("KILL");
    manager.wait_exit(Duration::from_secs(5));
    let restarted = Instant::now();
    let mut manager = start_on_sim_time(system_tests::exe("policy_manager"), domain, logs.path());

    // The new manager's first latched policy and faults are those it had; meanwhile and
    // for 5 s after, the controller runs MORF-D's policy on every tick.
    watch_restarted_manager(
        restarted,
        ("morf_d_semi_indirect", &["R2"]),
        5.0,
        (&mut states, &mut active, &mut faults),
        &mut [&mut manager, &mut sim, &mut controller],
    )
    .await;
    let log = manager.log_text();
    assert!(log.contains("resumed the saved state"), "{log}");

    // A fresh launch: controller and manager started anew (the simulation goes on). The
    // controller runs nothing yet, so the saved state (MORF-D, R2 broken) is an earlier
    // session's: the manager starts from its fault map's `none` entry.
    manager.signal("KILL");
    controller.signal("KILL");
    manager.wait_exit(Duration::from_secs(5));
    controller.wait_exit(Duration::from_secs(5));
    tokio::time::sleep(Duration::from_millis(500)).await;
    drain(&mut active);
    drain(&mut faults);
    let mut controller =
        start_on_sim_time(system_tests::exe("cpg_rbf_controller"), domain, logs.path());
    let mut manager = start_on_sim_time(system_tests::exe("policy_manager"), domain, logs.path());
    let fresh = tokio::time::timeout(Duration::from_secs(30), active.next())
        .await
        .expect("a policy latched after the fresh launch");
    assert_eq!(fresh.unwrap().unwrap().0.name, "morf_indirect");
    let f = tokio::time::timeout(Duration::from_secs(30), faults.next())
        .await
        .expect("faults latched after the fresh launch");
    assert!(f.unwrap().unwrap().0.broken_legs.is_empty());
    controller_runs(
        &mut states,
        "morf_indirect",
        Duration::from_secs(30),
        &mut [&mut sim, &mut controller, &mut manager],
    )
    .await;
    assert!(
        manager.log_text().contains("not resumed"),
        "{}",
        manager.log_text()
    );
}

/// The controller SIGKILLed mid-walk while sim_bridge holds the last targets, then started
/// again: its first command was up to 1.69 rad from the held pose (it started from its
/// initial pose). Now its first 10 commands move from the measured pose within the servo
/// speed limit x tick.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_restarted_controller_moves_from_the_held_pose_within_the_speed_limit() {
    let logs = tempfile::tempdir().unwrap();
    let domain = ros_glue::private_domain_id(80);
    let (mut sim, mut controller, mut manager) =
        start_sim_suite(domain, &["--ros-args", "-p", "mode:=paced"], logs.path());
    let mut me = test_node("controller_restart_test", domain);
    let states = topics::CONTROLLER_STATE.subscribe(&mut me);
    let joints = topics::JOINT_STATES.subscribe(&mut me);
    let traj = topics::JOINT_TRAJECTORY.subscribe(&mut me);
    let states = states.async_stream();
    let joints = joints.async_stream();
    let traj = traj.async_stream();
    futures::pin_mut!(states, joints, traj);
    // Walking for 3 s: the legs are far from the initial pose somewhere in a stride.
    walk_ticks(
        &mut states,
        180,
        &mut [&mut sim, &mut controller, &mut manager],
    )
    .await;
    controller.signal("KILL");
    controller.wait_exit(Duration::from_secs(5));
    // The bridge holds the last targets: wait until the joints have settled (under load
    // the paced simulation may take longer than the wall time we would guess).
    let held = settled_joint_states(&mut joints, Duration::from_secs(30)).await;
    // The killed controller's last commands, still queued, are not the new one's.
    drain(&mut traj);
    let model = robot_model::RobotModel::load_by_name("morf").unwrap();
    let initial = model.spec.initial_pose_rad();
    let names = model.spec.joint_names();
    let held_rad = positions_by_name(&held, &names);
    let away = held_rad
        .iter()
        .zip(&initial)
        .map(|(h, i)| (h - i).abs())
        .fold(0.0, f64::max);
    let limit: Vec<f64> = model
        .actuators
        .iter()
        .map(|a| a.speed_limit_rad_s / 60.0)
        .collect();

    let mut controller =
        start_on_sim_time(system_tests::exe("cpg_rbf_controller"), domain, logs.path());
    // Until its first command, the latest joint_states sample is the pose the controller
    // measured (it takes the newest sample it has, a few ms before ours at most).
    let mut latest = held;
    let mut previous = Vec::new();
    let mut largest = 0.0f64;
    for k in 0..10 {
        let deadline = tokio::time::Instant::now() + Duration::from_secs(30);
        let cmd = loop {
            tokio::select! {
                biased;
                c = traj.next() => break c.unwrap().unwrap().0,
                j = joints.next(), if k == 0 => latest = j.unwrap().unwrap().0,
                _ = tokio::time::sleep_until(deadline) => panic!(
                    "command {k} of the restarted controller:\n{}",
                    controller.log_text()
                ),
            }
        };
        if k == 0 {
            previous = positions_by_name(&latest, &names);
        }
        assert_eq!(cmd.joint_names, names);
        let p = &cmd.points[0].positions;
        for j in 0..names.len() {
            let step = (p[j] - previous[j]).abs();
            // The first step is from the pose the controller measured: settled joints
            // differ by less than 0.01 rad between its sample and ours.
            let slack = if k == 0 { 0.01 } else { 1e-9 };
            largest = largest.max(step);
            assert!(
                step <= limit[j] + slack,
                "command {k}, {}: {step:.4} rad from {:.4} (limit {:.4}); the held pose is {away:.2} rad from the initial one",
                names[j],
                previous[j],
                limit[j]
            );
        }
        previous = p.clone();
    }
    eprintln!(
        "restarted controller: largest step {largest:.4} rad over its first 10 commands (limit {:.4}); the held pose was up to {away:.2} rad from the initial pose",
        limit.iter().copied().fold(f64::MAX, f64::min)
    );
    assert!(
        away > 0.1,
        "the held pose is the initial pose: nothing tested"
    );
    assert!(
        controller.log_text().contains("measured pose"),
        "{}",
        controller.log_text()
    );
    for n in [&mut sim, &mut controller, &mut manager] {
        n.assert_running();
    }
}

/// sim_bridge SIGKILLed and started again: its /clock starts again at 0, and the
/// controller (on sim time) sent nothing until the new clock passed its old tick time
/// (131 s in one run). Now it notices the jump back and commands the new simulation within
/// a few seconds, moving from its pose within the speed limit.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_controller_follows_a_restarted_simulation_whose_clock_starts_again() {
    let logs = tempfile::tempdir().unwrap();
    let domain = ros_glue::private_domain_id(80);
    let sim_args = ["--ros-args", "-p", "mode:=paced"];
    let (mut sim, mut controller, mut manager) = start_sim_suite(domain, &sim_args, logs.path());
    let mut me = test_node("sim_restart_test", domain);
    let states = topics::CONTROLLER_STATE.subscribe(&mut me);
    let traj = topics::JOINT_TRAJECTORY.subscribe(&mut me);
    let states = states.async_stream();
    let traj = traj.async_stream();
    futures::pin_mut!(states, traj);
    // 5 s of sim time on the first simulation.
    walk_ticks(
        &mut states,
        300,
        &mut [&mut sim, &mut controller, &mut manager],
    )
    .await;
    sim.signal("KILL");
    sim.wait_exit(Duration::from_secs(5));
    // The last command's stamp: the old clock.
    let mut old_t = 0.0f64;
    while let Ok(Some(Ok((m, _)))) =
        tokio::time::timeout(Duration::from_millis(300), traj.next()).await
    {
        old_t = old_t.max(m.header.stamp.sec as f64 + m.header.stamp.nanosec as f64 * 1e-9);
    }
    assert!(old_t > 4.0, "old clock {old_t}");
    let restarted = Instant::now();
    let mut sim = NodeProcess::start(
        system_tests::exe("sim_bridge"),
        domain,
        &sim_args,
        logs.path(),
    );
    let model = robot_model::RobotModel::load_by_name("morf").unwrap();
    let limit = common::max_step_rad(&model, 60.0);
    let initial = model.spec.initial_pose_rad();
    // The new simulation starts in the initial pose: the first command moves from there.
    let mut previous = initial.clone();
    let mut first_after: Option<f64> = None;
    let mut largest = 0.0f64;
    let mut n = 0;
    while n < 10 {
        assert!(
            restarted.elapsed() < Duration::from_secs(15),
            "no command on the new clock within 15 s (old clock {old_t:.2} s):\n{}",
            controller.log_text()
        );
        sim.assert_running();
        let Ok(Some(Ok((m, _)))) =
            tokio::time::timeout(Duration::from_millis(500), traj.next()).await
        else {
            continue;
        };
        let t = m.header.stamp.sec as f64 + m.header.stamp.nanosec as f64 * 1e-9;
        if t >= old_t {
            continue; // the old clock
        }
        first_after.get_or_insert(restarted.elapsed().as_secs_f64());
        let p = &m.points[0].positions;
        for (j, (a, b)) in p.iter().zip(&previous).enumerate() {
            let step = (a - b).abs();
            largest = largest.max(step);
            // The first one from the pose the controller measured (the new simulation's
            // standing pose, settled by a few mm).
            let slack = if n == 0 { 0.02 } else { 1e-9 };
            assert!(
                step <= limit + slack,
                "command {n} on the new clock, joint {j}: {step:.4} rad (limit {limit:.4})"
            );
        }
        previous = p.clone();
        n += 1;
    }
    let after = first_after.unwrap();
    eprintln!(
        "restarted simulation: old clock {old_t:.2} s; first command on the new clock {after:.2} s after the restart; largest step {largest:.4} rad over 10 (limit {limit:.4})"
    );
    assert!(after < 5.0, "{after:.2} s");
    let log = controller.log_text();
    assert!(log.contains("jump"), "{log}");
    for n in [&mut sim, &mut controller, &mut manager] {
        n.assert_running();
    }
}

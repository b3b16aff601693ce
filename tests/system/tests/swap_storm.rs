//! 100 `swap_policy` calls in about 2 s against the running suite (real executables over
//! loopback DDS, sim_bridge paced at 60 Hz, the controller on sim time): every call is
//! answered, the last requested policy is the one active everywhere (the manager's reply
//! and latched `active_policy`, the controller's state), no joint command steps more than
//! the servo speed limit x the tick, and `joint_trajectory` keeps its rate (it dropped to
//! 39-41 Hz with gaps of up to 4 ticks: swap handling competed with the 60 Hz tick).

mod common;

use std::time::{Duration, Instant};

use common::{services, topics};
use cpg_rbf_msgs::rosgraph_msgs::Clock;
use cpg_rbf_msgs::srv::SwapPolicyRequest;
use cpg_rbf_msgs::trajectory_msgs::JointTrajectory;
use futures::StreamExt;
use ros_glue::qos;

const RATE_HZ: f64 = 60.0;

/// joint_trajectory samples (stamp in s, positions) received in `for_s` of wall time.
async fn record<S, I, E>(traj: &mut S, for_s: f64) -> Vec<(f64, Vec<f64>)>
where
    S: futures::Stream<Item = Result<(JointTrajectory, I), E>> + Unpin,
{
    let start = Instant::now();
    let mut out = Vec::new();
    while start.elapsed().as_secs_f64() < for_s {
        if let Ok(Some(Ok((m, _)))) =
            tokio::time::timeout(Duration::from_millis(100), traj.next()).await
            && let Some(p) = m.points.first()
        {
            let t = m.header.stamp.sec as f64 + m.header.stamp.nanosec as f64 * 1e-9;
            out.push((t, p.positions.clone()));
        }
    }
    out
}

/// The largest gap (ticks) between /clock samples received in `for_s` of wall time: the
/// simulation's own stalls (paced: a late loop skips ticks).
async fn clock_gap<S, I, E>(clock: &mut S, for_s: f64) -> u64
where
    S: futures::Stream<Item = Result<(Clock, I), E>> + Unpin,
{
    let start = Instant::now();
    let mut last: Option<f64> = None;
    let mut gap = 0u64;
    while start.elapsed().as_secs_f64() < for_s {
        if let Ok(Some(Ok((c, _)))) =
            tokio::time::timeout(Duration::from_millis(100), clock.next()).await
        {
            let t = c.clock.sec as f64 + c.clock.nanosec as f64 * 1e-9;
            if let Some(l) = last {
                gap = gap.max(((t - l) * RATE_HZ).round().max(0.0) as u64);
            }
            last = Some(t);
        }
    }
    gap
}

/// (largest step per tick in rad, largest gap in ticks, samples per tick of sim time).
fn steps(samples: &[(f64, Vec<f64>)]) -> (f64, u64, f64) {
    let mut largest = 0.0f64;
    let mut gap = 0u64;
    for w in samples.windows(2) {
        let ticks = ((w[1].0 - w[0].0) * RATE_HZ).round().max(1.0);
        gap = gap.max(ticks as u64);
        for (a, b) in w[0].1.iter().zip(&w[1].1) {
            largest = largest.max((b - a).abs() / ticks);
        }
    }
    let span_ticks = (samples.last().unwrap().0 - samples[0].0) * RATE_HZ;
    (largest, gap, (samples.len() - 1) as f64 / span_ticks)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_hundred_swaps_in_two_seconds_keep_the_rate_limit_and_the_tick_and_the_last_one_wins() {
    let logs = tempfile::tempdir().unwrap();
    let domain = ros_glue::private_domain_id(120);
    let (mut sim, mut controller, mut manager) =
        common::start_sim_suite(domain, &["--ros-args", "-p", "mode:=paced"], logs.path());
    let mut me = common::test_node("swap_storm_test", domain);
    let traj = topics::JOINT_TRAJECTORY.subscribe(&mut me);
    let states = topics::CONTROLLER_STATE.subscribe(&mut me);
    let active = topics::ACTIVE_POLICY.subscribe(&mut me);
    let swap = services::SWAP_POLICY.client(&mut me);
    let clock = me.subscription::<Clock>("/clock", qos::CLOCK).unwrap();
    let traj = traj.async_stream();
    let states = states.async_stream();
    let active = active.async_stream();
    let clock = clock.async_stream();
    futures::pin_mut!(traj, states, active, clock);

    // Walking on the initial policy.
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        for n in [&mut sim, &mut controller, &mut manager] {
            n.assert_running();
        }
        assert!(
            Instant::now() < deadline,
            "the controller never ran morf_indirect"
        );
        if let Ok(Some(Ok((s, _)))) =
            tokio::time::timeout(Duration::from_millis(500), states.next()).await
            && s.active_policy == "morf_indirect"
            && s.tick > 120
        {
            break;
        }
    }
    me.wait_for_service(&swap, Duration::from_secs(30))
        .await
        .unwrap();
    let model = robot_model::RobotModel::load_by_name("morf").unwrap();
    let limit = common::max_step_rad(&model, RATE_HZ);

    // The rate before the storm, on this machine now (after what the reader queued).
    common::drain(&mut traj);
    common::drain(&mut clock);
    let (before, sim_gap_before) =
        futures::join!(record(&mut traj, 2.0), clock_gap(&mut clock, 2.0));
    let (step_before, gap_before, rate_before) = steps(&before);

    // The storm, recorded meanwhile.
    let names = [
        "morf_indirect",
        "morf_direct",
        "morf_cpg_only",
        "morf_semi_indirect",
    ];
    let storm = async {
        let mut tick = tokio::time::interval(Duration::from_millis(20));
        let mut replies = Vec::new();
        let t0 = Instant::now();
        for k in 0..100 {
            tick.tick().await;
            let req = SwapPolicyRequest {
                name: names[k % names.len()].into(),
            };
            let r = tokio::time::timeout(Duration::from_secs(5), swap.async_call_service(req))
                .await
                .unwrap_or_else(|_| panic!("swap {k} not answered within 5 s"))
                .expect("swap call");
            replies.push(r);
        }
        (replies, t0.elapsed())
    };
    let ((replies, storm_time), during, sim_gap_during) =
        futures::join!(storm, record(&mut traj, 3.0), clock_gap(&mut clock, 3.0));
    let last = names[99 % names.len()];
    assert_eq!(replies.len(), 100);
    for (k, r) in replies.iter().enumerate() {
        assert!(r.success, "swap {k}: {}", r.message);
        assert_eq!(r.active_policy, names[k % names.len()], "swap {k}");
    }
    let (step_during, gap_during, rate_during) = steps(&during);
    // After the storm: the queued swap and its cross-fade end.
    let after = record(&mut traj, 3.0).await;
    let (step_after, gap_after, rate_after) = steps(&after);
    eprintln!(
        "100 swaps in {storm_time:.2?}; joint_trajectory per second of sim time: before {:.1} Hz (largest gap {gap_before} ticks, step {step_before:.4} rad), \
         during {:.1} Hz ({} samples in 3 s of wall time, gap {gap_during}, step {step_during:.4}; /clock gaps {sim_gap_before} before, {sim_gap_during} during), after {:.1} Hz (gap {gap_after}, step {step_after:.4}); limit {limit:.4} rad/tick",
        rate_before * RATE_HZ,
        rate_during * RATE_HZ,
        during.len(),
        rate_after * RATE_HZ,
    );
    assert!(storm_time < Duration::from_secs(4), "{storm_time:?}");
    for (what, step) in [
        ("before", step_before),
        ("during", step_during),
        ("after", step_after),
    ] {
        assert!(
            step <= limit + 1e-9,
            "{what} the storm a command stepped {step:.4} rad in a tick (limit {limit:.4})"
        );
    }
    // The tick kept, against the same suite on the same (shared, loaded) machine just
    // before the storm: commands on at least 85 % of the ticks of sim time (paced: the
    // sim keeps wall time) there were before (the storm took 39-41 Hz of 60, 67 %), and
    // no longer gaps than before but by 2 ticks.
    assert!(
        rate_during >= 0.85 * rate_before,
        "commands on {:.0} % of the ticks during the storm ({:.0} % before)",
        100.0 * rate_during,
        100.0 * rate_before
    );
    // Gaps: on this shared machine the controller misses 4-6 ticks now and then without
    // any swap (measured before and after the storm too), and a stalled simulation skips
    // ticks of /clock itself; the storm may not make them worse by more than 4 ticks.
    let quiet = gap_before.max(gap_after).max(sim_gap_during).max(1);
    assert!(
        gap_during <= quiet + 4,
        "a gap of {gap_during} ticks in joint_trajectory during the storm (quiet: {quiet})"
    );

    // The last request is what runs everywhere.
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut seen = None;
    loop {
        assert!(
            Instant::now() < deadline,
            "the controller does not run {last} (last state {seen:?}):\n{}",
            controller.log_text()
        );
        if let Ok(Some(Ok((s, _)))) =
            tokio::time::timeout(Duration::from_millis(500), states.next()).await
        {
            if s.active_policy == last {
                break;
            }
            seen = Some((s.active_policy, s.blending, s.tick));
        }
    }
    // The latched active_policy: its latest sample is the last request.
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut latest = None;
    while Instant::now() < deadline {
        match tokio::time::timeout(Duration::from_millis(500), active.next()).await {
            Ok(Some(Ok((p, _)))) => latest = Some(p.name),
            _ if latest.as_deref() == Some(last) => break,
            _ => {}
        }
    }
    assert_eq!(latest.as_deref(), Some(last), "the latched active_policy");
    let list = services::LIST_POLICIES.client(&mut me);
    let l = ros_glue::testing::call::<cpg_rbf_msgs::srv::ListPolicies>(
        &me,
        &list,
        cpg_rbf_msgs::srv::ListPoliciesRequest::default(),
    )
    .await;
    assert_eq!(l.active_policy, last, "the manager's list_policies");
    for n in [&mut sim, &mut controller, &mut manager] {
        n.assert_running();
    }
}

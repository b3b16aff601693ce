//! The node suite as a user runs it: the real executables, started with `--ros-args`, on a
//! private ROS_DOMAIN_ID over loopback DDS. sim_bridge (lockstep, publishing /clock) +
//! cpg_rbf_controller (use_sim_time) + policy_manager (the shipped policy library) walk
//! MORF forward with no leg found faulty; breaking its middle leg R2 in the simulation is
//! found by policy_manager's joint tracking, which swaps to the MORF-D policy, and MORF keeps
//! walking; repaired and cleared, it swaps back and walks on MORF's policy with no new fault.

mod common;

use std::time::{Duration, Instant};

use common::{NodeProcess, services, topics};

use cpg_rbf_msgs::msg::LegFaults;
use cpg_rbf_msgs::nav_msgs::Odometry;
use cpg_rbf_msgs::srv::{SetLegBroken, SetLegBrokenRequest};
use futures::{FutureExt, StreamExt};
use ros_glue::testing::{call, set_leg_fault};

/// Waits (bounded) until the body has moved `metres` forward of `from_x` on `odom`;
/// returns (x in m, sim time in s) of that sample.
async fn walk<S, I, E>(
    odom: &mut S,
    from_x: f64,
    metres: f64,
    wall_limit: Duration,
    nodes: &mut [&mut NodeProcess],
) -> (f64, f64)
where
    S: futures::Stream<Item = Result<(Odometry, I), E>> + Unpin,
{
    let start = Instant::now();
    let mut last = (from_x, 0.0);
    while start.elapsed() < wall_limit {
        for n in nodes.iter_mut() {
            n.assert_running();
        }
        if let Ok(Some(Ok((o, _)))) =
            tokio::time::timeout(Duration::from_secs(1), odom.next()).await
        {
            let t = o.header.stamp.sec as f64 + o.header.stamp.nanosec as f64 * 1e-9;
            last = (o.pose.pose.position.x, t);
            if last.0 - from_x >= metres {
                return last;
            }
        }
    }
    panic!(
        "MORF moved only {:.3} m of {metres} m in {wall_limit:?} (sim time {:.1} s)",
        last.0 - from_x,
        last.1
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn morf_walks_with_the_suite_and_keeps_walking_after_a_middle_leg_breaks() {
    let logs = tempfile::tempdir().unwrap();
    let domain = ros_glue::private_domain_id(20);
    let (mut sim, mut controller, mut manager) =
        common::start_sim_suite(domain, &["--ros-args", "-p", "mode:=lockstep"], logs.path());

    let mut me = common::test_node("suite_test", domain);
    let odom = topics::ODOM.subscribe(&mut me);
    let active = topics::ACTIVE_POLICY.subscribe(&mut me);
    let faults = topics::LEG_FAULTS.subscribe(&mut me);
    let odom = odom.async_stream();
    let active = active.async_stream();
    let faults = faults.async_stream();
    futures::pin_mut!(odom, active, faults);

    // The manager starts with the no-fault policy of its fault map.
    let first = tokio::time::timeout(Duration::from_secs(30), active.next())
        .await
        .expect("an active policy is latched");
    let (first, _) = first.unwrap().unwrap();
    assert_eq!(first.name, "morf_indirect");

    // Any first sample (moved at least -inf metres) gives the start.
    let (x0, t0) = walk(
        &mut odom,
        0.0,
        f64::NEG_INFINITY,
        Duration::from_secs(60),
        &mut [&mut sim, &mut controller, &mut manager],
    )
    .await;
    // One metre: several 2 s windows of joint tracking on every healthy leg.
    let (x1, t1) = walk(
        &mut odom,
        x0,
        1.0,
        Duration::from_secs(240),
        &mut [&mut sim, &mut controller, &mut manager],
    )
    .await;
    eprintln!("six legs: {:.3} m in {:.1} s of sim time", x1 - x0, t1 - t0);

    // Walking on six healthy legs, no leg was found faulty.
    while let Some(Some(Ok((f, _)))) = faults.next().now_or_never() {
        assert!(
            f.broken_legs.is_empty(),
            "a healthy leg found faulty while walking: {f:?}"
        );
    }

    // Break R2 in the simulation only: policy_manager's joint tracking finds it and swaps.
    let broken = services::SET_LEG_BROKEN.client(&mut me);
    me.wait_for_service(&broken, Duration::from_secs(30))
        .await
        .unwrap();
    let r = call::<SetLegBroken>(
        &me,
        &broken,
        SetLegBrokenRequest {
            leg: "R2".into(),
            broken: true,
        },
    )
    .await;
    assert!(r.success, "{}", r.message);
    let found = tokio::time::timeout(Duration::from_secs(120), async {
        loop {
            let (f, _) = faults.next().await.unwrap().unwrap();
            if !f.broken_legs.is_empty() {
                return f;
            }
        }
    })
    .await
    .expect("the broken leg is found by joint tracking");
    assert_eq!(found.broken_legs, ["R2"]);
    assert_eq!(found.source, LegFaults::SOURCE_JOINT_TRACKING);
    let found_s = found.header.stamp.sec as f64 + found.header.stamp.nanosec as f64 * 1e-9;
    eprintln!("R2 broken at sim time ~{t1:.1} s, found at {found_s:.1} s");
    let swapped = tokio::time::timeout(Duration::from_secs(30), active.next())
        .await
        .expect("the swap is latched");
    assert_eq!(swapped.unwrap().unwrap().0.name, "morf_d_semi_indirect");

    let (x2, t2) = walk(
        &mut odom,
        x1,
        0.3,
        Duration::from_secs(240),
        &mut [&mut sim, &mut controller, &mut manager],
    )
    .await;
    eprintln!(
        "R2 broken, MORF-D policy: {:.3} m in {:.1} s of sim time",
        x2 - x1,
        t2 - t1
    );

    // Repair R2 in the simulation, then clear the fault: back to MORF's policy, and the
    // repaired leg is not found faulty again.
    let r = call::<SetLegBroken>(
        &me,
        &broken,
        SetLegBrokenRequest {
            leg: "R2".into(),
            broken: false,
        },
    )
    .await;
    assert!(r.success, "{}", r.message);
    let fault = services::SET_LEG_FAULT.client(&mut me);
    let r = set_leg_fault(&me, &fault, &["R2"], false).await;
    assert!(r.success, "{}", r.message);
    assert_eq!(r.active_policy, "morf_indirect");
    let (x3, t3) = walk(
        &mut odom,
        x2,
        0.3,
        Duration::from_secs(240),
        &mut [&mut sim, &mut controller, &mut manager],
    )
    .await;
    eprintln!(
        "R2 repaired, MORF policy: {:.3} m in {:.1} s of sim time",
        x3 - x2,
        t3 - t2
    );
    while let Some(Some(Ok((f, _)))) = faults.next().now_or_never() {
        assert!(
            f.broken_legs.is_empty(),
            "a leg found faulty after the repair: {f:?}"
        );
    }
}

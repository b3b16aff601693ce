//! The cpg_rbf_controller node over real DDS (loopback, private domain ids), in-process:
//! its commands equal the core network's tick by tick, it runs bare on the defaults, a swap
//! keeps the phase and never steps a joint faster than its servo, misfit policies are
//! refused without any effect, and with policy_manager it follows swaps and leg faults.

mod common;

use common::*;
use cpg_rbf::{Encoding, LocomotionNetwork, NetworkSettings, Policy};
use cpg_rbf_msgs::{
    diagnostic_msgs::DiagnosticArray,
    msg::Policy as PolicyMsg,
    srv::{SetLegFault, SwapPolicy, SwapPolicyRequest},
};
use ros_glue::{convert::policy_to_msg, private_domain_id, qos};

const DOMAIN_BASE: u16 = 120;

fn positions(t: &Tick) -> &[f64] {
    &t.traj.points[0].positions
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn joint_trajectory_equals_the_core_network_tick_by_tick_on_sim_time() {
    let domain = private_domain_id(DOMAIN_BASE);
    let dir = tempfile::tempdir().unwrap();
    let robot = morf();
    let policy = gentle(&robot.spec, Encoding::Indirect, 11);
    let file = save(dir.path(), "gentle_indirect", &policy);
    let mut probe = Probe::new(domain);
    let mut ctl = start_on_sim_time_with(domain, &file);
    let mut sim = SimDriver::new(&mut probe, 100, 60.0);
    let mut core = LocomotionNetwork::new(&robot.spec, &policy).unwrap();
    let mut want = vec![0.0; 18];
    let names = names(&robot);
    let mut steps = 0u64;
    let mut last_tick = None;
    for _ in 0..120 {
        let tick = sim.step(&mut probe, &mut ctl).await;
        let t = &tick.traj;
        assert_eq!(
            t.joint_names, names,
            "joint names from the URDF, in robot order"
        );
        assert_eq!(t.points.len(), 1, "one point per tick");
        assert_eq!(
            t.points[0].time_from_start.to_nanos(),
            sim.period_ns,
            "time_from_start is one tick"
        );
        assert_eq!(tick.state.active_policy, "gentle_indirect");
        if let Some(last) = last_tick {
            assert_eq!(tick.state.tick, last + 1, "one tick per period of sim time");
        }
        last_tick = Some(tick.state.tick);
        while steps < tick.state.tick {
            core.step(&mut want);
            steps += 1;
        }
        assert_eq!(
            positions(&tick),
            want.as_slice(),
            "tick {}",
            tick.state.tick
        );
        assert_eq!(tick.state.phase_rad, core.cpg().phase_rad());
        assert_eq!(tick.state.cpg_outputs, core.cpg().outputs());
        assert_eq!(tick.state.phi_rad, policy.network.phi_rad);
        assert!(!tick.state.blending);
        assert!((tick.state.frequency_hz - core.frequency_hz()).abs() < 1e-12);
    }
    ctl.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn started_bare_it_stands_in_the_initial_pose_at_about_the_rate() {
    let domain = private_domain_id(DOMAIN_BASE);
    let mut probe = Probe::new(domain);
    let mut ctl = start_controller(domain, &[]);
    let robot = morf();
    let pose = robot.spec.initial_pose_rad();
    let first = next_matching(&mut probe.traj, "joint_trajectory", |_| true).await;
    assert_eq!(first.joint_names.len(), 18);
    let mut stamps = vec![first.header.stamp.to_nanos()];
    while stamps.len() < 61 {
        let t = next_matching(&mut probe.traj, "joint_trajectory", |_| true).await;
        assert_eq!(
            t.points[0].positions, pose,
            "standing still before any policy"
        );
        stamps.push(t.header.stamp.to_nanos());
    }
    let state = next_matching(&mut probe.state, "state", |_| true).await;
    assert_eq!(state.active_policy, "", "no policy yet");
    let mut dt_ms: Vec<f64> = stamps
        .windows(2)
        .map(|w| (w[1] - w[0]) as f64 / 1e6)
        .collect();
    dt_ms.sort_by(f64::total_cmp);
    let median = dt_ms[dt_ms.len() / 2];
    assert!(
        (median - 1000.0 / 60.0).abs() < 2.0,
        "median interval {median} ms at 60 Hz (stamps are the node clock at each tick)"
    );
    ctl.assert_running().await;
    ctl.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_swap_to_morf_d_keeps_the_phase_and_never_exceeds_speed_times_dt() {
    let domain = private_domain_id(DOMAIN_BASE);
    let dir = tempfile::tempdir().unwrap();
    let (robot, robot_d) = (morf(), morf_d());
    let a = wild(&robot.spec, Encoding::Indirect, 21);
    let b = wild(&robot_d.spec, Encoding::SemiIndirect, 22);
    let file = save(dir.path(), "a", &a);
    let mut probe = Probe::new(domain);
    let policy_pub = probe.publisher::<PolicyMsg>("active_policy", qos::LATCHED);
    let mut ctl = start_on_sim_time_with(domain, &file);
    let mut sim = SimDriver::new(&mut probe, 50, 60.0);
    let max_step: Vec<f64> = robot
        .actuators
        .iter()
        .map(|a| a.speed_limit_rad_s / 60.0)
        .collect();
    let mut cpg = LocomotionNetwork::new(&robot.spec, &a)
        .unwrap()
        .cpg()
        .clone();
    let mut steps = 0;
    let mut last: Option<Vec<f64>> = None;
    let mut swapped_at = None;
    let mut limited = 0;
    for k in 0..400 {
        if k == 100 {
            policy_pub.publish(policy_to_msg("b", &b)).expect("publish");
        }
        let tick = sim.step(&mut probe, &mut ctl).await;
        let pos = positions(&tick).to_vec();
        for (j, joint) in robot.spec.joints().enumerate() {
            assert!(
                pos[j] >= joint.lower_rad && pos[j] <= joint.upper_rad,
                "tick {}: {} = {} outside its limits",
                tick.state.tick,
                joint.name,
                pos[j]
            );
        }
        if let Some(last) = &last {
            for j in 0..18 {
                let step = (pos[j] - last[j]).abs();
                assert!(
                    step <= max_step[j] + 1e-12,
                    "tick {}: joint {j} stepped {step} rad > speed x dt {}",
                    tick.state.tick,
                    max_step[j]
                );
                if step > max_step[j] - 1e-9 {
                    limited += 1;
                }
            }
        }
        last = Some(pos.clone());
        // The CPG carries on across the swap exactly as if nothing had been swapped.
        while steps < tick.state.tick {
            cpg.step();
            steps += 1;
        }
        assert_eq!(
            tick.state.phase_rad,
            cpg.phase_rad(),
            "tick {}",
            tick.state.tick
        );
        if tick.state.active_policy == "b" && swapped_at.is_none() {
            swapped_at = Some(tick.state.tick);
            assert!(tick.state.blending, "blending right after the swap");
        }
        if swapped_at.is_some() {
            assert_eq!(tick.state.active_policy, "b");
        }
    }
    let swapped_at = swapped_at.expect("the controller took policy b");
    assert!(limited > 0, "the wild policies make the rate limiter work");
    let held = robot_d.spec.legs[4].broken_pose_rad.clone().unwrap();
    let last = last.unwrap();
    assert_eq!(
        &last[12..15],
        held.as_slice(),
        "MORF-D holds R2 at its broken pose (swapped at tick {swapped_at})"
    );
    ctl.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_misfit_policy_is_refused_and_nothing_changes() {
    let domain = private_domain_id(DOMAIN_BASE);
    let dir = tempfile::tempdir().unwrap();
    let robot = morf();
    let laikago = robot_model::RobotModel::load_by_name("laikago").unwrap();
    let alpha = robot_model::RobotModel::load_by_name("alpha").unwrap();
    let a = gentle(&robot.spec, Encoding::SemiIndirect, 31);
    let file = save(dir.path(), "a", &a);
    let mut probe = Probe::new(domain);
    let policy_pub = probe.publisher::<PolicyMsg>("active_policy", qos::LATCHED);
    let mut diag = probe
        .node
        .subscribe_channel::<DiagnosticArray>("diagnostics", qos::STATE, 100)
        .unwrap();
    let mut ctl = start_on_sim_time_with(domain, &file);
    let mut sim = SimDriver::new(&mut probe, 10, 60.0);
    let mut core = LocomotionNetwork::new(&robot.spec, &a).unwrap();
    let mut want = vec![0.0; 18];
    let mut steps = 0;
    let mut fast = a.clone();
    fast.network.rate_hz = 100.0;
    let mut nan = policy_to_msg("nan", &a);
    nan.weights[5] = f64::NAN;
    let mut ghost = policy_to_msg("ghost", &a);
    ghost.robot = "no_such_robot".into();
    let misfits = [
        (
            policy_to_msg("laikago", &gentle(&laikago.spec, Encoding::Indirect, 32)),
            "not the running robot morf",
        ),
        // Alpha's joints have MORF's names: its policies ran on MORF before.
        (
            policy_to_msg("alpha", &gentle(&alpha.spec, Encoding::Indirect, 32)),
            "not the running robot morf",
        ),
        (policy_to_msg("fast", &fast), "rate_hz"),
        (nan, "weights"),
        (ghost, "no_such_robot"),
    ];
    for (msg, why) in misfits {
        let name = msg.name.clone();
        policy_pub.publish(msg).expect("publish");
        // Refusals are reported on diagnostics at once; the loop keeps ticking meanwhile.
        let mut refused = None;
        for _ in 0..3000 {
            let tick = sim.step(&mut probe, &mut ctl).await;
            while steps < tick.state.tick {
                core.step(&mut want);
                steps += 1;
            }
            assert_eq!(
                positions(&tick),
                want.as_slice(),
                "a refused policy changed the output"
            );
            assert_eq!(tick.state.active_policy, "a");
            while let Ok(d) = diag.try_recv() {
                let s = &d.status[0];
                let value = |k: &str| {
                    s.values
                        .iter()
                        .find(|kv| kv.key == k)
                        .map(|kv| kv.value.clone())
                };
                if value("last_refused_policy").as_deref() == Some(name.as_str()) {
                    refused = Some((s.level, value("last_refusal").unwrap_or_default()));
                }
            }
            if refused.is_some() {
                break;
            }
        }
        let (level, reason) = refused.unwrap_or_else(|| panic!("no refusal of {name} reported"));
        assert_eq!(level, cpg_rbf_msgs::diagnostic_msgs::DiagnosticStatus::WARN);
        assert!(reason.contains(why), "{name}: {reason}");
    }
    ctl.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_policy_manager_the_controller_follows_swaps_and_leg_faults() {
    let domain = private_domain_id(DOMAIN_BASE);
    let dir = tempfile::tempdir().unwrap();
    let (robot, robot_d) = (morf(), morf_d());
    let n = NetworkSettings::default();
    let indirect = Policy::random(
        &robot.spec,
        cpg_rbf::ControllerKind::CpgRbf,
        Encoding::Indirect,
        n,
        0.01,
        41,
    );
    let semi_d = Policy::random(
        &robot_d.spec,
        cpg_rbf::ControllerKind::CpgRbf,
        Encoding::SemiIndirect,
        n,
        0.01,
        42,
    );
    save(dir.path(), "morf_indirect", &indirect);
    save(dir.path(), "morf_d_semi_indirect", &semi_d);
    save(
        dir.path(),
        "morf_semi",
        &gentle(&robot.spec, Encoding::SemiIndirect, 43),
    );
    let mut probe = Probe::new(domain);
    let mut mgr = start_manager(
        domain,
        &[
            "-p",
            &format!("policy_dir:={}", dir.path().display()),
            "-p",
            "tracking.enabled:=false",
        ],
    );
    let mut ctl = start_controller(domain, &["-p", "blend_s:=0.5"]);
    let st = next_matching(&mut probe.state, "state on morf_indirect", |s| {
        s.active_policy == "morf_indirect"
    })
    .await;
    assert!(st.tick > 0);
    mgr.assert_running().await;

    let fault = probe
        .node
        .client::<SetLegFault>("/policy_manager/set_leg_fault")
        .unwrap();
    let set_r2 = |broken: bool| set_leg_fault(&probe.node, &fault, &["R2"], broken);
    let reply = set_r2(true).await;
    assert!(reply.success, "{reply:?}");
    assert_eq!(reply.active_policy, "morf_d_semi_indirect");
    next_matching(&mut probe.state, "state on morf_d_semi_indirect", |s| {
        s.active_policy == "morf_d_semi_indirect"
    })
    .await;
    let held = robot_d.spec.legs[4].broken_pose_rad.clone().unwrap();
    next_matching(&mut probe.traj, "R2 held at its broken pose", |t| {
        t.points[0].positions[12..15] == held[..]
    })
    .await;

    let reply = set_r2(false).await;
    assert!(
        reply.success && reply.active_policy == "morf_indirect",
        "{reply:?}"
    );
    next_matching(&mut probe.state, "back on morf_indirect", |s| {
        s.active_policy == "morf_indirect"
    })
    .await;

    let swap = probe
        .node
        .client::<SwapPolicy>("/policy_manager/swap_policy")
        .unwrap();
    let reply = call::<SwapPolicy>(
        &probe.node,
        &swap,
        SwapPolicyRequest {
            name: "morf_semi".into(),
        },
    )
    .await;
    assert!(reply.success, "{reply:?}");
    next_matching(&mut probe.state, "on morf_semi", |s| {
        s.active_policy == "morf_semi"
    })
    .await;
    ctl.assert_running().await;
    ctl.stop().await;
    mgr.stop().await;
}

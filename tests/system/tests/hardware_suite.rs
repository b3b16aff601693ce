//! The suite on MORF's servo bus: the real executables hardware_bridge, cpg_rbf_controller
//! and policy_manager, the bridge opening an emulated XM430 bus behind a real pseudo-terminal
//! exactly as it would open /dev/ttyUSB0. The controller walks MORF's indirect policy on the
//! servos; an overload injected on R2's CF servo makes the bridge report the leg faulty,
//! policy_manager swaps to the MORF-D policy, and the controller holds R2 at its broken pose
//! while the other legs keep stepping. policy_manager SIGKILLed and restarted without its
//! saved state recovers R2 from the bridge's latched `leg_faults` before it publishes: the
//! controller never runs MORF's healthy policy on the broken robot.

mod common;

use std::time::{Duration, Instant};

use common::{NodeProcess, topics};
use futures::StreamExt;
use servo_bus_emulator::{Emulator, EmulatorConfig, hw_error};

/// MORF's servo IDs in joint order: leg (L1..L3 = 1..3, R1..R3 = 4..6) x 10 + joint.
fn ids() -> Vec<u8> {
    (1..=6u8)
        .flat_map(|leg| (1..=3u8).map(move |j| leg * 10 + j))
        .collect()
}

fn rad(ticks: i32) -> f64 {
    f64::from(ticks - 2048) * std::f64::consts::TAU / 4096.0
}

/// Goal positions (rad) of `id` sampled for `for_s`.
async fn goals(emu: &Emulator, id: u8, for_s: f64) -> Vec<f64> {
    let start = Instant::now();
    let mut out = Vec::new();
    while start.elapsed().as_secs_f64() < for_s {
        if let Some(s) = emu.servo(id) {
            out.push(rad(s.goal_position_ticks()));
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    out
}

/// The goal position (rad) of `id` now.
fn goal(emu: &Emulator, id: u8) -> Option<f64> {
    emu.servo(id).map(|s| rad(s.goal_position_ticks()))
}

fn span(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::MIN, f64::max) - v.iter().copied().fold(f64::MAX, f64::min)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_suite_walks_morf_on_its_servos_and_swaps_when_a_middle_leg_servo_fails() {
    let dir = tempfile::tempdir().unwrap();
    // The shipped hardware.yaml with a quicker stand-up move (the shipped 0.3 rad/s takes 6 s).
    let repo = cpg_rbf::workspace_root();
    let yaml = std::fs::read_to_string(repo.join("robots/morf/hardware.yaml")).unwrap();
    assert!(yaml.contains("startup_speed_rad_s: 0.3"));
    let yaml_path = dir.path().join("hardware.yaml");
    std::fs::write(
        &yaml_path,
        yaml.replace("startup_speed_rad_s: 0.3", "startup_speed_rad_s: 1.5"),
    )
    .unwrap();
    // The servos rest in MORF's standing pose, as a robot put down before power-on.
    let pose = robot_model::RobotModel::load_by_name("morf")
        .unwrap()
        .spec
        .initial_pose_rad();
    let emu = Emulator::spawn(EmulatorConfig::xm430_w350_at(ids().into_iter().zip(pose))).unwrap();

    let domain = ros_glue::private_domain_id(30);
    let hw_config = format!("hardware_config:={}", yaml_path.display());
    let port = format!("port:={}", emu.path().display());
    let mut bridge = NodeProcess::start(
        system_tests::exe("hardware_bridge"),
        domain,
        &["--ros-args", "-p", &hw_config, "-p", &port],
        dir.path(),
    );
    let mut controller = NodeProcess::start(
        system_tests::exe("cpg_rbf_controller"),
        domain,
        &[],
        dir.path(),
    );
    let mut manager =
        NodeProcess::start(system_tests::exe("policy_manager"), domain, &[], dir.path());

    let mut me = common::test_node("hardware_suite_test", domain);
    let active = topics::ACTIVE_POLICY.subscribe(&mut me);
    let active = active.async_stream();
    futures::pin_mut!(active);
    let first = tokio::time::timeout(Duration::from_secs(30), active.next())
        .await
        .expect("a latched policy");
    assert_eq!(first.unwrap().unwrap().0.name, "morf_indirect");

    // Walking: L1's coxa (servo 11) sweeps through a stride.
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        for n in [&mut bridge, &mut controller, &mut manager] {
            n.assert_running();
        }
        let l1 = goals(&emu, 11, 4.0).await;
        if span(&l1) > 0.2 {
            eprintln!("walking: L1 TC goal spans {:.2} rad in 4 s", span(&l1));
            break;
        }
        assert!(
            Instant::now() < deadline,
            "the servos never started stepping (L1 TC span {:.3} rad)",
            span(&l1)
        );
    }

    // R2's CF servo overloads: the bridge reports R2, the manager swaps to MORF-D.
    emu.inject_hardware_error(52, hw_error::OVERLOAD);
    let swapped = tokio::time::timeout(Duration::from_secs(30), active.next())
        .await
        .expect("a swap after the servo fault");
    assert_eq!(swapped.unwrap().unwrap().0.name, "morf_d_semi_indirect");

    // The controller holds R2 at MORF-D's broken pose (its TC, servo 51, and FT, servo 53,
    // still have torque) while L1 keeps stepping.
    let morf_d = robot_model::RobotModel::load_by_name("morf_d").unwrap();
    let pose = morf_d.spec.legs[4]
        .broken_pose_rad
        .clone()
        .expect("MORF-D breaks R2");
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        for n in [&mut bridge, &mut controller, &mut manager] {
            n.assert_running();
        }
        let l1 = goals(&emu, 11, 4.0).await;
        let (r2_tc, r2_ft) = (goal(&emu, 51), goal(&emu, 53));
        let held = r2_tc.is_some_and(|q| (q - pose[0]).abs() < 0.01)
            && r2_ft.is_some_and(|q| (q - pose[2]).abs() < 0.01);
        if held && span(&l1) > 0.2 {
            eprintln!(
                "R2 held at TC {r2_tc:.2?}, FT {r2_ft:.2?} rad; L1 TC spans {:.2} rad",
                span(&l1)
            );
            break;
        }
        assert!(
            Instant::now() < deadline,
            "R2 not held at {pose:?} (TC {r2_tc:?}, FT {r2_ft:?}) or L1 stopped ({:.3} rad)",
            span(&l1)
        );
    }

    // policy_manager killed and restarted with no saved state: only the bridge's latched
    // leg_faults (servo_error, R2) can tell it that R2 is broken.
    let states = topics::CONTROLLER_STATE.subscribe(&mut me);
    let faults = topics::LEG_FAULTS.subscribe(&mut me);
    let states = states.async_stream();
    let faults = faults.async_stream();
    futures::pin_mut!(states, faults);
    // What the bridge and the first manager latched comes first: dropped, so that the
    // faults seen below are the restarted manager's.
    tokio::time::sleep(Duration::from_millis(500)).await;
    common::drain(&mut faults);
    manager.signal("KILL");
    manager.wait_exit(Duration::from_secs(5));
    common::drain(&mut active);
    let restarted = Instant::now();
    let mut manager = NodeProcess::start(
        system_tests::exe("policy_manager"),
        domain,
        &["--ros-args", "-p", "state_file:=none"],
        dir.path(),
    );
    common::watch_restarted_manager(
        restarted,
        ("morf_d_semi_indirect", &["R2"]),
        3.0,
        (&mut states, &mut active, &mut faults),
        &mut [&mut manager, &mut bridge, &mut controller],
    )
    .await;
    let log = manager.log_text();
    assert!(log.contains("recovered leg_faults"), "{log}");
}

//! SIGTERM of a running hardware_bridge process turns every servo's torque off before it
//! exits. The process is this test binary re-run as a child with only
//! `child_hardware_bridge_process` selected, which runs `hardware_bridge::run`
//! exactly as the executable does (tokio signal branch -> TorqueOffHandle); the servo bus
//! emulator lives in the parent, behind a real pty.

mod common;

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::*;
use cpg_rbf_msgs::sensor_msgs::JointState;
use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;
use robot_bridge::testing::{WAIT, eventually, first_where, node};
use ros_glue::{RosArgs, private_domain_id, qos};
use servo_bus_emulator::{Event, reg};

/// The child's ROS arguments, as JSON.
const CHILD_ARGS: &str = "HARDWARE_BRIDGE_TEST_CHILD_ARGS";

#[test]
#[ignore = "run as a child process by sigterm_of_a_spawned_hardware_bridge_turns_every_servo_torque_off"]
fn child_hardware_bridge_process() {
    let Ok(json) = std::env::var(CHILD_ARGS) else {
        return;
    };
    let args: Vec<String> = serde_json::from_str(&json).expect("child args");
    // Never outlive a parent that died.
    std::thread::spawn(|| {
        std::thread::sleep(Duration::from_secs(120));
        eprintln!("child: still running after 120 s, exiting");
        std::process::exit(3);
    });
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime");
    let result = rt.block_on(hardware_bridge::run(
        hardware_bridge::builder().args(RosArgs::parse(args).expect("ROS args")),
    ));
    match result {
        Ok(()) => std::process::exit(0),
        Err(e) => {
            eprintln!("child: {e:#}");
            std::process::exit(1);
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_of_a_spawned_hardware_bridge_turns_every_servo_torque_off() {
    let dir = tempfile::tempdir().expect("tempdir");
    let yaml = test_hardware_yaml(dir.path());
    let emu = emulator();
    let domain = private_domain_id(200);
    let mut ros_args = vec!["hardware_bridge".to_string(), "--ros-args".to_string()];
    ros_args.extend(args(&emu, &yaml));
    let mut child = Command::new(std::env::current_exe().expect("test binary"))
        .args([
            "--ignored",
            "--exact",
            "child_hardware_bridge_process",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_ARGS, serde_json::to_string(&ros_args).expect("json"))
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn the child");
    let mut stderr = child.stderr.take().expect("stderr");
    let stderr_text = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stderr.read_to_string(&mut s);
        s
    });

    // The child is up: standing, and on the wire.
    let pose = initial_pose();
    eventually("the child standing MORF up", WAIT, || {
        morf_ids()
            .iter()
            .zip(&pose)
            .all(|(&id, &q)| {
                emu.servo(id).is_some_and(|s| {
                    s.torque_enabled() && (s.goal_position_ticks() - ticks(q)).abs() <= 2
                })
            })
            .then_some(())
    })
    .await;
    let mut listener = node("listener", domain, &[]);
    let states = listener
        .subscription::<JointState>("joint_states", qos::SENSOR)
        .expect("joint_states");
    let js = first_where(&states, "the child's joint_states", |m| m.name.len() == 18).await;
    assert_eq!(js.name[0], "l1_tc");

    emu.clear_log();
    kill(Pid::from_raw(child.id() as i32), Signal::SIGTERM).expect("SIGTERM");
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if t0.elapsed() > WAIT {
            let _ = child.kill();
            panic!("the child did not exit after SIGTERM");
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    let err = stderr_text.join().unwrap_or_default();
    assert!(status.success(), "child exit {status}; stderr:\n{err}");
    assert!(
        err.contains("SIGTERM"),
        "the child logged the signal:\n{err}"
    );
    for id in morf_ids() {
        assert!(
            !emu.servo(id).expect("servo").torque_enabled(),
            "servo {id} still has torque on after SIGTERM"
        );
    }
    let torque_off_writes = emu
        .log()
        .iter()
        .filter(|e| {
            matches!(e, Event::Write { address, data, .. }
                if *address == reg::TORQUE_ENABLE && data.as_slice() == [0])
        })
        .count();
    assert!(
        torque_off_writes >= morf_ids().len(),
        "every servo got Torque Enable = 0 after the signal ({torque_off_writes} writes)"
    );
}

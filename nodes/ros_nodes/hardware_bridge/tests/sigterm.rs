//! SIGTERM of a running hardware_bridge process turns every servo's torque off before it
//! exits. The process is this test binary re-run as a child with only
//! `child_hardware_bridge_process` selected, which runs `hardware_bridge::run`
//! exactly as the executable does (tokio signal branch -> TorqueOffHandle); the servo bus
//! emulator lives in the parent, behind a real pty.

mod common;

use std::io::Read;
use std::process::Stdio;
use std::time::{Duration, Instant};

use common::*;
use cpg_rbf_msgs::sensor_msgs::JointState;
use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;
use robot_bridge::testing::{WAIT, first_where, node};
use ros_glue::{private_domain_id, qos};
use servo_bus_emulator::{Event, reg};

/// The child's ROS arguments, as JSON.
const CHILD_ARGS: &str = "HARDWARE_BRIDGE_TEST_CHILD_ARGS";

#[test]
#[ignore = "run as a child process by sigterm_of_a_spawned_hardware_bridge_turns_every_servo_torque_off"]
fn child_hardware_bridge_process() {
    child_process(CHILD_ARGS);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_of_a_spawned_hardware_bridge_turns_every_servo_torque_off() {
    let dir = tempfile::tempdir().expect("tempdir");
    let yaml = test_hardware_yaml(dir.path());
    let emu = emulator();
    let domain = private_domain_id(200);
    let mut child = spawn_child(
        "child_hardware_bridge_process",
        CHILD_ARGS,
        &child_ros_args(&emu, &yaml),
        domain,
        Stdio::piped(),
    );
    let mut stderr = child.stderr.take().expect("stderr");
    let stderr_text = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stderr.read_to_string(&mut s);
        s
    });

    // The child is up: standing, and on the wire.
    let pose = initial_pose();
    wait_for_goals(&emu, &pose, "the child standing MORF up").await;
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

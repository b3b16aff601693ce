//! The start-up ramp took the configure time in one step, and followed wall time with no
//! cap per cycle: the first goal after torque-on stepped 0.05-0.13 rad (~7 rad/s against
//! `startup_speed_rad_s` 0.3) and a 0.42 s loop stall became one 0.127 rad write. Now the
//! ramp advances one capped step per cycle: with 0.5 s between configuration and the first
//! cycle and a 0.4 s stall in the middle of the ramp, no goal on the wire steps more than
//! speed x period from the previous one (or from the pose at torque-on). Real backend, the
//! emulated bus behind a pty, real time.

mod common;

use std::time::{Duration, Instant};

use dynamixel_bridge::{Bridge, BridgeState, HardwareConfig, RobotJoint};
use hardware_bridge::{HardwareBackend, HardwareOptions};
use robot_bridge::RobotBackend;
use servo_bus_emulator::{Emulator, EmulatorConfig};

#[test]
fn no_goal_steps_more_than_speed_times_period_after_a_slow_configure_and_a_stall() {
    let model = robot_model::RobotModel::load_by_name("morf").expect("morf");
    // Lying away from the standing pose, so that the ramp has 0.5 rad to go.
    let pose = model.spec.initial_pose_rad();
    let lying = common::lying(&pose);
    let emu = Emulator::spawn(EmulatorConfig::xm430_w350_at(lying.clone())).expect("emulator");
    let yaml = common::repo().join("robots/morf/hardware.yaml");
    let mut hw = HardwareConfig::load(&yaml, Some(&RobotJoint::of(&model))).expect("shipped");
    hw.port = emu.path().to_path_buf();
    let speed = hw.startup_speed_rad_s;
    let bridge = Bridge::new(hw, &yaml).expect("bridge");
    let period = bridge.period();
    let mut backend = HardwareBackend::new(
        bridge,
        &model,
        HardwareOptions {
            hold_until_first_command: true,
            broken_pose_rad: hardware_bridge::DEFAULT_BROKEN_POSE_RAD.to_vec(),
        },
    )
    .expect("backend");
    backend.start_up().expect("configured and activated");
    assert_eq!(backend.bridge().state(), BridgeState::Activating);
    // The slow configure: 0.5 s pass before the first cycle.
    std::thread::sleep(Duration::from_millis(500));
    let t0 = Instant::now();
    let mut cycles = 0u32;
    let mut stalled = false;
    while backend.bridge().state() == BridgeState::Activating {
        backend.step(Instant::now()).expect("cycle");
        cycles += 1;
        if cycles == 60 {
            // A 0.4 s loop stall in the middle of the ramp.
            std::thread::sleep(Duration::from_millis(400));
            stalled = true;
        } else {
            std::thread::sleep(period);
        }
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "never became active"
        );
    }
    assert!(stalled, "the ramp ended before the stall ({cycles} cycles)");
    assert_eq!(backend.bridge().state(), BridgeState::Active);

    let max_step_ticks = speed * period.as_secs_f64() * 4096.0 / std::f64::consts::TAU;
    let goals = common::goal_writes(&emu);
    let mut largest = 0.0f64;
    for (id, rad) in lying {
        let start = common::ticks(rad);
        let g = goals
            .get(&id)
            .unwrap_or_else(|| panic!("no goal written to {id}"));
        let mut previous = start;
        for (k, &t) in g.iter().enumerate() {
            let step = f64::from((t - previous).abs());
            largest = largest.max(step);
            // One tick of rounding either way.
            assert!(
                step <= max_step_ticks + 1.0,
                "servo {id}: goal {k} steps {step} ticks from {previous} (limit {max_step_ticks:.2} + 1)"
            );
            previous = t;
        }
    }
    eprintln!(
        "ramp: {cycles} cycles, largest goal step {largest} ticks (limit {max_step_ticks:.2} ticks = {:.4} rad)",
        speed * period.as_secs_f64()
    );
    // It did reach the pose: the last goals are the standing pose.
    for (id, q) in common::morf_ids().into_iter().zip(&pose) {
        let last = *goals[&id].last().expect("goals");
        assert!(
            (last - common::ticks(*q)).abs() <= 1,
            "servo {id} ends at {last}, pose {}",
            common::ticks(*q)
        );
    }
}

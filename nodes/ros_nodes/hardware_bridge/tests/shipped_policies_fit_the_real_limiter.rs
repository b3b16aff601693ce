//! Every MORF and MORF-D policy shipped in config/policies commands MORF only inside the
//! real robot's joint limiter: 30 s of each policy's targets (the network's own output,
//! from a random start phase) go through the Dynamixel bridge's own command check on the
//! emulated bus, configured from robots/morf/hardware.yaml, and no value is clamped.
//! (The limits are the URDF's, which hardware.yaml refers to.) The paper's output form
//! (`clamp`) would pass that check by construction, since the network itself clamps to
//! the URDF's range; it is refused outright, because the clamp bites and the robot would
//! run a gait nobody trained. Only a bounded map (`tanh`) is shipped for MORF.

mod common;

use std::path::PathBuf;
use std::time::Instant;

use cpg_rbf::{LocomotionNetwork, Policy};
use dynamixel_bridge::{Bridge, BridgeState, RobotJoint};
use robot_model::RobotModel;

fn morf_policies() -> Vec<PathBuf> {
    let dir = common::repo().join("config/policies");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().is_some_and(|e| e == "yaml")
                && Policy::load(p).is_ok_and(|pol| pol.robot == "morf" || pol.robot == "morf_d")
        })
        .collect();
    v.sort();
    v
}

#[test]
fn every_morf_policy_commands_inside_the_real_limiter() {
    let policies = morf_policies();
    assert!(
        policies.len() >= 9,
        "MORF and MORF-D policies: {policies:?}"
    );
    let morf = RobotModel::load_by_name("morf").unwrap();
    let emu = common::emulator();
    let joints = RobotJoint::of(&morf);
    let mut config = dynamixel_bridge::HardwareConfig::load(
        &common::repo().join("robots/morf/hardware.yaml"),
        Some(&joints),
    )
    .unwrap();
    config.port = emu.path().to_path_buf();
    let mut bridge = Bridge::new(config, std::path::Path::new("hardware.yaml")).unwrap();
    bridge.configure().unwrap();
    let t0 = Instant::now();
    bridge.activate(&morf.spec.initial_pose_rad(), t0).unwrap();
    let mut now = t0;
    while bridge.cycle(now).unwrap().state != BridgeState::Active {
        now += bridge.period();
    }
    let names = morf.spec.joint_names();
    for path in &policies {
        let policy = Policy::load(path).unwrap();
        assert!(
            matches!(policy.network.output, cpg_rbf::OutputMap::Tanh { .. }),
            "{}: output map {} (only a bounded map is shipped for the real robot)",
            path.display(),
            policy.network.output.as_str()
        );
        let spec = RobotModel::load_by_name(&policy.robot).unwrap().spec;
        let mut net = LocomotionNetwork::new(&spec, &policy).unwrap();
        net.prerun(377);
        let mut targets = vec![0.0; net.num_joints()];
        for tick in 0..1800 {
            net.step(&mut targets);
            let outcome = bridge.command(now, &names, &targets).unwrap();
            assert!(
                outcome.clamped.is_empty(),
                "{}: tick {tick}: the limiter clamped {:?} (targets {targets:?})",
                path.display(),
                outcome.clamped
            );
        }
        now += bridge.period();
        bridge.cycle(now).unwrap();
    }
}

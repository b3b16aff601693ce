//! The joint-tracking detector against rapier physics: every shipped policy is run by the
//! controller's own policy runner in the simulation at 60 Hz, each tick's commands and the
//! simulated joint positions go through a [`TrackingMonitor`] on the default settings, as
//! policy_manager sees them on `joint_trajectory` and `joint_states`.
//!
//! - No shipped policy makes a healthy leg faulty (legs broken in the policy's robot, such
//!   as MORF-D's R2, are broken in the simulation and not watched, as in the node), but
//!   those whose legs really do not follow ([`NOT_FOLLOWED`]).
//! - MORF's middle leg R2 broken in the simulation mid-walk is found, and only it, within
//!   one window.

use std::path::PathBuf;

use cpg_rbf::{Policy, RobotSpec};
use cpg_rbf_controller::runner::{PolicyRunner, RunnerSettings};
use legged_sim::sim::{SimSettings, Simulation};
use policy_manager::faults::LegSet;
use policy_manager::tracking::{TrackingFault, TrackingMonitor, TrackingSettings};
use robot_model::RobotModel;

const RATE_HZ: f64 = 60.0;

/// Shipped policies a leg does not follow in rapier, found faulty on the default settings:
/// policies that lean on a joint harder than its motor can hold. None today. Pass 7's
/// laikago_direct (not a real gait: 24-25 % of its targets at a limit, pitching 0.34 rad)
/// commanded RH's thigh through 1.44 rad and it moved 0.28 rad of it (a mean error of
/// 0.30 rad over 2 s by 3.7 s); pass 5's bounded with left and right in phase and a front
/// hip moved 0.17 of 0.74 rad; pass 10's is followed. A listed policy must be found
/// faulty, so the list cannot go stale.
const NOT_FOLLOWED: &[&str] = &[];

fn policies_dir() -> PathBuf {
    cpg_rbf::workspace_root().join("config/policies")
}

/// What a run found: faults with their time (s), distance walked (m).
struct Run {
    faults: Vec<(f64, TrackingFault)>,
    distance_m: f64,
}

/// Walks `policy` (a stem in config/policies) for `secs` on the robot it runs on (MORF for
/// MORF-D policies), breaking leg `break_leg.0` of that robot at `break_leg.1` s (held at
/// MORF-D's broken pose).
fn walk(policy: &str, secs: f64, break_leg: Option<(&str, f64)>) -> Run {
    let p = Policy::load(policies_dir().join(format!("{policy}.yaml"))).unwrap();
    let policy_spec: RobotSpec = RobotModel::load_by_name(&p.robot).unwrap().spec;
    let robot = if p.robot == "morf_d" {
        "morf"
    } else {
        p.robot.as_str()
    };
    let model = RobotModel::load_by_name(robot).unwrap();
    let mut runner = PolicyRunner::new(&model, RunnerSettings::default()).unwrap();
    runner.offer(policy, &p, &policy_spec).unwrap();
    let mut sim = Simulation::new(&model, SimSettings::for_robot(&model)).unwrap();
    let names: Vec<String> = model
        .spec
        .joint_names()
        .into_iter()
        .map(String::from)
        .collect();
    let mut monitor = TrackingMonitor::new(&model.spec, TrackingSettings::default());
    // The legs the policy's robot has broken are broken here too, and not watched.
    let mut ignore = LegSet::new();
    for (i, leg) in policy_spec.legs.iter().enumerate() {
        if let Some(pose) = &leg.broken_pose_rad {
            sim.set_leg_broken(i, Some(pose)).unwrap();
            ignore.insert(leg.name.clone());
        }
    }
    let to_break = break_leg.map(|(name, at_s)| {
        let i = model.spec.legs.iter().position(|l| l.name == name).unwrap();
        let pose = RobotModel::load_by_name("morf_d").unwrap().spec.legs[i]
            .broken_pose_rad
            .clone()
            .unwrap();
        (i, pose, (at_s * RATE_HZ).round() as usize)
    });
    let x0 = sim.sensors().body_position_m[0];
    let mut faults = Vec::new();
    for k in 0..(secs * RATE_HZ) as usize {
        let t = k as f64 / RATE_HZ;
        if let Some((i, pose, at)) = &to_break
            && k == *at
        {
            sim.set_leg_broken(*i, Some(pose)).unwrap();
        }
        let command = runner.tick().to_vec();
        sim.set_targets(&command).unwrap();
        monitor.on_command(&names, &command, t);
        sim.step();
        let measured = &sim.sensors().joint_position_rad;
        for f in monitor.on_state(&names, measured, t + 0.5 / RATE_HZ, &ignore) {
            ignore.insert(f.leg.clone()); // as the node does: a faulty leg is broken now
            faults.push((t, f));
        }
    }
    Run {
        faults,
        distance_m: sim.sensors().body_position_m[0] - x0,
    }
}

#[test]
fn no_shipped_policy_makes_a_healthy_leg_faulty() {
    let mut stems: Vec<String> = std::fs::read_dir(policies_dir())
        .unwrap()
        .filter_map(|e| {
            let path = e.unwrap().path();
            (path.extension()? == "yaml").then(|| path.file_stem()?.to_str().map(String::from))?
        })
        .collect();
    stems.sort();
    assert!(stems.len() >= 17, "{stems:?}");
    let mut bad = Vec::new();
    for stem in &stems {
        let run = walk(stem, 20.0, None);
        eprintln!(
            "{stem}: {:.2} m in 20 s, {} tracking faults",
            run.distance_m,
            run.faults.len()
        );
        let expected = NOT_FOLLOWED.contains(&stem.as_str());
        match (expected, run.faults.is_empty()) {
            (false, _) => bad.extend(
                run.faults
                    .iter()
                    .map(|(t, f)| format!("{stem} at {t:.2} s: {f}")),
            ),
            (true, true) => bad.push(format!("{stem}: expected a fault, none found")),
            (true, false) => {
                for (t, f) in &run.faults {
                    eprintln!("  expected: {stem} at {t:.2} s: {f}");
                }
            }
        }
    }
    assert!(bad.is_empty(), "unexpected:\n{}", bad.join("\n"));
}

#[test]
fn a_middle_leg_broken_mid_walk_is_found_within_one_window() {
    let window_s = TrackingSettings::default().time_s;
    for policy in ["morf_indirect", "morf_semi_indirect"] {
        let run = walk(policy, 16.0, Some(("R2", 8.0)));
        let found: Vec<String> = run
            .faults
            .iter()
            .map(|(t, f)| format!("{t:.2} s: {f}"))
            .collect();
        eprintln!("{policy}, R2 broken at 8 s: {found:?}");
        assert_eq!(run.faults.len(), 1, "{policy}: {found:?}");
        let (t, f) = &run.faults[0];
        assert_eq!(f.leg, "R2", "{policy}: {found:?}");
        assert!(
            *t > 8.0 && *t <= 8.0 + window_s + 0.5,
            "{policy}: found at {t:.2} s"
        );
    }
}

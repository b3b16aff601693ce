//! The report of a scripted bag (written with bag_recorder's writer, every moment known):
//! events at the scripted times, distances per phase, the checks failing when the script
//! lacks the detection or has a joint target jumping, the files written.

use std::path::Path;

use bag_recorder::{Bag, BagWriter, TopicSpec, WriterOptions, definitions::Definitions};
use cpg_rbf_demo::{AnalysisOptions, analyze, write_report};
use cpg_rbf_msgs::{
    RosMessage,
    builtin_interfaces::Time,
    diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue},
    msg::{ControllerState, LegFaults, Policy},
    nav_msgs::Odometry,
    rosgraph_msgs::Clock,
    sensor_msgs::JointState,
    std_msgs::Header,
    trajectory_msgs::{JointTrajectory, JointTrajectoryPoint},
};
use rustdds::{CDRSerializerAdapter, no_key::SerializerAdapter};

const T0: u64 = 1_800_000_000_000_000_000;
const TICK: f64 = 1.0 / 60.0;

fn cdr<T: RosMessage>(v: &T) -> Vec<u8> {
    let mut out = vec![0x00, 0x01, 0x00, 0x00];
    out.extend_from_slice(&CDRSerializerAdapter::<T>::to_bytes(v).unwrap());
    out
}

fn stamp(t: f64) -> Time {
    Time::from_nanos((t * 1e9).round() as i64)
}

fn header(t: f64) -> Header {
    Header {
        stamp: stamp(t),
        frame_id: String::new(),
    }
}

fn policy(name: &str, robot: &str, ret: f64) -> Policy {
    Policy {
        name: name.into(),
        robot: robot.into(),
        controller: "cpg_rbf".into(),
        encoding: "indirect".into(),
        return_value: ret,
        iteration: 350,
        seed: 4,
        ..Default::default()
    }
}

/// Forward speed (m/s) of the scripted run at sim time `t`.
fn speed(t: f64) -> f64 {
    match t {
        t if t < 0.5 => 0.0,
        t if t < 10.0 => 0.15,
        t if t < 11.52 => 0.0,
        t if t < 20.12 => 0.12,
        _ => 0.14,
    }
}

struct Script {
    detect: bool,
    jump_at: Option<f64>,
    /// Heading change, rad/s (the body walks along its heading).
    turn_rad_s: f64,
    /// From then on the body lies on its back.
    flip_at: Option<f64>,
}

impl Script {
    fn plain() -> Script {
        Script {
            detect: true,
            jump_at: None,
            turn_rad_s: 0.0,
            flip_at: None,
        }
    }
}

fn write_bag(dir: &Path, script: &Script) {
    let mut w = BagWriter::create(dir, WriterOptions::default()).unwrap();
    let mut add = |name: &str, t: &str| {
        w.add_topic(TopicSpec {
            name: name.into(),
            type_name: t.into(),
            offered_qos: vec![],
            definition: Definitions::suite().ros2msg(t),
        })
        .unwrap()
    };
    let clock = add("/clock", Clock::TYPE_NAME.as_str());
    let odom = add("/odom", Odometry::TYPE_NAME.as_str());
    let pol = add("/active_policy", Policy::TYPE_NAME.as_str());
    let state = add(
        "/cpg_rbf_controller/state",
        ControllerState::TYPE_NAME.as_str(),
    );
    let diag = add("/diagnostics", DiagnosticArray::TYPE_NAME.as_str());
    let faults = add("/leg_faults", LegFaults::TYPE_NAME.as_str());
    let traj = add("/joint_trajectory", JointTrajectory::TYPE_NAME.as_str());
    let js = add("/joint_states", JointState::TYPE_NAME.as_str());
    let model = robot_model::RobotModel::load_by_name("morf").unwrap();
    let names: Vec<String> = model
        .spec
        .legs
        .iter()
        .flat_map(|l| l.joints.iter().map(|j| j.name.clone()))
        .collect();
    let at = |t: f64| T0 + (t * 1e9).round() as u64;
    let (mut x, mut y) = (0.0, 0.0);
    let mut active = String::new();
    for k in 0..=1800 {
        let t = k as f64 * TICK;
        let log = at(t);
        w.write(clock, log, log, &cdr(&Clock { clock: stamp(t) }))
            .unwrap();
        let yaw = script.turn_rad_s * t;
        x += speed(t) * TICK * yaw.cos();
        y += speed(t) * TICK * yaw.sin();
        let mut o = Odometry {
            header: header(t),
            ..Default::default()
        };
        o.pose.pose.position.x = x;
        o.pose.pose.position.y = y;
        o.pose.pose.position.z = 0.11;
        let q = &mut o.pose.pose.orientation;
        if script.flip_at.is_some_and(|f| t >= f) {
            // Rolled 180 degrees.
            (q.x, q.y, q.z, q.w) = (1.0, 0.0, 0.0, 0.0);
        } else {
            (q.x, q.y, q.z, q.w) = (0.0, 0.0, (yaw / 2.0).sin(), (yaw / 2.0).cos());
        }
        w.write(odom, log, log, &cdr(&o)).unwrap();
        // Policies: latched samples, then the controller's ticks on them.
        let want = match t {
            t if t < 0.5 => "",
            t if t < 11.52 || (!script.detect && t < 20.12) => "morf_indirect",
            t if t < 20.12 => "morf_d_semi_indirect",
            _ => "morf_indirect",
        };
        if want != active {
            let p = if want == "morf_d_semi_indirect" {
                policy(want, "morf_d", 1.48)
            } else {
                policy(want, "morf", 1.19)
            };
            if !want.is_empty() {
                // policy_manager publishes a moment before the controller's first tick.
                w.write(pol, log - 5_000_000, log, &cdr(&p)).unwrap();
            }
            active = want.to_string();
        }
        let st = ControllerState {
            header: header(t),
            active_policy: if active.is_empty() {
                "standing".into()
            } else {
                active.clone()
            },
            tick: k,
            ..Default::default()
        };
        w.write(state, log, log, &cdr(&st)).unwrap();
        // The bridge's diagnostics: every second, and at the break and the repair.
        let broken = (10.0..20.0).contains(&t);
        if k % 60 == 0 || k == 600 || k == 1200 {
            let a = DiagnosticArray {
                header: header(t),
                status: vec![DiagnosticStatus {
                    name: "sim_bridge: loop".into(),
                    values: vec![KeyValue {
                        key: "broken_legs".into(),
                        value: if broken { "R2".into() } else { String::new() },
                    }],
                    ..Default::default()
                }],
            };
            w.write(diag, log, log, &cdr(&a)).unwrap();
        }
        if script.detect && k == 690 {
            let f = LegFaults {
                header: header(t),
                broken_legs: vec!["R2".into()],
                source: LegFaults::SOURCE_JOINT_TRACKING.into(),
            };
            w.write(faults, log, log, &cdr(&f)).unwrap();
        }
        if script.detect && k == 1206 {
            let f = LegFaults {
                header: header(t),
                broken_legs: vec![],
                source: LegFaults::SOURCE_SERVICE.into(),
            };
            w.write(faults, log, log, &cdr(&f)).unwrap();
        }
        // Joints: a triangle wave stepping 0.02 rad per tick (the limit is 0.03), the
        // measurement two ticks behind; optionally one 0.1 rad jump.
        let tri = |k: i64| {
            let p = (k.rem_euclid(100)) as f64;
            0.02 * if p < 50.0 { p } else { 100.0 - p }
        };
        let mut target: Vec<f64> = (0..names.len()).map(|j| tri(k as i64 + j as i64)).collect();
        if let Some(ja) = script.jump_at
            && (t - ja).abs() < TICK / 2.0
        {
            target[4] += 0.1;
        }
        let measured: Vec<f64> = (0..names.len())
            .map(|j| tri(k as i64 - 2 + j as i64))
            .collect();
        let jt = JointTrajectory {
            header: header(t),
            joint_names: names.clone(),
            points: vec![JointTrajectoryPoint {
                positions: target,
                ..Default::default()
            }],
        };
        w.write(traj, log, log, &cdr(&jt)).unwrap();
        let s = JointState {
            header: header(t),
            name: names.clone(),
            position: measured,
            ..Default::default()
        };
        w.write(js, log, log, &cdr(&s)).unwrap();
    }
    w.finish().unwrap();
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn the_scripted_run_is_reported_at_its_times_and_passes() {
    let dir = tempfile::tempdir().unwrap();
    let bag_dir = dir.path().join("bag");
    write_bag(&bag_dir, &Script::plain());
    let bag = Bag::open(&bag_dir).unwrap();
    let a = analyze(&bag, &AnalysisOptions::default()).unwrap();
    let e = &a.events;
    let tol = TICK * 1.01;
    assert!(close(e.start_s.unwrap(), 0.5, tol), "{e:?}");
    assert!(close(e.break_s.unwrap(), 10.0, 1e-6), "{e:?}");
    assert_eq!(e.broken_legs, "R2");
    let d = e.detected.as_ref().unwrap();
    assert!(close(d.t_s, 11.5, 1e-6) && d.legs == ["R2"], "{d:?}");
    let s = e.swapped.as_ref().unwrap();
    assert_eq!(s.to, "morf_d_semi_indirect");
    assert!(close(s.t_s, 11.52, tol), "{s:?}");
    assert!(close(e.repair_s.unwrap(), 20.0, 1e-6));
    assert!(close(e.cleared_s.unwrap(), 20.1, 1e-6));
    let b = e.swapped_back.as_ref().unwrap();
    assert!(close(b.t_s, 20.12, tol) && b.to == "morf_indirect", "{b:?}");
    assert!(close(e.detection_delay_s().unwrap(), 1.5, 1e-6));

    // Distances per phase from the scripted speeds.
    let phase = |needle: &str| {
        a.phases
            .iter()
            .find(|p| p.name.contains(needle))
            .unwrap_or_else(|| panic!("{needle}: {:?}", a.phases))
    };
    let six = phase("six legs");
    assert!(close(six.distance_m, 0.15 * 9.5, 0.01), "{six:?}");
    let five = phase("morf_d_semi_indirect running");
    assert!(close(five.speed_m_s, 0.12, 0.005), "{five:?}");
    let back = phase("back on the first policy");
    assert!(close(back.speed_m_s, 0.14, 0.005), "{back:?}");
    assert!(close(back.mean_height_m, 0.11, 1e-9));
    let total: f64 = (0..=1800).map(|k| speed(k as f64 * TICK) * TICK).sum();
    assert!(
        close(a.distance_m, total - speed(0.0) * TICK, 1e-9),
        "{}",
        a.distance_m
    );

    // Joint steps: 0.02 rad per tick against MORF's 1.8 rad/s x 1/60 s = 0.03 rad.
    assert_eq!(a.swaps.len(), 2);
    for w in &a.swaps {
        assert!(close(w.tick_s, TICK, 1e-6));
        assert!(
            close(w.max_step_ratio(), 0.02 / 0.03, 1e-6),
            "{}",
            w.max_step_ratio()
        );
        assert_eq!(w.joints.len(), 18);
    }
    assert_eq!(a.policies.len(), 2);
    assert_eq!(a.policies[1].name, "morf_d_semi_indirect");
    assert!(close(a.policies[1].return_value, 1.48, 1e-12));
    let rate = a.topics.iter().find(|t| t.name == "/odom").unwrap();
    assert!(close(rate.rate_hz, 60.0, 0.01), "{rate:?}");
    assert!(a.passed(), "{:#?}", a.checks);

    let out = dir.path().join("report");
    let files = write_report(&a, &out).unwrap();
    let md = std::fs::read_to_string(&files.markdown).unwrap();
    assert!(
        md.contains("(PASS)") && md.contains("1.50 s after the break"),
        "{md}"
    );
    assert_eq!(files.figures.len(), 6, "walk + 2 swaps, PNG and SVG");
    for f in &files.figures {
        assert!(
            std::fs::metadata(f).unwrap().len() > 1000,
            "{}",
            f.display()
        );
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&files.json).unwrap()).unwrap();
    assert!(close(
        json["distance_m"].as_f64().unwrap(),
        a.distance_m,
        1e-12
    ));
}

#[test]
fn a_missing_detection_and_a_jumping_target_fail_their_checks() {
    let dir = tempfile::tempdir().unwrap();
    let no_detect = dir.path().join("no_detect");
    write_bag(
        &no_detect,
        &Script {
            detect: false,
            ..Script::plain()
        },
    );
    let a = analyze(&Bag::open(&no_detect).unwrap(), &AnalysisOptions::default()).unwrap();
    assert!(!a.passed());
    let failed: Vec<&str> = a
        .checks
        .iter()
        .filter(|c| !c.ok)
        .map(|c| c.what.as_str())
        .collect();
    assert!(
        failed.contains(&"the broken leg was found by joint tracking")
            && failed.contains(&"the controller swapped to the policy for the broken leg"),
        "{failed:?}"
    );

    let jump = dir.path().join("jump");
    write_bag(
        &jump,
        &Script {
            jump_at: Some(11.6),
            ..Script::plain()
        },
    );
    let a = analyze(&Bag::open(&jump).unwrap(), &AnalysisOptions::default()).unwrap();
    let smooth = a
        .checks
        .iter()
        .find(|c| c.what.contains("within servo speed x dt"))
        .unwrap();
    assert!(!smooth.ok, "{smooth:?}");
    assert!(
        a.swaps[0].max_step_ratio() > 2.5,
        "{}",
        a.swaps[0].max_step_ratio()
    );
}

#[test]
fn walking_is_measured_along_the_heading_and_a_fall_fails_the_run() {
    //! A demo run was reported as walking backwards: MORF had turned around and walked on,
    //! its odom x went down. Walking is measured along the body's heading.
    let dir = tempfile::tempdir().unwrap();
    let turning = dir.path().join("turning");
    // Half a turn per 20 s: after the swap back MORF walks towards -x.
    write_bag(
        &turning,
        &Script {
            turn_rad_s: std::f64::consts::PI / 20.0,
            ..Script::plain()
        },
    );
    let a = analyze(&Bag::open(&turning).unwrap(), &AnalysisOptions::default()).unwrap();
    let back = a
        .phases
        .iter()
        .find(|p| p.name.contains("back on the first policy"))
        .unwrap();
    assert!(back.distance_m < 0.0, "x goes back while turning: {back:?}");
    assert!(
        close(back.walked_m, 0.14 * (30.0 - 20.12), 0.01),
        "{back:?}"
    );
    assert!(a.passed(), "{:#?}", a.checks);
    assert!(close(
        a.distance_m,
        a.odom.last().unwrap().x_m - a.odom[0].x_m,
        1e-12
    ));

    let fallen = dir.path().join("fallen");
    write_bag(
        &fallen,
        &Script {
            flip_at: Some(25.0),
            ..Script::plain()
        },
    );
    let a = analyze(&Bag::open(&fallen).unwrap(), &AnalysisOptions::default()).unwrap();
    assert!(
        close(a.events.flipped_s.unwrap(), 25.0, TICK),
        "{:?}",
        a.events.flipped_s
    );
    let upright = a
        .checks
        .iter()
        .find(|c| c.what == "MORF stayed upright")
        .unwrap();
    assert!(
        !upright.ok && upright.detail.contains("25.0"),
        "{upright:?}"
    );
    assert!(!a.passed());
}

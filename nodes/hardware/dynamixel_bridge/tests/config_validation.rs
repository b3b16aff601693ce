//! Configuration validation: every shipped file parses, and each class of mistake is
//! reported with the file and the field.

mod common;

use std::path::Path;

use common::{MORF_JOINTS, load_for_morf, morf_hardware_yaml, morf_model};
use dynamixel_bridge::{DxlError, HardwareConfig};

fn shipped_text() -> String {
    std::fs::read_to_string(morf_hardware_yaml()).expect("read hardware.yaml")
}

fn load_modified(edit: impl FnOnce(&str) -> String) -> DxlError {
    let original = shipped_text();
    let text = edit(&original);
    assert_ne!(text, original, "the edit did not change the file");
    let path = Path::new("robots/morf/hardware-test.yaml");
    load_for_morf(Some(&text), path).expect_err("the modified file must be refused")
}

#[test]
fn shipped_morf_hardware_yaml_is_valid_for_morfs_joints() {
    let c = load_for_morf(None, &morf_hardware_yaml()).expect("valid");
    let maps = c.joint_maps();
    assert_eq!(maps.len(), 18);
    let ids: Vec<u8> = maps.iter().map(|m| m.id).collect();
    assert_eq!(ids, common::morf_ids(), "ids follow leg x 10 + joint");
    assert_eq!(maps[0].leg, "L1");
    assert_eq!(maps[17].leg, "R3");
    assert!(c.bus_budget().fits(c.control_rate_hz, c.bus_headroom));
}

#[test]
fn the_servos_get_the_robots_ranges_mirrored_left_to_right() {
    let c = load_for_morf(None, &morf_hardware_yaml()).expect("valid");
    let model = morf_model();
    let maps = c.joint_maps();
    let get = |n: &str| &maps.iter().find(|j| j.name == n).expect(n).calibration;
    for joint in model.spec.joints() {
        let cal = get(&joint.name);
        assert_eq!(
            (cal.min_rad, cal.max_rad),
            (joint.lower_rad, joint.upper_rad),
            "{}: the servo's limits are the URDF's",
            joint.name
        );
    }
    for k in 1..=3 {
        let l = get(&format!("l{k}_tc"));
        let r = get(&format!("r{k}_tc"));
        assert!(
            (l.min_rad + r.max_rad).abs() < 1e-9 && (l.max_rad + r.min_rad).abs() < 1e-9,
            "l{k}_tc [{}, {}] is not the mirror of r{k}_tc [{}, {}]",
            l.min_rad,
            l.max_rad,
            r.min_rad,
            r.max_rad
        );
    }
}

#[test]
fn a_limit_in_hardware_yaml_may_tighten_but_not_widen_the_robots_range() {
    let tight = shipped_text().replace(
        "name: l1_cf, id: 12, direction: 1, zero_offset_ticks: 0",
        "name: l1_cf, id: 12, direction: 1, zero_offset_ticks: 0, max_rad: 2.0",
    );
    let c = load_for_morf(Some(&tight), Path::new("hw.yaml")).expect("tighter is fine");
    assert_eq!(c.joint_maps()[1].calibration.max_rad, 2.0);
    let e = load_modified(|t| {
        t.replace(
            "name: l1_ft, id: 13, direction: 1, zero_offset_ticks: 0",
            "name: l1_ft, id: 13, direction: 1, zero_offset_ticks: 0, min_rad: -3.05",
        )
    });
    let msg = e.to_string();
    assert!(
        msg.contains("hardware-test.yaml: joints[2] (l1_ft).min_rad: -3.05 rad widens"),
        "{msg}"
    );
}

#[test]
fn without_a_robot_the_limits_must_be_in_the_file() {
    let e = HardwareConfig::load(&morf_hardware_yaml(), None).expect_err("no limits");
    assert!(
        e.to_string().contains("joints[0] (l1_tc).min_rad: missing"),
        "{e}"
    );
}

#[test]
fn ids_default_from_the_scheme_when_not_given() {
    let e = shipped_text()
        .replace("id: 11, ", "")
        .replace("id: 63, ", "");
    let c = load_for_morf(Some(&e), Path::new("x.yaml")).expect("valid");
    let maps = c.joint_maps();
    assert_eq!((maps[0].id, maps[17].id), (11, 63));
}

#[test]
fn duplicate_id_names_file_field_and_both_joints() {
    let e = load_modified(|t| t.replace("id: 22,", "id: 21,"));
    let msg = e.to_string();
    assert!(matches!(e, DxlError::DuplicateId { id: 21, .. }), "{e:?}");
    assert!(msg.contains("hardware-test.yaml"), "{msg}");
    assert!(msg.contains("joints[4] (l2_cf).id"), "{msg}");
    assert!(msg.contains("l2_tc"), "{msg}");
}

#[test]
fn unknown_joint_names_file_and_field() {
    let e = load_modified(|t| t.replace("name: r2_ft", "name: r2_tibia"));
    let msg = e.to_string();
    assert!(
        matches!(&e, DxlError::UnknownJoint { joint, .. } if joint == "r2_tibia"),
        "{e:?}"
    );
    assert!(
        msg.contains("hardware-test.yaml: joints[14] (r2_tibia).name"),
        "{msg}"
    );
}

#[test]
fn missing_robot_joint_is_reported() {
    let path = Path::new("hw.yaml");
    let c = load_for_morf(None, &morf_hardware_yaml()).expect("valid");
    let mut expected = MORF_JOINTS.to_vec();
    expected.push("tail");
    let e = c
        .validate(path, Some(&expected))
        .expect_err("tail has no servo");
    assert!(
        e.to_string()
            .contains("hw.yaml: joints: robot joint tail has no servo"),
        "{e}"
    );
}

#[test]
fn limit_outside_servo_range_names_file_and_field() {
    // A robot whose l1_cf reaches 3.5 rad: 2282 ticks past 2048, beyond 4095.
    let model = morf_model();
    let mut joints = dynamixel_bridge::RobotJoint::of(&model);
    joints[1].upper_rad = 3.5;
    let e = HardwareConfig::from_yaml_str(
        &shipped_text(),
        Path::new("robots/morf/hardware-test.yaml"),
        Some(&joints),
    )
    .expect_err("refused");
    let msg = e.to_string();
    assert!(
        matches!(e, DxlError::LimitOutsideServoRange { .. }),
        "{e:?}"
    );
    assert!(
        msg.contains("hardware-test.yaml: joints[1] (l1_cf).max_rad"),
        "{msg}"
    );
}

#[test]
fn zero_offset_and_direction_can_push_a_limit_out_of_range() {
    //! A limit that fits with offset 0 may not fit with a calibration offset.
    let e = load_modified(|t| {
        t.replace(
            "name: l1_cf, id: 12, direction: 1, zero_offset_ticks: 0",
            "name: l1_cf, id: 12, direction: -1, zero_offset_ticks: -1500",
        )
    });
    assert!(
        e.to_string().contains("joints[1] (l1_cf).max_rad"),
        "reversed servo: max_rad is the low tick end: {e}"
    );
}

#[test]
fn impossible_rate_names_the_field_and_prints_the_budget() {
    let e = load_modified(|t| t.replace("control_rate_hz: 100.0", "control_rate_hz: 400.0"));
    let msg = e.to_string();
    assert!(matches!(e, DxlError::RateTooHigh { .. }), "{e:?}");
    assert!(
        msg.contains("hardware-test.yaml: control_rate_hz: 400 Hz does not fit"),
        "{msg}"
    );
    assert!(msg.contains("sync write 104 B"), "budget is printed: {msg}");
}

#[test]
fn default_return_delay_makes_100_hz_impossible() {
    let e = load_modified(|t| t.replace("return_delay_us: 0", "return_delay_us: 500"));
    assert!(matches!(e, DxlError::RateTooHigh { .. }), "{e:?}");
}

#[test]
fn unknown_key_is_a_parse_error_with_line() {
    let e =
        load_modified(|t| t.replace("bus_headroom: 0.8", "bus_headroom: 0.8\nbus_hedroom: 0.7"));
    match &e {
        DxlError::Parse { line, .. } => assert!(line.is_some(), "{e}"),
        other => panic!("expected a parse error, got {other:?}"),
    }
    assert!(e.to_string().contains("bus_hedroom"), "{e}");
}

#[test]
fn bad_direction_and_watchdog_order_are_refused() {
    let e = load_modified(|t| t.replacen("direction: 1,", "direction: 2,", 1));
    assert!(e.to_string().contains("direction must be 1 or -1"), "{e}");
    let e = load_modified(|t| t.replace("torque_off_after_ms: 2000", "torque_off_after_ms: 100"));
    assert!(
        e.to_string().contains("watchdog.torque_off_after_ms"),
        "{e}"
    );
    let e = load_modified(|t| t.replace("baud_rate: 1000000", "baud_rate: 1000001"));
    assert!(
        e.to_string().contains("hardware-test.yaml: baud_rate"),
        "{e}"
    );
    let e = load_modified(|t| t.replace("max_speed_rad_s: 1.8", "max_speed_rad_s: 9.0"));
    assert!(e.to_string().contains("max_speed_rad_s"), "{e}");
}

#[test]
fn validation_happens_before_the_port_is_opened() {
    //! A bad config must fail in `new`, with no I/O: the port here does not exist.
    let mut c = load_for_morf(None, &morf_hardware_yaml()).expect("valid");
    c.port = "/nonexistent/ttyUSB9".into();
    c.control_rate_hz = 10_000.0;
    let e = dynamixel_bridge::Bridge::new(c, Path::new("hw.yaml")).expect_err("refused");
    assert!(matches!(e, DxlError::RateTooHigh { .. }), "{e:?}");
}

//! The guided calibration (issue 11, "Calibration and the first power-on") against the
//! emulator on a real pty, with scripted answers: offsets found, a reversed servo found, a
//! bad answer refused, an out-of-range result refused; the calibration file named by
//! hardware.yaml is loaded by the bridge, and a missing or malformed one is a typed error.

mod common;

use std::f64::consts::TAU;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use dynamixel_bridge::calibration::{self, Settings};
use dynamixel_bridge::{Bridge, Direction, DxlError, HardwareConfig, RobotJoint};
use servo_bus_emulator::{Emulator, servo::reg};
use servo_bus_emulator::{EmulatorConfig, Event};

const TPR: f64 = 4096.0 / TAU;

/// The reference angle of each MORF joint (the shipped `reference_pose_rad`: TC 0, CF 0,
/// FT at its upper limit, -90 deg).
fn reference(name: &str) -> f64 {
    static POSE: std::sync::OnceLock<std::collections::BTreeMap<String, f64>> =
        std::sync::OnceLock::new();
    let pose = POSE.get_or_init(|| {
        common::load_for_morf(None, &common::morf_hardware_yaml())
            .expect("shipped")
            .reference_pose_rad
    });
    pose[&name[3..]]
}

/// The robot as built: per joint (configuration order) its true direction and offset.
struct Truth {
    direction: Vec<Direction>,
    offset: Vec<i32>,
}

impl Truth {
    fn forward_with_offsets() -> Self {
        Self {
            direction: vec![Direction::Forward; 18],
            // -60..+59 ticks, a different offset for every servo (FT's lower limit is 114
            // ticks from the end of the servo's range with offset 0).
            offset: (0..18).map(|i| 7 * i - 60).collect(),
        }
    }

    /// Servo readings with the legs in the reference pose.
    fn emulator(&self) -> Emulator {
        let emu = Emulator::spawn(EmulatorConfig::xm430_w350(common::morf_ids())).expect("emu");
        for (i, (&id, name)) in common::morf_ids()
            .iter()
            .zip(common::MORF_JOINTS)
            .enumerate()
        {
            let ticks = 2048.0
                + f64::from(self.offset[i])
                + self.direction[i].sign() * reference(name) * TPR;
            emu.with_servo(id, |s| s.set_shaft_position(ticks.round() as i32));
        }
        emu
    }
}

/// The shipped hardware.yaml copied into a temporary folder, loaded without calibration,
/// with the port of `emu`.
fn setup(emu: &Emulator) -> (tempfile::TempDir, PathBuf, HardwareConfig, Vec<f64>) {
    let dir = tempfile::tempdir().expect("tempdir");
    let hw = dir.path().join("hardware.yaml");
    std::fs::copy(common::morf_hardware_yaml(), &hw).expect("copy");
    let model = common::morf_model();
    let joints = RobotJoint::of(&model);
    let mut config = HardwareConfig::load_uncalibrated(&hw, Some(&joints)).expect("load");
    config.port = emu.path().to_path_buf();
    let standing = calibration::standing_pose(&config, &model).expect("standing pose");
    (dir, hw, config, standing)
}

/// "y" to start, then one answer per joint.
fn answers(per_joint: &[&str]) -> String {
    let mut s = String::from("y\n");
    for a in per_joint {
        s.push_str(a);
        s.push('\n');
    }
    s
}

fn run(
    config: &HardwareConfig,
    hw: &Path,
    standing: &[f64],
    script: &str,
) -> (Result<calibration::Calibration, DxlError>, String) {
    let mut out = Vec::new();
    let r = calibration::calibrate(
        config,
        hw,
        standing,
        Settings::default(),
        Cursor::new(script.as_bytes().to_vec()),
        &mut out,
    );
    (r, String::from_utf8_lossy(&out).into_owned())
}

/// Torque off on every servo, and PWM Limit, position limits and mode as they were.
fn assert_left_as_found(emu: &Emulator, before: &[(u8, u32, u32, u32, u8)]) {
    for &(id, pwm, min, max, mode) in before {
        let s = emu.servo(id).expect("servo");
        assert!(!s.torque_enabled(), "servo {id} left with torque on");
        assert_eq!(
            (
                s.register_u32(reg::PWM_LIMIT) & 0xffff,
                s.register_u32(reg::MIN_POSITION_LIMIT),
                s.register_u32(reg::MAX_POSITION_LIMIT),
                s.register_u8(reg::OPERATING_MODE)
            ),
            (pwm, min, max, mode),
            "servo {id}: settings not put back"
        );
    }
}

fn settings_of(emu: &Emulator) -> Vec<(u8, u32, u32, u32, u8)> {
    common::morf_ids()
        .into_iter()
        .map(|id| {
            let s = emu.servo(id).expect("servo");
            (
                id,
                s.register_u32(reg::PWM_LIMIT) & 0xffff,
                s.register_u32(reg::MIN_POSITION_LIMIT),
                s.register_u32(reg::MAX_POSITION_LIMIT),
                s.register_u8(reg::OPERATING_MODE),
            )
        })
        .collect()
}

#[test]
fn offsets_are_found_and_the_bridge_loads_the_file() {
    let truth = Truth::forward_with_offsets();
    let emu = truth.emulator();
    let before = settings_of(&emu);
    let (_dir, hw, config, standing) = setup(&emu);
    let (r, out) = run(&config, &hw, &standing, &answers(&["y"; 18]));
    let cal = r.unwrap_or_else(|e| panic!("{e}\n{out}"));
    for (i, f) in cal.joints.iter().enumerate() {
        assert_eq!(f.direction, Direction::Forward, "{}", f.name);
        assert_eq!(f.zero_offset_ticks, truth.offset[i], "{}", f.name);
        // The check moved the servo by the step (+0.1 rad, or -0.1 rad where + leaves the
        // range: FT at its upper limit) and no more.
        let want = (f.step_rad * TPR).round() as i32;
        assert!(
            (f.moved_ticks - want).abs() <= 3,
            "{}: moved {} ticks",
            f.name,
            f.moved_ticks
        );
    }
    assert!(cal.joints.iter().any(|f| f.step_rad > 0.0));
    assert!(
        cal.joints
            .iter()
            .filter(|f| f.name.ends_with("_ft"))
            .all(|f| f.step_rad < 0.0)
    );
    // The check ran with the low PWM limit, and everything was put back.
    let low = Settings::default().pwm_limit;
    assert!(emu.log().iter().any(|e| matches!(e,
        Event::Write { address, data, .. } if *address == reg::PWM_LIMIT && data[..] == low.to_le_bytes())));
    assert_left_as_found(&emu, &before);

    // Written: the calibration file, and hardware.yaml names it with every other line kept.
    let original = std::fs::read_to_string(&hw).expect("read");
    let file = hw.with_file_name("calibration.yaml");
    let model = common::morf_model();
    let joints = RobotJoint::of(&model);
    let loaded = calibration::write(&cal.file, &hw, &file, Some(&joints)).expect("write");
    let now = std::fs::read_to_string(&hw).expect("read");
    let changed: Vec<(&str, &str)> = original
        .lines()
        .zip(now.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(original.lines().count(), now.lines().count());
    assert_eq!(
        changed,
        vec![(
            "# calibration: calibration.yaml",
            "calibration: calibration.yaml"
        )]
    );
    for (j, &o) in loaded.joints.iter().zip(&truth.offset) {
        assert_eq!(
            (j.direction, j.zero_offset_ticks),
            (Direction::Forward, o),
            "{}",
            j.name
        );
    }
    // The bridge on the calibrated file reads the reference pose (the check brings each
    // servo back to within 3 ticks of where it was).
    let mut config = loaded;
    config.port = emu.path().to_path_buf();
    let mut bridge = Bridge::new(config, &hw).expect("bridge");
    let report = bridge.configure().expect("configure");
    for (name, q) in common::MORF_JOINTS.iter().zip(&report.present_rad) {
        assert!((q - reference(name)).abs() <= 3.5 / TPR, "{name}: {q} rad");
    }
    bridge.shutdown().expect("shutdown");
}

#[test]
fn a_reversed_servo_is_found() {
    let mut truth = Truth::forward_with_offsets();
    truth.direction[4] = Direction::Reverse; // l2_cf (servo 22) mounted the other way round
    truth.direction[14] = Direction::Reverse; // r2_ft (servo 53)
    let emu = truth.emulator();
    let (_dir, hw, config, standing) = setup(&emu);
    let mut per_joint = vec!["y"; 18];
    // The person sees l2_cf and r2_ft move the wrong way.
    per_joint[4] = "n";
    per_joint[14] = "no";
    let (r, out) = run(&config, &hw, &standing, &answers(&per_joint));
    let cal = r.unwrap_or_else(|e| panic!("{e}\n{out}"));
    for (i, f) in cal.joints.iter().enumerate() {
        assert_eq!(f.direction, truth.direction[i], "{}", f.name);
        assert_eq!(f.zero_offset_ticks, truth.offset[i], "{}", f.name);
        assert_eq!(f.as_shown, ![4, 14].contains(&i), "{}", f.name);
    }
    assert!(
        out.contains("l2_cf (servo 22) moved +0.10 rad: did you see the femur (thigh) LIFT"),
        "{out}"
    );
}

#[test]
fn a_bad_answer_is_refused_and_asked_again() {
    let truth = Truth::forward_with_offsets();
    let emu = truth.emulator();
    let (_dir, hw, config, standing) = setup(&emu);
    let mut script = String::from("y\nmaybe\n\ny\n"); // l1_tc: two refused answers, then y
    for _ in 1..18 {
        script.push_str("y\n");
    }
    let (r, out) = run(&config, &hw, &standing, &script);
    let cal = r.unwrap_or_else(|e| panic!("{e}\n{out}"));
    assert!(
        out.contains("\"maybe\" is not an answer: type y or n"),
        "{out}"
    );
    assert_eq!(cal.joints[0].direction, Direction::Forward);
}

#[test]
fn no_usable_answer_refuses_the_calibration_with_torque_off() {
    let truth = Truth::forward_with_offsets();
    let emu = truth.emulator();
    let before = settings_of(&emu);
    let (_dir, hw, config, standing) = setup(&emu);
    // Three bad answers for l1_cf.
    let (r, out) = run(&config, &hw, &standing, "y\ny\nx\nyy\n1\n");
    match r {
        Err(DxlError::CalibrationRefused(m)) => assert!(m.contains("l1_cf"), "{m}"),
        other => panic!("{other:?}\n{out}"),
    }
    assert_left_as_found(&emu, &before);
    // End of input (no one answering) is refused too.
    let (r, _) = run(&config, &hw, &standing, "y\ny\n");
    assert!(matches!(r, Err(DxlError::CalibrationRefused(_))), "{r:?}");
    assert_left_as_found(&emu, &before);
    // "n" to the reference pose question stops before anything moves.
    let (r, _) = run(&config, &hw, &standing, "n\n");
    assert!(matches!(r, Err(DxlError::CalibrationRefused(_))), "{r:?}");
}

#[test]
fn a_result_outside_the_servo_range_is_refused() {
    let mut truth = Truth::forward_with_offsets();
    // l1_ft mounted 200 ticks off: its lower limit (-170 deg, 1934 ticks below its zero)
    // would be servo position -86.
    truth.offset[2] = -200;
    let emu = truth.emulator();
    let before = settings_of(&emu);
    let (dir, hw, config, standing) = setup(&emu);
    let (r, out) = run(&config, &hw, &standing, &answers(&["y"; 18]));
    match r {
        Err(DxlError::CalibrationRefused(m)) => {
            assert!(
                m.contains("l1_ft") && m.contains("outside the servo's range"),
                "{m}"
            )
        }
        other => panic!("{other:?}\n{out}"),
    }
    assert_left_as_found(&emu, &before);
    assert!(!dir.path().join("calibration.yaml").exists());
}

#[test]
fn the_standing_pose_must_fit_the_servo_range_too() {
    let truth = Truth::forward_with_offsets();
    let emu = truth.emulator();
    let (_dir, hw, config, mut standing) = setup(&emu);
    // A standing pose past the servo's range (the limits fit: only the pose is refused).
    standing[0] = 4.0;
    let (r, out) = run(&config, &hw, &standing, &answers(&["y"; 18]));
    match r {
        Err(DxlError::CalibrationRefused(m)) => {
            assert!(m.contains("l1_tc's standing pose"), "{m}")
        }
        other => panic!("{other:?}\n{out}"),
    }
}

/// hardware.yaml with `calibration: calibration.yaml` and that file's `text`.
fn load_with_calibration(text: Option<&str>) -> Result<HardwareConfig, DxlError> {
    let dir = tempfile::tempdir().expect("tempdir");
    let hw = dir.path().join("hardware.yaml");
    let shipped = std::fs::read_to_string(common::morf_hardware_yaml()).expect("read");
    std::fs::write(&hw, calibration::refer_to(&shipped, "calibration.yaml")).expect("write");
    if let Some(t) = text {
        std::fs::write(dir.path().join("calibration.yaml"), t).expect("write");
    }
    common::load_for_morf(None, &hw)
}

fn every_joint(f: impl Fn(usize, &str, u8) -> String) -> String {
    let mut s = String::from("joints:\n");
    for (i, (name, id)) in common::MORF_JOINTS
        .iter()
        .zip(common::morf_ids())
        .enumerate()
    {
        s.push_str(&f(i, name, id));
    }
    s
}

#[test]
fn the_calibration_file_is_applied_and_its_errors_name_file_and_field() {
    let good = every_joint(|i, name, id| {
        format!(
            "  - {{ name: {name}, id: {id}, direction: {}, zero_offset_ticks: {} }}\n",
            if i == 1 { -1 } else { 1 },
            i
        )
    });
    let c = load_with_calibration(Some(&good)).expect("good file");
    assert_eq!(c.joints[1].direction, Direction::Reverse);
    assert_eq!(c.joints[5].zero_offset_ticks, 5);

    let e = load_with_calibration(None)
        .expect_err("missing file")
        .to_string();
    assert!(
        e.contains("hardware.yaml: calibration: ")
            && e.contains("calibration.yaml: file: cannot read it"),
        "{e}"
    );

    let typo = good.replacen("zero_offset_ticks", "zero_ofset_ticks", 1);
    let e = load_with_calibration(Some(&typo)).expect_err("unknown field");
    assert!(matches!(e, DxlError::Calibration { .. }), "{e:?}");
    let e = e.to_string();
    assert!(
        e.contains("calibration.yaml: line 2") && e.contains("zero_ofset_ticks"),
        "{e}"
    );

    let missing: String = good
        .lines()
        .filter(|l| !l.contains("r3_ft"))
        .map(|l| format!("{l}\n"))
        .collect();
    let e = load_with_calibration(Some(&missing))
        .expect_err("missing joint")
        .to_string();
    assert!(e.contains("joints: no entry for joint r3_ft"), "{e}");

    let wrong_id = good.replacen("id: 11,", "id: 12,", 1);
    let e = load_with_calibration(Some(&wrong_id))
        .expect_err("id")
        .to_string();
    assert!(
        e.contains("joints[0] (l1_tc).id: calibrated on servo 12"),
        "{e}"
    );

    // An offset that pushes a limit out of the servo's range: the existing rule, at load.
    let far = good.replacen("zero_offset_ticks: 2 }", "zero_offset_ticks: -300 }", 1);
    let e = load_with_calibration(Some(&far))
        .expect_err("range")
        .to_string();
    assert!(
        e.contains("l1_ft") && e.contains("outside the servo's range"),
        "{e}"
    );
}

#[test]
fn the_tool_runs_on_stdin_answers_and_writes_both_files() {
    let truth = Truth::forward_with_offsets();
    let emu = truth.emulator();
    let dir = tempfile::tempdir().expect("tempdir");
    let hw = dir.path().join("hardware.yaml");
    std::fs::copy(common::morf_hardware_yaml(), &hw).expect("copy");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_dxl_bridge_check"))
        .current_dir(cpg_rbf::workspace_root())
        .args(["calibrate"])
        .arg(&hw)
        .args(["--robot", "morf", "--port"])
        .arg(emu.path())
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    use std::io::Write;
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(answers(&["y"; 18]).as_bytes())
        .expect("answers");
    let out = child.wait_with_output().expect("wait");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.path().join("calibration.yaml")).expect("written");
    assert!(
        text.contains("{ name: l1_tc, id: 11, direction: 1, zero_offset_ticks: -60"),
        "{text}"
    );
    let model = common::morf_model();
    let c = HardwareConfig::load(&hw, Some(&RobotJoint::of(&model))).expect("loads");
    assert_eq!(c.joints[17].zero_offset_ticks, truth.offset[17]);
    for id in common::morf_ids() {
        assert!(!emu.servo(id).expect("servo").torque_enabled());
    }
}

/// A flag of the other mode, an unknown flag or a second file is a usage error (exit 2,
/// the usage on stderr) before any file or port is opened.
#[test]
fn the_other_modes_flags_are_usage_errors() {
    let hw = common::morf_hardware_yaml();
    let hw = hw.to_str().expect("UTF-8 path");
    for args in [
        vec![hw, "--out", "x.yaml"],
        vec!["calibrate", hw, "--hold"],
        vec![hw, "--colour", "red"],
        vec!["--out", "x.yaml", hw],
        vec![hw, hw],
        vec![],
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_dxl_bridge_check"))
            .args(&args)
            .output()
            .expect("runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("usage: dxl_bridge_check"),
            "{args:?}: {stderr}"
        );
    }
}

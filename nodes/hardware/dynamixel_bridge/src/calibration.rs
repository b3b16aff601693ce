//! The servo calibration: the file a `hardware.yaml` names (`calibration:`), and the guided
//! calibration of a first power-on that writes it (`dxl_bridge_check calibrate`).
//!
//! The guided calibration, with the robot hung up and the e-stop (power switch) at hand:
//! 1. every servo pinged (model checked) and torque off;
//! 2. the user puts the legs in the reference pose (`reference_pose_rad` of hardware.yaml,
//!    drawn in the README) and confirms; every Present Position is read and
//!    `zero_offset_ticks = reading - 2048 - direction * reference_rad * 4096 / (2 pi)`;
//! 3. each joint in turn: a low PWM Limit and a slow Profile Velocity, torque on, a move of
//!    [`Settings::step_rad`] (+, or - where + would leave the joint's range), and the user
//!    says whether the joint moved the way the README shows for that sign (`y`/`n`; `n`
//!    reverses the servo's direction); back to the start, torque off;
//! 4. the result is refused (nothing written) if a joint limit (the existing
//!    [`HardwareConfig::validate`] rule) or the standing pose falls outside the servo's
//!    range; every servo's PWM Limit, position limits and operating mode are put back, and
//!    torque is off on every exit path.
//!
//! Answers are lines on any [`BufRead`] (stdin for a person, a script for tests): `y`/`yes`
//! or `n`/`no`; anything else is refused and asked again, at most [`MAX_ASKS`] times.

use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::config::HardwareConfig;
use crate::convert::{Direction, JointCalibration};
use crate::error::DxlError;
use crate::model::reg;
use crate::port::{self, CommError, DxlBus};

/// One joint of a calibration file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationEntry {
    pub name: String,
    /// The servo ID it was calibrated on (checked against hardware.yaml).
    pub id: u8,
    pub direction: Direction,
    pub zero_offset_ticks: i32,
    /// The reference angle (rad) and the reading (ticks) it was computed from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reading_ticks: Option<i32>,
}

/// A calibration file: every joint of its hardware.yaml, once.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationFile {
    pub joints: Vec<CalibrationEntry>,
}

fn cal_err(hardware: &Path, file: &Path, field: impl Into<String>, reason: String) -> DxlError {
    DxlError::Calibration {
        path: hardware.to_path_buf(),
        file: file.to_path_buf(),
        field: field.into(),
        reason,
    }
}

impl CalibrationFile {
    /// Reads `file`, named by `hardware`'s `calibration` field.
    pub fn load(hardware: &Path, file: &Path) -> Result<Self, DxlError> {
        let text = std::fs::read_to_string(file)
            .map_err(|e| cal_err(hardware, file, "file", format!("cannot read it: {e}")))?;
        serde_yaml::from_str(&text).map_err(|e| {
            let at = e
                .location()
                .map(|l| format!("line {}", l.line()))
                .unwrap_or_else(|| "yaml".into());
            cal_err(hardware, file, at, e.to_string())
        })
    }

    /// Replaces `config`'s directions and offsets; every joint of `config` must have exactly
    /// one entry, with the servo ID `config` gives it.
    pub fn apply(
        &self,
        config: &mut HardwareConfig,
        hardware: &Path,
        file: &Path,
    ) -> Result<(), DxlError> {
        let mut seen = vec![false; config.joints.len()];
        for (i, e) in self.joints.iter().enumerate() {
            let field = format!("joints[{i}] ({})", e.name);
            let Some(k) = config.joints.iter().position(|j| j.name == e.name) else {
                return Err(cal_err(
                    hardware,
                    file,
                    format!("{field}.name"),
                    format!("{} has no joint {}", hardware.display(), e.name),
                ));
            };
            if std::mem::replace(&mut seen[k], true) {
                return Err(cal_err(
                    hardware,
                    file,
                    format!("{field}.name"),
                    format!("joint {} is calibrated twice", e.name),
                ));
            }
            let id = config.id_of(&config.joints[k]).unwrap_or(0);
            if id != e.id {
                return Err(cal_err(
                    hardware,
                    file,
                    format!("{field}.id"),
                    format!(
                        "calibrated on servo {} but {} drives {} with servo {id}: calibrate again",
                        e.id,
                        hardware.display(),
                        e.name
                    ),
                ));
            }
            let j = &mut config.joints[k];
            j.direction = e.direction;
            j.zero_offset_ticks = e.zero_offset_ticks;
        }
        if let Some(k) = seen.iter().position(|s| !s) {
            return Err(cal_err(
                hardware,
                file,
                "joints",
                format!("no entry for joint {}", config.joints[k].name),
            ));
        }
        Ok(())
    }

    /// The file's text: a comment saying where it comes from, then one line per joint.
    pub fn to_yaml(&self, hardware: &Path) -> String {
        let mut s = format!(
            "# Servo calibration of {}, written by `dxl_bridge_check calibrate` (guided\n\
             # calibration, README of dynamixel_bridge). zero_offset_ticks = reading_ticks - 2048\n\
             # - direction * reference_rad * 4096 / (2 pi). Calibrate again after remounting a servo.\n\
             joints:\n",
            hardware.display()
        );
        for e in &self.joints {
            s.push_str(&format!(
                "  - {{ name: {}, id: {}, direction: {}, zero_offset_ticks: {}",
                e.name,
                e.id,
                i8::from(e.direction),
                e.zero_offset_ticks
            ));
            if let Some(r) = e.reference_rad {
                s.push_str(&format!(", reference_rad: {r}"));
            }
            if let Some(t) = e.reading_ticks {
                s.push_str(&format!(", reading_ticks: {t}"));
            }
            s.push_str(" }\n");
        }
        s
    }
}

/// `hardware_text` (a hardware.yaml) made to name `file` in its top-level `calibration`
/// field, every other line (comments included) unchanged: an existing `calibration:` line
/// is replaced, else a commented-out `# calibration:` line, else one is appended.
pub fn refer_to(hardware_text: &str, file: &str) -> String {
    let line = format!("calibration: {file}");
    let lines: Vec<&str> = hardware_text.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.starts_with("calibration:"))
        .or_else(|| lines.iter().position(|l| l.starts_with("# calibration:")));
    let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    match at {
        Some(k) => out[k] = line,
        None => {
            out.push("# Written by dxl_bridge_check calibrate.".into());
            out.push(line);
        }
    }
    let mut s = out.join("\n");
    s.push('\n');
    s
}

/// How the guided calibration moves the servos.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// The direction check's move (rad).
    pub step_rad: f64,
    /// PWM Limit (register 36, 0.113 % units; 885 = 100 %) during the check.
    pub pwm_limit: u16,
    /// Profile Velocity during the check (rad/s).
    pub speed_rad_s: f64,
    /// A move not done within this is an error (blocked joint, PWM too low).
    pub move_timeout: Duration,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            step_rad: 0.1,
            pwm_limit: 177, // 20 %
            speed_rad_s: 0.2,
            move_timeout: Duration::from_secs(5),
        }
    }
}

/// At most this many answers per question (a bad answer is asked again).
pub const MAX_ASKS: usize = 3;

/// PWM Limit (XM430, EEPROM).
const PWM_LIMIT: u16 = 36;

/// What the user was asked about one joint, and what was found.
#[derive(Debug, Clone, PartialEq)]
pub struct JointFinding {
    pub name: String,
    pub id: u8,
    pub reading_ticks: i32,
    pub reference_rad: f64,
    /// The move of the direction check (rad, joint convention as configured before).
    pub step_rad: f64,
    /// Ticks the servo actually moved.
    pub moved_ticks: i32,
    /// The user's answer: the joint moved as shown for that sign.
    pub as_shown: bool,
    pub direction: Direction,
    pub zero_offset_ticks: i32,
}

/// The result of [`calibrate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    pub joints: Vec<JointFinding>,
    pub file: CalibrationFile,
}

/// What a move of `step_rad` looks like on MORF (joint names `<leg>_<role>`, legs `l*` and
/// `r*`; a positive TC turns a right leg forward and a left leg backward, a positive CF
/// lifts the femur, a positive FT unfolds the tibia towards a straight leg).
pub fn motion_hint(name: &str, step_rad: f64) -> String {
    let up = step_rad > 0.0;
    let left = name.starts_with('l');
    match name.rsplit_once('_').map(|(_, r)| r) {
        Some("tc") => {
            if up != left {
                "the leg turn FORWARD (towards the head)".into()
            } else {
                "the leg turn BACKWARD (towards the tail)".into()
            }
        }
        Some("cf") if up => "the femur (thigh) LIFT (foot away from the ground)".into(),
        Some("cf") => "the femur (thigh) LOWER (foot towards the ground)".into(),
        Some("ft") if up => "the tibia UNFOLD (towards a straight leg)".into(),
        Some("ft") => "the tibia FOLD (towards the femur)".into(),
        _ => format!(
            "the joint turn in its {} direction (README drawing)",
            if up { "positive" } else { "negative" }
        ),
    }
}

struct Ask<R, W> {
    input: R,
    output: W,
}

impl<R: BufRead, W: Write> Ask<R, W> {
    fn say(&mut self, text: &str) {
        let _ = writeln!(self.output, "{text}");
        let _ = self.output.flush();
    }

    /// y -> true, n -> false; other answers are refused and asked again.
    fn yes_no(&mut self, question: &str) -> Result<bool, DxlError> {
        for _ in 0..MAX_ASKS {
            let _ = write!(self.output, "{question} [y/n] ");
            let _ = self.output.flush();
            let mut line = String::new();
            let n = self
                .input
                .read_line(&mut line)
                .map_err(|e| DxlError::CalibrationRefused(format!("reading the answer: {e}")))?;
            if n == 0 {
                return Err(DxlError::CalibrationRefused(
                    "no answer (end of input)".into(),
                ));
            }
            match line.trim().to_ascii_lowercase().as_str() {
                "y" | "yes" => return Ok(true),
                "n" | "no" => return Ok(false),
                other => self.say(&format!("  {other:?} is not an answer: type y or n")),
            }
        }
        Err(DxlError::CalibrationRefused(format!(
            "no y/n answer in {MAX_ASKS} tries to: {question}"
        )))
    }
}

/// What each servo's EEPROM held before the check (put back at the end).
#[derive(Debug, Clone, Copy)]
struct Saved {
    id: u8,
    mode: u8,
    pwm: u16,
    min: u32,
    max: u32,
}

fn servo_err(name: &str, id: u8, operation: &'static str, e: impl std::fmt::Display) -> DxlError {
    DxlError::Servo {
        id,
        joint: name.to_string(),
        operation,
        message: e.to_string(),
    }
}

/// One transaction with the library's timing, tried up to 3 times (a late reply on a
/// loaded machine is discarded by the next instruction); every step here is idempotent.
/// Writes servo `id`'s Goal Position (ticks), with [`tx`]'s retries.
fn write_goal(bus: &mut DxlBus, name: &str, id: u8, ticks: i32) -> Result<(), DxlError> {
    tx(
        bus,
        |b| b.write_u32(id, reg::GOAL_POSITION, ticks as u32),
        name,
        id,
        "write goal position",
    )
}

/// Servo `id`'s present position (ticks), read with [`tx`]'s retries.
fn present_position(bus: &mut DxlBus, name: &str, id: u8) -> Result<i32, DxlError> {
    tx(
        bus,
        |b| b.read_u32(id, reg::PRESENT_POSITION),
        name,
        id,
        "read present position",
    )
    .map(|ticks| ticks as i32)
}

fn tx<T>(
    bus: &mut DxlBus,
    mut f: impl FnMut(&mut DxlBus) -> Result<dynamixel2::Response<T>, dynamixel2::TransferError>,
    name: &str,
    id: u8,
    operation: &'static str,
) -> Result<T, DxlError> {
    let mut last = None;
    for _ in 0..3 {
        match f(bus) {
            Ok(r) => return Ok(r.data),
            Err(e) => last = Some(CommError::from(&e)),
        }
    }
    Err(servo_err(
        name,
        id,
        operation,
        last.map_or_else(String::new, |e| e.to_string()),
    ))
}

/// Runs the guided calibration on `config`'s bus (loaded with
/// [`HardwareConfig::load_uncalibrated`]: its directions are the first guess), for the
/// robot standing at `standing_rad` (configuration order). Nothing is written to any
/// file; the caller writes [`Calibration::file`]. Torque is off on return, whatever it is.
pub fn calibrate<R: BufRead, W: Write>(
    config: &HardwareConfig,
    config_path: &Path,
    standing_rad: &[f64],
    settings: Settings,
    input: R,
    output: W,
) -> Result<Calibration, DxlError> {
    let maps = config.joint_maps();
    if standing_rad.len() != maps.len() {
        return Err(DxlError::LengthMismatch {
            names: maps.len(),
            values: standing_rad.len(),
        });
    }
    let mut reference = Vec::with_capacity(maps.len());
    for (i, j) in config.joints.iter().enumerate() {
        let role = j.name.rsplit_once('_').map_or("", |(_, r)| r);
        let r = config
            .reference_pose_rad
            .get(role)
            .copied()
            .ok_or_else(|| DxlError::InvalidConfig {
                path: config_path.to_path_buf(),
                field: "reference_pose_rad".into(),
                reason: format!("no angle for role {role:?} of joints[{i}] ({})", j.name),
            })?;
        let c = &maps[i].calibration;
        if !(r.is_finite() && (c.min_rad..=c.max_rad).contains(&r)) {
            return Err(DxlError::InvalidConfig {
                path: config_path.to_path_buf(),
                field: format!("reference_pose_rad.{role}"),
                reason: format!(
                    "{r} rad is outside the range [{}, {}] rad of {}",
                    c.min_rad, c.max_rad, j.name
                ),
            });
        }
        reference.push(r);
    }
    let mut bus =
        port::open(&config.port, config.baud_rate).map_err(|source| DxlError::OpenPort {
            port: config.port.clone(),
            source,
        })?;
    let ids: Vec<u8> = maps.iter().map(|m| m.id).collect();
    let mut ask = Ask { input, output };
    let mut saved = Vec::new();
    let result = run(
        &mut bus,
        config,
        config_path,
        &reference,
        standing_rad,
        settings,
        &mut ask,
        &mut saved,
    );
    // Whatever happened: torque off (confirmed; 2 retries, the 3 tries of `tx`), then the
    // EEPROM put back (it needs torque off).
    let mut restore_failures = Vec::new();
    let unconfirmed = match crate::bridge::torque_off_confirmed(&mut bus, &ids, 2) {
        Ok(report) => report.unconfirmed,
        Err(e) => {
            restore_failures.push(e);
            Vec::new()
        }
    };
    for m in maps.iter().filter(|m| unconfirmed.contains(&m.id)) {
        restore_failures.push(servo_err(
            &m.name,
            m.id,
            "torque off",
            "Torque Enable neither read back 0 nor acknowledged a write of 0",
        ));
    }
    for s in &saved {
        let name = maps
            .iter()
            .find(|m| m.id == s.id)
            .map_or("?", |m| m.name.as_str());
        let steps = [
            tx(
                &mut bus,
                |b| b.write_u8(s.id, reg::OPERATING_MODE, s.mode),
                name,
                s.id,
                "restore operating mode",
            ),
            tx(
                &mut bus,
                |b| b.write_u16(s.id, PWM_LIMIT, s.pwm),
                name,
                s.id,
                "restore pwm limit",
            ),
            tx(
                &mut bus,
                |b| b.write_u32(s.id, reg::MIN_POSITION_LIMIT, s.min),
                name,
                s.id,
                "restore min position limit",
            ),
            tx(
                &mut bus,
                |b| b.write_u32(s.id, reg::MAX_POSITION_LIMIT, s.max),
                name,
                s.id,
                "restore max position limit",
            ),
        ];
        restore_failures.extend(steps.into_iter().filter_map(Result::err));
    }
    let calibration = result?;
    if !restore_failures.is_empty() {
        return Err(DxlError::Servos {
            operation: "restore the servo settings after calibration",
            failures: restore_failures,
        });
    }
    ask.say("calibration accepted");
    Ok(calibration)
}

#[allow(clippy::too_many_arguments)]
fn run<R: BufRead, W: Write>(
    bus: &mut DxlBus,
    config: &HardwareConfig,
    config_path: &Path,
    reference: &[f64],
    standing_rad: &[f64],
    settings: Settings,
    ask: &mut Ask<R, W>,
    saved: &mut Vec<Saved>,
) -> Result<Calibration, DxlError> {
    let maps = config.joint_maps();
    let ids: Vec<u8> = maps.iter().map(|m| m.id).collect();
    let expected = config.servo_model.model_number();
    let mut failures = Vec::new();
    for m in &maps {
        let mut last = String::new();
        let mut found = None;
        for _ in 0..3 {
            match bus.ping(m.id) {
                Ok(p) => {
                    found = Some(p.data.model);
                    break;
                }
                Err(e) => last = CommError::from(&e).to_string(),
            }
        }
        match found {
            None => failures.push(servo_err(&m.name, m.id, "ping", last)),
            Some(model) if model != expected => failures.push(DxlError::WrongModel {
                id: m.id,
                joint: m.name.clone(),
                found: model,
                expected,
                model: config.servo_model.name(),
            }),
            Some(_) => {}
        }
    }
    if !failures.is_empty() {
        return Err(DxlError::Servos {
            operation: "ping",
            failures,
        });
    }
    port::sync_write_u8_all(bus, reg::TORQUE_ENABLE, &ids, 0).map_err(|e| DxlError::BusWrite {
        operation: "torque off",
        source: e,
    })?;
    ask.say(&format!(
        "{} servos found, torque off. Hang the robot up (legs free), keep the e-stop (power \
         switch) at hand, and put every leg in the reference pose (README of dynamixel_bridge, \
         'Guided calibration'): {}.",
        maps.len(),
        config
            .reference_pose_rad
            .iter()
            .map(|(k, v)| format!("{k} {:.1} deg", v.to_degrees()))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    if !ask
        .yes_no("Are the legs in the reference pose, the robot hung up and the e-stop at hand?")?
    {
        return Err(DxlError::CalibrationRefused(
            "the legs are not in the reference pose".into(),
        ));
    }
    let tpr = config.servo_model.ticks_per_rev() / std::f64::consts::TAU;
    let centre = config.servo_model.centre_ticks();
    let mut readings = Vec::with_capacity(maps.len());
    for m in &maps {
        let t = tx(
            bus,
            |b| b.read_u32(m.id, reg::PRESENT_POSITION),
            &m.name,
            m.id,
            "read present position",
        )? as i32;
        readings.push(t);
    }
    let offset = |reading: i32, dir: Direction, r: f64| -> i32 {
        (f64::from(reading - centre) - dir.sign() * r * tpr).round() as i32
    };
    let pv =
        ((settings.speed_rad_s / config.servo_model.velocity_unit_rad_s()).round() as u32).max(1);
    let mut findings = Vec::with_capacity(maps.len());
    for (i, m) in maps.iter().enumerate() {
        let (name, id) = (m.name.as_str(), m.id);
        let c = &m.calibration;
        let step = if reference[i] + settings.step_rad <= c.max_rad {
            settings.step_rad
        } else {
            -settings.step_rad
        };
        let s = Saved {
            id,
            mode: tx(
                bus,
                |b| b.read_u8(id, reg::OPERATING_MODE),
                name,
                id,
                "read operating mode",
            )?,
            pwm: tx(
                bus,
                |b| b.read_u16(id, PWM_LIMIT),
                name,
                id,
                "read pwm limit",
            )?,
            min: tx(
                bus,
                |b| b.read_u32(id, reg::MIN_POSITION_LIMIT),
                name,
                id,
                "read min position limit",
            )?,
            max: tx(
                bus,
                |b| b.read_u32(id, reg::MAX_POSITION_LIMIT),
                name,
                id,
                "read max position limit",
            )?,
        };
        saved.push(s);
        let (lo, hi) = config.servo_model.position_range_ticks();
        tx(
            bus,
            |b| b.write_u8(id, reg::OPERATING_MODE, reg::MODE_POSITION),
            name,
            id,
            "write operating mode",
        )?;
        tx(
            bus,
            |b| b.write_u16(id, PWM_LIMIT, settings.pwm_limit),
            name,
            id,
            "write pwm limit",
        )?;
        tx(
            bus,
            |b| b.write_u32(id, reg::MIN_POSITION_LIMIT, lo as u32),
            name,
            id,
            "write min position limit",
        )?;
        tx(
            bus,
            |b| b.write_u32(id, reg::MAX_POSITION_LIMIT, hi as u32),
            name,
            id,
            "write max position limit",
        )?;
        tx(
            bus,
            |b| b.write_u32(id, reg::PROFILE_VELOCITY, pv),
            name,
            id,
            "write profile velocity",
        )?;
        let start = present_position(bus, name, id)?;
        let target = (f64::from(start) + c.direction.sign() * step * tpr).round() as i32;
        let target = target.clamp(lo, hi);
        write_goal(bus, name, id, start)?;
        tx(
            bus,
            |b| b.write_u8(id, reg::TORQUE_ENABLE, 1),
            name,
            id,
            "torque on",
        )?;
        write_goal(bus, name, id, target)?;
        let reached = wait_at(bus, name, id, target, settings.move_timeout)?;
        let question = format!(
            "{name} (servo {id}) moved {step:+.2} rad: did you see {}?",
            motion_hint(name, step)
        );
        let answer = ask.yes_no(&question);
        write_goal(bus, name, id, start)?;
        let back = wait_at(bus, name, id, start, settings.move_timeout);
        tx(
            bus,
            |b| b.write_u8(id, reg::TORQUE_ENABLE, 0),
            name,
            id,
            "torque off",
        )?;
        let as_shown = answer?;
        back?;
        let direction = match (c.direction, as_shown) {
            (d, true) => d,
            (Direction::Forward, false) => Direction::Reverse,
            (Direction::Reverse, false) => Direction::Forward,
        };
        findings.push(JointFinding {
            name: name.to_string(),
            id,
            reading_ticks: readings[i],
            reference_rad: reference[i],
            step_rad: step,
            moved_ticks: reached - start,
            as_shown,
            direction,
            zero_offset_ticks: offset(readings[i], direction, reference[i]),
        });
    }
    // The result must fit the servos: the limits (the one rule, HardwareConfig::validate)
    // and the standing pose.
    let mut candidate = config.clone();
    for (j, f) in candidate.joints.iter_mut().zip(&findings) {
        j.direction = f.direction;
        j.zero_offset_ticks = f.zero_offset_ticks;
    }
    candidate
        .validate(config_path, None)
        .map_err(|e| DxlError::CalibrationRefused(format!("the result does not fit: {e}")))?;
    let (lo, hi) = config.servo_model.position_range_ticks();
    for (m, (f, &q)) in candidate
        .joint_maps()
        .iter()
        .zip(findings.iter().zip(standing_rad))
    {
        let c = JointCalibration {
            direction: f.direction,
            zero_offset_ticks: f.zero_offset_ticks,
            ..m.calibration
        };
        let t = c.rad_to_ticks_f64(q).round();
        if !(f64::from(lo)..=f64::from(hi)).contains(&t) {
            return Err(DxlError::CalibrationRefused(format!(
                "the result does not fit: joint {}'s standing pose {q} rad is servo position {t} \
                 ticks, outside the servo's range {lo}..={hi}",
                m.name
            )));
        }
    }
    for f in &findings {
        ask.say(&format!(
            "  {:>8} (servo {:>3}): reading {:>4} ticks at {:+.4} rad -> direction {:+}, \
             zero_offset_ticks {:+}",
            f.name,
            f.id,
            f.reading_ticks,
            f.reference_rad,
            i8::from(f.direction),
            f.zero_offset_ticks
        ));
    }
    let file = CalibrationFile {
        joints: findings
            .iter()
            .map(|f| CalibrationEntry {
                name: f.name.clone(),
                id: f.id,
                direction: f.direction,
                zero_offset_ticks: f.zero_offset_ticks,
                reference_rad: Some(f.reference_rad),
                reading_ticks: Some(f.reading_ticks),
            })
            .collect(),
    };
    Ok(Calibration {
        joints: findings,
        file,
    })
}

/// Waits until servo `id` is within 3 ticks of `target`; returns its last position. A
/// servo that does not get there in `timeout` is an error (blocked, PWM limit too low).
fn wait_at(
    bus: &mut DxlBus,
    name: &str,
    id: u8,
    target: i32,
    timeout: Duration,
) -> Result<i32, DxlError> {
    let t0 = Instant::now();
    loop {
        let p = present_position(bus, name, id)?;
        if (p - target).abs() <= 3 {
            return Ok(p);
        }
        if t0.elapsed() > timeout {
            return Err(servo_err(
                name,
                id,
                "direction check",
                format!(
                    "at {p} ticks, not at {target} after {timeout:?} (blocked, or the PWM limit too low?)"
                ),
            ));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The robot's standing (initial) pose in `config`'s joint order (rad).
pub fn standing_pose(
    config: &HardwareConfig,
    model: &robot_model::RobotModel,
) -> Result<Vec<f64>, DxlError> {
    let pose = model.spec.initial_pose_rad();
    let names: Vec<&str> = model.spec.joints().map(|j| j.name.as_str()).collect();
    config
        .joints
        .iter()
        .map(|j| {
            names
                .iter()
                .position(|n| *n == j.name)
                .map(|k| pose[k])
                .ok_or_else(|| DxlError::NoSuchJoint {
                    joint: j.name.clone(),
                })
        })
        .collect()
}

/// Writes `calibration` to `file` and makes `hardware` name it (its other lines kept), then
/// loads `hardware` again as the bridge will (the result must load). Writes each file
/// through a temporary file and a rename, so a failure leaves the old ones.
pub fn write(
    calibration: &CalibrationFile,
    hardware: &Path,
    file: &Path,
    robot: Option<&[crate::config::RobotJoint<'_>]>,
) -> Result<HardwareConfig, DxlError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| DxlError::Io { path, source }
    };
    let text = std::fs::read_to_string(hardware).map_err(io(hardware))?;
    let dir = hardware.parent().unwrap_or(Path::new("."));
    let named: PathBuf = match file.parent() {
        Some(p) if p == dir || p.as_os_str().is_empty() => {
            file.file_name().map(PathBuf::from).unwrap_or_default()
        }
        _ => std::path::absolute(file).map_err(io(file))?,
    };
    let replace = |path: &Path, content: &str| -> Result<(), DxlError> {
        let tmp = path.with_extension("yaml.tmp");
        std::fs::write(&tmp, content).map_err(io(&tmp))?;
        std::fs::rename(&tmp, path).map_err(io(path))
    };
    replace(file, &calibration.to_yaml(hardware))?;
    replace(hardware, &refer_to(&text, &named.display().to_string()))?;
    HardwareConfig::load(hardware, robot)
}

//! Hardware check for a Dynamixel bus described by a hardware.yaml: prints the bus budget,
//! configures every servo (ping, model, settings) and prints the present pose. With
//! `--hold` it then turns torque on and holds the present pose until SIGINT/SIGTERM, which
//! turn torque off before the process exits.
//!
//! ```text
//! dxl_bridge_check robots/morf/hardware.yaml [--robot morf] [--port /dev/ttyUSB0] [--hold]
//! dxl_bridge_check calibrate robots/morf/hardware.yaml [--robot morf] [--port P] [--out FILE]
//! ```
//!
//! `calibrate`: the guided calibration of a first power-on (`dynamixel_bridge::calibration`,
//! README): answers y/n on stdin; writes the calibration file (default `calibration.yaml`
//! beside the hardware.yaml) and makes the hardware.yaml name it (its other lines kept).
//! Exit 0 written, 1 refused or failed (nothing written), 2 bad arguments.
//!
//! The joint limits are the robot's (its URDF ranges): `--robot` names the robot folder;
//! without it, the folder holding the hardware.yaml if it has a robot.yaml.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use dynamixel_bridge::{Bridge, DxlError, HardwareConfig, signals};
use ticker::{nanos_since, sleep_until_ns};

fn usage() -> ! {
    eprintln!(
        "usage: dxl_bridge_check <hardware.yaml> [--robot NAME|PATH] [--port PATH] [--hold]\n       \
         dxl_bridge_check calibrate <hardware.yaml> [--robot NAME|PATH] [--port PATH] [--out FILE]"
    );
    std::process::exit(2);
}

fn main() {
    let mut args = std::env::args().skip(1).peekable();
    let calibrating = args.peek().map(String::as_str) == Some("calibrate");
    if calibrating {
        args.next();
    }
    let a = Args::parse(args, calibrating);
    let model = load_robot_or_exit(&a.config_path, a.robot.as_deref());
    if calibrating {
        calibrate_main(a, &model);
    }
    if let Err(e) = run(&a.config_path, &model, a.port, a.hold) {
        eprintln!("dxl_bridge_check: {e}");
        std::process::exit(1);
    }
}

/// The command line of both modes; a flag of the other mode is a usage error.
struct Args {
    config_path: PathBuf,
    port: Option<PathBuf>,
    robot: Option<String>,
    /// The check's `--hold`.
    hold: bool,
    /// `calibrate`'s `--out`.
    out: Option<PathBuf>,
}

impl Args {
    fn parse(mut args: impl Iterator<Item = String>, calibrating: bool) -> Args {
        let mut config_path: Option<PathBuf> = None;
        let (mut port, mut robot, mut hold, mut out) = (None, None, false, None);
        while let Some(a) = args.next() {
            match a.as_str() {
                "--port" => port = Some(args.next().unwrap_or_else(|| usage()).into()),
                "--robot" => robot = Some(args.next().unwrap_or_else(|| usage())),
                "--hold" if !calibrating => hold = true,
                "--out" if calibrating => out = Some(args.next().unwrap_or_else(|| usage()).into()),
                // `-h`, `--help`, an unknown flag, or the other mode's.
                s if s.starts_with('-') => usage(),
                _ if config_path.is_none() => config_path = Some(a.into()),
                _ => usage(),
            }
        }
        let Some(config_path) = config_path else {
            usage()
        };
        Args {
            config_path,
            port,
            robot,
            hold,
            out,
        }
    }
}

/// [`load_robot`], or its error printed and exit 2 (a bad argument).
fn load_robot_or_exit(
    config_path: &std::path::Path,
    robot: Option<&str>,
) -> robot_model::RobotModel {
    load_robot(config_path, robot).unwrap_or_else(|e| {
        eprintln!("dxl_bridge_check: {e}");
        std::process::exit(2);
    })
}

/// The robot whose joint ranges the servos get: `--robot` (a name or a folder), else the
/// hardware.yaml's own folder.
fn load_robot(
    config_path: &std::path::Path,
    robot: Option<&str>,
) -> Result<robot_model::RobotModel, String> {
    let result = match robot {
        Some(r) if std::path::Path::new(r).is_dir() => robot_model::RobotModel::load(r),
        Some(r) => robot_model::RobotModel::load_by_name(r),
        None => {
            let dir = config_path.parent().unwrap_or(std::path::Path::new("."));
            if !dir.join("robot.yaml").is_file() {
                return Err(format!(
                    "{} has no robot.yaml beside it: name the robot with --robot",
                    config_path.display()
                ));
            }
            robot_model::RobotModel::load(dir)
        }
    };
    result.map_err(|e| e.to_string())
}

fn run(
    config_path: &std::path::Path,
    model: &robot_model::RobotModel,
    port: Option<PathBuf>,
    hold: bool,
) -> Result<(), DxlError> {
    let joints = dynamixel_bridge::RobotJoint::of(model);
    let mut config = HardwareConfig::load(config_path, Some(&joints))?;
    if let Some(p) = port {
        config.port = p;
    }
    let mut bridge = Bridge::new(config, config_path)?;
    println!("{}", bridge.bus_budget());
    let report = bridge.configure()?;
    for (name, rad) in bridge.joint_names().iter().zip(&report.present_rad) {
        println!("{name:>8}: {rad:+.4} rad");
    }
    if !hold {
        bridge.shutdown()?;
        return Ok(());
    }
    let handle = bridge.torque_off_handle().expect("configured");
    signals::torque_off_on_signals(handle, |signal| {
        println!("signal {signal}: torque off, exiting");
        std::process::exit(128 + signal);
    })?;
    let pose: Vec<f64> = bridge
        .joints()
        .iter()
        .zip(&report.present_rad)
        .map(|(j, &p)| j.calibration.clamp_rad(p, p))
        .collect();
    bridge.activate_blocking(&pose, Duration::from_secs(60))?;
    println!("holding the present pose; SIGINT or SIGTERM turns torque off");
    let names: Vec<String> = bridge.joint_names().iter().map(|s| s.to_string()).collect();
    // The suite's tick rule (ticker::TickSchedule): a fixed grid, one late cycle after a
    // stall, never a burst.
    let t0 = Instant::now();
    let mut schedule = ticker::TickSchedule::new(bridge.period(), 0);
    let mut last_faults = Vec::new();
    loop {
        let now = Instant::now();
        schedule.fire(nanos_since(t0, now));
        match bridge.command(now, &names, &pose) {
            Ok(_) => {}
            Err(DxlError::EStopped { .. }) => {
                // The signal thread is turning torque off and will exit the process.
                std::thread::sleep(Duration::from_secs(1));
                continue;
            }
            Err(e) => return Err(e),
        }
        let r = bridge.cycle(now)?;
        if r.faulty_legs != last_faults {
            println!("faulty legs: {:?}", r.faulty_legs);
            last_faults = r.faulty_legs;
        }
        sleep_until_ns(t0, schedule.next_ns());
    }
}

fn calibrate_main(a: Args, model: &robot_model::RobotModel) -> ! {
    let Args {
        config_path,
        port,
        out,
        ..
    } = a;
    let out = out.unwrap_or_else(|| {
        config_path
            .parent()
            .unwrap_or(std::path::Path::new("."))
            .join("calibration.yaml")
    });
    match calibrate(&config_path, model, port, &out) {
        Ok(()) => std::process::exit(0),
        Err(e) => {
            eprintln!("dxl_bridge_check: {e}");
            std::process::exit(1);
        }
    }
}

fn calibrate(
    config_path: &std::path::Path,
    model: &robot_model::RobotModel,
    port: Option<PathBuf>,
    out: &std::path::Path,
) -> Result<(), DxlError> {
    let joints = dynamixel_bridge::RobotJoint::of(model);
    let mut config = HardwareConfig::load_uncalibrated(config_path, Some(&joints))?;
    if let Some(p) = port {
        config.port = p;
    }
    let standing = dynamixel_bridge::calibration::standing_pose(&config, model)?;
    let stdin = std::io::stdin();
    let result = dynamixel_bridge::calibration::calibrate(
        &config,
        config_path,
        &standing,
        dynamixel_bridge::calibration::Settings::default(),
        stdin.lock(),
        std::io::stdout(),
    )?;
    dynamixel_bridge::calibration::write(&result.file, config_path, out, Some(&joints))?;
    println!(
        "wrote {} and made {} name it",
        out.display(),
        config_path.display()
    );
    Ok(())
}

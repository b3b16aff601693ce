//! The one error type of the bridge.

use std::path::PathBuf;

/// Everything that can go wrong in the bridge. Messages are lowercase; configuration errors
/// name the file and the field (`joints[4] (l2_cf).id`).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DxlError {
    /// The configuration file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The configuration file is not valid YAML for the format (unknown or missing keys...).
    #[error("{}{}: {source}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Parse {
        path: PathBuf,
        line: Option<usize>,
        #[source]
        source: serde_yaml::Error,
    },
    /// A setting out of its range.
    #[error("{}: {field}: {reason}", path.display())]
    InvalidConfig {
        path: PathBuf,
        field: String,
        reason: String,
    },
    /// Two joints use the same servo ID.
    #[error("{}: {field}: id {id} of joint {joint} is already used by joint {other}", path.display())]
    DuplicateId {
        path: PathBuf,
        field: String,
        id: u8,
        joint: String,
        other: String,
    },
    /// A joint of the configuration is not a joint of the robot, or the other way round.
    #[error("{}: {field}: {reason}", path.display())]
    UnknownJoint {
        path: PathBuf,
        field: String,
        joint: String,
        reason: String,
    },
    /// A joint limit maps to a servo position outside the servo's range.
    #[error(
        "{}: {field}: joint {joint} limit {limit_rad} rad is servo position {ticks} ticks, outside the servo's range {min_ticks}..={max_ticks}",
        path.display()
    )]
    LimitOutsideServoRange {
        path: PathBuf,
        field: String,
        joint: String,
        limit_rad: f64,
        ticks: i64,
        min_ticks: i32,
        max_ticks: i32,
    },
    /// The control rate cannot fit on the bus.
    #[error(
        "{}: {field}: {rate_hz} Hz does not fit on the bus: one cycle takes {cycle_ms:.3} ms, at most {max_rate_hz:.1} Hz with the configured headroom\n{budget}",
        path.display()
    )]
    RateTooHigh {
        path: PathBuf,
        field: String,
        rate_hz: f64,
        max_rate_hz: f64,
        cycle_ms: f64,
        budget: String,
    },
    /// A joint value out of its limits where it cannot be clamped (e.g. an initial pose).
    #[error("joint {joint}: {value} rad is outside its limits [{}, {}]", limit.0, limit.1)]
    OutOfLimit {
        joint: String,
        value: f64,
        limit: (f64, f64),
    },
    /// A command or pose names a joint the bridge does not drive.
    #[error("joint {joint} is not driven by this bridge")]
    NoSuchJoint { joint: String },
    /// A command value that is not a number.
    #[error("joint {joint}: command {value} is not finite")]
    NonFinite { joint: String, value: f64 },
    /// Names and values of a command do not pair up.
    #[error("command has {names} joint names and {values} values")]
    LengthMismatch { names: usize, values: usize },
    /// The operation is not allowed in the current lifecycle state.
    #[error("cannot {operation} while {state}")]
    WrongState {
        operation: &'static str,
        state: crate::BridgeState,
    },
    /// The e-stop is latched: commands and torque are refused until `reset_estop`.
    #[error("e-stop is latched: {operation} refused until reset")]
    EStopped { operation: &'static str },
    /// The serial port could not be opened.
    #[error("cannot open serial port {}: {source}", port.display())]
    OpenPort {
        port: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Writing to the bus failed (the port itself, not a servo).
    #[error("bus write failed ({operation}): {source}")]
    BusWrite {
        operation: &'static str,
        #[source]
        source: dynamixel2::WriteError,
    },
    /// A read from the servos failed at the port (not a servo): its request could not be
    /// sent. A servo that does not answer is a [`DxlError::Servo`] or a comm fault.
    #[error("bus read failed ({operation}): the request could not be sent: {source}")]
    BusRead {
        operation: &'static str,
        #[source]
        source: dynamixel2::WriteError,
    },
    /// A servo did not answer or answered with an error during a configuration step.
    #[error("servo {id} (joint {joint}): {operation} failed: {message}")]
    Servo {
        id: u8,
        joint: String,
        operation: &'static str,
        message: String,
    },
    /// A servo is of another model than configured.
    #[error("servo {id} (joint {joint}): model number {found}, expected {expected} ({model})")]
    WrongModel {
        id: u8,
        joint: String,
        found: u16,
        expected: u16,
        model: &'static str,
    },
    /// Several servos failed during one step; each is listed.
    #[error("{operation} failed for {} servo(s): {}", failures.len(), failures.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("; "))]
    Servos {
        operation: &'static str,
        failures: Vec<DxlError>,
    },
    /// The calibration file named by a hardware.yaml (`path`, field `calibration`) is
    /// missing or does not fit it; `field` is the calibration file's field.
    #[error("{}: calibration: {}: {field}: {reason}", path.display(), file.display())]
    Calibration {
        path: PathBuf,
        file: PathBuf,
        field: String,
        reason: String,
    },
    /// The guided calibration was stopped or refused its result; nothing was written.
    #[error("calibration refused: {0}")]
    CalibrationRefused(String),
    /// Signal handling could not be set up.
    #[error("signal handling: {0}")]
    Signal(String),
}

//! `/diagnostics` for every node of the suite: the keys of `diagnostic_msgs/KeyValue`s that
//! one node publishes and another reads, and the builders of a status and its array.

use cpg_rbf_msgs::{
    builtin_interfaces::Time,
    diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue},
    std_msgs::Header,
};

/// Key of a bridge's diagnostics value `true`/`false`: whether the robot follows its
/// commands now. robot_bridge publishes it in its `"<node>: loop"` status (see
/// `RobotBackend::follows_commands`); policy_manager suspends joint tracking while a bridge
/// says `false` (standing up, torque off, e-stop) and re-arms it afterwards.
pub const DIAG_KEY_FOLLOWS_COMMANDS: &str = "follows_commands";

/// A `diagnostic_msgs/KeyValue`.
pub fn kv(key: &str, value: impl Into<String>) -> KeyValue {
    KeyValue {
        key: key.to_string(),
        value: value.into(),
    }
}

/// A status with no hardware id (`level` is one of `DiagnosticStatus::{OK, WARN, ERROR,
/// STALE}`).
pub fn status(level: u8, name: String, message: String, values: Vec<KeyValue>) -> DiagnosticStatus {
    DiagnosticStatus {
        level,
        name,
        message,
        hardware_id: String::new(),
        values,
    }
}

/// The `/diagnostics` message of `statuses`, stamped `stamp`, with no frame.
pub fn array(stamp: Time, statuses: Vec<DiagnosticStatus>) -> DiagnosticArray {
    DiagnosticArray {
        header: Header {
            stamp,
            frame_id: String::new(),
        },
        status: statuses,
    }
}

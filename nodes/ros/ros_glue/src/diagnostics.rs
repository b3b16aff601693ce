//! Keys of `diagnostic_msgs/KeyValue`s that one node of the suite publishes and another
//! reads, written once here.

/// Key of a bridge's diagnostics value `true`/`false`: whether the robot follows its
/// commands now. robot_bridge publishes it in its `"<node>: loop"` status (see
/// `RobotBackend::follows_commands`); policy_manager suspends joint tracking while a bridge
/// says `false` (standing up, torque off, e-stop) and re-arms it afterwards.
pub const DIAG_KEY_FOLLOWS_COMMANDS: &str = "follows_commands";

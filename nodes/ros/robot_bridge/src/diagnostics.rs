//! The bridge's `DiagnosticStatus`es (format in the crate README, "Diagnostics format"),
//! built from counters and backend state. Pure: no node, no publishing.

use std::time::Duration;

use cpg_rbf_msgs::{
    diagnostic_msgs::{DiagnosticStatus, KeyValue},
    msg::LegFaults,
};
use ros_glue::diagnostics::DIAG_KEY_FOLLOWS_COMMANDS;

use crate::backend::{LegFaultInfo, Level};
use crate::command::{DropReason, InputCounters};
use crate::monitor::MonitorSnapshot;
use crate::settings::BridgeSettings;

/// A status named `"<node>: <name>"`.
pub fn status(
    node_name: &str,
    level: Level,
    name: &str,
    message: String,
    hardware_id: String,
    values: Vec<(String, String)>,
) -> DiagnosticStatus {
    DiagnosticStatus {
        hardware_id,
        ..ros_glue::diagnostics::status(
            level.as_byte(),
            format!("{node_name}: {name}"),
            message,
            values
                .into_iter()
                .map(|(key, value)| KeyValue { key, value })
                .collect(),
        )
    }
}

/// `"<node>: commands"`: OK, or WARN when `new_drops` commands were dropped since the last
/// array, or when commands stopped (the last one applied `last_command_age` ago, longer
/// than `command_max_age_s`: the bridge holds the last targets).
pub fn commands_status(
    node_name: &str,
    c: &InputCounters,
    new_drops: u64,
    settings: &BridgeSettings,
    last_command_age: Option<Duration>,
) -> DiagnosticStatus {
    let mut values = vec![
        ("accepted".to_string(), c.accepted.to_string()),
        ("clamped".into(), c.clamped.to_string()),
        (
            "refused_by_backend".into(),
            c.refused_by_backend.to_string(),
        ),
        ("dropped_total".into(), c.dropped_total().to_string()),
    ];
    for r in DropReason::ALL {
        values.push((format!("dropped_{}", r.as_str()), c.dropped(r).to_string()));
    }
    values.push((
        "last_drop_reason".into(),
        c.last_drop
            .as_ref()
            .map(|r| r.reason.as_str().to_string())
            .unwrap_or_default(),
    ));
    values.push((
        "last_drop_detail".into(),
        c.last_drop
            .as_ref()
            .map(|r| r.detail.clone())
            .unwrap_or_default(),
    ));
    values.push((
        "command_max_age_s".into(),
        settings.command_max_age.as_secs_f64().to_string(),
    ));
    values.push((
        "command_max_future_s".into(),
        settings.command_max_future.as_secs_f64().to_string(),
    ));
    values.push((
        "last_command_age_s".into(),
        last_command_age
            .map(|a| format!("{:.3}", a.as_secs_f64()))
            .unwrap_or_default(),
    ));
    // Commands stopped (the controller died): the targets are held, and said so once they
    // are older than the max age, as the hardware bridge's watchdog does.
    let max_age = settings.command_max_age;
    let stopped = last_command_age.filter(|a| !max_age.is_zero() && *a > max_age);
    let (level, message) = match (stopped, new_drops) {
        (Some(a), n) => (
            Level::Warn,
            format!(
                "commands stopped: none for {:.1} s (command_max_age_s {}), holding the last targets{}",
                a.as_secs_f64(),
                max_age.as_secs_f64(),
                if n > 0 {
                    format!("; {n} command(s) dropped since the last report")
                } else {
                    String::new()
                }
            ),
        ),
        (None, n) if n > 0 => (
            Level::Warn,
            format!("{n} command(s) dropped since the last report"),
        ),
        (None, _) => (Level::Ok, format!("{} commands accepted", c.accepted)),
    };
    status(node_name, level, "commands", message, String::new(), values)
}

/// What `"<node>: loop"` reports besides the monitor's counters.
#[derive(Debug, Clone)]
pub struct LoopState<'a> {
    /// The tick period, s.
    pub period: Duration,
    /// The bridge's time, s.
    pub time_s: f64,
    /// Legs broken with `~/set_leg_broken` (names).
    pub broken_legs: &'a [String],
    /// The backend's `follows_commands()`.
    pub follows_commands: bool,
}

/// `"<node>: loop"`: always OK; mode, ticks, period, missed ticks, lockstep timeouts, time,
/// virtually broken legs and whether the robot follows its commands.
pub fn loop_status(
    node_name: &str,
    settings: &BridgeSettings,
    snap: &MonitorSnapshot,
    state: &LoopState<'_>,
) -> DiagnosticStatus {
    let mode = settings.pacing.as_str();
    status(
        node_name,
        Level::Ok,
        "loop",
        format!("{} ticks, {mode} mode", snap.ticks),
        String::new(),
        vec![
            ("mode".into(), mode.into()),
            ("ticks".into(), snap.ticks.to_string()),
            ("period_s".into(), state.period.as_secs_f64().to_string()),
            ("missed_ticks".into(), snap.missed_ticks.to_string()),
            (
                "lockstep_timeouts".into(),
                snap.lockstep_timeouts.to_string(),
            ),
            ("time_s".into(), format!("{:.6}", state.time_s)),
            ("broken_legs".into(), state.broken_legs.join(",")),
            (
                DIAG_KEY_FOLLOWS_COMMANDS.into(),
                state.follows_commands.to_string(),
            ),
        ],
    )
}

/// `"<node>: leg <LEG>"`: ERROR, the causes joined by `; `, keyed by `leg`.
pub fn leg_fault_status(node_name: &str, leg_name: &str, f: &LegFaultInfo) -> DiagnosticStatus {
    status(
        node_name,
        Level::Error,
        &format!("leg {leg_name}"),
        f.reasons.join("; "),
        String::new(),
        vec![
            ("leg".into(), leg_name.into()),
            ("source".into(), LegFaults::SOURCE_SERVO_ERROR.into()),
            ("joints".into(), f.joints.join(",")),
            ("reasons".into(), f.reasons.join("; ")),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn value<'a>(s: &'a DiagnosticStatus, key: &str) -> &'a str {
        s.values
            .iter()
            .find(|kv| kv.key == key)
            .map(|kv| kv.value.as_str())
            .unwrap_or_else(|| panic!("no {key} in {s:?}"))
    }

    #[test]
    fn commands_that_stopped_are_a_warning_with_their_age() {
        let settings = BridgeSettings::default();
        let c = InputCounters::default();
        let fresh = commands_status("b", &c, 0, &settings, Some(Duration::from_millis(10)));
        assert_eq!(fresh.level, Level::Ok.as_byte());
        assert_eq!(fresh.name, "b: commands");
        assert_eq!(value(&fresh, "last_command_age_s"), "0.010");
        let old = settings.command_max_age + Duration::from_secs(1);
        let stopped = commands_status("b", &c, 2, &settings, Some(old));
        assert_eq!(stopped.level, Level::Warn.as_byte());
        assert!(
            stopped.message.starts_with("commands stopped"),
            "{}",
            stopped.message
        );
        assert!(
            stopped.message.contains("2 command(s) dropped"),
            "{}",
            stopped.message
        );
        let never = commands_status("b", &c, 0, &settings, None);
        assert_eq!(never.level, Level::Ok.as_byte());
        assert_eq!(value(&never, "last_command_age_s"), "");
        // Every drop reason has its counter.
        for r in DropReason::ALL {
            assert_eq!(value(&never, &format!("dropped_{}", r.as_str())), "0");
        }
    }

    #[test]
    fn the_loop_status_says_whether_the_robot_follows_its_commands() {
        let snap = MonitorSnapshot {
            counters: InputCounters::default(),
            ticks: 7,
            lockstep_timeouts: 0,
            missed_ticks: 3,
        };
        let broken = ["L2".to_string(), "R2".to_string()];
        let s = loop_status(
            "b",
            &BridgeSettings::default(),
            &snap,
            &LoopState {
                period: Duration::from_millis(20),
                time_s: 1.5,
                broken_legs: &broken,
                follows_commands: false,
            },
        );
        assert_eq!(s.name, "b: loop");
        assert_eq!(value(&s, DIAG_KEY_FOLLOWS_COMMANDS), "false");
        assert_eq!(value(&s, "broken_legs"), "L2,R2");
        assert_eq!(value(&s, "period_s"), "0.02");
        assert_eq!(value(&s, "time_s"), "1.500000");
        assert_eq!(value(&s, "ticks"), "7");
        assert_eq!(value(&s, "missed_ticks"), "3");
        assert_eq!(value(&s, "mode"), "paced");
    }

    #[test]
    fn a_faulty_leg_is_an_error_keyed_by_its_name() {
        let f = LegFaultInfo {
            leg: 4,
            reasons: vec!["overload".into(), "lost".into()],
            joints: vec!["r2_cf".into()],
        };
        let s = leg_fault_status("b", "R2", &f);
        assert_eq!(s.level, Level::Error.as_byte());
        assert_eq!(s.name, "b: leg R2");
        assert_eq!(s.message, "overload; lost");
        assert_eq!(value(&s, "leg"), "R2");
        assert_eq!(value(&s, "source"), LegFaults::SOURCE_SERVO_ERROR);
    }
}

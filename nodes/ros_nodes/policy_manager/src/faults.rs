//! Leg faults: the configured map from sets of broken legs to policies, the diagnostics
//! format by which a hardware bridge reports a servo fault, and the source of a fault.

use std::collections::BTreeSet;

use cpg_rbf::RobotSpec;
use cpg_rbf_msgs::{
    diagnostic_msgs::{DiagnosticArray, DiagnosticStatus},
    msg::LegFaults,
};

pub use ros_glue::diagnostics::DIAG_KEY_FOLLOWS_COMMANDS;

use crate::error::ManagerError;

/// A set of leg names (robot config names, e.g. "R2"), sorted.
pub type LegSet = BTreeSet<String>;

/// Written in `fault_policies` for the empty set (no leg broken).
pub const NO_LEGS: &str = "none";

/// Who reported a fault change (the `source` field of `cpg_rbf_msgs/msg/LegFaults`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FaultSource {
    /// The `~/set_leg_fault` service.
    Service,
    /// Automatic: a joint did not follow its command (`joint_states` vs `joint_trajectory`).
    JointTracking,
    /// Automatic: a servo error on `diagnostics` (see [`DIAG_KEY_LEG`]).
    ServoError,
    /// A `LegFaults` sample published by someone else on `leg_faults`.
    Topic,
}

impl FaultSource {
    /// The source a `LegFaults.source` text names; anything unknown (or empty) is
    /// [`FaultSource::Topic`].
    pub fn from_msg(text: &str) -> FaultSource {
        match text {
            LegFaults::SOURCE_SERVICE => FaultSource::Service,
            LegFaults::SOURCE_JOINT_TRACKING => FaultSource::JointTracking,
            LegFaults::SOURCE_SERVO_ERROR => FaultSource::ServoError,
            _ => FaultSource::Topic,
        }
    }

    /// The `LegFaults.source` text.
    pub fn as_str(self) -> &'static str {
        match self {
            FaultSource::Service => LegFaults::SOURCE_SERVICE,
            FaultSource::JointTracking => LegFaults::SOURCE_JOINT_TRACKING,
            FaultSource::ServoError => LegFaults::SOURCE_SERVO_ERROR,
            FaultSource::Topic => LegFaults::SOURCE_TOPIC,
        }
    }
}

/// `{L2, R2}` as `L2,R2`, the empty set as `none`.
pub fn format_legs(legs: &LegSet) -> String {
    if legs.is_empty() {
        NO_LEGS.to_string()
    } else {
        legs.iter().cloned().collect::<Vec<_>>().join(",")
    }
}

/// Which policy to run for which set of broken legs: parameter `fault_policies`, a list of
/// `"<legs>=<policy>"` entries, `<legs>` being `none` or comma-separated leg names of the
/// robot (`"R2=morf_d_semi_indirect"`, `"none=morf_indirect"`, `"L2,R2=..."`). A set of
/// broken legs that no entry names is "unmapped": the running policy stays.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FaultMap {
    entries: Vec<(LegSet, String)>,
}

impl FaultMap {
    /// Parses the entries, checking leg names against `spec`; policy names are not checked
    /// (the library may not hold them yet).
    pub fn parse(entries: &[String], spec: &RobotSpec) -> Result<FaultMap, ManagerError> {
        let mut map = FaultMap::default();
        for (index, entry) in entries.iter().enumerate() {
            let bad = |reason: String| ManagerError::FaultMap {
                index,
                entry: entry.clone(),
                reason,
            };
            let Some((legs, policy)) = entry.split_once('=') else {
                return Err(bad(
                    "expected `<legs>=<policy>`, e.g. `R2=morf_d_semi_indirect`".into(),
                ));
            };
            let policy = policy.trim();
            if policy.is_empty() {
                return Err(bad("the policy name is empty".into()));
            }
            let legs = legs.trim();
            let set: LegSet = if legs == NO_LEGS {
                LegSet::new()
            } else {
                let mut set = LegSet::new();
                for leg in legs.split(',').map(str::trim) {
                    if spec.leg_index(leg).is_none() {
                        return Err(bad(format!(
                            "robot {} has no leg `{leg}` (legs: {})",
                            spec.name,
                            leg_names(spec).join(", ")
                        )));
                    }
                    set.insert(leg.to_string());
                }
                set
            };
            if map.entries.iter().any(|(s, _)| *s == set) {
                return Err(bad(format!("legs {} are mapped twice", format_legs(&set))));
            }
            map.entries.push((set, policy.to_string()));
        }
        Ok(map)
    }

    /// The policy mapped to exactly this set of broken legs.
    pub fn policy_for(&self, broken: &LegSet) -> Option<&str> {
        self.entries
            .iter()
            .find(|(s, _)| s == broken)
            .map(|(_, p)| p.as_str())
    }

    /// The entries, in configuration order.
    pub fn entries(&self) -> &[(LegSet, String)] {
        &self.entries
    }
}

/// The robot's leg names, in spec order.
pub fn leg_names(spec: &RobotSpec) -> Vec<String> {
    spec.legs.iter().map(|l| l.name.clone()).collect()
}

/// # Servo faults on `diagnostics` (the contract with the hardware bridge)
///
/// A bridge reports a servo fault as a `diagnostic_msgs/msg/DiagnosticStatus` in a
/// `DiagnosticArray` on the relative topic `diagnostics` (any reliability; the manager
/// reads best effort), with
/// - `level` = `ERROR` (2): the leg is broken (faults source `servo_error`);
///   `OK` (0): the fault is cleared (the leg recovers if it was broken by a servo error and
///   parameter `diagnostics.recover_on_ok` is true); `WARN` and `STALE` change nothing;
/// - in `values`, one or more `KeyValue`s with key [`DIAG_KEY_LEG`] (`"leg"`) whose value
///   is a leg name of the robot config (`"R2"`), and/or key [`DIAG_KEY_JOINT`]
///   (`"joint"`) whose value is a URDF joint name (`"r2_cf"`, meaning its leg).
///
/// `name`, `message` and `hardware_id` are free (e.g. `"hardware_bridge: servo 52"`,
/// `"overload error"`, `"dxl:52"`). Statuses without such keys are ignored, as are unknown
/// names (with a warning). If statuses of one array disagree about a leg, ERROR wins.
///
/// ```text
/// ros2 topic pub --once /diagnostics diagnostic_msgs/msg/DiagnosticArray \
///   "{status: [{level: 2, name: 'hardware_bridge: servo 52', message: overload, values: [{key: leg, value: R2}]}]}"
/// ```
pub const DIAG_KEY_LEG: &str = "leg";

/// What the bridges' statuses in `a` say about following commands: `Some(false)` if any
/// says `false`, `Some(true)` if some say `true` and none `false`, `None` if none says.
pub fn bridge_follows_commands(a: &DiagnosticArray) -> Option<bool> {
    let mut seen = None;
    for kv in a.status.iter().flat_map(|s| s.values.iter()) {
        if kv.key == DIAG_KEY_FOLLOWS_COMMANDS {
            let follows = kv.value == "true";
            seen = Some(seen.unwrap_or(true) && follows);
        }
    }
    seen
}
/// See [`DIAG_KEY_LEG`]: a joint name whose leg the status is about.
pub const DIAG_KEY_JOINT: &str = "joint";

/// One leg named by a servo diagnostic.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DiagReport {
    /// The leg.
    pub leg: String,
    /// True for ERROR (broken), false for OK (fault cleared).
    pub broken: bool,
    /// `name: message` of the status, for logs and responses.
    pub what: String,
}

/// The legs `array` reports broken or cleared, per [`DIAG_KEY_LEG`], and warnings about
/// names the robot does not have.
pub fn leg_reports(array: &DiagnosticArray, spec: &RobotSpec) -> (Vec<DiagReport>, Vec<String>) {
    let mut reports: Vec<DiagReport> = Vec::new();
    let mut warnings = Vec::new();
    for status in &array.status {
        let broken = match status.level {
            DiagnosticStatus::ERROR => true,
            DiagnosticStatus::OK => false,
            _ => continue,
        };
        for kv in &status.values {
            let leg = match kv.key.as_str() {
                DIAG_KEY_LEG => match spec.leg_index(kv.value.trim()) {
                    Some(i) => spec.legs[i].name.clone(),
                    None => {
                        warnings.push(format!(
                            "diagnostics `{}`: robot {} has no leg `{}`",
                            status.name, spec.name, kv.value
                        ));
                        continue;
                    }
                },
                DIAG_KEY_JOINT => match spec
                    .legs
                    .iter()
                    .find(|l| l.joints.iter().any(|j| j.name == kv.value.trim()))
                {
                    Some(l) => l.name.clone(),
                    None => {
                        warnings.push(format!(
                            "diagnostics `{}`: robot {} has no joint `{}`",
                            status.name, spec.name, kv.value
                        ));
                        continue;
                    }
                },
                _ => continue,
            };
            let what = format!("{}: {}", status.name, status.message);
            match reports.iter_mut().find(|r| r.leg == leg) {
                Some(r) => {
                    if broken && !r.broken {
                        r.broken = true;
                        r.what = what;
                    }
                }
                None => reports.push(DiagReport { leg, broken, what }),
            }
        }
    }
    (reports, warnings)
}

#[cfg(test)]
mod tests {
    use super::*;
    use cpg_rbf_msgs::diagnostic_msgs::KeyValue;

    fn morf() -> RobotSpec {
        robot_model::RobotModel::load_by_name("morf").unwrap().spec
    }

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    fn legs(v: &[&str]) -> LegSet {
        v.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn fault_map_entries_map_exact_leg_sets() {
        let m = FaultMap::parse(
            &s(&[
                "none=morf_indirect",
                "R2 = morf_d_semi_indirect",
                "L2,R2=two",
            ]),
            &morf(),
        )
        .unwrap();
        assert_eq!(m.policy_for(&legs(&[])), Some("morf_indirect"));
        assert_eq!(m.policy_for(&legs(&["R2"])), Some("morf_d_semi_indirect"));
        assert_eq!(m.policy_for(&legs(&["R2", "L2"])), Some("two"));
        assert_eq!(m.policy_for(&legs(&["L2"])), None, "unmapped");
    }

    #[test]
    fn bad_fault_map_entries_name_the_entry() {
        for (entry, want) in [
            ("R2", "expected"),
            ("R9=x", "no leg `R9`"),
            ("R2=", "empty"),
            ("=x", "no leg ``"),
        ] {
            let e = FaultMap::parse(&s(&[entry]), &morf())
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("fault_policies[0]") && e.contains(want),
                "{entry}: {e}"
            );
        }
        let e = FaultMap::parse(&s(&["R2=a", "R2=b"]), &morf())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("fault_policies[1]") && e.contains("twice"),
            "{e}"
        );
    }

    fn status(level: u8, values: &[(&str, &str)]) -> DiagnosticStatus {
        DiagnosticStatus {
            level,
            name: "hardware_bridge: servo".into(),
            message: "overload".into(),
            hardware_id: "dxl:52".into(),
            values: values
                .iter()
                .map(|(k, v)| KeyValue {
                    key: k.to_string(),
                    value: v.to_string(),
                })
                .collect(),
        }
    }

    #[test]
    fn diagnostics_name_legs_by_leg_or_joint_and_error_wins() {
        let array = DiagnosticArray {
            status: vec![
                status(DiagnosticStatus::OK, &[("leg", "R2")]),
                status(
                    DiagnosticStatus::ERROR,
                    &[("joint", "r2_cf"), ("temperature", "80")],
                ),
                status(DiagnosticStatus::WARN, &[("leg", "L1")]),
                status(DiagnosticStatus::OK, &[("leg", "L3")]),
                status(DiagnosticStatus::ERROR, &[("leg", "X7"), ("joint", "nope")]),
                status(DiagnosticStatus::ERROR, &[("servo", "52")]),
            ],
            ..Default::default()
        };
        let (reports, warnings) = leg_reports(&array, &morf());
        assert_eq!(
            reports
                .iter()
                .map(|r| (r.leg.as_str(), r.broken))
                .collect::<Vec<_>>(),
            [("R2", true), ("L3", false)]
        );
        assert_eq!(warnings.len(), 2, "{warnings:?}");
    }
}

#[cfg(test)]
mod follows_tests {
    use super::*;
    use cpg_rbf_msgs::diagnostic_msgs::{DiagnosticStatus, KeyValue};

    fn status(value: Option<&str>) -> DiagnosticStatus {
        DiagnosticStatus {
            name: "bridge: loop".into(),
            values: value
                .map(|v| {
                    vec![KeyValue {
                        key: DIAG_KEY_FOLLOWS_COMMANDS.into(),
                        value: v.into(),
                    }]
                })
                .unwrap_or_default(),
            ..Default::default()
        }
    }

    #[test]
    fn any_bridge_not_following_suspends_tracking() {
        let a = |v: Vec<Option<&str>>| DiagnosticArray {
            status: v.into_iter().map(status).collect(),
            ..Default::default()
        };
        assert_eq!(bridge_follows_commands(&a(vec![None])), None);
        assert_eq!(
            bridge_follows_commands(&a(vec![Some("true"), None])),
            Some(true)
        );
        assert_eq!(
            bridge_follows_commands(&a(vec![Some("true"), Some("false")])),
            Some(false)
        );
    }
}

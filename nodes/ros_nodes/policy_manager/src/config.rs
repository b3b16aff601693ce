//! The node's parameters, declared and validated in one place
//! (`config/policy_manager.yaml` holds the shipped values).

use std::path::PathBuf;

use ros_glue::{GlueError, Params};

use crate::tracking::TrackingSettings;

/// Environment variable naming the policy folder (parameter `policy_dir` overrides it).
pub const ENV_POLICY_DIR: &str = "CPG_RBF_POLICY_DIR";

/// Parameter names.
pub mod names {
    /// Robot folder name.
    pub const ROBOT: &str = "robot";
    /// Policy folder.
    pub const POLICY_DIR: &str = "policy_dir";
    /// Policy active at start.
    pub const INITIAL_POLICY: &str = "initial_policy";
    /// Fault map entries.
    pub const FAULT_POLICIES: &str = "fault_policies";
    /// Rescan period.
    pub const RESCAN_S: &str = "rescan_s";
    /// Tracking detection on/off.
    pub const TRACKING_ENABLED: &str = "tracking.enabled";
    /// Tracking tolerance (mean error over the window).
    pub const TRACKING_TOLERANCE_RAD: &str = "tracking.tolerance_rad";
    /// Tracking window.
    pub const TRACKING_TIME_S: &str = "tracking.time_s";
    /// Smallest measured / commanded sweep over the window.
    pub const TRACKING_FOLLOW_RATIO: &str = "tracking.follow_ratio";
    /// Tracking staleness.
    pub const TRACKING_STALE_S: &str = "tracking.stale_s";
    /// Track only while a bridge reports `follows_commands=true` on diagnostics.
    pub const TRACKING_NEEDS_BRIDGE_REPORT: &str = "tracking.needs_bridge_report";
    /// Servo-error detection on/off.
    pub const DIAGNOSTICS_ENABLED: &str = "diagnostics.enabled";
    /// Servo OK recovers the leg.
    pub const DIAGNOSTICS_RECOVER_ON_OK: &str = "diagnostics.recover_on_ok";
    /// File the manager saves its state to and resumes it from after a restart.
    pub const STATE_FILE: &str = "state_file";
    /// How long the manager listens for the running suite's state before it publishes.
    pub const RECOVERY_WAIT_S: &str = "recovery.wait_s";
    /// The controller's state topic (which policy it runs).
    pub const RECOVERY_CONTROLLER_STATE_TOPIC: &str = "recovery.controller_state_topic";
}

/// The default of `recovery.controller_state_topic`.
pub const DEFAULT_CONTROLLER_STATE_TOPIC: &str = "/cpg_rbf_controller/state";

/// The default of `recovery.wait_s`, s: loopback discovery and a latched sample take
/// 0.1-0.5 s; the controller publishes its state every tick (60 Hz).
pub const DEFAULT_RECOVERY_WAIT_S: f64 = 1.5;

/// The default fault map: MORF's right middle leg broken -> the MORF-D policy (MORF-D is
/// MORF with R2 broken, robots/morf_d); healthy -> the MORF indirect policy (the paper's
/// experiment VI-B-3).
pub fn default_fault_policies() -> Vec<String> {
    vec![
        "none=morf_indirect".to_string(),
        "R2=morf_d_semi_indirect".to_string(),
    ]
}

/// Everything the node reads from its parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct ManagerConfig {
    /// `robot` (read-only, `morf`): legs and joints the faults and policies refer to.
    pub robot: String,
    /// `policy_dir` (read-only, "" = `$CPG_RBF_POLICY_DIR`, else the workspace's
    /// `config/policies`): the policy library, one policy per `*.yaml`, named by stem.
    pub policy_dir: PathBuf,
    /// `initial_policy` (read-only, "" = the fault map's entry for `none`).
    pub initial_policy: String,
    /// `fault_policies` (read-only): `"<legs>=<policy>"` entries, see [`crate::FaultMap`].
    pub fault_policies: Vec<String>,
    /// `rescan_s` (2.0; 0 = only on requests): period of re-reading the policy folder, s.
    pub rescan_s: f64,
    /// `tracking.enabled` (true): detect faults from joint_states vs joint_trajectory.
    pub tracking_enabled: bool,
    /// `tracking.tolerance_rad`, `tracking.time_s`, `tracking.follow_ratio`,
    /// `tracking.stale_s` (live).
    pub tracking: TrackingSettings,
    /// `tracking.needs_bridge_report` (true): compare only once a bridge has said on
    /// `diagnostics` that it follows commands (both shipped bridges do; a bridge that is
    /// standing up or has torque off says it does not). false: track from the start.
    pub tracking_needs_bridge_report: bool,
    /// `diagnostics.enabled` (true): detect faults from servo errors on `diagnostics`.
    pub diagnostics_enabled: bool,
    /// `diagnostics.recover_on_ok` (true, live): a servo OK recovers a leg a servo error broke.
    pub recover_on_ok: bool,
    /// `state_file` (read-only, "" = `$ROS_HOME/cpg_rbf/<node>_domain<id>.state.json`,
    /// `none` = no file): the state saved after every change and resumed after a restart
    /// (see [`crate::state`]). `None` for `none`; `Some("")` for the default (the node
    /// knows its name and domain).
    pub state_file: Option<PathBuf>,
    /// `recovery.wait_s` (1.5, read-only; 0 = do not wait): at start, how long to listen
    /// for the bridges' latched `leg_faults` and the controller's state before the first
    /// policy is published.
    pub recovery_wait_s: f64,
    /// `recovery.controller_state_topic` (read-only, `/cpg_rbf_controller/state`): the
    /// controller's `~/state`, naming the policy it runs. The saved state is resumed only
    /// if the controller runs its policy (a restart while the suite runs), not after a
    /// fresh launch.
    pub controller_state_topic: String,
}

/// The workspace root: [`ros_glue::workspace_root`].
pub use ros_glue::workspace_root;

/// The policy folder when parameter `policy_dir` is empty: `$CPG_RBF_POLICY_DIR`, else
/// `./config/policies` if it exists, else the workspace's `config/policies`.
pub fn default_policy_dir() -> PathBuf {
    if let Some(d) = std::env::var_os(ENV_POLICY_DIR).filter(|d| !d.is_empty()) {
        return PathBuf::from(d);
    }
    let local = PathBuf::from("config/policies");
    if local.is_dir() {
        return local;
    }
    workspace_root().join("config/policies")
}

impl ManagerConfig {
    /// Declares every parameter on `params` and checks that no other was given.
    pub fn declare(params: &Params) -> Result<ManagerConfig, GlueError> {
        let not_blank = |what: &'static str| {
            move |s: &String| {
                if s.trim().is_empty() {
                    Err(format!("must name {what}"))
                } else {
                    Ok(())
                }
            }
        };
        let robot: String = params
            .declare(
                names::ROBOT,
                "morf".to_string(),
                "robot folder under robots/ (legs and joints of faults and policies)",
            )
            .read_only()
            .validate(not_blank("a robot folder, e.g. morf"))
            .get()?;
        let policy_dir: String = params
            .declare(
                names::POLICY_DIR,
                String::new(),
                "policy library folder (one policy per *.yaml, named by file stem); empty = $CPG_RBF_POLICY_DIR or the workspace's config/policies",
            )
            .read_only()
            .get()?;
        let initial_policy: String = params
            .declare(
                names::INITIAL_POLICY,
                String::new(),
                "policy active at start; empty = the fault_policies entry for none",
            )
            .read_only()
            .get()?;
        let fault_policies: Vec<String> = params
            .declare(
                names::FAULT_POLICIES,
                default_fault_policies(),
                "policy per set of broken legs: entries <legs>=<policy>, legs `none` or comma-separated (R2, L2,R2)",
            )
            .read_only()
            .get()?;
        let rescan_s: f64 = params
            .declare(
                names::RESCAN_S,
                2.0,
                "period of re-reading the policy folder in s (0 = only on requests)",
            )
            .read_only()
            .range(0.0, 3600.0)
            .get()?;
        let tracking_enabled: bool = params
            .declare(
                names::TRACKING_ENABLED,
                true,
                "detect leg faults from joint_states vs the commands on joint_trajectory",
            )
            .read_only()
            .get()?;
        let d = TrackingSettings::default();
        let tolerance_rad: f64 = params
            .declare(
                names::TRACKING_TOLERANCE_RAD,
                d.tolerance_rad,
                "largest tolerated mean |measured - commanded| joint position over the window in rad",
            )
            .range(0.01, 3.2)
            .get()?;
        let time_s: f64 = params
            .declare(
                names::TRACKING_TIME_S,
                d.time_s,
                "window (s) a joint is judged over: off its command or not moving with it for this long makes its leg faulty",
            )
            .range(0.01, 60.0)
            .get()?;
        let follow_ratio: f64 = params
            .declare(
                names::TRACKING_FOLLOW_RATIO,
                d.follow_ratio,
                "a joint commanded to sweep >= 0.1 rad over the window that moves less than this fraction of it is faulty (0 = off)",
            )
            .range(0.0, 1.0)
            .get()?;
        let stale_s: f64 = params
            .declare(
                names::TRACKING_STALE_S,
                d.stale_s,
                "commands older than this (s) are not compared",
            )
            .range(0.01, 10.0)
            .get()?;
        let tracking_needs_bridge_report: bool = params
            .declare(
                names::TRACKING_NEEDS_BRIDGE_REPORT,
                true,
                "compare only while a bridge reports follows_commands=true on diagnostics",
            )
            .read_only()
            .get()?;
        let diagnostics_enabled: bool = params
            .declare(
                names::DIAGNOSTICS_ENABLED,
                true,
                "detect leg faults from servo errors on diagnostics (status ERROR with key leg or joint)",
            )
            .read_only()
            .get()?;
        let recover_on_ok: bool = params
            .declare(
                names::DIAGNOSTICS_RECOVER_ON_OK,
                true,
                "a status OK naming a leg recovers it if a servo error broke it",
            )
            .get()?;
        let state_file: String = params
            .declare(
                names::STATE_FILE,
                String::new(),
                "file the state (active policy, broken legs) is saved to and resumed from after a restart; empty = $ROS_HOME/cpg_rbf/<node>_domain<id>.state.json, none = no file",
            )
            .read_only()
            .get()?;
        let recovery_wait_s: f64 = params
            .declare(
                names::RECOVERY_WAIT_S,
                DEFAULT_RECOVERY_WAIT_S,
                "at start, seconds to listen for the bridges' latched leg_faults and the controller's state before publishing a policy (0 = do not wait)",
            )
            .read_only()
            .range(0.0, 30.0)
            .get()?;
        let controller_state_topic: String = params
            .declare(
                names::RECOVERY_CONTROLLER_STATE_TOPIC,
                DEFAULT_CONTROLLER_STATE_TOPIC.to_string(),
                "the controller's state topic: the saved state is resumed only if the controller runs its policy",
            )
            .read_only()
            .validate(not_blank("a topic, e.g. /cpg_rbf_controller/state"))
            .get()?;
        params.check_all_used()?;
        Ok(ManagerConfig {
            robot,
            policy_dir: if policy_dir.trim().is_empty() {
                default_policy_dir()
            } else {
                PathBuf::from(policy_dir)
            },
            initial_policy: initial_policy.trim().to_string(),
            fault_policies,
            rescan_s,
            tracking_enabled,
            tracking: TrackingSettings {
                tolerance_rad,
                time_s,
                follow_ratio,
                stale_s,
            },
            tracking_needs_bridge_report,
            diagnostics_enabled,
            recover_on_ok,
            state_file: match state_file.trim() {
                "none" => None,
                f => Some(PathBuf::from(f)),
            },
            recovery_wait_s,
            controller_state_topic: controller_state_topic.trim().to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FaultMap;
    use ros_glue::params::read_params_file;

    fn with_builder_params(params: &Params) {
        // Declared by the node builder (ros_glue) before the node's own parameters.
        let _: bool = params.declare("use_sim_time", false, "").get().unwrap();
    }

    #[test]
    fn defaults_run_bare() {
        let p = Params::new("/policy_manager", vec![]);
        with_builder_params(&p);
        let c = ManagerConfig::declare(&p).unwrap();
        assert_eq!(c.robot, "morf");
        assert!(
            c.policy_dir.ends_with("config/policies"),
            "{}",
            c.policy_dir.display()
        );
        assert_eq!(c.fault_policies, default_fault_policies());
        assert_eq!(c.tracking, TrackingSettings::default());
    }

    #[test]
    fn a_tracking_setting_out_of_range_is_refused_by_name() {
        for (name, value) in [
            (names::TRACKING_FOLLOW_RATIO, 1.5),
            (names::TRACKING_TIME_S, 0.0),
            (names::TRACKING_TOLERANCE_RAD, f64::NAN),
        ] {
            let p = Params::new(
                "/policy_manager",
                vec![ros_glue::params::ParamOverride {
                    name: name.to_string(),
                    value: ros_glue::params::ParamValue::Double(value),
                    source: ros_glue::ParamSource::CommandLine,
                }],
            );
            with_builder_params(&p);
            let err = ManagerConfig::declare(&p).expect_err(name).to_string();
            assert!(err.contains(name), "{name}: {err}");
        }
    }

    #[test]
    fn the_shipped_config_file_parses_and_validates() {
        let path = workspace_root().join("config/policy_manager.yaml");
        let overrides = read_params_file(&path, "/policy_manager").expect("params file");
        assert!(!overrides.is_empty());
        let p = Params::new("/policy_manager", overrides);
        with_builder_params(&p);
        let c = ManagerConfig::declare(&p).expect("valid");
        // The file states the code's defaults (its comments quote their measurements).
        assert_eq!(c.tracking, TrackingSettings::default());
        let robot = robot_model::RobotModel::load_by_name(&c.robot).expect("its robot");
        FaultMap::parse(&c.fault_policies, &robot.spec).expect("its fault map");
    }
}

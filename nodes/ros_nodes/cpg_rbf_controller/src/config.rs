//! The node's parameters, declared and validated in one place
//! (`config/cpg_rbf_controller.yaml` holds the shipped values).

use std::path::{Path, PathBuf};

use ros_glue::{GlueError, Params};

use crate::runner::RunnerSettings;

/// Everything the node reads from its parameters (besides `use_sim_time` and the other
/// settings every node of the suite has, see ros_glue).
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    /// `robot` (read-only, default `morf`): the robot folder under robots/ whose joints are
    /// commanded (names from its URDF, limits, servo speed limits, initial pose).
    pub robot: String,
    /// `policy_file` (read-only, default "" = none): a policy file to run from the first
    /// tick. With none the robot stands still in its initial pose (the CPG running) until a
    /// policy arrives on `active_policy`. Relative paths are tried against the working
    /// directory, then the workspace root.
    pub policy_file: Option<PathBuf>,
    /// `rate_hz`, `blend_s`, `phi_rad`, `phi_scale`.
    pub runner: RunnerSettings,
    /// `start_wait_s` (read-only, default 1.0, 0..10): at start, and after sim time jumped
    /// back (the simulation restarted), nothing is sent until `joint_states` gives the
    /// measured pose, for at most this long (wall time); the first command then moves from
    /// it within the speed limit. Without joint_states in time: from the last command (the
    /// initial pose at start). 0 = do not wait.
    pub start_wait: std::time::Duration,
}

/// Parameter names, for `ros2 param set` and for matching run-time changes.
pub mod names {
    /// Robot folder name.
    pub const ROBOT: &str = "robot";
    /// Policy file run from the first tick.
    pub const POLICY_FILE: &str = "policy_file";
    /// Control rate, Hz.
    pub const RATE_HZ: &str = "rate_hz";
    /// Cross-fade duration after a swap, s.
    pub const BLEND_S: &str = "blend_s";
    /// CPG phi override, rad per update (0 = the policy's).
    pub const PHI_RAD: &str = "phi_rad";
    /// Factor on phi.
    pub const PHI_SCALE: &str = "phi_scale";
    /// How long a start waits for joint_states, s.
    pub const START_WAIT_S: &str = "start_wait_s";
}

impl ControllerConfig {
    /// Declares every parameter of the node on `params` (defaults, ranges, read-only) and
    /// checks that files and `-p` gave no other. Errors name the parameter and its source.
    pub fn declare(params: &Params) -> Result<ControllerConfig, GlueError> {
        let d = RunnerSettings::default();
        let robot: String = params
            .declare(
                names::ROBOT,
                "morf".to_string(),
                "robot folder under robots/ (joint names, limits, servo speed limits, initial pose)",
            )
            .read_only()
            .validate(|s: &String| {
                if s.trim().is_empty() {
                    Err("must name a robot folder, e.g. morf".into())
                } else {
                    Ok(())
                }
            })
            .get()?;
        let policy_file: String = params
            .declare(
                names::POLICY_FILE,
                String::new(),
                "policy file run from the first tick; empty = stand in the initial pose until a policy arrives on active_policy",
            )
            .read_only()
            .get()?;
        let (lo, hi) = RunnerSettings::RATE_HZ;
        let rate_hz: f64 = params
            .declare(
                names::RATE_HZ,
                d.rate_hz,
                "control rate in Hz (CPG updates and joint commands per second)",
            )
            .read_only()
            .range(lo, hi)
            .get()?;
        let (lo, hi) = RunnerSettings::BLEND_S;
        let blend_s: f64 = params
            .declare(
                names::BLEND_S,
                d.blend_s,
                "cross-fade from the old to the new policy's joint targets after a swap, in s (0 = none; the servo speed limit always applies)",
            )
            .range(lo, hi)
            .get()?;
        let (lo, hi) = RunnerSettings::PHI_RAD;
        let phi_rad: f64 = params
            .declare(
                names::PHI_RAD,
                d.phi_rad,
                "CPG phi in rad per update (frequency = phi x rate / 2 pi); 0 = the active policy's own",
            )
            .range(lo, hi)
            .get()?;
        let (lo, hi) = RunnerSettings::PHI_SCALE;
        let phi_scale: f64 = params
            .declare(
                names::PHI_SCALE,
                d.phi_scale,
                "factor on phi (stepping frequency), applied to phi_rad or the policy's phi",
            )
            .range(lo, hi)
            .get()?;
        let start_wait_s: f64 = params
            .declare(
                names::START_WAIT_S,
                1.0,
                "at start and after sim time jumped back, wait at most this long (s, wall time) for joint_states, so that the first command moves from the measured pose; 0 = do not wait",
            )
            .read_only()
            .range(0.0, 10.0)
            .get()?;
        params.check_all_used()?;
        Ok(ControllerConfig {
            start_wait: std::time::Duration::from_secs_f64(start_wait_s),
            robot,
            policy_file: (!policy_file.trim().is_empty()).then(|| PathBuf::from(policy_file)),
            runner: RunnerSettings {
                rate_hz,
                blend_s,
                phi_rad,
                phi_scale,
            },
        })
    }
}

/// The workspace root: [`ros_glue::workspace_root`].
pub use ros_glue::workspace_root;

/// `path` as given if absolute or present relative to the working directory, else
/// relative to the workspace root.
pub fn resolve_path(path: &Path) -> PathBuf {
    if path.is_absolute() || path.exists() {
        return path.to_path_buf();
    }
    let in_workspace = workspace_root().join(path);
    if in_workspace.exists() {
        in_workspace
    } else {
        path.to_path_buf()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ros_glue::params::{ParamOverride, read_params_file};
    use ros_glue::{ParamSource, ParamValue};

    #[test]
    fn defaults_run_bare() {
        let c = ControllerConfig::declare(&Params::new("/cpg_rbf_controller", vec![])).unwrap();
        assert_eq!(c.robot, "morf");
        assert_eq!(c.policy_file, None);
        assert_eq!(c.runner, RunnerSettings::default());
    }

    #[test]
    fn the_shipped_config_file_parses_and_validates() {
        let path = workspace_root().join("config/cpg_rbf_controller.yaml");
        let overrides = read_params_file(&path, "/cpg_rbf_controller").expect("params file");
        assert!(
            !overrides.is_empty(),
            "{} gives no parameter",
            path.display()
        );
        let params = Params::new("/cpg_rbf_controller", overrides);
        // Declared by the node builder (ros_glue) before the node's own parameters.
        let sim: bool = params.declare("use_sim_time", true, "").get().unwrap();
        assert!(!sim, "the shipped file runs on the system clock");
        let c = ControllerConfig::declare(&params)
            .expect("every parameter of the shipped file is valid");
        c.runner.validate().unwrap();
        robot_model::RobotModel::load_by_name(&c.robot).expect("its robot exists");
    }

    #[test]
    fn bad_values_name_the_parameter_and_source() {
        let o = |name: &str, value| ParamOverride {
            name: name.into(),
            value,
            source: ParamSource::CommandLine,
        };
        for (name, value) in [
            ("rate_hz", ParamValue::Double(0.0)),
            ("phi_rad", ParamValue::Double(-0.1)),
            ("phi_scale", ParamValue::String("fast".into())),
            ("robot", ParamValue::String(" ".into())),
            ("blend_s", ParamValue::Double(f64::NAN)),
            ("typo_hz", ParamValue::Double(1.0)),
        ] {
            let e = ControllerConfig::declare(&Params::new("/c", vec![o(name, value)]))
                .expect_err(name)
                .to_string();
            assert!(e.contains(name), "{e}");
        }
    }
}

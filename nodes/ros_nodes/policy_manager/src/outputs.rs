//! What the manager publishes (`active_policy`, `leg_faults`, its `diagnostics` status) and
//! saves (`state_file`) after a change.

use std::path::PathBuf;

use cpg_rbf_msgs::{
    builtin_interfaces::Time,
    diagnostic_msgs::{DiagnosticArray, DiagnosticStatus},
    msg::{LegFaults, Policy as PolicyMsg},
    std_msgs::Header,
};
use ros_glue::{
    convert,
    diagnostics::{self, kv},
    ros2_client::Publisher,
};

use crate::{
    faults::{FaultSource, format_legs},
    manager::{ManagerCore, Outcome},
    state,
};

/// The manager's publishers and state file.
pub(crate) struct Outputs {
    pub(crate) policy: Publisher<PolicyMsg>,
    pub(crate) faults: Publisher<LegFaults>,
    pub(crate) diagnostics: Publisher<DiagnosticArray>,
    pub(crate) fqn: String,
    pub(crate) state_file: Option<PathBuf>,
}

impl Outputs {
    /// Saves the state (after every change), so that a restarted manager resumes it.
    pub(crate) fn save_state(&self, core: &ManagerCore) {
        if let Some(path) = &self.state_file
            && let Err(e) = state::save(path, &core.saved_state())
        {
            log::warn!("state_file {}: not saved: {e}", path.display());
        }
    }

    pub(crate) fn publish_policy(&self, core: &ManagerCore) {
        if let Some((name, policy)) = core.active()
            && let Err(e) = self.policy.publish(convert::policy_to_msg(name, policy))
        {
            log::warn!("active_policy: {e:?}");
        }
    }

    pub(crate) fn publish_faults(&self, core: &ManagerCore, stamp: Time, source: &str) {
        let msg = LegFaults {
            header: Header {
                stamp,
                frame_id: String::new(),
            },
            broken_legs: core.broken_legs().into_iter().collect(),
            source: source.to_string(),
        };
        if let Err(e) = self.faults.publish(msg) {
            log::warn!("leg_faults: {e:?}");
        }
    }

    pub(crate) fn publish_status(&self, core: &ManagerCore, stamp: Time) {
        let lib = core.library();
        let failures = lib.failures();
        let mut values = vec![
            kv("active_policy", core.active_name().to_string()),
            kv("broken_legs", format_legs(&core.broken_legs())),
            kv("policy_dir", lib.dir().display().to_string()),
            kv("policies", lib.names().join(",")),
            kv("pending_policy", core.pending().unwrap_or("").to_string()),
            kv("failed_files", failures.len().to_string()),
        ];
        for f in &failures {
            values.push(kv(
                &format!("failed: {}", f.path.display()),
                f.error.clone(),
            ));
        }
        let (level, message) = if core.active_name().is_empty() {
            (DiagnosticStatus::WARN, "no active policy".to_string())
        } else if core.pending().is_some() || !failures.is_empty() {
            (
                DiagnosticStatus::WARN,
                format!(
                    "active {}; {} bad policy file(s); pending {:?}",
                    core.active_name(),
                    failures.len(),
                    core.pending().unwrap_or("")
                ),
            )
        } else {
            (
                DiagnosticStatus::OK,
                format!("active {}", core.active_name()),
            )
        };
        let msg = diagnostics::array(
            stamp,
            vec![diagnostics::status(
                level,
                format!("{}: library", self.fqn),
                message,
                values,
            )],
        );
        if let Err(e) = self.diagnostics.publish(msg) {
            log::warn!("diagnostics: {e:?}");
        }
    }

    /// Publishes what an outcome changed and logs it.
    pub(crate) fn apply(
        &self,
        core: &ManagerCore,
        o: &Outcome,
        stamp: Time,
        source: FaultSource,
        what: &str,
    ) {
        if o.policy_changed || o.faults_changed {
            log::info!("{what}: {}", o.message);
        } else if !o.success {
            log::warn!("{what} refused: {}", o.message);
        }
        if o.policy_changed {
            self.publish_policy(core);
        }
        if o.faults_changed {
            self.publish_faults(core, stamp, source.as_str());
        }
        if o.policy_changed || o.faults_changed {
            self.publish_status(core, stamp);
            self.save_state(core);
        }
    }
}

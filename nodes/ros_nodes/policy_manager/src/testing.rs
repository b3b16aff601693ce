//! policy_manager as the node under test of other crates' tests (feature `testing`, for
//! dev-dependencies only).

use ros_glue::testing::{Running, on_domain};

/// The manager in-process on `domain` with `extra` ROS arguments; its state file in the
/// temporary folder (one per domain, so that tests do not write into `$ROS_HOME`) unless
/// `extra` names one.
pub fn start(domain: u16, extra: &[&str]) -> Running {
    let state = format!(
        "state_file:={}",
        std::env::temp_dir()
            .join(format!("policy_manager_test_domain{domain}.state.json"))
            .display()
    );
    let mut args: Vec<&str> = extra.to_vec();
    if !extra.iter().any(|a| a.starts_with("state_file:=")) {
        args.extend(["-p", &state]);
    }
    let builder = on_domain(crate::builder(), domain, &args);
    Running::spawn("policy_manager", |shutdown| {
        crate::run_until(builder, shutdown.wait())
    })
}

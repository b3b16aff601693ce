//! policy_manager as the node under test of other crates' tests (feature `testing`, for
//! dev-dependencies only).

use ros_glue::testing::{Running, on_domain};

/// The manager in-process on `domain` with `extra` ROS arguments; unless `extra` names a
/// state file, its own in the temporary folder (one per process and domain, so that tests
/// do not write into `$ROS_HOME`), removed first so that no earlier run's state is read.
pub fn start(domain: u16, extra: &[&str]) -> Running {
    let path = std::env::temp_dir().join(format!(
        "policy_manager_test_{}_domain{domain}.state.json",
        std::process::id()
    ));
    let state = format!("state_file:={}", path.display());
    let mut args: Vec<&str> = extra.to_vec();
    if !extra.iter().any(|a| a.starts_with("state_file:=")) {
        let _ = std::fs::remove_file(&path);
        args.extend(["-p", &state]);
    }
    let builder = on_domain(crate::builder(), domain, &args);
    Running::spawn("policy_manager", |shutdown| {
        crate::run_until(builder, shutdown.wait())
    })
}

//! The policy_manager node. Runs bare on the shipped defaults (MORF, library
//! config/policies, R2 broken -> morf_d_semi_indirect, healthy -> morf_indirect):
//!
//! ```text
//! cargo run --bin policy_manager -- --ros-args --params-file config/policy_manager.yaml
//! ```

#[tokio::main]
async fn main() -> std::process::ExitCode {
    ros_glue::executable::run_node(policy_manager::builder(), policy_manager::run).await
}

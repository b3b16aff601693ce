//! The policy_manager node. Runs bare on the shipped defaults (MORF, library
//! config/policies, R2 broken -> morf_d_semi_indirect, healthy -> morf_indirect):
//!
//! ```text
//! cargo run --bin policy_manager -- --ros-args --params-file config/policy_manager.yaml
//! ```

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let args = ros_glue::RosArgs::for_program()?;
    policy_manager::run(policy_manager::builder().args(args)).await
}

//! The cpg_rbf_controller node. Runs bare on the shipped defaults (MORF, 60 Hz, standing
//! until policy_manager publishes a policy):
//!
//! ```text
//! cargo run --bin cpg_rbf_controller -- --ros-args --params-file config/cpg_rbf_controller.yaml
//! ```

#[tokio::main]
async fn main() -> std::process::ExitCode {
    ros_glue::executable::run_node(cpg_rbf_controller::builder(), cpg_rbf_controller::run).await
}

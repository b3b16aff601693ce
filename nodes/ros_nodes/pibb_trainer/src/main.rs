//! `pibb_trainer`: PI^BB training as a ROS 2 action; see the pibb_trainer crate.
//!
//! ```text
//! cargo run --release --bin pibb_trainer -- --ros-args -p backend:=dds
//! ros2 action send_goal /pibb_trainer/train cpg_rbf_msgs/action/Train \
//!     "{experiment_yaml_path: config/experiments/morf_indirect.yaml, iterations: 20}" --feedback
//! ```

#[tokio::main]
async fn main() -> std::process::ExitCode {
    ros_glue::executable::run_node(pibb_trainer::builder(), pibb_trainer::run).await
}

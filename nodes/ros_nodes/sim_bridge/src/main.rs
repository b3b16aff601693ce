//! The sim_bridge node: the rapier simulation of a robot folder behind the same topics and
//! services as hardware_bridge. Runs bare on the shipped defaults (MORF, paced, 60 Hz):
//!
//! ```text
//! cargo run --bin sim_bridge -- --ros-args --params-file config/sim_bridge.yaml
//! cargo run --bin sim_bridge -- --ros-args -p mode:=lockstep -p robot:=morf_d
//! ```

#[tokio::main]
async fn main() -> std::process::ExitCode {
    ros_glue::executable::run_node(sim_bridge::builder(), sim_bridge::run).await
}

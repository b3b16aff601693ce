//! `episode_worker`: runs PI^BB rollouts for a trainer's pool and nothing else (no live
//! simulation, no `/clock`); see `sim_bridge::worker`.
//!
//! ```text
//! cargo run --release --bin episode_worker -- --ros-args -r __node:=worker_a -p capacity:=2
//! ```

#[tokio::main]
async fn main() -> std::process::ExitCode {
    ros_glue::executable::run_node(sim_bridge::worker::builder(), sim_bridge::worker::run).await
}

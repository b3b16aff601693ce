//! The hardware_bridge node: MORF's Dynamixel servos behind the same topics and services
//! as sim_bridge (choose one of the two by launch script / config). Torque off on
//! SIGINT/SIGTERM.
//!
//! ```text
//! cargo run --release --bin hardware_bridge -- --ros-args --params-file config/hardware_bridge.yaml
//! cargo run --release --bin hardware_bridge -- --ros-args -p port:=/dev/ttyUSB1
//! ```

#[tokio::main]
async fn main() -> std::process::ExitCode {
    ros_glue::executable::run_node(hardware_bridge::builder(), hardware_bridge::run).await
}

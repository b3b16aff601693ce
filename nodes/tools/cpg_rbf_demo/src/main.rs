//! `cpg_rbf_demo`: the paper's online damage compensation (VI-B-3) over ROS 2 in
//! simulation, recorded into a rosbag2 bag and reported from it; see the cpg_rbf_demo crate.
//! `launch_scripts/demo.sh` builds the nodes and runs it.
//!
//! ```text
//! cpg_rbf_demo                       # 3 x 30 s walks, output in out/demo/<date-time>
//! cpg_rbf_demo --walk-s 10 --out out/short_demo
//! cpg_rbf_demo --report-only out/demo/<run>/bag
//! ```

#[tokio::main]
async fn main() {
    // The demo's own output is its phase lines; the DDS stack's start-up chatter stays out
    // of it (RUST_LOG overrides).
    let mut log = env_logger::Builder::new();
    log.filter_level(log::LevelFilter::Warn)
        .filter_module("rustdds", log::LevelFilter::Off)
        .filter_module("ros2_client", log::LevelFilter::Off);
    if let Ok(spec) = std::env::var("RUST_LOG") {
        log.parse_filters(&spec);
    }
    let _ = log.try_init();
    std::process::exit(cpg_rbf_demo::main_with_args(std::env::args()).await);
}

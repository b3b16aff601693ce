//! The bag_recorder node: records topics into a rosbag2 folder (metadata.yaml + MCAP) until
//! SIGINT/SIGTERM; see the bag_recorder crate. Two sub-commands work on a bag folder:
//!
//! ```text
//! bag_recorder --ros-args -p output:=out/my_bag -p 'topics:=[odom, joint_states]'
//! bag_recorder info out/my_bag       # like `ros2 bag info`; says so when it was not closed
//! bag_recorder reindex out/my_bag    # a killed recording: recover every complete chunk
//! ```

use std::path::Path;

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    match args.get(1).map(String::as_str) {
        Some(cmd @ ("info" | "reindex")) => {
            let Some(dir) = args.get(2) else {
                anyhow::bail!("usage: bag_recorder {cmd} BAG_FOLDER");
            };
            if args.len() > 3 {
                anyhow::bail!("usage: bag_recorder {cmd} BAG_FOLDER (one folder)");
            }
            let dir = Path::new(dir);
            if cmd == "info" {
                print!("{}", bag_recorder::describe(dir)?);
            } else {
                println!("{}", bag_recorder::reindex(dir)?);
            }
            Ok(())
        }
        _ => bag_recorder::run(bag_recorder::builder()).await,
    }
}

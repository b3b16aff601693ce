//! The bag_recorder node: records topics into a rosbag2 folder (metadata.yaml + MCAP) until
//! SIGINT/SIGTERM; see the bag_recorder crate. Two sub-commands work on a bag folder:
//!
//! ```text
//! bag_recorder --ros-args -p output:=out/my_bag -p 'topics:=[odom, joint_states]'
//! bag_recorder info out/my_bag       # like `ros2 bag info`; says so when it was not closed
//! bag_recorder reindex out/my_bag    # a killed recording: recover every complete chunk
//! ```

use std::path::Path;
use std::process::ExitCode;

#[tokio::main]
async fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let Some(cmd @ ("info" | "reindex")) = args.get(1).map(String::as_str) else {
        return ros_glue::executable::run_node(bag_recorder::builder(), bag_recorder::run).await;
    };
    let (Some(dir), 3) = (args.get(2), args.len()) else {
        eprintln!("usage: bag_recorder {cmd} BAG_FOLDER (one folder)");
        return ExitCode::from(2);
    };
    let dir = Path::new(dir);
    let done = if cmd == "info" {
        bag_recorder::describe(dir).map(|text| print!("{text}"))
    } else {
        bag_recorder::reindex(dir).map(|report| println!("{report}"))
    };
    match done {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!(
                "bag_recorder {cmd}: {}",
                ros_glue::executable::error_chain(&e)
            );
            ExitCode::FAILURE
        }
    }
}

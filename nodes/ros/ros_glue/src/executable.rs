//! What every node executable's `main` does, written once: read `--ros-args` from the
//! process's command line (refusing anything outside them), run the node until it ends
//! (SIGINT/SIGTERM for the nodes), and turn a failure into one message on stderr with the
//! whole chain of causes, and exit code 1 (2 for a bad command line).
//!
//! ```no_run
//! # mod my_node {
//! #     pub fn builder() -> ros_glue::NodeBuilder { ros_glue::RosNode::builder("my_node") }
//! #     pub async fn run(_: ros_glue::NodeBuilder) -> Result<(), ros_glue::GlueError> { Ok(()) }
//! # }
//! #[tokio::main]
//! async fn main() -> std::process::ExitCode {
//!     ros_glue::executable::run_node(my_node::builder(), my_node::run).await
//! }
//! ```

use std::error::Error;
use std::future::Future;
use std::process::ExitCode;

use crate::{NodeBuilder, RosArgs};

/// Runs the node `run(builder.args(<the command line>))` as an executable's `main`.
pub async fn run_node<E, F, Fut>(builder: NodeBuilder, run: F) -> ExitCode
where
    E: Error,
    F: FnOnce(NodeBuilder) -> Fut,
    Fut: Future<Output = Result<(), E>>,
{
    let program = program_name();
    let args = match RosArgs::for_program() {
        Ok(args) => args,
        Err(e) => {
            eprintln!("{program}: {}", error_chain(&e));
            return ExitCode::from(2);
        }
    };
    match run(builder.args(args)).await {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{program}: {}", error_chain(&e));
            ExitCode::FAILURE
        }
    }
}

/// The executable's file name (`sim_bridge`), for messages.
pub fn program_name() -> String {
    std::env::args()
        .next()
        .and_then(|p| {
            std::path::Path::new(&p)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
        })
        .unwrap_or_else(|| "node".into())
}

/// `error: cause: cause...`, leaving out a cause whose text the message already holds
/// (many messages quote their source).
pub fn error_chain(e: &dyn Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let cause = s.to_string();
        if !text.contains(&cause) {
            text.push_str(": ");
            text.push_str(&cause);
        }
        source = s.source();
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("outer")]
    struct Outer(#[source] Middle);

    #[derive(Debug, thiserror::Error)]
    #[error("middle quotes inner: {0}")]
    struct Middle(#[source] Inner);

    #[derive(Debug, thiserror::Error)]
    #[error("inner")]
    struct Inner;

    #[test]
    fn the_chain_lists_each_cause_once() {
        let e = Outer(Middle(Inner));
        assert_eq!(error_chain(&e), "outer: middle quotes inner: inner");
    }

    #[test]
    fn a_lone_error_is_its_message() {
        assert_eq!(error_chain(&Inner), "inner");
    }
}

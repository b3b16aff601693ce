//! `--ros-args` command-line parsing, as rcl does it.
//!
//! ```text
//! node [program args] --ros-args [-r from:=to] [-r __ns:=/x] [-r __node:=y]
//!      [-p name:=value] [--params-file F] [--log-level [logger:=]level] [--] [program args]
//! ```
//! Several `--ros-args` blocks may be given; `--` ends one. `-r`/`-p` may be prefixed by a
//! node name (`-r my_node:from:=to`, `-p my_node:name:=value`) to apply to that node only.
//! Everything outside the blocks is handed back to the program ([`RosArgs::program_args`]).

use std::path::PathBuf;

use crate::{
    error::{GlueError, ParamSource, Result},
    params::{ParamOverride, ParamValue, read_params_file},
};

/// One `-r from:=to` rule.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Remap {
    /// Node the rule is limited to (`-r node:from:=to`), or `None` for every node.
    pub node: Option<String>,
    /// Name to match (resolved against the node's namespace before matching).
    pub from: String,
    /// Replacement name.
    pub to: String,
}

/// A `-p [node:]name:=value`, before the node's name is known.
#[derive(Clone, Debug, PartialEq)]
pub struct CliParam {
    /// Node the parameter is limited to, or `None` for every node.
    pub node: Option<String>,
    /// Parameter name.
    pub name: String,
    /// Value, parsed as YAML.
    pub value: ParamValue,
}

/// The parsed command line of a node.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RosArgs {
    /// Arguments outside `--ros-args` blocks, program name first.
    pub program_args: Vec<String>,
    /// `--params-file` files, in order.
    pub params_files: Vec<PathBuf>,
    /// `-p` values, in order.
    pub params: Vec<CliParam>,
    /// `-r __ns:=/x`.
    pub namespace: Option<String>,
    /// `-r __node:=y` (or `__name`).
    pub node_name: Option<String>,
    /// Other `-r from:=to` rules, in order.
    pub remaps: Vec<Remap>,
    /// `--log-level level` (the default level; `logger:=level` ones are in `logger_levels`).
    pub log_level: Option<log::LevelFilter>,
    /// `--log-level logger:=level`.
    pub logger_levels: Vec<(String, log::LevelFilter)>,
    /// `--disable-rosout-logs` given.
    pub disable_rosout: bool,
    /// `--disable-stdout-logs` given.
    pub disable_stdout: bool,
}

fn bad(arg: &str, reason: impl Into<String>) -> GlueError {
    GlueError::BadRosArg {
        arg: arg.to_string(),
        reason: reason.into(),
        cause: None,
    }
}

fn parse_level(arg: &str, text: &str) -> Result<log::LevelFilter> {
    match text.to_ascii_lowercase().as_str() {
        "debug" => Ok(log::LevelFilter::Debug),
        "info" => Ok(log::LevelFilter::Info),
        "warn" | "warning" => Ok(log::LevelFilter::Warn),
        "error" | "fatal" => Ok(log::LevelFilter::Error),
        "trace" => Ok(log::LevelFilter::Trace),
        "off" | "unset" => Ok(log::LevelFilter::Off),
        other => Err(bad(
            arg,
            format!("log level `{other}` is not one of debug, info, warn, error, fatal"),
        )),
    }
}

/// Splits `[node:]name:=value`.
fn split_assignment<'a>(arg: &str, text: &'a str) -> Result<(Option<&'a str>, &'a str, &'a str)> {
    let (lhs, value) = text
        .split_once(":=")
        .ok_or_else(|| bad(arg, format!("`{text}` is not of the form name:=value")))?;
    let (node, name) = match lhs.split_once(':') {
        Some((node, name)) => (Some(node), name),
        None => (None, lhs),
    };
    if name.is_empty() {
        return Err(bad(arg, format!("`{text}` has an empty name")));
    }
    Ok((node, name, value))
}

impl RosArgs {
    /// Parses the process's own command line; arguments outside `--ros-args` are kept in
    /// [`program_args`](Self::program_args) for the program (as rclcpp does): what a
    /// library node or a test harness (`cargo test -- --nocapture`) uses.
    pub fn from_env() -> Result<RosArgs> {
        RosArgs::parse(std::env::args())
    }

    /// Parses the command line of an executable node that takes no arguments of its own:
    /// anything outside `--ros-args` blocks is an error. rcl hands such arguments to the
    /// program, and a node that ignored them would run on settings the user did not ask
    /// for (`sim_bridge -p robot:=laikago` would run MORF).
    pub fn for_program() -> Result<RosArgs> {
        RosArgs::parse(std::env::args())?.without_program_args()
    }

    /// This command line if it has no arguments outside `--ros-args` (program name
    /// excluded), else the error naming them.
    pub fn without_program_args(self) -> Result<RosArgs> {
        let extra = self.program_args.get(1..).unwrap_or_default();
        if extra.is_empty() {
            return Ok(self);
        }
        Err(GlueError::BadSetting {
            name: "command line",
            value: self.program_args.join(" "),
            reason: format!(
                "unexpected arguments {extra:?}: this node takes its settings after \
                 --ros-args (e.g. `--ros-args -p name:=value`)"
            ),
        })
    }

    /// Parses a command line (program name first).
    pub fn parse(args: impl IntoIterator<Item = impl Into<String>>) -> Result<RosArgs> {
        let mut out = RosArgs::default();
        let mut it = args.into_iter().map(Into::into);
        let mut in_ros = false;
        while let Some(arg) = it.next() {
            if !in_ros {
                if arg == "--ros-args" {
                    in_ros = true;
                } else {
                    out.program_args.push(arg);
                }
                continue;
            }
            let mut value_of =
                |flag: &str| it.next().ok_or_else(|| bad(flag, "a value must follow"));
            match arg.as_str() {
                "--" => in_ros = false,
                "--ros-args" => {}
                "-r" | "--remap" => {
                    let v = value_of(&arg)?;
                    let (node, from, to) = split_assignment(&arg, &v)?;
                    match from {
                        "__ns" => out.namespace = Some(to.to_string()),
                        "__node" | "__name" => out.node_name = Some(to.to_string()),
                        _ => out.remaps.push(Remap {
                            node: node.map(str::to_string),
                            from: from.to_string(),
                            to: to.to_string(),
                        }),
                    }
                }
                "-p" | "--param" => {
                    let v = value_of(&arg)?;
                    let (node, name, text) = split_assignment(&arg, &v)?;
                    let value = ParamValue::parse_cli(text)
                        .map_err(|e| bad(&v, format!("value is not valid YAML: {e}")))?;
                    out.params.push(CliParam {
                        node: node.map(str::to_string),
                        name: name.to_string(),
                        value,
                    });
                }
                "--params-file" => out.params_files.push(PathBuf::from(value_of(&arg)?)),
                "--log-level" => {
                    let v = value_of(&arg)?;
                    match v.split_once(":=") {
                        Some((logger, level)) => out
                            .logger_levels
                            .push((logger.to_string(), parse_level(&v, level)?)),
                        None => out.log_level = Some(parse_level(&v, &v)?),
                    }
                }
                "-e" | "--enclave" | "--log-config-file" => {
                    // Security enclaves and rcl logging configs do not apply; accept and
                    // ignore so launch files that pass them still work.
                    let v = value_of(&arg)?;
                    log::debug!("ignoring ROS argument {arg} {v}");
                }
                "--disable-rosout-logs" => out.disable_rosout = true,
                "--enable-rosout-logs" => out.disable_rosout = false,
                "--disable-stdout-logs" => out.disable_stdout = true,
                "--enable-stdout-logs" => out.disable_stdout = false,
                "--disable-external-lib-logs" | "--enable-external-lib-logs" => {}
                other => {
                    return Err(bad(
                        other,
                        "not a ROS argument (expected -r, -p, --params-file, --log-level, --)",
                    ));
                }
            }
        }
        Ok(out)
    }

    /// The parameter overrides for node `node_fqn` (base name `node_name`): every params
    /// file in order, then every `-p` in order, limited to those meant for this node.
    pub fn param_overrides(&self, node_fqn: &str, node_name: &str) -> Result<Vec<ParamOverride>> {
        let mut out = Vec::new();
        for file in &self.params_files {
            out.extend(read_params_file(file, node_fqn)?);
        }
        for p in &self.params {
            let for_us = match &p.node {
                None => true,
                Some(n) => n == node_name || n == node_fqn,
            };
            if for_us {
                out.push(ParamOverride {
                    name: p.name.clone(),
                    value: p.value.clone(),
                    source: ParamSource::CommandLine,
                });
            }
        }
        Ok(out)
    }

    /// The remap rules that apply to node `node_name` (fully qualified `node_fqn`).
    pub fn remaps_for(&self, node_fqn: &str, node_name: &str) -> Vec<Remap> {
        self.remaps
            .iter()
            .filter(|r| match &r.node {
                None => true,
                Some(n) => n == node_name || n == node_fqn,
            })
            .cloned()
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(line: &str) -> Result<RosArgs> {
        RosArgs::parse(line.split_whitespace())
    }

    #[test]
    fn program_args_are_kept_around_ros_blocks() {
        let a = parse("prog --fast input.yaml --ros-args -p x:=1 -- --verbose").expect("parse");
        assert_eq!(
            a.program_args,
            ["prog", "--fast", "input.yaml", "--verbose"]
        );
        assert_eq!(a.params.len(), 1);
    }

    #[test]
    fn remaps_namespace_node_name_params_and_files() {
        let a = parse(
            "prog --ros-args -r __ns:=/robot -r __node:=ctl -r joint_trajectory:=/cmd \
             -r other:a:=b -p use_sim_time:=true -p ctl:phi:=0.03 --params-file a.yaml \
             --ros-args --params-file b.yaml --log-level debug --log-level rustdds:=warn",
        )
        .expect("parse");
        assert_eq!(a.namespace.as_deref(), Some("/robot"));
        assert_eq!(a.node_name.as_deref(), Some("ctl"));
        assert_eq!(
            a.remaps,
            [
                Remap {
                    node: None,
                    from: "joint_trajectory".into(),
                    to: "/cmd".into()
                },
                Remap {
                    node: Some("other".into()),
                    from: "a".into(),
                    to: "b".into()
                }
            ]
        );
        assert_eq!(a.remaps_for("/robot/ctl", "ctl").len(), 1);
        assert_eq!(a.params[0].value, ParamValue::Bool(true));
        assert_eq!(a.params[1].node.as_deref(), Some("ctl"));
        assert_eq!(
            a.params_files,
            [PathBuf::from("a.yaml"), PathBuf::from("b.yaml")]
        );
        assert_eq!(a.log_level, Some(log::LevelFilter::Debug));
        assert_eq!(
            a.logger_levels,
            [("rustdds".to_string(), log::LevelFilter::Warn)]
        );
        let o = a.param_overrides("/robot/other", "other");
        // a.yaml does not exist: the error names it.
        let err = o.expect_err("missing file");
        assert!(err.to_string().contains("a.yaml"), "{err}");
    }

    #[test]
    fn node_limited_params_apply_to_that_node_only() {
        let a = parse("prog --ros-args -p ctl:phi:=0.03 -p rate:=60").expect("parse");
        let mine = a.param_overrides("/ctl", "ctl").expect("overrides");
        assert_eq!(mine.len(), 2);
        let other = a.param_overrides("/other", "other").expect("overrides");
        assert_eq!(other.len(), 1);
        assert_eq!(other[0].name, "rate");
    }

    #[test]
    fn malformed_arguments_are_errors_naming_them() {
        for (line, needle) in [
            ("prog --ros-args -p phi", "phi"),
            ("prog --ros-args -p", "-p"),
            ("prog --ros-args -r :=x", ":=x"),
            ("prog --ros-args --bogus", "--bogus"),
            ("prog --ros-args --log-level loud", "loud"),
            ("prog --ros-args -p x:=[1,", "x:=[1,"),
        ] {
            let err = parse(line).expect_err(line);
            assert!(err.to_string().contains(needle), "{line}: {err}");
        }
    }
}

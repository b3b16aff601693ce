//! ROS 2 name resolution: relative names, `~/` private names, namespaces and `-r` remaps
//! (ros2-client has none of these beyond a namespace prefix).
//!
//! Rules (design.ros2.org "Topic and Service name mapping"): `/x` is absolute; `x` is
//! relative to the node's namespace; `~` is the node's fully qualified name, `~/x` below
//! it; `{node}` and `{ns}` substitute the node name and namespace. Remap rules are
//! resolved the same way and compared with the fully resolved name; the first match wins.

use crate::{
    args::Remap,
    error::{GlueError, Result},
};

/// `s` (a name a caller gave) for a message or a log line: as it is up to 80 bytes, else its
/// start and its size, so that a failed reply to a huge request stays small.
pub fn shown(s: &str) -> String {
    if s.len() <= 80 {
        return s.to_string();
    }
    let mut end = 60;
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    format!("{}... ({} bytes)", &s[..end], s.len())
}

fn bad(name: &str, reason: impl Into<String>) -> GlueError {
    GlueError::BadName {
        name: name.to_string(),
        reason: reason.into(),
        cause: None,
    }
}

/// Checks one name token (`[A-Za-z_][A-Za-z0-9_]*`, no `__`).
fn check_token(full: &str, token: &str) -> Result<()> {
    if token.is_empty() {
        return Err(bad(full, "empty name component (repeated or trailing `/`)"));
    }
    let first = token.chars().next().unwrap_or('0');
    if !(first.is_ascii_alphabetic() || first == '_') {
        return Err(bad(full, format!("`{token}` starts with `{first}`")));
    }
    if let Some(c) = token
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_'))
    {
        return Err(bad(full, format!("`{c}` is not allowed")));
    }
    if token.contains("__") {
        return Err(bad(full, "`__` is not allowed"));
    }
    Ok(())
}

/// Checks a namespace: `/` or `/a/b`.
pub fn validate_namespace(ns: &str) -> Result<()> {
    if ns == "/" {
        return Ok(());
    }
    let rest = ns
        .strip_prefix('/')
        .ok_or_else(|| bad(ns, "a namespace starts with `/`"))?;
    rest.split('/').try_for_each(|t| check_token(ns, t))
}

/// Checks a node base name.
pub fn validate_node_name(name: &str) -> Result<()> {
    check_token(name, name)
}

/// Normalises a namespace given on the command line: `robot` -> `/robot`, `/a/` -> `/a`.
pub fn normalize_namespace(ns: &str) -> Result<String> {
    let trimmed = ns.trim_end_matches('/');
    let ns = if trimmed.is_empty() {
        "/".to_string()
    } else if trimmed.starts_with('/') {
        trimmed.to_string()
    } else {
        format!("/{trimmed}")
    };
    validate_namespace(&ns)?;
    Ok(ns)
}

/// The node's fully qualified name: `/ns/node` (or `/node`).
pub fn fully_qualified(namespace: &str, node: &str) -> String {
    if namespace == "/" {
        format!("/{node}")
    } else {
        format!("{namespace}/{node}")
    }
}

/// Expands and checks `name` for node `node` in `namespace`, without remapping.
pub fn expand(name: &str, namespace: &str, node: &str) -> Result<String> {
    if name.is_empty() {
        return Err(bad(name, "empty name"));
    }
    let substituted = name
        .replace("{node}", node)
        .replace("{ns}", if namespace == "/" { "" } else { namespace });
    if substituted.contains(['{', '}']) {
        return Err(bad(name, "unknown substitution (only {node} and {ns})"));
    }
    let fqn = fully_qualified(namespace, node);
    let full = if substituted == "~" {
        fqn
    } else if let Some(rest) = substituted.strip_prefix("~/") {
        format!("{fqn}/{rest}")
    } else if substituted.starts_with('~') {
        return Err(bad(name, "`~` must be followed by `/`"));
    } else if substituted.starts_with('/') {
        substituted
    } else if namespace == "/" {
        format!("/{substituted}")
    } else {
        format!("{namespace}/{substituted}")
    };
    let rest = full.strip_prefix('/').unwrap_or(&full);
    rest.split('/').try_for_each(|t| check_token(name, t))?;
    Ok(full)
}

/// Resolves `name` to an absolute name: expansion, then the first remap rule whose
/// (expanded) `from` equals it, its `to` expanded in turn.
pub fn resolve(name: &str, namespace: &str, node: &str, remaps: &[Remap]) -> Result<String> {
    let full = expand(name, namespace, node)?;
    for rule in remaps {
        let from = expand(&rule.from, namespace, node).map_err(|e| GlueError::BadRosArg {
            arg: format!("-r {}:={}", rule.from, rule.to),
            reason: e.to_string(),
            cause: Some(Box::new(e)),
        })?;
        if from == full {
            return expand(&rule.to, namespace, node).map_err(|e| GlueError::BadRosArg {
                arg: format!("-r {}:={}", rule.from, rule.to),
                reason: e.to_string(),
                cause: Some(Box::new(e)),
            });
        }
    }
    Ok(full)
}

/// Splits an absolute name into ros2-client's `Name` (namespace + base name).
pub fn to_ros2_name(absolute: &str) -> Result<ros2_client::Name> {
    ros2_client::Name::parse(absolute).map_err(|e| bad(absolute, e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn remap(from: &str, to: &str) -> Remap {
        Remap {
            node: None,
            from: from.into(),
            to: to.into(),
        }
    }

    #[test]
    fn relative_private_and_absolute_names() {
        assert_eq!(expand("joint_states", "/", "ctl").unwrap(), "/joint_states");
        assert_eq!(
            expand("joint_states", "/robot", "ctl").unwrap(),
            "/robot/joint_states"
        );
        assert_eq!(expand("a/b", "/robot", "ctl").unwrap(), "/robot/a/b");
        assert_eq!(expand("/clock", "/robot", "ctl").unwrap(), "/clock");
        assert_eq!(expand("~/swap", "/robot", "pm").unwrap(), "/robot/pm/swap");
        assert_eq!(expand("~/swap", "/", "pm").unwrap(), "/pm/swap");
        assert_eq!(expand("~", "/", "pm").unwrap(), "/pm");
        assert_eq!(expand("{node}/state", "/r", "pm").unwrap(), "/r/pm/state");
    }

    #[test]
    fn invalid_names_are_rejected_with_the_reason() {
        for name in ["", "a//b", "a/", "1abc", "a b", "~x", "a__b", "{bogus}"] {
            let err = expand(name, "/", "n").expect_err(name);
            assert!(matches!(err, GlueError::BadName { .. }), "{name}: {err}");
        }
        assert!(normalize_namespace("robot").is_ok());
        assert_eq!(normalize_namespace("/robot/").unwrap(), "/robot");
        assert_eq!(normalize_namespace("").unwrap(), "/");
        assert!(normalize_namespace("/9x").is_err());
    }

    #[test]
    fn remaps_match_resolved_names_and_first_rule_wins() {
        let rules = [
            remap("joint_trajectory", "/sim/cmd"),
            remap("/robot/joint_trajectory", "/never"),
            remap("~/swap", "swap_policy"),
        ];
        assert_eq!(
            resolve("joint_trajectory", "/robot", "ctl", &rules).unwrap(),
            "/sim/cmd"
        );
        assert_eq!(
            resolve("/robot/joint_trajectory", "/robot", "ctl", &rules).unwrap(),
            "/sim/cmd",
            "the same resolved name matches the first rule"
        );
        assert_eq!(
            resolve("~/swap", "/robot", "pm", &rules).unwrap(),
            "/robot/swap_policy"
        );
        assert_eq!(
            resolve("imu", "/robot", "ctl", &rules).unwrap(),
            "/robot/imu"
        );
    }

    #[test]
    fn absolute_names_convert_to_ros2_client_names() {
        let n = to_ros2_name("/robot/pm/swap").unwrap();
        assert!(n.is_absolute());
        assert_eq!(n.to_string(), "/robot/pm/swap");
    }
}

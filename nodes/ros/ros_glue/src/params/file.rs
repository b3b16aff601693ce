//! Values given from outside the node: `--params-file` YAML (`node: ros__parameters:`, with
//! `/**` and namespaced node keys, nested keys flattened to dotted names) and the node-name
//! patterns of files and `-p node:name:=value`.

use std::path::Path;

use serde_yaml::Value as Yaml;

use super::ParamValue;
use crate::error::{GlueError, ParamSource, Result};

/// One value given for a parameter from outside the node (file or `-p`).
#[derive(Clone, Debug, PartialEq)]
pub struct ParamOverride {
    /// Parameter name (dotted for nested YAML: `gait.phi_rad`).
    pub name: String,
    /// The value.
    pub value: ParamValue,
    /// Where it came from.
    pub source: ParamSource,
}

/// Matches a node-name pattern of a params file or a `-p node:name:=v` prefix against a
/// fully qualified node name. `*` matches one name token, `**` any number (also none); a
/// key without a leading `/` is taken from the root (`node` = `/node`), as rcl does.
pub fn node_pattern_matches(pattern: &str, node_fqn: &str) -> bool {
    let pattern = pattern.trim_start_matches('/');
    let pat: Vec<&str> = pattern.split('/').filter(|s| !s.is_empty()).collect();
    let name: Vec<&str> = node_fqn.split('/').filter(|s| !s.is_empty()).collect();
    fn rec(p: &[&str], n: &[&str]) -> bool {
        match p.split_first() {
            None => n.is_empty(),
            Some((&"**", rest)) => (0..=n.len()).any(|k| rec(rest, &n[k..])),
            Some((tok, rest)) => match n.split_first() {
                Some((first, nrest)) => (*tok == "*" || tok == first) && rec(rest, nrest),
                None => false,
            },
        }
    }
    rec(&pat, &name)
}

/// Reads the parameters a YAML params file gives the node `node_fqn`, in document order.
///
/// The file maps node keys (`/ns/node`, `node`, `/**`, `/**/node`) to
/// `ros__parameters:` maps; nested maps give dotted names. Other top-level content, or a
/// node key without `ros__parameters`, is an error.
pub fn read_params_file(path: &Path, node_fqn: &str) -> Result<Vec<ParamOverride>> {
    let text = std::fs::read_to_string(path).map_err(|source| GlueError::ParamsFileIo {
        path: path.to_path_buf(),
        source,
    })?;
    parse_params_yaml(&text, path, node_fqn)
}

/// [`read_params_file`] on text already read (`path` is for messages).
pub fn parse_params_yaml(text: &str, path: &Path, node_fqn: &str) -> Result<Vec<ParamOverride>> {
    let bad = |reason: String| GlueError::ParamsFile {
        path: path.to_path_buf(),
        reason,
    };
    let doc: Yaml = serde_yaml::from_str(text).map_err(|source| GlueError::ParamsYaml {
        path: path.to_path_buf(),
        source,
    })?;
    let top = match doc {
        Yaml::Null => return Ok(vec![]),
        Yaml::Mapping(m) => m,
        _ => {
            return Err(bad(
                "the top level must map node names to `ros__parameters`".into(),
            ));
        }
    };
    let mut out = Vec::new();
    for (key, body) in top {
        let key = key
            .as_str()
            .ok_or_else(|| bad(format!("node key {key:?} is not a string")))?
            .to_string();
        // `/ns: node: ros__parameters:` nesting is allowed too.
        collect_node(&key, &body, path, node_fqn, &mut out)?;
    }
    Ok(out)
}

fn collect_node(
    key: &str,
    body: &Yaml,
    path: &Path,
    node_fqn: &str,
    out: &mut Vec<ParamOverride>,
) -> Result<()> {
    let bad = |reason: String| GlueError::ParamsFile {
        path: path.to_path_buf(),
        reason,
    };
    let map = body
        .as_mapping()
        .ok_or_else(|| bad(format!("`{key}` must hold `ros__parameters:`")))?;
    for (sub, value) in map {
        let sub = sub
            .as_str()
            .ok_or_else(|| bad(format!("key {sub:?} under `{key}` is not a string")))?;
        if sub == "ros__parameters" {
            if node_pattern_matches(key, node_fqn) {
                let params = value.as_mapping().ok_or_else(|| {
                    bad(format!(
                        "`{key}: ros__parameters` must be a map of parameters"
                    ))
                })?;
                flatten(params, "", path, out)?;
            }
        } else {
            collect_node(&format!("{key}/{sub}"), value, path, node_fqn, out)?;
        }
    }
    Ok(())
}

fn flatten(
    map: &serde_yaml::Mapping,
    prefix: &str,
    path: &Path,
    out: &mut Vec<ParamOverride>,
) -> Result<()> {
    for (k, v) in map {
        let k = k.as_str().ok_or_else(|| GlueError::ParamsFile {
            path: path.to_path_buf(),
            reason: format!("parameter name {k:?} is not a string"),
        })?;
        let name = if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Yaml::Mapping(m) => flatten(m, &name, path, out)?,
            other => {
                let value = ParamValue::from_yaml(other).map_err(|reason| GlueError::BadParam {
                    name: name.clone(),
                    source_: ParamSource::File(path.to_path_buf()),
                    reason,
                })?;
                out.push(ParamOverride {
                    name,
                    value,
                    source: ParamSource::File(path.to_path_buf()),
                });
            }
        }
    }
    Ok(())
}

/// The tests' params file: `text` as `test.yaml`, for `node`.
#[cfg(test)]
pub(super) fn test_file(text: &str, node: &str) -> Result<Vec<ParamOverride>> {
    parse_params_yaml(text, Path::new("test.yaml"), node)
}

#[cfg(test)]
mod tests {
    use super::test_file as file;
    use super::*;

    #[test]
    fn node_patterns_follow_rcl_wildcards() {
        assert!(node_pattern_matches("/**", "/a/b/node"));
        assert!(node_pattern_matches("/**", "/node"));
        assert!(node_pattern_matches("node", "/node"));
        assert!(!node_pattern_matches("node", "/ns/node"));
        assert!(node_pattern_matches("/ns/node", "/ns/node"));
        assert!(node_pattern_matches("/**/node", "/ns/deeper/node"));
        assert!(node_pattern_matches("/**/node", "/node"));
        assert!(node_pattern_matches("/ns/*", "/ns/x"));
        assert!(!node_pattern_matches("/ns/*", "/ns/x/y"));
        assert!(!node_pattern_matches("/other/node", "/ns/node"));
    }

    #[test]
    fn params_file_wildcard_namespaced_and_nested_keys() {
        let text = r#"
/**:
  ros__parameters:
    use_sim_time: true
/robot/controller:
  ros__parameters:
    rate_hz: 60
    gait:
      phi_rad: 0.0314
      groups: [front, middle, hind]
other:
  ros__parameters:
    rate_hz: 1
/robot:
  controller:
    ros__parameters:
      empty_list: []
"#;
        let got = file(text, "/robot/controller").expect("parses");
        let names: Vec<_> = got.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "use_sim_time",
                "rate_hz",
                "gait.phi_rad",
                "gait.groups",
                "empty_list"
            ]
        );
        assert_eq!(got[1].value, ParamValue::Integer(60));
        assert_eq!(
            got[3].value,
            ParamValue::StringArray(vec!["front".into(), "middle".into(), "hind".into()])
        );
    }

    #[test]
    fn params_file_errors_name_the_file() {
        let err = file("/**:\n  not_ros_parameters: 3\n", "/n").expect_err("bad layout");
        assert!(err.to_string().contains("test.yaml"), "{err}");
        let err = file("/**:\n  ros__parameters:\n    x: [1, a]\n", "/n").expect_err("mixed list");
        assert!(
            err.to_string().contains("`x`") && err.to_string().contains("test.yaml"),
            "{err}"
        );
        let err = file("- a\n- b\n", "/n").expect_err("not a map");
        assert!(err.to_string().contains("test.yaml"), "{err}");
    }
}

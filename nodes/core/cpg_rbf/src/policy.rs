//! Policies: the learned parameters of a CPG-RBF network (or of the CPG-only baseline),
//! and their YAML file format.
//!
//! ```yaml
//! version: 1
//! robot: morf
//! controller: cpg_rbf          # or cpg_only
//! encoding: indirect           # indirect | semi_indirect | direct
//! network: { alpha: 1.01, phi_rad: 0.0314159, rate_hz: 60.0, rbf_kernels: 20, rbf_variance: 0.04 }
//! weights:                     # group -> joint role -> H kernel weights (rad)
//!   all:                       #   (cpg_only: [gain, offset_rad])
//!     TC: [0.01, ...]
//!     CF: [...]
//!     FT: [...]
//! provenance: { seed: 1, iteration: 20, return: 1.2, experiment: morf_indirect }
//! ```
//!
//! Loading validates everything (unknown or missing keys, unknown encoding or controller,
//! NaN/Inf, counts, network settings) and either returns a whole policy or an error that
//! names the file and the field. Saving is atomic (temporary file + rename).

use std::path::Path;

use indexmap::IndexMap;
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::cpg::NetworkSettings;
use crate::encoding::{ControllerKind, Encoding, WeightLayout};
use crate::error::CoreError;
use crate::robot::RobotSpec;

/// Size limits of a policy, wherever it comes from (a file, a message): a request can name
/// any size, these keep one policy from costing unbounded memory or time. Far above any
/// real policy (direct encoding on a six-legged robot: 6 groups x 3 roles x 20 kernels =
/// 360 weights).
pub mod limits {
    /// Most weight groups (legs or leg pairs; the direct encoding has one per leg).
    pub const MAX_GROUPS: usize = 64;
    /// Most joint roles per leg.
    pub const MAX_JOINT_ROLES: usize = 16;
    /// Longest robot, group or role name, bytes.
    pub const MAX_NAME_BYTES: usize = 255;
    /// Most weights (groups x roles x per-joint parameters; 512 kB of them).
    pub const MAX_WEIGHTS: usize = 65_536;
    /// Largest policy file read, bytes: the largest policy the suite makes (direct
    /// encoding of a hexapod, 360 weights) is about 20 kB; a stray 50 MB file in a policy
    /// folder would otherwise hold a reader up for seconds (YAML parsing).
    pub const MAX_FILE_BYTES: u64 = 1024 * 1024;
}

/// Where a policy came from.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iteration: Option<u64>,
    #[serde(default, rename = "return", skip_serializing_if = "Option::is_none")]
    pub return_value: Option<f64>,
    /// Experiment name or file that produced it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub experiment: Option<String>,
    /// Free text (tool and version, notes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// A validated policy: parameters laid out as [`WeightLayout`] (group, role, parameter).
#[derive(Debug, Clone, PartialEq)]
pub struct Policy {
    pub robot: String,
    pub controller: ControllerKind,
    pub encoding: Encoding,
    pub network: NetworkSettings,
    pub groups: Vec<String>,
    pub roles: Vec<String>,
    params: Vec<f64>,
    pub provenance: Provenance,
}

/// Version of the file format written by [`Policy::save`].
pub const FORMAT_VERSION: u32 = 1;

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PolicyFile {
    version: u32,
    robot: String,
    controller: ControllerKind,
    encoding: Encoding,
    network: NetworkSettings,
    weights: IndexMap<String, IndexMap<String, Vec<f64>>>,
    #[serde(default)]
    provenance: Provenance,
}

/// Parameters per joint of a controller.
pub fn params_per_joint(controller: ControllerKind, network: &NetworkSettings) -> usize {
    match controller {
        ControllerKind::CpgRbf => network.rbf_kernels,
        ControllerKind::CpgOnly => 2,
    }
}

impl Policy {
    /// The starting point of learning without noise: all kernel weights 0 (the robot stands
    /// in its initial pose), or for the CPG-only baseline gain 1 and offset 0 (the CPG's
    /// own oscillation, about 0.2 rad).
    pub fn initial(
        spec: &RobotSpec,
        controller: ControllerKind,
        encoding: Encoding,
        network: NetworkSettings,
    ) -> Policy {
        let per_joint = params_per_joint(controller, &network);
        let layout = WeightLayout::new(spec, encoding, per_joint);
        let mut params = vec![0.0; layout.len()];
        if controller == ControllerKind::CpgOnly {
            for gain in params.iter_mut().step_by(2) {
                *gain = 1.0;
            }
        }
        Policy {
            robot: spec.name.clone(),
            controller,
            encoding,
            network,
            groups: layout.groups,
            roles: layout.roles,
            params,
            provenance: Provenance::default(),
        }
    }

    /// [`Policy::initial`] plus Gaussian noise of the given variance (the paper starts
    /// from noise with twice PI^BB's exploration variance).
    pub fn random(
        spec: &RobotSpec,
        controller: ControllerKind,
        encoding: Encoding,
        network: NetworkSettings,
        variance: f64,
        seed: u64,
    ) -> Policy {
        let mut p = Policy::initial(spec, controller, encoding, network);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let std = variance.sqrt();
        for v in &mut p.params {
            let z: f64 = StandardNormal.sample(&mut rng);
            *v += std * z;
        }
        p.provenance.seed = Some(seed);
        p
    }

    /// The parameter vector (what PI^BB optimises).
    pub fn params(&self) -> &[f64] {
        &self.params
    }

    /// Replaces the parameters; they must be as many as before and finite.
    pub fn set_params(&mut self, params: &[f64]) -> Result<(), CoreError> {
        check_params(params, self.params.len())?;
        self.params.copy_from_slice(params);
        Ok(())
    }

    /// A copy with other parameters.
    pub fn with_params(&self, params: &[f64]) -> Result<Policy, CoreError> {
        let mut p = self.clone();
        p.set_params(params)?;
        Ok(p)
    }

    pub fn per_joint(&self) -> usize {
        params_per_joint(self.controller, &self.network)
    }

    /// The parameters of one (group, role): H weights or [gain, offset_rad].
    pub fn weights(&self, group: usize, role: usize) -> &[f64] {
        let n = self.per_joint();
        let start = (group * self.roles.len() + role) * n;
        &self.params[start..start + n]
    }

    /// The layout this policy has on `spec`, after checking that it fits the robot.
    pub fn layout_on(&self, spec: &RobotSpec) -> Result<WeightLayout, CoreError> {
        let layout = WeightLayout::new(spec, self.encoding, self.per_joint());
        if layout.roles != self.roles {
            return Err(CoreError::InvalidPolicy {
                field: "weights".into(),
                reason: format!(
                    "joint roles {:?} do not fit robot {} (roles {:?})",
                    self.roles, spec.name, layout.roles
                ),
            });
        }
        if layout.groups != self.groups {
            return Err(CoreError::InvalidPolicy {
                field: "weights".into(),
                reason: format!(
                    "groups {:?} do not fit robot {} with {} encoding (expected {:?})",
                    self.groups, spec.name, self.encoding, layout.groups
                ),
            });
        }
        if layout.len() != self.params.len() {
            return Err(CoreError::InvalidPolicy {
                field: "weights".into(),
                reason: format!(
                    "{} parameters, robot {} needs {}",
                    self.params.len(),
                    spec.name,
                    layout.len()
                ),
            });
        }
        Ok(layout)
    }

    /// Converts to a finer encoding by copying trajectories (indirect -> semi-indirect ->
    /// direct), e.g. to seed a semi-indirect run with a converged indirect policy.
    pub fn to_encoding(&self, spec: &RobotSpec, encoding: Encoding) -> Result<Policy, CoreError> {
        let from = self.layout_on(spec)?;
        let to = WeightLayout::new(spec, encoding, self.per_joint());
        let params = from.convert(spec, &self.params, &to)?;
        Ok(Policy {
            encoding,
            groups: to.groups,
            params,
            ..self.clone()
        })
    }

    /// The same trajectories for another robot with the same leg layout (e.g. a MORF
    /// policy as the prior of MORF-D).
    pub fn for_robot(&self, spec: &RobotSpec) -> Result<Policy, CoreError> {
        let p = Policy {
            robot: spec.name.clone(),
            ..self.clone()
        };
        p.layout_on(spec)?;
        Ok(p)
    }

    /// Checks that everything is consistent and finite.
    pub fn validate(&self) -> Result<(), CoreError> {
        self.network.validate()?;
        let n = self.groups.len() * self.roles.len() * self.per_joint();
        check_params(&self.params, n)?;
        Ok(())
    }

    /// Parses a policy from YAML; `origin` names the file in errors.
    pub fn from_yaml(text: &str, origin: &Path) -> Result<Policy, CoreError> {
        let file: PolicyFile = serde_yaml::from_str(text).map_err(|e| CoreError::Parse {
            path: origin.to_path_buf(),
            message: e.to_string(),
        })?;
        Policy::from_file(file).map_err(|e| e.in_file(origin))
    }

    /// Loads and validates a policy file. A file over [`limits::MAX_FILE_BYTES`] is not
    /// read ([`CoreError::TooLarge`]); at most that much (+1 byte) is ever read, even from a
    /// file that grows meanwhile.
    pub fn load(path: impl AsRef<Path>) -> Result<Policy, CoreError> {
        use std::io::Read as _;
        let path = path.as_ref();
        let io = |source| CoreError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::open(path).map_err(io)?;
        let too_large = |bytes: u64| CoreError::TooLarge {
            path: path.to_path_buf(),
            what: "policy file",
            bytes,
            limit: limits::MAX_FILE_BYTES,
        };
        let len = file.metadata().map_err(io)?.len();
        if len > limits::MAX_FILE_BYTES {
            return Err(too_large(len));
        }
        let mut bytes = Vec::new();
        file.take(limits::MAX_FILE_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(io)?;
        if bytes.len() as u64 > limits::MAX_FILE_BYTES {
            return Err(too_large(bytes.len() as u64));
        }
        let text = String::from_utf8(bytes)
            .map_err(|e| io(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))?;
        Policy::from_yaml(&text, path)
    }

    /// Loads a policy file and checks that it fits `spec`.
    pub fn load_for(path: impl AsRef<Path>, spec: &RobotSpec) -> Result<Policy, CoreError> {
        let path = path.as_ref();
        let p = Policy::load(path)?;
        p.layout_on(spec).map_err(|e| e.in_file(path))?;
        Ok(p)
    }

    fn from_file(f: PolicyFile) -> Result<Policy, CoreError> {
        let bad = |field: String, reason: String| CoreError::InvalidPolicy { field, reason };
        if f.version != FORMAT_VERSION {
            return Err(bad(
                "version".into(),
                format!(
                    "{} is not supported (this build reads version {FORMAT_VERSION})",
                    f.version
                ),
            ));
        }
        f.network.validate()?;
        let per_joint = params_per_joint(f.controller, &f.network);
        let roles: Vec<String> = f
            .weights
            .first()
            .map(|(_, j)| j.keys().cloned().collect())
            .unwrap_or_default();
        let mut params = Vec::with_capacity(f.weights.len() * roles.len() * per_joint);
        for (group, joints) in &f.weights {
            let group_roles: Vec<&String> = joints.keys().collect();
            if group_roles != roles.iter().collect::<Vec<_>>() {
                return Err(bad(
                    format!("weights.{group}"),
                    format!("joints {group_roles:?} differ from the first group's {roles:?}"),
                ));
            }
            for (role, w) in joints {
                if w.len() != per_joint {
                    let what = match f.controller {
                        ControllerKind::CpgRbf => format!("rbf_kernels = {per_joint} weights"),
                        ControllerKind::CpgOnly => "2 values (gain, offset_rad)".to_string(),
                    };
                    return Err(bad(
                        format!("weights.{group}.{role}"),
                        format!(
                            "has {} values, {} controller needs {what}",
                            w.len(),
                            f.controller
                        ),
                    ));
                }
                params.extend_from_slice(w);
            }
        }
        Policy::from_parts(
            f.robot,
            f.controller,
            f.encoding,
            f.network,
            f.weights.keys().cloned().collect(),
            roles,
            params,
            f.provenance,
        )
    }

    /// Assembles a policy from its parts (e.g. a ROS message), checking everything: a
    /// non-empty robot, valid network settings, unique non-empty group and role names,
    /// `groups x roles x per-joint` parameters, all finite. Errors name the field
    /// (`weights.<group>.<role>[k]` for a bad number).
    #[allow(clippy::too_many_arguments)]
    pub fn from_parts(
        robot: String,
        controller: ControllerKind,
        encoding: Encoding,
        network: NetworkSettings,
        groups: Vec<String>,
        roles: Vec<String>,
        params: Vec<f64>,
        provenance: Provenance,
    ) -> Result<Policy, CoreError> {
        let bad = |field: String, reason: String| CoreError::InvalidPolicy { field, reason };
        if robot.trim().is_empty() {
            return Err(bad("robot".into(), "is empty".into()));
        }
        // Sizes first (the name checks below compare every pair).
        let too_many = |what: &str, n: usize, limit: usize| {
            (n > limit).then(|| {
                bad(
                    what.to_string(),
                    format!("{n} entries, more than the limit {limit}"),
                )
            })
        };
        if let Some(e) = too_many("groups", groups.len(), limits::MAX_GROUPS)
            .or_else(|| too_many("joint_roles", roles.len(), limits::MAX_JOINT_ROLES))
            .or_else(|| too_many("weights", params.len(), limits::MAX_WEIGHTS))
        {
            return Err(e);
        }
        let long = std::iter::once(("robot", &robot))
            .chain(groups.iter().map(|g| ("groups", g)))
            .chain(roles.iter().map(|r| ("joint_roles", r)))
            .find(|(_, n)| n.len() > limits::MAX_NAME_BYTES);
        if let Some((field, name)) = long {
            return Err(bad(
                field.to_string(),
                format!(
                    "a name of {} bytes, longer than the limit {}",
                    name.len(),
                    limits::MAX_NAME_BYTES
                ),
            ));
        }
        network.validate()?;
        let unique = |names: &[String]| {
            names
                .iter()
                .enumerate()
                .all(|(i, n)| !n.is_empty() && !names[..i].contains(n))
        };
        if groups.is_empty() || !unique(&groups) {
            return Err(bad(
                "weights".into(),
                format!("groups {groups:?} must be non-empty and unique"),
            ));
        }
        if roles.is_empty() || !unique(&roles) {
            return Err(bad(
                format!("weights.{}", groups[0]),
                format!("joints {roles:?} must be non-empty and unique"),
            ));
        }
        let per_joint = params_per_joint(controller, &network);
        let expected = groups.len() * roles.len() * per_joint;
        if params.len() != expected {
            return Err(bad(
                "weights".into(),
                format!(
                    "{} values, {} groups x {} joints x {per_joint} need {expected}",
                    params.len(),
                    groups.len(),
                    roles.len()
                ),
            ));
        }
        if let Some(i) = params.iter().position(|v| !v.is_finite()) {
            let (g, r, k) = (
                i / (roles.len() * per_joint),
                (i / per_joint) % roles.len(),
                i % per_joint,
            );
            return Err(bad(
                format!("weights.{}.{}[{k}]", groups[g], roles[r]),
                format!("{} is not a finite number", params[i]),
            ));
        }
        if let Some(r) = provenance.return_value.filter(|r| !r.is_finite()) {
            return Err(bad(
                "provenance.return".into(),
                format!("{r} is not a finite number"),
            ));
        }
        Ok(Policy {
            robot,
            controller,
            encoding,
            network,
            groups,
            roles,
            params,
            provenance,
        })
    }

    /// The policy as YAML text (the file format).
    pub fn to_yaml(&self) -> String {
        let mut weights = IndexMap::new();
        for (g, group) in self.groups.iter().enumerate() {
            let mut joints = IndexMap::new();
            for (r, role) in self.roles.iter().enumerate() {
                joints.insert(role.clone(), self.weights(g, r).to_vec());
            }
            weights.insert(group.clone(), joints);
        }
        let file = PolicyFile {
            version: FORMAT_VERSION,
            robot: self.robot.clone(),
            controller: self.controller,
            encoding: self.encoding,
            network: self.network,
            weights,
            provenance: self.provenance.clone(),
        };
        serde_yaml::to_string(&file).expect("a policy always serialises")
    }

    /// Writes the policy atomically: a temporary file in the same folder, synced, then
    /// renamed over `path`, so a reader (or a killed writer) never sees half a file.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), CoreError> {
        write_atomically(path.as_ref(), self.to_yaml().as_bytes())
    }
}

fn check_params(params: &[f64], expected: usize) -> Result<(), CoreError> {
    if params.len() != expected {
        return Err(CoreError::InvalidPolicy {
            field: "weights".into(),
            reason: format!("{} parameters, expected {expected}", params.len()),
        });
    }
    if let Some(i) = params.iter().position(|v| !v.is_finite()) {
        return Err(CoreError::InvalidPolicy {
            field: format!("weights[{i}]"),
            reason: format!("{} is not a finite number", params[i]),
        });
    }
    if let Some(i) = params.iter().position(|v| v.abs() > MAX_ABS_PARAM) {
        return Err(CoreError::InvalidPolicy {
            field: format!("weights[{i}]"),
            reason: format!(
                "{} is beyond +-{MAX_ABS_PARAM:e} (no joint offset is that large)",
                params[i]
            ),
        });
    }
    Ok(())
}

/// The largest magnitude of a policy parameter (rad, or a gain) accepted. Any finite weight
/// up to it gives finite motor outputs (200 kernels x 1e6 rad), which the output map then
/// bounds; larger ones (1e300) only hide a broken file behind the clamp.
pub const MAX_ABS_PARAM: f64 = 1e6;

/// Writes `bytes` to `path` through a synced temporary file and a rename.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), CoreError> {
    use std::io::Write;
    let io = |source| CoreError::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .ok_or_else(|| io(std::io::Error::other("not a file path")))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)?;
        // Make the rename itself durable.
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::tests::hexapod;

    fn sample() -> Policy {
        let spec = hexapod();
        Policy::random(
            &spec,
            ControllerKind::CpgRbf,
            Encoding::SemiIndirect,
            NetworkSettings::default(),
            0.03,
            7,
        )
    }

    #[test]
    fn a_file_over_the_size_limit_is_refused_unread_naming_the_file_and_the_limit() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("huge.yaml");
        std::fs::File::create(&path)
            .unwrap()
            .set_len(limits::MAX_FILE_BYTES + 1)
            .unwrap();
        let e = Policy::load(&path).unwrap_err();
        assert!(
            matches!(e, CoreError::TooLarge { bytes, limit, .. }
                if bytes == limits::MAX_FILE_BYTES + 1 && limit == limits::MAX_FILE_BYTES),
            "{e:?}"
        );
        let text = e.to_string();
        assert!(
            text.contains("huge.yaml") && text.contains("limit 1048576"),
            "{text}"
        );
    }

    #[test]
    fn too_many_groups_roles_or_weights_or_a_long_name_are_refused_by_size() {
        let p = sample();
        let parts = |groups: Vec<String>, roles: Vec<String>, params: Vec<f64>, robot: String| {
            Policy::from_parts(
                robot,
                p.controller,
                p.encoding,
                p.network,
                groups,
                roles,
                params,
                Provenance::default(),
            )
            .unwrap_err()
            .to_string()
        };
        let names = |n: usize| (0..n).map(|i| format!("n{i}")).collect::<Vec<_>>();
        let e = parts(names(100_000), p.roles.clone(), vec![], "morf".into());
        assert!(e.contains("groups") && e.contains("limit 64"), "{e}");
        let e = parts(p.groups.clone(), names(17), vec![], "morf".into());
        assert!(e.contains("joint_roles") && e.contains("limit 16"), "{e}");
        let e = parts(
            p.groups.clone(),
            p.roles.clone(),
            vec![0.0; limits::MAX_WEIGHTS + 1],
            "morf".into(),
        );
        assert!(e.contains("weights") && e.contains("limit 65536"), "{e}");
        let e = parts(p.groups.clone(), p.roles.clone(), vec![], "r".repeat(256));
        assert!(e.contains("robot") && e.contains("limit 255"), "{e}");
    }

    #[test]
    fn round_trips_through_yaml_exactly() {
        let p = sample();
        let text = p.to_yaml();
        let q = Policy::from_yaml(&text, Path::new("x.yaml")).unwrap();
        assert_eq!(p, q);
        assert!(
            text.contains("semi_indirect") && text.contains("middle:"),
            "{text}"
        );
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.yaml");
        p.save(&path).unwrap();
        assert_eq!(Policy::load_for(&path, &hexapod()).unwrap(), p);
        let leftovers: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(leftovers.len(), 1, "temporary file left behind");
    }

    /// Applies `edit` to a valid policy file's text and returns the load error.
    fn error_after(edit: impl Fn(&str) -> String) -> String {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad_policy.yaml");
        std::fs::write(&path, edit(&sample().to_yaml())).unwrap();
        let err = Policy::load_for(&path, &hexapod()).unwrap_err().to_string();
        assert!(
            err.contains("bad_policy.yaml"),
            "error does not name the file: {err}"
        );
        err
    }

    fn replace_first_weight(text: &str, with: &str) -> String {
        // First weight of weights.front.TC
        let at = text.find("TC:\n").unwrap() + 4;
        let line_end = at + text[at..].find('\n').unwrap();
        format!("{}    - {with}{}", &text[..at], &text[line_end..])
    }

    #[test]
    fn bad_files_are_rejected_with_the_field() {
        type Edit = Box<dyn Fn(&str) -> String>;
        let cases: Vec<(&str, Edit, &str)> = vec![
            (
                "nan weight",
                Box::new(|t: &str| replace_first_weight(t, ".nan")),
                "weights.front.TC[0]",
            ),
            (
                "inf weight",
                Box::new(|t: &str| replace_first_weight(t, "-.inf")),
                "weights.front.TC[0]",
            ),
            (
                "unknown encoding",
                Box::new(|t: &str| t.replace("encoding: semi_indirect", "encoding: semi")),
                "unknown variant `semi`",
            ),
            (
                "unknown controller",
                Box::new(|t: &str| t.replace("controller: cpg_rbf", "controller: mlp")),
                "unknown variant `mlp`",
            ),
            (
                "unknown key",
                Box::new(|t: &str| t.replace("robot: hexapod", "robot: hexapod\ncolour: red")),
                "unknown field `colour`",
            ),
            (
                "unknown network key",
                Box::new(|t: &str| t.replace("  alpha:", "  gamma: 1\n  alpha:")),
                "unknown field `gamma`",
            ),
            (
                "missing field",
                Box::new(|t: &str| t.replace("encoding: semi_indirect\n", "")),
                "missing field `encoding`",
            ),
            (
                "H out of range",
                Box::new(|t: &str| t.replace("rbf_kernels: 20", "rbf_kernels: 1")),
                "network.rbf_kernels",
            ),
            (
                "sigma2 out of range",
                Box::new(|t: &str| t.replace("rbf_variance: 0.04", "rbf_variance: -0.04")),
                "network.rbf_variance",
            ),
            (
                "wrong weight count",
                Box::new(|t: &str| replace_first_weight(t, "0.1\n    - 0.2")),
                "weights.front.TC: has 21 values",
            ),
            (
                "wrong group count for robot",
                Box::new(|t: &str| {
                    let cut = t.find("  hind:").unwrap();
                    let end = t.find("provenance:").unwrap_or(t.len());
                    format!("{}{}", &t[..cut], &t[end..])
                }),
                "do not fit robot hexapod",
            ),
            (
                "wrong encoding for groups",
                Box::new(|t: &str| t.replace("encoding: semi_indirect", "encoding: direct")),
                "do not fit robot hexapod with direct encoding",
            ),
            (
                "not yaml",
                Box::new(|_t: &str| "weights: [".to_string()),
                "bad_policy.yaml",
            ),
            (
                "future version",
                Box::new(|t: &str| t.replace("version: 1", "version: 9")),
                "version: 9 is not supported",
            ),
        ];
        for (what, edit, expected) in cases {
            let err = error_after(edit);
            assert!(
                err.contains(expected),
                "{what}: expected {expected:?} in: {err}"
            );
        }
    }

    #[test]
    fn set_params_refuses_nan_and_wrong_length_and_keeps_the_old_ones() {
        let mut p = sample();
        let before = p.clone();
        let mut bad = p.params().to_vec();
        bad[5] = f64::NAN;
        assert!(
            p.set_params(&bad)
                .unwrap_err()
                .to_string()
                .contains("weights[5]")
        );
        assert!(p.set_params(&bad[1..]).is_err());
        assert_eq!(p, before);
    }

    #[test]
    fn indirect_policy_seeds_semi_indirect_by_copying() {
        let spec = hexapod();
        let ind = Policy::random(
            &spec,
            ControllerKind::CpgRbf,
            Encoding::Indirect,
            NetworkSettings::default(),
            0.03,
            1,
        );
        let semi = ind.to_encoding(&spec, Encoding::SemiIndirect).unwrap();
        assert_eq!(semi.groups, ["front", "middle", "hind"]);
        for g in 0..3 {
            for r in 0..3 {
                assert_eq!(semi.weights(g, r), ind.weights(0, r));
            }
        }
        assert!(semi.to_encoding(&spec, Encoding::Indirect).is_err());
    }

    #[test]
    fn cpg_only_policies_have_gain_and_offset() {
        let spec = hexapod();
        let p = Policy::initial(
            &spec,
            ControllerKind::CpgOnly,
            Encoding::Indirect,
            NetworkSettings::default(),
        );
        assert_eq!(p.params(), [1.0, 0.0, 1.0, 0.0, 1.0, 0.0]);
        let q = Policy::from_yaml(&p.to_yaml(), Path::new("c.yaml")).unwrap();
        assert_eq!(p, q);
    }
}

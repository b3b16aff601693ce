#![doc = include_str!("../README.md")]

pub mod config;
pub mod error;
pub mod urdf;

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};

use cpg_rbf::robot::{Gait, JointSpec, LegPosition, LegSpec, RobotSpec};

pub use config::{GaitName, LegConfig, RobotFile, ServoConfig};
pub use error::ModelError;
pub use urdf_rs;

/// The environment variable that overrides where robot folders are looked up.
pub const ROBOTS_DIR_ENV: &str = "CPG_RBF_ROBOTS_DIR";

/// The servo behind one joint, in joint-vector order.
#[derive(Debug, Clone, PartialEq)]
pub struct JointActuator {
    pub name: String,
    /// Stall torque, N m.
    pub torque_limit_nm: f64,
    /// Speed at which the available torque reaches zero, rad/s.
    pub no_load_speed_rad_s: f64,
    /// Largest speed of the commanded position target, rad/s.
    pub speed_limit_rad_s: f64,
    /// Position gain, N m/rad.
    pub stiffness_nm_per_rad: f64,
    /// Velocity gain, N m s/rad.
    pub damping_nm_s_per_rad: f64,
    /// Reflected rotor inertia (armature), kg m^2.
    pub armature_kg_m2: f64,
}

/// A loaded, validated robot folder.
#[derive(Debug, Clone)]
pub struct RobotModel {
    /// What the network needs (limits from the URDF, tightened by robot.yaml).
    pub spec: RobotSpec,
    /// The robot.yaml that was loaded.
    pub config_path: PathBuf,
    pub urdf_path: PathBuf,
    /// The parsed URDF (urdf-rs 0.9, the version rapier3d-urdf uses).
    pub urdf: urdf_rs::Robot,
    /// The floating base link.
    pub base_link: String,
    /// Per leg (same order as `spec.legs`): the URDF link whose origin is the foot point.
    pub foot_links: Vec<String>,
    /// Per joint, joint-vector order.
    pub actuators: Vec<JointActuator>,
    /// Leg-to-leg distance (m) from which the collision sub-reward vanishes.
    pub collision_max_dist_m: f64,
    /// Mass used for the cost of transport, kg.
    pub mass_kg: f64,
    /// Physics steps per 60-Hz control tick the robot's folder recommends, if any.
    pub physics_substeps: Option<usize>,
    /// Projected Gauss-Seidel sweeps per solver iteration the robot's folder recommends, if any.
    pub physics_pgs_iterations: Option<usize>,
}

impl RobotModel {
    /// Loads a robot folder (or a robot.yaml path).
    pub fn load(path: impl AsRef<Path>) -> Result<RobotModel, ModelError> {
        let path = path.as_ref();
        let config_path = if path.is_dir() {
            path.join("robot.yaml")
        } else {
            path.to_path_buf()
        };
        let file = RobotFile::read(&config_path)?;
        build(&config_path, file)
    }

    /// Loads `robots/<name>` found by [`find_robot_dir`].
    pub fn load_by_name(name: &str) -> Result<RobotModel, ModelError> {
        Self::load(find_robot_dir(name)?)
    }

    /// The model with `legs` (leg name -> held pose, rad) broken and every other leg
    /// working: damage as a setting (e.g. MORF-D's left instead of right middle leg).
    pub fn with_broken_legs(
        &self,
        legs: &BTreeMap<String, Vec<f64>>,
    ) -> Result<RobotModel, ModelError> {
        let mut out = self.clone();
        for leg in &mut out.spec.legs {
            leg.broken_pose_rad = None;
        }
        apply_broken_legs(&self.config_path, &mut out.spec, legs)?;
        out.spec.validate().map_err(|source| ModelError::Spec {
            path: self.config_path.clone(),
            source,
        })?;
        Ok(out)
    }

    /// True if this model and `other` are the same physical robot: configurations of one
    /// URDF file (MORF and MORF-D, which `extends` MORF's robot.yaml) with the same joints in
    /// the same order. Alpha is not MORF although its joints have the same names. The rule
    /// for accepting a policy: its `robot` must be the running robot or a configuration of
    /// it (cpg_rbf_controller and policy_manager both ask this).
    pub fn same_robot_as(&self, other: &RobotModel) -> bool {
        let canonical = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
        canonical(&self.urdf_path) == canonical(&other.urdf_path)
            && self.spec.joint_names() == other.spec.joint_names()
    }

    /// Index of a leg's joints in the joint vector.
    pub fn leg_joint_range(&self, leg: usize) -> std::ops::Range<usize> {
        let start: usize = self.spec.legs[..leg].iter().map(|l| l.joints.len()).sum();
        start..start + self.spec.legs[leg].joints.len()
    }
}

/// Where robot folders live: `$CPG_RBF_ROBOTS_DIR`, else this workspace's `robots/`, else
/// `./robots`.
pub fn robots_dirs() -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    if let Some(d) = std::env::var_os(ROBOTS_DIR_ENV) {
        dirs.push(PathBuf::from(d));
    }
    dirs.push(cpg_rbf::workspace_root().join("robots"));
    dirs.push(PathBuf::from("robots"));
    dirs
}

/// The folder of robot `name`: the first `<dir>/<name>/robot.yaml` of [`robots_dirs`].
pub fn find_robot_dir(name: &str) -> Result<PathBuf, ModelError> {
    let dirs = robots_dirs();
    for d in &dirs {
        let candidate = d.join(name);
        if candidate.join("robot.yaml").is_file() {
            return Ok(candidate);
        }
    }
    Err(ModelError::RobotNotFound {
        name: name.to_string(),
        searched: dirs,
    })
}

/// The names of the robot folders in the first existing directory of [`robots_dirs`].
pub fn available_robots() -> Vec<String> {
    for d in robots_dirs() {
        if let Ok(entries) = std::fs::read_dir(&d) {
            let mut names: Vec<String> = entries
                .filter_map(|e| e.ok())
                .filter(|e| e.path().join("robot.yaml").is_file())
                .filter_map(|e| e.file_name().into_string().ok())
                .collect();
            names.sort();
            return names;
        }
    }
    Vec::new()
}

fn required<T>(path: &Path, field: &str, v: Option<T>) -> Result<T, ModelError> {
    v.ok_or_else(|| ModelError::MissingField {
        path: path.to_path_buf(),
        field: field.to_string(),
    })
}

fn positive(path: &Path, field: &str, v: f64) -> Result<f64, ModelError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ModelError::invalid(
            path,
            field,
            format!("{v} must be finite and > 0"),
        ))
    }
}

fn apply_broken_legs(
    path: &Path,
    spec: &mut RobotSpec,
    broken: &BTreeMap<String, Vec<f64>>,
) -> Result<(), ModelError> {
    for (leg_name, pose) in broken {
        let field = format!("broken_legs.{leg_name}");
        let Some(i) = spec.leg_index(leg_name) else {
            return Err(ModelError::invalid(path, field, "no leg of that name"));
        };
        let leg = &mut spec.legs[i];
        if pose.len() != leg.joints.len() {
            return Err(ModelError::invalid(
                path,
                field,
                format!(
                    "has {} angles, the leg has {} joints",
                    pose.len(),
                    leg.joints.len()
                ),
            ));
        }
        for (j, a) in leg.joints.iter().zip(pose) {
            if !a.is_finite() || *a < j.lower_rad || *a > j.upper_rad {
                return Err(ModelError::invalid(
                    path,
                    field,
                    format!(
                        "{a} rad for {} is outside [{}, {}]",
                        j.name, j.lower_rad, j.upper_rad
                    ),
                ));
            }
        }
        leg.broken_pose_rad = Some(pose.clone());
    }
    Ok(())
}

fn build(path: &Path, file: RobotFile) -> Result<RobotModel, ModelError> {
    let name = required(path, "name", file.name)?;
    let urdf_path = required(path, "urdf", file.urdf)?;
    let base_link = required(path, "base_link", file.base_link)?;
    let joint_roles = required(path, "joint_roles", file.joint_roles)?;
    let left_mirror_signs = required(path, "left_mirror_signs", file.left_mirror_signs)?;
    let legs_cfg = required(path, "legs", file.legs)?;
    let servo = required(path, "servo", file.servo)?;
    let collision_max_dist_m = positive(
        path,
        "collision_max_dist_m",
        required(path, "collision_max_dist_m", file.collision_max_dist_m)?,
    )?;
    let gait = file.gait.unwrap_or(GaitName::Custom);

    let urdf = urdf::read(&urdf_path)?;
    urdf::check(&urdf_path, &urdf, &base_link)?;
    let joints_by_name: HashMap<&str, &urdf_rs::Joint> =
        urdf.joints.iter().map(|j| (j.name.as_str(), j)).collect();
    let links: HashSet<&str> = urdf.links.iter().map(|l| l.name.as_str()).collect();

    positive(
        path,
        "servo.stiffness_nm_per_rad",
        servo.stiffness_nm_per_rad,
    )?;
    if !(servo.damping_nm_s_per_rad.is_finite() && servo.damping_nm_s_per_rad >= 0.0) {
        return Err(ModelError::invalid(
            path,
            "servo.damping_nm_s_per_rad",
            format!("{} must be finite and >= 0", servo.damping_nm_s_per_rad),
        ));
    }
    if let Some(a) = servo.armature_kg_m2
        && !(a.is_finite() && a >= 0.0)
    {
        return Err(ModelError::invalid(
            path,
            "servo.armature_kg_m2",
            format!("{a} must be finite and >= 0"),
        ));
    }
    for (field, v) in [
        ("servo.torque_limit_nm", servo.torque_limit_nm),
        ("servo.no_load_speed_rad_s", servo.no_load_speed_rad_s),
        ("servo.speed_limit_rad_s", servo.speed_limit_rad_s),
    ] {
        if let Some(v) = v {
            positive(path, field, v)?;
        }
    }

    let overrides = file.joint_limits_rad.unwrap_or_default();
    let mut used_overrides = HashSet::new();
    let positions_present: Vec<LegPosition> = {
        let mut p: Vec<LegPosition> = legs_cfg.iter().map(|l| l.position).collect();
        p.sort();
        p.dedup();
        p
    };

    let mut legs = Vec::new();
    let mut foot_links = Vec::new();
    let mut actuators = Vec::new();
    let mut leg_names = HashSet::new();
    let mut joint_names = HashSet::new();
    for (i, lc) in legs_cfg.iter().enumerate() {
        let at = |f: &str| format!("legs[{i}] ({}).{f}", lc.name);
        if !leg_names.insert(lc.name.as_str()) {
            return Err(ModelError::Duplicate {
                path: path.to_path_buf(),
                field: at("name"),
                name: lc.name.clone(),
            });
        }
        if lc.joints.len() != joint_roles.len() {
            return Err(ModelError::invalid(
                path,
                at("joints"),
                format!(
                    "has {} joints, joint_roles has {}",
                    lc.joints.len(),
                    joint_roles.len()
                ),
            ));
        }
        if lc.initial_rad.len() != lc.joints.len() {
            return Err(ModelError::invalid(
                path,
                at("initial_rad"),
                format!(
                    "has {} angles, the leg has {} joints",
                    lc.initial_rad.len(),
                    lc.joints.len()
                ),
            ));
        }
        if !links.contains(lc.foot_link.as_str()) {
            return Err(ModelError::NotInUrdf {
                path: path.to_path_buf(),
                field: at("foot_link"),
                kind: "link",
                name: lc.foot_link.clone(),
                urdf: urdf_path.clone(),
            });
        }
        let mut joints = Vec::new();
        for (k, jname) in lc.joints.iter().enumerate() {
            let field = format!("{}[{k}]", at("joints"));
            if !joint_names.insert(jname.as_str()) {
                return Err(ModelError::Duplicate {
                    path: path.to_path_buf(),
                    field,
                    name: jname.clone(),
                });
            }
            let Some(uj) = joints_by_name.get(jname.as_str()) else {
                return Err(ModelError::NotInUrdf {
                    path: path.to_path_buf(),
                    field,
                    kind: "joint",
                    name: jname.clone(),
                    urdf: urdf_path.clone(),
                });
            };
            let (mut lower, mut upper) = match uj.joint_type {
                urdf_rs::JointType::Revolute => (uj.limit.lower, uj.limit.upper),
                urdf_rs::JointType::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
                ref other => {
                    return Err(ModelError::invalid(
                        path,
                        field,
                        format!(
                            "joint `{jname}` is {other:?}; a leg joint must be revolute or continuous"
                        ),
                    ));
                }
            };
            if let Some(&[lo, hi]) = overrides.get(jname.as_str()) {
                used_overrides.insert(jname.as_str());
                let ofield = format!("joint_limits_rad.{jname}");
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(ModelError::invalid(
                        path,
                        ofield,
                        format!("[{lo}, {hi}] is not a finite range"),
                    ));
                }
                if lo < lower || hi > upper {
                    return Err(ModelError::invalid(
                        path,
                        ofield,
                        format!(
                            "[{lo}, {hi}] is wider than the URDF's [{lower}, {upper}]; overrides may only tighten"
                        ),
                    ));
                }
                (lower, upper) = (lo, hi);
            }
            if !(lower.is_finite() && upper.is_finite()) {
                return Err(ModelError::invalid(
                    path,
                    format!("joint_limits_rad.{jname}"),
                    "a continuous joint needs limits here",
                ));
            }
            let initial = lc.initial_rad[k];
            if !(initial.is_finite() && (lower..=upper).contains(&initial)) {
                return Err(ModelError::invalid(
                    path,
                    format!("{}[{k}]", at("initial_rad")),
                    format!("{initial} rad for {jname} is outside [{lower}, {upper}]"),
                ));
            }
            joints.push(JointSpec {
                name: jname.clone(),
                lower_rad: lower,
                upper_rad: upper,
                initial_rad: initial,
            });
            actuators.push(actuator(path, &servo, uj)?);
        }
        let phase_offset = match (lc.phase_offset, gait) {
            (Some(p), _) => p,
            (None, GaitName::Tripod) | (None, GaitName::Trot) => {
                let g = if gait == GaitName::Tripod {
                    Gait::Tripod
                } else {
                    Gait::Trot
                };
                let idx = positions_present
                    .iter()
                    .position(|p| *p == lc.position)
                    .unwrap_or(0);
                g.phase_offset(lc.side, idx)
            }
            (None, GaitName::Custom) => {
                return Err(ModelError::invalid(
                    path,
                    at("phase_offset"),
                    "missing: give `gait: tripod|trot` or a phase_offset per leg",
                ));
            }
        };
        legs.push(LegSpec {
            name: lc.name.clone(),
            side: lc.side,
            position: lc.position,
            joints,
            phase_offset,
            broken_pose_rad: None,
        });
        foot_links.push(lc.foot_link.clone());
    }
    if let Some(unused) = overrides
        .keys()
        .find(|k| !used_overrides.contains(k.as_str()))
    {
        return Err(ModelError::invalid(
            path,
            format!("joint_limits_rad.{unused}"),
            "not a joint of any leg",
        ));
    }
    let mut spec = RobotSpec {
        name,
        joint_roles,
        left_mirror_signs,
        legs,
    };
    apply_broken_legs(path, &mut spec, &file.broken_legs.unwrap_or_default())?;
    spec.validate().map_err(|source| ModelError::Spec {
        path: path.to_path_buf(),
        source,
    })?;
    let mass_kg = match file.mass_kg {
        Some(m) => positive(path, "mass_kg", m)?,
        None => urdf.links.iter().map(|l| l.inertial.mass.value).sum(),
    };
    for (field, value) in [
        ("physics_substeps", file.physics_substeps),
        ("physics_pgs_iterations", file.physics_pgs_iterations),
    ] {
        if let Some(n) = value
            && !(1..=64).contains(&n)
        {
            return Err(ModelError::invalid(
                path,
                field,
                format!("{n} must be in 1..=64"),
            ));
        }
    }
    Ok(RobotModel {
        physics_substeps: file.physics_substeps,
        physics_pgs_iterations: file.physics_pgs_iterations,
        spec,
        config_path: path.to_path_buf(),
        urdf_path,
        urdf,
        base_link,
        foot_links,
        actuators,
        collision_max_dist_m,
        mass_kg,
    })
}

fn actuator(
    path: &Path,
    servo: &ServoConfig,
    joint: &urdf_rs::Joint,
) -> Result<JointActuator, ModelError> {
    let pick = |yaml: Option<f64>, urdf: f64, field: &str| -> Result<f64, ModelError> {
        let urdf = (urdf.is_finite() && urdf > 0.0).then_some(urdf);
        match (yaml, urdf) {
            (Some(a), Some(b)) => Ok(a.min(b)),
            (Some(a), None) | (None, Some(a)) => Ok(a),
            (None, None) => Err(ModelError::invalid(
                path,
                field,
                format!(
                    "not given, and joint `{}` has no URDF limit for it",
                    joint.name
                ),
            )),
        }
    };
    let torque = pick(
        servo.torque_limit_nm,
        joint.limit.effort,
        "servo.torque_limit_nm",
    )?;
    let no_load = pick(
        servo.no_load_speed_rad_s,
        joint.limit.velocity,
        "servo.no_load_speed_rad_s",
    )?;
    Ok(JointActuator {
        name: joint.name.clone(),
        torque_limit_nm: torque,
        no_load_speed_rad_s: no_load,
        speed_limit_rad_s: servo.speed_limit_rad_s.unwrap_or(no_load).min(no_load),
        stiffness_nm_per_rad: servo.stiffness_nm_per_rad,
        damping_nm_s_per_rad: servo.damping_nm_s_per_rad,
        armature_kg_m2: servo.armature_kg_m2.unwrap_or(0.0),
    })
}

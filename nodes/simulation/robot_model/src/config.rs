//! The robot.yaml format. Every key is optional at parse time so that a file can `extends`
//! another one and override only some keys; after merging, the required ones must be there.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use cpg_rbf::robot::{LegPosition, Side};
use serde::{Deserialize, Serialize};

use crate::error::ModelError;

/// Standard leg phase relations, or none (then every leg gives its own `phase_offset`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GaitName {
    /// Hexapod tripod: {L1, R2, L3} and {R1, L2, R3} half a period apart.
    Tripod,
    /// Quadruped trot: diagonal pairs half a period apart.
    Trot,
    /// Every leg sets `phase_offset`.
    Custom,
}

/// One leg entry of robot.yaml.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegConfig {
    pub name: String,
    pub side: Side,
    pub position: LegPosition,
    /// URDF joint names, in the order of `joint_roles`.
    pub joints: Vec<String>,
    /// The URDF link whose origin is the foot point (contacts, foot velocity).
    pub foot_link: String,
    /// Initial static pose of this leg's joints (rad, URDF angles), in role order.
    pub initial_rad: Vec<f64>,
    /// Phase offset in CPG periods, [0, 1); overrides the gait's.
    #[serde(default)]
    pub phase_offset: Option<f64>,
}

/// The servo model shared by the robot's joints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoConfig {
    /// Position gain, N m/rad.
    pub stiffness_nm_per_rad: f64,
    /// Velocity gain, N m s/rad.
    pub damping_nm_s_per_rad: f64,
    /// Stall torque, N m. Default: each joint's URDF `effort`; if both are given, the smaller.
    #[serde(default)]
    pub torque_limit_nm: Option<f64>,
    /// No-load speed, rad/s (torque falls linearly to 0 at this speed). Default: URDF
    /// `velocity`; if both are given, the smaller.
    #[serde(default)]
    pub no_load_speed_rad_s: Option<f64>,
    /// The joint target moves at most this fast (rad/s). Default: the no-load speed.
    #[serde(default)]
    pub speed_limit_rad_s: Option<f64>,
    /// Reflected rotor inertia at the joint (armature), kg m^2. Default 0.
    #[serde(default)]
    pub armature_kg_m2: Option<f64>,
}

/// robot.yaml as written (before `extends` is followed).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// Another robot.yaml (relative to this file) whose keys this file overrides.
    #[serde(default)]
    pub extends: Option<PathBuf>,
    pub name: Option<String>,
    /// The URDF, relative to the file that names it.
    pub urdf: Option<PathBuf>,
    pub base_link: Option<String>,
    pub joint_roles: Option<Vec<String>>,
    pub left_mirror_signs: Option<Vec<f64>>,
    pub gait: Option<GaitName>,
    pub legs: Option<Vec<LegConfig>>,
    /// Tighter limits than the URDF's, per joint name: [lower, upper] rad.
    pub joint_limits_rad: Option<BTreeMap<String, [f64; 2]>>,
    /// Legs held static at a pose (rad, role order), per leg name.
    pub broken_legs: Option<BTreeMap<String, Vec<f64>>>,
    pub servo: Option<ServoConfig>,
    /// Leg-to-leg distance (m) from which the collision sub-reward vanishes.
    pub collision_max_dist_m: Option<f64>,
    /// Mass used for the cost of transport (kg). Default: the sum of the URDF link masses.
    pub mass_kg: Option<f64>,
    /// Physics steps per 60-Hz control tick this robot needs for an accurate simulation
    /// (a hint for simulators, like an MJCF file's timestep). Default: none given.
    pub physics_substeps: Option<usize>,
    /// Projected Gauss-Seidel sweeps per solver iteration this robot needs (contacts, friction
    /// and servos solved together; a hint like `physics_substeps`). Default: none given.
    pub physics_pgs_iterations: Option<usize>,
}

impl RobotFile {
    /// Parses one file (no `extends`); the URDF path is made relative to the file's folder.
    pub fn parse(path: &Path, text: &str) -> Result<RobotFile, ModelError> {
        let mut file: RobotFile = serde_yaml::from_str(text).map_err(|e| {
            let loc = e.location();
            ModelError::Yaml {
                path: path.to_path_buf(),
                line: loc.as_ref().map(|l| l.line()),
                column: loc.as_ref().map(|l| l.column()),
                message: e.to_string(),
            }
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        if let Some(u) = &file.urdf {
            file.urdf = Some(dir.join(u));
        }
        if let Some(e) = &file.extends {
            file.extends = Some(dir.join(e));
        }
        Ok(file)
    }

    /// Reads `path` and, recursively, what it extends; keys of `path` win.
    pub fn read(path: &Path) -> Result<RobotFile, ModelError> {
        Self::read_depth(path, 0)
    }

    fn read_depth(path: &Path, depth: usize) -> Result<RobotFile, ModelError> {
        const MAX_DEPTH: usize = 8;
        if depth > MAX_DEPTH {
            return Err(ModelError::Extends {
                path: path.to_path_buf(),
                reason: format!("more than {MAX_DEPTH} levels (a loop?)"),
            });
        }
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let file = Self::parse(path, &text)?;
        match &file.extends {
            None => Ok(file),
            Some(parent) => {
                let base = Self::read_depth(parent, depth + 1)?;
                Ok(file.over(base))
            }
        }
    }

    /// `self`'s keys over `base`'s.
    fn over(self, base: RobotFile) -> RobotFile {
        RobotFile {
            extends: None,
            name: self.name.or(base.name),
            urdf: self.urdf.or(base.urdf),
            base_link: self.base_link.or(base.base_link),
            joint_roles: self.joint_roles.or(base.joint_roles),
            left_mirror_signs: self.left_mirror_signs.or(base.left_mirror_signs),
            gait: self.gait.or(base.gait),
            legs: self.legs.or(base.legs),
            joint_limits_rad: self.joint_limits_rad.or(base.joint_limits_rad),
            broken_legs: self.broken_legs.or(base.broken_legs),
            servo: self.servo.or(base.servo),
            collision_max_dist_m: self.collision_max_dist_m.or(base.collision_max_dist_m),
            mass_kg: self.mass_kg.or(base.mass_kg),
            physics_substeps: self.physics_substeps.or(base.physics_substeps),
            physics_pgs_iterations: self.physics_pgs_iterations.or(base.physics_pgs_iterations),
        }
    }
}

//! Controller encodings (paper section IV) and the layout of a policy's parameters.
//!
//! * indirect: one set of joint trajectories shared by all legs (one group, "all");
//! * semi-indirect: one set per contralateral leg pair (groups "front", "middle", "hind");
//! * direct: one set per leg (groups named after the legs).
//!
//! Parameters are stored group-major, then joint role, then per-joint parameters (H kernel
//! weights for the CPG-RBF network; gain and offset for the CPG-only baseline).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::CoreError;
use crate::robot::{LegPosition, RobotSpec};

/// How legs share trajectories.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Encoding {
    Indirect,
    SemiIndirect,
    Direct,
}

impl Encoding {
    pub const ALL: [Encoding; 3] = [Encoding::Indirect, Encoding::SemiIndirect, Encoding::Direct];

    pub fn as_str(self) -> &'static str {
        match self {
            Encoding::Indirect => "indirect",
            Encoding::SemiIndirect => "semi_indirect",
            Encoding::Direct => "direct",
        }
    }

    /// How many legs' worth of trajectories it learns, for ordering conversions.
    fn rank(self) -> u8 {
        match self {
            Encoding::Indirect => 0,
            Encoding::SemiIndirect => 1,
            Encoding::Direct => 2,
        }
    }
}

impl fmt::Display for Encoding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Encoding {
    type Err = CoreError;
    fn from_str(s: &str) -> Result<Self, CoreError> {
        Encoding::ALL
            .into_iter()
            .find(|e| e.as_str() == s)
            .ok_or_else(|| CoreError::InvalidSetting {
                field: "encoding".into(),
                reason: format!(
                    "unknown encoding {s:?}: expected indirect, semi_indirect or direct"
                ),
            })
    }
}

/// What the motor neurons are driven by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// CPG -> RBF kernels -> weighted sum per joint (the paper's network).
    CpgRbf,
    /// The baseline of experiment VI-B-1: a fixed wave shape, learned gain and offset per
    /// joint. The first joint role follows o0, the others o1 (a quarter period ahead), so
    /// that swing and lift are in quadrature as a walking gait needs.
    CpgOnly,
}

impl ControllerKind {
    pub const ALL: [ControllerKind; 2] = [ControllerKind::CpgRbf, ControllerKind::CpgOnly];

    pub fn as_str(self) -> &'static str {
        match self {
            ControllerKind::CpgRbf => "cpg_rbf",
            ControllerKind::CpgOnly => "cpg_only",
        }
    }
}

impl fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for ControllerKind {
    type Err = CoreError;
    fn from_str(s: &str) -> Result<Self, CoreError> {
        ControllerKind::ALL
            .into_iter()
            .find(|c| c.as_str() == s)
            .ok_or_else(|| CoreError::InvalidSetting {
                field: "controller".into(),
                reason: format!("unknown controller {s:?}: expected cpg_rbf or cpg_only"),
            })
    }
}

/// Where each parameter of a policy lives, for one robot, encoding and controller.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WeightLayout {
    pub encoding: Encoding,
    /// Group names in parameter order.
    pub groups: Vec<String>,
    /// Joint role names (same for every group).
    pub roles: Vec<String>,
    /// Parameters per joint: H for CPG-RBF, 2 for CPG-only.
    pub per_joint: usize,
    /// For each leg of the robot, its group index.
    pub leg_group: Vec<usize>,
}

impl WeightLayout {
    pub fn new(spec: &RobotSpec, encoding: Encoding, per_joint: usize) -> WeightLayout {
        let (groups, leg_group): (Vec<String>, Vec<usize>) = match encoding {
            Encoding::Indirect => (vec!["all".to_string()], vec![0; spec.legs.len()]),
            Encoding::SemiIndirect => {
                let mut positions: Vec<LegPosition> =
                    spec.legs.iter().map(|l| l.position).collect();
                positions.sort();
                positions.dedup();
                let leg_group = spec
                    .legs
                    .iter()
                    .map(|l| positions.iter().position(|p| *p == l.position).unwrap_or(0))
                    .collect();
                (
                    positions.iter().map(|p| p.as_str().to_string()).collect(),
                    leg_group,
                )
            }
            Encoding::Direct => (
                spec.legs.iter().map(|l| l.name.clone()).collect(),
                (0..spec.legs.len()).collect(),
            ),
        };
        WeightLayout {
            encoding,
            groups,
            roles: spec.joint_roles.clone(),
            per_joint,
            leg_group,
        }
    }

    /// Total number of parameters.
    pub fn len(&self) -> usize {
        self.groups.len() * self.roles.len() * self.per_joint
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Index of the first parameter of (group, role).
    pub fn offset(&self, group: usize, role: usize) -> usize {
        (group * self.roles.len() + role) * self.per_joint
    }

    /// Parameters for converting a policy of layout `self` to `target` by copying each
    /// group's trajectories to the finer groups it contains. Only towards finer encodings
    /// (indirect -> semi-indirect -> direct) is this well defined.
    pub fn convert(
        &self,
        spec: &RobotSpec,
        params: &[f64],
        target: &WeightLayout,
    ) -> Result<Vec<f64>, CoreError> {
        if target.encoding.rank() < self.encoding.rank() {
            return Err(CoreError::InvalidSetting {
                field: "encoding".into(),
                reason: format!(
                    "cannot convert {} to {}: trajectories can only be copied to finer encodings \
                     (indirect -> semi_indirect -> direct)",
                    self.encoding, target.encoding
                ),
            });
        }
        if target.roles != self.roles || target.per_joint != self.per_joint {
            return Err(CoreError::InvalidSetting {
                field: "weights".into(),
                reason: "source and target differ in joint roles or parameters per joint".into(),
            });
        }
        let mut out = vec![0.0; target.len()];
        for (target_group, _) in target.groups.iter().enumerate() {
            // Any leg of the target group tells which source group it came from.
            let leg = target
                .leg_group
                .iter()
                .position(|&g| g == target_group)
                .expect("every group has a leg");
            let source_group = self.leg_group[leg];
            debug_assert!(leg < spec.legs.len());
            let n = self.roles.len() * self.per_joint;
            let (s, t) = (self.offset(source_group, 0), target.offset(target_group, 0));
            out[t..t + n].copy_from_slice(&params[s..s + n]);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::tests::{hexapod, quadruped};

    #[test]
    fn parameter_counts_are_the_papers() {
        let h = 20;
        let counts = |spec: &RobotSpec| Encoding::ALL.map(|e| WeightLayout::new(spec, e, h).len());
        assert_eq!(counts(&hexapod()), [60, 180, 360]);
        assert_eq!(counts(&quadruped()), [60, 120, 240]);
    }

    #[test]
    fn semi_indirect_groups_are_contralateral_pairs() {
        let spec = hexapod();
        let layout = WeightLayout::new(&spec, Encoding::SemiIndirect, 20);
        assert_eq!(layout.groups, ["front", "middle", "hind"]);
        let pairs: Vec<(&str, usize)> = spec
            .legs
            .iter()
            .zip(&layout.leg_group)
            .map(|(l, &g)| (l.name.as_str(), g))
            .collect();
        assert_eq!(
            pairs,
            [
                ("L1", 0),
                ("L2", 1),
                ("L3", 2),
                ("R1", 0),
                ("R2", 1),
                ("R3", 2)
            ]
        );
    }

    #[test]
    fn conversion_copies_to_finer_encodings_only() {
        let spec = hexapod();
        let ind = WeightLayout::new(&spec, Encoding::Indirect, 2);
        let semi = WeightLayout::new(&spec, Encoding::SemiIndirect, 2);
        let direct = WeightLayout::new(&spec, Encoding::Direct, 2);
        let p: Vec<f64> = (0..ind.len()).map(|i| i as f64).collect();
        let s = ind.convert(&spec, &p, &semi).unwrap();
        assert_eq!(s, [p.clone(), p.clone(), p.clone()].concat());
        let d = semi.convert(&spec, &s, &direct).unwrap();
        assert_eq!(d.len(), 36);
        assert_eq!(ind.convert(&spec, &p, &direct).unwrap(), d);
        let err = direct.convert(&spec, &d, &ind).unwrap_err().to_string();
        assert!(err.contains("cannot convert direct to indirect"), "{err}");
    }

    #[test]
    fn unknown_names_are_rejected() {
        assert!("semi_indirect".parse::<Encoding>().is_ok());
        let err = "semi-indirect".parse::<Encoding>().unwrap_err().to_string();
        assert!(err.contains("unknown encoding \"semi-indirect\""), "{err}");
        assert!("cpg".parse::<ControllerKind>().is_err());
    }
}

//! Target producers: the core's CPG-RBF network (or CPG-only baseline) running a policy,
//! and each robot's open-loop reference gait, a CPG-only policy with hand-set gains stored
//! in the robot folder as `reference_gait.yaml`.

use std::path::{Path, PathBuf};

use cpg_rbf::network::LocomotionNetwork;
use cpg_rbf::policy::Policy;
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use robot_model::RobotModel;

use crate::episode::Controller;
use crate::error::SimError;
use crate::sim::Sensors;

/// The file name of a robot's reference gait in its folder.
pub const REFERENCE_GAIT_FILE: &str = "reference_gait.yaml";

/// How the CPG is pre-run before an episode so that it is on its limit cycle at a random
/// phase: `base + uniform(1..=spread)` updates, drawn from the episode seed (authors: 300
/// and 300). `spread = 0` gives exactly `base` updates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Prerun {
    pub base: usize,
    pub spread: usize,
}

impl Prerun {
    /// Most CPG updates `base` and `spread` may each ask for (a request or a file gives
    /// them: a bound keeps one episode from pre-running for hours). The shipped settings use
    /// 300 + up to 300, a few CPG periods.
    pub const MAX_UPDATES: usize = 100_000;

    /// `base` and `spread` within [`Self::MAX_UPDATES`].
    pub fn validate(&self) -> Result<(), SimError> {
        for (field, v) in [("base", self.base), ("spread", self.spread)] {
            if v > Self::MAX_UPDATES {
                return Err(SimError::InvalidSetting {
                    field: format!("prerun.{field}"),
                    reason: format!("{v} CPG updates, more than the limit {}", Self::MAX_UPDATES),
                });
            }
        }
        Ok(())
    }
}

impl Default for Prerun {
    fn default() -> Self {
        Prerun {
            base: 300,
            spread: 300,
        }
    }
}

/// A [`LocomotionNetwork`] as a [`Controller`]: reset rebuilds it and pre-runs the CPG.
#[derive(Debug, Clone)]
pub struct NetworkController {
    template: LocomotionNetwork,
    net: LocomotionNetwork,
    prerun: Prerun,
}

impl NetworkController {
    pub fn new(
        model: &RobotModel,
        policy: &Policy,
        prerun: Prerun,
    ) -> Result<NetworkController, SimError> {
        prerun.validate()?;
        let net =
            LocomotionNetwork::new(&model.spec, policy).map_err(|e| SimError::InvalidSetting {
                field: "policy".into(),
                reason: e.to_string(),
            })?;
        Ok(NetworkController {
            template: net.clone(),
            net,
            prerun,
        })
    }

    /// Loads a policy file for this robot.
    pub fn from_file(
        model: &RobotModel,
        path: &Path,
        prerun: Prerun,
    ) -> Result<NetworkController, SimError> {
        let policy = Policy::load_for(path, &model.spec).map_err(|e| SimError::InvalidSetting {
            field: "policy".into(),
            reason: e.to_string(),
        })?;
        Self::new(model, &policy, prerun)
    }

    pub fn network(&self) -> &LocomotionNetwork {
        &self.net
    }
}

impl Controller for NetworkController {
    fn reset(&mut self, seed: u64) {
        self.net.clone_from(&self.template);
        let extra = if self.prerun.spread == 0 {
            0
        } else {
            ChaCha8Rng::seed_from_u64(seed).random_range(1..=self.prerun.spread)
        };
        self.net.prerun(self.prerun.base + extra);
    }

    fn targets(&mut self, _sensors: &Sensors, targets_rad: &mut [f64]) {
        self.net.step(targets_rad);
    }

    fn reach(&self) -> Option<&[cpg_rbf::JointReach]> {
        Some(self.net.reach())
    }

    fn period_s(&self) -> Option<f64> {
        Some(1.0 / self.net.frequency_hz())
    }
}

/// Path of a robot's reference gait (`<robot folder>/reference_gait.yaml`).
pub fn reference_gait_path(model: &RobotModel) -> PathBuf {
    model
        .config_path
        .parent()
        .unwrap_or(Path::new("."))
        .join(REFERENCE_GAIT_FILE)
}

/// The robot's open-loop reference gait: its CPG-only policy, pre-run a fixed 300 updates
/// (so that every seed gives the same episode).
pub fn reference_gait(model: &RobotModel) -> Result<NetworkController, SimError> {
    NetworkController::from_file(
        model,
        &reference_gait_path(model),
        Prerun {
            base: 300,
            spread: 0,
        },
    )
}

/// Open-loop replay of recorded targets (one row per tick, joint order); holds the last
/// row when it runs out. Used to drive another simulator with exactly the same targets.
#[derive(Debug, Clone)]
pub struct Replay {
    pub rows: Vec<Vec<f64>>,
    next: usize,
}

impl Replay {
    pub fn new(rows: Vec<Vec<f64>>) -> Replay {
        Replay { rows, next: 0 }
    }
}

impl Controller for Replay {
    fn reset(&mut self, _seed: u64) {
        self.next = 0;
    }

    fn targets(&mut self, _sensors: &Sensors, targets_rad: &mut [f64]) {
        if let Some(row) = self.rows.get(self.next).or(self.rows.last())
            && row.len() == targets_rad.len()
        {
            targets_rad.copy_from_slice(row);
        }
        self.next += 1;
    }
}

/// The trajectory of one joint role over a CPG period, as a function of the CPG phase
/// `psi` (rad, [`cpg_rbf::cpg::output_phase_rad`]): `amplitude cos(psi - phase)`, or only its
/// positive half (`lift_only`, e.g. a femur that lifts during swing and rests in stance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoleWave {
    pub amplitude_rad: f64,
    pub phase_rad: f64,
    pub lift_only: bool,
}

impl RoleWave {
    pub fn at(&self, psi_rad: f64) -> f64 {
        let c = (psi_rad - self.phase_rad).cos();
        self.amplitude_rad * if self.lift_only { c.max(0.0) } else { c }
    }
}

/// A CPG-RBF policy (indirect encoding) whose kernel weights reproduce `waves` (one per joint
/// role): ridge least squares of the RBF layer's response over one period of the core's own
/// limit cycle. This is how the reference gaits are "made from the CPG with hand-set weights".
pub fn fit_policy(
    model: &RobotModel,
    network: cpg_rbf::cpg::NetworkSettings,
    waves: &[RoleWave],
) -> Result<Policy, SimError> {
    use cpg_rbf::encoding::{ControllerKind as Kind, Encoding};
    let spec = &model.spec;
    if waves.len() != spec.joint_roles.len() {
        return Err(SimError::InvalidSetting {
            field: "waves".into(),
            reason: format!(
                "{} waves for {} joint roles",
                waves.len(),
                spec.joint_roles.len()
            ),
        });
    }
    network.validate().map_err(|e| SimError::InvalidSetting {
        field: "network".into(),
        reason: e.to_string(),
    })?;
    let cycle = cpg_rbf::cpg::LimitCycle::measure(network.alpha, network.phi_rad);
    let rbf = cpg_rbf::rbf::RbfLayer::from_cycle(&cycle, network.rbf_kernels, network.rbf_variance);
    let h = rbf.len();
    let samples = 400;
    let mut ata = nalgebra::DMatrix::<f64>::identity(h, h) * 1e-6;
    let mut atb = vec![nalgebra::DVector::<f64>::zeros(h); waves.len()];
    let mut act = vec![0.0; h];
    for s in 0..samples {
        let o = cycle.at(s as f64 * cycle.period_updates / samples as f64);
        rbf.activate(o, &mut act);
        let a = nalgebra::DVector::from_column_slice(&act);
        ata += &a * a.transpose();
        let psi = cpg_rbf::cpg::output_phase_rad(o);
        for (r, w) in waves.iter().enumerate() {
            atb[r] += &a * w.at(psi);
        }
    }
    let chol = ata.cholesky().ok_or_else(|| SimError::InvalidSetting {
        field: "network".into(),
        reason: "the RBF layer's normal equations are singular".into(),
    })?;
    let mut policy = Policy::initial(spec, Kind::CpgRbf, Encoding::Indirect, network);
    let params: Vec<f64> = atb
        .iter()
        .flat_map(|b| chol.solve(b).iter().copied().collect::<Vec<_>>())
        .collect();
    policy
        .set_params(&params)
        .map_err(|e| SimError::InvalidSetting {
            field: "policy".into(),
            reason: e.to_string(),
        })?;
    Ok(policy)
}

//! An experiment: one YAML file under `config/experiments/` naming the robot, controller,
//! encoding, PI^BB settings, episode and reward settings, repeats and the initial policy.

use std::path::{Path, PathBuf};

use cpg_rbf::{ControllerKind, Encoding, NetworkSettings, PiBbSettings, Policy};
use legged_sim::{EpisodeSettings, SimSettings};
use robot_model::RobotModel;
use serde::{Deserialize, Serialize};

use crate::error::TrainError;

/// Where learning starts: `initial_policy: random` or `initial_policy: {file: path}`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "InitialPolicyRepr", into = "InitialPolicyRepr")]
pub enum InitialPolicy {
    /// The paper's start: Gaussian noise with `pibb.initial_variance_factor` times the
    /// exploration variance on a standing policy.
    #[default]
    Random,
    /// Prior knowledge: a policy file (path relative to the experiment file), moved to the
    /// experiment's robot and converted to its encoding where that is well defined.
    File(PathBuf),
}

/// The YAML shapes of [`InitialPolicy`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(untagged)]
enum InitialPolicyRepr {
    Name(String),
    File { file: PathBuf },
}

impl TryFrom<InitialPolicyRepr> for InitialPolicy {
    type Error = String;
    fn try_from(r: InitialPolicyRepr) -> Result<Self, String> {
        match r {
            InitialPolicyRepr::Name(n) if n == "random" => Ok(InitialPolicy::Random),
            InitialPolicyRepr::Name(n) => Err(format!(
                "unknown initial policy {n:?}: expected random or {{file: path}}"
            )),
            InitialPolicyRepr::File { file } => Ok(InitialPolicy::File(file)),
        }
    }
}

impl From<InitialPolicy> for InitialPolicyRepr {
    fn from(p: InitialPolicy) -> Self {
        match p {
            InitialPolicy::Random => InitialPolicyRepr::Name("random".into()),
            InitialPolicy::File(file) => InitialPolicyRepr::File { file },
        }
    }
}

/// How far the CPG is pre-run before an episode: a uniformly drawn number of updates in
/// `[min_updates, max_updates]`, so each rollout starts at a random phase (the authors'
/// 300 + rand(1..300)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Prerun {
    pub min_updates: usize,
    pub max_updates: usize,
}

impl Default for Prerun {
    fn default() -> Self {
        Prerun {
            min_updates: 301,
            max_updates: 600,
        }
    }
}

impl Prerun {
    /// The simulator's form: `base + uniform(1..=spread)` updates.
    pub fn to_sim(&self) -> legged_sim::gait::Prerun {
        legged_sim::gait::Prerun {
            base: self.min_updates.saturating_sub(1),
            spread: self.max_updates + 1 - self.min_updates,
        }
    }
}

fn default_evaluate_every() -> u64 {
    10
}

fn default_history_every() -> u64 {
    10
}

fn default_evaluation_episodes() -> u64 {
    3
}

/// One experiment of the paper (a robot x controller x encoding learning run, repeated).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Name of the experiment; its runs go to `<runs>/<name>/seed_<seed>/`.
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Robot folder name (morf, morf_d, laikago, alpha, or any folder under robots/).
    pub robot: String,
    pub controller: ControllerKind,
    pub encoding: Encoding,
    /// PI^BB iterations per run (paper: 350).
    pub iterations: u64,
    /// Independent runs, seeds `seed`, `seed + 1`, ... (paper: 5).
    pub repeats: u32,
    pub seed: u64,
    #[serde(default)]
    pub initial_policy: InitialPolicy,
    #[serde(default)]
    pub pibb: PiBbSettings,
    #[serde(default)]
    pub network: NetworkSettings,
    /// Episode length, settle time, flip limit and the reward weights.
    #[serde(default)]
    pub episode: EpisodeSettings,
    /// Physics settings; without them, the robot folder's recommended ones
    /// (`SimSettings::for_robot`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sim: Option<SimSettings>,
    /// Train under varied physics: iteration i's rollouts all run under physics setting
    /// i mod 7 of the nominal one (0) and its six variations
    /// ([`SimSettings::physics_variants`]: step halved, contacts x2, friction 0.6 and 1.2,
    /// mass -/+10 %), so that PI^BB compares its rollouts under one physics and the policy
    /// has to walk under all of them. The evaluations of theta stay on the nominal physics.
    /// Off (the paper) unless set.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub physics_variation: bool,
    #[serde(default)]
    pub prerun: Prerun,
    /// Evaluate the noise-free policy theta every this many iterations (0: never): its
    /// return and gait report, and the best policy that gets the "real gait" verdict.
    #[serde(default = "default_evaluate_every")]
    pub evaluate_every: u64,
    /// Episodes (fresh seeds) theta is evaluated on; it passes the verdict only if every
    /// one of them does (an episode holds only 1-2 strides per leg).
    #[serde(default = "default_evaluation_episodes")]
    pub evaluation_episodes: u64,
    /// Keep theta every this many iterations for the Fig. 8 trajectory history.
    #[serde(default = "default_history_every")]
    pub history_every: u64,
}

/// Most PI^BB iterations of a run.
pub const MAX_ITERATIONS: u64 = 100_000;

/// Most repeats of an experiment.
pub const MAX_REPEATS: u32 = 1000;

impl Experiment {
    /// Reads and validates an experiment file; relative paths in it are resolved against
    /// the file's folder.
    pub fn load(path: impl AsRef<Path>) -> Result<Experiment, TrainError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| TrainError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut e: Experiment = serde_yaml::from_str(&text).map_err(|e| TrainError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        if let InitialPolicy::File(p) = &mut e.initial_policy
            && p.is_relative()
        {
            *p = path.parent().unwrap_or(Path::new(".")).join(&*p);
        }
        e.validate().map_err(|err| err.in_file(path))?;
        Ok(e)
    }

    /// Checks every setting (not the robot or the initial policy file: see
    /// [`Experiment::initial_policy`]).
    pub fn validate(&self) -> Result<(), TrainError> {
        let bad = |field: &str, reason: String| TrainError::InvalidSetting {
            field: field.to_string(),
            reason,
        };
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(bad(
                "name",
                format!("{:?} must be non-empty [A-Za-z0-9_-]", self.name),
            ));
        }
        if self.iterations == 0 || self.iterations > MAX_ITERATIONS {
            return Err(bad(
                "iterations",
                format!("{} must be in 1..={MAX_ITERATIONS}", self.iterations),
            ));
        }
        if self.repeats == 0 || self.repeats > MAX_REPEATS {
            return Err(bad(
                "repeats",
                format!("{} must be in 1..={MAX_REPEATS}", self.repeats),
            ));
        }
        if self.seed.checked_add(u64::from(self.repeats) - 1).is_none() {
            return Err(bad(
                "seed",
                format!(
                    "{} with {} repeats: the seeds {}..{}+{} do not fit in 64 bits (they would wrap to seed_0)",
                    self.seed,
                    self.repeats,
                    self.seed,
                    self.seed,
                    self.repeats - 1
                ),
            ));
        }
        if self.evaluation_episodes == 0 || self.evaluation_episodes > 64 {
            return Err(bad(
                "evaluation_episodes",
                format!("{} must be in 1..=64", self.evaluation_episodes),
            ));
        }
        if self.evaluate_every > 100_000 {
            return Err(bad(
                "evaluate_every",
                format!("{} must be at most 100000", self.evaluate_every),
            ));
        }
        if self.prerun.min_updates == 0 || self.prerun.min_updates > self.prerun.max_updates {
            return Err(bad(
                "prerun",
                format!(
                    "min_updates {} must be at least 1 and at most max_updates {}",
                    self.prerun.min_updates, self.prerun.max_updates
                ),
            ));
        }
        // The core's errors already name the field ("pibb.rollouts", "network.alpha").
        let core = |e: cpg_rbf::CoreError| match e {
            cpg_rbf::CoreError::InvalidSetting { field, reason } => {
                TrainError::InvalidSetting { field, reason }
            }
            other => TrainError::Core(other),
        };
        self.pibb.validate().map_err(core)?;
        self.network.validate().map_err(core)?;
        let sim = |e: legged_sim::SimError| match e {
            legged_sim::SimError::InvalidSetting { field, reason } => {
                TrainError::InvalidSetting { field, reason }
            }
            other => TrainError::Sim(other),
        };
        self.episode.validate().map_err(sim)?;
        let physics = self.sim.clone().unwrap_or_default();
        physics.validate().map_err(sim)?;
        if (physics.control_hz - self.network.rate_hz).abs() > 1e-9 {
            return Err(bad(
                "sim.control_hz",
                format!(
                    "{} Hz differs from network.rate_hz {} Hz: the CPG is updated once per control tick",
                    physics.control_hz, self.network.rate_hz
                ),
            ));
        }
        Ok(())
    }

    /// Seed of repeat `r`.
    pub fn repeat_seed(&self, r: u32) -> u64 {
        self.seed + u64::from(r)
    }

    /// The physics settings for `robot`: the experiment's, else the robot's recommended.
    pub fn sim_settings(&self, robot: &RobotModel) -> SimSettings {
        self.sim
            .clone()
            .unwrap_or_else(|| SimSettings::for_robot(robot))
    }

    /// The physics of iteration `iteration`'s rollouts when they differ from
    /// [`Experiment::sim_settings`] (see [`Experiment::physics_variation`]).
    pub fn rollout_physics(&self, robot: &RobotModel, iteration: u64) -> Option<SimSettings> {
        if !self.physics_variation {
            return None;
        }
        let variants = self.sim_settings(robot).physics_variants();
        let v = (iteration % (variants.len() as u64 + 1)) as usize;
        v.checked_sub(1).map(|v| variants[v].1.clone())
    }

    /// The settings a rollout of this experiment runs with (for a remote episode server).
    pub fn rollout_settings(&self, robot: &RobotModel) -> legged_sim::RolloutSettings {
        legged_sim::RolloutSettings {
            episode: self.episode.clone(),
            sim: Some(self.sim_settings(robot)),
            prerun: self.prerun.to_sim(),
        }
    }

    pub fn load_robot(&self) -> Result<RobotModel, TrainError> {
        Ok(RobotModel::load_by_name(&self.robot)?)
    }

    /// The policy learning starts from for repeat seed `seed`.
    pub fn initial_policy(&self, robot: &RobotModel, seed: u64) -> Result<Policy, TrainError> {
        let spec = &robot.spec;
        match &self.initial_policy {
            InitialPolicy::Random => Ok(Policy::random(
                spec,
                self.controller,
                self.encoding,
                self.network,
                self.pibb.initial_variance(),
                cpg_rbf::pibb::derive_seed(seed, &[0x1417]),
            )),
            InitialPolicy::File(path) => {
                let prior = Policy::load(path)?;
                if prior.controller != self.controller {
                    return Err(TrainError::InvalidSetting {
                        field: "initial_policy".into(),
                        reason: format!(
                            "{} is a {} policy, the experiment trains {}",
                            path.display(),
                            prior.controller,
                            self.controller
                        ),
                    });
                }
                let moved = prior.for_robot(spec).map_err(|e| e.in_file(path))?;
                let mut p = moved
                    .to_encoding(spec, self.encoding)
                    .map_err(|e| e.in_file(path))?;
                p.network = self.network;
                p.validate().map_err(|e| e.in_file(path))?;
                Ok(p)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    const MINIMAL: &str = "name: t\nrobot: morf\ncontroller: cpg_rbf\nencoding: indirect\niterations: 3\nrepeats: 1\nseed: 4\n";

    #[test]
    fn minimal_file_takes_the_papers_defaults() {
        let dir = tempfile::tempdir().unwrap();
        let e = Experiment::load(write(dir.path(), "e.yaml", MINIMAL)).unwrap();
        assert_eq!(e.pibb, PiBbSettings::default());
        assert_eq!(e.episode.duration_s, 5.0);
        assert_eq!(e.initial_policy, InitialPolicy::Random);
    }

    #[test]
    fn physics_variation_cycles_the_nominal_physics_and_its_variations_by_iteration() {
        let dir = tempfile::tempdir().unwrap();
        let off = Experiment::load(write(dir.path(), "off.yaml", MINIMAL)).unwrap();
        let robot = off.load_robot().unwrap();
        assert!((0..20).all(|i| off.rollout_physics(&robot, i).is_none()));
        // Left out when off, so files and run fingerprints from before it are unchanged.
        assert!(
            !serde_yaml::to_string(&off)
                .unwrap()
                .contains("physics_variation")
        );

        let text = format!("{MINIMAL}physics_variation: true\n");
        let on = Experiment::load(write(dir.path(), "on.yaml", &text)).unwrap();
        let variants = on.sim_settings(&robot).physics_variants();
        assert_eq!(variants.len(), 6);
        for i in 0..21u64 {
            let got = on.rollout_physics(&robot, i);
            match i % 7 {
                0 => assert_eq!(got, None, "iteration {i}"),
                v => assert_eq!(
                    got.as_ref(),
                    Some(&variants[v as usize - 1].1),
                    "iteration {i}"
                ),
            }
        }
        assert!(
            serde_yaml::to_string(&on)
                .unwrap()
                .contains("physics_variation: true")
        );
    }

    #[test]
    fn errors_name_the_file_and_field() {
        let dir = tempfile::tempdir().unwrap();
        let cases = [
            (format!("{MINIMAL}colour: red\n"), "unknown field `colour`"),
            (
                MINIMAL.replace("encoding: indirect", "encoding: both"),
                "unknown variant `both`",
            ),
            (
                MINIMAL.replace("iterations: 3", "iterations: 0"),
                "iterations",
            ),
            (format!("{MINIMAL}pibb: {{rollouts: 1}}\n"), "pibb.rollouts"),
            (
                format!("{MINIMAL}episode: {{duration_s: -1}}\n"),
                "episode.duration_s",
            ),
            (
                format!("{MINIMAL}sim: {{control_hz: 50}}\n"),
                "sim.control_hz",
            ),
            (MINIMAL.replace("seed: 4\n", ""), "missing field `seed`"),
            // Passed, and failed later naming neither file nor setting.
            (
                format!("{MINIMAL}pibb: {{exploration_variance: 1.0e308}}\n"),
                "pibb.exploration_variance",
            ),
            (
                format!("{MINIMAL}pibb: {{exploration_variance: .nan}}\n"),
                "pibb.exploration_variance",
            ),
            (
                format!("{MINIMAL}pibb: {{initial_variance_factor: 1.0e300}}\n"),
                "pibb.initial_variance_factor",
            ),
            // Silently wrapped to seed_0.
            (
                MINIMAL
                    .replace("seed: 4", "seed: 18446744073709551615")
                    .replace("repeats: 1", "repeats: 2"),
                "do not fit in 64 bits",
            ),
        ];
        for (text, expected) in cases {
            let err = Experiment::load(write(dir.path(), "bad_experiment.yaml", &text))
                .unwrap_err()
                .to_string();
            assert!(err.contains("bad_experiment.yaml"), "no file in: {err}");
            assert!(err.contains(expected), "expected {expected:?} in: {err}");
        }
    }

    #[test]
    fn prior_policy_path_is_relative_to_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let text = format!("{MINIMAL}initial_policy: {{file: ../p.yaml}}\n");
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        let e = Experiment::load(write(&dir.path().join("sub"), "e.yaml", &text)).unwrap();
        assert_eq!(
            e.initial_policy,
            InitialPolicy::File(dir.path().join("sub").join("../p.yaml"))
        );
    }
}

//! `cpg-rbf sim2sim`: is a policy a real gait, and the same one in a second engine?
//!
//! Every policy runs `seeds` 5-s episodes in rapier (the training simulation) and, with
//! the same open-loop joint targets, in MuJoCo on the same URDF, servo model and declared
//! physics (legged_sim::mujoco); both are scored by the same reward and gait report. With
//! `--robustness` each also runs in rapier with the physics changed
//! (`SimSettings::physics_variants`: physics step halved, contact stiffness x2, friction
//! 0.6 and 1.2, every link's mass -10 % and +10 %).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use cpg_rbf::gait::GaitReport;
use legged_sim::gait::{NetworkController, Prerun};
use legged_sim::mujoco;
use legged_sim::{EpisodeSettings, RobotModel, SimSettings, run_parallel};
use serde::Serialize;

/// One policy in one engine (or physics variant), over the seeds.
#[derive(Debug, Clone, Serialize)]
pub struct EngineResult {
    pub distances_m: Vec<f64>,
    pub returns: Vec<f64>,
    pub real_gait: Vec<bool>,
    pub gaits: Vec<GaitReport>,
}

impl EngineResult {
    fn new(items: impl Iterator<Item = (f64, f64, GaitReport)>) -> EngineResult {
        let mut r = EngineResult {
            distances_m: Vec::new(),
            returns: Vec::new(),
            real_gait: Vec::new(),
            gaits: Vec::new(),
        };
        for (d, ret, g) in items {
            r.distances_m.push(d);
            r.returns.push(ret);
            r.real_gait.push(g.real_gait);
            r.gaits.push(g);
        }
        r
    }

    pub fn mean_distance_m(&self) -> f64 {
        self.distances_m.iter().sum::<f64>() / self.distances_m.len().max(1) as f64
    }

    pub fn passed(&self) -> usize {
        self.real_gait.iter().filter(|&&g| g).count()
    }

    /// The failures of the verdict, most frequent first (criterion name: count).
    pub fn failure_counts(&self) -> Vec<(String, usize)> {
        let mut counts: BTreeMap<String, usize> = BTreeMap::new();
        for g in &self.gaits {
            let mut seen: Vec<String> = g.failures.iter().map(|f| criterion(f)).collect();
            seen.dedup();
            for c in seen {
                *counts.entry(c).or_default() += 1;
            }
        }
        let mut v: Vec<_> = counts.into_iter().collect();
        v.sort_by_key(|e| std::cmp::Reverse(e.1));
        v
    }
}

/// The criterion a failure message is about ("duty factor", "phase offset", ...).
fn criterion(failure: &str) -> String {
    cpg_rbf::gait::criterion_of(failure).map_or_else(|| failure.to_string(), str::to_string)
}

/// A policy in both engines and, optionally, under changed physics in rapier.
#[derive(Debug, Clone, Serialize)]
pub struct PolicyReport {
    pub policy: PathBuf,
    pub robot: String,
    pub rapier: EngineResult,
    pub mujoco: Option<EngineResult>,
    /// (variant name, result) in rapier.
    pub robustness: Vec<(String, EngineResult)>,
}

impl PolicyReport {
    /// MuJoCo's mean distance over rapier's.
    pub fn distance_ratio(&self) -> Option<f64> {
        let m = self.mujoco.as_ref()?;
        let r = self.rapier.mean_distance_m();
        (r.abs() > 1e-9).then(|| m.mean_distance_m() / r)
    }
}

/// One policy's episodes, seeds `0..seeds`, as both engines run them.
struct Episodes<'a> {
    model: &'a RobotModel,
    controller: &'a NetworkController,
    episode: &'a EpisodeSettings,
    seeds: u64,
}

impl Episodes<'_> {
    fn in_rapier(&self, settings: &SimSettings) -> Result<EngineResult> {
        let jobs = (0..self.seeds)
            .map(|s| (self.controller.clone(), s))
            .collect();
        let results = run_parallel(self.model, settings, self.episode, jobs, 0)?;
        Ok(EngineResult::new(results.into_iter().map(|r| {
            (r.score.distance_m, r.score.return_value, r.gait)
        })))
    }

    fn in_mujoco(&self, python: &Path, settings: &SimSettings) -> Result<EngineResult> {
        let seeds: Vec<u64> = (0..self.seeds).collect();
        let results = mujoco::replay_episodes(
            python,
            self.model,
            self.controller,
            settings,
            self.episode,
            &seeds,
        )?;
        Ok(EngineResult::new(results.into_iter().map(
            |(score, gait)| (score.distance_m, score.return_value, gait),
        )))
    }
}

/// Runs every policy; MuJoCo when `python` is given.
pub fn run(
    policies: &[PathBuf],
    seeds: u64,
    robustness: bool,
    python: Option<&Path>,
) -> Result<Vec<PolicyReport>> {
    if !(1..=100).contains(&seeds) {
        bail!("--seeds {seeds} must be in 1..=100");
    }
    let episode = EpisodeSettings::default();
    let mut out = Vec::new();
    for path in policies {
        let policy = cpg_rbf::Policy::load(path)?;
        let model = RobotModel::load_by_name(&policy.robot)
            .with_context(|| format!("{}: robot {}", path.display(), policy.robot))?;
        let controller = NetworkController::new(&model, &policy, Prerun::default())?;
        let settings = SimSettings::for_robot(&model);
        let episodes = Episodes {
            model: &model,
            controller: &controller,
            episode: &episode,
            seeds,
        };
        let rapier_result = episodes.in_rapier(&settings)?;
        let mujoco_result = match python {
            Some(py) => Some(episodes.in_mujoco(py, &settings)?),
            None => None,
        };
        let mut variants_out = Vec::new();
        if robustness {
            for (name, s) in settings.physics_variants() {
                variants_out.push((name.to_string(), episodes.in_rapier(&s)?));
            }
        }
        let report = PolicyReport {
            policy: path.clone(),
            robot: policy.robot.clone(),
            rapier: rapier_result,
            mujoco: mujoco_result,
            robustness: variants_out,
        };
        eprintln!("{}", line(&report));
        out.push(report);
    }
    Ok(out)
}

fn name(p: &Path) -> String {
    p.file_stem()
        .map_or_else(|| p.display().to_string(), |s| s.to_string_lossy().into())
}

/// One table row: distances, their ratio, verdicts; the robustness verdicts.
pub fn line(r: &PolicyReport) -> String {
    let n = r.rapier.distances_m.len();
    let mut s = format!(
        "{:28} {:>8.3} {:>8} {:>6} {:>7} {:>7}",
        name(&r.policy),
        r.rapier.mean_distance_m(),
        r.mujoco
            .as_ref()
            .map_or("-".into(), |m| format!("{:.3}", m.mean_distance_m())),
        r.distance_ratio().map_or("-".into(), |x| format!("{x:.2}")),
        format!("{}/{n}", r.rapier.passed()),
        r.mujoco
            .as_ref()
            .map_or("-".into(), |m| format!("{}/{n}", m.passed())),
    );
    for (_, v) in &r.robustness {
        s.push_str(&format!(" {:>7}", format!("{}/{n}", v.passed())));
    }
    let fails = |e: &EngineResult| {
        e.failure_counts()
            .iter()
            .take(3)
            .map(|(c, k)| format!("{c} {k}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let rf = fails(&r.rapier);
    let mf = r.mujoco.as_ref().map(fails).unwrap_or_default();
    if !rf.is_empty() || !mf.is_empty() {
        s.push_str(&format!("   fails: rapier [{rf}] mujoco [{mf}]"));
    }
    s
}

/// The table header matching [`line`].
pub fn header(robustness: bool) -> String {
    let mut s = format!(
        "{:28} {:>8} {:>8} {:>6} {:>7} {:>7}",
        "policy", "rapier m", "mujoco m", "ratio", "rapier", "mujoco"
    );
    if robustness {
        for (name, _) in SimSettings::default().physics_variants() {
            s.push_str(&format!(" {:>7}", name.replace(" %", "%").replace(' ', "")));
        }
    }
    s
}

//! Which policy of an experiment to ship (`cpg-rbf export-policies`).
//!
//! Every repeat offers two candidates, each already evaluated on fresh final episodes
//! ([`FinalEvaluation`]): its best real-gait policy (the theta with the highest return among
//! those that got the verdict during training) and its last policy. A candidate is a real
//! gait when it got the verdict on at least half of its fresh episodes. A real gait is worth
//! shipping only if it stays one when the physics changes a little (a second engine, the
//! real robot), so each real candidate is also run under every physics variation
//! ([`SimSettings::physics_variants`]), each variation on seeds (start phases) of its own,
//! and, when a Python with MuJoCo is given, its fresh episodes are replayed in MuJoCo,
//! where an episode counts when it keeps the verdict and 0.75 of its rapier distance
//! ([`second_engine_verdicts`]). The shipped policy is the real candidate with the verdict
//! on the largest share of all its episodes (fresh, varied, in MuJoCo), then the largest
//! fresh share, then the highest mean return. With no real candidate it is the last policy
//! with the highest final return.
//!
//! Measured: on the second repeats, Alpha CPG-only's seed-2 policy (return -0.52, real on
//! 4 of 4 fresh episodes) kept its gait on 0 of 5 episodes at friction 0.6 and 1 of 5 in
//! MuJoCo, while seed 1's (return -0.62) kept it on every variation and in MuJoCo; ranking by
//! the fresh episodes alone shipped the first. On the fifth repeats, its seed-3 policy of
//! iteration 210 (return -0.22) was real on all 28 rapier episodes and on 2 of 5 in MuJoCo
//! (a duty factor above 0.85): the rapier episodes alone would have shipped it.

use std::path::{Path, PathBuf};

use cpg_rbf::Policy;
use cpg_rbf::gait::GaitReport;
use legged_sim::SimSettings;
use legged_sim::gait::NetworkController;
use serde::{Deserialize, Serialize};

use crate::error::TrainError;
use crate::experiment::Experiment;
use crate::results::{ExperimentData, RunData};
use crate::rollouts::{EpisodeBackend, EpisodeJob, LocalBackend};
use crate::run::{BEST_GAIT_POLICY, FINAL_EVAL_EPISODES, FinalEvaluation, final_seed};

/// A candidate needs the verdict on at least this share of its fresh episodes.
pub const REAL_SHARE: f64 = 0.5;

/// Real-gait verdicts over a set of episodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Verdicts {
    pub real: usize,
    pub episodes: usize,
}

/// Verdicts of one candidate as kept in its run folder (`<policy stem>.variations.json`
/// under the physics variations, `<policy stem>.mujoco.json` in the second engine), valid
/// for the policy of `iterations` and episodes seeded as `seeds` says (files of the earlier
/// rule, every variation on the fresh episodes' seeds, lack `seeds` and are run again).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
struct Cached {
    iterations: u64,
    seeds: SeedRule,
    verdicts: Verdicts,
}

/// How the kept episodes are seeded and judged (a file of an earlier rule, such as the
/// second engine's verdict-only `fresh_seeds`, does not parse and is run again).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum SeedRule {
    /// Each variation on its own seeds ([`variation_seed`]).
    DistinctPerVariation,
    /// The fresh final episodes' seeds (the second engine replays those episodes), the
    /// verdict and the distance ([`kept_in_second_engine`]).
    FreshSeedsKeepingDistance,
}

/// What a kept verdict file is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kept {
    Variations,
    SecondEngine,
}

impl Kept {
    fn suffix(self) -> &'static str {
        match self {
            Kept::Variations => "variations",
            Kept::SecondEngine => "mujoco",
        }
    }

    fn seeds(self) -> SeedRule {
        match self {
            Kept::Variations => SeedRule::DistinctPerVariation,
            Kept::SecondEngine => SeedRule::FreshSeedsKeepingDistance,
        }
    }
}

/// The seed of episode `k` under physics variation `v` (0-based) of repeat `seed`: the
/// final evaluation's seed sequence continued, so that no two of the fresh and varied
/// episodes share a seed. The seed sets the CPG pre-run and so the phase the episode
/// starts in, and some gaits are real from some start phases only: Alpha indirect's
/// seed-5 policy of iteration 235 was real on 4 of 4 fresh episodes and 24 of 24 varied
/// ones when every variation reused the 4 fresh seeds, but on 1 of 3 other seeds.
pub fn variation_seed(seed: u64, v: u64, k: u64) -> u64 {
    final_seed(seed, FINAL_EVAL_EPISODES * (v + 1) + k)
}

/// A policy one repeat offers for shipping.
#[derive(Debug, Clone)]
pub struct Candidate<'a> {
    pub run: &'a RunData,
    /// Its policy file in the run folder.
    pub file: PathBuf,
    /// Its fresh final episodes.
    pub evaluation: &'a FinalEvaluation,
    /// Its episodes under the physics variations (real candidates only).
    pub variations: Option<Verdicts>,
    /// Its fresh episodes replayed in the second engine, MuJoCo (real candidates only,
    /// when it is used).
    pub second_engine: Option<Verdicts>,
}

impl Candidate<'_> {
    /// Real gait on at least [`REAL_SHARE`] of its fresh episodes.
    pub fn is_real(&self) -> bool {
        self.evaluation.real_gait_fraction >= REAL_SHARE
    }

    /// Where its `kept` verdicts are kept.
    fn cache_path(&self, kept: Kept) -> PathBuf {
        let stem = self.file.file_stem().unwrap_or_default().to_string_lossy();
        self.run.dir.join(format!("{stem}.{}.json", kept.suffix()))
    }

    /// Its `kept` verdicts from the run folder, if they were run for this policy.
    fn cached(&self, kept: Kept) -> Option<Verdicts> {
        let text = std::fs::read_to_string(self.cache_path(kept)).ok()?;
        let c: Cached = serde_json::from_str(&text).ok()?;
        (c.iterations == self.evaluation.iterations && c.seeds == kept.seeds())
            .then_some(c.verdicts)
    }

    /// Keeps `verdicts` in the run folder.
    fn keep(&self, kept: Kept, verdicts: Verdicts) -> Result<(), TrainError> {
        let cached = Cached {
            iterations: self.evaluation.iterations,
            seeds: kept.seeds(),
            verdicts,
        };
        cpg_rbf::policy::write_atomically(
            &self.cache_path(kept),
            serde_json::to_string_pretty(&cached)
                .expect("serialises")
                .as_bytes(),
        )?;
        Ok(())
    }

    /// The share of all its episodes (fresh, varied, in the second engine) with the
    /// verdict.
    pub fn real_share(&self) -> f64 {
        let fresh = self.evaluation.episodes.len() as f64;
        let v = self.variations.unwrap_or_default();
        let m = self.second_engine.unwrap_or_default();
        let total = fresh + (v.episodes + m.episodes) as f64;
        if total == 0.0 {
            return self.evaluation.real_gait_fraction;
        }
        (self.evaluation.real_gait_fraction * fresh + (v.real + m.real) as f64) / total
    }
}

/// Both candidates of every repeat that has them, variations not yet run.
pub fn candidates(e: &ExperimentData) -> Vec<Candidate<'_>> {
    e.runs
        .iter()
        .flat_map(|r| {
            [
                r.best_gait_evaluation
                    .as_ref()
                    .map(|f| (r.dir.join(BEST_GAIT_POLICY), f)),
                r.final_evaluation
                    .as_ref()
                    .map(|f| (r.dir.join("latest_policy.yaml"), f)),
            ]
            .into_iter()
            .flatten()
            .map(move |(file, evaluation)| Candidate {
                run: r,
                file,
                evaluation,
                variations: None,
                second_engine: None,
            })
        })
        .collect()
}

/// The candidate to ship (index into `candidates`) and whether it is a real gait; `None`
/// when there is no candidate. Pure: the variations must already be in the candidates.
pub fn choose(candidates: &[Candidate<'_>]) -> Option<(usize, bool)> {
    let real = candidates
        .iter()
        .enumerate()
        .filter(|(_, c)| c.is_real())
        .max_by(|(_, a), (_, b)| {
            a.real_share()
                .total_cmp(&b.real_share())
                .then(
                    a.evaluation
                        .real_gait_fraction
                        .total_cmp(&b.evaluation.real_gait_fraction),
                )
                .then(
                    a.evaluation
                        .mean_return
                        .total_cmp(&b.evaluation.mean_return),
                )
        });
    if let Some((i, _)) = real {
        return Some((i, true));
    }
    candidates
        .iter()
        .enumerate()
        .filter(|(_, c)| c.file.ends_with("latest_policy.yaml"))
        .max_by(|(_, a), (_, b)| {
            a.evaluation
                .mean_return
                .total_cmp(&b.evaluation.mean_return)
        })
        .map(|(i, _)| (i, false))
}

/// `policy` under every physics variation of experiment `exp`'s own settings, each on
/// [`FINAL_EVAL_EPISODES`] seeds of its own ([`variation_seed`]) of repeat `seed`
/// (deterministic; `threads` 0 = the cores).
pub fn variation_verdicts(
    exp: &Experiment,
    policy: &Policy,
    seed: u64,
    threads: usize,
) -> Result<Verdicts, TrainError> {
    let robot = exp.load_robot()?;
    let base: SimSettings = exp.sim_settings(&robot);
    let jobs: Vec<EpisodeJob> = (0u64..)
        .zip(base.physics_variants())
        .flat_map(|(v, (_, settings))| {
            (0..FINAL_EVAL_EPISODES).map(move |k| EpisodeJob {
                physics: Some(settings.clone()),
                ..EpisodeJob::new(policy.clone(), variation_seed(seed, v, k))
            })
        })
        .collect();
    let mut backend = LocalBackend::new(
        robot,
        base,
        exp.episode.clone(),
        exp.prerun.clone(),
        threads,
    )?;
    let mut out = Verdicts::default();
    for r in backend.run_batch(&jobs)? {
        out.episodes += 1;
        out.real += usize::from(r.gait.is_some_and(|g| g.real_gait));
    }
    Ok(out)
}

/// A second-engine episode keeps the gait when it is a real gait and runs at least this
/// share of the same episode's distance in rapier (issue 10's sim-to-sim target). With the
/// verdict alone, MORF semi-indirect's shipped policy of the pass before the gait term was
/// real on 5 of 5 episodes in MuJoCo but kept 0.73 of its distance.
pub const SECOND_ENGINE_DISTANCE_SHARE: f64 = 0.75;

/// Whether an episode that ran `rapier_distance_m` in rapier keeps its gait in the second
/// engine, where it was judged `gait` and ran `second_distance_m`.
pub fn kept_in_second_engine(
    rapier_distance_m: f64,
    second_distance_m: f64,
    gait: &GaitReport,
) -> bool {
    gait.real_gait && second_distance_m >= SECOND_ENGINE_DISTANCE_SHARE * rapier_distance_m.max(0.0)
}

/// `policy`'s fresh final episodes of repeat `seed` (the same seeds, so the same start
/// phases and joint targets) run in rapier and replayed in MuJoCo through `python`, with
/// experiment `exp`'s own physics, episode and pre-run settings
/// ([`legged_sim::mujoco::replay_episodes`]); an episode counts as real when it keeps the
/// gait ([`kept_in_second_engine`]). `threads` for the rapier episodes (0 = the cores).
pub fn second_engine_verdicts(
    exp: &Experiment,
    policy: &Policy,
    seed: u64,
    python: &Path,
    threads: usize,
) -> Result<Verdicts, TrainError> {
    let robot = exp.load_robot()?;
    let settings: SimSettings = exp.sim_settings(&robot);
    let controller = NetworkController::new(&robot, policy, exp.prerun.to_sim())?;
    let seeds: Vec<u64> = (0..FINAL_EVAL_EPISODES)
        .map(|k| final_seed(seed, k))
        .collect();
    let jobs: Vec<EpisodeJob> = seeds
        .iter()
        .map(|&seed| EpisodeJob::new(policy.clone(), seed))
        .collect();
    let rapier = LocalBackend::new(
        robot.clone(),
        settings.clone(),
        exp.episode.clone(),
        exp.prerun.clone(),
        threads,
    )?
    .run_batch(&jobs)?;
    let results = legged_sim::mujoco::replay_episodes(
        python,
        &robot,
        &controller,
        &settings,
        &exp.episode,
        &seeds,
    )?;
    Ok(Verdicts {
        real: rapier
            .iter()
            .zip(&results)
            .filter(|(r, (s, g))| kept_in_second_engine(r.score.distance_m, s.distance_m, g))
            .count(),
        episodes: results.len(),
    })
}

/// The policy of `e` to ship: its real candidates run under the physics variations and,
/// with `second_engine` (a Python with MuJoCo), replayed in MuJoCo (both kept in their run
/// folders, so a second export or the results table does not run them again), then
/// [`choose`]. Returns the chosen candidate and whether it is a real gait.
pub fn policy_to_ship<'e>(
    e: &'e ExperimentData,
    threads: usize,
    second_engine: Option<&Path>,
) -> Result<Option<(Candidate<'e>, bool)>, TrainError> {
    let mut all = candidates(e);
    for c in all.iter_mut().filter(|c| c.is_real()) {
        c.variations = c.cached(Kept::Variations);
        c.second_engine = second_engine.and_then(|_| c.cached(Kept::SecondEngine));
        let missing_second = second_engine.is_some() && c.second_engine.is_none();
        if c.variations.is_some() && !missing_second {
            continue;
        }
        let policy = Policy::load(&c.file)?;
        if c.variations.is_none() {
            let v = variation_verdicts(&e.experiment, &policy, c.run.seed, threads)?;
            c.keep(Kept::Variations, v)?;
            c.variations = Some(v);
        }
        if let (Some(python), true) = (second_engine, missing_second) {
            let v = second_engine_verdicts(&e.experiment, &policy, c.run.seed, python, threads)?;
            c.keep(Kept::SecondEngine, v)?;
            c.second_engine = Some(v);
        }
    }
    Ok(choose(&all).map(|(i, real)| (all.swap_remove(i), real)))
}

/// What [`policy_to_ship`] chose, from the verdicts kept in the run folders only (no
/// episodes run: for the results table). A real candidate never run under the variations
/// or in the second engine counts the episodes it has (so an export with the second engine
/// off after one with it is read as the one with it).
pub fn shipped_as_exported(e: &ExperimentData) -> Option<(Candidate<'_>, bool)> {
    let mut all = candidates(e);
    for c in all.iter_mut().filter(|c| c.is_real()) {
        c.variations = c.cached(Kept::Variations);
        c.second_engine = c.cached(Kept::SecondEngine);
    }
    choose(&all).map(|(i, real)| (all.swap_remove(i), real))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn evaluation(real_gait_fraction: f64, mean_return: f64) -> FinalEvaluation {
        FinalEvaluation {
            iterations: 1,
            episodes: Vec::new(),
            gaits: Vec::new(),
            mean_return,
            mean_velocity_m_s: 0.0,
            real_gait_fraction,
        }
    }

    fn run(seed: u64, best_gait: Option<FinalEvaluation>, last: FinalEvaluation) -> RunData {
        RunData {
            dir: PathBuf::from(format!("seed_{seed}")),
            seed,
            log: Vec::new(),
            final_evaluation: Some(last),
            best_gait_evaluation: best_gait,
            history: Vec::new(),
        }
    }

    fn experiment(runs: Vec<RunData>) -> ExperimentData {
        let path = cpg_rbf::workspace_root().join("config/experiments/morf_indirect.yaml");
        ExperimentData {
            experiment: Experiment::load(path).unwrap(),
            runs,
        }
    }

    /// (seed, file name, real) of the choice, with `variations[i]` given to candidate i.
    fn shipped(runs: Vec<RunData>, variations: &[Option<Verdicts>]) -> (u64, String, bool) {
        let e = experiment(runs);
        let mut c = candidates(&e);
        for (c, v) in c.iter_mut().zip(variations) {
            c.variations = *v;
        }
        let (i, real) = choose(&c).unwrap();
        (
            c[i].run.seed,
            c[i].file
                .file_name()
                .unwrap()
                .to_string_lossy()
                .into_owned(),
            real,
        )
    }

    #[test]
    fn no_two_fresh_or_varied_episodes_share_a_seed() {
        let variations = SimSettings::default().physics_variants().len() as u64;
        for seed in 1..=5 {
            let mut seeds: Vec<u64> = (0..FINAL_EVAL_EPISODES)
                .map(|k| final_seed(seed, k))
                .collect();
            for v in 0..variations {
                seeds.extend((0..FINAL_EVAL_EPISODES).map(|k| variation_seed(seed, v, k)));
            }
            let n = seeds.len();
            seeds.sort_unstable();
            seeds.dedup();
            assert_eq!(seeds.len(), n, "repeat {seed}");
            assert_eq!(n as u64, FINAL_EVAL_EPISODES * (variations + 1));
        }
    }

    #[test]
    fn verdicts_kept_under_the_earlier_seed_rule_are_not_used() {
        let dir = tempfile::tempdir().unwrap();
        let e = experiment(vec![RunData {
            dir: dir.path().to_path_buf(),
            ..run(1, None, evaluation(1.0, -1.0))
        }]);
        let c = candidates(&e).remove(0);
        let earlier = r#"{"iterations": 1, "verdicts": {"real": 24, "episodes": 24}}"#;
        std::fs::write(c.cache_path(Kept::Variations), earlier).unwrap();
        assert_eq!(c.cached(Kept::Variations), None);
        let now = Cached {
            iterations: 1,
            seeds: SeedRule::DistinctPerVariation,
            verdicts: Verdicts {
                real: 3,
                episodes: 24,
            },
        };
        std::fs::write(
            c.cache_path(Kept::Variations),
            serde_json::to_string(&now).unwrap(),
        )
        .unwrap();
        assert_eq!(c.cached(Kept::Variations), Some(now.verdicts));
        // Kept per kind: the second engine's file is another one, with its own seeds.
        assert_eq!(c.cached(Kept::SecondEngine), None);
        c.keep(Kept::SecondEngine, now.verdicts).unwrap();
        assert_eq!(c.cached(Kept::SecondEngine), Some(now.verdicts));
        assert_eq!(c.cached(Kept::Variations), Some(now.verdicts));
        // Second-engine verdicts of the verdict-only rule are run again.
        let verdict_only =
            r#"{"iterations": 1, "seeds": "fresh_seeds", "verdicts": {"real": 4, "episodes": 4}}"#;
        std::fs::write(c.cache_path(Kept::SecondEngine), verdict_only).unwrap();
        assert_eq!(c.cached(Kept::SecondEngine), None);
    }

    #[test]
    fn a_second_engine_episode_keeps_the_gait_with_the_verdict_and_three_quarters_of_the_distance()
    {
        let mut gait: GaitReport = serde_json::from_str(
            r#"{"body_ground_contact": 0.0, "body_height_min_m": 0.1, "body_height_mean_m": 0.1,
                "roll_p95_rad": 0.0, "pitch_p95_rad": 0.0, "at_limit": 0.0, "rate_limited": 0.0,
                "duty_factors": [], "pair_phases": [], "stance_foot_speed_median_m_s": null,
                "speed_m_s": 0.1, "real_gait": true, "failures": []}"#,
        )
        .unwrap();
        assert!(kept_in_second_engine(0.4, 0.301, &gait));
        assert!(kept_in_second_engine(0.4, 0.5, &gait));
        assert!(!kept_in_second_engine(0.4, 0.29, &gait));
        // Backwards in rapier: the verdict alone.
        assert!(kept_in_second_engine(-0.1, 0.0, &gait));
        gait.real_gait = false;
        assert!(!kept_in_second_engine(0.4, 0.4, &gait));
    }

    #[test]
    fn the_shipped_policy_is_the_candidate_that_kept_the_verdict() {
        // A best-gait theta that lost the verdict on fresh episodes (0 of 4) loses to the
        // same run's last policy that kept it (4 of 4), whatever their returns.
        let runs = vec![run(1, Some(evaluation(0.0, -0.5)), evaluation(1.0, -0.6))];
        assert_eq!(shipped(runs, &[]), (1, "latest_policy.yaml".into(), true));
        // Real on most episodes first, then the return, across repeats.
        let runs = vec![
            run(1, Some(evaluation(0.75, -0.2)), evaluation(0.0, -0.1)),
            run(2, Some(evaluation(1.0, -0.9)), evaluation(0.5, 0.0)),
        ];
        assert_eq!(shipped(runs, &[]), (2, BEST_GAIT_POLICY.into(), true));
        // Under half the episodes: no real gait, the last policy with the best return.
        let runs = vec![
            run(1, Some(evaluation(0.25, -0.2)), evaluation(0.25, -0.3)),
            run(2, None, evaluation(0.0, -0.1)),
        ];
        assert_eq!(shipped(runs, &[]), (2, "latest_policy.yaml".into(), false));
    }

    #[test]
    fn a_gait_that_survives_the_physics_variations_beats_a_higher_return() {
        // Both real on every fresh episode; seed 2 returns more but keeps its gait on 4 of
        // 24 varied episodes, seed 1 on 24 of 24 (Alpha CPG-only's second repeats).
        let runs = vec![
            run(1, None, evaluation(1.0, -0.62)),
            run(2, None, evaluation(1.0, -0.52)),
        ];
        let v = |real| Some(Verdicts { real, episodes: 24 });
        assert_eq!(
            shipped(runs.clone(), &[v(24), v(4)]),
            (1, "latest_policy.yaml".into(), true)
        );
        // Equal under the variations: the return decides.
        assert_eq!(
            shipped(runs, &[v(24), v(24)]),
            (2, "latest_policy.yaml".into(), true)
        );
    }

    #[test]
    fn the_real_share_counts_fresh_and_varied_episodes() {
        let f = evaluation(0.75, 0.0);
        let r = run(1, None, f.clone());
        let mut c = Candidate {
            run: &r,
            file: PathBuf::from("p.yaml"),
            evaluation: &f,
            variations: None,
            second_engine: None,
        };
        // Not run under the variations: the fresh share.
        assert_eq!(c.real_share(), 0.75);
        assert!(c.is_real());
        // No fresh episode kept (an evaluation without scores): the varied share.
        c.variations = Some(Verdicts {
            real: 12,
            episodes: 24,
        });
        assert_eq!(c.real_share(), 0.5);
        // The second engine's episodes count as the others do.
        c.second_engine = Some(Verdicts {
            real: 4,
            episodes: 4,
        });
        assert_eq!(c.real_share(), 16.0 / 28.0);
    }

    #[test]
    fn a_gait_that_fails_in_the_second_engine_loses_to_one_that_keeps_it() {
        // As Alpha CPG-only's seeds 3 and 1: real on all 28 rapier episodes each, the
        // first (higher return) on 2 of 4 in MuJoCo, the second on 4 of 4.
        let runs = vec![
            run(1, None, evaluation(1.0, -0.62)),
            run(3, None, evaluation(1.0, -0.22)),
        ];
        let e = experiment(runs);
        let mut c = candidates(&e);
        let all = Verdicts {
            real: 24,
            episodes: 24,
        };
        for (c, mujoco_real) in c.iter_mut().zip([4, 2]) {
            c.variations = Some(all);
            c.second_engine = Some(Verdicts {
                real: mujoco_real,
                episodes: 4,
            });
        }
        let (i, real) = choose(&c).unwrap();
        assert!(real);
        assert_eq!(c[i].run.seed, 1);
        // Without the second engine the return decides.
        for c in c.iter_mut() {
            c.second_engine = None;
        }
        assert_eq!(c[choose(&c).unwrap().0].run.seed, 3);
    }
}

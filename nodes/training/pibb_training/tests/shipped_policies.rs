//! The policies shipped in config/policies are what the README says they are: each one
//! listed in `REAL_GAITS` is a real gait (the core's verdict, `cpg_rbf::gait`: body
//! carried, level, stepping in its pattern, targets off the limits, speed, steady progress)
//! on at least two of three fresh episodes under its experiment's own rollout settings
//! (seeds that training never used; export-policies ships by the verdict on most
//! episodes); each one listed in `KNOWN_NOT_REAL` is not, on any of them, with the reason
//! measured when it was trained. One of three fits neither list. Every shipped file is in
//! exactly one list, so a retrained policy that changes class fails here until the lists
//! (and the README) say so.

use std::path::PathBuf;

use cpg_rbf::Policy;
use pibb_training::{EpisodeBackend, EpisodeJob, Experiment, LocalBackend};

/// Real gaits in rapier on at least two of the three test episodes.
const REAL_GAITS: &[&str] = &[
    "alpha_cpg_only",
    "alpha_direct",
    "alpha_indirect",
    "alpha_semi_indirect",
    "laikago_cpg_only",
    "laikago_indirect",
    "laikago_semi_indirect",
    "morf_cpg_only",
    "morf_d_direct",
    "morf_d_indirect",
    "morf_d_semi_indirect",
    "morf_d_semi_indirect_prior",
    "morf_indirect",
    "morf_semi_indirect",
];

/// Not a real gait on any test episode: (policy, what fails on them).
const KNOWN_NOT_REAL: &[(&str, &str)] = &[
    (
        "laikago_direct",
        "LF duty factor 0.30, LF/RF phase offset 0.75 periods, backslides over 0.05 m (pass 10)",
    ),
    (
        "morf_d_cpg_only",
        "R1 never lifts (duty factor 0.98-1.00), 0.036-0.037 m/s",
    ),
    (
        "morf_direct",
        "L2 duty factor 0.30-0.32, L2/R2 phase offset 0.65 periods (pass 8; real on 3 of 5 other seeds)",
    ),
];

/// Real gaits in rapier that lose the verdict in MuJoCo, with what fails there.
/// None today; pass 6's alpha_semi_indirect was one (a middle leg's duty factor under 0.35
/// in MuJoCo, 0.26-0.30, against 0.33-0.37 in rapier) until it was trained under physics
/// variation.
const NOT_REAL_IN_MUJOCO: &[(&str, &str)] = &[];

/// Episode seeds (start phase, noise) that training did not use: its rollout and
/// evaluation seeds are hashes of (repeat seed, iteration, index), `derive_seed`.
const TEST_SEEDS: [u64; 3] = [900_001, 900_002, 900_003];

fn repo() -> PathBuf {
    cpg_rbf::workspace_root()
}

fn shipped() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(repo().join("config/policies"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// (real-gait episodes, failures of the others) of `name` under its experiment.
fn verdicts(name: &str) -> (usize, Vec<String>) {
    let policy = Policy::load(repo().join(format!("config/policies/{name}.yaml"))).unwrap();
    let exp = Experiment::load(repo().join(format!("config/experiments/{name}.yaml"))).unwrap();
    let robot = exp.load_robot().unwrap();
    let settings = exp.rollout_settings(&robot);
    let mut backend = LocalBackend::new(
        robot,
        settings.sim.unwrap(),
        settings.episode,
        exp.prerun,
        0,
    )
    .unwrap();
    let jobs: Vec<EpisodeJob> = TEST_SEEDS
        .iter()
        .map(|&seed| EpisodeJob::new(policy.clone(), seed))
        .collect();
    let results = backend.run_batch(&jobs).unwrap();
    let mut real = 0;
    let mut failures = Vec::new();
    for r in &results {
        let gait = r.gait.as_ref().expect("a gait report");
        if gait.real_gait {
            real += 1;
        } else {
            failures.extend(gait.failures.iter().cloned());
        }
    }
    (real, failures)
}

#[test]
fn every_shipped_policy_is_classified_once() {
    let files = shipped();
    for name in &files {
        let listed = usize::from(REAL_GAITS.contains(&name.as_str()))
            + KNOWN_NOT_REAL.iter().filter(|(n, _)| n == name).count();
        assert_eq!(listed, 1, "{name}: in {listed} of the lists");
    }
    for name in REAL_GAITS
        .iter()
        .chain(KNOWN_NOT_REAL.iter().map(|(n, _)| n))
    {
        assert!(files.contains(&name.to_string()), "{name}: not shipped");
    }
}

#[test]
fn the_real_gaits_are_real_on_fresh_episodes() {
    let mut wrong = Vec::new();
    for name in REAL_GAITS {
        let (real, failures) = verdicts(name);
        eprintln!("{name}: real gait on {real}/3 {failures:?}");
        if real < 2 {
            wrong.push(format!("{name}: real on {real}/3, failed {failures:?}"));
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}

/// What `cpg-rbf export-policies` ships a real gait for: it keeps the verdict on at least
/// half of its episodes under the physics variations (step halved, contacts x2, friction
/// 0.6 and 1.2, mass -/+10 %), here on fresh seeds.
#[test]
fn the_real_gaits_survive_the_physics_variations() {
    let mut wrong = Vec::new();
    for name in REAL_GAITS {
        let policy = Policy::load(repo().join(format!("config/policies/{name}.yaml"))).unwrap();
        let exp = Experiment::load(repo().join(format!("config/experiments/{name}.yaml"))).unwrap();
        let v = pibb_training::ship::variation_verdicts(&exp, &policy, TEST_SEEDS[0], 0).unwrap();
        eprintln!(
            "{name}: real gait on {} of {} varied episodes",
            v.real, v.episodes
        );
        assert_eq!(v.episodes, 24, "{name}: 6 variations x 4 episodes");
        if 2 * v.real < v.episodes {
            wrong.push(format!("{name}: real on {} of {}", v.real, v.episodes));
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}

#[test]
fn the_known_failures_still_fail() {
    let mut wrong = Vec::new();
    for (name, why) in KNOWN_NOT_REAL {
        let (real, failures) = verdicts(name);
        eprintln!("{name} ({why}): real gait on {real}/3 {failures:?}");
        if real != 0 {
            wrong.push(format!(
                "{name}: listed as not real ({why}) but real on {real}/3: move it to REAL_GAITS"
            ));
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}

/// MuJoCo measures the legs' distance as rapier does (its exact shapes there, capsules in
/// rapier's collision term): morf_d_cpg_only knocks its legs together in both engines.
#[test]
fn legs_touching_is_seen_in_both_engines() {
    let python = legged_sim::mujoco::python()
        .unwrap_or_else(|| panic!("{}", legged_sim::mujoco::python_not_found()));
    let name = "morf_d_cpg_only";
    let policy = Policy::load(repo().join(format!("config/policies/{name}.yaml"))).unwrap();
    let exp = Experiment::load(repo().join(format!("config/experiments/{name}.yaml"))).unwrap();
    let robot = exp.load_robot().unwrap();
    let settings = exp.sim_settings(&robot);
    let controller =
        legged_sim::gait::NetworkController::new(&robot, &policy, exp.prerun.to_sim()).unwrap();
    let seeds = [TEST_SEEDS[0]];
    let job = EpisodeJob::new(policy.clone(), seeds[0]);
    let rapier = LocalBackend::new(
        robot.clone(),
        settings.clone(),
        exp.episode.clone(),
        exp.prerun,
        0,
    )
    .unwrap()
    .run_batch(std::slice::from_ref(&job))
    .unwrap()
    .remove(0);
    let (mujoco_score, mujoco_gait) = legged_sim::mujoco::replay_episodes(
        &python,
        &robot,
        &controller,
        &settings,
        &exp.episode,
        &seeds,
    )
    .unwrap()
    .remove(0);
    let rapier_gait = rapier.gait.expect("a gait report");
    for (engine, gait) in [("rapier", &rapier_gait), ("MuJoCo", &mujoco_gait)] {
        assert!(
            gait.legs_touching > 0.05 && gait.failures.iter().any(|f| f.contains("legs touch")),
            "{engine}: legs touching in {} of ticks, {:?}",
            gait.legs_touching,
            gait.failures
        );
    }
    // The same knocks: the engines' shares of touching ticks and collision terms agree
    // within a factor of 2.
    let ratio = |a: f64, b: f64| a.max(b) / a.min(b);
    assert!(
        ratio(rapier_gait.legs_touching, mujoco_gait.legs_touching) < 2.0,
        "touching: rapier {}, MuJoCo {}",
        rapier_gait.legs_touching,
        mujoco_gait.legs_touching
    );
    assert!(
        ratio(rapier.score.collision, mujoco_score.collision) < 2.0,
        "collision term: rapier {}, MuJoCo {}",
        rapier.score.collision,
        mujoco_score.collision
    );
}

/// The sim-to-sim target: every real gait but those of `NOT_REAL_IN_MUJOCO` keeps the
/// verdict and at least 0.75 of the same episode's rapier distance in MuJoCo (same URDF,
/// servo model and joint targets, its experiment's physics) on at least half of 4 fresh
/// episodes, as `export-policies` judges it; those listed still lose it. Needs a Python with mujoco and numpy (`tests/run_all.sh` installs
/// tests/python/sim_requirements.txt and sets CPG_RBF_SIM_PYTHON).
#[test]
fn the_real_gaits_keep_the_verdict_and_distance_in_mujoco() {
    let python = legged_sim::mujoco::python()
        .unwrap_or_else(|| panic!("{}", legged_sim::mujoco::python_not_found()));
    let mut wrong = Vec::new();
    for name in REAL_GAITS {
        let policy = Policy::load(repo().join(format!("config/policies/{name}.yaml"))).unwrap();
        let exp = Experiment::load(repo().join(format!("config/experiments/{name}.yaml"))).unwrap();
        let v =
            pibb_training::ship::second_engine_verdicts(&exp, &policy, TEST_SEEDS[0], &python, 0)
                .unwrap();
        eprintln!(
            "{name}: real gait in MuJoCo on {} of {}",
            v.real, v.episodes
        );
        assert_eq!(v.episodes, 4, "{name}");
        let known = NOT_REAL_IN_MUJOCO.iter().find(|(n, _)| n == name);
        match (known, 2 * v.real >= v.episodes) {
            (None, false) => wrong.push(format!("{name}: real in MuJoCo on {} of 4", v.real)),
            (Some((_, why)), true) => wrong.push(format!(
                "{name}: listed as failing in MuJoCo ({why}) but real on {} of 4",
                v.real
            )),
            _ => {}
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}

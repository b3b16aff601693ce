//! Rollout results must not depend on what a reused simulation ran before, nor on the
//! thread count: PI^BB's resume and thread-independence rest on it.

use cpg_rbf::{ControllerKind, Encoding, NetworkSettings, Policy};
use legged_sim::{EpisodeSettings, SimSettings};
use pibb_training::{EpisodeBackend, EpisodeJob, LocalBackend, Prerun};
use robot_model::RobotModel;

fn backend(robot: &RobotModel, threads: usize) -> LocalBackend {
    let episode = EpisodeSettings {
        duration_s: 1.0,
        settle_s: 0.1,
        ..Default::default()
    };
    LocalBackend::new(
        robot.clone(),
        SimSettings::default(),
        episode,
        Prerun::default(),
        threads,
    )
    .unwrap()
}

fn job(robot: &RobotModel, seed: u64) -> EpisodeJob {
    let policy = Policy::random(
        &robot.spec,
        ControllerKind::CpgRbf,
        Encoding::Indirect,
        NetworkSettings::default(),
        0.03,
        seed,
    );
    EpisodeJob::new(policy, seed)
}

#[test]
fn a_reused_simulation_gives_the_same_bits_as_a_fresh_one() {
    let robot = RobotModel::load_by_name("morf").unwrap();
    let target = job(&robot, 7);
    let fresh = backend(&robot, 1)
        .run_batch(std::slice::from_ref(&target))
        .unwrap();
    let mut used = backend(&robot, 1);
    used.run_batch(&[job(&robot, 1), job(&robot, 2)]).unwrap();
    let again = used.run_batch(std::slice::from_ref(&target)).unwrap();
    assert_eq!(fresh[0], again[0]);
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let robot = RobotModel::load_by_name("morf").unwrap();
    // Several batches, so that any state left behind by earlier episodes (per simulation,
    // per thread) has a chance to show.
    let (mut b1, mut b2) = (backend(&robot, 1), backend(&robot, 2));
    for batch in 0..4u64 {
        let jobs: Vec<EpisodeJob> = (0..5 + batch % 2)
            .map(|s| job(&robot, 10 * batch + s))
            .collect();
        let one: Vec<_> = b1.run_batch(&jobs).unwrap();
        let two: Vec<_> = b2.run_batch(&jobs).unwrap();
        assert_eq!(one, two, "batch {batch}");
    }
}

#[test]
fn a_rollout_from_its_settings_equals_the_local_backends() {
    //! What a remote episode server computes (legged_sim::RolloutSettings::run, after a
    //! YAML round trip of the experiment's settings) must equal the in-process rollout.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("e.yaml");
    std::fs::write(
        &path,
        "name: e\nrobot: morf\ncontroller: cpg_rbf\nencoding: indirect\niterations: 1\nrepeats: 1\nseed: 1\n\
         episode: { duration_s: 1.0, settle_s: 0.1, reward: { body_contact_weight: 2.0 } }\n",
    )
    .unwrap();
    let exp = pibb_training::Experiment::load(&path).unwrap();
    let robot = exp.load_robot().unwrap();
    let mut local = LocalBackend::new(
        robot.clone(),
        exp.sim_settings(&robot),
        exp.episode.clone(),
        exp.prerun.clone(),
        1,
    )
    .unwrap();
    let j = job(&robot, 21);
    let here = local.run_batch(std::slice::from_ref(&j)).unwrap().remove(0);
    let yaml = exp.rollout_settings(&robot).to_yaml();
    let remote = legged_sim::RolloutSettings::from_yaml(&yaml)
        .unwrap()
        .run(&robot, &j.policy, j.seed)
        .unwrap();
    assert_eq!(here.score, remote.score);
    assert_eq!(here.sim_time_s, remote.sim_time_s);
}

#[test]
fn a_batch_of_mixed_physics_equals_one_backend_per_physics() {
    //! Training under physics variation runs jobs of several physics settings in one batch
    //! (the iteration's rollouts varied, theta's evaluations nominal): each job must get
    //! exactly what a backend of its own physics gives, whatever the order of the jobs.
    let robot = RobotModel::load_by_name("morf").unwrap();
    let variants = SimSettings::default().physics_variants();
    let friction = variants
        .iter()
        .find(|(n, _)| *n == "friction 0.6")
        .unwrap()
        .1
        .clone();
    let mass = variants
        .iter()
        .find(|(n, _)| *n == "mass +10 %")
        .unwrap()
        .1
        .clone();
    let with = |seed: u64, physics: Option<&SimSettings>| EpisodeJob {
        physics: physics.cloned(),
        ..job(&robot, seed)
    };
    let jobs = vec![
        with(1, Some(&friction)),
        with(2, None),
        with(3, Some(&mass)),
        with(4, Some(&friction)),
        with(5, None),
    ];
    let mut mixed = backend(&robot, 2);
    let got = mixed.run_batch(&jobs).unwrap();
    // Again, in another order and after the first batch (reused simulations).
    let reversed: Vec<EpisodeJob> = jobs.iter().rev().cloned().collect();
    let mut got_reversed = mixed.run_batch(&reversed).unwrap();
    got_reversed.reverse();
    assert_eq!(got, got_reversed);
    for (job, r) in jobs.iter().zip(&got) {
        let settings = job.physics.clone().unwrap_or_default();
        let mut own = LocalBackend::new(
            robot.clone(),
            settings,
            EpisodeSettings {
                duration_s: 1.0,
                settle_s: 0.1,
                ..Default::default()
            },
            Prerun::default(),
            1,
        )
        .unwrap();
        let plain = EpisodeJob::new(job.policy.clone(), job.seed);
        assert_eq!(
            own.run_batch(std::slice::from_ref(&plain)).unwrap()[0],
            *r,
            "seed {}",
            job.seed
        );
    }
    // And the physics matters: the same episode on the nominal physics differs.
    let nominal = mixed
        .run_batch(&[EpisodeJob::new(jobs[0].policy.clone(), 1)])
        .unwrap();
    assert_ne!(nominal[0].score, got[0].score);
}

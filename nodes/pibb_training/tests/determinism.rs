//! Rollout results must not depend on what a reused simulation ran before, nor on the
//! thread count: PI^BB's resume and thread-independence rest on it.

use cpg_rbf::{Controller, Encoding, NetworkSettings, Policy};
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
        Controller::CpgRbf,
        Encoding::Indirect,
        NetworkSettings::default(),
        0.03,
        seed,
    );
    EpisodeJob { policy, seed }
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
    assert_eq!(fresh[0].deterministic_part(), again[0].deterministic_part());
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
        let one: Vec<_> = b1
            .run_batch(&jobs)
            .unwrap()
            .iter()
            .map(|r| r.deterministic_part())
            .collect();
        let two: Vec<_> = b2
            .run_batch(&jobs)
            .unwrap()
            .iter()
            .map(|r| r.deterministic_part())
            .collect();
        assert_eq!(one, two, "batch {batch}");
    }
}

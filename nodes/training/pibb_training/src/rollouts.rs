//! Running rollouts: a small, serialisable interface (policy + seed in, result out) and
//! its in-process implementation on rapier, with one simulation per rollout slot reused
//! across iterations and the slots run in parallel.

use cpg_rbf::EpisodeScore;
use cpg_rbf::Policy;
use legged_sim::gait::NetworkController;
use legged_sim::{EpisodeRunner, EpisodeSettings, SimSettings, Simulation};
use rayon::prelude::*;
use robot_model::RobotModel;

use crate::error::TrainError;
use crate::experiment::Prerun;

/// One rollout to run.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeJob {
    pub policy: Policy,
    /// Seeds the rollout's random CPG phase.
    pub seed: u64,
    /// Physics of this rollout instead of the backend's own (the experiment's), for
    /// training under physics variation ([`crate::Experiment::rollout_physics`]).
    pub physics: Option<SimSettings>,
}

impl EpisodeJob {
    /// A rollout of `policy` from seed `seed` under the backend's own physics.
    pub fn new(policy: Policy, seed: u64) -> EpisodeJob {
        EpisodeJob {
            policy,
            seed,
            physics: None,
        }
    }
}

/// What the trainer needs back from a rollout.
#[derive(Debug, Clone, PartialEq)]
pub struct Rollout {
    pub score: EpisodeScore,
    /// The gait report (`None` from an episode server that sends none).
    pub gait: Option<cpg_rbf::GaitReport>,
    /// Counted simulated time, s.
    pub sim_time_s: f64,
}

/// Anything that runs batches of episodes: in-process ([`LocalBackend`]), or over DDS
/// (the pibb_trainer node calling sim_bridge's RunEpisode service with the experiment's
/// `legged_sim::RolloutSettings`). Results come back in job order.
pub trait EpisodeBackend {
    fn run_batch(&mut self, jobs: &[EpisodeJob]) -> Result<Vec<Rollout>, TrainError>;
}

struct Slot {
    sim: Simulation,
    runner: EpisodeRunner,
}

/// Episodes in this process on a thread pool; each job runs on its own reused simulation
/// (one set of simulations per physics setting the jobs ask for).
pub struct LocalBackend {
    model: RobotModel,
    episode: EpisodeSettings,
    prerun: Prerun,
    /// Simulations by physics; the first entry is the backend's own.
    slots: Vec<(SimSettings, Vec<Slot>)>,
    pool: rayon::ThreadPool,
}

impl std::fmt::Debug for LocalBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LocalBackend")
            .field("robot", &self.model.spec.name)
            .field(
                "slots",
                &self.slots.iter().map(|(_, v)| v.len()).sum::<usize>(),
            )
            .field("threads", &self.pool.current_num_threads())
            .finish()
    }
}

/// The cores of this machine (at least 1).
pub fn cores() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

/// The most rollout threads one may ask for (a count above the cores is capped at them).
pub const MAX_THREADS: usize = 1024;

/// Rollout threads to run for a requested count: 0 and counts above the machine's cores
/// give the cores; more than [`MAX_THREADS`] is refused.
pub fn check_threads(threads: usize) -> Result<usize, TrainError> {
    if threads > MAX_THREADS {
        return Err(TrainError::InvalidSetting {
            field: "threads".into(),
            reason: format!(
                "{threads} is more than {MAX_THREADS} (0 = every core; counts above the {} cores of this machine are capped at them)",
                cores()
            ),
        });
    }
    let cores = cores();
    Ok(if threads == 0 || threads > cores {
        cores
    } else {
        threads
    })
}

impl LocalBackend {
    /// `threads` = 0 uses every core, and so does a count above the cores (capped: a
    /// rollout keeps a core busy, and the results do not depend on the thread count);
    /// more than [`MAX_THREADS`] is refused (`--threads 100000` spawned over 6,000 threads
    /// and held the machine at load 4,000).
    pub fn new(
        model: RobotModel,
        sim_settings: SimSettings,
        episode: EpisodeSettings,
        prerun: Prerun,
        threads: usize,
    ) -> Result<LocalBackend, TrainError> {
        let threads = check_threads(threads)?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| TrainError::InvalidSetting {
                field: "threads".into(),
                reason: e.to_string(),
            })?;
        // Build one slot now so that bad settings fail here, not inside a worker.
        let mut backend = LocalBackend {
            model,
            episode,
            prerun,
            slots: vec![(sim_settings, Vec::new())],
            pool,
        };
        backend.ensure_slots(0, 1)?;
        Ok(backend)
    }

    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// The index in `slots` of the simulations for `physics` (None: the backend's own).
    fn physics_group(&mut self, physics: Option<&SimSettings>) -> usize {
        let Some(p) = physics else { return 0 };
        match self.slots.iter().position(|(s, _)| s == p) {
            Some(i) => i,
            None => {
                self.slots.push((p.clone(), Vec::new()));
                self.slots.len() - 1
            }
        }
    }

    /// At least `n` simulations in group `group`.
    fn ensure_slots(&mut self, group: usize, n: usize) -> Result<(), TrainError> {
        let (settings, slots) = &mut self.slots[group];
        while slots.len() < n {
            let sim = Simulation::new(&self.model, settings.clone())?;
            let runner = EpisodeRunner::new(&sim, self.episode.clone())?;
            slots.push(Slot { sim, runner });
        }
        Ok(())
    }
}

impl EpisodeBackend for LocalBackend {
    fn run_batch(&mut self, jobs: &[EpisodeJob]) -> Result<Vec<Rollout>, TrainError> {
        // Each job's physics group; the groups' simulations are taken out for the batch and
        // put back after it.
        let place: Vec<usize> = jobs
            .iter()
            .map(|job| self.physics_group(job.physics.as_ref()))
            .collect();
        let mut used = vec![0usize; self.slots.len()];
        for &g in &place {
            used[g] += 1;
        }
        for (g, &n) in used.iter().enumerate() {
            self.ensure_slots(g, n)?;
        }
        let mut taken: Vec<std::vec::IntoIter<Slot>> = self
            .slots
            .iter_mut()
            .map(|(_, v)| std::mem::take(v).into_iter())
            .collect();
        let mut batch: Vec<(usize, Slot)> = Vec::with_capacity(jobs.len());
        for &g in &place {
            batch.push((g, taken[g].next().expect("ensured above")));
        }
        let model = &self.model;
        let prerun = self.prerun.to_sim();
        let results = self.pool.install(|| {
            batch
                .par_iter_mut()
                .zip(jobs.par_iter())
                .map(|((_, slot), job)| {
                    let mut controller = NetworkController::new(model, &job.policy, prerun)?;
                    let r = slot.runner.run(&mut slot.sim, &mut controller, job.seed);
                    Ok(Rollout {
                        score: r.score,
                        gait: Some(r.gait),
                        sim_time_s: r.sim_time_s,
                    })
                })
                .collect()
        });
        // Back in their groups in their order (a group's jobs took its first slots in
        // order), then the ones this batch did not use.
        for (g, slot) in batch {
            self.slots[g].1.push(slot);
        }
        for ((_, v), rest) in self.slots.iter_mut().zip(taken) {
            v.extend(rest);
        }
        results
    }
}

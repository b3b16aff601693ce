//! A PI^BB training run (one repeat of an experiment) with checkpoints.
//!
//! Files in the run folder `<runs>/<experiment>/seed_<seed>/`:
//! * `experiment.yaml`: the experiment as it was started (a later start must match);
//! * `log.csv`: one row per iteration;
//! * `history.csv`: theta every `history_every` iterations (Fig. 8's earlier trajectories);
//! * `latest_policy.yaml`, `best_policy.yaml`: theta, and the best rollout seen;
//! * `best_gait_policy.yaml`: the best evaluated theta with the "real gait" verdict on
//!   every evaluation episode (what is worth shipping), `best_gait.json` its evaluation on
//!   the final seeds;
//! * `checkpoint.json`: the PI^BB state after the last complete iteration;
//! * `final.json`: the converged policy evaluated on fresh seeds, written when done.
//!
//! The checkpoint is the commit point: it is written (atomically) after the other files of
//! an iteration. A run started again after being killed at any moment (SIGKILL included)
//! reloads it, cuts the logs back to the committed iterations, rewrites the policies from
//! it and continues. Every random number is a function of (seed, iteration, rollout), so
//! the resumed run ends bit-identical to one that was never interrupted.

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use cpg_rbf::pibb::{PiBb, derive_seed};
use cpg_rbf::policy::write_atomically;
use cpg_rbf::{EpisodeScore, GaitReport, Policy};
use serde::{Deserialize, Serialize};

use crate::error::TrainError;
use crate::experiment::Experiment;
use crate::rollouts::{EpisodeBackend, EpisodeJob, Rollout};

/// How progress is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProgressMode {
    /// A progress bar on a terminal, plain lines otherwise.
    Auto,
    /// Plain lines (every 10 iterations and the last).
    Plain,
    Quiet,
}

/// What a finished iteration reports to an observer (e.g. the trainer node's feedback).
#[derive(Debug, Clone, PartialEq)]
pub struct IterationEvent {
    pub experiment: String,
    pub seed: u64,
    /// Iterations done (1-based).
    pub iteration: u64,
    pub total: u64,
    pub mean_return: f64,
    /// Best rollout return of the run so far.
    pub best_return: f64,
    /// The exploration variance the iteration sampled with.
    pub exploration_variance: f64,
}

/// Called after every committed iteration.
pub type Observer = std::sync::Arc<dyn Fn(&IterationEvent) + Send + Sync>;

#[derive(Clone)]
pub struct RunOptions {
    /// Where experiment folders go (default `runs/`).
    pub runs_dir: PathBuf,
    pub progress: ProgressMode,
    /// Stop (as if killed) after this many iterations of this invocation; for tests.
    pub stop_after: Option<u64>,
    pub observer: Option<Observer>,
}

impl std::fmt::Debug for RunOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunOptions")
            .field("runs_dir", &self.runs_dir)
            .field("progress", &self.progress)
            .field("stop_after", &self.stop_after)
            .field("observer", &self.observer.is_some())
            .finish()
    }
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            runs_dir: PathBuf::from("runs"),
            progress: ProgressMode::Auto,
            stop_after: None,
            observer: None,
        }
    }
}

/// The best rollout so far.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Best {
    #[serde(rename = "return")]
    pub return_value: f64,
    pub iteration: u64,
    pub params: Vec<f64>,
}

/// The best evaluated policy theta that got the "real gait" verdict on every one of its
/// evaluation episodes (highest mean return among those).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BestGait {
    /// Mean return over the evaluation episodes.
    #[serde(rename = "return")]
    pub return_value: f64,
    /// Mean distance over the evaluation episodes, m.
    pub distance_m: f64,
    /// Iterations done when theta was evaluated.
    pub iteration: u64,
    pub params: Vec<f64>,
}

/// Everything needed to continue a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    pub experiment: String,
    pub seed: u64,
    pub pibb: PiBb,
    pub best: Option<Best>,
    /// The best real-gait policy so far (see [`BestGait`]).
    #[serde(default)]
    pub best_gait: Option<BestGait>,
    /// The first iteration count at which theta got the verdict on every evaluation
    /// episode (the learning speed of a real gait).
    #[serde(default)]
    pub first_real_gait_iteration: Option<u64>,
    /// Counted simulated time of all episodes so far, s.
    pub sim_time_s: f64,
    pub episodes: u64,
    /// Wall time spent so far (not deterministic), s.
    pub wall_time_s: f64,
}

/// A policy on fresh seeds: each episode's score and gait report, and their means.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FinalEvaluation {
    /// Iterations done when the policy was taken.
    pub iterations: u64,
    pub episodes: Vec<EpisodeScore>,
    /// Per episode (absent from an episode server that sends none).
    #[serde(default)]
    pub gaits: Vec<GaitReport>,
    pub mean_return: f64,
    pub mean_velocity_m_s: f64,
    /// Fraction of the episodes with the "real gait" verdict.
    #[serde(default)]
    pub real_gait_fraction: f64,
}

impl FinalEvaluation {
    fn of(iterations: u64, results: Vec<Rollout>) -> FinalEvaluation {
        let gaits: Vec<GaitReport> = results.iter().filter_map(|r| r.gait.clone()).collect();
        let real = gaits.iter().filter(|g| g.real_gait).count();
        FinalEvaluation {
            iterations,
            mean_return: mean(results.iter().map(|r| r.score.return_value)),
            mean_velocity_m_s: mean(results.iter().map(|r| r.score.velocity_m_s)),
            real_gait_fraction: if results.is_empty() {
                0.0
            } else {
                real as f64 / results.len() as f64
            },
            episodes: results.into_iter().map(|r| r.score).collect(),
            gaits,
        }
    }
}

/// What a finished (or stopped) run reports.
#[derive(Debug, Clone)]
pub struct RunSummary {
    pub dir: PathBuf,
    pub seed: u64,
    pub iterations_done: u64,
    pub resumed_from: u64,
    pub final_evaluation: Option<FinalEvaluation>,
    /// The best real-gait policy on the final evaluation's seeds, if the run found one.
    pub best_gait_evaluation: Option<FinalEvaluation>,
    /// Iterations done when theta first got the "real gait" verdict.
    pub first_real_gait_iteration: Option<u64>,
    pub best_return: Option<f64>,
    pub wall_time_s: f64,
}

/// Episodes used for the final evaluation.
pub const FINAL_EVAL_EPISODES: u64 = 4;

/// The best real-gait policy of a run (see [`BestGait`]).
pub const BEST_GAIT_POLICY: &str = "best_gait_policy.yaml";
/// Its evaluation on the final evaluation's seeds.
pub const BEST_GAIT_EVALUATION: &str = "best_gait.json";

/// Columns of `log.csv`. Rollout columns are means over the iteration's K rollouts; the
/// `policy_*` columns are theta's evaluation (mean over its episodes; empty when not
/// evaluated), `policy_real_gait` the fraction of those episodes with the verdict.
pub const LOG_HEADER: &str = "iteration,mean_return,best_return,worst_return,policy_return,\
distance_m,velocity_m_s,instability,collision,slippage,body_contact,at_limit,attitude,\
cost_of_transport,failed_rollouts,exploration_variance,policy_distance_m,policy_real_gait,\
policy_body_contact,policy_at_limit,policy_rate_limited,policy_roll_p95_rad,\
policy_pitch_p95_rad,sim_time_s,wall_time_s";

/// The folder of one repeat.
pub fn run_dir(opts: &RunOptions, exp: &Experiment, seed: u64) -> PathBuf {
    opts.runs_dir.join(&exp.name).join(format!("seed_{seed}"))
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> TrainError + '_ {
    move |source| TrainError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The experiment with the fields that may change between starts (more iterations, more
/// repeats, a new description) blanked: what must match to resume.
fn fingerprint(exp: &Experiment) -> String {
    let mut e = exp.clone();
    e.iterations = 0;
    e.repeats = 0;
    e.description.clear();
    serde_yaml::to_string(&e).expect("an experiment serialises")
}

/// Keeps the lines of a CSV whose first column (iteration) is at most `max_iteration`
/// and that are complete (`columns` fields); rewrites the file atomically.
fn cut_csv(
    path: &Path,
    header: &str,
    columns: usize,
    max_iteration: u64,
) -> Result<String, TrainError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(io(path)(e)),
    };
    let mut out = format!("{header}\n");
    for line in text.lines().skip(1) {
        if !text.ends_with('\n') && text.lines().last() == Some(line) {
            break; // a line cut by a kill
        }
        let fields = line.split(',').count();
        let it = line.split(',').next().and_then(|f| f.parse::<u64>().ok());
        if fields == columns && it.is_some_and(|i| i <= max_iteration) {
            out.push_str(line);
            out.push('\n');
        }
    }
    write_atomically(path, out.as_bytes())?;
    Ok(out)
}

fn append(path: &Path, line: &str) -> Result<(), TrainError> {
    use std::io::Write;
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .create(true)
        .open(path)
        .map_err(io(path))?;
    f.write_all(line.as_bytes()).map_err(io(path))?;
    f.sync_data().map_err(io(path))
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { f64::NAN } else { sum / n as f64 }
}

fn fmt_opt(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// One log row; `evaluation`: theta's episodes, if it was evaluated this iteration.
fn log_row(
    it: u64,
    rollouts: &[Rollout],
    evaluation: Option<&[Rollout]>,
    variance: f64,
    ck: &Checkpoint,
) -> String {
    let s = |f: fn(&EpisodeScore) -> f64| mean(rollouts.iter().map(|r| f(&r.score)));
    let returns = rollouts.iter().map(|r| r.score.return_value);
    let best = returns.clone().fold(f64::NEG_INFINITY, f64::max);
    let worst = returns.clone().fold(f64::INFINITY, f64::min);
    let cot = mean(rollouts.iter().filter_map(|r| r.score.cost_of_transport));
    let failed = rollouts
        .iter()
        .filter(|r| r.score.termination.is_failure())
        .count();
    let eval = evaluation.unwrap_or(&[]);
    let e = |f: fn(&EpisodeScore) -> f64| fmt_opt(mean(eval.iter().map(|r| f(&r.score))));
    let gaits: Vec<&GaitReport> = eval.iter().filter_map(|r| r.gait.as_ref()).collect();
    let g = |f: fn(&GaitReport) -> f64| fmt_opt(mean(gaits.iter().map(|r| f(r))));
    let mut row = String::new();
    write!(
        row,
        "{it},{},{best},{worst},{},{},{},{},{},{},{},{},{},{},{failed},{variance},{},{},{},{},{},{},{},{},{}",
        mean(returns),
        e(|x| x.return_value),
        s(|x| x.distance_m),
        s(|x| x.velocity_m_s),
        s(|x| x.instability),
        s(|x| x.collision),
        s(|x| x.slippage),
        s(|x| x.body_contact),
        s(|x| x.at_limit),
        s(|x| x.attitude),
        fmt_opt(cot),
        e(|x| x.distance_m),
        g(|x| f64::from(u8::from(x.real_gait))),
        g(|x| x.body_ground_contact),
        g(|x| x.at_limit),
        g(|x| x.rate_limited),
        g(|x| x.roll_p95_rad),
        g(|x| x.pitch_p95_rad),
        ck.sim_time_s,
        ck.wall_time_s
    )
    .expect("writing to a string");
    row.push('\n');
    row
}

/// Seeds: rollout k of iteration i, the evaluation of theta at iteration i, final episodes.
fn rollout_seed(seed: u64, iteration: u64, k: u64) -> u64 {
    derive_seed(seed, &[1, iteration, k])
}
fn evaluation_seed(seed: u64, iteration: u64, k: u64) -> u64 {
    derive_seed(seed, &[2, iteration, k])
}
pub(crate) fn final_seed(seed: u64, k: u64) -> u64 {
    derive_seed(seed, &[3, k])
}

struct Progress {
    mode: ProgressMode,
    bar: Option<indicatif::ProgressBar>,
    start: Instant,
    first_iteration: u64,
}

impl Progress {
    fn new(mode: ProgressMode, label: &str, done: u64, total: u64) -> Progress {
        let mode = match mode {
            ProgressMode::Auto if std::io::stderr().is_terminal() => ProgressMode::Auto,
            ProgressMode::Auto => ProgressMode::Plain,
            m => m,
        };
        let bar = (mode == ProgressMode::Auto).then(|| {
            let bar = indicatif::ProgressBar::new(total);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix} [{bar:30}] {pos}/{len} it  {msg}  ETA {eta}",
                )
                .expect("a valid template")
                .progress_chars("=> "),
            );
            bar.set_prefix(label.to_string());
            bar.set_position(done);
            bar
        });
        if mode == ProgressMode::Plain {
            eprintln!("{label}: iteration {done}/{total}");
        }
        Progress {
            mode,
            bar,
            start: Instant::now(),
            first_iteration: done,
        }
    }

    /// `gait`: what the evaluations of theta found so far ([`gait_note`]).
    fn iteration(&self, label: &str, it: u64, total: u64, mean: f64, best: f64, gait: &str) {
        match self.mode {
            ProgressMode::Auto => {
                if let Some(b) = &self.bar {
                    b.set_position(it);
                    b.set_message(format!("return mean {mean:.3} best {best:.3}{gait}"));
                }
            }
            ProgressMode::Plain if it.is_multiple_of(10) || it == total => {
                let done = (it - self.first_iteration) as f64;
                let per = self.start.elapsed().as_secs_f64() / done.max(1.0);
                eprintln!(
                    "{label}: iteration {it}/{total}  return mean {mean:.3} best {best:.3}{gait}  ETA {:.0} s",
                    per * (total - it) as f64
                );
            }
            _ => {}
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish();
        }
    }
}

/// The progress line's account of the gait: the last evaluation of theta (`(iteration,
/// episodes with the verdict, episodes)`, none yet in this invocation) and the iteration
/// theta was first a real gait on all of them; empty when theta is never evaluated.
fn gait_note(evaluates: bool, last: Option<(u64, usize, usize)>, first: Option<u64>) -> String {
    if !evaluates {
        return String::new();
    }
    let last = last.map_or(String::new(), |(it, real, n)| {
        format!("  theta real gait on {real}/{n} (it {it})")
    });
    let first = first.map_or("  not yet all real".to_string(), |it| {
        format!("  first all real at it {it}")
    });
    format!("{last}{first}")
}

/// Trains one repeat (seed) of an experiment, resuming from its checkpoint if there is one.
pub fn train_repeat(
    exp: &Experiment,
    backend: &mut dyn EpisodeBackend,
    robot: &robot_model::RobotModel,
    seed: u64,
    opts: &RunOptions,
) -> Result<RunSummary, TrainError> {
    let dir = run_dir(opts, exp, seed);
    std::fs::create_dir_all(&dir).map_err(io(&dir))?;
    let exp_path = dir.join("experiment.yaml");
    match std::fs::read_to_string(&exp_path) {
        Ok(text) => {
            let existing: Experiment =
                serde_yaml::from_str(&text).map_err(|e| TrainError::Parse {
                    path: exp_path.clone(),
                    message: e.to_string(),
                })?;
            if fingerprint(&existing) != fingerprint(exp) {
                return Err(TrainError::Run {
                    dir,
                    reason:
                        "holds a run of a different experiment setting (compare experiment.yaml); \
                             use another --runs folder or delete this one"
                            .into(),
                });
            }
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(io(&exp_path)(e)),
    }
    write_atomically(
        &exp_path,
        serde_yaml::to_string(exp).expect("serialises").as_bytes(),
    )?;

    let ck_path = dir.join("checkpoint.json");
    let template = exp.initial_policy(robot, seed)?;
    let mut ck = match std::fs::read_to_string(&ck_path) {
        Ok(text) => {
            let ck: Checkpoint = serde_json::from_str(&text).map_err(|e| TrainError::Run {
                dir: dir.clone(),
                reason: format!("checkpoint.json is damaged: {e}"),
            })?;
            if ck.seed != seed || ck.pibb.theta.len() != template.params().len() {
                return Err(TrainError::Run {
                    dir,
                    reason: "checkpoint.json belongs to another seed or policy layout".into(),
                });
            }
            ck
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Checkpoint {
            experiment: exp.name.clone(),
            seed,
            pibb: PiBb::new(exp.pibb.clone(), template.params().to_vec(), seed)?,
            best: None,
            best_gait: None,
            first_real_gait_iteration: None,
            sim_time_s: 0.0,
            episodes: 0,
            wall_time_s: 0.0,
        },
        Err(e) => return Err(io(&ck_path)(e)),
    };
    let resumed_from = ck.pibb.iteration;
    let log_path = dir.join("log.csv");
    let history_path = dir.join("history.csv");
    let n_params = template.params().len();
    let history_header = std::iter::once("iteration".to_string())
        .chain((0..n_params).map(|i| format!("p{i}")))
        .collect::<Vec<_>>()
        .join(",");
    cut_csv(
        &log_path,
        LOG_HEADER,
        LOG_HEADER.split(',').count(),
        ck.pibb.iteration,
    )?;
    if ck.pibb.iteration == 0 {
        let start = format!("{history_header}\n{}", history_line(0, &ck.pibb.theta));
        write_atomically(&history_path, start.as_bytes())?;
    } else {
        cut_csv(
            &history_path,
            &history_header,
            n_params + 1,
            ck.pibb.iteration,
        )?;
    }

    let policy_with =
        |params: &[f64], iteration: u64, ret: Option<f64>| -> Result<Policy, TrainError> {
            let mut p = template.with_params(params)?;
            p.provenance.seed = Some(seed);
            p.provenance.iteration = Some(iteration);
            p.provenance.return_value = ret;
            p.provenance.experiment = Some(exp.name.clone());
            p.provenance.note = Some(format!(
                "cpg-rbf train {} (PI^BB)",
                env!("CARGO_PKG_VERSION")
            ));
            Ok(p)
        };
    let save_policies = |ck: &Checkpoint| -> Result<(), TrainError> {
        policy_with(&ck.pibb.theta, ck.pibb.iteration, None)?
            .save(dir.join("latest_policy.yaml"))?;
        if let Some(b) = &ck.best {
            policy_with(&b.params, b.iteration, Some(b.return_value))?
                .save(dir.join("best_policy.yaml"))?;
        }
        if let Some(b) = &ck.best_gait {
            policy_with(&b.params, b.iteration, Some(b.return_value))?
                .save(dir.join(BEST_GAIT_POLICY))?;
        }
        Ok(())
    };
    // The policy files may be from an uncommitted iteration: rewrite them from the checkpoint.
    save_policies(&ck)?;

    let label = format!("{} seed {seed}", exp.name);
    let total = exp.iterations;
    let progress = Progress::new(opts.progress, &label, ck.pibb.iteration, total);
    let started = Instant::now();
    let wall_at_start = ck.wall_time_s;
    let mut this_invocation = 0u64;
    let mut last_evaluation: Option<(u64, usize, usize)> = None;
    while ck.pibb.iteration < total {
        if opts.stop_after.is_some_and(|n| this_invocation >= n) {
            progress.finish();
            return Ok(RunSummary {
                dir,
                seed,
                iterations_done: ck.pibb.iteration,
                resumed_from,
                final_evaluation: None,
                best_gait_evaluation: None,
                first_real_gait_iteration: ck.first_real_gait_iteration,
                best_return: ck.best.as_ref().map(|b| b.return_value),
                wall_time_s: ck.wall_time_s,
            });
        }
        let it = ck.pibb.iteration;
        let eps = ck.pibb.sample();
        let thetas = ck.pibb.rollouts(&eps);
        let physics = exp.rollout_physics(robot, it);
        let mut jobs: Vec<EpisodeJob> = thetas
            .iter()
            .enumerate()
            .map(|(k, t)| {
                Ok(EpisodeJob {
                    physics: physics.clone(),
                    ..EpisodeJob::new(template.with_params(t)?, rollout_seed(seed, it, k as u64))
                })
            })
            .collect::<Result<_, TrainError>>()?;
        let evaluate = exp.evaluate_every > 0 && it.is_multiple_of(exp.evaluate_every);
        if evaluate {
            let policy = template.with_params(&ck.pibb.theta)?;
            for k in 0..exp.evaluation_episodes {
                jobs.push(EpisodeJob::new(
                    policy.clone(),
                    evaluation_seed(seed, it, k),
                ));
            }
        }
        let results = backend.run_batch(&jobs)?;
        let rollouts = &results[..thetas.len()];
        let evaluation = evaluate.then(|| &results[thetas.len()..]);
        if let Some(eval) = evaluation {
            let real = eval
                .iter()
                .filter(|r| r.gait.as_ref().is_some_and(|g| g.real_gait))
                .count();
            last_evaluation = Some((it, real, eval.len()));
            let passed = !eval.is_empty() && real == eval.len();
            let mean_return = mean(eval.iter().map(|r| r.score.return_value));
            if passed {
                ck.first_real_gait_iteration.get_or_insert(it);
                if ck
                    .best_gait
                    .as_ref()
                    .is_none_or(|b| mean_return > b.return_value)
                {
                    ck.best_gait = Some(BestGait {
                        return_value: mean_return,
                        distance_m: mean(eval.iter().map(|r| r.score.distance_m)),
                        iteration: it,
                        params: ck.pibb.theta.clone(),
                    });
                }
            }
        }
        let returns: Vec<f64> = rollouts.iter().map(|r| r.score.return_value).collect();
        let variance = ck.pibb.variance;
        let stats = ck.pibb.update(&eps, &returns)?;
        if ck
            .best
            .as_ref()
            .is_none_or(|b| stats.best_return > b.return_value)
        {
            ck.best = Some(Best {
                return_value: stats.best_return,
                iteration: it + 1,
                params: thetas[stats.best_rollout].clone(),
            });
        }
        ck.sim_time_s += results.iter().map(|r| r.sim_time_s).sum::<f64>();
        ck.episodes += results.len() as u64;
        ck.wall_time_s = wall_at_start + started.elapsed().as_secs_f64();
        // Iteration `it + 1` is done: log it, then policies, then commit the checkpoint.
        append(
            &log_path,
            &log_row(it + 1, rollouts, evaluation, variance, &ck),
        )?;
        let done = ck.pibb.iteration;
        if (exp.history_every > 0 && done.is_multiple_of(exp.history_every)) || done == total {
            append(&history_path, &history_line(done, &ck.pibb.theta))?;
        }
        save_policies(&ck)?;
        write_atomically(
            &ck_path,
            serde_json::to_string(&ck)
                .expect("a checkpoint serialises")
                .as_bytes(),
        )?;
        this_invocation += 1;
        progress.iteration(
            &label,
            done,
            total,
            stats.mean_return,
            stats.best_return,
            &gait_note(
                exp.evaluate_every > 0 && exp.evaluation_episodes > 0,
                last_evaluation,
                ck.first_real_gait_iteration,
            ),
        );
        if let Some(observe) = &opts.observer {
            observe(&IterationEvent {
                experiment: exp.name.clone(),
                seed,
                iteration: done,
                total,
                mean_return: stats.mean_return,
                best_return: ck
                    .best
                    .as_ref()
                    .map_or(stats.best_return, |b| b.return_value),
                exploration_variance: variance,
            });
        }
    }
    progress.finish();

    let final_path = dir.join("final.json");
    let final_evaluation = match std::fs::read_to_string(&final_path) {
        Ok(text) => serde_json::from_str::<FinalEvaluation>(&text)
            .ok()
            .filter(|f| f.iterations == ck.pibb.iteration),
        Err(_) => None,
    };
    let final_evaluation = match final_evaluation {
        Some(f) => f,
        None => {
            let jobs: Vec<EpisodeJob> = (0..FINAL_EVAL_EPISODES)
                .map(|k| {
                    Ok(EpisodeJob::new(
                        template.with_params(&ck.pibb.theta)?,
                        final_seed(seed, k),
                    ))
                })
                .collect::<Result<_, TrainError>>()?;
            let results = backend.run_batch(&jobs)?;
            let f = FinalEvaluation::of(ck.pibb.iteration, results);
            write_atomically(
                &final_path,
                serde_json::to_string_pretty(&f)
                    .expect("serialises")
                    .as_bytes(),
            )?;
            f
        }
    };
    // The best real-gait policy on the same fresh seeds, for choosing what to ship.
    let gait_path = dir.join(BEST_GAIT_EVALUATION);
    let best_gait_evaluation = match &ck.best_gait {
        None => None,
        Some(b) => {
            let done = std::fs::read_to_string(&gait_path)
                .ok()
                .and_then(|t| serde_json::from_str::<FinalEvaluation>(&t).ok())
                .filter(|f| f.iterations == b.iteration);
            match done {
                Some(f) => Some(f),
                None => {
                    let jobs: Vec<EpisodeJob> = (0..FINAL_EVAL_EPISODES)
                        .map(|k| {
                            Ok(EpisodeJob::new(
                                template.with_params(&b.params)?,
                                final_seed(seed, k),
                            ))
                        })
                        .collect::<Result<_, TrainError>>()?;
                    let f = FinalEvaluation::of(b.iteration, backend.run_batch(&jobs)?);
                    write_atomically(
                        &gait_path,
                        serde_json::to_string_pretty(&f)
                            .expect("serialises")
                            .as_bytes(),
                    )?;
                    Some(f)
                }
            }
        }
    };
    Ok(RunSummary {
        dir,
        seed,
        iterations_done: ck.pibb.iteration,
        resumed_from,
        final_evaluation: Some(final_evaluation),
        best_gait_evaluation,
        first_real_gait_iteration: ck.first_real_gait_iteration,
        best_return: ck.best.as_ref().map(|b| b.return_value),
        wall_time_s: ck.wall_time_s,
    })
}

fn history_line(iteration: u64, theta: &[f64]) -> String {
    let mut s = iteration.to_string();
    for v in theta {
        write!(s, ",{v}").expect("writing to a string");
    }
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression: serde_json without `float_roundtrip` parsed some f64 one ulp off, so a
    /// resumed run drifted from the uninterrupted one after a few iterations.
    #[test]
    fn the_progress_line_says_what_the_evaluations_of_theta_found() {
        assert_eq!(gait_note(false, Some((10, 3, 3)), Some(10)), "");
        assert_eq!(gait_note(true, None, None), "  not yet all real");
        assert_eq!(
            gait_note(true, Some((40, 2, 3)), Some(12)),
            "  theta real gait on 2/3 (it 40)  first all real at it 12"
        );
    }

    #[test]
    fn checkpoint_json_reloads_bit_exact() {
        let mut pibb = PiBb::new(cpg_rbf::PiBbSettings::default(), vec![0.0; 0], 3).unwrap();
        pibb.theta = (0..2000)
            .map(|i| (i as f64 * 0.737).sin() * 1e-3 / 7.0)
            .collect();
        for _ in 0..177 {
            pibb.variance *= pibb.settings.decay;
        }
        let ck = Checkpoint {
            experiment: "x".into(),
            seed: 3,
            pibb,
            best: None,
            best_gait: None,
            first_real_gait_iteration: Some(4),
            sim_time_s: 1.0 / 3.0,
            episodes: 1,
            wall_time_s: 0.1,
        };
        let back: Checkpoint = serde_json::from_str(&serde_json::to_string(&ck).unwrap()).unwrap();
        assert_eq!(back, ck, "a checkpoint must reload to the same bits");
    }

    #[test]
    fn cut_csv_drops_uncommitted_and_torn_lines() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("log.csv");
        std::fs::write(&p, "iteration,a\n1,x\n2,y\n3,z\n4,").unwrap();
        let kept = cut_csv(&p, "iteration,a", 2, 2).unwrap();
        assert_eq!(kept, "iteration,a\n1,x\n2,y\n");
        assert_eq!(std::fs::read_to_string(&p).unwrap(), kept);
    }
}

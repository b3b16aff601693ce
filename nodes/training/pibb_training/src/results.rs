//! Reading finished (or running) experiments back: learning curves with standard errors,
//! converged sub-returns, and the results table (paper Figs. 6 and 7, section VII).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use cpg_rbf::{ControllerKind, Policy};

use crate::error::TrainError;
use crate::experiment::{Experiment, InitialPolicy};
use crate::run::{FinalEvaluation, LOG_HEADER};

/// One logged iteration of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct LogRow {
    pub iteration: u64,
    pub mean_return: f64,
    pub best_return: f64,
    pub distance_m: f64,
    /// theta's evaluation this iteration (`None` when it was not evaluated): mean return,
    /// and the fraction of its episodes with the "real gait" verdict.
    pub policy_return: Option<f64>,
    pub policy_real_gait: Option<f64>,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
}

/// One repeat of an experiment as found on disk.
#[derive(Debug, Clone)]
pub struct RunData {
    pub dir: PathBuf,
    pub seed: u64,
    pub log: Vec<LogRow>,
    pub final_evaluation: Option<FinalEvaluation>,
    /// The run's best real-gait policy on the final evaluation's seeds (`best_gait.json`).
    pub best_gait_evaluation: Option<FinalEvaluation>,
    /// theta snapshots (iteration, parameters) for Fig. 8.
    pub history: Vec<(u64, Vec<f64>)>,
}

/// An experiment with its runs.
#[derive(Debug, Clone)]
pub struct ExperimentData {
    pub experiment: Experiment,
    pub runs: Vec<RunData>,
}

impl ExperimentData {
    /// How the experiment is labelled in figures: the encoding, "cpg_only", "+ prior".
    pub fn label(&self) -> String {
        let e = &self.experiment;
        let mut label = match e.controller {
            ControllerKind::CpgRbf => e.encoding.as_str().replace("semi_indirect", "s-indirect"),
            ControllerKind::CpgOnly => "cpg only".to_string(),
        };
        if matches!(e.initial_policy, InitialPolicy::File(_)) {
            label.push_str(" + prior");
        }
        label
    }

    /// Iterations logged by every run.
    pub fn common_iterations(&self) -> usize {
        self.runs.iter().map(|r| r.log.len()).min().unwrap_or(0)
    }

    /// Per iteration: (iteration, mean over runs of the rollouts' mean return, standard error).
    pub fn learning_curve(&self) -> Vec<(u64, f64, f64)> {
        (0..self.common_iterations())
            .map(|i| {
                let values: Vec<f64> = self.runs.iter().map(|r| r.log[i].mean_return).collect();
                let (m, se) = mean_se(&values);
                (self.runs[0].log[i].iteration, m, se)
            })
            .collect()
    }

    /// Per evaluated iteration logged by every run: (iterations done before the
    /// evaluation, fraction of runs whose theta got the "real gait" verdict on every
    /// evaluation episode). The learning curve of the verdict.
    pub fn real_gait_curve(&self) -> Vec<(u64, f64)> {
        (0..self.common_iterations())
            .filter_map(|i| {
                let values: Option<Vec<f64>> = self
                    .runs
                    .iter()
                    .map(|r| r.log[i].policy_real_gait)
                    .collect();
                let values = values?;
                let passed = values.iter().filter(|&&v| v >= 1.0).count();
                Some((
                    self.runs[0].log[i].iteration - 1,
                    passed as f64 / values.len().max(1) as f64,
                ))
            })
            .collect()
    }

    /// A policy of this experiment with the given parameters (for trajectories).
    pub fn policy_with(
        &self,
        robot: &robot_model::RobotModel,
        params: &[f64],
    ) -> Result<Policy, TrainError> {
        let template = self
            .experiment
            .initial_policy(robot, self.experiment.seed)?;
        Ok(template.with_params(params)?)
    }
}

/// Mean and standard error of the mean (0 for fewer than two values).
pub fn mean_se(values: &[f64]) -> (f64, f64) {
    let n = values.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return (mean, 0.0);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    (mean, (var / n as f64).sqrt())
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> TrainError + '_ {
    move |source| TrainError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn parse_log(path: &Path) -> Result<Vec<LogRow>, TrainError> {
    let text = std::fs::read_to_string(path).map_err(io(path))?;
    let columns: Vec<&str> = LOG_HEADER.split(',').collect();
    let col = |name: &str| {
        columns
            .iter()
            .position(|c| *c == name)
            .expect("a log column")
    };
    let (it, mean, best, dist, sim, wall) = (
        col("iteration"),
        col("mean_return"),
        col("best_return"),
        col("distance_m"),
        col("sim_time_s"),
        col("wall_time_s"),
    );
    let (policy_return, policy_real_gait) = (col("policy_return"), col("policy_real_gait"));
    let mut rows = Vec::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != columns.len() {
            continue; // a torn last line of a running or killed run
        }
        let num = |i: usize| -> Result<f64, TrainError> {
            f[i].parse::<f64>().map_err(|e| TrainError::Parse {
                path: path.to_path_buf(),
                message: format!("line {}: column {}: {e}", n + 1, columns[i]),
            })
        };
        let optional = |i: usize| -> Result<Option<f64>, TrainError> {
            if f[i].is_empty() {
                Ok(None)
            } else {
                num(i).map(Some)
            }
        };
        rows.push(LogRow {
            iteration: num(it)? as u64,
            mean_return: num(mean)?,
            best_return: num(best)?,
            distance_m: num(dist)?,
            policy_return: optional(policy_return)?,
            policy_real_gait: optional(policy_real_gait)?,
            sim_time_s: num(sim)?,
            wall_time_s: num(wall)?,
        });
    }
    Ok(rows)
}

fn parse_history(path: &Path) -> Vec<(u64, Vec<f64>)> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Vec::new();
    };
    let width = text.lines().next().map_or(0, |h| h.split(',').count());
    text.lines()
        .skip(1)
        .filter_map(|line| {
            let f: Vec<f64> = line
                .split(',')
                .map(|v| v.parse::<f64>())
                .collect::<Result<_, _>>()
                .ok()?;
            (f.len() == width && width > 1).then(|| (f[0] as u64, f[1..].to_vec()))
        })
        .collect()
}

/// Reads every experiment under `runs_dir` (folders holding `seed_*/experiment.yaml`).
pub fn read_runs(runs_dir: &Path) -> Result<Vec<ExperimentData>, TrainError> {
    let mut out = Vec::new();
    let mut entries: Vec<PathBuf> = std::fs::read_dir(runs_dir)
        .map_err(io(runs_dir))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    entries.sort();
    for exp_dir in entries {
        let mut seeds: Vec<PathBuf> = std::fs::read_dir(&exp_dir)
            .map_err(io(&exp_dir))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.join("experiment.yaml").is_file() && p.join("log.csv").is_file())
            .collect();
        seeds.sort();
        let mut experiment: Option<Experiment> = None;
        let mut runs = Vec::new();
        for dir in seeds {
            let exp_path = dir.join("experiment.yaml");
            let text = std::fs::read_to_string(&exp_path).map_err(io(&exp_path))?;
            let e: Experiment = serde_yaml::from_str(&text).map_err(|e| TrainError::Parse {
                path: exp_path.clone(),
                message: e.to_string(),
            })?;
            let seed = dir
                .file_name()
                .and_then(|n| n.to_str())
                .and_then(|n| n.strip_prefix("seed_"))
                .and_then(|n| n.parse().ok())
                .unwrap_or(e.seed);
            let final_evaluation = std::fs::read_to_string(dir.join("final.json"))
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok());
            let best_gait_evaluation =
                std::fs::read_to_string(dir.join(crate::run::BEST_GAIT_EVALUATION))
                    .ok()
                    .and_then(|t| serde_json::from_str(&t).ok());
            runs.push(RunData {
                log: parse_log(&dir.join("log.csv"))?,
                history: parse_history(&dir.join("history.csv")),
                final_evaluation,
                best_gait_evaluation,
                seed,
                dir,
            });
            experiment.get_or_insert(e);
        }
        if let Some(experiment) = experiment {
            out.push(ExperimentData { experiment, runs });
        }
    }
    Ok(out)
}

/// The converged numbers of one experiment, mean and standard error over its repeats.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub repeats: usize,
    pub finished: usize,
    pub iterations: usize,
    pub final_return: (f64, f64),
    pub velocity_m_s: (f64, f64),
    pub instability: (f64, f64),
    pub collision: (f64, f64),
    pub slippage: (f64, f64),
    pub body_contact: (f64, f64),
    pub cost_of_transport: (f64, f64),
    /// Iterations until the smoothed curve reaches 90 % of its improvement.
    pub iterations_to_90: (f64, f64),
    /// The same as simulated rollout time (K rollouts x episode length), minutes.
    pub sim_minutes_to_90: (f64, f64),
    /// Wall time of an iteration, s: the median over each repeat's iterations (a run
    /// paused or sharing the machine for a while does not move it), averaged over repeats.
    pub wall_s_per_iteration: f64,
}

/// The gait numbers of one experiment (mean and standard error over repeats, of each
/// repeat's mean over its final episodes).
#[derive(Debug, Clone, PartialEq)]
pub struct GaitSummary {
    /// The last policy theta: fraction of its final episodes with the "real gait" verdict.
    pub final_real_gait: (f64, f64),
    pub body_contact: (f64, f64),
    pub body_height_min_m: (f64, f64),
    pub roll_p95_rad: (f64, f64),
    pub pitch_p95_rad: (f64, f64),
    pub at_limit: (f64, f64),
    pub rate_limited: (f64, f64),
    /// Smallest and largest duty factor of any counted leg, over the final episodes.
    pub duty_factor_range: Option<(f64, f64)>,
    /// Left/right phase offsets (periods), mean over pairs and episodes.
    pub pair_phase: (f64, f64),
    /// Repeats whose theta got the verdict at some evaluation, and the iterations done
    /// when it first did (median over those repeats).
    pub repeats_with_real_gait: usize,
    pub first_real_gait_median: Option<f64>,
    /// The policy to ship (see [`policy_to_ship`]): is it a real gait, its real-gait
    /// fraction, return and velocity on the final episodes.
    pub shipped_real: bool,
    pub shipped_real_gait: f64,
    pub shipped_return: f64,
    pub shipped_velocity_m_s: f64,
}

/// The "shipped" column: "-" while no repeat has finished.
fn shipped_cell(g: &GaitSummary) -> String {
    if g.shipped_return.is_nan() {
        return "-".into();
    }
    format!(
        "{}{:.0} %, {:.3}, {:.3}",
        if g.shipped_real { "" } else { "NO REAL GAIT " },
        100.0 * g.shipped_real_gait,
        g.shipped_return,
        g.shipped_velocity_m_s
    )
}

/// Iterations done when a run's theta first got the verdict on every evaluation episode.
pub fn first_real_gait(log: &[LogRow]) -> Option<u64> {
    log.iter()
        .find(|r| r.policy_real_gait.is_some_and(|g| g >= 1.0))
        .map(|r| r.iteration - 1)
}

pub fn summarize_gait(e: &ExperimentData) -> GaitSummary {
    let finals: Vec<&FinalEvaluation> = e
        .runs
        .iter()
        .filter_map(|r| r.final_evaluation.as_ref())
        .collect();
    let per_run = |f: &dyn Fn(&cpg_rbf::GaitReport) -> f64| -> (f64, f64) {
        let values: Vec<f64> = finals
            .iter()
            .filter(|fe| !fe.gaits.is_empty())
            .map(|fe| fe.gaits.iter().map(f).sum::<f64>() / fe.gaits.len() as f64)
            .collect();
        mean_se(&values)
    };
    let duties: Vec<f64> = finals
        .iter()
        .flat_map(|fe| fe.gaits.iter())
        .flat_map(|g| g.duty_factors.iter().map(|d| d.duty_factor))
        .collect();
    let duty_factor_range = (!duties.is_empty()).then(|| {
        (
            duties.iter().copied().fold(f64::INFINITY, f64::min),
            duties.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    });
    let firsts: Vec<u64> = e
        .runs
        .iter()
        .filter_map(|r| first_real_gait(&r.log))
        .collect();
    let first_real_gait_median = (!firsts.is_empty()).then(|| {
        let mut v = firsts.clone();
        v.sort_unstable();
        let n = v.len();
        if n % 2 == 1 {
            v[n / 2] as f64
        } else {
            (v[n / 2 - 1] + v[n / 2]) as f64 / 2.0
        }
    });
    let shipped = crate::ship::shipped_as_exported(e);
    GaitSummary {
        final_real_gait: mean_se(
            &finals
                .iter()
                .map(|f| f.real_gait_fraction)
                .collect::<Vec<_>>(),
        ),
        body_contact: per_run(&|g| g.body_ground_contact),
        body_height_min_m: per_run(&|g| g.body_height_min_m),
        roll_p95_rad: per_run(&|g| g.roll_p95_rad),
        pitch_p95_rad: per_run(&|g| g.pitch_p95_rad),
        at_limit: per_run(&|g| g.at_limit),
        rate_limited: per_run(&|g| g.rate_limited),
        duty_factor_range,
        pair_phase: per_run(&|g| {
            let v: Vec<f64> = g
                .pair_phases
                .iter()
                .filter_map(|p| p.offset_periods)
                .collect();
            if v.is_empty() {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        }),
        repeats_with_real_gait: firsts.len(),
        first_real_gait_median,
        shipped_real: shipped.as_ref().is_some_and(|s| s.1),
        shipped_real_gait: shipped
            .as_ref()
            .map_or(f64::NAN, |s| s.0.evaluation.real_gait_fraction),
        shipped_return: shipped
            .as_ref()
            .map_or(f64::NAN, |s| s.0.evaluation.mean_return),
        shipped_velocity_m_s: shipped
            .as_ref()
            .map_or(f64::NAN, |s| s.0.evaluation.mean_velocity_m_s),
    }
}

/// The return 90 % of the way from a run's first iteration to its final level (mean of the
/// last 10 iterations), with that final level; None for fewer than 2 iterations.
fn ninety_percent_level(log: &[LogRow]) -> Option<(f64, f64)> {
    if log.len() < 2 {
        return None;
    }
    let start = log[0].mean_return;
    let tail = &log[log.len().saturating_sub(10)..];
    let end = tail.iter().map(|l| l.mean_return).sum::<f64>() / tail.len() as f64;
    Some((start + 0.9 * (end - start), end - start))
}

/// First iteration at which a run's curve (moving average over 5 iterations) reaches 90 %
/// of the way from its first iteration to its final level (mean of the last 10).
pub fn iterations_to_90(log: &[LogRow]) -> Option<u64> {
    let (level, gain) = ninety_percent_level(log)?;
    if gain <= 0.0 {
        return None;
    }
    first_iteration_reaching(log, level)
}

/// First iteration at which a run's curve (moving average over 5 iterations) reaches
/// `target_return`.
pub fn first_iteration_reaching(log: &[LogRow], target_return: f64) -> Option<u64> {
    let r: Vec<f64> = log.iter().map(|l| l.mean_return).collect();
    (0..r.len())
        .find(|&i| {
            let w = &r[i.saturating_sub(4)..=i];
            w.iter().sum::<f64>() / w.len() as f64 >= target_return
        })
        .map(|i| log[i].iteration)
}

/// How much faster a run started from prior knowledge (a policy file) gets to where the same
/// experiment from a random start ends (paper VI-B-2, MORF-D from MORF's policy).
#[derive(Debug, Clone, PartialEq)]
pub struct PriorSpeedup {
    pub prior: String,
    pub scratch: String,
    /// 90 % of the way from the from-scratch runs' first iteration to their final level
    /// (mean of the last 10 iterations), averaged over the from-scratch runs.
    pub target_return: f64,
    /// Per run, the first iteration reaching the target (None: never).
    pub prior_iterations: Vec<Option<u64>>,
    pub scratch_iterations: Vec<Option<u64>>,
}

impl PriorSpeedup {
    /// Median iterations from scratch / median iterations with the prior (runs that never
    /// reach the target count as their full length).
    pub fn ratio_of_medians(&self, prior_len: u64, scratch_len: u64) -> f64 {
        let median = |v: &[Option<u64>], len: u64| -> f64 {
            let mut x: Vec<f64> = v.iter().map(|i| i.unwrap_or(len) as f64).collect();
            x.sort_by(f64::total_cmp);
            match x.len() {
                0 => f64::NAN,
                n if n % 2 == 1 => x[n / 2],
                n => 0.5 * (x[n / 2 - 1] + x[n / 2]),
            }
        };
        median(&self.scratch_iterations, scratch_len) / median(&self.prior_iterations, prior_len)
    }
}

/// Pairs every prior-knowledge experiment with its from-scratch twin (same robot,
/// controller and encoding, random start) and measures the speed-up.
pub fn prior_speedups(experiments: &[ExperimentData]) -> Vec<PriorSpeedup> {
    let mut out = Vec::new();
    for p in experiments {
        let pe = &p.experiment;
        if !matches!(pe.initial_policy, InitialPolicy::File(_)) {
            continue;
        }
        let Some(s) = experiments.iter().find(|s| {
            let se = &s.experiment;
            matches!(se.initial_policy, InitialPolicy::Random)
                && se.robot == pe.robot
                && se.controller == pe.controller
                && se.encoding == pe.encoding
        }) else {
            continue;
        };
        let levels: Vec<f64> = s
            .runs
            .iter()
            .filter_map(|r| ninety_percent_level(&r.log).map(|(level, _)| level))
            .collect();
        if levels.is_empty() {
            continue;
        }
        let target_return = levels.iter().sum::<f64>() / levels.len() as f64;
        let reach = |e: &ExperimentData| -> Vec<Option<u64>> {
            e.runs
                .iter()
                .map(|r| first_iteration_reaching(&r.log, target_return))
                .collect()
        };
        out.push(PriorSpeedup {
            prior: pe.name.clone(),
            scratch: s.experiment.name.clone(),
            target_return,
            prior_iterations: reach(p),
            scratch_iterations: reach(s),
        });
    }
    out
}

pub fn summarize(e: &ExperimentData) -> Summary {
    let finals: Vec<&FinalEvaluation> = e
        .runs
        .iter()
        .filter_map(|r| r.final_evaluation.as_ref())
        .collect();
    let per_run = |f: fn(&cpg_rbf::EpisodeScore) -> Option<f64>| -> (f64, f64) {
        let values: Vec<f64> = finals
            .iter()
            .filter_map(|fe| {
                let v: Vec<f64> = fe.episodes.iter().filter_map(f).collect();
                (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
            })
            .collect();
        mean_se(&values)
    };
    let to_90: Vec<f64> = e
        .runs
        .iter()
        .filter_map(|r| iterations_to_90(&r.log).map(|i| i as f64))
        .collect();
    let rollout_minutes =
        e.experiment.pibb.rollouts as f64 * e.experiment.episode.duration_s / 60.0;
    let (it90, it90_se) = mean_se(&to_90);
    let wall: Vec<f64> = e
        .runs
        .iter()
        .filter(|r| !r.log.is_empty())
        .map(|r| median_iteration_wall_s(&r.log))
        .collect();
    Summary {
        repeats: e.runs.len(),
        finished: finals.len(),
        iterations: e.common_iterations(),
        final_return: per_run(|s| Some(s.return_value)),
        velocity_m_s: per_run(|s| Some(s.velocity_m_s)),
        instability: per_run(|s| Some(s.instability)),
        collision: per_run(|s| Some(s.collision)),
        slippage: per_run(|s| Some(s.slippage)),
        body_contact: per_run(|s| Some(s.body_contact)),
        cost_of_transport: per_run(|s| s.cost_of_transport),
        iterations_to_90: (it90, it90_se),
        sim_minutes_to_90: (it90 * rollout_minutes, it90_se * rollout_minutes),
        wall_s_per_iteration: mean_se(&wall).0,
    }
}

fn pm((m, se): (f64, f64), digits: usize) -> String {
    if m.is_nan() {
        "-".into()
    } else {
        format!("{m:.digits$} ± {se:.digits$}")
    }
}

/// The results table (markdown), one section per robot.
pub fn results_table(experiments: &[ExperimentData]) -> String {
    let mut by_robot: BTreeMap<String, Vec<&ExperimentData>> = BTreeMap::new();
    for e in experiments {
        by_robot
            .entry(e.experiment.robot.clone())
            .or_default()
            .push(e);
    }
    let mut s = String::new();
    writeln!(
        s,
        "Mean ± standard error over repeats. Final numbers: the last policy (theta) evaluated \
         on {} fresh episodes per repeat. \"To 90 %\": first iteration at which the 5-iteration \
         moving average of the rollouts' mean return covers 90 % of the way from iteration 1 \
         to the mean of the last 10 iterations; simulated minutes count K rollouts x episode \
         length per iteration, as the paper does.\n",
        crate::run::FINAL_EVAL_EPISODES
    )
    .expect("string");
    for (robot, list) in by_robot {
        writeln!(s, "### {robot}\n").expect("string");
        writeln!(
            s,
            "| experiment | runs (done) | iterations | final return | velocity (m/s) | instability | collision | slippage | body contact | COT | iterations to 90 % | sim. minutes to 90 % | wall s / iteration (median) |"
        )
        .expect("string");
        writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|---|").expect("string");
        for e in list {
            let m = summarize(e);
            writeln!(
                s,
                "| {} ({}) | {} ({}) | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.2} |",
                e.label(),
                e.experiment.name,
                m.repeats,
                m.finished,
                m.iterations,
                pm(m.final_return, 3),
                pm(m.velocity_m_s, 3),
                pm(m.instability, 3),
                pm(m.collision, 3),
                pm(m.slippage, 3),
                pm(m.body_contact, 3),
                pm(m.cost_of_transport, 2),
                pm(m.iterations_to_90, 1),
                pm(m.sim_minutes_to_90, 1),
                m.wall_s_per_iteration
            )
            .expect("string");
        }
        s.push('\n');
    }
    writeln!(
        s,
        "### Gaits\n\nWhat the learned gaits are made of (README, \"Real gait\"): for the last \
         policy, mean ± standard error over repeats of each repeat's mean over its {} final \
         episodes; \"real gait\": fraction of those episodes with the verdict. \"Found\": \
         repeats whose theta got the verdict on all its evaluation episodes at some \
         evaluation (every `evaluate_every` iterations), with the median iterations done \
         when it first did. \"Shipped\": the policy `cpg-rbf export-policies` writes to \
         config/policies (of the repeats' candidates real on at least half of their final \
         episodes, the one that keeps the verdict on most episodes also under the physics \
         variations and replayed in MuJoCo, else the last policy with the best final \
         return), on the same final episodes.\n",
        crate::run::FINAL_EVAL_EPISODES
    )
    .expect("string");
    writeln!(
        s,
        "| experiment | real gait (last) | body contact | min body height (m) | p95 roll (rad) | p95 pitch (rad) | joints at a limit | rate-limited | duty factors | L/R phase (periods) | found (first, median it.) | shipped: real gait, return, velocity (m/s) |"
    )
    .expect("string");
    writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|").expect("string");
    for e in experiments {
        let g = summarize_gait(e);
        writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {}/{} ({}) | {} |",
            e.experiment.name,
            pm(g.final_real_gait, 2),
            pm(g.body_contact, 3),
            pm(g.body_height_min_m, 3),
            pm(g.roll_p95_rad, 2),
            pm(g.pitch_p95_rad, 2),
            pm(g.at_limit, 3),
            pm(g.rate_limited, 3),
            g.duty_factor_range
                .map_or("-".into(), |(lo, hi)| format!("{lo:.2}..{hi:.2}")),
            pm(g.pair_phase, 2),
            g.repeats_with_real_gait,
            e.runs.len(),
            g.first_real_gait_median
                .map_or("-".into(), |m| format!("{m:.0}")),
            shipped_cell(&g)
        )
        .expect("string");
    }
    s.push('\n');
    let speedups = prior_speedups(experiments);
    if !speedups.is_empty() {
        writeln!(
            s,
            "### Prior knowledge\n\nIterations until the 5-iteration moving average reaches the \
             from-scratch runs' 90 % level (90 % of the way from their iteration 1 to their \
             final level), per repeat; \"-\": not reached.\n\n\
             | prior-knowledge run | from scratch | target return | iterations, prior | \
             iterations, from scratch | speed-up (ratio of medians) |\n|---|---|---|---|---|---|"
        )
        .expect("string");
        let len = |name: &str| {
            experiments
                .iter()
                .find(|e| e.experiment.name == name)
                .map_or(0, |e| e.common_iterations() as u64)
        };
        let list = |v: &[Option<u64>]| {
            v.iter()
                .map(|i| i.map_or("-".to_string(), |i| i.to_string()))
                .collect::<Vec<_>>()
                .join(", ")
        };
        for p in speedups {
            writeln!(
                s,
                "| {} | {} | {:.3} | {} | {} | {:.1}x |",
                p.prior,
                p.scratch,
                p.target_return,
                list(&p.prior_iterations),
                list(&p.scratch_iterations),
                p.ratio_of_medians(len(&p.prior), len(&p.scratch))
            )
            .expect("string");
        }
        s.push('\n');
    }
    s
}

/// The median wall time of one iteration of a run, s (the log's `wall_time_s` is the
/// run's total at each iteration, counted on across resumes).
fn median_iteration_wall_s(log: &[LogRow]) -> f64 {
    let mut before = 0.0;
    let steps: Vec<f64> = log
        .iter()
        .map(|l| {
            let step = l.wall_time_s - before;
            before = l.wall_time_s;
            step
        })
        .collect();
    sample_stats::median(&steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_iterations_wall_time_is_the_median_so_a_pause_does_not_count() {
        // 0.5 s per iteration, and a 600-s pause (SIGSTOP) before iteration 7.
        let log: Vec<LogRow> = (1..=10u64)
            .map(|i| LogRow {
                wall_time_s: 0.5 * i as f64 + if i >= 7 { 600.0 } else { 0.0 },
                ..row(i, 0.0)
            })
            .collect();
        assert!((median_iteration_wall_s(&log) - 0.5).abs() < 1e-12);
    }

    fn row(i: u64, r: f64) -> LogRow {
        LogRow {
            iteration: i,
            mean_return: r,
            best_return: r,
            distance_m: 0.0,
            policy_return: None,
            policy_real_gait: None,
            sim_time_s: 0.0,
            wall_time_s: 0.0,
        }
    }

    #[test]
    fn speed_up_is_the_ratio_of_median_iterations() {
        let p = PriorSpeedup {
            prior: "p".into(),
            scratch: "s".into(),
            target_return: 1.0,
            prior_iterations: vec![Some(10), Some(30), None],
            scratch_iterations: vec![Some(90), Some(60), Some(120)],
        };
        // medians: prior 30 (None counts as its 50 iterations), scratch 90
        assert_eq!(p.ratio_of_medians(50, 350), 3.0);
        let log: Vec<LogRow> = (1..=20).map(|i| row(i, i as f64)).collect();
        // moving average of 5 reaches 10 at iteration 12 (mean of 8..=12)
        assert_eq!(first_iteration_reaching(&log, 10.0), Some(12));
        assert_eq!(first_iteration_reaching(&log, 100.0), None);
    }

    #[test]
    fn mean_and_standard_error() {
        let (m, se) = mean_se(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, 2.5);
        // sample sd = 1.29099, se = sd / 2
        assert!((se - 0.645497).abs() < 1e-6);
        assert_eq!(mean_se(&[3.0]), (3.0, 0.0));
    }

    #[test]
    fn ninety_percent_of_a_saturating_curve() {
        // r(i) = 1 - exp(-i / 10): 90 % of the way from r(1) to ~1 is reached near i = 23
        // (later by the moving average's lag of 2 iterations).
        let log: Vec<LogRow> = (1..=200)
            .map(|i| row(i, 1.0 - (-(i as f64) / 10.0).exp()))
            .collect();
        let it = iterations_to_90(&log).unwrap();
        assert!((24..=27).contains(&it), "{it}");
        let flat: Vec<LogRow> = (1..=20).map(|i| row(i, 0.5)).collect();
        assert_eq!(
            iterations_to_90(&flat),
            None,
            "no improvement, no 90 % point"
        );
    }
}

#![doc = include_str!("../README.md")]

mod episode;
mod figures;
mod sim2sim;
mod trajectories;

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand, ValueEnum};
use cpg_rbf::{ControllerKind, Encoding};

use trajectories::PolicySource;

#[derive(Debug, Parser)]
#[command(
    name = "cpg-rbf",
    version,
    about = "CPG-RBF locomotion: trajectories, episodes, PI^BB training"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// List the robot folders that can be loaded.
    Robots,
    /// Train policies with PI^BB: every repeat of each experiment file, resuming where a
    /// previous (killed) start stopped. Runs go to <runs>/<experiment>/seed_<seed>/.
    Train {
        /// Experiment files (config/experiments/*.yaml).
        #[arg(required = true)]
        experiments: Vec<PathBuf>,
        /// Folder of the runs.
        #[arg(long, default_value = "runs")]
        runs: PathBuf,
        /// Threads for the rollouts of an iteration (0 = all cores; more than the cores are
        /// capped at them; at most 1024).
        #[arg(long, default_value_t = 0, value_parser = parse_threads)]
        threads: usize,
        /// Override the experiment's iterations (1..=100000).
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..=pibb_training::MAX_ITERATIONS))]
        iterations: Option<u64>,
        /// Override the experiment's repeats (1..=1000).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=i64::from(pibb_training::MAX_REPEATS)))]
        repeats: Option<u32>,
        /// Override the experiment's first seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Plain progress lines even on a terminal.
        #[arg(long)]
        plain: bool,
        /// No progress output.
        #[arg(long, conflicts_with = "plain")]
        quiet: bool,
        /// Stop after this many iterations of this start (as if killed; for testing resume).
        #[arg(long, hide = true, value_parser = clap::value_parser!(u64).range(1..=pibb_training::MAX_ITERATIONS))]
        stop_after: Option<u64>,
    },
    /// Run one simulated episode of a policy; print the result as JSON and (with --plot)
    /// plot body path, height, attitude, foot contacts and one leg's joints.
    Episode {
        /// Policy file.
        policy: PathBuf,
        /// Robot folder name (default: the policy's robot).
        #[arg(long)]
        robot: Option<String>,
        /// Episode seed (the CPG's random start phase).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Counted episode length, s (at most 3600).
        #[arg(long, default_value_t = 5.0, value_parser = parse_episode_s)]
        duration_s: f64,
        /// Write episode.png / episode.svg into this folder.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Figures and the results table of training runs: Fig. 6 (learning curves), Fig. 7
    /// (converged sub-returns, COT), Fig. 8 (learned trajectories), results.md.
    Figures {
        /// Folder of the runs.
        #[arg(long, default_value = "runs")]
        runs: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out/figures")]
        out: PathBuf,
        /// Experiments to draw Fig. 8 for (default: every experiment with a history).
        #[arg(long)]
        fig8: Vec<String>,
    },
    /// Copy the policy worth shipping of each experiment to <out>/<experiment>.yaml: of
    /// every repeat's best real-gait and last policy real on at least half of its fresh
    /// final episodes, the one that keeps the verdict on most episodes when also run under
    /// the physics variations (step halved, contacts x2, friction 0.6/1.2, mass -/+10 %)
    /// and replayed in MuJoCo (--second-engine), then the highest return; else the last
    /// policy with the best final return.
    ExportPolicies {
        #[arg(long, default_value = "runs")]
        runs: PathBuf,
        #[arg(long, default_value = "config/policies")]
        out: PathBuf,
        /// Only these experiments (default: all).
        #[arg(long)]
        experiment: Vec<String>,
        /// Threads for the physics-variation episodes (0 = every core).
        #[arg(long, default_value_t = 0, value_parser = parse_threads)]
        threads: usize,
        /// Replay the real candidates' fresh episodes in MuJoCo too, their verdicts counted
        /// with the others (needs a Python with mujoco: $CPG_RBF_SIM_PYTHON or .venv-sim, see
        /// tests/python/sim_requirements.txt). auto: when such a Python is found (the
        /// policy's note says which was used).
        #[arg(long, value_enum, default_value_t = SecondEngine::Auto)]
        second_engine: SecondEngine,
    },
    /// Is each policy a real gait, and the same one in MuJoCo? Runs every policy for
    /// `--seeds` episodes in rapier and, with the same joint targets, in MuJoCo on the same
    /// URDF and servo model; prints distances, their ratio and the "real gait" verdicts
    /// (needs a Python with `mujoco`: $CPG_RBF_SIM_PYTHON or .venv-sim, see
    /// tests/python/sim_requirements.txt; without one only rapier runs).
    Sim2sim {
        /// Policy files (default: every config/policies/*.yaml).
        policies: Vec<PathBuf>,
        /// Episodes (seeds 0..N) per policy and engine (1..=1000).
        #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000))]
        seeds: u64,
        /// Also the verdict in rapier with the physics step halved, contact stiffness x2,
        /// friction 0.6 and 1.2, link masses -10 % and +10 %.
        #[arg(long)]
        robustness: bool,
        /// Run rapier only, even if MuJoCo is available.
        #[arg(long)]
        no_mujoco: bool,
        /// Write every episode's numbers and gait report as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Write a policy's joint trajectories, CPG outputs and RBF activations as CSV and plots.
    Trajectories {
        /// Policy file; without it, a fresh random policy (the paper's initial policy).
        #[arg(long)]
        policy: Option<PathBuf>,
        /// Robot folder name (default: the policy's robot, else morf).
        #[arg(long)]
        robot: Option<String>,
        /// Encoding of the random policy.
        #[arg(long, default_value = "indirect")]
        encoding: String,
        /// Controller of the random policy (cpg_rbf or cpg_only).
        #[arg(long, default_value = "cpg_rbf")]
        controller: String,
        /// Seed of the random policy.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// How many CPG periods to record (at most 1000).
        #[arg(long, default_value_t = 1.0, value_parser = parse_periods)]
        periods: f64,
        /// Output folder (default: out/trajectories/<robot>_<encoding>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// `export-policies --second-engine`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum SecondEngine {
    /// MuJoCo when a Python with it is found, else rapier only.
    Auto,
    /// MuJoCo, an error when no Python with it is found.
    Mujoco,
    /// rapier only.
    None,
}

/// `--threads`: 0 (every core) up to `MAX_THREADS` (above the cores: capped at them).
fn parse_threads(s: &str) -> std::result::Result<usize, String> {
    let n: usize = s.trim().parse().map_err(|e| format!("{e}"))?;
    pibb_training::check_threads(n).map_err(|e| match e {
        pibb_training::TrainError::InvalidSetting { reason, .. } => reason,
        other => other.to_string(),
    })?;
    Ok(n)
}

/// A finite number in (0, max].
fn positive_at_most(s: &str, max: f64) -> std::result::Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() && v > 0.0 && v <= max {
        Ok(v)
    } else {
        Err(format!("{v} is not in (0, {max}]"))
    }
}

fn parse_episode_s(s: &str) -> std::result::Result<f64, String> {
    positive_at_most(s, legged_sim::MAX_EPISODE_S)
}

fn parse_periods(s: &str) -> std::result::Result<f64, String> {
    positive_at_most(s, trajectories::MAX_PERIODS)
}

fn main() {
    if let Err(e) = run(Cli::parse()) {
        eprintln!("error: {}", error_chain(&e));
        std::process::exit(1);
    }
}

/// The error and its causes, each cause once: the libraries' errors already show their
/// source in their own message ("file: reason"), so a cause that is already in the text is
/// not repeated.
fn error_chain(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let c = cause.to_string();
        if !text.contains(&c) {
            if !text.is_empty() {
                text.push_str(": ");
            }
            text.push_str(&c);
        }
    }
    text
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Robots => {
            for name in robot_model::available_robots() {
                match robot_model::RobotModel::load_by_name(&name) {
                    Ok(r) => println!(
                        "{name:10} {} legs, {} joints, {:.2} kg  ({})",
                        r.spec.legs.len(),
                        r.spec.num_joints(),
                        r.mass_kg,
                        r.config_path.display()
                    ),
                    Err(e) => println!("{name:10} does not load: {e}"),
                }
            }
            Ok(())
        }
        Command::Train {
            experiments,
            runs,
            threads,
            iterations,
            repeats,
            seed,
            plain,
            quiet,
            stop_after,
        } => {
            let opts = pibb_training::RunOptions {
                runs_dir: runs,
                progress: if quiet {
                    pibb_training::ProgressMode::Quiet
                } else if plain {
                    pibb_training::ProgressMode::Plain
                } else {
                    pibb_training::ProgressMode::Auto
                },
                stop_after,
                observer: None,
            };
            let cores = pibb_training::cores();
            if threads > cores {
                eprintln!("note: --threads {threads} capped at the {cores} cores of this machine");
            }
            for path in experiments {
                let mut exp = pibb_training::Experiment::load(&path)?;
                exp.iterations = iterations.unwrap_or(exp.iterations);
                exp.repeats = repeats.unwrap_or(exp.repeats);
                exp.seed = seed.unwrap_or(exp.seed);
                exp.validate().map_err(|e| e.in_file(&path))?;
                for run in pibb_training::train(&exp, &opts, threads)? {
                    let fin = run.final_evaluation.as_ref();
                    // The verdict of a final evaluation: real gait on k of its n episodes.
                    let verdict = |f: &pibb_training::FinalEvaluation| {
                        let real = f.gaits.iter().filter(|g| g.real_gait).count();
                        format!("{real}/{}", f.episodes.len())
                    };
                    println!(
                        "{}: {} iterations{}, final return {}, velocity {} m/s, real gait {}, best real-gait theta {}, best rollout {}, wall {:.1} s",
                        run.dir.display(),
                        run.iterations_done,
                        if run.resumed_from > 0 {
                            format!(" (resumed at {})", run.resumed_from)
                        } else {
                            String::new()
                        },
                        fin.map_or("-".into(), |f| format!("{:.3}", f.mean_return)),
                        fin.map_or("-".into(), |f| format!("{:.3}", f.mean_velocity_m_s)),
                        fin.map_or("-".into(), verdict),
                        run.best_gait_evaluation
                            .as_ref()
                            .map_or("none".into(), |b| format!(
                                "(it {}) {}",
                                b.iterations,
                                verdict(b)
                            )),
                        run.best_return.map_or("-".into(), |b| format!("{b:.3}")),
                        run.wall_time_s
                    );
                }
            }
            Ok(())
        }
        Command::Episode {
            policy,
            robot,
            seed,
            duration_s,
            plot,
        } => {
            let robot = match robot {
                Some(r) => r,
                None => cpg_rbf::Policy::load(&policy)?.robot,
            };
            let model = robot_model::RobotModel::load_by_name(&robot)?;
            let out = episode::run(&model, &policy, seed, duration_s, plot.as_deref())?;
            println!("{}", serde_json::to_string_pretty(&out.result)?);
            for f in out.plots {
                eprintln!("  wrote {}", f.display());
            }
            Ok(())
        }
        Command::ExportPolicies {
            runs,
            out,
            experiment,
            threads,
            second_engine,
        } => {
            let python = match second_engine {
                SecondEngine::None => None,
                SecondEngine::Auto | SecondEngine::Mujoco => {
                    let p = legged_sim::mujoco::python();
                    if p.is_none() {
                        let what = legged_sim::mujoco::python_not_found();
                        if second_engine == SecondEngine::Mujoco {
                            bail!("export-policies --second-engine mujoco: {what}");
                        }
                        eprintln!("export-policies: {what}: rapier only");
                    }
                    p
                }
            };
            std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
            let all = pibb_training::results::read_runs(&runs)?;
            for e in all
                .iter()
                .filter(|e| experiment.is_empty() || experiment.contains(&e.experiment.name))
            {
                let name = &e.experiment.name;
                eprintln!(
                    "{name}: running the real candidates under the physics variations{}",
                    if python.is_some() {
                        " and in MuJoCo"
                    } else {
                        ""
                    }
                );
                let Some((c, real)) =
                    pibb_training::ship::policy_to_ship(e, threads, python.as_deref())?
                else {
                    println!("{name}: no finished run, skipped");
                    continue;
                };
                let fin = c.evaluation;
                let mut policy = cpg_rbf::Policy::load(&c.file)?;
                policy.provenance.return_value = Some(fin.mean_return);
                let mujoco = c
                    .second_engine
                    .map(|m| format!(", {} of {} in MuJoCo", m.real, m.episodes));
                let in_mujoco = mujoco.as_deref().unwrap_or(", MuJoCo not run");
                policy.provenance.note = Some(if real {
                    let v = c.variations.unwrap_or_default();
                    format!(
                        "best real-gait policy of {} repeats (iteration {}; real gait on {:.0} % of {} fresh episodes, {} of {} under physics variations{in_mujoco}, mean velocity {:.3} m/s); cpg-rbf export-policies",
                        e.runs.len(),
                        fin.iterations,
                        100.0 * fin.real_gait_fraction,
                        fin.episodes.len(),
                        v.real,
                        v.episodes,
                        fin.mean_velocity_m_s
                    )
                } else {
                    format!(
                        "NO REAL GAIT: no repeat of {} found one; the last policy with the best final return ({} episodes, mean velocity {:.3} m/s); cpg-rbf export-policies",
                        e.runs.len(),
                        fin.episodes.len(),
                        fin.mean_velocity_m_s
                    )
                });
                let path = out.join(format!("{name}.yaml"));
                policy.save(&path)?;
                let varied = c
                    .variations
                    .map(|v| format!(", {} of {} varied", v.real, v.episodes))
                    .unwrap_or_default()
                    + mujoco.as_deref().unwrap_or_default();
                println!(
                    "{name}: seed {} iteration {} return {:.3}, real gait {:.0} %{varied}{} -> {}",
                    c.run.seed,
                    fin.iterations,
                    fin.mean_return,
                    100.0 * fin.real_gait_fraction,
                    if real { "" } else { " (no real gait found)" },
                    path.display()
                );
            }
            Ok(())
        }
        Command::Sim2sim {
            policies,
            seeds,
            robustness,
            no_mujoco,
            json,
        } => {
            let policies = if policies.is_empty() {
                shipped_policies()?
            } else {
                policies
            };
            let python = if no_mujoco {
                None
            } else {
                let p = legged_sim::mujoco::python();
                if p.is_none() {
                    eprintln!(
                        "sim2sim: {}: rapier only",
                        legged_sim::mujoco::python_not_found()
                    );
                }
                p
            };
            eprintln!("{}", sim2sim::header(robustness));
            let reports = sim2sim::run(&policies, seeds, robustness, python.as_deref())?;
            println!("{}", sim2sim::header(robustness));
            for r in &reports {
                println!("{}", sim2sim::line(r));
            }
            if let Some(path) = json {
                std::fs::write(&path, serde_json::to_string_pretty(&reports)?)
                    .with_context(|| format!("writing {}", path.display()))?;
                eprintln!("  wrote {}", path.display());
            }
            Ok(())
        }
        Command::Figures { runs, out, fig8 } => {
            for f in figures::write_all(&runs, &out, &fig8)? {
                println!("  wrote {}", f.display());
            }
            Ok(())
        }
        Command::Trajectories {
            policy,
            robot,
            encoding,
            controller,
            seed,
            periods,
            out,
        } => {
            if !(periods.is_finite() && periods > 0.0 && periods <= 100.0) {
                bail!("--periods {periods} must be in (0, 100]");
            }
            let (source, robot_name) = match policy {
                Some(path) => {
                    let p = cpg_rbf::Policy::load(&path)?;
                    (PolicySource::File(path), robot.unwrap_or(p.robot))
                }
                None => (
                    PolicySource::Random {
                        controller: controller.parse::<ControllerKind>()?,
                        encoding: encoding.parse::<Encoding>()?,
                        seed,
                    },
                    robot.unwrap_or_else(|| "morf".to_string()),
                ),
            };
            let robot = robot_model::RobotModel::load_by_name(&robot_name)?;
            let policy = trajectories::load_policy(&robot.spec, &source)?;
            let out = out.unwrap_or_else(|| {
                PathBuf::from("out/trajectories").join(format!(
                    "{}_{}_{}",
                    robot_name, policy.controller, policy.encoding
                ))
            });
            let rec = trajectories::record(&robot.spec, &policy, periods)?;
            let title = format!("{robot_name} {} {}", policy.controller, policy.encoding);
            let files = trajectories::write_outputs(&robot.spec, &policy, &rec, &out, &title)
                .with_context(|| format!("writing into {}", out.display()))?;
            println!(
                "{title}: {} parameters, CPG period {:.1} updates = {:.3} Hz at {} Hz, {} ticks recorded",
                policy.params().len(),
                rec.period_updates,
                policy.network.rate_hz / rec.period_updates,
                policy.network.rate_hz,
                rec.time_s.len()
            );
            for f in files {
                println!("  wrote {}", f.display());
            }
            Ok(())
        }
    }
}

/// Every policy file in the workspace's config/policies, sorted.
fn shipped_policies() -> Result<Vec<PathBuf>> {
    let dir = cpg_rbf::workspace_root().join("config/policies");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    v.sort();
    Ok(v)
}

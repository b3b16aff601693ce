//! `cpg-rbf`: the command-line entry to the CPG-RBF locomotion framework.
//!
//! ```text
//! cpg-rbf robots                                   # the robot folders found
//! cpg-rbf trajectories --robot morf                # a fresh random policy's trajectories
//! cpg-rbf trajectories --policy policies/morf_indirect.yaml --periods 2
//! ```

mod trajectories;

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use cpg_rbf::{Controller, Encoding};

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
        /// How many CPG periods to record.
        #[arg(long, default_value_t = 1.0)]
        periods: f64,
        /// Output folder (default: out/trajectories/<robot>_<encoding>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn main() {
    if let Err(e) = run(Cli::parse()) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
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
                        controller: controller.parse::<Controller>()?,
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

//! Runs one episode of a robot with a policy file or the robot's reference gait and prints
//! the result as JSON:
//!
//! ```text
//! cargo run --release -p legged_sim --bin episode -- --robot morf --reference-gait
//! cargo run --release -p legged_sim --bin episode -- --robot morf_d --policy learned.yaml --broken-leg L2
//! ```

use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::Parser;
use legged_sim::gait::{NetworkController, Prerun, reference_gait};
use legged_sim::{EpisodeRunner, EpisodeSettings, RobotModel, SimSettings, Simulation};

#[derive(Parser, Debug)]
#[command(about = "One simulated episode of a robot folder; prints the result as JSON")]
struct Args {
    /// Robot folder name under robots/ (or $CPG_RBF_ROBOTS_DIR), e.g. morf, morf_d, laikago, alpha.
    #[arg(long, conflicts_with = "robot_dir")]
    robot: Option<String>,
    /// A robot folder (or robot.yaml) path instead of a name.
    #[arg(long)]
    robot_dir: Option<PathBuf>,
    /// A policy file (the core's YAML format).
    #[arg(long, conflicts_with = "reference_gait")]
    policy: Option<PathBuf>,
    /// The robot's open-loop reference gait (robots/<name>/reference_gait.yaml).
    #[arg(long)]
    reference_gait: bool,
    /// Episode seed (CPG pre-run phase of a policy: 300 + 1..=300 updates).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Counted episode length, s.
    #[arg(long, default_value_t = 5.0)]
    duration_s: f64,
    /// Physics steps per 60-Hz control tick (default: the robot folder's physics_substeps, else 2).
    #[arg(long)]
    substeps: Option<usize>,
    /// Solver iterations per physics step.
    #[arg(long, default_value_t = SimSettings::default().solver_iterations)]
    solver_iterations: usize,
    /// Break these legs instead of the configured ones: NAME or NAME=a,b,c (rad, role order;
    /// without angles the pose of the robot's configured broken leg is used).
    #[arg(long = "broken-leg")]
    broken_legs: Vec<String>,
    /// PGS sweeps per solver iteration (default: the robot folder's physics_pgs_iterations, else 2).
    #[arg(long)]
    pgs_iterations: Option<usize>,
    /// Write one JSON line of sensors per tick to this file.
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Write the joint targets of every tick (JSON array of arrays, rad) to this file.
    #[arg(long)]
    targets_out: Option<PathBuf>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let mut model = match (&args.robot, &args.robot_dir) {
        (Some(name), _) => RobotModel::load_by_name(name)?,
        (None, Some(dir)) => RobotModel::load(dir)?,
        (None, None) => bail!("give --robot NAME or --robot-dir PATH"),
    };
    if !args.broken_legs.is_empty() {
        let configured = model
            .spec
            .legs
            .iter()
            .find_map(|l| l.broken_pose_rad.clone());
        let mut broken = BTreeMap::new();
        for b in &args.broken_legs {
            let (name, pose) = match b.split_once('=') {
                Some((n, p)) => {
                    let pose = p
                        .split(',')
                        .map(|v| v.trim().parse::<f64>())
                        .collect::<Result<Vec<_>, _>>()
                        .with_context(|| format!("--broken-leg {b}: angles"))?;
                    (n.to_string(), pose)
                }
                None => (
                    b.clone(),
                    configured.clone().with_context(|| {
                        format!(
                            "--broken-leg {b}: give angles (the robot has no configured broken leg)"
                        )
                    })?,
                ),
            };
            broken.insert(name, pose);
        }
        model = model.with_broken_legs(&broken)?;
    }
    let mut controller = match (&args.policy, args.reference_gait) {
        (Some(p), _) => NetworkController::from_file(&model, p, Prerun::default())?,
        (None, true) => reference_gait(&model)?,
        (None, false) => bail!("give --policy FILE or --reference-gait"),
    };
    let recommended = SimSettings::for_robot(&model);
    let settings = SimSettings {
        substeps: args.substeps.unwrap_or(recommended.substeps),
        solver_iterations: args.solver_iterations,
        pgs_iterations: args.pgs_iterations.unwrap_or(recommended.pgs_iterations),
        ..SimSettings::default()
    };
    let mut sim = Simulation::new(&model, settings)?;
    let episode = EpisodeSettings {
        duration_s: args.duration_s,
        ..EpisodeSettings::default()
    };
    let mut runner = EpisodeRunner::new(&sim, episode)?;
    let mut trace = match &args.trace {
        Some(p) => Some(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("{}", p.display()))?,
        )),
        None => None,
    };
    let mut targets: Vec<Vec<f64>> = Vec::new();
    let mut trace_error = None;
    let result = runner.run_observed(&mut sim, &mut controller, args.seed, &mut |s| {
        if let Some(w) = trace.as_mut()
            && let Err(e) = serde_json::to_writer(&mut *w, s)
                .map_err(std::io::Error::from)
                .and_then(|_| writeln!(w))
        {
            trace_error.get_or_insert(e);
        }
    });
    if let Some(e) = trace_error {
        return Err(e).context("writing the trace");
    }
    if let Some(p) = &args.targets_out {
        // Re-run the controller open loop to record its targets (same seed, same ticks).
        use legged_sim::Controller;
        controller.reset(args.seed);
        let mut t = model.spec.initial_pose_rad();
        for _ in 0..result.ticks {
            controller.targets(sim.sensors(), &mut t);
            targets.push(t.clone());
        }
        std::fs::write(p, serde_json::to_string(&targets)?)
            .with_context(|| format!("{}", p.display()))?;
    }
    println!("{}", serde_json::to_string_pretty(&result)?);
    Ok(())
}

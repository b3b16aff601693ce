//! `cargo bench -p legged_sim`: per robot, rapier physics steps/s and the real-time factor of a
//! 5-s episode (plus the 0.25-s settle) of the robot's open-loop reference gait on one core and
//! with episodes in parallel on all cores, against MuJoCo on the same URDF, servo model and
//! joint targets (tests/python/sim_mujoco_bench.py), with both walked distances.
//!
//! Environment: `CPG_RBF_SIM_PYTHON` (default `<repo>/.venv-sim/bin/python`, then `python3`)
//! must import `mujoco` and `numpy` (tests/python/sim_requirements.txt), else the MuJoCo columns
//! are skipped. `BENCH_ROBOTS=morf,laikago` picks robots, `BENCH_EPISODES=N` the episodes timed
//! per configuration (the median is reported), `BENCH_SUBSTEPS=2,4` the rapier substeps compared,
//! `BENCH_SOLVER_ITERATIONS=1,2` rapier's solver iterations per physics step (its own
//! substeps of the constraint solve; collision detection and multibody dynamics run once per
//! physics step) compared, `BENCH_PGS_ITERATIONS=2,16` the PGS sweeps per solver iteration
//! compared (default: 2 and the robot's `physics_pgs_iterations`), `BENCH_ROUNDS=N`
//! (default 5) the paired rounds: rapier at the robot's settings and MuJoCo at dt 1/240 timed
//! back to back, alternating which goes first, the ratio taken per round (the machine's slow
//! periods then hit both engines of a round).
//! Then the walking accuracy of rapier at dt 1/60 and 1/120 with 2 PGS sweeps and at the
//! robot's settings, against dt 1/480 with 16 sweeps, over the reference gait and the robot's
//! shipped policies (config/policies) with 5 seeds each (`BENCH_ACCURACY=0` skips it).

use sample_stats::median;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use legged_sim::gait::{NetworkController, Prerun, reference_gait};
use legged_sim::{
    Controller, EpisodeRunner, EpisodeSettings, RobotModel, SimSettings, Simulation, run_parallel,
};
use serde_json::{Value, json};

fn env_list(name: &str, default: &str) -> Vec<String> {
    std::env::var(name)
        .unwrap_or_else(|_| default.to_string())
        .split(',')
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect()
}

struct RapierRun {
    episode_wall_s: f64,
    steps_per_s: f64,
    rtf: f64,
    distance_m: f64,
    termination: String,
}

fn rapier_serial(model: &RobotModel, settings: &SimSettings, episodes: usize) -> RapierRun {
    let mut sim = Simulation::new(model, settings.clone()).unwrap();
    let mut runner = EpisodeRunner::new(&sim, EpisodeSettings::default()).unwrap();
    let mut gait = reference_gait(model).unwrap();
    let warm = runner.run(&mut sim, &mut gait, 0);
    let mut walls = Vec::new();
    for _ in 0..episodes {
        let t = Instant::now();
        let r = runner.run(&mut sim, &mut gait, 0);
        walls.push(t.elapsed().as_secs_f64());
        assert_eq!(
            r.deterministic_part(),
            warm.deterministic_part(),
            "episodes must repeat"
        );
    }
    // Median of N: robust to the other work on a shared machine, and the figure the
    // project reports (the MuJoCo script takes the median too).
    walls.sort_by(f64::total_cmp);
    let wall = walls[walls.len() / 2];
    // settle + episode physics steps
    let steps = (EpisodeSettings::default().settle_s + 5.0)
        * settings.control_hz
        * settings.substeps as f64;
    RapierRun {
        episode_wall_s: wall,
        steps_per_s: steps / wall,
        rtf: 5.25 / wall,
        distance_m: warm.score.distance_m,
        termination: match warm.score.termination {
            cpg_rbf::reward::Termination::Completed => String::new(),
            ref t => format!("  ended early: {t:?}"),
        },
    }
}

fn rapier_parallel(model: &RobotModel, settings: &SimSettings, episodes: usize) -> (usize, f64) {
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let jobs: Vec<_> = (0..episodes.max(threads) as u64)
        .map(|s| (reference_gait(model).unwrap(), s))
        .collect();
    let n = jobs.len();
    let t = Instant::now();
    let results =
        run_parallel(model, settings, &EpisodeSettings::default(), jobs, threads).unwrap();
    let wall = t.elapsed().as_secs_f64();
    assert_eq!(results.len(), n);
    (threads, n as f64 * 5.25 / wall)
}

/// The job file for the MuJoCo script: the same model as the sim-to-sim replay's
/// (`legged_sim::mujoco::MujocoJob`), the reference gait's open-loop targets, the physics
/// steps to time.
fn mujoco_job(model: &RobotModel, settings: &SimSettings) -> Value {
    let sim = Simulation::new(model, settings.clone()).unwrap();
    let mut gait = reference_gait(model).unwrap();
    gait.reset(0);
    let mut t = model.spec.initial_pose_rad();
    let targets: Vec<Vec<f64>> = (0..300)
        .map(|_| {
            gait.targets(sim.sensors(), &mut t);
            t.clone()
        })
        .collect();
    let job = legged_sim::mujoco::MujocoJob::new(
        model,
        settings,
        &EpisodeSettings::default(),
        1.0 / 480.0,
    )
    .unwrap();
    let mut v = serde_json::to_value(job).unwrap();
    v["targets_rad"] = json!(targets);
    v["dts"] = json!([1.0 / 480.0, 1.0 / 240.0, 1.0 / 120.0]);
    v["repeats"] = json!(5);
    v
}

/// Runs the MuJoCo side on `job` (written to a temp file named after `tag`); its JSON.
fn run_mujoco(py: &Path, script: &Path, job: &Value, tag: &str) -> Value {
    let path = std::env::temp_dir().join(format!("legged_sim_bench_{tag}.json"));
    std::fs::write(&path, job.to_string()).unwrap();
    let out = Command::new(py).arg(script).arg(&path).output().unwrap();
    assert!(
        out.status.success(),
        "{}: {}",
        script.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// MuJoCo's serial real-time factor at `dt_s` for `episodes` episodes (median), from the
/// Python side's quick mode.
fn mujoco_rtf(model: &RobotModel, py: &Path, script: &Path, dt_s: f64, episodes: usize) -> f64 {
    let mut job = mujoco_job(model, &SimSettings::default());
    job["dts"] = json!([dt_s]);
    job["repeats"] = json!(episodes);
    job["quick"] = json!(true);
    let v = run_mujoco(py, script, &job, &format!("{}_quick", model.spec.name));
    v["runs"][0]["real_time_factor"].as_f64().unwrap()
}

/// Paired rounds: rapier at the robot's settings and MuJoCo at dt 1/240 back to back, the
/// order alternating; prints each round's ratio and their median.
fn paired_rounds(model: &RobotModel, py: &Path, script: &Path, rounds: usize, episodes: usize) {
    let settings = SimSettings::for_robot(model);
    let mut ratios = Vec::new();
    for round in 0..rounds {
        let (r, m) = if round % 2 == 0 {
            let r = rapier_serial(model, &settings, episodes).rtf;
            (r, mujoco_rtf(model, py, script, 1.0 / 240.0, episodes))
        } else {
            let m = mujoco_rtf(model, py, script, 1.0 / 240.0, episodes);
            (rapier_serial(model, &settings, episodes).rtf, m)
        };
        ratios.push(r / m);
    }
    let shown: Vec<String> = ratios.iter().map(|x| format!("{x:.2}")).collect();
    ratios.sort_by(f64::total_cmp);
    println!(
        "{:<8} paired rounds, {} 1/{:.0} vs MuJoCo 1/240 per core: {} -> median {:.2}x",
        model.spec.name,
        engine_label(settings.solver_iterations, settings.pgs_iterations),
        1.0 / settings.physics_dt_s(),
        shown.join(" "),
        ratios[ratios.len() / 2]
    );
}

/// The robot's shipped policies (config/policies/<robot>_*.yaml), for the accuracy check.
fn shipped_policies(model: &RobotModel) -> Vec<PathBuf> {
    let dir = cpg_rbf::workspace_root().join("config/policies");
    let prefix = format!("{}_", model.spec.name);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|d| d.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    // morf_d_* files are MORF-D's, not MORF's.
    files.retain(|p| {
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        name.starts_with(&prefix)
            && name.ends_with(".yaml")
            && !(model.spec.name == "morf" && name.starts_with("morf_d_"))
    });
    files.sort();
    files
}

/// Walking accuracy of rapier settings, against dt 1/480 with 16 PGS sweeps: the reference
/// gait and every shipped policy of the robot, seeds 0-4 (the CPG pre-run phase), episodes in
/// parallel; prints the median relative error of distance and mean power and the median
/// |return difference|.
fn accuracy(model: &RobotModel, configs: &[(usize, usize)]) {
    const SEEDS: u64 = 5;
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let policies = shipped_policies(model);
    let jobs = || -> Vec<(NetworkController, u64)> {
        let mut jobs = Vec::new();
        for seed in 0..SEEDS {
            jobs.push((reference_gait(model).unwrap(), seed));
            for p in &policies {
                jobs.push((
                    NetworkController::from_file(model, p, Prerun::default()).unwrap(),
                    seed,
                ));
            }
        }
        jobs
    };
    let settings = |substeps: usize, pgs_iterations: usize| SimSettings {
        substeps,
        pgs_iterations,
        ..SimSettings::for_robot(model)
    };
    let run = |substeps: usize, pgs_iterations: usize| {
        run_parallel(
            model,
            &settings(substeps, pgs_iterations),
            &EpisodeSettings::default(),
            jobs(),
            threads,
        )
        .unwrap()
    };
    let reference = run(8, 16);
    for &(sub, pgs) in configs {
        let results = run(sub, pgs);
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-9);
        let pairs = results.iter().zip(&reference);
        let dist = median(
            &pairs
                .clone()
                .map(|(r, f)| rel(r.score.distance_m, f.score.distance_m))
                .collect::<Vec<_>>(),
        );
        let power = median(
            &pairs
                .clone()
                .map(|(r, f)| rel(r.score.mean_power_w, f.score.mean_power_w))
                .collect::<Vec<_>>(),
        );
        let ret = median(
            &pairs
                .map(|(r, f)| (r.score.return_value - f.score.return_value).abs())
                .collect::<Vec<_>>(),
        );
        println!(
            "{:<8} accuracy, {} 1/{:.0} vs rapier p16 1/{:.0} ({} gaits x {SEEDS} seeds): distance {:.1} %, mean power {:.1} %, |return diff| {:.3} (medians)",
            model.spec.name,
            engine_label(1, pgs),
            1.0 / settings(sub, pgs).physics_dt_s(),
            1.0 / settings(8, 16).physics_dt_s(),
            policies.len() + 1,
            100.0 * dist,
            100.0 * power,
            ret
        );
    }
}

/// "rapier", "rapier/N" for N solver iterations per physics step, " pM" for M PGS sweeps
/// other than the default.
fn engine_label(solver_iterations: usize, pgs_iterations: usize) -> String {
    let mut label = "rapier".to_string();
    if solver_iterations != 1 {
        label += &format!("/{solver_iterations}");
    }
    if pgs_iterations != SimSettings::default().pgs_iterations {
        label += &format!(" p{pgs_iterations}");
    }
    label
}

fn main() {
    // `cargo bench` passes `--bench`; ignore arguments.
    let robots = env_list("BENCH_ROBOTS", "morf,morf_d,laikago,alpha");
    let episodes: usize = std::env::var("BENCH_EPISODES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(9);
    let substeps: Vec<usize> = env_list("BENCH_SUBSTEPS", "1,2,4")
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    let solver_iterations: Vec<usize> = env_list("BENCH_SOLVER_ITERATIONS", "1")
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    let pgs_iterations: Option<Vec<usize>> = std::env::var_os("BENCH_PGS_ITERATIONS").map(|_| {
        env_list("BENCH_PGS_ITERATIONS", "")
            .iter()
            .map(|s| s.parse().unwrap())
            .collect()
    });
    let rounds: usize = std::env::var("BENCH_ROUNDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(5);
    let py = legged_sim::mujoco::python();
    let script = cpg_rbf::workspace_root().join("tests/python/sim_mujoco_bench.py");
    if py.is_none() {
        println!(
            "(MuJoCo skipped: no python with `mujoco` and `numpy`; see tests/python/sim_requirements.txt)"
        );
    }
    println!(
        "{:<8} {:<11} {:>8} {:>10} {:>11} {:>8} {:>13} {:>9}",
        "robot", "engine", "dt", "steps/s", "episode ms", "RTF 1c", "RTF all cores", "dist m"
    );
    for name in &robots {
        let model = RobotModel::load_by_name(name).unwrap();
        let mj: Option<Value> = py.as_ref().map(|py| {
            run_mujoco(
                py,
                &script,
                &mujoco_job(&model, &SimSettings::default()),
                name,
            )
        });
        let mj_runs: Vec<Value> = mj
            .as_ref()
            .map(|v| v["runs"].as_array().unwrap().clone())
            .unwrap_or_default();
        {
            // Reusing a built world (reset = clone of the initial physics state) vs building.
            let n = 50;
            let t = Instant::now();
            for _ in 0..n {
                std::hint::black_box(Simulation::new(&model, SimSettings::default()).unwrap());
            }
            let build_ms = t.elapsed().as_secs_f64() * 1e3 / n as f64;
            let mut sim = Simulation::new(&model, SimSettings::default()).unwrap();
            let t = Instant::now();
            for _ in 0..n {
                sim.reset();
            }
            let reset_ms = t.elapsed().as_secs_f64() * 1e3 / n as f64;
            println!("{name:<8} build a simulation {build_ms:.3} ms, reset it {reset_ms:.3} ms");
        }
        let ours = SimSettings::for_robot(&model);
        let pgs = pgs_iterations.clone().unwrap_or_else(|| {
            let mut v = vec![SimSettings::default().pgs_iterations, ours.pgs_iterations];
            v.dedup();
            v
        });
        let configs: Vec<(usize, usize, usize)> = substeps
            .iter()
            .flat_map(|&s| solver_iterations.iter().map(move |&i| (s, i)))
            .flat_map(|(s, i)| pgs.iter().map(move |&p| (s, i, p)))
            .collect();
        let mut rapier_rtf = Vec::new();
        for (sub, its, p) in configs {
            let settings = SimSettings {
                substeps: sub,
                solver_iterations: its,
                pgs_iterations: p,
                ..SimSettings::default()
            };
            let s = rapier_serial(&model, &settings, episodes);
            let (threads, rtf_all) = rapier_parallel(&model, &settings, 2 * episodes);
            let dt = settings.physics_dt_s();
            rapier_rtf.push((settings, s.rtf));
            println!(
                "{:<8} {:<11} {:>8} {:>10.0} {:>11.1} {:>8.0} {:>8.0} ({}t) {:>9.3}{}",
                name,
                engine_label(its, p),
                format!("1/{:.0}", 1.0 / dt),
                s.steps_per_s,
                s.episode_wall_s * 1e3,
                s.rtf,
                rtf_all,
                threads,
                s.distance_m,
                s.termination
            );
        }
        for r in &mj_runs {
            println!(
                "{:<8} {:<11} {:>8} {:>10.0} {:>11.1} {:>8.0} {:>8.0} ({}t) {:>9.3}   (mj_step alone {:.0}/s)",
                name,
                "mujoco",
                format!("1/{:.0}", 1.0 / r["dt_s"].as_f64().unwrap()),
                r["steps_per_s"].as_f64().unwrap(),
                r["episode_wall_s"].as_f64().unwrap() * 1e3,
                r["real_time_factor"].as_f64().unwrap(),
                r["real_time_factor_all_cores"].as_f64().unwrap(),
                r["threads"].as_u64().unwrap(),
                r["distance_m"].as_f64().unwrap(),
                r["mj_step_per_s"].as_f64().unwrap()
            );
        }
        for (settings, rtf) in &rapier_rtf {
            let ratios: Vec<String> = mj_runs
                .iter()
                .map(|r| {
                    format!(
                        "{:.2}x MuJoCo at 1/{:.0}",
                        rtf / r["real_time_factor"].as_f64().unwrap(),
                        1.0 / r["dt_s"].as_f64().unwrap()
                    )
                })
                .collect();
            if !ratios.is_empty() {
                let mark = if settings.substeps == ours.substeps
                    && settings.solver_iterations == ours.solver_iterations
                    && settings.pgs_iterations == ours.pgs_iterations
                {
                    " (the robot's physics settings)"
                } else {
                    ""
                };
                println!(
                    "{:<8} {} 1/{:.0}{mark} per core: {}",
                    name,
                    engine_label(settings.solver_iterations, settings.pgs_iterations),
                    1.0 / settings.physics_dt_s(),
                    ratios.join(", ")
                );
            }
        }
        if std::env::var("BENCH_ACCURACY").map_or(true, |v| v != "0") {
            let mut configs = vec![(1, 2), (2, 2)];
            if !configs.contains(&(ours.substeps, ours.pgs_iterations)) {
                configs.push((ours.substeps, ours.pgs_iterations));
            }
            accuracy(&model, &configs);
        }
        if let Some(py) = &py {
            paired_rounds(&model, py, &script, rounds, episodes);
        }
    }
    println!(
        "RTF = simulated s per wall s of a 5.25-s episode (settle included), median of the episodes timed (both engines)."
    );
}

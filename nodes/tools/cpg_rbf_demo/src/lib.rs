#![doc = include_str!("../README.md")]

pub mod experiment;
pub mod processes;
pub mod report;

use std::path::{Path, PathBuf};

use clap::{Parser, ValueEnum};

pub use experiment::{DemoOptions, LEG, Mode, Outcome, run};
pub use report::{Analysis, AnalysisOptions, analyze, write_report};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ModeArg {
    /// Real time: 60 Hz on wall time, as the robot runs.
    Paced,
    /// As fast as the controller answers (sim time runs ahead of wall time).
    Lockstep,
}

/// The paper's online damage compensation (VI-B-3, Fig. 9) over ROS 2, in simulation: MORF
/// walks on six legs; its middle leg R2 breaks in the simulation only; policy_manager finds
/// it from joint tracking and swaps to the MORF-D policy; MORF walks on; the leg is repaired
/// and the fault cleared; it swaps back and walks on. Everything is recorded into a rosbag2
/// bag and reported from it.
#[derive(Debug, Parser)]
#[command(name = "cpg_rbf_demo", version)]
struct Cli {
    /// Output folder: bag/ (rosbag2, MCAP), logs/ (one per node), report/ (report.md,
    /// report.json, figures). Must not exist or be empty. Default <repo>/out/demo/<date-time>.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Sim seconds of each walk: on six legs, on five after the swap, after the swap back.
    #[arg(long, default_value_t = 30.0, value_name = "S")]
    walk_s: f64,
    /// Pacing of the simulation.
    #[arg(long, value_enum, default_value = "paced")]
    mode: ModeArg,
    /// Sim seconds policy_manager has to find the broken leg.
    #[arg(long, default_value_t = 20.0, value_name = "S")]
    detect_timeout_s: f64,
    /// Policy on six legs (config/policies/<NAME>.yaml; policy_manager's fault map `none`).
    /// MORF's indirect policy by default (policy_manager's own default; a real gait).
    #[arg(long, default_value = "morf_indirect", value_name = "NAME")]
    healthy_policy: String,
    /// Policy with R2 broken (the fault map's `R2`).
    #[arg(long, default_value = "morf_d_semi_indirect", value_name = "NAME")]
    broken_policy: String,
    /// Folder of the node executables (default: this program's folder).
    #[arg(long, value_name = "DIR")]
    bin_dir: Option<PathBuf>,
    /// The repository (config/, robots/; default: the working directory if it has
    /// config/policies, else two folders above the executables).
    #[arg(long, value_name = "DIR")]
    repo: Option<PathBuf>,
    /// Only (re)make the report of an existing bag folder, into --out (default: the
    /// folder next to the bag named report).
    #[arg(long, value_name = "BAG")]
    report_only: Option<PathBuf>,
}

fn find_repo(given: Option<PathBuf>, bin_dir: &Path) -> anyhow::Result<PathBuf> {
    let ok = |p: &Path| p.join("config/policies").is_dir() && p.join("robots").is_dir();
    if let Some(r) = given {
        anyhow::ensure!(
            ok(&r),
            "--repo {}: no config/policies and robots/ there",
            r.display()
        );
        return Ok(r);
    }
    let cwd = std::env::current_dir()?;
    if ok(&cwd) {
        return Ok(cwd);
    }
    for up in bin_dir.ancestors().skip(1).take(3) {
        if ok(up) {
            return Ok(up.to_path_buf());
        }
    }
    anyhow::bail!(
        "cannot find the repository (config/policies, robots/): run from its root or pass --repo"
    )
}

/// The `cpg_rbf_demo` command: parses `args` (program name first) and runs; returns the
/// process exit code (0 pass, 1 fail, 2 bad arguments, 130 interrupted).
pub async fn main_with_args(args: impl IntoIterator<Item = String>) -> i32 {
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    match main_cli(cli).await {
        Ok(code) => code,
        Err(e) => {
            eprintln!("cpg_rbf_demo: {e:#}");
            1
        }
    }
}

async fn main_cli(cli: Cli) -> anyhow::Result<i32> {
    if !(2.0..=600.0).contains(&cli.walk_s) {
        eprintln!(
            "cpg_rbf_demo: --walk-s {} must be 2..=600 sim seconds",
            cli.walk_s
        );
        return Ok(2);
    }
    if !(1.0..=120.0).contains(&cli.detect_timeout_s) {
        eprintln!(
            "cpg_rbf_demo: --detect-timeout-s {} must be 1..=120 sim seconds",
            cli.detect_timeout_s
        );
        return Ok(2);
    }
    if let Some(bag) = cli.report_only {
        let out = cli.out.unwrap_or_else(|| {
            bag.parent()
                .map_or_else(|| PathBuf::from("report"), |p| p.join("report"))
        });
        let b = bag_recorder::Bag::open(&bag)?;
        let a = report::analyze(&b, &AnalysisOptions::default())?;
        let files = report::write_report(&a, &out)?;
        for c in &a.checks {
            println!(
                "[{}] {}: {}",
                if c.ok { "ok" } else { "FAILED" },
                c.what,
                c.detail
            );
        }
        println!(
            "{}: {} ({} figures)",
            if a.passed() { "PASS" } else { "FAIL" },
            files.markdown.display(),
            files.figures.len()
        );
        return Ok(if a.passed() { 0 } else { 1 });
    }
    let bin_dir = match cli.bin_dir {
        Some(d) => d,
        None => std::env::current_exe()?
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default(),
    };
    let repo = find_repo(cli.repo, &bin_dir)?;
    let out = cli.out.unwrap_or_else(|| {
        let stamp = bag_recorder::node::default_bag_name(std::time::SystemTime::now());
        repo.join("out/demo")
            .join(stamp.trim_start_matches("rosbag2_"))
    });
    let out = if out.is_absolute() {
        out
    } else {
        std::env::current_dir()?.join(out)
    };
    let opts = DemoOptions {
        out,
        walk_s: cli.walk_s,
        mode: match cli.mode {
            ModeArg::Paced => Mode::Paced,
            ModeArg::Lockstep => Mode::Lockstep,
        },
        bin_dir,
        repo,
        detect_timeout_s: cli.detect_timeout_s,
        healthy_policy: cli.healthy_policy,
        broken_policy: cli.broken_policy,
    };
    for p in [&opts.healthy_policy, &opts.broken_policy] {
        let file = opts.repo.join("config/policies").join(format!("{p}.yaml"));
        if !file.is_file() {
            eprintln!("cpg_rbf_demo: no policy {}", file.display());
            return Ok(2);
        }
    }
    let outcome = run(&opts, async {
        let which = ros_glue::shutdown_signal().await;
        println!("{which}");
    })
    .await?;
    Ok(if outcome.interrupted {
        130
    } else if outcome.passed {
        0
    } else {
        1
    })
}

//! `cpg-rbf figures`: the paper's Figs. 6, 7 and 8 and a results table for our runs.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use cpg_rbf_plots::{Bars, Figure, PALETTE, Panel, Series};
use pibb_training::results::{ExperimentData, mean_se, read_runs, results_table, summarize};

/// Paper order of the robots; others follow alphabetically.
const ROBOT_ORDER: [&str; 4] = ["laikago", "alpha", "morf", "morf_d"];

fn robots(experiments: &[ExperimentData]) -> Vec<String> {
    let mut names: Vec<String> = experiments
        .iter()
        .map(|e| e.experiment.robot.clone())
        .collect();
    names.sort_by_key(|n| {
        (
            ROBOT_ORDER
                .iter()
                .position(|r| r == n)
                .unwrap_or(usize::MAX),
            n.clone(),
        )
    });
    names.dedup();
    names
}

/// Stable colour per label, so an encoding has the same colour in every panel.
fn color_of(label: &str) -> plotters::style::RGBColor {
    const LABELS: [&str; 6] = [
        "indirect",
        "s-indirect",
        "direct",
        "cpg only",
        "s-indirect + prior",
        "indirect + prior",
    ];
    let i = LABELS
        .iter()
        .position(|l| *l == label)
        .unwrap_or(LABELS.len() + label.len());
    PALETTE[i % PALETTE.len()]
}

/// A category label that fits under its bar: full names up to four bars a panel, short
/// ones beyond (MORF-D's panels have five).
fn bar_label(label: &str, bars_in_panel: usize) -> String {
    if bars_in_panel <= 4 {
        return label.to_string();
    }
    label
        .replace("s-indirect + prior", "prior")
        .replace("s-indirect", "s-ind.")
        .replace("indirect", "ind.")
        .replace("cpg only", "cpg")
}

fn fig6(experiments: &[ExperimentData], out: &Path) -> Result<Vec<PathBuf>> {
    let mut fig = Figure::new("Mean return ± standard error per iteration (Fig. 6)", 2);
    for robot in robots(experiments) {
        let mut panel = Panel::new(robot.clone(), "iteration", "return");
        for e in experiments.iter().filter(|e| e.experiment.robot == robot) {
            let curve = e.learning_curve();
            if curve.is_empty() {
                continue;
            }
            let points = curve.iter().map(|&(i, m, _)| (i as f64, m)).collect();
            let band = curve.iter().map(|&(_, m, se)| (m - se, m + se)).collect();
            let label = format!("{} (n={})", e.label(), e.runs.len());
            panel = panel.line(Series::new(label, points, color_of(&e.label())).with_band(band));
        }
        fig = fig.panel(panel);
    }
    Ok(fig.save(&out.join("fig6_learning_curves"))?.to_vec())
}

/// The learning curve of the verdict: per evaluated iteration, the fraction of repeats
/// whose theta got the "real gait" verdict on every evaluation episode.
fn fig6_real_gait(experiments: &[ExperimentData], out: &Path) -> Result<Vec<PathBuf>> {
    let mut fig = Figure::new(
        "Fraction of repeats whose policy theta is a real gait (verdict on every evaluation episode)",
        2,
    );
    let mut any = false;
    for robot in robots(experiments) {
        let mut panel =
            Panel::new(robot.clone(), "iteration", "fraction of repeats").y_range(-0.02, 1.02);
        for e in experiments.iter().filter(|e| e.experiment.robot == robot) {
            let curve = e.real_gait_curve();
            if curve.is_empty() {
                continue;
            }
            any = true;
            let points = curve.iter().map(|&(i, f)| (i as f64, f)).collect();
            let label = format!("{} (n={})", e.label(), e.runs.len());
            panel = panel.line(Series::new(label, points, color_of(&e.label())));
        }
        fig = fig.panel(panel);
    }
    if !any {
        return Ok(Vec::new());
    }
    Ok(fig.save(&out.join("fig6_real_gait"))?.to_vec())
}

fn fig7(experiments: &[ExperimentData], out: &Path) -> Result<Vec<PathBuf>> {
    type Metric = (
        &'static str,
        &'static str,
        fn(&cpg_rbf::EpisodeScore) -> Option<f64>,
    );
    let metrics: [Metric; 5] = [
        ("velocity", "m/s", |s| Some(s.velocity_m_s)),
        ("instability", "", |s| Some(s.instability)),
        ("collision", "", |s| Some(s.collision)),
        ("slippage", "", |s| Some(s.slippage)),
        ("COT", "", |s| s.cost_of_transport),
    ];
    let mut fig = Figure::new(
        "Converged policies: sub-returns and cost of transport (Fig. 7)",
        metrics.len(),
    )
    .panel_size(300, 260);
    for robot in robots(experiments) {
        let list: Vec<&ExperimentData> = experiments
            .iter()
            .filter(|e| e.experiment.robot == robot)
            .collect();
        for (name, unit, f) in metrics {
            let mut bars = Bars {
                categories: Vec::new(),
                values: Vec::new(),
                errors: Vec::new(),
                colors: Vec::new(),
            };
            for e in &list {
                let per_run: Vec<f64> = e
                    .runs
                    .iter()
                    .filter_map(|r| r.final_evaluation.as_ref())
                    .filter_map(|fe| {
                        let v: Vec<f64> = fe.episodes.iter().filter_map(f).collect();
                        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
                    })
                    .collect();
                let (m, se) = mean_se(&per_run);
                bars.categories.push(bar_label(&e.label(), list.len()));
                bars.values.push(m);
                bars.errors.push(se);
                bars.colors.push(color_of(&e.label()));
            }
            fig = fig.panel(Panel::new(format!("{robot}: {name}"), "", unit).bars(bars));
        }
    }
    Ok(fig.save(&out.join("fig7_sub_returns"))?.to_vec())
}

/// Fig. 8: learned motor-neuron trajectories of one experiment's first run, the last
/// snapshot solid and the earlier ones faint.
fn fig8(e: &ExperimentData, out: &Path) -> Result<Vec<PathBuf>> {
    let Some(run) = e.runs.iter().find(|r| r.history.len() >= 2) else {
        bail!("{}: no run has a theta history yet", e.experiment.name);
    };
    let robot = robot_model::RobotModel::load_by_name(&e.experiment.robot)?;
    let policy = e.policy_with(&robot, &run.history[0].1)?;
    let (groups, roles) = (policy.groups.clone(), policy.roles.clone());
    let rate = policy.network.rate_hz;
    let mut panels: Vec<Panel> = groups
        .iter()
        .flat_map(|g| {
            roles
                .iter()
                .map(move |r| Panel::new(format!("{g} {r}"), "time (s)", "offset (rad)"))
        })
        .collect();
    let n = run.history.len();
    for (k, (iteration, params)) in run.history.iter().enumerate() {
        let p = e.policy_with(&robot, params)?;
        let cycle = cpg_rbf::motor_neuron_cycle(&p, 120)?;
        let last = k + 1 == n;
        for (idx, panel) in panels.iter_mut().enumerate() {
            let pts: Vec<(f64, f64)> = cycle.iter().map(|(t, m)| (t / rate, m[idx])).collect();
            let color = PALETTE[(idx % roles.len()) % PALETTE.len()];
            let s = if last {
                Series::new(format!("iteration {iteration}"), pts, color).with_width(3)
            } else {
                Series::faint(pts, color, 0.12 + 0.3 * k as f64 / n as f64)
            };
            panel.series.push(s);
        }
    }
    let mut fig = Figure::new(
        format!(
            "{}: learned trajectories, seed {} (Fig. 8; faint: iterations {}..{})",
            e.experiment.name,
            run.seed,
            run.history[0].0,
            run.history[n - 2].0
        ),
        roles.len(),
    )
    .panel_size(420, 260);
    for p in panels {
        fig = fig.panel(p);
    }
    Ok(fig
        .save(&out.join(format!("fig8_{}", e.experiment.name)))?
        .to_vec())
}

/// Writes every figure and the table; returns the files written.
pub fn write_all(runs: &Path, out: &Path, fig8_experiments: &[String]) -> Result<Vec<PathBuf>> {
    let experiments =
        read_runs(runs).with_context(|| format!("reading runs in {}", runs.display()))?;
    if experiments.is_empty() {
        bail!(
            "no runs found in {} (train first: cpg-rbf train config/experiments/<x>.yaml)",
            runs.display()
        );
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut files = fig6(&experiments, out)?;
    files.extend(fig6_real_gait(&experiments, out)?);
    files.extend(fig7(&experiments, out)?);
    let wanted: Vec<&ExperimentData> = if fig8_experiments.is_empty() {
        experiments
            .iter()
            .filter(|e| e.runs.iter().any(|r| r.history.len() >= 2))
            .collect()
    } else {
        fig8_experiments
            .iter()
            .map(|name| {
                experiments
                    .iter()
                    .find(|e| &e.experiment.name == name)
                    .with_context(|| {
                        format!("--fig8 {name}: no such experiment in {}", runs.display())
                    })
            })
            .collect::<Result<_>>()?
    };
    for e in wanted {
        files.extend(fig8(e, out)?);
    }
    let table = out.join("results.md");
    std::fs::write(&table, results_table(&experiments))
        .with_context(|| format!("writing {}", table.display()))?;
    files.push(table);
    for e in &experiments {
        let s = summarize(e);
        println!(
            "{:28} {} runs ({} finished), {} iterations, final return {:.3} ± {:.3}, velocity {:.3} m/s",
            e.experiment.name,
            s.repeats,
            s.finished,
            s.iterations,
            s.final_return.0,
            s.final_return.1,
            s.velocity_m_s.0
        );
    }
    Ok(files)
}

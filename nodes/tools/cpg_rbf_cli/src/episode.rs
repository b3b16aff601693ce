//! `cpg-rbf episode`: one simulated episode of a policy, its result as JSON, and a plot to
//! judge the gait by more than its distance: body path and height, attitude, the feet's
//! ground contacts (a gait diagram) and one leg's joints against their targets.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use cpg_rbf_plots::{Figure, PALETTE, Panel, Series};
use legged_sim::gait::{NetworkController, Prerun};
use legged_sim::{
    EpisodeResult, EpisodeRunner, EpisodeSettings, RobotModel, Sensors, SimSettings, Simulation,
};

/// What is recorded per tick for the plot.
#[derive(Debug, Default)]
struct Record {
    time_s: Vec<f64>,
    body_m: Vec<[f64; 3]>,
    rpy_rad: Vec<[f64; 3]>,
    contacts: Vec<Vec<bool>>,
    joints_rad: Vec<Vec<f64>>,
    commands_rad: Vec<Vec<f64>>,
}

pub struct EpisodeOutput {
    pub result: EpisodeResult,
    pub plots: Vec<PathBuf>,
}

pub fn run(
    model: &RobotModel,
    policy: &Path,
    seed: u64,
    duration_s: f64,
    plot_dir: Option<&Path>,
) -> Result<EpisodeOutput> {
    let mut controller = NetworkController::from_file(model, policy, Prerun::default())?;
    let mut sim = Simulation::new(model, SimSettings::for_robot(model))?;
    let settings = EpisodeSettings {
        duration_s,
        ..EpisodeSettings::default()
    };
    let mut runner = EpisodeRunner::new(&sim, settings)?;
    let mut rec = Record::default();
    let result = runner.run_observed(&mut sim, &mut controller, seed, &mut |s: &Sensors| {
        rec.time_s.push(s.time_s);
        rec.body_m.push(s.body_position_m);
        rec.rpy_rad.push(s.body_rpy_rad);
        rec.contacts.push(s.foot_in_contact.clone());
        rec.joints_rad.push(s.joint_position_rad.clone());
    });
    // The commands the servos got are the network's targets after the speed limit; replay
    // the controller open loop for the targets themselves.
    {
        use legged_sim::Controller;
        controller.reset(seed);
        let mut t = model.spec.initial_pose_rad();
        for _ in 0..rec.time_s.len() {
            controller.targets(sim.sensors(), &mut t);
            rec.commands_rad.push(t.clone());
        }
    }
    let plots = match plot_dir {
        Some(dir) => plot(model, &rec, &result, dir, policy)?,
        None => Vec::new(),
    };
    Ok(EpisodeOutput { result, plots })
}

fn plot(
    model: &RobotModel,
    rec: &Record,
    result: &EpisodeResult,
    dir: &Path,
    policy: &Path,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let t = &rec.time_s;
    let series = |f: &dyn Fn(usize) -> f64| {
        t.iter()
            .enumerate()
            .map(|(i, &t)| (t, f(i)))
            .collect::<Vec<_>>()
    };
    let path = Panel::new(
        format!(
            "body position (back {:.3} m, turned {:+.2} rad, side {:+.2} m)",
            result.gait.max_backslide_m, result.gait.heading_change_rad, result.gait.sideways_m
        ),
        "time (s)",
        "m",
    )
    .line(Series::new(
        "x (forward)",
        series(&|i| rec.body_m[i][0]),
        PALETTE[0],
    ))
    .line(Series::new(
        "y (left)",
        series(&|i| rec.body_m[i][1]),
        PALETTE[1],
    ));
    let height = Panel::new(
        format!(
            "body height (body on ground {:.0} % of ticks)",
            100.0 * result.body_ground_contact_fraction
        ),
        "time (s)",
        "m",
    )
    .line(Series::new("z", series(&|i| rec.body_m[i][2]), PALETTE[0]));
    let g = &result.gait;
    let attitude = Panel::new(
        format!(
            "attitude (p95 |roll| {:.2}, |pitch| {:.2} rad)",
            g.roll_p95_rad, g.pitch_p95_rad
        ),
        "time (s)",
        "rad",
    )
    .line(Series::new(
        "roll",
        series(&|i| rec.rpy_rad[i][0]),
        PALETTE[0],
    ))
    .line(Series::new(
        "pitch",
        series(&|i| rec.rpy_rad[i][1]),
        PALETTE[1],
    ))
    .line(Series::new(
        "yaw",
        series(&|i| rec.rpy_rad[i][2]),
        PALETTE[2],
    ));
    // Gait diagram: a bar per leg where its foot is on the ground.
    let legs = &model.spec.legs;
    let duty: Vec<f64> = g.duty_factors.iter().map(|d| d.duty_factor).collect();
    let phases: Vec<String> = g
        .pair_phases
        .iter()
        .map(|p| p.offset_periods.map_or("-".into(), |o| format!("{o:.2}")))
        .collect();
    let mut gait = Panel::new(
        format!(
            "foot contacts (duty {:.2}..{:.2}; L/R phase {} periods)",
            duty.iter().copied().fold(f64::INFINITY, f64::min),
            duty.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            phases.join(", ")
        ),
        "time (s)",
        "leg",
    )
    // Top to bottom in the robot's leg order.
    .y_categories(legs.iter().rev().map(|l| l.name.clone()).collect());
    for (l, leg) in legs.iter().enumerate() {
        let y = (legs.len() - 1 - l) as f64;
        let mut start: Option<usize> = None;
        for i in 0..=t.len() {
            let on = i < t.len() && rec.contacts[i][l];
            match (on, start) {
                (true, None) => start = Some(i),
                (false, Some(s)) => {
                    let seg = vec![(t[s], y), (t[i - 1], y)];
                    let mut line =
                        Series::faint(seg, PALETTE[l % PALETTE.len()], 1.0).with_width(8);
                    if s == rec.contacts.iter().position(|c| c[l]).unwrap_or(usize::MAX) {
                        line.label = Some(leg.name.clone());
                    }
                    gait.series.push(line);
                    start = None;
                }
                _ => {}
            }
        }
    }
    let first = model.leg_joint_range(0);
    let mut joints = Panel::new(
        format!(
            "{} angle, target (thin); all joints {:.0} % at limit, {:.0} % rate-limited",
            legs[0].name,
            100.0 * g.at_limit,
            100.0 * g.rate_limited
        ),
        "time (s)",
        "rad",
    );
    for (r, j) in first.enumerate() {
        let name = model.spec.joint_roles[r].clone();
        joints = joints
            .line(Series::new(
                name,
                series(&|i| rec.joints_rad[i][j]),
                PALETTE[r],
            ))
            .line(Series::faint(
                series(&|i| rec.commands_rad[i][j]),
                PALETTE[r],
                0.6,
            ));
    }
    let verdict = if g.real_gait {
        "real gait".to_string()
    } else {
        format!("NOT a real gait: {}", g.failures.join("; "))
    };
    let title = format!(
        "{}: {} — {:.3} m in {:.1} s, return {:.3}{} — {verdict}",
        model.spec.name,
        policy.file_stem().map_or_else(
            || policy.display().to_string(),
            |s| s.to_string_lossy().into_owned()
        ),
        result.score.distance_m,
        result.sim_time_s,
        result.score.return_value,
        if result.score.termination.is_failure() {
            " (ended early)"
        } else {
            ""
        }
    );
    let fig = Figure::new(title, 2)
        .panel(path)
        .panel(height)
        .panel(attitude)
        .panel(gait)
        .panel(joints);
    Ok(fig.save(&dir.join("episode"))?.to_vec())
}

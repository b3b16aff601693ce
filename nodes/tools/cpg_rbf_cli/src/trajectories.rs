//! `cpg-rbf trajectories`: what a policy makes the joints do, from its weights alone.
//!
//! Writes, over one or more CPG periods:
//! * `joints.csv`: per tick the CPG outputs and phase and every joint's target (rad);
//! * `rbf.csv`: per tick every kernel's activation;
//! * `motor_neurons.csv`: over one period from phase 0, every group's motor-neuron outputs
//!   (rad offsets, before mirror signs and leg phase relations: what Fig. 8 shows);
//! * `cpg_rbf.{png,svg}` (Figs. 1-2: CPG outputs and RBF activations),
//!   `motor_neurons.{png,svg}` (Fig. 8 style, one panel per group and joint role) and
//!   `joints.{png,svg}` (every leg's joint targets after phase relations and limits).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use cpg_rbf::{
    ControllerKind, Encoding, LocomotionNetwork, NetworkSettings, PiBbSettings, Policy, RobotSpec,
};
use cpg_rbf_plots::{Figure, PALETTE, Panel, Series};

/// Which policy to look at.
#[derive(Debug, Clone)]
pub enum PolicySource {
    File(PathBuf),
    /// The paper's initial policy: noise with twice PI^BB's exploration variance.
    Random {
        controller: ControllerKind,
        encoding: Encoding,
        seed: u64,
    },
}

/// Everything the trajectories command computed (also returned to tests).
#[derive(Debug, Clone)]
pub struct TrajectoryRecord {
    pub time_s: Vec<f64>,
    pub cpg: Vec<[f64; 2]>,
    pub phase_rad: Vec<f64>,
    /// Per tick, per kernel.
    pub rbf: Vec<Vec<f64>>,
    /// One period from phase 0: times (s) and, per sample, per (group, role) in layout
    /// order, the motor-neuron outputs (rad).
    pub motor_time_s: Vec<f64>,
    pub motor_rad: Vec<Vec<f64>>,
    /// Per tick, per joint.
    pub joints_rad: Vec<Vec<f64>>,
    pub period_updates: f64,
}

pub fn load_policy(spec: &RobotSpec, source: &PolicySource) -> Result<Policy> {
    Ok(match source {
        PolicySource::File(path) => Policy::load_for(path, spec)?,
        PolicySource::Random {
            controller,
            encoding,
            seed,
        } => {
            let variance = PiBbSettings::default().initial_variance();
            Policy::random(
                spec,
                *controller,
                *encoding,
                NetworkSettings::default(),
                variance,
                *seed,
            )
        }
    })
}

/// Most CPG periods recorded (`--periods`).
pub const MAX_PERIODS: f64 = 1000.0;

/// Runs the network for `periods` CPG periods from a pre-run limit cycle and records it.
pub fn record(spec: &RobotSpec, policy: &Policy, periods: f64) -> Result<TrajectoryRecord> {
    if !(periods.is_finite() && periods > 0.0 && periods <= MAX_PERIODS) {
        anyhow::bail!("--periods {periods} must be in (0, {MAX_PERIODS}]");
    }
    let mut net = LocomotionNetwork::new(spec, policy)?;
    let period = net.limit_cycle().period_updates;
    let ticks = (periods * period).ceil() as usize;
    let rate = policy.network.rate_hz;
    let h = policy.network.rbf_kernels;
    let motor_cycle = cpg_rbf::motor_neuron_cycle(policy, period.ceil() as usize + 1)?;
    let mut rec = TrajectoryRecord {
        time_s: Vec::with_capacity(ticks),
        cpg: Vec::with_capacity(ticks),
        phase_rad: Vec::with_capacity(ticks),
        rbf: Vec::with_capacity(ticks),
        motor_time_s: motor_cycle.iter().map(|(t, _)| t / rate).collect(),
        motor_rad: motor_cycle.into_iter().map(|(_, m)| m).collect(),
        joints_rad: Vec::with_capacity(ticks),
        period_updates: period,
    };
    let mut targets = vec![0.0; spec.num_joints()];
    let mut act = vec![0.0; h];
    for tick in 0..ticks {
        net.step(&mut targets);
        let o = net.cpg().outputs();
        net.rbf().activate(o, &mut act);
        rec.time_s.push(tick as f64 / rate);
        rec.cpg.push(o);
        rec.phase_rad.push(net.cpg().phase_rad());
        rec.rbf.push(act.clone());
        rec.joints_rad.push(targets.clone());
    }
    Ok(rec)
}

fn write_csv(path: &Path, header: &[String], rows: impl Iterator<Item = Vec<f64>>) -> Result<()> {
    let mut text = header.join(",");
    text.push('\n');
    for row in rows {
        let mut first = true;
        for v in row {
            if !first {
                text.push(',');
            }
            first = false;
            write!(text, "{v}").expect("writing to a string");
        }
        text.push('\n');
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

/// Writes the CSV files and figures into `out_dir`; returns the files written.
pub fn write_outputs(
    spec: &RobotSpec,
    policy: &Policy,
    rec: &TrajectoryRecord,
    out_dir: &Path,
    title: &str,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let layout = policy.layout_on(spec)?;
    let mut written = Vec::new();
    let n = rec.time_s.len();

    let joint_names = spec.joint_names();
    let mut header: Vec<String> = ["tick", "time_s", "cpg_o0", "cpg_o1", "phase_rad"]
        .map(String::from)
        .to_vec();
    header.extend(joint_names.iter().map(|j| format!("{j}_rad")));
    let path = out_dir.join("joints.csv");
    write_csv(
        &path,
        &header,
        (0..n).map(|i| {
            let mut row = vec![
                i as f64,
                rec.time_s[i],
                rec.cpg[i][0],
                rec.cpg[i][1],
                rec.phase_rad[i],
            ];
            row.extend(&rec.joints_rad[i]);
            row
        }),
    )?;
    written.push(path);

    let h = policy.network.rbf_kernels;
    let mut header: Vec<String> = ["tick", "time_s"].map(String::from).to_vec();
    header.extend((1..=h).map(|k| format!("R{k}")));
    let path = out_dir.join("rbf.csv");
    write_csv(
        &path,
        &header,
        (0..n).map(|i| [vec![i as f64, rec.time_s[i]], rec.rbf[i].clone()].concat()),
    )?;
    written.push(path);

    let mut header: Vec<String> = ["tick", "time_s"].map(String::from).to_vec();
    for g in &layout.groups {
        for r in &layout.roles {
            header.push(format!("{g}_{r}_rad"));
        }
    }
    let path = out_dir.join("motor_neurons.csv");
    write_csv(
        &path,
        &header,
        (0..rec.motor_rad.len()).map(|i| {
            [
                vec![i as f64, rec.motor_time_s[i]],
                rec.motor_rad[i].clone(),
            ]
            .concat()
        }),
    )?;
    written.push(path);

    // Figs. 1-2: CPG outputs and RBF activations.
    let t = &rec.time_s;
    let cpg_panel = Panel::new("CPG outputs (Fig. 2)", "time (s)", "output")
        .line(Series::new(
            "o0",
            t.iter().zip(&rec.cpg).map(|(&t, o)| (t, o[0])).collect(),
            PALETTE[0],
        ))
        .line(Series::new(
            "o1",
            t.iter().zip(&rec.cpg).map(|(&t, o)| (t, o[1])).collect(),
            PALETTE[1],
        ));
    let mut rbf_panel =
        Panel::new(format!("RBF activations, H = {h}"), "time (s)", "R_h").y_range(0.0, 1.05);
    for k in 0..h {
        let pts = t.iter().zip(&rec.rbf).map(|(&t, a)| (t, a[k])).collect();
        rbf_panel =
            rbf_panel.line(Series::faint(pts, PALETTE[k % PALETTE.len()], 0.9).with_width(2));
    }
    let stem = out_dir.join("cpg_rbf");
    written.extend(
        Figure::new(format!("{title}: CPG and RBF layer"), 2)
            .panel(cpg_panel)
            .panel(rbf_panel)
            .save(&stem)?,
    );

    // Fig. 8 style: one panel per group and joint role.
    let mut fig = Figure::new(
        format!("{title}: motor neurons (before leg phase relations)"),
        layout.roles.len(),
    )
    .panel_size(420, 260);
    for (g, group) in layout.groups.iter().enumerate() {
        for (r, role) in layout.roles.iter().enumerate() {
            let idx = g * layout.roles.len() + r;
            let pts = t
                .iter()
                .zip(&rec.motor_rad)
                .map(|(&t, m)| (t, m[idx]))
                .collect();
            fig = fig.panel(
                Panel::new(format!("{group} {role}"), "time (s)", "offset (rad)")
                    .line(Series::faint(pts, PALETTE[r % PALETTE.len()], 1.0).with_width(2)),
            );
        }
    }
    written.extend(fig.save(&out_dir.join("motor_neurons"))?);

    // Every leg's joint targets.
    let roles = spec.joint_roles.len();
    let mut fig = Figure::new(format!("{title}: joint targets (rad)"), roles).panel_size(420, 260);
    for (r, role) in spec.joint_roles.iter().enumerate() {
        let mut panel = Panel::new(format!("{role} joints"), "time (s)", "angle (rad)");
        let mut j = 0;
        for (l, leg) in spec.legs.iter().enumerate() {
            let idx = j + r;
            j += leg.joints.len();
            let pts = t
                .iter()
                .zip(&rec.joints_rad)
                .map(|(&t, q)| (t, q[idx]))
                .collect();
            panel = panel.line(Series::new(
                leg.name.clone(),
                pts,
                PALETTE[l % PALETTE.len()],
            ));
        }
        fig = fig.panel(panel);
    }
    written.extend(fig.save(&out_dir.join("joints"))?);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_every_joint_and_writes_every_file() {
        let robot = robot_model::RobotModel::load_by_name("morf").unwrap();
        let policy = load_policy(
            &robot.spec,
            &PolicySource::Random {
                controller: ControllerKind::CpgRbf,
                encoding: Encoding::SemiIndirect,
                seed: 3,
            },
        )
        .unwrap();
        let rec = record(&robot.spec, &policy, 1.0).unwrap();
        assert_eq!(rec.joints_rad[0].len(), 18);
        assert_eq!(rec.motor_rad[0].len(), 9, "3 groups x 3 roles");
        assert_eq!(
            rec.motor_rad.len(),
            rec.period_updates.ceil() as usize + 1,
            "one period"
        );
        assert_eq!(rec.time_s.len(), rec.period_updates.ceil() as usize);
        let dir = tempfile::tempdir().unwrap();
        let files = write_outputs(&robot.spec, &policy, &rec, dir.path(), "test").unwrap();
        assert_eq!(files.len(), 9);
        let csv = std::fs::read_to_string(dir.path().join("joints.csv")).unwrap();
        let header = csv.lines().next().unwrap();
        assert!(
            header.contains("l1_tc_rad") && header.contains("r3_ft_rad"),
            "{header}"
        );
        assert_eq!(csv.lines().count(), rec.time_s.len() + 1);
    }
}

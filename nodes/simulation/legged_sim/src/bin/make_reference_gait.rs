//! Writes a robot's open-loop reference gait (a CPG-RBF policy file) from hand-set joint
//! waves, e.g.
//!
//! ```text
//! cargo run --release -p legged_sim --bin make_reference_gait -- --robot morf \
//!     --wave TC=0.3,0 --wave CF=0.35,-1.5708,lift --wave FT=0,0 > robots/morf/reference_gait.yaml
//! ```
//!
//! A wave `ROLE=AMPLITUDE_RAD,PHASE_RAD[,lift]` is `amplitude cos(psi - phase)` of the CPG phase
//! psi (only its positive half with `lift`).

use anyhow::{Context, bail};
use clap::Parser;
use cpg_rbf::cpg::NetworkSettings;
use legged_sim::RobotModel;
use legged_sim::gait::{RoleWave, fit_policy};

#[derive(Parser, Debug)]
struct Args {
    /// Robot folder name under robots/ (or CPG_RBF_ROBOTS_DIR).
    #[arg(long)]
    robot: String,
    /// CPG frequency parameter phi, rad per update (0.0942478 = 0.03 pi, ~0.9 Hz at 60 Hz).
    #[arg(long, default_value_t = 0.0942478)]
    phi_rad: f64,
    /// One per joint role, in role order: ROLE=AMPLITUDE_RAD,PHASE_RAD[,lift].
    #[arg(long = "wave", required = true)]
    waves: Vec<String>,
    /// Text for the policy's provenance note.
    #[arg(
        long,
        default_value = "hand-set open-loop reference gait (make_reference_gait)"
    )]
    note: String,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let model = RobotModel::load_by_name(&args.robot)?;
    let mut waves = Vec::new();
    for (i, w) in args.waves.iter().enumerate() {
        let (role, rest) = w
            .split_once('=')
            .with_context(|| format!("--wave {w}: expected ROLE=A,PHASE[,lift]"))?;
        if model.spec.joint_roles.get(i).map(String::as_str) != Some(role) {
            bail!(
                "--wave {w}: wave {i} must be for role {:?}",
                model.spec.joint_roles.get(i)
            );
        }
        let parts: Vec<&str> = rest.split(',').collect();
        if !(2..=3).contains(&parts.len()) || (parts.len() == 3 && parts[2] != "lift") {
            bail!("--wave {w}: expected ROLE=A,PHASE[,lift]");
        }
        waves.push(RoleWave {
            amplitude_rad: parts[0]
                .parse()
                .with_context(|| format!("--wave {w}: amplitude"))?,
            phase_rad: parts[1]
                .parse()
                .with_context(|| format!("--wave {w}: phase"))?,
            lift_only: parts.len() == 3,
        });
    }
    let network = NetworkSettings {
        phi_rad: args.phi_rad,
        ..NetworkSettings::default()
    };
    let mut policy = fit_policy(&model, network, &waves)?;
    policy.provenance.note = Some(format!("{}: {}", args.note, args.waves.join(" ")));
    print!("{}", policy.to_yaml());
    Ok(())
}

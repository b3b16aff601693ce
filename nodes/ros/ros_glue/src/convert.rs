//! Between the core's types and the suite's messages: a [`Policy`] travels as
//! `cpg_rbf_msgs/msg/Policy` (policy_manager -> controller, trainer -> sim_bridge).
//! Converting a message back validates it exactly as a policy file is validated.

use cpg_rbf::policy::Provenance;
use cpg_rbf::{
    ControllerKind, CoreError, Encoding, EpisodeScore, GaitReport, NetworkSettings, OutputMap,
    Policy, Termination,
};
use cpg_rbf_msgs::{msg, srv};

/// The message for library policy `name`.
pub fn policy_to_msg(name: &str, p: &Policy) -> msg::Policy {
    msg::Policy {
        name: name.to_string(),
        robot: p.robot.clone(),
        controller: p.controller.as_str().to_string(),
        encoding: p.encoding.as_str().to_string(),
        alpha: p.network.alpha,
        phi_rad: p.network.phi_rad,
        rate_hz: p.network.rate_hz,
        rbf_kernels: p.network.rbf_kernels as u32,
        rbf_variance: p.network.rbf_variance,
        output_map: p.network.output.as_str().to_string(),
        max_excursion_rad: p.network.output.max_excursion_rad(),
        groups: p.groups.clone(),
        joint_roles: p.roles.clone(),
        weights: p.params().to_vec(),
        seed: p.provenance.seed.unwrap_or(0),
        iteration: p.provenance.iteration.unwrap_or(0).min(u64::from(u32::MAX)) as u32,
        return_value: p.provenance.return_value.unwrap_or(0.0),
    }
}

/// The policy a message carries, and its name; a typed error naming the bad field
/// otherwise (unknown controller or encoding, wrong weight count, NaN, bad settings).
pub fn policy_from_msg(m: &msg::Policy) -> Result<(String, Policy), CoreError> {
    check_policy_msg_size(m)?;
    let controller: ControllerKind = m.controller.parse()?;
    let encoding: Encoding = m.encoding.parse()?;
    let network = NetworkSettings {
        alpha: m.alpha,
        phi_rad: m.phi_rad,
        rate_hz: m.rate_hz,
        rbf_kernels: m.rbf_kernels as usize,
        rbf_variance: m.rbf_variance,
        output: OutputMap::from_parts(&m.output_map, m.max_excursion_rad)?,
    };
    let provenance = Provenance {
        seed: Some(m.seed),
        iteration: Some(u64::from(m.iteration)),
        return_value: Some(m.return_value),
        experiment: None,
        note: Some(format!("received as {}", m.name)),
    };
    let policy = Policy::from_parts(
        m.robot.clone(),
        controller,
        encoding,
        network,
        m.groups.clone(),
        m.joint_roles.clone(),
        m.weights.clone(),
        provenance,
    )?;
    Ok((m.name.clone(), policy))
}

/// The sizes of a policy message against `cpg_rbf::policy::limits`, before anything in it
/// is copied or parsed: every string field (name, robot, controller, encoding, output_map,
/// each group and role) at most `MAX_NAME_BYTES`, at most `MAX_GROUPS` groups,
/// `MAX_JOINT_ROLES` roles and `MAX_WEIGHTS` weights. The error names the field and the
/// limit.
pub fn check_policy_msg_size(m: &msg::Policy) -> Result<(), CoreError> {
    use cpg_rbf::policy::limits;
    let bad = |field: &str, reason: String| CoreError::InvalidPolicy {
        field: field.to_string(),
        reason,
    };
    for (field, n, limit) in [
        ("groups", m.groups.len(), limits::MAX_GROUPS),
        ("joint_roles", m.joint_roles.len(), limits::MAX_JOINT_ROLES),
        ("weights", m.weights.len(), limits::MAX_WEIGHTS),
    ] {
        if n > limit {
            return Err(bad(
                field,
                format!("{n} entries, more than the limit {limit}"),
            ));
        }
    }
    let strings = [
        ("name", &m.name),
        ("robot", &m.robot),
        ("controller", &m.controller),
        ("encoding", &m.encoding),
        ("output_map", &m.output_map),
    ]
    .into_iter()
    .chain(m.groups.iter().map(|g| ("groups", g)))
    .chain(m.joint_roles.iter().map(|r| ("joint_roles", r)));
    for (field, text) in strings {
        if text.len() > limits::MAX_NAME_BYTES {
            return Err(bad(
                field,
                format!(
                    "{} bytes, longer than the limit {}",
                    text.len(),
                    limits::MAX_NAME_BYTES
                ),
            ));
        }
    }
    Ok(())
}

/// The name a termination travels under in RunEpisode responses.
pub fn termination_name(t: &Termination) -> &'static str {
    match t {
        Termination::Completed => "completed",
        Termination::Flipped { .. } => "flipped",
        Termination::NonFinite { .. } => "non_finite",
    }
}

/// A successful RunEpisode response for an episode's score and gait report (`robot`,
/// `policy_name` and `seed` left empty for the server to fill in).
pub fn episode_response(
    score: &EpisodeScore,
    gait: Option<&GaitReport>,
    sim_time_s: f64,
    wall_time_s: f64,
) -> srv::RunEpisodeResponse {
    srv::RunEpisodeResponse {
        success: true,
        message: String::new(),
        distance_m: score.distance_m,
        instability: score.instability,
        collision: score.collision,
        slippage: score.slippage,
        body_contact: score.body_contact,
        at_limit: score.at_limit,
        attitude: score.attitude,
        rate_limited: score.rate_limited,
        height_sd_m: score.height_sd_m,
        cost_of_transport: score.cost_of_transport.unwrap_or(f64::NAN),
        mean_power_w: score.mean_power_w,
        return_value: score.return_value,
        sim_time_s,
        wall_time_s,
        termination: termination_name(&score.termination).to_string(),
        gait_report_json: gait
            .map(|g| serde_json::to_string(g).expect("a gait report serialises"))
            .unwrap_or_default(),
        robot: String::new(),
        policy_name: String::new(),
        seed: 0,
    }
}

/// What a RunEpisode response carries: the score, the gait report (if the server sent one)
/// and the simulated seconds; `Err` with the server's message for a failed call, an
/// unknown termination or a malformed gait report.
pub fn episode_from_response(
    r: &srv::RunEpisodeResponse,
) -> Result<(EpisodeScore, Option<GaitReport>, f64), String> {
    if !r.success {
        return Err(format!("episode failed: {}", r.message));
    }
    let termination = match r.termination.as_str() {
        "completed" => Termination::Completed,
        "flipped" => Termination::Flipped {
            time_s: r.sim_time_s,
        },
        "non_finite" => Termination::NonFinite {
            time_s: r.sim_time_s,
        },
        other => return Err(format!("unknown termination {other:?}")),
    };
    let velocity_m_s = if r.sim_time_s > 0.0 {
        r.distance_m / r.sim_time_s
    } else {
        0.0
    };
    let gait = if r.gait_report_json.is_empty() {
        None
    } else {
        Some(
            serde_json::from_str::<GaitReport>(&r.gait_report_json)
                .map_err(|e| format!("gait_report_json: {e}"))?,
        )
    };
    Ok((
        EpisodeScore {
            distance_m: r.distance_m,
            velocity_m_s,
            instability: r.instability,
            collision: r.collision,
            slippage: r.slippage,
            body_contact: r.body_contact,
            at_limit: r.at_limit,
            attitude: r.attitude,
            rate_limited: r.rate_limited,
            height_sd_m: r.height_sd_m,
            gait_shortfall: cpg_rbf::reward::gait_shortfall(&termination, gait.as_ref()),
            cost_of_transport: r
                .cost_of_transport
                .is_finite()
                .then_some(r.cost_of_transport),
            mean_power_w: r.mean_power_w,
            return_value: r.return_value,
            termination,
        },
        gait,
        r.sim_time_s,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use cpg_rbf::robot::{Gait, JointSpec, LegPosition, LegSpec, RobotSpec, Side};

    fn quadruped() -> RobotSpec {
        let legs = [
            ("LF", Side::Left, LegPosition::Front, 0),
            ("RF", Side::Right, LegPosition::Front, 0),
            ("LH", Side::Left, LegPosition::Hind, 1),
            ("RH", Side::Right, LegPosition::Hind, 1),
        ]
        .into_iter()
        .map(|(n, side, position, k)| LegSpec {
            name: n.into(),
            side,
            position,
            joints: ["hip", "thigh", "calf"]
                .iter()
                .map(|j| JointSpec {
                    name: format!("{n}_{j}"),
                    lower_rad: -1.0,
                    upper_rad: 1.0,
                    initial_rad: 0.0,
                })
                .collect(),
            phase_offset: Gait::Trot.phase_offset(side, k),
            broken_pose_rad: None,
        })
        .collect();
        RobotSpec {
            name: "quad".into(),
            joint_roles: vec!["hip".into(), "thigh".into(), "calf".into()],
            left_mirror_signs: vec![-1.0, 1.0, 1.0],
            legs,
        }
    }

    #[test]
    fn a_policy_survives_the_message() {
        let spec = quadruped();
        let network = NetworkSettings {
            output: OutputMap::Tanh {
                max_excursion_rad: 0.6,
            },
            ..NetworkSettings::default()
        };
        let mut p = Policy::random(
            &spec,
            ControllerKind::CpgRbf,
            Encoding::SemiIndirect,
            network,
            0.03,
            5,
        );
        p.provenance.iteration = Some(17);
        p.provenance.return_value = Some(1.25);
        let m = policy_to_msg("quad_semi", &p);
        assert_eq!(m.weights.len(), 2 * 3 * 20);
        let (name, back) = policy_from_msg(&m).unwrap();
        assert_eq!(name, "quad_semi");
        assert_eq!(back.params(), p.params());
        assert_eq!(
            (back.controller, back.encoding, back.network),
            (p.controller, p.encoding, p.network)
        );
        assert_eq!((&back.groups, &back.roles), (&p.groups, &p.roles));
        back.layout_on(&spec).unwrap();
    }

    #[test]
    fn an_episode_score_survives_the_response() {
        let score = EpisodeScore {
            distance_m: 0.5,
            velocity_m_s: 0.1,
            instability: 0.2,
            collision: 0.01,
            slippage: 0.6,
            body_contact: 0.0,
            at_limit: 0.25,
            attitude: 0.125,
            rate_limited: 0.5,
            height_sd_m: 0.01,
            // A failed episode's: the most.
            gait_shortfall: cpg_rbf::gait::MAX_SHORTFALL,
            cost_of_transport: None,
            mean_power_w: 3.0,
            return_value: 0.7,
            termination: Termination::Flipped { time_s: 5.0 },
        };
        let gait = GaitReport {
            body_ground_contact: 0.5,
            body_height_min_m: 0.05,
            body_height_mean_m: 0.1,
            roll_p95_rad: 0.1,
            pitch_p95_rad: 0.2,
            at_limit: 0.25,
            rate_limited: 0.01,
            duty_factors: vec![],
            pair_phases: vec![],
            stance_foot_speed_median_m_s: Some(0.01),
            speed_m_s: 0.1,
            max_backslide_m: 0.02,
            legs_touching: 0.0,
            heading_change_rad: 0.4,
            sideways_m: -0.1,
            real_gait: false,
            failures: vec!["body off the ground 50 % of ticks (< 95 %)".into()],
            shortfall: 0.47,
        };
        let (back, g, sim_s) =
            episode_from_response(&episode_response(&score, Some(&gait), 5.0, 0.1)).unwrap();
        assert_eq!((back, g, sim_s), (score.clone(), Some(gait), 5.0));
        let (_, g, _) = episode_from_response(&episode_response(&score, None, 5.0, 0.1)).unwrap();
        assert_eq!(g, None);
        let failed = srv::RunEpisodeResponse {
            success: false,
            message: "no".into(),
            ..Default::default()
        };
        assert!(episode_from_response(&failed).unwrap_err().contains("no"));
    }

    #[test]
    fn bad_messages_name_the_field() {
        let spec = quadruped();
        let p = Policy::initial(
            &spec,
            ControllerKind::CpgRbf,
            Encoding::Indirect,
            NetworkSettings::default(),
        );
        let good = policy_to_msg("x", &p);
        let err = |edit: &dyn Fn(&mut msg::Policy)| {
            let mut m = good.clone();
            edit(&mut m);
            policy_from_msg(&m).unwrap_err().to_string()
        };
        assert!(err(&|m| m.weights[7] = f64::NAN).contains("weights.all.hip[7]"));
        assert!(
            err(&|m| {
                m.weights.pop();
            })
            .contains("59 values")
        );
        assert!(err(&|m| m.encoding = "mixed".into()).contains("unknown encoding"));
        assert!(err(&|m| m.controller = "".into()).contains("unknown controller"));
        assert!(err(&|m| m.rbf_variance = 0.0).contains("network.rbf_variance"));
        assert!(err(&|m| m.robot = " ".into()).contains("robot"));
        assert!(err(&|m| m.groups.push("all".into())).contains("unique"));
    }
}

//! Real physics (rapier): every robot stands, falls and walks as a physical robot should;
//! damage holds a leg off the ground; episodes are deterministic; bad inputs never reach a
//! joint. Kept to a few seconds in the dev profile (dependencies at opt-level 3).

use std::collections::BTreeMap;

use legged_sim::gait::reference_gait;
use legged_sim::{
    Controller, EpisodeRunner, EpisodeSettings, RobotModel, Sensors, SimError, SimSettings,
    Simulation, run_parallel,
};

const ROBOTS: [&str; 4] = ["morf", "morf_d", "laikago", "alpha"];

fn model(name: &str) -> RobotModel {
    RobotModel::load_by_name(name).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Holds the initial static pose: the spec's pose (broken legs at theirs) every tick.
fn stand(model: &RobotModel) -> impl FnMut(&Sensors, &mut [f64]) + use<> {
    let pose = model.spec.initial_pose_rad();
    move |_s: &Sensors, t: &mut [f64]| t.copy_from_slice(&pose)
}

#[test]
fn every_robot_stands_in_its_initial_pose_for_five_seconds() {
    //! At the physics every part of the suite runs a robot with (its folder's
    //! recommendation). With rapier's 2 Gauss-Seidel sweeps MORF's feet creep (1 cm in 5 s
    //! in the tibia-vertical stance): its folder asks for 8.
    for (name, settings) in ROBOTS
        .iter()
        .map(|&n| (n, SimSettings::for_robot(&model(n))))
    {
        let m = model(name);
        let mut sim = Simulation::new(&m, settings.clone()).unwrap();
        let mut runner = EpisodeRunner::new(&sim, EpisodeSettings::default()).unwrap();
        let limits: Vec<(f64, f64)> = m
            .spec
            .joints()
            .map(|j| (j.lower_rad, j.upper_rad))
            .collect();
        let mut start: Option<[f64; 3]> = None;
        let mut worst_limit = 0.0f64;
        let mut positions = Vec::new();
        let r = runner.run_observed(&mut sim, &mut stand(&m), 0, &mut |s| {
            start.get_or_insert(s.body_position_m);
            positions.push(s.body_position_m);
            for (q, (lo, hi)) in s.joint_position_rad.iter().zip(&limits) {
                worst_limit = worst_limit.max(lo - q).max(q - hi);
            }
            assert!(
                s.is_finite(),
                "{name}: non-finite sensors at {} s",
                s.time_s
            );
        });
        assert_eq!(
            r.score.termination,
            cpg_rbf::reward::Termination::Completed,
            "{name}"
        );
        let (a, b) = (start.unwrap(), *positions.last().unwrap());
        let drift = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2)).sqrt();
        assert!(
            drift < 0.01,
            "{name} ({settings:?}): body drifted {drift:.4} m in 5 s standing, from {a:?} to {b:?}"
        );
        assert!(
            worst_limit <= 1e-3,
            "{name}: a joint went {worst_limit} rad past its limit"
        );
        assert_eq!(
            r.body_ground_contact_fraction, 0.0,
            "{name}: the body touched the ground standing"
        );
        // Eq. (5)'s collision term must tell legs that come together from legs that do not:
        // standing still costs (almost) nothing. Alpha's folder once set 0.03 m, closer than
        // its middle and hind coxae ever are, and the term was 1 in every pose.
        assert!(
            r.score.collision < 0.01,
            "{name}: standing still costs a collision term of {} (its legs are {} m apart at \
             the closest, collision_max_dist_m is {} m)",
            r.score.collision,
            sim.sensors().min_leg_distance_m,
            m.collision_max_dist_m
        );
        assert!(r.score.return_value.is_finite());
    }
}

#[test]
fn a_body_dropped_from_ten_centimetres_lands_after_about_0_14_s() {
    let m = model("morf");
    let settings = SimSettings {
        spawn_clearance_m: 0.1,
        ..SimSettings::default()
    };
    let mut sim = Simulation::new(&m, settings).unwrap();
    let z0 = sim.sensors().body_position_m[2];
    let mut landed_s = None;
    for _ in 0..30 {
        sim.step();
        let s = sim.sensors();
        if s.foot_in_contact.iter().any(|&c| c) {
            landed_s = Some(s.time_s);
            break;
        }
    }
    let t = landed_s.expect("MORF never touched the ground");
    // free fall: sqrt(2 h / g) = 0.1428 s; contacts are seen at 60-Hz ticks (+-1 tick).
    assert!(
        (0.125..=0.165).contains(&t),
        "first contact after {t} s, free fall predicts 0.143 s"
    );
    assert!(
        sim.sensors().body_position_m[2] < z0 - 0.08,
        "the body fell {} m",
        z0 - sim.sensors().body_position_m[2]
    );
}

#[test]
fn imu_reads_gravity_at_rest() {
    let mut sim = Simulation::for_robot("morf", SimSettings::default()).unwrap();
    for _ in 0..30 {
        sim.step();
    }
    let a = sim.sensors().imu.linear_acceleration_m_s2;
    assert!(
        (a[2] - 9.81).abs() < 0.2 && a[0].abs() < 0.2 && a[1].abs() < 0.2,
        "specific force at rest {a:?}"
    );
    let w = sim.sensors().imu.angular_velocity_rad_s;
    assert!(
        w.iter().all(|v| v.abs() < 0.05),
        "angular velocity at rest {w:?}"
    );
}

/// Walks each robot's open-loop reference gait and checks it is a gait, not a lunge.
fn walk(name: &str) -> (legged_sim::EpisodeResult, Vec<Vec<bool>>, f64) {
    let m = model(name);
    let mut sim = Simulation::new(&m, SimSettings::for_robot(&m)).unwrap();
    let standing_z = sim.sensors().body_position_m[2];
    let mut runner = EpisodeRunner::new(&sim, EpisodeSettings::default()).unwrap();
    let mut contacts = Vec::new();
    let mut gait = reference_gait(&m).unwrap();
    let r = runner.run_observed(&mut sim, &mut gait, 0, &mut |s| {
        contacts.push(s.foot_in_contact.clone())
    });
    (r, contacts, standing_z)
}

#[test]
fn reference_gaits_walk_forward() {
    for (name, min_distance_m) in [("morf", 0.4), ("alpha", 0.5), ("laikago", 0.5)] {
        let (r, contacts, standing_z) = walk(name);
        assert_eq!(
            r.score.termination,
            cpg_rbf::reward::Termination::Completed,
            "{name}"
        );
        assert!(
            r.score.distance_m > min_distance_m,
            "{name} walked {} m in 5 s",
            r.score.distance_m
        );
        assert!(
            r.score.distance_m < 2.5,
            "{name}: {} m in 5 s is a lunge, not a gait",
            r.score.distance_m
        );
        assert!(
            r.mean_body_height_m > 0.8 * standing_z,
            "{name}: body height {} m, standing {standing_z} m",
            r.mean_body_height_m
        );
        assert!(
            r.body_ground_contact_fraction < 0.05,
            "{name}: body on the ground {} of the time",
            r.body_ground_contact_fraction
        );
        assert!(
            r.score.instability < 0.5,
            "{name}: instability {}",
            r.score.instability
        );
        // Every foot lifts some of the time and stands some of the time.
        let n = contacts.len() as f64;
        for foot in 0..contacts[0].len() {
            let stance = contacts.iter().filter(|c| c[foot]).count() as f64 / n;
            assert!(
                (0.3..0.97).contains(&stance),
                "{name}: foot {foot} in contact {stance} of the time"
            );
        }
    }
}

#[test]
fn morf_d_broken_leg_never_touches_the_ground() {
    let m = model("morf_d");
    let broken: Vec<usize> = (0..m.spec.legs.len())
        .filter(|&i| m.spec.legs[i].is_broken())
        .collect();
    assert_eq!(broken.len(), 1, "MORF-D has one broken leg");
    let leg = broken[0];
    let pose = m.spec.legs[leg].broken_pose_rad.clone().unwrap();
    let range = m.leg_joint_range(leg);
    let mut sim = Simulation::new(&m, SimSettings::default()).unwrap();
    let mut runner = EpisodeRunner::new(&sim, EpisodeSettings::default()).unwrap();
    let mut gait = reference_gait(&m).unwrap();
    let mut touched = 0;
    let mut worst = 0.0f64;
    let r = runner.run_observed(&mut sim, &mut gait, 0, &mut |s| {
        touched += usize::from(s.foot_in_contact[leg]);
        for (k, j) in range.clone().enumerate() {
            worst = worst.max((s.joint_position_rad[j] - pose[k]).abs());
        }
    });
    assert_eq!(
        touched, 0,
        "the broken leg touched the ground in {touched} ticks"
    );
    assert!(
        worst < 0.1,
        "the broken leg moved {worst} rad from its held pose"
    );
    assert!(
        r.score.distance_m > 0.05,
        "MORF-D walked {} m",
        r.score.distance_m
    );

    // Breaking a leg at run time holds it too (damage as a setting, any leg).
    let healthy = model("morf");
    let mut sim = Simulation::new(&healthy, SimSettings::default()).unwrap();
    sim.set_leg_broken(1, Some(&pose)).unwrap();
    for _ in 0..90 {
        sim.step();
    }
    let q = &sim.sensors().joint_position_rad[healthy.leg_joint_range(1)];
    assert!(
        q.iter().zip(&pose).all(|(a, b)| (a - b).abs() < 0.1),
        "L2 held at {q:?}, asked {pose:?}"
    );
    assert!(
        !sim.sensors().foot_in_contact[1],
        "the broken L2 still touches the ground"
    );
    assert!(sim.set_leg_broken(9, Some(&pose)).is_err());
    assert!(
        sim.set_leg_broken(1, Some(&[0.0, 9.0, 0.0])).is_err(),
        "a pose outside the limits is refused"
    );
}

#[test]
fn same_inputs_give_the_same_bits() {
    let m = model("morf");
    let run = |sim: &mut Simulation| {
        let mut runner = EpisodeRunner::new(sim, EpisodeSettings::default()).unwrap();
        let mut gait = reference_gait(&m).unwrap();
        let r = runner.run(sim, &mut gait, 7).deterministic_part();
        (r, runner.trace().clone())
    };
    let mut sim = Simulation::new(&m, SimSettings::default()).unwrap();
    let first = run(&mut sim);
    let reused = run(&mut sim);
    let fresh = run(&mut Simulation::new(&m, SimSettings::default()).unwrap());
    assert_eq!(
        first, reused,
        "a reset simulation must repeat the episode bit for bit"
    );
    assert_eq!(first, fresh, "a reset simulation must equal a fresh one");
    assert_eq!(
        first.0.score.distance_m.to_bits(),
        fresh.0.score.distance_m.to_bits()
    );
}

#[test]
fn parallel_episodes_are_identical_whatever_the_thread_count() {
    let m = model("morf");
    let settings = EpisodeSettings {
        duration_s: 1.0,
        ..EpisodeSettings::default()
    };
    let jobs = || {
        (0..4u64)
            .map(|seed| (reference_gait(&m).unwrap(), seed))
            .collect::<Vec<_>>()
    };
    let strip = |v: Vec<legged_sim::EpisodeResult>| {
        v.into_iter()
            .map(|r| r.deterministic_part())
            .collect::<Vec<_>>()
    };
    let one = strip(run_parallel(&m, &SimSettings::default(), &settings, jobs(), 1).unwrap());
    let two = strip(run_parallel(&m, &SimSettings::default(), &settings, jobs(), 2).unwrap());
    assert_eq!(one, two);
    let mut sim = Simulation::new(&m, SimSettings::default()).unwrap();
    let mut runner = EpisodeRunner::new(&sim, settings.clone()).unwrap();
    let serial = runner
        .run(&mut sim, &mut reference_gait(&m).unwrap(), 2)
        .deterministic_part();
    assert_eq!(one[2], serial, "job order and seeds are kept");
}

#[test]
fn bad_targets_never_reach_a_joint() {
    let m = model("morf");
    let mut sim = Simulation::new(&m, SimSettings::default()).unwrap();
    let n = sim.num_joints();
    assert!(matches!(
        sim.set_targets(&[0.0; 3]),
        Err(SimError::TargetLength {
            got: 3,
            expected: 18
        })
    ));
    let mut t = m.spec.initial_pose_rad();
    t[1] = f64::NAN;
    t[2] = f64::INFINITY;
    t[4] = 1e9; // clamped to the limit
    assert_eq!(sim.set_targets(&t).unwrap(), 2);
    for _ in 0..30 {
        sim.step();
    }
    let q = &sim.sensors().joint_position_rad;
    assert!(q.iter().all(|v| v.is_finite()));
    assert!(
        (q[1] - m.spec.legs[0].joints[1].initial_rad).abs() < 0.05,
        "NaN target moved l1_cf to {}",
        q[1]
    );
    assert!(
        sim.servo_commands_rad()[4] <= m.spec.legs[1].joints[1].upper_rad,
        "a huge target must be clamped"
    );

    // A controller that emits NaN: counted, the robot keeps standing, the return is finite.
    let mut nan = |_s: &Sensors, t: &mut [f64]| t.iter_mut().for_each(|v| *v = f64::NAN);
    let mut runner = EpisodeRunner::new(&sim, EpisodeSettings::default()).unwrap();
    let r = runner.run(&mut sim, &mut nan, 0);
    assert_eq!(r.rejected_targets, 300 * n as u64);
    assert!(
        r.score.return_value.is_finite() && r.score.distance_m.abs() < 0.01,
        "{r:?}"
    );
}

#[test]
fn a_flipped_robot_ends_the_episode_with_a_finite_penalty() {
    let m = model("laikago");
    let mut sim = Simulation::new(&m, SimSettings::default()).unwrap();
    // Any tilt counts as a flip here, so the walking trot "flips" at once.
    let settings = EpisodeSettings {
        flip_tilt_rad: 1e-4,
        ..EpisodeSettings::default()
    };
    let mut runner = EpisodeRunner::new(&sim, settings).unwrap();
    let r = runner.run(&mut sim, &mut reference_gait(&m).unwrap(), 0);
    assert!(
        matches!(
            r.score.termination,
            cpg_rbf::reward::Termination::Flipped { .. }
        ),
        "{:?}",
        r.score.termination
    );
    assert!(r.ticks < 300 && r.score.return_value.is_finite(), "{r:?}");
    let ok = runner.settings().clone();
    assert!(ok.flip_tilt_rad > 0.0);
}

#[test]
fn unsupported_urdf_content_is_rejected_with_the_element() {
    let src = legged_sim::robot_model::find_robot_dir("morf").unwrap();
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(src.join("robot.yaml"), dir.path().join("robot.yaml")).unwrap();
    let urdf = std::fs::read_to_string(src.join("morf.urdf"))
        .unwrap()
        .replacen(
            "<axis xyz=\"0 -1 0\"/>",
            "<axis xyz=\"0 -1 0\"/>\n    <dynamics damping=\"0.5\" friction=\"0\"/>",
            1,
        );
    std::fs::write(dir.path().join("morf.urdf"), urdf).unwrap();
    let m = RobotModel::load(dir.path()).unwrap();
    let e = Simulation::new(&m, SimSettings::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("morf.urdf") && e.contains("joint \"l1_cf\" dynamics"),
        "{e}"
    );
}

#[test]
fn broken_leg_side_is_a_setting() {
    let m = model("morf_d");
    let pose = m.spec.legs[4]
        .broken_pose_rad
        .clone()
        .expect("R2 broken by default");
    let left = m
        .with_broken_legs(&BTreeMap::from([("L2".to_string(), pose)]))
        .unwrap();
    let sim = Simulation::new(&left, SimSettings::default()).unwrap();
    assert!(sim.is_leg_broken(1) && !sim.is_leg_broken(4));
}

/// A controller that counts its calls, to check the runner's protocol.
struct Counting(usize, usize);
impl Controller for Counting {
    fn reset(&mut self, _seed: u64) {
        self.1 += 1;
    }
    fn targets(&mut self, _s: &Sensors, _t: &mut [f64]) {
        self.0 += 1;
    }
}

#[test]
fn the_runner_calls_the_controller_once_per_counted_tick() {
    let m = model("morf");
    let mut sim = Simulation::new(&m, SimSettings::default()).unwrap();
    let mut runner = EpisodeRunner::new(&sim, EpisodeSettings::default()).unwrap();
    let mut c = Counting(0, 0);
    let r = runner.run(&mut sim, &mut c, 0);
    assert_eq!((c.0, c.1), (300, 1), "300 ticks of 1/60 s, one reset");
    assert_eq!(r.ticks, 300);
    assert!((r.sim_time_s - 5.0).abs() < 1e-9);
    assert_eq!(r.physics_steps, 600, "dt 1/120 s");
}

#[test]
fn bad_policy_files_are_refused_before_any_joint_moves() {
    use legged_sim::gait::{NetworkController, Prerun, reference_gait_path};
    let morf = model("morf");
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(reference_gait_path(&morf)).unwrap();
    // a NaN weight
    let nan = dir.path().join("nan.yaml");
    let first_weight = text
        .lines()
        .find(|l| l.trim_start().starts_with("- "))
        .unwrap()
        .to_string();
    std::fs::write(&nan, text.replacen(&first_weight, "    - .nan", 1)).unwrap();
    let e = NetworkController::from_file(&morf, &nan, Prerun::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("nan.yaml"), "{e}");
    // a policy made for another robot's joints
    let laikago = model("laikago");
    let e = NetworkController::from_file(&morf, &reference_gait_path(&laikago), Prerun::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("policy"), "{e}");
    // a missing file
    let e = NetworkController::from_file(&morf, &dir.path().join("none.yaml"), Prerun::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("none.yaml"), "{e}");
}

/// MORF with its legs folded up over the body (the body is its lowest shape), spawned with
/// the body `clearance_m` above the floor, with or without gravity.
fn belly_sim(clearance_m: f64, gravity_m_s2: f64) -> Simulation {
    let mut m = model("morf");
    for leg in &mut m.spec.legs {
        for (j, q) in leg.joints.iter_mut().zip([0.0, 2.2, -1.6]) {
            j.initial_rad = q;
        }
    }
    let settings = SimSettings {
        spawn_clearance_m: clearance_m,
        gravity_m_s2,
        ..SimSettings::for_robot(&m)
    };
    Simulation::new(&m, settings).unwrap()
}

#[test]
fn regression_a_body_held_9_mm_above_the_floor_is_not_touching_it() {
    //! rapier keeps contact points up to its 2-cm prediction distance: counted as contact,
    //! MORF's body held level 9 mm above the floor "touched" it on 94 % of ticks, which
    //! inflated body contact, duty factors and slippage. Touching is now a gap of at most
    //! `contact_distance_m` (1 mm), measured on the poses after the step.
    let mut held = belly_sim(0.009, 0.0);
    for _ in 0..60 {
        held.step();
        assert!(
            !held.sensors().body_ground_contact,
            "9 mm above the floor is not contact (body at {:.4} m)",
            held.sensors().body_position_m[2]
        );
    }
    let mut resting = belly_sim(0.0005, 9.81);
    let mut touching = 0;
    for _ in 0..60 {
        resting.step();
        touching += usize::from(resting.sensors().body_ground_contact);
    }
    assert_eq!(
        touching, 60,
        "a body resting on the floor touches it every tick"
    );
    let mut dropped = belly_sim(0.009, 9.81);
    for _ in 0..60 {
        dropped.step();
    }
    assert!(
        dropped.sensors().body_ground_contact,
        "released, it falls the 9 mm and rests on the floor"
    );
}

#[test]
fn alphas_joint_ranges_keep_its_legs_off_its_body_and_each_other() {
    //! Alpha's joint ranges are ours (none are published; paper Fig. 5): chosen so that no
    //! command inside them puts a leg into its body or another leg. Each leg with every
    //! joint at its lower limit, its pose and its upper limit (27 combinations) while the
    //! others stand, and each pair of neighbouring legs of a side swung towards each other
    //! (their TCs at the facing limits). MORF's and Laikago's ranges are their makers' and
    //! are box limits: some combinations of them fold a tibia into the body, which the
    //! simulation collides (the body collides with every leg link but the first), as the
    //! real robot would; both stand clear of themselves.
    for name in ["morf", "laikago"] {
        let m = model(name);
        let (body, legs) = Simulation::new(&m, SimSettings::for_robot(&m))
            .unwrap()
            .clearances_m();
        assert!(
            body > 0.01 && legs > 0.01,
            "{name} standing: {body} m, {legs} m"
        );
    }
    let m = model("alpha");
    let pose = m.spec.initial_pose_rad();
    let clearances = |angles: &[f64]| {
        let mut mm = m.clone();
        let joints = mm.spec.legs.iter_mut().flat_map(|l| l.joints.iter_mut());
        for (joint, &a) in joints.zip(angles) {
            joint.initial_rad = a;
        }
        Simulation::new(&mm, SimSettings::for_robot(&mm))
            .unwrap()
            .clearances_m()
    };
    let mut checked = 0;
    for (l, leg) in m.spec.legs.iter().enumerate() {
        let range = m.leg_joint_range(l);
        let choices: Vec<[f64; 3]> = leg
            .joints
            .iter()
            .zip(&pose[range.clone()])
            .map(|(j, &p)| [j.lower_rad, p, j.upper_rad])
            .collect();
        for k in 0..27usize {
            let mut a = pose.clone();
            for (r, c) in choices.iter().enumerate() {
                a[range.start + r] = c[(k / 3usize.pow(r as u32)) % 3];
            }
            let (body, legs) = clearances(&a);
            assert!(
                body > 0.0 && legs > 0.0,
                "alpha {} at {:?}: {body:.4} m from the body, {legs:.4} m from a leg",
                leg.name,
                &a[range.clone()]
            );
            checked += 1;
        }
    }
    // Neighbours on a side swung towards each other: the front one's TC backwards, the
    // one behind it forwards (TC's sign: + moves a left leg backward, a right one forward).
    for side in ["L", "R"] {
        for (front, back) in [("1", "2"), ("2", "3")] {
            let idx = |n: &str| m.spec.leg_index(&format!("{side}{n}")).unwrap();
            let (f, b) = (idx(front), idx(back));
            let tc = |l: usize| m.leg_joint_range(l).start;
            let j = |l: usize| &m.spec.legs[l].joints[0];
            let mut a = pose.clone();
            let left = side == "L";
            a[tc(f)] = if left { j(f).upper_rad } else { j(f).lower_rad };
            a[tc(b)] = if left { j(b).lower_rad } else { j(b).upper_rad };
            let (body, legs) = clearances(&a);
            assert!(
                body > 0.0 && legs > 0.0,
                "alpha {side}{front} back, {side}{back} forward: {body:.4} m, {legs:.4} m"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 6 * 27 + 4);
}

#[test]
fn legs_that_touch_each_other_are_sensed_on_their_shapes() {
    //! Laikago's thighs reach from -30 to 225 deg: its left front leg swung back under the
    //! body and its left hind leg forward meet (as pass 7's indirect policy's did in a
    //! third of its ticks). Sensed in the pose the simulation is built in.
    let m = model("laikago");
    let with_thighs = |front_rad: f64, hind_rad: f64| {
        let mut mm = m.clone();
        for (leg, thigh_rad) in [("LF", front_rad), ("LH", hind_rad)] {
            mm.spec.legs[m.spec.leg_index(leg).unwrap()].joints[1].initial_rad = thigh_rad;
        }
        Simulation::new(&mm, SimSettings::for_robot(&mm)).unwrap()
    };
    let standing = Simulation::new(&m, SimSettings::for_robot(&m)).unwrap();
    assert!(!standing.sensors().legs_touching);
    let apart = with_thighs(1.4, 0.2);
    let gap = apart.clearances_m().1;
    assert!(gap > 0.01 && !apart.sensors().legs_touching, "{gap} m");
    let meeting = with_thighs(1.4, -0.3);
    assert_eq!(meeting.clearances_m().1, 0.0);
    assert!(meeting.sensors().legs_touching);
}

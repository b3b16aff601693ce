//! Every robot folder shipped parses into a valid model; every URDF inertia is physical; bad
//! files give errors that name the file and the element or field.

use std::path::PathBuf;

use robot_model::{ModelError, RobotModel, available_robots, find_robot_dir};

fn robots_dir() -> PathBuf {
    cpg_rbf::workspace_root().join("robots")
}

#[test]
fn every_shipped_robot_folder_loads() {
    let names = available_robots();
    for want in ["morf", "morf_d", "laikago", "alpha"] {
        assert!(
            names.iter().any(|n| n == want),
            "robot {want} missing from {names:?}"
        );
    }
    for name in &names {
        let m = RobotModel::load_by_name(name).unwrap_or_else(|e| panic!("robot {name}: {e}"));
        assert_eq!(m.spec.name, *name, "name in {}", m.config_path.display());
        assert_eq!(m.foot_links.len(), m.spec.legs.len());
        assert_eq!(m.actuators.len(), m.spec.num_joints());
        assert!(
            m.mass_kg > 0.5 && m.mass_kg < 50.0,
            "{name}: mass {} kg",
            m.mass_kg
        );
        for a in &m.actuators {
            assert!(
                a.torque_limit_nm > 0.0 && a.speed_limit_rad_s <= a.no_load_speed_rad_s,
                "{name}: {a:?}"
            );
        }
    }
}

#[test]
fn robots_have_the_papers_shape() {
    let morf = RobotModel::load_by_name("morf").unwrap();
    assert_eq!(morf.spec.num_joints(), 18);
    assert_eq!(morf.spec.joint_names()[..3], ["l1_tc", "l1_cf", "l1_ft"]);
    assert_eq!(*morf.spec.joint_names().last().unwrap(), "r3_ft");
    let group0: Vec<&str> = morf
        .spec
        .legs
        .iter()
        .filter(|l| l.phase_offset == 0.0)
        .map(|l| l.name.as_str())
        .collect();
    assert_eq!(group0, ["L1", "L3", "R2"], "tripod groups");
    assert!(
        (morf.mass_kg - 3.58).abs() < 1e-6,
        "MORF mass {}",
        morf.mass_kg
    );
    assert_eq!(morf.actuators[0].speed_limit_rad_s, 1.8);

    let laikago = RobotModel::load_by_name("laikago").unwrap();
    assert_eq!(laikago.spec.num_joints(), 12);
    let trot0: Vec<&str> = laikago
        .spec
        .legs
        .iter()
        .filter(|l| l.phase_offset == 0.0)
        .map(|l| l.name.as_str())
        .collect();
    assert_eq!(trot0, ["LF", "RH"], "trot pairs are diagonal");
    assert_eq!(
        laikago.actuators[0].torque_limit_nm, 18.954,
        "hip torque from the URDF"
    );
    assert_eq!(
        laikago.actuators[1].torque_limit_nm, 40.0,
        "thigh torque from the URDF"
    );

    let alpha = RobotModel::load_by_name("alpha").unwrap();
    assert_eq!(alpha.spec.num_joints(), 18);
    let range = |leg: usize, j: usize| {
        let js = &alpha.spec.legs[leg].joints[j];
        js.upper_rad - js.lower_rad
    };
    assert!(
        range(0, 0) != range(1, 0) && range(1, 0) != range(2, 0),
        "Alpha's legs differ in range"
    );

    let morf_d = RobotModel::load_by_name("morf_d").unwrap();
    assert_eq!(
        morf_d.urdf_path.canonicalize().unwrap(),
        morf.urdf_path.canonicalize().unwrap()
    );
    let broken: Vec<&str> = morf_d
        .spec
        .legs
        .iter()
        .filter(|l| l.is_broken())
        .map(|l| l.name.as_str())
        .collect();
    assert_eq!(broken, ["R2"], "MORF-D breaks one middle leg");
    assert!(morf.spec.legs.iter().all(|l| !l.is_broken()));
    // which leg is broken is a setting
    let left = morf_d
        .with_broken_legs(
            &[("L2".to_string(), vec![0.0, 1.3, -1.8])]
                .into_iter()
                .collect(),
        )
        .unwrap();
    assert!(left.spec.legs[1].is_broken() && !left.spec.legs[4].is_broken());
}

#[test]
fn every_urdf_inertia_is_physical() {
    let mut checked = 0;
    for entry in std::fs::read_dir(robots_dir()).unwrap() {
        let dir = entry.unwrap().path();
        for f in std::fs::read_dir(&dir).into_iter().flatten() {
            let f = f.unwrap().path();
            if f.extension().is_some_and(|e| e == "urdf") {
                let robot = robot_model::urdf::read(&f).unwrap();
                for link in &robot.links {
                    let problem = robot_model::urdf::inertial_problem(&link.inertial);
                    assert!(
                        problem.is_none(),
                        "{} link {}: {problem:?}",
                        f.display(),
                        link.name
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 50, "only {checked} links checked");
}

/// A copy of robots/morf in a temp folder, with robot.yaml and/or the URDF edited.
fn edited_morf(
    yaml_edit: impl Fn(String) -> String,
    urdf_edit: impl Fn(String) -> String,
) -> tempfile::TempDir {
    let src = find_robot_dir("morf").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let yaml = std::fs::read_to_string(src.join("robot.yaml")).unwrap();
    let urdf = std::fs::read_to_string(src.join("morf.urdf")).unwrap();
    std::fs::write(dir.path().join("robot.yaml"), yaml_edit(yaml)).unwrap();
    std::fs::write(dir.path().join("morf.urdf"), urdf_edit(urdf)).unwrap();
    dir
}

fn load_err(dir: &tempfile::TempDir) -> (ModelError, String) {
    let Err(e) = RobotModel::load(dir.path()) else {
        panic!("loading {} must fail", dir.path().display())
    };
    let s = e.to_string();
    (e, s)
}

/// The error of loading MORF with `from` replaced by `to` in its robot.yaml.
fn yaml_edit_err(from: &str, to: &str) -> (ModelError, String) {
    load_err(&edited_morf(|y| y.replace(from, to), |u| u))
}

#[test]
fn malformed_yaml_names_file_and_line() {
    let (e, s) = yaml_edit_err("base_link: base_link", "base_link: [unclosed");
    assert!(matches!(e, ModelError::Yaml { line: Some(_), .. }), "{e:?}");
    assert!(s.contains("robot.yaml:"), "{s}");
}

#[test]
fn unknown_key_is_rejected_with_its_name() {
    let (_, s) = yaml_edit_err("gait: tripod", "gait: tripod\nstifness: 3");
    assert!(s.contains("robot.yaml") && s.contains("stifness"), "{s}");
    let (_, s) = yaml_edit_err("damping_nm_s_per_rad: 0.3", "damping: 0.3");
    assert!(s.contains("damping"), "{s}");
}

#[test]
fn joint_missing_from_urdf_names_joint_and_field() {
    let (e, s) = yaml_edit_err("[l2_tc, l2_cf, l2_ft]", "[l2_tc, l2_xx, l2_ft]");
    assert!(matches!(e, ModelError::NotInUrdf { .. }), "{e:?}");
    assert!(
        s.contains("legs[1] (L2).joints[1]") && s.contains("l2_xx") && s.contains("morf.urdf"),
        "{s}"
    );
}

#[test]
fn duplicate_joint_is_rejected() {
    let (e, s) = yaml_edit_err("[l2_tc, l2_cf, l2_ft]", "[l2_tc, l1_cf, l2_ft]");
    assert!(matches!(e, ModelError::Duplicate { .. }), "{e:?}");
    assert!(s.contains("l1_cf"), "{s}");
}

#[test]
fn limits_may_only_be_tightened_and_pose_must_be_inside() {
    let dir = edited_morf(
        |y| format!("{y}\njoint_limits_rad:\n  l1_cf: [-3.0, 1.0]\n"),
        |u| u,
    );
    let (_, s) = load_err(&dir);
    assert!(
        s.contains("joint_limits_rad.l1_cf") && s.contains("tighten"),
        "{s}"
    );
    let dir = edited_morf(
        |y| format!("{y}\njoint_limits_rad:\n  l1_cf: [0.6, 1.0]\n"),
        |u| u,
    );
    let (_, s) = load_err(&dir);
    assert!(s.contains("initial_rad") && s.contains("l1_cf"), "{s}");
    let dir = edited_morf(
        |y| format!("{y}\njoint_limits_rad:\n  l1_cf: [0.0, 1.0]\n"),
        |u| u,
    );
    let m = RobotModel::load(dir.path()).unwrap();
    assert_eq!(
        (
            m.spec.legs[0].joints[1].lower_rad,
            m.spec.legs[0].joints[1].upper_rad
        ),
        (0.0, 1.0)
    );
}

#[test]
fn malformed_urdf_names_file() {
    let dir = edited_morf(|y| y, |u| u.replace("</robot>", ""));
    let (e, s) = load_err(&dir);
    assert!(matches!(e, ModelError::UrdfParse { .. }), "{e:?}");
    assert!(s.contains("morf.urdf"), "{s}");
}

#[test]
fn mesh_geometry_is_rejected_not_dropped() {
    let dir = edited_morf(
        |y| y,
        |u| {
            u.replacen(
                r#"<sphere radius="0.012"/>"#,
                r#"<mesh filename="foot.stl"/>"#,
                1,
            )
        },
    );
    let (_, s) = load_err(&dir);
    assert!(
        s.contains("morf.urdf")
            && s.contains("link \"l1_foot\" collision[0]")
            && s.contains("mesh"),
        "{s}"
    );
}

#[test]
fn bad_inertia_names_the_link() {
    let dir = edited_morf(
        |y| y,
        |u| u.replacen(r#"izz="0.0129833333""#, r#"izz="-1""#, 1),
    );
    let (_, s) = load_err(&dir);
    assert!(
        s.contains("link \"base_link\" inertial") && s.contains("positive definite"),
        "{s}"
    );
}

#[test]
fn unsupported_joint_type_names_the_joint() {
    let dir = edited_morf(
        |y| y,
        |u| {
            u.replacen(
                r#"name="l1_tc" type="revolute""#,
                r#"name="l1_tc" type="prismatic""#,
                1,
            )
        },
    );
    let (_, s) = load_err(&dir);
    assert!(
        s.contains("joint \"l1_tc\"") && s.contains("Prismatic"),
        "{s}"
    );
}

#[test]
fn missing_robot_says_where_it_looked() {
    let e = RobotModel::load_by_name("no_such_robot")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no_such_robot") && e.contains("CPG_RBF_ROBOTS_DIR"),
        "{e}"
    );
}

#[test]
fn extends_overrides_and_detects_loops() {
    let dir = tempfile::tempdir().unwrap();
    let morf = find_robot_dir("morf").unwrap().canonicalize().unwrap();
    std::fs::write(
        dir.path().join("robot.yaml"),
        format!(
            "extends: {}/robot.yaml\nname: morf_light\nmass_kg: 2.0\n",
            morf.display()
        ),
    )
    .unwrap();
    let m = RobotModel::load(dir.path()).unwrap();
    assert_eq!((m.spec.name.as_str(), m.mass_kg), ("morf_light", 2.0));
    std::fs::write(dir.path().join("robot.yaml"), "extends: robot.yaml\n").unwrap();
    let e = RobotModel::load(dir.path()).unwrap_err().to_string();
    assert!(e.contains("extends"), "{e}");
}

#[test]
fn physics_hints_are_read_inherited_and_range_checked() {
    let laikago = RobotModel::load_by_name("laikago").unwrap();
    assert_eq!(
        (laikago.physics_substeps, laikago.physics_pgs_iterations),
        (Some(1), Some(16))
    );
    let morf_d = RobotModel::load_by_name("morf_d").unwrap();
    let morf = RobotModel::load_by_name("morf").unwrap();
    assert_eq!(
        (morf_d.physics_substeps, morf_d.physics_pgs_iterations),
        (morf.physics_substeps, morf.physics_pgs_iterations),
        "extends inherits the hints"
    );
    for (field, edit) in [
        (
            "physics_pgs_iterations",
            ("physics_pgs_iterations: 8", "physics_pgs_iterations: 0"),
        ),
        (
            "physics_substeps",
            ("physics_substeps: 1", "physics_substeps: 65"),
        ),
    ] {
        let dir = edited_morf(|y| y.replace(edit.0, edit.1), |u| u);
        let (e, s) = load_err(&dir);
        assert!(matches!(e, ModelError::InvalidValue { .. }), "{e:?}");
        assert!(
            s.contains("robot.yaml") && s.contains(field) && s.contains("1..=64"),
            "{s}"
        );
    }
}

/// `swap_policy alpha_indirect` ran on MORF: Alpha's joints have MORF's names. A policy's
/// robot must be the running robot or a configuration of it (same URDF).
#[test]
fn only_configurations_of_one_urdf_are_the_same_robot() {
    let load = |n: &str| RobotModel::load_by_name(n).expect(n);
    let (morf, morf_d, alpha, laikago) =
        (load("morf"), load("morf_d"), load("alpha"), load("laikago"));
    assert_eq!(
        morf.spec.joint_names(),
        alpha.spec.joint_names(),
        "the premise: Alpha's joints have MORF's names"
    );
    assert!(morf.same_robot_as(&morf_d) && morf_d.same_robot_as(&morf));
    assert!(morf.same_robot_as(&morf));
    assert!(!morf.same_robot_as(&alpha), "alpha is not morf");
    assert!(!alpha.same_robot_as(&morf_d));
    assert!(!morf.same_robot_as(&laikago));
}

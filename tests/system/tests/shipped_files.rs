//! Every file the repository ships loads with the loader that reads it in use: the
//! experiments (pibb_training), the policies (cpg_rbf, on the robot each names), the node
//! parameter files in `config/` (each node's own config), the robots with their reference
//! gaits and MORF's hardware.yaml. Counts guard against a glob that silently finds nothing.

use std::path::{Path, PathBuf};

use cpg_rbf::Policy;
use pibb_training::Experiment;
use robot_model::RobotModel;
use ros_glue::{Params, params::read_params_file, workspace_root};

/// The files of `dir` ending in `.yaml`, sorted.
fn yaml_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_experiment_loads_with_its_robot_and_initial_policy() {
    let files = yaml_files(&workspace_root().join("config/experiments"));
    for path in &files {
        // `load` validates every setting.
        let e = Experiment::load(path).unwrap_or_else(|err| panic!("{}: {err}", path.display()));
        let robot = e
            .load_robot()
            .unwrap_or_else(|err| panic!("{}: robot: {err}", path.display()));
        e.initial_policy(&robot, 0)
            .unwrap_or_else(|err| panic!("{}: initial policy: {err}", path.display()));
    }
    assert!(files.len() >= 17, "{} experiments found", files.len());
}

#[test]
fn every_policy_loads_on_the_robot_it_names() {
    let files = yaml_files(&workspace_root().join("config/policies"));
    for path in &files {
        let p = Policy::load(path).unwrap_or_else(|err| panic!("{}: {err}", path.display()));
        let robot = RobotModel::load_by_name(&p.robot)
            .unwrap_or_else(|err| panic!("{}: robot {}: {err}", path.display(), p.robot));
        Policy::load_for(path, &robot.spec)
            .unwrap_or_else(|err| panic!("{}: on {}: {err}", path.display(), p.robot));
    }
    assert!(files.len() >= 17, "{} policies found", files.len());
}

/// The parameters of `file` for node `name`, with those the node builder (ros_glue)
/// declares before the node's own already declared.
fn node_params(file: &Path, name: &str) -> Params {
    let fqn = format!("/{name}");
    let overrides =
        read_params_file(file, &fqn).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    assert!(
        !overrides.is_empty(),
        "{} gives no parameter",
        file.display()
    );
    let params = Params::new(fqn, overrides);
    let _: bool = params.declare("use_sim_time", false, "").get().unwrap();
    let _: String = params
        .declare("service_mapping", "cyclone".to_string(), "")
        .get()
        .unwrap();
    let _: Vec<String> = params
        .declare("dds_interfaces", vec!["127.0.0.1".to_string()], "")
        .get()
        .unwrap();
    params
}

#[test]
fn every_node_parameter_file_loads_with_its_nodes_config() {
    let files = yaml_files(&workspace_root().join("config"));
    for path in &files {
        let node = path.file_stem().unwrap().to_str().unwrap();
        let params = node_params(path, node);
        let what = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
        let robot = match node {
            "cpg_rbf_controller" => {
                let c = cpg_rbf_controller::ControllerConfig::declare(&params)
                    .unwrap_or_else(|e| panic!("{}", what(&e)));
                c.runner
                    .validate()
                    .unwrap_or_else(|e| panic!("{}", what(&e)));
                Some(c.robot)
            }
            "policy_manager" => {
                let c = policy_manager::ManagerConfig::declare(&params)
                    .unwrap_or_else(|e| panic!("{}", what(&e)));
                let robot =
                    RobotModel::load_by_name(&c.robot).unwrap_or_else(|e| panic!("{}", what(&e)));
                policy_manager::FaultMap::parse(&c.fault_policies, &robot.spec)
                    .unwrap_or_else(|e| panic!("{}", what(&e)));
                Some(c.robot)
            }
            "sim_bridge" => {
                let c = sim_bridge::SimBridgeConfig::declare(&params)
                    .unwrap_or_else(|e| panic!("{}", what(&e)));
                Some(c.robot)
            }
            "hardware_bridge" => {
                let c = hardware_bridge::HardwareBridgeConfig::declare(&params)
                    .unwrap_or_else(|e| panic!("{}", what(&e)));
                hardware_bridge::resolve_hardware_config(&c.hardware_config)
                    .unwrap_or_else(|e| panic!("{}", what(&e)));
                Some(c.robot)
            }
            "bag_recorder" => {
                bag_recorder::node::RecorderConfig::declare(&params)
                    .unwrap_or_else(|e| panic!("{}", what(&e)));
                None
            }
            other => panic!("{}: no loader known for node {other}", path.display()),
        };
        // Every parameter of the file is one the node declares (as at its start).
        params
            .check_all_used()
            .unwrap_or_else(|e| panic!("{}", what(&e)));
        if let Some(robot) = robot {
            RobotModel::load_by_name(&robot).unwrap_or_else(|e| panic!("{}", what(&e)));
        }
    }
    assert!(files.len() >= 5, "{} parameter files found", files.len());
}

#[test]
fn every_robot_and_the_hardware_config_load() {
    let robots = workspace_root().join("robots");
    let mut found = 0;
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&robots)
        .expect("robots/")
        .map(|e| e.expect("dir entry").path())
        .filter(|d| d.join("robot.yaml").is_file())
        .collect();
    dirs.sort();
    let mut gaits = 0;
    for dir in &dirs {
        let model = RobotModel::load(dir.join("robot.yaml"))
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        found += 1;
        // The reference gait (a CPG-only policy) as the simulation and its benchmark load it.
        let gait = legged_sim::gait::reference_gait_path(&model);
        if gait.is_file() {
            legged_sim::gait::reference_gait(&model)
                .unwrap_or_else(|e| panic!("{}: {e}", gait.display()));
            gaits += 1;
        }
    }
    assert!(found >= 4, "{found} robots found");
    assert_eq!(
        gaits, found,
        "every robot folder ships a reference_gait.yaml"
    );

    // hardware.yaml as hardware_bridge reads it: against MORF's joints, then the backend
    // (limits that hold the initial pose).
    let model = RobotModel::load_by_name("morf").expect("morf");
    let path = robots.join("morf/hardware.yaml");
    let bridge =
        dynamixel_bridge::Bridge::from_file(&path, Some(&dynamixel_bridge::RobotJoint::of(&model)))
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    hardware_bridge::HardwareBackend::new(
        bridge,
        &model,
        hardware_bridge::HardwareOptions {
            hold_until_first_command: true,
            broken_pose_rad: hardware_bridge::DEFAULT_BROKEN_POSE_RAD.to_vec(),
        },
    )
    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}

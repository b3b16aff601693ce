//! The package's own interfaces (`msgs/msg`, `msgs/srv`, `msgs/action`).

use crate::TypeVisitor;

pub(crate) fn visit<V: TypeVisitor>(v: &mut V) {
    v.message::<msg::Policy>();
    v.message::<msg::ControllerState>();
    v.message::<msg::LegFaults>();
    v.message::<msg::EpisodeWorkerStatus>();
    v.message::<srv::SwapPolicyRequest>();
    v.message::<srv::SwapPolicyResponse>();
    v.service::<srv::SwapPolicy>();
    v.message::<srv::ListPoliciesRequest>();
    v.message::<srv::ListPoliciesResponse>();
    v.service::<srv::ListPolicies>();
    v.message::<srv::SetLegFaultRequest>();
    v.message::<srv::SetLegFaultResponse>();
    v.service::<srv::SetLegFault>();
    v.message::<srv::SetLegBrokenRequest>();
    v.message::<srv::SetLegBrokenResponse>();
    v.service::<srv::SetLegBroken>();
    v.message::<srv::RunEpisodeRequest>();
    v.message::<srv::RunEpisodeResponse>();
    v.service::<srv::RunEpisode>();
    v.message::<action::TrainGoal>();
    v.message::<action::TrainResult>();
    v.message::<action::TrainFeedback>();
    v.action::<action::Train>();
}

/// `cpg_rbf_msgs/msg/*`.
pub mod msg {
    use crate::{ConstValue, RosConstant, ros_message, std_msgs::Header};

    ros_message! {
        /// A trained CPG-RBF (or CPG-only) policy: everything a controller needs to run it.
        /// Published latched (reliable, transient local, depth 1) by policy_manager on
        /// `active_policy`:
        /// `ros2 topic echo --qos-durability transient_local /active_policy`.
        #[derive(Default)]
        ros_type = "cpg_rbf_msgs/msg/Policy";
        constants = &[
            RosConstant { name: "CONTROLLER_CPG_RBF", ros_type: "string", value: ConstValue::Str(Policy::CONTROLLER_CPG_RBF) },
            RosConstant { name: "CONTROLLER_CPG_ONLY", ros_type: "string", value: ConstValue::Str(Policy::CONTROLLER_CPG_ONLY) },
            RosConstant { name: "ENCODING_INDIRECT", ros_type: "string", value: ConstValue::Str(Policy::ENCODING_INDIRECT) },
            RosConstant { name: "ENCODING_SEMI_INDIRECT", ros_type: "string", value: ConstValue::Str(Policy::ENCODING_SEMI_INDIRECT) },
            RosConstant { name: "ENCODING_DIRECT", ros_type: "string", value: ConstValue::Str(Policy::ENCODING_DIRECT) },
        ];
        pub struct Policy {
            /// Policy name, unique in the library (e.g. `morf_indirect`).
            pub name: String,
            /// Robot the policy was trained for (e.g. `morf`, `morf_d`).
            pub robot: String,
            /// [`Policy::CONTROLLER_CPG_RBF`] or [`Policy::CONTROLLER_CPG_ONLY`].
            pub controller: String,
            /// [`Policy::ENCODING_INDIRECT`], `ENCODING_SEMI_INDIRECT` or `ENCODING_DIRECT`.
            pub encoding: String,
            /// SO(2) CPG gain alpha (dimensionless; paper 1.01).
            pub alpha: f64,
            /// SO(2) CPG rotation angle phi, in radians per update (paper 0.01 pi).
            pub phi_rad: f64,
            /// Update rate the policy was trained at, in Hz (paper 60).
            pub rate_hz: f64,
            /// Number of RBF kernels H (paper 20); kept but unused by `cpg_only`.
            pub rbf_kernels: u32,
            /// Common RBF variance sigma^2 (CPG-output units squared; paper 0.04).
            pub rbf_variance: f64,
            /// Output map: `clamp` (the paper; `""` means the same) or `tanh`.
            pub output_map: String,
            /// For `tanh`: the largest offset from the initial pose a target reaches, in rad.
            pub max_excursion_rad: f64,
            /// Weight-group names in weight order (`["all"]`, `["front","middle","hind"]`,
            /// one per leg for direct encoding).
            pub groups: Vec<String>,
            /// Joint roles within a leg, in weight order (e.g. `["TC","CF","FT"]`).
            pub joint_roles: Vec<String>,
            /// Weights in rad of joint offset per unit RBF activation, group-major, then
            /// joint role, then kernel: `weights[(g * roles + j) * kernels + h]`. For
            /// `cpg_only`, 2 per (group, role): gain (rad per unit CPG output), offset (rad).
            pub weights: Vec<f64>,
            /// Provenance: PI^BB random seed of the training run.
            pub seed: u64,
            /// Provenance: PI^BB iteration the weights come from.
            pub iteration: u32,
            /// Provenance: return (paper eq. 5, dimensionless) of the weights. Named
            /// `return_value` because `return` is a keyword in the languages rosidl
            /// generates code for.
            pub return_value: f64,
        }
    }

    impl Policy {
        /// `controller`: the CPG reshaped by the RBF layer.
        pub const CONTROLLER_CPG_RBF: &'static str = "cpg_rbf";
        /// `controller`: CPG outputs scaled and offset per joint.
        pub const CONTROLLER_CPG_ONLY: &'static str = "cpg_only";
        /// `encoding`: one weight set shared by all legs.
        pub const ENCODING_INDIRECT: &'static str = "indirect";
        /// `encoding`: one weight set per contralateral leg pair.
        pub const ENCODING_SEMI_INDIRECT: &'static str = "semi_indirect";
        /// `encoding`: one weight set per leg.
        pub const ENCODING_DIRECT: &'static str = "direct";
    }

    ros_message! {
        /// State of the cpg_rbf_controller, every tick (reliable, volatile, depth 10):
        /// `ros2 topic echo /controller_state`.
        #[derive(Default)]
        ros_type = "cpg_rbf_msgs/msg/ControllerState";
        pub struct ControllerState {
            /// Stamp of the tick (sim time when `use_sim_time`).
            pub header: Header,
            /// Policy whose targets are sent (the new one while blending).
            pub active_policy: String,
            /// CPG phase atan2(o1, o0), in rad in (-pi, pi].
            pub phase_rad: f64,
            /// The two CPG neuron outputs (o0, o1), dimensionless in (-1, 1).
            #[serde(with = "crate::fixed_array")]
            pub cpg_outputs: [f64; 2],
            /// Current CPG rotation angle phi, in rad per update.
            pub phi_rad: f64,
            /// CPG frequency phi * rate / (2 pi), in Hz.
            pub frequency_hz: f64,
            /// Controller ticks since start.
            pub tick: u64,
            /// True while targets are blended from the previous to the active policy.
            pub blending: bool,
        }
    }

    ros_message! {
        /// Which legs are broken, and who said so (`leg_faults`, reliable, transient local):
        /// `ros2 topic pub --once /leg_faults cpg_rbf_msgs/msg/LegFaults "{broken_legs: [L2], source: topic}"`.
        #[derive(Default)]
        ros_type = "cpg_rbf_msgs/msg/LegFaults";
        constants = &[
            RosConstant { name: "SOURCE_SERVICE", ros_type: "string", value: ConstValue::Str(LegFaults::SOURCE_SERVICE) },
            RosConstant { name: "SOURCE_JOINT_TRACKING", ros_type: "string", value: ConstValue::Str(LegFaults::SOURCE_JOINT_TRACKING) },
            RosConstant { name: "SOURCE_SERVO_ERROR", ros_type: "string", value: ConstValue::Str(LegFaults::SOURCE_SERVO_ERROR) },
            RosConstant { name: "SOURCE_TOPIC", ros_type: "string", value: ConstValue::Str(LegFaults::SOURCE_TOPIC) },
        ];
        pub struct LegFaults {
            /// Stamp of the latest change.
            pub header: Header,
            /// Legs currently broken (robot config names, e.g. `L2`); empty = healthy.
            pub broken_legs: Vec<String>,
            /// What reported the latest change: one of the `SOURCE_*` constants.
            pub source: String,
        }
    }

    ros_message! {
        /// An episode worker's status and heartbeat, on `/episode_workers` (reliable,
        /// transient local, depth 1), ~10 Hz per worker:
        /// `ros2 topic echo --qos-durability transient_local --qos-reliability reliable /episode_workers`.
        #[derive(Default)]
        ros_type = "cpg_rbf_msgs/msg/EpisodeWorkerStatus";
        pub struct EpisodeWorkerStatus {
            /// Stamp of this heartbeat (the worker's system clock).
            pub header: Header,
            /// Unique name in the pool (the worker node's fully qualified name).
            pub name: String,
            /// Host it runs on.
            pub host: String,
            /// Changes at every start of the worker.
            pub instance: u64,
            /// Its RunEpisode service (absolute name).
            pub service: String,
            /// Episodes it runs at the same time.
            pub capacity: u32,
            /// Episodes running now.
            pub busy: u32,
            /// Robot folders it can simulate.
            pub robots: Vec<String>,
            /// Heartbeat number.
            pub sequence: u64,
        }
    }

    impl LegFaults {
        /// `source`: the set_leg_fault service.
        pub const SOURCE_SERVICE: &'static str = "service";
        /// `source`: a joint that did not follow its command.
        pub const SOURCE_JOINT_TRACKING: &'static str = "joint_tracking";
        /// `source`: a servo error reported by the hardware bridge's diagnostics.
        pub const SOURCE_SERVO_ERROR: &'static str = "servo_error";
        /// `source`: a LegFaults message received on the topic.
        pub const SOURCE_TOPIC: &'static str = "topic";
    }
}

/// `cpg_rbf_msgs/srv/*`.
pub mod srv {
    use crate::{msg::Policy, ros_message, ros_service};

    ros_message! {
        /// Request of [`SwapPolicy`].
        #[derive(Default, Eq, Hash)]
        ros_type = "cpg_rbf_msgs/srv/SwapPolicy_Request";
        pub struct SwapPolicyRequest {
            /// Name of the policy to activate.
            pub name: String,
        }
    }

    ros_message! {
        /// Response of [`SwapPolicy`].
        #[derive(Default, Eq, Hash)]
        ros_type = "cpg_rbf_msgs/srv/SwapPolicy_Response";
        pub struct SwapPolicyResponse {
            /// True when the requested policy is now active.
            pub success: bool,
            /// Human-readable reason, in particular of a refusal.
            pub message: String,
            /// The policy active after the call (unchanged on failure).
            pub active_policy: String,
        }
    }

    ros_service! {
        /// Make a library policy active by name; refused when unknown or not fitting the
        /// robot: `ros2 service call /policy_manager/swap_policy cpg_rbf_msgs/srv/SwapPolicy "{name: x}"`.
        ros_type = "cpg_rbf_msgs/srv/SwapPolicy";
        pub struct SwapPolicy(SwapPolicyRequest, SwapPolicyResponse);
    }

    ros_message! {
        /// Request of [`ListPolicies`]: no data (the rosidl filler octet).
        #[derive(Default, Eq, Hash)]
        ros_type = "cpg_rbf_msgs/srv/ListPolicies_Request";
        pub struct ListPoliciesRequest {
            /// Filler generated by rosidl for empty structures; always 0.
            pub structure_needs_at_least_one_member: u8,
        }
    }

    ros_message! {
        /// Response of [`ListPolicies`]: parallel arrays.
        #[derive(Default, Eq, Hash)]
        ros_type = "cpg_rbf_msgs/srv/ListPolicies_Response";
        pub struct ListPoliciesResponse {
            /// Policy names.
            pub names: Vec<String>,
            /// Robot of each policy.
            pub robots: Vec<String>,
            /// Encoding of each policy.
            pub encodings: Vec<String>,
            /// The active policy (empty if none).
            pub active_policy: String,
        }
    }

    ros_service! {
        /// List the policy library:
        /// `ros2 service call /policy_manager/list_policies cpg_rbf_msgs/srv/ListPolicies`.
        ros_type = "cpg_rbf_msgs/srv/ListPolicies";
        pub struct ListPolicies(ListPoliciesRequest, ListPoliciesResponse);
    }

    ros_message! {
        /// Request of [`SetLegFault`].
        #[derive(Default, Eq, Hash)]
        ros_type = "cpg_rbf_msgs/srv/SetLegFault_Request";
        pub struct SetLegFaultRequest {
            /// Leg names as in the robot config (e.g. `L2`); one unknown name fails the call.
            pub legs: Vec<String>,
            /// True: the legs are broken; false: they recovered.
            pub broken: bool,
        }
    }

    ros_message! {
        /// Response of [`SetLegFault`].
        #[derive(Default, Eq, Hash)]
        ros_type = "cpg_rbf_msgs/srv/SetLegFault_Response";
        pub struct SetLegFaultResponse {
            /// True when the fault set was updated.
            pub success: bool,
            /// Human-readable outcome.
            pub message: String,
            /// The policy active after the call.
            pub active_policy: String,
        }
    }

    ros_service! {
        /// Declare legs broken or recovered; policy_manager swaps to the mapped policy:
        /// `ros2 service call /policy_manager/set_leg_fault cpg_rbf_msgs/srv/SetLegFault "{legs: [L2], broken: true}"`.
        ros_type = "cpg_rbf_msgs/srv/SetLegFault";
        pub struct SetLegFault(SetLegFaultRequest, SetLegFaultResponse);
    }

    ros_message! {
        /// Request of [`SetLegBroken`].
        #[derive(Default, Eq, Hash)]
        ros_type = "cpg_rbf_msgs/srv/SetLegBroken_Request";
        pub struct SetLegBrokenRequest {
            /// Leg name as in the robot config (e.g. `L2`).
            pub leg: String,
            /// True: break the leg (static pose off the ground); false: repair it.
            pub broken: bool,
        }
    }

    ros_message! {
        /// Response of [`SetLegBroken`].
        #[derive(Default, Eq, Hash)]
        ros_type = "cpg_rbf_msgs/srv/SetLegBroken_Response";
        pub struct SetLegBrokenResponse {
            /// True when the leg is now in the requested state.
            pub success: bool,
            /// Human-readable outcome.
            pub message: String,
        }
    }

    ros_service! {
        /// Break or repair one leg of the simulated / bridged robot:
        /// `ros2 service call /sim_bridge/set_leg_broken cpg_rbf_msgs/srv/SetLegBroken "{leg: L2, broken: true}"`.
        ros_type = "cpg_rbf_msgs/srv/SetLegBroken";
        pub struct SetLegBroken(SetLegBrokenRequest, SetLegBrokenResponse);
    }

    ros_message! {
        /// Request of [`RunEpisode`].
        #[derive(Default)]
        ros_type = "cpg_rbf_msgs/srv/RunEpisode_Request";
        pub struct RunEpisodeRequest {
            /// The policy to roll out.
            pub policy: Policy,
            /// Seed of the episode's randomness.
            pub seed: u64,
            /// Episode length in simulated seconds (paper 5).
            pub duration_s: f64,
            /// Episode, physics and CPG pre-run settings as YAML (`legged_sim::RolloutSettings`);
            /// parts left out take the server's defaults.
            pub settings_yaml: String,
        }
    }

    ros_message! {
        /// Response of [`RunEpisode`]: the episode's score (paper eq. 5) and its terms.
        #[derive(Default)]
        ros_type = "cpg_rbf_msgs/srv/RunEpisode_Response";
        pub struct RunEpisodeResponse {
            /// True when the episode ran.
            pub success: bool,
            /// Human-readable outcome.
            pub message: String,
            /// Displacement along the walking axis, in m.
            pub distance_m: f64,
            /// Instability term (dimensionless).
            pub instability: f64,
            /// Collision term (dimensionless, 0..1; 1 = legs touching or closer than max_dist).
            pub collision: f64,
            /// Slippage: fraction of contact time a foot slid (0..1).
            pub slippage: f64,
            /// Fraction of the episode the body touched the ground (0..1).
            pub body_contact: f64,
            /// Fraction of joint-ticks with the target at a limit (0..1).
            pub at_limit: f64,
            /// Mean |roll| + |pitch|, in rad (pi for a failed episode).
            pub attitude: f64,
            /// Fraction of joint-ticks whose target the servo speed limit cut (0..1).
            pub rate_limited: f64,
            /// Standard deviation of the body height, in m.
            pub height_sd_m: f64,
            /// Cost of transport P / (m g v), dimensionless; NaN when the robot did not move forward.
            pub cost_of_transport: f64,
            /// Mean mechanical power, in W.
            pub mean_power_w: f64,
            /// Return (paper eq. 5, dimensionless).
            pub return_value: f64,
            /// Simulated time run, in s.
            pub sim_time_s: f64,
            /// Wall-clock time taken, in s.
            pub wall_time_s: f64,
            /// Why the episode ended (`completed`, `flipped`, `non_finite`, or `error`).
            pub termination: String,
            /// The gait report (JSON of `cpg_rbf::GaitReport`), empty on failure.
            pub gait_report_json: String,
            /// The robot the episode ran on (the policy's).
            pub robot: String,
            /// The request's policy name, echoed.
            pub policy_name: String,
            /// The request's seed, echoed.
            pub seed: u64,
        }
    }

    ros_service! {
        /// Roll out a policy in the simulation and score it (trainer -> sim_bridge):
        /// `ros2 service call /sim_bridge/run_episode cpg_rbf_msgs/srv/RunEpisode "{...}"`.
        ros_type = "cpg_rbf_msgs/srv/RunEpisode";
        pub struct RunEpisode(RunEpisodeRequest, RunEpisodeResponse);
    }
}

/// `cpg_rbf_msgs/action/*`.
pub mod action {
    use crate::{ros_action, ros_message};

    ros_message! {
        /// Goal of [`Train`].
        #[derive(Default, Eq, Hash)]
        ros_type = "cpg_rbf_msgs/action/Train_Goal";
        pub struct TrainGoal {
            /// Experiment YAML (robot, encoding, PI^BB settings), absolute or relative to
            /// the trainer's working directory.
            pub experiment_yaml_path: String,
            /// PI^BB iterations to run (0 = as in the experiment file).
            pub iterations: u32,
        }
    }

    ros_message! {
        /// Result of [`Train`].
        #[derive(Default)]
        ros_type = "cpg_rbf_msgs/action/Train_Result";
        pub struct TrainResult {
            /// True when training ran to the end.
            pub success: bool,
            /// Human-readable outcome.
            pub message: String,
            /// Best return seen (paper eq. 5, dimensionless).
            pub best_return: f64,
            /// Where the best policy was written (a policy file for policy_manager).
            pub best_policy_path: String,
        }
    }

    ros_message! {
        /// Feedback of [`Train`], once per iteration.
        #[derive(Default)]
        ros_type = "cpg_rbf_msgs/action/Train_Feedback";
        pub struct TrainFeedback {
            /// Iteration just completed (1-based).
            pub iteration: u32,
            /// Mean return of the iteration's rollouts (dimensionless).
            pub mean_return: f64,
            /// Best return so far (dimensionless).
            pub best_return: f64,
            /// Current PI^BB exploration variance sigma^2 (weight units squared).
            pub exploration_variance: f64,
        }
    }

    ros_action! {
        /// Train a policy with PI^BB from an experiment file:
        /// `ros2 action send_goal /trainer/train cpg_rbf_msgs/action/Train "{experiment_yaml_path: x.yaml, iterations: 100}" --feedback`.
        ros_type = "cpg_rbf_msgs/action/Train";
        pub struct Train(TrainGoal, TrainResult, TrainFeedback);
    }
}

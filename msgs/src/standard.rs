//! Standard ROS 2 interfaces the suite uses. Field order and types are those of ROS 2
//! Jazzy's common_interfaces / rcl_interfaces / geometry2 (identical in Humble); the field
//! lines are kept in `tests/reference/` and checked with `rosidl_adapter`.

use crate::TypeVisitor;

pub(crate) fn visit<V: TypeVisitor>(v: &mut V) {
    v.message::<builtin_interfaces::Time>();
    v.message::<builtin_interfaces::Duration>();
    v.message::<std_msgs::Header>();
    v.message::<std_msgs::Float64>();
    v.message::<std_msgs::Bool>();
    v.message::<std_msgs::String>();
    v.message::<std_msgs::Empty>();
    v.message::<geometry_msgs::Vector3>();
    v.message::<geometry_msgs::Point>();
    v.message::<geometry_msgs::Quaternion>();
    v.message::<geometry_msgs::Pose>();
    v.message::<geometry_msgs::PoseWithCovariance>();
    v.message::<geometry_msgs::PoseStamped>();
    v.message::<geometry_msgs::Twist>();
    v.message::<geometry_msgs::TwistWithCovariance>();
    v.message::<geometry_msgs::TwistStamped>();
    v.message::<geometry_msgs::Transform>();
    v.message::<geometry_msgs::TransformStamped>();
    v.message::<tf2_msgs::TFMessage>();
    v.message::<sensor_msgs::JointState>();
    v.message::<sensor_msgs::Imu>();
    v.message::<nav_msgs::Odometry>();
    v.message::<trajectory_msgs::JointTrajectory>();
    v.message::<trajectory_msgs::JointTrajectoryPoint>();
    v.message::<rosgraph_msgs::Clock>();
    v.message::<diagnostic_msgs::DiagnosticArray>();
    v.message::<diagnostic_msgs::DiagnosticStatus>();
    v.message::<diagnostic_msgs::KeyValue>();
    v.message::<std_srvs::TriggerRequest>();
    v.message::<std_srvs::TriggerResponse>();
    v.service::<std_srvs::Trigger>();
    v.message::<std_srvs::SetBoolRequest>();
    v.message::<std_srvs::SetBoolResponse>();
    v.service::<std_srvs::SetBool>();
    v.message::<std_srvs::EmptyRequest>();
    v.message::<std_srvs::EmptyResponse>();
    v.service::<std_srvs::Empty>();
}

/// `builtin_interfaces`: time stamps and durations.
pub mod builtin_interfaces {
    use std::time::Duration as StdDuration;

    use crate::ros_message;

    ros_message! {
        /// A point in time: seconds and nanoseconds since the clock's epoch (Unix epoch for
        /// the system clock, simulation start for `/clock`).
        #[derive(Default, Copy, Eq, Hash, PartialOrd, Ord)]
        ros_type = "builtin_interfaces/msg/Time";
        pub struct Time {
            /// Whole seconds.
            pub sec: i32,
            /// Nanoseconds past `sec`, in 0..1e9.
            pub nanosec: u32,
        }
    }

    impl Time {
        /// Time from nanoseconds since the epoch (saturating outside the `i32` seconds
        /// range).
        pub fn from_nanos(nanos: i64) -> Time {
            let sec = nanos.div_euclid(1_000_000_000);
            let nanosec = nanos.rem_euclid(1_000_000_000) as u32;
            match i32::try_from(sec) {
                Ok(sec) => Time { sec, nanosec },
                Err(_) if sec < 0 => Time {
                    sec: i32::MIN,
                    nanosec: 0,
                },
                Err(_) => Time {
                    sec: i32::MAX,
                    nanosec: 999_999_999,
                },
            }
        }

        /// Nanoseconds since the epoch.
        pub fn to_nanos(&self) -> i64 {
            i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
        }

        /// Seconds since the epoch, as a float.
        pub fn as_secs_f64(&self) -> f64 {
            f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
        }
    }

    ros_message! {
        /// A signed span of time.
        #[derive(Default, Copy, Eq, Hash, PartialOrd, Ord)]
        ros_type = "builtin_interfaces/msg/Duration";
        pub struct Duration {
            /// Whole seconds (may be negative).
            pub sec: i32,
            /// Nanoseconds added to `sec`, in 0..1e9.
            pub nanosec: u32,
        }
    }

    impl Duration {
        /// Duration from signed nanoseconds (saturating).
        pub fn from_nanos(nanos: i64) -> Duration {
            let t = Time::from_nanos(nanos);
            Duration {
                sec: t.sec,
                nanosec: t.nanosec,
            }
        }

        /// Signed nanoseconds.
        pub fn to_nanos(&self) -> i64 {
            i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
        }

        /// Seconds, as a float.
        pub fn as_secs_f64(&self) -> f64 {
            f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
        }
    }

    impl From<StdDuration> for Duration {
        fn from(d: StdDuration) -> Duration {
            Duration::from_nanos(i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
        }
    }
}

/// `std_msgs`: header and plain values.
pub mod std_msgs {
    use crate::{builtin_interfaces::Time, ros_message};

    ros_message! {
        /// Stamp and coordinate frame of a message.
        #[derive(Default, Eq, Hash)]
        ros_type = "std_msgs/msg/Header";
        pub struct Header {
            /// When the data was taken (sim time when `use_sim_time`).
            pub stamp: Time,
            /// Coordinate frame (REP-105: `base_link`, `odom` ...), empty if none.
            // Spelled out: this module defines a message named `String`.
            pub frame_id: std::string::String,
        }
    }

    ros_message! {
        /// One float64.
        #[derive(Default)]
        ros_type = "std_msgs/msg/Float64";
        pub struct Float64 {
            /// The value (units given by the topic).
            pub data: f64,
        }
    }

    ros_message! {
        /// One bool.
        #[derive(Default, Eq, Hash)]
        ros_type = "std_msgs/msg/Bool";
        pub struct Bool {
            /// The value.
            pub data: bool,
        }
    }

    ros_message! {
        /// One string.
        #[derive(Default, Eq, Hash)]
        ros_type = "std_msgs/msg/String";
        pub struct String {
            /// The value.
            pub data: std::string::String,
        }
    }

    ros_message! {
        /// No data. On the wire it carries the one-octet filler rosidl generates.
        #[derive(Default, Eq, Hash)]
        ros_type = "std_msgs/msg/Empty";
        pub struct Empty {
            /// Filler generated by rosidl for empty structures; always 0.
            pub structure_needs_at_least_one_member: u8,
        }
    }
}

/// `geometry_msgs`: points, rotations, poses, velocities (SI units, REP-103).
pub mod geometry_msgs {
    use crate::{fixed_array, ros_message, std_msgs::Header};

    ros_message! {
        /// A 3-vector; units given by the field using it.
        #[derive(Default, Copy)]
        ros_type = "geometry_msgs/msg/Vector3";
        pub struct Vector3 {
            /// x (forward in `base_link`).
            pub x: f64,
            /// y (left in `base_link`).
            pub y: f64,
            /// z (up).
            pub z: f64,
        }
    }

    ros_message! {
        /// A position, in metres.
        #[derive(Default, Copy)]
        ros_type = "geometry_msgs/msg/Point";
        pub struct Point {
            /// x in metres.
            pub x: f64,
            /// y in metres.
            pub y: f64,
            /// z in metres.
            pub z: f64,
        }
    }

    ros_message! {
        /// A rotation as a unit quaternion (x, y, z, w); the default is the identity.
        #[derive(Copy)]
        ros_type = "geometry_msgs/msg/Quaternion";
        pub struct Quaternion {
            /// x
            pub x: f64,
            /// y
            pub y: f64,
            /// z
            pub z: f64,
            /// w (the scalar part; 1 for the identity)
            pub w: f64,
        }
    }

    impl Default for Quaternion {
        /// The identity rotation, as the `.msg` default (`float64 w 1`).
        fn default() -> Self {
            Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            }
        }
    }

    ros_message! {
        /// A position (metres) and orientation.
        #[derive(Default, Copy)]
        ros_type = "geometry_msgs/msg/Pose";
        pub struct Pose {
            /// Position in metres.
            pub position: Point,
            /// Orientation.
            pub orientation: Quaternion,
        }
    }

    ros_message! {
        /// A pose with its 6x6 covariance (x, y, z, rot x, rot y, rot z; row-major; m^2,
        /// m rad, rad^2).
        #[derive(Copy)]
        ros_type = "geometry_msgs/msg/PoseWithCovariance";
        pub struct PoseWithCovariance {
            /// The pose.
            pub pose: Pose,
            /// Row-major 6x6 covariance.
            #[serde(with = "fixed_array")]
            pub covariance: [f64; 36],
        }
    }

    impl Default for PoseWithCovariance {
        fn default() -> Self {
            PoseWithCovariance {
                pose: Pose::default(),
                covariance: [0.0; 36],
            }
        }
    }

    ros_message! {
        /// A stamped pose.
        #[derive(Default)]
        ros_type = "geometry_msgs/msg/PoseStamped";
        pub struct PoseStamped {
            /// Stamp and frame of the pose.
            pub header: Header,
            /// The pose in `header.frame_id`.
            pub pose: Pose,
        }
    }

    ros_message! {
        /// A velocity: linear in m/s, angular in rad/s.
        #[derive(Default, Copy)]
        ros_type = "geometry_msgs/msg/Twist";
        pub struct Twist {
            /// Linear velocity in m/s.
            pub linear: Vector3,
            /// Angular velocity in rad/s.
            pub angular: Vector3,
        }
    }

    ros_message! {
        /// A velocity with its 6x6 covariance (row-major).
        #[derive(Copy)]
        ros_type = "geometry_msgs/msg/TwistWithCovariance";
        pub struct TwistWithCovariance {
            /// The velocity.
            pub twist: Twist,
            /// Row-major 6x6 covariance.
            #[serde(with = "fixed_array")]
            pub covariance: [f64; 36],
        }
    }

    impl Default for TwistWithCovariance {
        fn default() -> Self {
            TwistWithCovariance {
                twist: Twist::default(),
                covariance: [0.0; 36],
            }
        }
    }

    ros_message! {
        /// A stamped velocity.
        #[derive(Default)]
        ros_type = "geometry_msgs/msg/TwistStamped";
        pub struct TwistStamped {
            /// Stamp and frame of the velocity.
            pub header: Header,
            /// The velocity in `header.frame_id`.
            pub twist: Twist,
        }
    }

    ros_message! {
        /// A rigid transform: translation in metres, then rotation.
        #[derive(Default, Copy)]
        ros_type = "geometry_msgs/msg/Transform";
        pub struct Transform {
            /// Translation in metres.
            pub translation: Vector3,
            /// Rotation.
            pub rotation: Quaternion,
        }
    }

    ros_message! {
        /// A transform from `header.frame_id` to `child_frame_id` (a TF edge).
        #[derive(Default)]
        ros_type = "geometry_msgs/msg/TransformStamped";
        pub struct TransformStamped {
            /// Stamp and parent frame (e.g. `odom`).
            pub header: Header,
            /// Child frame (e.g. `base_link`).
            pub child_frame_id: String,
            /// The transform.
            pub transform: Transform,
        }
    }
}

/// `tf2_msgs`: the `/tf` topic type.
pub mod tf2_msgs {
    use crate::{geometry_msgs::TransformStamped, ros_message};

    ros_message! {
        /// Transforms published on `/tf` and `/tf_static`.
        #[derive(Default)]
        ros_type = "tf2_msgs/msg/TFMessage";
        pub struct TFMessage {
            /// The transforms.
            pub transforms: Vec<TransformStamped>,
        }
    }
}

/// `sensor_msgs`: joint states and IMU data.
pub mod sensor_msgs {
    use crate::{
        fixed_array,
        geometry_msgs::{Quaternion, Vector3},
        ros_message,
        std_msgs::Header,
    };

    ros_message! {
        /// Measured state of named joints. Arrays are parallel to `name`; an array may be
        /// empty when that quantity is not measured.
        #[derive(Default)]
        ros_type = "sensor_msgs/msg/JointState";
        pub struct JointState {
            /// Stamp of the measurement.
            pub header: Header,
            /// Joint names (from the URDF).
            pub name: Vec<String>,
            /// Joint positions in rad (revolute) or m (prismatic).
            pub position: Vec<f64>,
            /// Joint velocities in rad/s or m/s.
            pub velocity: Vec<f64>,
            /// Joint efforts in N m or N.
            pub effort: Vec<f64>,
        }
    }

    ros_message! {
        /// An IMU reading. A covariance with element 0 = -1 means "not provided".
        ros_type = "sensor_msgs/msg/Imu";
        pub struct Imu {
            /// Stamp and IMU frame.
            pub header: Header,
            /// Orientation of the IMU frame in a fixed frame.
            pub orientation: Quaternion,
            /// Row-major 3x3 covariance of the orientation (rad^2).
            #[serde(with = "fixed_array")]
            pub orientation_covariance: [f64; 9],
            /// Angular velocity in rad/s.
            pub angular_velocity: Vector3,
            /// Row-major 3x3 covariance ((rad/s)^2).
            #[serde(with = "fixed_array")]
            pub angular_velocity_covariance: [f64; 9],
            /// Linear acceleration in m/s^2 (includes gravity).
            pub linear_acceleration: Vector3,
            /// Row-major 3x3 covariance ((m/s^2)^2).
            #[serde(with = "fixed_array")]
            pub linear_acceleration_covariance: [f64; 9],
        }
    }

    impl Default for Imu {
        fn default() -> Self {
            Imu {
                header: Header::default(),
                orientation: Quaternion::default(),
                orientation_covariance: [0.0; 9],
                angular_velocity: Vector3::default(),
                angular_velocity_covariance: [0.0; 9],
                linear_acceleration: Vector3::default(),
                linear_acceleration_covariance: [0.0; 9],
            }
        }
    }
}

/// `nav_msgs`: odometry.
pub mod nav_msgs {
    use crate::{
        geometry_msgs::{PoseWithCovariance, TwistWithCovariance},
        ros_message,
        std_msgs::Header,
    };

    ros_message! {
        /// Body pose in `header.frame_id` (e.g. `odom`) and velocity in `child_frame_id`
        /// (e.g. `base_link`).
        #[derive(Default)]
        ros_type = "nav_msgs/msg/Odometry";
        pub struct Odometry {
            /// Stamp and pose frame.
            pub header: Header,
            /// Frame of the twist.
            pub child_frame_id: String,
            /// Pose in metres / quaternion.
            pub pose: PoseWithCovariance,
            /// Velocity in m/s and rad/s.
            pub twist: TwistWithCovariance,
        }
    }
}

/// `trajectory_msgs`: joint trajectories (the controller's command).
pub mod trajectory_msgs {
    use crate::{builtin_interfaces::Duration, ros_message, std_msgs::Header};

    ros_message! {
        /// Joint targets over time; each point's arrays are parallel to `joint_names`.
        #[derive(Default)]
        ros_type = "trajectory_msgs/msg/JointTrajectory";
        pub struct JointTrajectory {
            /// Stamp the trajectory starts at (zero = "now").
            pub header: Header,
            /// Joint names (from the URDF).
            pub joint_names: Vec<String>,
            /// The points, in time order.
            pub points: Vec<JointTrajectoryPoint>,
        }
    }

    ros_message! {
        /// One point of a joint trajectory.
        #[derive(Default)]
        ros_type = "trajectory_msgs/msg/JointTrajectoryPoint";
        pub struct JointTrajectoryPoint {
            /// Joint positions in rad.
            pub positions: Vec<f64>,
            /// Joint velocities in rad/s (may be empty).
            pub velocities: Vec<f64>,
            /// Joint accelerations in rad/s^2 (may be empty).
            pub accelerations: Vec<f64>,
            /// Joint efforts in N m (may be empty).
            pub effort: Vec<f64>,
            /// When to reach the point, from `header.stamp`.
            pub time_from_start: Duration,
        }
    }
}

/// `rosgraph_msgs`: the `/clock` type.
pub mod rosgraph_msgs {
    use crate::{builtin_interfaces::Time, ros_message};

    ros_message! {
        /// Simulation time, published on `/clock` (best effort, depth 1).
        #[derive(Default, Copy, Eq, Hash)]
        ros_type = "rosgraph_msgs/msg/Clock";
        pub struct Clock {
            /// Current simulation time.
            pub clock: Time,
        }
    }
}

/// `diagnostic_msgs`: status reports (bad input counters, servo errors).
pub mod diagnostic_msgs {
    use crate::{ConstValue, RosConstant, ros_message, std_msgs::Header};

    ros_message! {
        /// A set of status reports, published on `/diagnostics`.
        #[derive(Default)]
        ros_type = "diagnostic_msgs/msg/DiagnosticArray";
        pub struct DiagnosticArray {
            /// Stamp of the reports.
            pub header: Header,
            /// The reports.
            pub status: Vec<DiagnosticStatus>,
        }
    }

    ros_message! {
        /// The status of one component.
        #[derive(Default, Eq, Hash)]
        ros_type = "diagnostic_msgs/msg/DiagnosticStatus";
        constants = &[
            RosConstant { name: "OK", ros_type: "byte", value: ConstValue::Int(DiagnosticStatus::OK as i64) },
            RosConstant { name: "WARN", ros_type: "byte", value: ConstValue::Int(DiagnosticStatus::WARN as i64) },
            RosConstant { name: "ERROR", ros_type: "byte", value: ConstValue::Int(DiagnosticStatus::ERROR as i64) },
            RosConstant { name: "STALE", ros_type: "byte", value: ConstValue::Int(DiagnosticStatus::STALE as i64) },
        ];
        pub struct DiagnosticStatus {
            /// One of [`DiagnosticStatus::OK`], `WARN`, `ERROR`, `STALE`.
            pub level: u8,
            /// Component name, e.g. `cpg_rbf_controller: input`.
            pub name: String,
            /// Human-readable summary.
            pub message: String,
            /// Hardware identifier (e.g. a servo id), empty if none.
            pub hardware_id: String,
            /// Key/value details (counters ...).
            pub values: Vec<KeyValue>,
        }
    }

    impl DiagnosticStatus {
        /// Level: all good.
        pub const OK: u8 = 0;
        /// Level: warning.
        pub const WARN: u8 = 1;
        /// Level: error.
        pub const ERROR: u8 = 2;
        /// Level: no recent data.
        pub const STALE: u8 = 3;
    }

    ros_message! {
        /// One key/value detail of a status.
        #[derive(Default, Eq, Hash)]
        ros_type = "diagnostic_msgs/msg/KeyValue";
        pub struct KeyValue {
            /// Key.
            pub key: String,
            /// Value, as text.
            pub value: String,
        }
    }
}

/// `std_srvs`: generic services.
pub mod std_srvs {
    use crate::{ros_message, ros_service};

    ros_message! {
        /// Request of [`Trigger`]: no data (the rosidl filler octet).
        #[derive(Default, Eq, Hash)]
        ros_type = "std_srvs/srv/Trigger_Request";
        pub struct TriggerRequest {
            /// Filler generated by rosidl for empty structures; always 0.
            pub structure_needs_at_least_one_member: u8,
        }
    }

    ros_message! {
        /// Response of [`Trigger`].
        #[derive(Default, Eq, Hash)]
        ros_type = "std_srvs/srv/Trigger_Response";
        pub struct TriggerResponse {
            /// True if the action succeeded.
            pub success: bool,
            /// Informational, e.g. the reason of a failure.
            pub message: String,
        }
    }

    ros_service! {
        /// `std_srvs/srv/Trigger`: do something, report success.
        ros_type = "std_srvs/srv/Trigger";
        pub struct Trigger(TriggerRequest, TriggerResponse);
    }

    ros_message! {
        /// Request of [`SetBool`].
        #[derive(Default, Eq, Hash)]
        ros_type = "std_srvs/srv/SetBool_Request";
        pub struct SetBoolRequest {
            /// The value to set.
            pub data: bool,
        }
    }

    ros_message! {
        /// Response of [`SetBool`].
        #[derive(Default, Eq, Hash)]
        ros_type = "std_srvs/srv/SetBool_Response";
        pub struct SetBoolResponse {
            /// True if the value was set.
            pub success: bool,
            /// Informational, e.g. the reason of a failure.
            pub message: String,
        }
    }

    ros_service! {
        /// `std_srvs/srv/SetBool`: switch something on or off.
        ros_type = "std_srvs/srv/SetBool";
        pub struct SetBool(SetBoolRequest, SetBoolResponse);
    }

    ros_message! {
        /// Request of [`Empty`]: no data (the rosidl filler octet).
        #[derive(Default, Eq, Hash)]
        ros_type = "std_srvs/srv/Empty_Request";
        pub struct EmptyRequest {
            /// Filler generated by rosidl for empty structures; always 0.
            pub structure_needs_at_least_one_member: u8,
        }
    }

    ros_message! {
        /// Response of [`Empty`]: no data (the rosidl filler octet).
        #[derive(Default, Eq, Hash)]
        ros_type = "std_srvs/srv/Empty_Response";
        pub struct EmptyResponse {
            /// Filler generated by rosidl for empty structures; always 0.
            pub structure_needs_at_least_one_member: u8,
        }
    }

    ros_service! {
        /// `std_srvs/srv/Empty`: a call without data (e.g. a reset).
        ros_type = "std_srvs/srv/Empty";
        pub struct Empty(EmptyRequest, EmptyResponse);
    }
}

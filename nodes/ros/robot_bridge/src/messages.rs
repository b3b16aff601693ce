//! The state messages a bridge publishes, built from what its backend measured. Pure: no
//! node, no publishing.

use cpg_rbf_msgs::{
    builtin_interfaces::Time,
    geometry_msgs::{
        Point, Pose, PoseWithCovariance, Quaternion, Twist, TwistWithCovariance, Vector3,
    },
    msg::LegFaults,
    nav_msgs::Odometry,
    sensor_msgs::{Imu, JointState},
    std_msgs::Header,
};

use crate::backend::{ImuReading, JointInfo, JointReading, OdometryReading};

fn header(stamp: Time, frame_id: &str) -> Header {
    Header {
        stamp,
        frame_id: frame_id.into(),
    }
}

fn vector3([x, y, z]: [f64; 3]) -> Vector3 {
    Vector3 { x, y, z }
}

/// `joint_states` (rad, rad/s, N m): the joints whose position was read, in joint-vector
/// order; velocities (efforts) only when every listed joint has one. `None` when no joint
/// was read (hardware before its first cycle): nothing to publish.
pub fn joint_state(
    stamp: Time,
    joints: &[JointInfo],
    readings: &[JointReading],
) -> Option<JointState> {
    let present: Vec<usize> = (0..joints.len().min(readings.len()))
        .filter(|&i| readings[i].position_rad.is_some())
        .collect();
    if present.is_empty() {
        return None;
    }
    let mut msg = JointState {
        header: header(stamp, ""),
        ..Default::default()
    };
    for &i in &present {
        msg.name.push(joints[i].name.clone());
        msg.position
            .push(readings[i].position_rad.unwrap_or(f64::NAN));
    }
    if present
        .iter()
        .all(|&i| readings[i].velocity_rad_s.is_some())
    {
        msg.velocity = present
            .iter()
            .map(|&i| readings[i].velocity_rad_s.unwrap_or(f64::NAN))
            .collect();
    }
    if present.iter().all(|&i| readings[i].effort_nm.is_some()) {
        msg.effort = present
            .iter()
            .map(|&i| readings[i].effort_nm.unwrap_or(f64::NAN))
            .collect();
    }
    Some(msg)
}

/// `imu` in `frame_id` (specific force: +9.81 m/s^2 z at rest); covariances unknown (0).
pub fn imu(stamp: Time, frame_id: &str, imu: &ImuReading) -> Imu {
    let [x, y, z, w] = imu.orientation_xyzw;
    Imu {
        header: header(stamp, frame_id),
        orientation: Quaternion { x, y, z, w },
        angular_velocity: vector3(imu.angular_velocity_rad_s),
        linear_acceleration: vector3(imu.linear_acceleration_m_s2),
        ..Default::default()
    }
}

/// `odom`: the pose of `base_frame_id` in `odom_frame_id`, the twist in `base_frame_id`
/// (REP-105); covariances unknown (0).
pub fn odometry(
    stamp: Time,
    odom_frame_id: &str,
    base_frame_id: &str,
    o: &OdometryReading,
) -> Odometry {
    let [x, y, z, w] = o.orientation_xyzw;
    let [px, py, pz] = o.position_m;
    Odometry {
        header: header(stamp, odom_frame_id),
        child_frame_id: base_frame_id.into(),
        pose: PoseWithCovariance {
            pose: Pose {
                position: Point {
                    x: px,
                    y: py,
                    z: pz,
                },
                orientation: Quaternion { x, y, z, w },
            },
            covariance: [0.0; 36],
        },
        twist: TwistWithCovariance {
            twist: Twist {
                linear: vector3(o.linear_velocity_m_s),
                angular: vector3(o.angular_velocity_rad_s),
            },
            covariance: [0.0; 36],
        },
    }
}

/// `leg_faults`: every leg the backend finds faulty (possibly none), source `servo_error`.
pub fn leg_faults(stamp: Time, broken_legs: Vec<String>) -> LegFaults {
    LegFaults {
        header: header(stamp, ""),
        broken_legs,
        source: LegFaults::SOURCE_SERVO_ERROR.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn joint(name: &str) -> JointInfo {
        JointInfo {
            name: name.into(),
            lower_rad: -1.0,
            upper_rad: 1.0,
            leg: 0,
        }
    }

    fn reading(p: Option<f64>, v: Option<f64>, e: Option<f64>) -> JointReading {
        JointReading {
            position_rad: p,
            velocity_rad_s: v,
            effort_nm: e,
        }
    }

    #[test]
    fn joint_states_leave_out_joints_not_read_and_partial_velocity_or_effort() {
        let joints = [joint("a"), joint("b"), joint("c")];
        let readings = [
            reading(Some(0.1), Some(1.0), Some(2.0)),
            reading(None, Some(9.0), Some(9.0)),
            reading(Some(0.3), Some(3.0), None),
        ];
        let msg = joint_state(Time::default(), &joints, &readings).expect("two joints read");
        assert_eq!(msg.name, ["a", "c"]);
        assert_eq!(msg.position, [0.1, 0.3]);
        assert_eq!(msg.velocity, [1.0, 3.0]);
        assert!(msg.effort.is_empty(), "c has no effort: none published");
        let none = [reading(None, None, None); 3];
        assert!(joint_state(Time::default(), &joints, &none).is_none());
    }

    #[test]
    fn odometry_is_the_base_in_the_odom_frame() {
        let o = OdometryReading {
            position_m: [1.0, 2.0, 3.0],
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
            linear_velocity_m_s: [0.5, 0.0, 0.0],
            angular_velocity_rad_s: [0.0, 0.0, 0.25],
        };
        let msg = odometry(Time::default(), "odom", "base_link", &o);
        assert_eq!(msg.header.frame_id, "odom");
        assert_eq!(msg.child_frame_id, "base_link");
        assert_eq!(msg.pose.pose.position.y, 2.0);
        assert_eq!(msg.pose.pose.orientation.w, 1.0);
        assert_eq!(msg.twist.twist.linear.x, 0.5);
        assert_eq!(msg.twist.twist.angular.z, 0.25);
    }
}

//! Every QoS profile of the suite, in one place. ros2-client's defaults are not ROS 2's
//! (depth 1, best-effort subscriptions): every endpoint names one of these.
//!
//! DDS matching is silent on mismatch: a reliable reader does not match a best-effort
//! writer, a transient-local reader does not match a volatile writer. To see a latched
//! topic from the CLI: `ros2 topic echo --qos-durability transient_local --qos-reliability
//! reliable /active_policy`.

use ros2_client::{
    QosProfile,
    qos::{Durability, History, Reliability, WhenFull},
};

const RELIABLE: Reliability = Reliability::Reliable {
    when_full: WhenFull::DEFAULT,
};

/// Sensor data (`joint_states`, `imu`, odometry): best effort, volatile, keep last 5.
pub const SENSOR: QosProfile = QosProfile::subscription_default()
    .reliability(Reliability::BestEffort)
    .durability(Durability::Volatile)
    .history(History::KeepLast { depth: 5 });

/// Commands (`joint_trajectory`) and state (`controller_state`): ROS 2's default
/// profile, reliable, volatile, keep last 10.
pub const COMMAND: QosProfile = QosProfile::subscription_default()
    .reliability(RELIABLE)
    .durability(Durability::Volatile)
    .history(History::KeepLast { depth: 10 });

/// State topics: the same profile as [`COMMAND`].
pub const STATE: QosProfile = COMMAND;

/// Latched state (`active_policy`, `leg_faults`, `robot_description`): reliable,
/// transient local, keep last 1; a late subscriber gets the last sample.
pub const LATCHED: QosProfile = QosProfile::subscription_default()
    .reliability(RELIABLE)
    .durability(Durability::TransientLocal)
    .history(History::KeepLast { depth: 1 });

/// Reading a latched topic that many writers publish often (the episode workers' status
/// heartbeats on `/episode_workers`): as [`LATCHED`] (it matches the same writers) but
/// keep last 100, so that a burst of samples from many writers is not cut to the newest.
pub const STATUS_READER: QosProfile = QosProfile::subscription_default()
    .reliability(RELIABLE)
    .durability(Durability::TransientLocal)
    .history(History::KeepLast { depth: 100 });

/// `/clock`: best effort, volatile, keep last 1 (as ROS 2 simulators publish it).
pub const CLOCK: QosProfile = QosProfile::subscription_default()
    .reliability(Reliability::BestEffort)
    .durability(Durability::Volatile)
    .history(History::KeepLast { depth: 1 });

/// Services (request and reply topics): rmw's service default, reliable, volatile, keep
/// last 10.
pub const SERVICE: QosProfile = COMMAND;

/// `/parameter_events`: reliable, volatile, keep last 1000 (rcl's profile).
pub const PARAMETER_EVENTS: QosProfile = QosProfile::subscription_default()
    .reliability(RELIABLE)
    .durability(Durability::Volatile)
    .history(History::KeepLast { depth: 1000 });

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_are_the_ros_conventions() {
        assert_eq!(SENSOR.reliability, Reliability::BestEffort);
        assert_eq!(SENSOR.history, History::KeepLast { depth: 5 });
        assert!(matches!(COMMAND.reliability, Reliability::Reliable { .. }));
        assert_eq!(COMMAND.durability, Durability::Volatile);
        assert_eq!(COMMAND.history, History::KeepLast { depth: 10 });
        assert_eq!(LATCHED.durability, Durability::TransientLocal);
        assert_eq!(LATCHED.history, History::KeepLast { depth: 1 });
        assert_eq!(CLOCK.reliability, Reliability::BestEffort);
        assert_eq!(CLOCK.history, History::KeepLast { depth: 1 });
    }
}

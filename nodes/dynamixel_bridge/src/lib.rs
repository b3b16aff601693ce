//! Hardware bridge to Dynamixel X-series servos (Protocol 2.0) for MORF, with no
//! middleware in it: a thin ROS 2 node wraps [`Bridge`] (publishing `joint_states` and
//! diagnostics from [`CycleReport`], subscribing `joint_trajectory` into
//! [`Bridge::command`], e-stop service into [`Bridge::estop`]).
//!
//! * [`config`]: `hardware.yaml`, validated before the port is opened.
//! * [`budget`]: how long one cycle occupies the bus; a rate that cannot fit is refused.
//! * [`convert`]: rad <-> ticks with direction and zero offset, clamping, rate limiting.
//! * [`bridge`]: lifecycle (configure / activate / deactivate), start-up sequence, control
//!   cycle with every ID accounted for, watchdog, e-stop, recovery.
//! * [`calibration`]: the calibration file and the guided calibration of a first power-on.
//! * [`signals`]: torque off on SIGINT/SIGTERM.
//! * [`port`]: the use of `dynamixel2` 0.9.1 and the workarounds for its defects.
//!
//! The servo-bus emulator used by the tests and the benchmark is the `servo_bus_emulator`
//! crate.

pub mod bridge;
pub mod budget;
pub mod calibration;
pub mod config;
pub mod convert;
pub mod error;
pub mod model;
pub mod port;
pub mod signals;

pub use bridge::{
    Bridge, BridgeState, CommStatus, CommandOutcome, ConfigureReport, ConfigureTorque, CycleReport,
    EepromWrite, JointStatus,
    LegFault, LegFaultReason, RecoveryReport, TorqueOffHandle, TorqueOffReport, WatchdogState,
};
pub use budget::{BudgetInput, BusBudget};
pub use config::{HardwareConfig, JointConfig, JointMap, RobotJoint};
pub use convert::{Direction, JointCalibration};
pub use error::BridgeError;
pub use model::{HardwareError, ServoModel};
pub use port::CommError;

//! The CPG-RBF locomotion network of Thor, Kulvicius and Manoonpong ("Generic Neural
//! Locomotion Control Framework for Legged Robots"), as plain Rust:
//!
//! * [`cpg::So2Cpg`]: the SO(2) oscillator, eq. (1)-(2);
//! * [`rbf::RbfLayer`]: Gaussian kernels on the CPG outputs, eq. (3)-(4);
//! * [`encoding::Encoding`]: indirect, semi-indirect and direct weight sharing (section IV);
//! * [`network::LocomotionNetwork`]: CPG -> RBF -> motor neurons -> joint targets (rad), or
//!   the CPG-only baseline of experiment VI-B-1;
//! * [`output::OutputMap`]: motor neuron -> joint target (the paper's clamp, or a bounded
//!   smooth map into the joint's reach);
//! * [`pibb::PiBb`]: Algorithm 1;
//! * [`reward`]: eq. (5) and the cost of transport over an episode trace;
//! * [`gait`]: the gait report of an episode and the "real gait" verdict;
//! * [`policy::Policy`]: the YAML policy file.
//!
//! Nothing here knows about DDS, physics or serial ports.

pub mod cpg;
pub mod encoding;
pub mod error;
pub mod gait;
pub mod network;
pub mod output;
pub mod pibb;
pub mod policy;
pub mod rbf;
pub mod reward;
pub mod robot;

pub use cpg::{NetworkSettings, So2Cpg};
pub use encoding::{Controller, Encoding, WeightLayout};
pub use error::CoreError;
pub use gait::{GaitCriteria, GaitLayout, GaitReport};
pub use network::{LocomotionNetwork, motor_neuron_cycle};
pub use output::{JointReach, OutputMap};
pub use pibb::{PiBb, PiBbSettings};
pub use policy::Policy;
pub use rbf::RbfLayer;
pub use reward::{EpisodeScore, EpisodeTrace, RewardSettings, Termination, TickRecord};
pub use robot::{Gait, JointSpec, LegPosition, LegSpec, RobotSpec, Side};

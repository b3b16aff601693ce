#![doc = include_str!("../README.md")]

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
pub use encoding::{ControllerKind, Encoding, WeightLayout};
pub use error::CoreError;
pub use gait::{GaitCriteria, GaitLayout, GaitReport};
pub use network::{LocomotionNetwork, motor_neuron_cycle};
pub use output::{JointReach, OutputMap};
pub use pibb::{PiBb, PiBbSettings};
pub use policy::Policy;
pub use rbf::RbfLayer;
pub use reward::{EpisodeScore, EpisodeTrace, RewardSettings, Termination, TickRecord};
pub use robot::{Gait, JointSpec, LegPosition, LegSpec, RobotSpec, Side};

/// The source tree this crate was built from: the folder holding `config/`, `robots/` and
/// `launch_scripts/`, where the suite looks for its shipped files by default. The one
/// place that knows where crates sit in it (`nodes/<layer>/<crate>`).
pub fn workspace_root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../..")
}

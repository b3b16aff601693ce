//! The bridge's settings: how its loop is paced, and the parameters every bridge declares
//! (table in the crate README).

use std::time::Duration;

use ros_glue::Params;

use crate::error::BridgeError;

/// How the loop ticks the backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pacing {
    /// One tick per backend period on wall time (real-time factor 1).
    Paced,
    /// As fast as possible: tick n+1 runs as soon as a command for tick n (stamp zero or
    /// not older than tick n's time) has been applied, or after `timeout` without one.
    Lockstep { timeout: Duration },
}

impl Pacing {
    /// `paced` or `lockstep`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Pacing::Paced => "paced",
            Pacing::Lockstep { .. } => "lockstep",
        }
    }
}

/// The settings every bridge node has (see [`BridgeSettings::declare`] for the
/// parameters).
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeSettings {
    /// Commands whose stamp is older than this (vs the bridge's time) are dropped; zero
    /// disables the check. Parameter `command_max_age_s`, default 0.5.
    pub command_max_age: Duration,
    /// Commands stamped ahead of the bridge's time by more than this are dropped; zero
    /// disables the check. Parameter `command_max_future_s`, default 0.5.
    pub command_max_future: Duration,
    /// Period of the diagnostics array. Parameter `diagnostics_period_s`, default 1.0.
    pub diagnostics_period: Duration,
    /// At most one warning per drop reason per this period. Parameter
    /// `drop_warning_period_s`, default 1.0.
    pub drop_warning_period: Duration,
    /// `header.frame_id` of `imu`. Parameter `imu_frame_id`, default `base_link` (the
    /// simulated IMU sits at the base link origin).
    pub imu_frame_id: String,
    /// Odometry pose frame. Parameter `odom_frame_id`, default `odom`.
    pub odom_frame_id: String,
    /// Odometry child frame. Parameter `base_frame_id`, default `base_link`.
    pub base_frame_id: String,
    /// Not a parameter of every bridge (sim_bridge's `mode`); default paced.
    pub pacing: Pacing,
    /// Stop on SIGINT/SIGTERM (calling the backend's [`SignalStop`] first). The
    /// executables set it; in-process tests leave it off. Default false.
    pub handle_signals: bool,
}

impl Default for BridgeSettings {
    fn default() -> Self {
        BridgeSettings {
            command_max_age: Duration::from_millis(500),
            command_max_future: Duration::from_millis(500),
            diagnostics_period: Duration::from_secs(1),
            drop_warning_period: Duration::from_secs(1),
            imu_frame_id: "base_link".into(),
            odom_frame_id: "odom".into(),
            base_frame_id: "base_link".into(),
            pacing: Pacing::Paced,
            handle_signals: false,
        }
    }
}

impl BridgeSettings {
    /// Declares the common bridge parameters (all read-only) and returns their values.
    pub fn declare(params: &Params) -> Result<BridgeSettings, BridgeError> {
        let d = BridgeSettings::default();
        let max_age: f64 = params
            .declare(
                "command_max_age_s",
                d.command_max_age.as_secs_f64(),
                "joint_trajectory commands older than this (header stamp vs the bridge's clock) are dropped; 0 = no check",
            )
            .range(0.0, 3600.0)
            .read_only()
            .get()?;
        let max_future: f64 = params
            .declare(
                "command_max_future_s",
                d.command_max_future.as_secs_f64(),
                "joint_trajectory commands stamped ahead of the bridge's clock by more than this are dropped; 0 = no check (a sender stamping with the system clock while the bridge runs on simulated time)",
            )
            .range(0.0, 3600.0)
            .read_only()
            .get()?;
        let diag: f64 = params
            .declare(
                "diagnostics_period_s",
                d.diagnostics_period.as_secs_f64(),
                "period of the diagnostics array in s (also published at once when a leg fault changes)",
            )
            .range(0.01, 3600.0)
            .read_only()
            .get()?;
        let warn: f64 = params
            .declare(
                "drop_warning_period_s",
                d.drop_warning_period.as_secs_f64(),
                "at most one warning per drop reason per this many seconds",
            )
            .range(0.0, 3600.0)
            .read_only()
            .get()?;
        let frame = |name: &str, default: &str, what: &str| {
            params
                .declare(name, default.to_string(), what)
                .read_only()
                .validate(|s: &String| {
                    if s.trim().is_empty() {
                        Err("a frame id cannot be empty".into())
                    } else {
                        Ok(())
                    }
                })
                .get()
        };
        Ok(BridgeSettings {
            command_max_age: Duration::from_secs_f64(max_age),
            command_max_future: Duration::from_secs_f64(max_future),
            diagnostics_period: Duration::from_secs_f64(diag),
            drop_warning_period: Duration::from_secs_f64(warn),
            imu_frame_id: frame("imu_frame_id", &d.imu_frame_id, "frame_id of imu messages")?,
            odom_frame_id: frame(
                "odom_frame_id",
                &d.odom_frame_id,
                "frame of the odometry pose (REP-105 odom)",
            )?,
            base_frame_id: frame(
                "base_frame_id",
                &d.base_frame_id,
                "child frame of the odometry (the body, REP-105 base_link)",
            )?,
            pacing: d.pacing,
            handle_signals: d.handle_signals,
        })
    }
}

/// The `broken_pose_rad` parameter both bridges declare (read-only): the pose (rad,
/// joint-role order TC, CF, FT) a leg broken by `~/set_leg_broken` is held at; default
/// [`crate::DEFAULT_BROKEN_POSE_RAD`].
pub fn declare_broken_pose_rad(params: &Params) -> Result<Vec<f64>, BridgeError> {
    Ok(params
        .declare(
            "broken_pose_rad",
            crate::DEFAULT_BROKEN_POSE_RAD.to_vec(),
            "pose (rad, joint-role order) a leg broken by ~/set_leg_broken is held at",
        )
        .read_only()
        .get()?)
}

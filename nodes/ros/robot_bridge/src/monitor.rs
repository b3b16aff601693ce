//! What a running bridge counts and records, shared between its loop and its owner
//! ([`crate::RunningBridge::monitor`]).

use std::sync::{
    Arc, Mutex, MutexGuard,
    atomic::{AtomicU64, Ordering},
};
use std::time::{Duration, Instant};

use cpg_rbf_msgs::builtin_interfaces::Time;

use crate::command::InputCounters;

/// What the loop recorded for a benchmark ([`BridgeMonitor::start_recording`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recording {
    /// Per applied command: its header stamp and the system time it was applied at
    /// (Unix ns): the latency when the sender stamps with the system clock.
    pub applied: Vec<(Time, i64)>,
    /// Per paced tick: how late the loop started the tick after its scheduled instant.
    pub tick_lateness: Vec<Duration>,
    /// Per paced tick: the interval since the previous tick started.
    pub tick_intervals: Vec<Duration>,
}

#[derive(Debug, Default)]
pub(crate) struct MonitorInner {
    pub(crate) counters: InputCounters,
    pub(crate) ticks: u64,
    pub(crate) lockstep_timeouts: u64,
    pub(crate) recording: Option<Recording>,
    pub(crate) last_targets_rad: Vec<f64>,
    /// When the last command was applied (wall time).
    pub(crate) last_applied_at: Option<Instant>,
}

/// A view on a running bridge for tests and benchmarks: counters, ticks, recordings.
#[derive(Debug, Clone, Default)]
pub struct BridgeMonitor {
    pub(crate) inner: Arc<Mutex<MonitorInner>>,
    pub(crate) missed_ticks: Arc<AtomicU64>,
}

/// A snapshot of [`BridgeMonitor`]'s counters.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MonitorSnapshot {
    pub counters: InputCounters,
    /// Backend ticks since start.
    pub ticks: u64,
    /// Lockstep ticks taken after the timeout, without a command.
    pub lockstep_timeouts: u64,
    /// Paced ticks skipped because the loop was late.
    pub missed_ticks: u64,
}

pub(crate) const MAX_RECORDED: usize = 1_000_000;

impl BridgeMonitor {
    pub(crate) fn lock(&self) -> MutexGuard<'_, MonitorInner> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Counters now.
    pub fn snapshot(&self) -> MonitorSnapshot {
        let m = self.lock();
        MonitorSnapshot {
            counters: m.counters.clone(),
            ticks: m.ticks,
            lockstep_timeouts: m.lockstep_timeouts,
            missed_ticks: self.missed_ticks.load(Ordering::Relaxed),
        }
    }

    /// The targets (rad, joint-vector order) the node has handed to the backend so far
    /// (the initial pose until the first command; updated on every applied command).
    pub fn last_targets_rad(&self) -> Vec<f64> {
        self.lock().last_targets_rad.clone()
    }

    /// Starts (or restarts) recording latencies and tick times.
    pub fn start_recording(&self) {
        self.lock().recording = Some(Recording::default());
    }

    /// Stops recording and returns what was recorded.
    pub fn take_recording(&self) -> Recording {
        self.lock().recording.take().unwrap_or_default()
    }
}

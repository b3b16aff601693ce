//! Torque off on SIGINT / SIGTERM, without unsafe code: the signals are blocked and a
//! dedicated thread takes them with `sigwait`, turns torque off through a
//! [`TorqueOffHandle`] and then calls the caller's function (e.g. to exit).
//!
//! Call [`torque_off_on_signals`] early in `main`, before other threads are started: they
//! inherit the blocked mask, so the signal can only be taken by the waiting thread. (A
//! tokio node may instead call [`TorqueOffHandle::torque_off`] from its
//! `tokio::signal` branch; the two must not be combined, as blocked signals never reach
//! tokio's handler.)

use std::thread::JoinHandle;

use nix::sys::signal::{SigSet, Signal};

use crate::bridge::TorqueOffHandle;
use crate::error::DxlError;

/// Blocks SIGINT and SIGTERM in the calling thread and starts the thread that waits for
/// them. On a signal: torque off (e-stop latched), then `after(signal_number)`.
pub fn torque_off_on_signals<F>(
    handle: TorqueOffHandle,
    after: F,
) -> Result<JoinHandle<()>, DxlError>
where
    F: FnOnce(i32) + Send + 'static,
{
    let mut set = SigSet::empty();
    set.add(Signal::SIGINT);
    set.add(Signal::SIGTERM);
    set.thread_block()
        .map_err(|e| DxlError::Signal(format!("cannot block SIGINT/SIGTERM: {e}")))?;
    std::thread::Builder::new()
        .name("torque-off-on-signal".into())
        .spawn(move || {
            let signal = match set.wait() {
                Ok(s) => s,
                Err(e) => {
                    log::error!("sigwait failed: {e}; torque off now");
                    let _ = handle.torque_off();
                    return;
                }
            };
            log::warn!("{signal:?}: torque off");
            match handle.torque_off() {
                Ok(report) if !report.unconfirmed.is_empty() => log::error!(
                    "torque off on {signal:?} not confirmed for servo ids {:?}",
                    report.unconfirmed
                ),
                Ok(_) => {}
                Err(e) => log::error!("torque off on {signal:?} failed: {e}"),
            }
            after(signal as i32);
        })
        .map_err(|e| DxlError::Signal(format!("cannot start the signal thread: {e}")))
}

//! The control-rate clock: a steady-clock ticker precise to well below a millisecond, or
//! ros_glue's sim-time ticker under `use_sim_time`.
//!
//! tokio's timer has a 1 ms resolution: a 60 Hz `tokio::time::interval` fires at 16 or 17 ms
//! and its inter-tick error alone is up to 0.67 ms. The steady ticker instead runs a small OS
//! thread that sleeps to absolute deadlines (`start + k x period`, so errors never
//! accumulate) with the kernel's high-resolution sleep and hands each tick to the async
//! loop over a channel.

use std::{
    sync::{
        Arc,
        atomic::{AtomicU64, Ordering},
    },
    time::{Duration, Instant},
};

use cpg_rbf_msgs::builtin_interfaces::Time;
use ros_glue::{ClockJump, RosClock, Ticker};
use tokio::sync::mpsc;

/// Ticks on the monotonic clock at a fixed period, from a dedicated thread. Ticks the
/// receiver is too late to take are dropped and counted ([`SteadyTicker::missed`]), as are
/// deadlines the thread itself missed by more than a period (never a burst of late ticks).
#[derive(Debug)]
pub struct SteadyTicker {
    rx: mpsc::Receiver<Instant>,
    missed: Arc<AtomicU64>,
}

impl SteadyTicker {
    /// Starts ticking every `period`, the first tick one period from now. The thread ends
    /// within a period after the ticker is dropped.
    pub fn start(period: Duration) -> std::io::Result<SteadyTicker> {
        let (tx, rx) = mpsc::channel(1);
        let missed = Arc::new(AtomicU64::new(0));
        let counter = missed.clone();
        let period = period.max(Duration::from_micros(100));
        std::thread::Builder::new()
            .name("control-ticker".into())
            .spawn(move || {
                let mut next = Instant::now() + period;
                loop {
                    let now = Instant::now();
                    if next > now {
                        std::thread::sleep(next - now);
                    }
                    match tx.try_send(next) {
                        Ok(()) => {}
                        Err(mpsc::error::TrySendError::Full(_)) => {
                            counter.fetch_add(1, Ordering::Relaxed);
                        }
                        Err(mpsc::error::TrySendError::Closed(_)) => return,
                    }
                    next += period;
                    let now = Instant::now();
                    while next + period <= now {
                        next += period;
                        counter.fetch_add(1, Ordering::Relaxed);
                    }
                }
            })?;
        Ok(SteadyTicker { rx, missed })
    }

    /// Waits for the next tick; returns its deadline. `None` if the thread ended.
    pub async fn tick(&mut self) -> Option<Instant> {
        self.rx.recv().await
    }

    /// Ticks dropped so far (receiver behind, or deadlines missed by more than a period).
    pub fn missed(&self) -> u64 {
        self.missed.load(Ordering::Relaxed)
    }
}

/// Where the controller's ticks come from.
#[derive(Debug)]
pub enum TickSource {
    /// The steady clock; stamps from the node's (system) clock at each tick.
    Steady(SteadyTicker, RosClock),
    /// Sim time (`use_sim_time`): one tick per period of `/clock`, stamped with the
    /// scheduled tick time.
    Sim(Ticker),
}

impl TickSource {
    /// The right ticker for `clock`.
    pub fn new(clock: &RosClock, period: Duration) -> std::io::Result<TickSource> {
        Ok(if clock.is_simulated() {
            TickSource::Sim(clock.ticker(period))
        } else {
            TickSource::Steady(SteadyTicker::start(period)?, clock.clone())
        })
    }

    /// Waits for the next tick (cancel-safe); returns its stamp.
    pub async fn tick(&mut self) -> anyhow::Result<Time> {
        match self {
            TickSource::Steady(t, clock) => match t.tick().await {
                Some(_) => Ok(clock.now()),
                None => anyhow::bail!("the control ticker thread stopped"),
            },
            TickSource::Sim(t) => Ok(t.tick().await?),
        }
    }

    /// Sim time that jumped back before the last tick (the simulator restarted), seen by
    /// the last [`TickSource::tick`]; the ticker has reset to the new time. Cleared by the
    /// call. Never for the steady clock.
    pub fn take_jump(&mut self) -> Option<ClockJump> {
        match self {
            TickSource::Steady(..) => None,
            TickSource::Sim(t) => t.take_jump(),
        }
    }

    /// Ticks dropped so far (steady clock only).
    pub fn missed(&self) -> u64 {
        match self {
            TickSource::Steady(t, _) => t.missed(),
            TickSource::Sim(_) => 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn steady_ticks_come_in_order_one_period_apart() {
        let period = Duration::from_millis(5);
        let mut t = SteadyTicker::start(period).unwrap();
        let mut last = t.tick().await.expect("tick");
        for _ in 0..5 {
            let next = t.tick().await.expect("tick");
            // Deadlines are exact multiples of the period (the thread may skip some when
            // the machine stalls, never fire early or in between).
            let d = next - last;
            assert!(d >= period, "{d:?}");
            assert_eq!(d.as_nanos() % period.as_nanos(), 0, "{d:?}");
            last = next;
        }
    }

    #[tokio::test]
    async fn a_slow_receiver_loses_ticks_and_they_are_counted() {
        let period = Duration::from_millis(1);
        let stall = Duration::from_millis(30);
        let mut t = SteadyTicker::start(period).unwrap();
        let first = t.tick().await.expect("tick");
        std::thread::sleep(stall);
        let buffered = t.tick().await.expect("the buffered tick");
        let fresh = t.tick().await.expect("the first tick sent after the stall");
        let missed = t.missed();
        let now = Instant::now();
        assert!(first < buffered && buffered < fresh);
        // Deadlines are exact multiples of the period: those from `first` to `fresh` were
        // each either received (these 3) or counted as missed, and none before `first`.
        let periods = |d: Duration| (d.as_secs_f64() / period.as_secs_f64()).round() as u64;
        let skipped = periods(fresh - first) + 1 - 3;
        // The thread may already have counted deadlines after `fresh` (the channel is full
        // again), never more than have passed since.
        let later = (now - fresh).as_nanos() as u64 / period.as_nanos() as u64;
        assert!(
            (skipped..=skipped + later).contains(&missed),
            "missed {missed}, skipped {skipped}, {later} deadlines since"
        );
        // Tolerance: most of the ~29 deadlines inside the 30 ms stall were skipped (the
        // ticker thread may run a few periods late on a loaded machine).
        assert!(
            skipped >= periods(stall) - 5,
            "skipped {skipped} in a {stall:?} stall"
        );
    }
}

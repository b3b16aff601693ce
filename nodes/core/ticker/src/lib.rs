#![doc = include_str!("../README.md")]

use std::{
    sync::{
        Arc,
        atomic::{AtomicU64, Ordering},
    },
    time::{Duration, Instant},
};

use tokio::sync::mpsc;

/// `now - origin` in ns on a steady [`TickSchedule`]'s axis (saturating: 0 before
/// `origin`, `i64::MAX` centuries after it).
pub fn nanos_since(origin: Instant, now: Instant) -> i64 {
    i64::try_from(now.saturating_duration_since(origin).as_nanos()).unwrap_or(i64::MAX)
}

/// Sleeps the thread until `origin + ns` on that axis (returns at once if it has passed).
pub fn sleep_until_ns(origin: Instant, ns: i64) {
    let deadline = origin + Duration::from_nanos(u64::try_from(ns).unwrap_or(0));
    if let Some(d) = deadline.checked_duration_since(Instant::now()) {
        std::thread::sleep(d);
    }
}

/// The tick grid and its catch-up rule (crate doc), on a time axis of nanoseconds (sim time,
/// or nanoseconds since a [`SteadyTicker`] started). Pure: no clock, no I/O.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TickSchedule {
    period_ns: i64,
    next_ns: i64,
    last_ns: Option<i64>,
}

/// What [`TickSchedule::fire`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fired {
    /// The deadline of the tick that fired (ns).
    pub deadline_ns: i64,
    /// Deadlines passed over after it, each a lost tick.
    pub skipped: u64,
}

impl TickSchedule {
    /// A grid of `period` (at least 1 ns) whose first deadline is `first_ns`.
    pub fn new(period: Duration, first_ns: i64) -> TickSchedule {
        TickSchedule {
            period_ns: i64::try_from(period.as_nanos()).unwrap_or(i64::MAX).max(1),
            next_ns: first_ns,
            last_ns: None,
        }
    }

    /// The period (ns).
    pub fn period_ns(&self) -> i64 {
        self.period_ns
    }

    /// The deadline of the next tick (ns).
    pub fn next_ns(&self) -> i64 {
        self.next_ns
    }

    /// The deadline of the last tick that fired, if any (ns).
    pub fn last_ns(&self) -> Option<i64> {
        self.last_ns
    }

    /// Whether `now_ns` lies before the last tick that fired: time went back.
    pub fn jumped_back(&self, now_ns: i64) -> bool {
        self.last_ns.is_some_and(|l| now_ns < l)
    }

    /// Starts the grid again at `now_ns` (after time went back): the next tick is due at once.
    pub fn restart_at(&mut self, now_ns: i64) {
        self.next_ns = now_ns;
        self.last_ns = None;
    }

    /// The next tick fires at `now_ns` (at or after its deadline): returns its deadline, and
    /// moves on to the first deadline after `now_ns`, counting those passed over. A deadline
    /// equal to `now_ns` counts as passed. `now_ns` before the deadline is taken as the
    /// deadline (a tick never fires early).
    pub fn fire(&mut self, now_ns: i64) -> Fired {
        let deadline = self.next_ns;
        let now = now_ns.max(deadline);
        let late = now.saturating_sub(deadline);
        let skipped = late / self.period_ns;
        self.next_ns =
            deadline.saturating_add(skipped.saturating_add(1).saturating_mul(self.period_ns));
        self.last_ns = Some(deadline);
        Fired {
            deadline_ns: deadline,
            skipped: skipped as u64,
        }
    }
}

/// The shortest period a [`SteadyTicker`] runs at (a shorter one would make its thread spin).
pub const MIN_STEADY_PERIOD: Duration = Duration::from_micros(100);

/// Ticks of a [`TickSchedule`] on the monotonic clock, from a dedicated thread; the first
/// one period after the start. Lost ticks (receiver behind, or deadlines the thread passed
/// over) are counted in [`SteadyTicker::missed`].
#[derive(Debug)]
pub struct SteadyTicker {
    rx: mpsc::Receiver<Instant>,
    missed: Arc<AtomicU64>,
}

impl SteadyTicker {
    /// Starts a thread named `name` ticking every `period` (at least
    /// [`MIN_STEADY_PERIOD`]), counting lost ticks into `missed` (shared with whoever reports
    /// them). The thread ends within a period after the ticker is dropped.
    pub fn start(
        name: &str,
        period: Duration,
        missed: Arc<AtomicU64>,
    ) -> std::io::Result<SteadyTicker> {
        let (tx, rx) = mpsc::channel(1);
        let counter = Arc::clone(&missed);
        let period = period.max(MIN_STEADY_PERIOD);
        std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                let start = Instant::now();
                let mut schedule = TickSchedule::new(period, period.as_nanos() as i64);
                loop {
                    let deadline = start + Duration::from_nanos(schedule.next_ns() as u64);
                    sleep_until_ns(start, schedule.next_ns());
                    match tx.try_send(deadline) {
                        Ok(()) => {}
                        Err(mpsc::error::TrySendError::Full(_)) => {
                            counter.fetch_add(1, Ordering::Relaxed);
                        }
                        Err(mpsc::error::TrySendError::Closed(_)) => return,
                    }
                    let fired = schedule.fire(nanos_since(start, Instant::now()));
                    if fired.skipped > 0 {
                        counter.fetch_add(fired.skipped, Ordering::Relaxed);
                    }
                }
            })?;
        Ok(SteadyTicker { rx, missed })
    }

    /// Waits for the next tick (cancel-safe); returns its deadline. `None` if the thread ended.
    pub async fn tick(&mut self) -> Option<Instant> {
        self.rx.recv().await
    }

    /// Ticks lost so far (receiver behind, or deadlines passed over).
    pub fn missed(&self) -> u64 {
        self.missed.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: Duration = Duration::from_millis(10);
    const P_NS: i64 = 10_000_000;

    #[test]
    fn on_time_ticks_follow_the_grid_and_lose_nothing() {
        let mut s = TickSchedule::new(P, P_NS);
        for k in 1..=5 {
            // Fired a little after each deadline (less than a period late).
            let f = s.fire(k * P_NS + 3_000_000);
            assert_eq!(
                f,
                Fired {
                    deadline_ns: k * P_NS,
                    skipped: 0
                }
            );
            assert_eq!(s.next_ns(), (k + 1) * P_NS);
        }
    }

    #[test]
    fn a_late_tick_fires_once_and_the_deadlines_passed_over_are_counted_exactly() {
        let mut s = TickSchedule::new(P, P_NS);
        // Due at 10 ms, fired at 47 ms: deadlines 20, 30, 40 ms passed over, next 50 ms.
        assert_eq!(
            s.fire(47_000_000),
            Fired {
                deadline_ns: P_NS,
                skipped: 3
            }
        );
        assert_eq!(s.next_ns(), 50_000_000);
        // Less than a period late: nothing lost, no burst of catch-up ticks.
        assert_eq!(
            s.fire(59_999_999),
            Fired {
                deadline_ns: 50_000_000,
                skipped: 0
            }
        );
        assert_eq!(s.next_ns(), 60_000_000);
        // Exactly one period late: the deadline at `now` has passed too.
        assert_eq!(
            s.fire(70_000_000),
            Fired {
                deadline_ns: 60_000_000,
                skipped: 1
            }
        );
        assert_eq!(s.next_ns(), 80_000_000);
        // The grid stays on exact multiples of the period from the origin.
        assert_eq!(s.next_ns() % P_NS, 0);
    }

    #[test]
    fn a_tick_never_fires_before_its_deadline() {
        let mut s = TickSchedule::new(P, P_NS);
        assert_eq!(
            s.fire(1),
            Fired {
                deadline_ns: P_NS,
                skipped: 0
            }
        );
        assert_eq!(s.next_ns(), 2 * P_NS);
    }

    #[test]
    fn time_going_back_restarts_the_grid_at_the_new_time() {
        let mut s = TickSchedule::new(P, 100 * P_NS);
        s.fire(100 * P_NS);
        s.fire(101 * P_NS);
        assert!(
            !s.jumped_back(101 * P_NS),
            "the last tick's own time is no jump"
        );
        assert!(s.jumped_back(5_000_000));
        s.restart_at(5_000_000);
        assert_eq!(s.last_ns(), None);
        assert_eq!(
            s.fire(5_000_000),
            Fired {
                deadline_ns: 5_000_000,
                skipped: 0
            }
        );
        assert_eq!(s.next_ns(), 15_000_000);
    }

    #[test]
    fn huge_lateness_saturates_instead_of_overflowing() {
        let mut s = TickSchedule::new(Duration::from_nanos(1), 0);
        let f = s.fire(i64::MAX);
        assert_eq!(f.skipped, i64::MAX as u64);
        assert_eq!(s.next_ns(), i64::MAX);
    }

    #[tokio::test]
    async fn steady_ticks_come_in_order_on_the_grid() {
        let period = Duration::from_millis(5);
        let mut t = SteadyTicker::start("test-ticker", period, Arc::default()).unwrap();
        let mut last = t.tick().await.expect("tick");
        for _ in 0..5 {
            let next = t.tick().await.expect("tick");
            // Exact multiples of the period (the thread may skip some when the machine
            // stalls, never fire early or in between).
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
        let missed = Arc::new(AtomicU64::new(0));
        let mut t = SteadyTicker::start("test-ticker", period, Arc::clone(&missed)).unwrap();
        let first = t.tick().await.expect("tick");
        std::thread::sleep(stall);
        let buffered = t.tick().await.expect("the buffered tick");
        let fresh = t.tick().await.expect("the first tick sent after the stall");
        let lost = t.missed();
        let now = Instant::now();
        assert_eq!(
            lost,
            missed.load(Ordering::Relaxed),
            "the shared counter is the ticker's"
        );
        assert!(first < buffered && buffered < fresh);
        // Deadlines are exact multiples of the period: those from `first` to `fresh` were
        // each either received (these 3) or counted as lost, and none before `first`.
        let periods = |d: Duration| (d.as_secs_f64() / period.as_secs_f64()).round() as u64;
        let skipped = periods(fresh - first) + 1 - 3;
        // The thread may already have counted deadlines after `fresh` (the channel is full
        // again), never more than have passed since.
        let later = (now - fresh).as_nanos() as u64 / period.as_nanos() as u64;
        assert!(
            (skipped..=skipped + later).contains(&lost),
            "lost {lost}, skipped {skipped}, {later} deadlines since"
        );
        // Tolerance: most of the ~29 deadlines inside the 30 ms stall were skipped (the
        // ticker thread may run a few periods late on a loaded machine).
        assert!(
            skipped >= periods(stall) - 5,
            "skipped {skipped} in a {stall:?} stall"
        );
    }

    #[tokio::test]
    async fn the_thread_ends_when_the_ticker_is_dropped() {
        let missed = Arc::new(AtomicU64::new(0));
        let t = SteadyTicker::start("test-ticker", Duration::from_millis(1), Arc::clone(&missed))
            .unwrap();
        drop(t);
        tokio::time::sleep(Duration::from_millis(20)).await;
        // The ticker's thread held the other reference: it has ended.
        assert_eq!(Arc::strong_count(&missed), 1);
    }
}

//! Node time: the system clock, or simulation time from `/clock` when `use_sim_time`.
//!
//! ros2-client's own sim-time reader subscribes to `/clock` as `builtin_interfaces/Time`;
//! ROS 2 publishes `rosgraph_msgs/msg/Clock`, and DDS matches topics by type name too, so
//! that reader never sees a real simulator. The node builder subscribes with the real type
//! ([`cpg_rbf_msgs::rosgraph_msgs::Clock`], best effort depth 1) and feeds a [`RosClock`].
//! Check what a node sees with `ros2 topic echo /clock`.

use std::sync::{
    Arc,
    atomic::{AtomicU64, Ordering},
};
use std::time::{Duration, Instant};

use cpg_rbf_msgs::builtin_interfaces::Time;
use tokio::sync::watch;

use crate::error::{GlueError, Result};
use ticker::{SteadyTicker, TickSchedule};

/// The time source of a node. Cheap to clone; all clones see the same time.
#[derive(Clone, Debug)]
pub struct RosClock {
    sim: Option<watch::Receiver<Option<Time>>>,
}

/// Feeds simulation time into a [`RosClock`] (the `/clock` subscription task holds it; a
/// simulator in the same process may hold one too).
#[derive(Debug)]
pub struct SimTimeSender(watch::Sender<Option<Time>>);

impl SimTimeSender {
    /// Publishes a new simulation time to every clone of the clock.
    pub fn set(&self, t: Time) {
        self.0.send_replace(Some(t));
    }
}

/// Nanoseconds since the Unix epoch, from the system clock.
fn system_now() -> Time {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
        .unwrap_or(0);
    Time::from_nanos(nanos)
}

/// The monotonic clock, for measuring intervals whatever the node's time source.
pub fn steady_now() -> Instant {
    Instant::now()
}

impl RosClock {
    /// Wall-clock (system) time.
    pub fn system() -> RosClock {
        RosClock { sim: None }
    }

    /// A simulation clock and the sender that drives it; [`RosClock::now`] is zero until
    /// the first time is set, as in ROS 2.
    pub fn simulated() -> (RosClock, SimTimeSender) {
        let (tx, rx) = watch::channel(None);
        (RosClock { sim: Some(rx) }, SimTimeSender(tx))
    }

    /// True if this clock follows `/clock`.
    pub fn is_simulated(&self) -> bool {
        self.sim.is_some()
    }

    /// Current time; for a simulation clock the latest `/clock` (zero before the first).
    pub fn now(&self) -> Time {
        self.try_now().unwrap_or_default()
    }

    /// Current time, or `None` for a simulation clock that has not received `/clock` yet.
    pub fn try_now(&self) -> Option<Time> {
        match &self.sim {
            None => Some(system_now()),
            Some(rx) => *rx.borrow(),
        }
    }

    /// Waits for the first simulation time (returns at once for the system clock).
    pub async fn wait_for_time(&self, timeout: Duration) -> Result<Time> {
        let Some(rx) = &self.sim else {
            return Ok(system_now());
        };
        let mut rx = rx.clone();
        let wait = rx.wait_for(Option::is_some);
        match tokio::time::timeout(timeout, wait).await {
            Ok(Ok(t)) => Ok(t.unwrap_or_default()),
            Ok(Err(_)) => Err(GlueError::Closed {
                what: "the /clock subscription".into(),
            }),
            Err(_) => Err(GlueError::Timeout {
                what: "the first /clock message".into(),
                seconds: timeout.as_secs_f64(),
            }),
        }
    }

    /// Waits until the clock reads at least `t`.
    pub async fn wait_until(&self, t: Time) -> Result<()> {
        match &self.sim {
            None => {
                let now = system_now().to_nanos();
                let wait_ns = t.to_nanos().saturating_sub(now);
                if wait_ns > 0 {
                    tokio::time::sleep(Duration::from_nanos(wait_ns as u64)).await;
                }
                Ok(())
            }
            Some(rx) => {
                let mut rx = rx.clone();
                rx.wait_for(|now| now.is_some_and(|now| now >= t))
                    .await
                    .map(|_| ())
                    .map_err(|_| GlueError::Closed {
                        what: "the /clock subscription".into(),
                    })
            }
        }
    }

    /// Sleeps `d` of this clock's time (simulated seconds under `use_sim_time`).
    pub async fn sleep(&self, d: Duration) -> Result<()> {
        let start = match &self.sim {
            None => {
                tokio::time::sleep(d).await;
                return Ok(());
            }
            Some(_) => self.now(),
        };
        let end = start.to_nanos() + i64::try_from(d.as_nanos()).unwrap_or(i64::MAX);
        self.wait_until(Time::from_nanos(end)).await
    }

    /// A ticker firing every `period` of this clock's time (a controller's update rate),
    /// on the suite's one tick rule ([`crate::ticker`]): with the system clock a
    /// [`SteadyTicker`] thread (started at the first [`Ticker::tick`], first tick one period
    /// later); with sim time one tick per `period` of `/clock`, the first at the first time
    /// seen. Either way a late tick fires once and the deadlines passed over are counted
    /// ([`Ticker::missed`]).
    pub fn ticker(&self, period: Duration) -> Ticker {
        Ticker {
            clock: self.clone(),
            period,
            thread_name: "ros-ticker".into(),
            schedule: None,
            steady: None,
            jump: None,
            missed: Arc::new(AtomicU64::new(0)),
        }
    }
}

/// Simulation time that went backwards (a simulator restarted, a bag looped): seen by a
/// [`Ticker`], which starts again from the new time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClockJump {
    /// The last tick before the jump.
    pub from: Time,
    /// The time read after it (earlier than `from`).
    pub to: Time,
}

/// See [`RosClock::ticker`].
#[derive(Debug)]
pub struct Ticker {
    clock: RosClock,
    period: Duration,
    thread_name: String,
    /// Sim time: the grid, from the first time seen.
    schedule: Option<TickSchedule>,
    /// System clock: the ticker thread, from the first tick on.
    steady: Option<SteadyTicker>,
    jump: Option<ClockJump>,
    missed: Arc<AtomicU64>,
}

impl Ticker {
    /// Names the ticker thread of a system-clock ticker (`ps -L`, `top -H`).
    pub fn with_thread_name(mut self, name: impl Into<String>) -> Ticker {
        self.thread_name = name.into();
        self
    }

    /// Waits for the next tick (cancel-safe); returns the tick's time (with sim time the
    /// scheduled tick time, with the system clock the time it fired).
    ///
    /// Sim time that goes back before the last tick (the simulator restarted and `/clock`
    /// starts again at 0) is detected, as ROS 2 time sources detect a jump: the ticker
    /// resets and ticks at once at the new time, instead of waiting until the new clock
    /// passes the old tick time. [`Ticker::take_jump`] says so after that tick.
    pub async fn tick(&mut self) -> Result<Time> {
        let Some(rx) = &self.clock.sim else {
            if self.steady.is_none() {
                let steady =
                    SteadyTicker::start(&self.thread_name, self.period, Arc::clone(&self.missed))
                        .map_err(|source| GlueError::Thread {
                        what: format!("ticker thread {}", self.thread_name),
                        source,
                    })?;
                self.steady = Some(steady);
            }
            let steady = self.steady.as_mut().expect("started above");
            return match steady.tick().await {
                Some(_) => Ok(self.clock.now()),
                None => Err(GlueError::Closed {
                    what: format!("ticker thread {}", self.thread_name),
                }),
            };
        };
        let mut rx = rx.clone();
        let mut schedule = match &self.schedule {
            Some(s) => s.clone(),
            None => {
                let first = self.clock.wait_for_time(Duration::MAX).await?.to_nanos();
                TickSchedule::new(self.period, first)
            }
        };
        let next = schedule.next_ns();
        let seen = rx
            .wait_for(|now| {
                now.is_some_and(|now| {
                    let now = now.to_nanos();
                    now >= next || schedule.jumped_back(now)
                })
            })
            .await
            .map_err(|_| GlueError::Closed {
                what: "the /clock subscription".into(),
            })?
            .unwrap_or_default()
            .to_nanos();
        if let Some(last) = schedule.last_ns()
            && schedule.jumped_back(seen)
        {
            self.jump = Some(ClockJump {
                from: Time::from_nanos(last),
                to: Time::from_nanos(seen),
            });
            schedule.restart_at(seen);
        }
        let fired = schedule.fire(self.clock.now().to_nanos());
        self.missed.fetch_add(fired.skipped, Ordering::Relaxed);
        self.schedule = Some(schedule);
        Ok(Time::from_nanos(fired.deadline_ns))
    }

    /// The backward jump of sim time that the last [`Ticker::tick`] started again after,
    /// if any (cleared by the call).
    pub fn take_jump(&mut self) -> Option<ClockJump> {
        self.jump.take()
    }

    /// Ticks lost so far: with the system clock, ticks the caller was too late to take and
    /// deadlines the thread passed over; with sim time, deadlines `/clock` jumped over.
    pub fn missed(&self) -> u64 {
        self.missed.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn sim_clock_is_zero_until_fed_then_follows() {
        let (clock, feed) = RosClock::simulated();
        assert!(clock.is_simulated());
        assert_eq!(clock.try_now(), None);
        assert_eq!(clock.now(), Time::default());
        let waiter = {
            let clock = clock.clone();
            tokio::spawn(async move { clock.wait_until(Time { sec: 5, nanosec: 0 }).await })
        };
        feed.set(Time { sec: 4, nanosec: 0 });
        assert!(!waiter.is_finished());
        feed.set(Time { sec: 5, nanosec: 1 });
        waiter.await.expect("join").expect("reached");
        assert_eq!(clock.now(), Time { sec: 5, nanosec: 1 });
    }

    #[tokio::test]
    async fn sim_ticker_ticks_once_per_period_of_sim_time() {
        let (clock, feed) = RosClock::simulated();
        feed.set(Time::from_nanos(1_000_000_000));
        let mut ticker = clock.ticker(Duration::from_millis(100));
        // The first tick is the first time seen.
        let first = ticker.tick().await.expect("tick").to_nanos();
        let counter = tokio::spawn(async move {
            let mut ticks = vec![first];
            for _ in 0..2 {
                ticks.push(ticker.tick().await.expect("tick").to_nanos());
            }
            ticks
        });
        for ms in (1010..=1200).step_by(10) {
            feed.set(Time::from_nanos(ms * 1_000_000));
            tokio::task::yield_now().await;
            tokio::time::sleep(Duration::from_millis(1)).await;
        }
        let ticks = counter.await.expect("join");
        assert_eq!(ticks, [1_000_000_000, 1_100_000_000, 1_200_000_000]);
    }

    /// sim_bridge SIGKILLed and restarted: `/clock` starts again at 0. The controller's
    /// ticker waited until the new clock passed its old tick time (131 s of silence).
    #[tokio::test]
    async fn a_sim_clock_that_jumps_back_resets_the_ticker_at_once() {
        let (clock, feed) = RosClock::simulated();
        feed.set(Time::from_nanos(100_000_000_000));
        let mut ticker = clock.ticker(Duration::from_millis(100));
        assert_eq!(ticker.tick().await.unwrap().to_nanos(), 100_000_000_000);
        assert_eq!(ticker.take_jump(), None);
        feed.set(Time::from_nanos(100_100_000_000));
        assert_eq!(ticker.tick().await.unwrap().to_nanos(), 100_100_000_000);
        // The simulator restarts: its clock begins again at 0.016 s.
        feed.set(Time::from_nanos(16_000_000));
        let t = tokio::time::timeout(Duration::from_secs(5), ticker.tick())
            .await
            .expect("ticks at once, not after the old time")
            .unwrap();
        assert_eq!(t.to_nanos(), 16_000_000);
        assert_eq!(
            ticker.take_jump(),
            Some(ClockJump {
                from: Time::from_nanos(100_100_000_000),
                to: Time::from_nanos(16_000_000)
            })
        );
        assert_eq!(ticker.take_jump(), None, "reported once");
        feed.set(Time::from_nanos(116_000_000));
        assert_eq!(ticker.tick().await.unwrap().to_nanos(), 116_000_000);
    }

    #[tokio::test]
    async fn a_sim_clock_that_jumps_forward_skips_and_counts_the_ticks_passed_over() {
        let (clock, feed) = RosClock::simulated();
        feed.set(Time::from_nanos(1_000_000_000));
        let mut ticker = clock.ticker(Duration::from_millis(100));
        assert_eq!(ticker.tick().await.unwrap().to_nanos(), 1_000_000_000);
        // /clock jumps by 3.5 periods: the tick due at 1.1 s fires (late) once, 1.2 s and
        // 1.3 s are passed over and counted, the next is due at 1.4 s.
        feed.set(Time::from_nanos(1_350_000_000));
        assert_eq!(ticker.tick().await.unwrap().to_nanos(), 1_100_000_000);
        assert_eq!(ticker.missed(), 2);
        feed.set(Time::from_nanos(1_400_000_000));
        assert_eq!(ticker.tick().await.unwrap().to_nanos(), 1_400_000_000);
        assert_eq!(ticker.missed(), 2);
        assert_eq!(ticker.take_jump(), None);
    }

    #[tokio::test]
    async fn a_system_clock_ticker_ticks_from_its_thread_one_period_apart() {
        let clock = RosClock::system();
        let period = Duration::from_millis(20);
        let mut ticker = clock.ticker(period).with_thread_name("test-ticker");
        let t0 = ticker.tick().await.unwrap().to_nanos();
        let t1 = ticker.tick().await.unwrap().to_nanos();
        // Stamps are the system clock when each tick arrived: about one period apart (at
        // least half of one; the tick itself is never early, its stamp may be read late).
        assert!(t1 - t0 >= period.as_nanos() as i64 / 2, "{t0} -> {t1}");
        assert_eq!(ticker.take_jump(), None);
    }

    #[tokio::test]
    async fn waiting_for_sim_time_times_out_with_a_message() {
        let (clock, _feed) = RosClock::simulated();
        let err = clock
            .wait_for_time(Duration::from_millis(20))
            .await
            .expect_err("no clock");
        assert!(err.to_string().contains("/clock"), "{err}");
    }

    #[test]
    fn system_clock_reads_unix_time() {
        use std::time::{SystemTime, UNIX_EPOCH};
        let unix = || SystemTime::now().duration_since(UNIX_EPOCH).unwrap();
        let before = unix();
        let t = RosClock::system().now();
        let after = unix();
        assert!(t.sec >= 0 && t.nanosec < 1_000_000_000, "{t:?}");
        let read = Duration::new(t.sec as u64, t.nanosec);
        // The same clock read between two reads of SystemTime; 1 ms of slack for a clock
        // step between the reads (NTP), none is needed for rounding (nanoseconds).
        let slack = Duration::from_millis(1);
        assert!(
            read + slack >= before && read <= after + slack,
            "{read:?} not within [{before:?}, {after:?}]"
        );
    }
}

//! Node time: the system clock, or simulation time from `/clock` when `use_sim_time`.
//!
//! ros2-client's own sim-time reader subscribes to `/clock` as `builtin_interfaces/Time`;
//! ROS 2 publishes `rosgraph_msgs/msg/Clock`, and DDS matches topics by type name too, so
//! that reader never sees a real simulator. The node builder subscribes with the real type
//! ([`cpg_rbf_msgs::rosgraph_msgs::Clock`], best effort depth 1) and feeds a [`RosClock`].
//! Check what a node sees with `ros2 topic echo /clock`.

use std::time::{Duration, Instant};

use cpg_rbf_msgs::builtin_interfaces::Time;
use tokio::sync::watch;

use crate::error::{GlueError, Result};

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

    /// A ticker firing every `period` of this clock's time (a controller's update rate):
    /// with the system clock a tokio interval that skips missed ticks; with sim time one
    /// tick per `period` of `/clock` (ticks missed in a big jump are skipped too).
    pub fn ticker(&self, period: Duration) -> Ticker {
        let period_ns = i64::try_from(period.as_nanos()).unwrap_or(i64::MAX).max(1);
        let interval = if self.sim.is_none() {
            let mut i = tokio::time::interval(period);
            i.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
            Some(i)
        } else {
            None
        };
        Ticker {
            clock: self.clone(),
            period_ns,
            next_ns: None,
            last_tick_ns: None,
            jump: None,
            interval,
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
    period_ns: i64,
    next_ns: Option<i64>,
    last_tick_ns: Option<i64>,
    jump: Option<ClockJump>,
    interval: Option<tokio::time::Interval>,
}

impl Ticker {
    /// Waits for the next tick; returns the tick's time (with sim time the scheduled tick
    /// time, with the system clock the time it fired).
    ///
    /// Sim time that goes back before the last tick (the simulator restarted and `/clock`
    /// starts again at 0) is detected, as ROS 2 time sources detect a jump: the ticker
    /// resets and ticks at once at the new time, instead of waiting until the new clock
    /// passes the old tick time. [`Ticker::take_jump`] says so after that tick.
    pub async fn tick(&mut self) -> Result<Time> {
        if let Some(interval) = &mut self.interval {
            interval.tick().await;
            return Ok(self.clock.now());
        }
        let Some(rx) = &self.clock.sim else {
            return Err(GlueError::Closed {
                what: "the ticker's clock".into(),
            });
        };
        let mut rx = rx.clone();
        let mut next = match self.next_ns {
            Some(n) => n,
            None => self.clock.wait_for_time(Duration::MAX).await?.to_nanos(),
        };
        let last = self.last_tick_ns;
        let seen = rx
            .wait_for(|now| {
                now.is_some_and(|now| {
                    let now = now.to_nanos();
                    now >= next || last.is_some_and(|l| now < l)
                })
            })
            .await
            .map_err(|_| GlueError::Closed {
                what: "the /clock subscription".into(),
            })?
            .unwrap_or_default()
            .to_nanos();
        if let Some(l) = last
            && seen < l
        {
            self.jump = Some(ClockJump {
                from: Time::from_nanos(l),
                to: Time::from_nanos(seen),
            });
            next = seen;
        }
        let now = self.clock.now().to_nanos().max(next);
        // Next tick one period after the scheduled one, skipping any missed ones.
        let mut following = next + self.period_ns;
        if following <= now {
            following = now + self.period_ns - (now - next) % self.period_ns;
        }
        self.next_ns = Some(following);
        self.last_tick_ns = Some(next);
        Ok(Time::from_nanos(next))
    }

    /// The backward jump of sim time that the last [`Ticker::tick`] started again after,
    /// if any (cleared by the call).
    pub fn take_jump(&mut self) -> Option<ClockJump> {
        self.jump.take()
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

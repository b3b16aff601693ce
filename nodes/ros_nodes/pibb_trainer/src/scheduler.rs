//! The pool scheduler: which worker runs which episode of an iteration, with no DDS in it
//! (time is passed in, so tests drive it with a fake clock).
//!
//! An iteration's episodes wait in a queue; a worker with free slots (its announced
//! `capacity` minus the episodes it is running) is given the next one. Each episode's
//! timeout runs from when its worker took it. A worker whose heartbeat stops (no status
//! for `heartbeat_timeout`) or that restarts (a new `instance`) loses its episodes back to
//! the queue; an episode not answered within `episode_timeout` goes back to the queue too
//! but keeps its slot on the slow worker (it is still running there), and whichever answer
//! comes first is kept: the first valid result of an episode is accepted, later ones are
//! dropped. An invalid result is rejected and the episode re-run, on another worker when
//! one has a free slot; an episode rejected `max_rejections` times ends the run with the
//! reasons (garbage everywhere is a fault, not something to wait out). A worker that joins
//! is used from its next free slot. With no worker alive the queue waits (and
//! [`Scheduler::waiting_for_workers`] says so) for as long as `max_wait_without_workers`
//! allows (`None` = forever). Results are kept by episode index, so the batch that comes
//! out is in job order whatever the order the answers arrived in.

use std::collections::{BTreeMap, BTreeSet, HashMap, VecDeque};
use std::time::Duration;

/// What a worker announces about itself (its status heartbeat).
#[derive(Debug, Clone, PartialEq)]
pub struct WorkerInfo {
    /// Unique name in the pool (the worker node's fully qualified name).
    pub name: String,
    /// Changes every time the worker starts: a new instance has lost what the old one ran.
    pub instance: u64,
    /// Episodes it runs at once.
    pub capacity: usize,
    /// Robot folders it can simulate.
    pub robots: Vec<String>,
    /// Episodes it says it is running (`None`: it does not say).
    pub busy: Option<usize>,
}

/// Timeouts and bounds of the scheduler.
#[derive(Debug, Clone, PartialEq)]
pub struct SchedulerSettings {
    /// A worker with no status for this long is dead (its episodes are re-queued).
    pub heartbeat_timeout: Duration,
    /// An episode not answered this long after its worker took it is sent again.
    pub episode_timeout: Duration,
    /// An episode whose results were rejected this many times ends the batch with an error.
    pub max_rejections: u32,
    /// How long a batch may wait with no worker alive; `None` = forever.
    pub max_wait_without_workers: Option<Duration>,
}

impl Default for SchedulerSettings {
    fn default() -> Self {
        SchedulerSettings {
            heartbeat_timeout: Duration::from_secs(1),
            episode_timeout: Duration::from_secs(60),
            max_rejections: 3,
            max_wait_without_workers: None,
        }
    }
}

/// One episode given to one worker: send it, then report the answer with
/// [`Scheduler::complete`] under `attempt`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Assignment {
    pub worker: String,
    /// Index of the episode in the batch.
    pub episode: usize,
    /// Unique id of this try.
    pub attempt: u64,
}

/// What became of an answer.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// The episode's result.
    Accepted,
    /// The episode already had a result (a late answer of a re-sent episode), or the
    /// answer belongs to an earlier batch: dropped.
    Duplicate,
    /// Invalid: the episode is re-run.
    Rejected(String),
    /// No such attempt (already given up with its worker): dropped.
    Unknown,
}

/// Something worth telling the user.
#[derive(Debug, Clone, PartialEq)]
pub enum PoolEvent {
    Joined {
        worker: String,
        capacity: usize,
    },
    /// Dead (heartbeat stopped) or restarted; `requeued` episodes go to others.
    Lost {
        worker: String,
        reason: String,
        requeued: usize,
        /// The worker may be alive but late (heartbeat stopped, not restarted): an answer
        /// it still sends to an episode of this batch is taken if it comes first, so the
        /// caller keeps waiting for it (its client and requests in flight).
        answers_kept: bool,
    },
    /// `worker` says it is idle while `episode`, sent to it, is unanswered: sent again.
    NeverReceived {
        worker: String,
        episode: usize,
    },
    /// An episode took longer than the timeout on `worker`; sent again.
    TimedOut {
        worker: String,
        episode: usize,
    },
}

#[derive(Debug)]
struct Worker {
    info: WorkerInfo,
    last_seen: Duration,
    /// Attempts running there.
    running: BTreeSet<u64>,
}

#[derive(Debug)]
struct Attempt {
    batch: u64,
    episode: usize,
    worker: String,
    started: Duration,
    timed_out: bool,
}

/// The scheduler of one trainer: workers persist across batches, one batch at a time.
#[derive(Debug)]
pub struct Scheduler<R> {
    settings: SchedulerSettings,
    workers: BTreeMap<String, Worker>,
    attempts: HashMap<u64, Attempt>,
    next_attempt: u64,
    batch: u64,
    robot: String,
    queue: VecDeque<usize>,
    results: Vec<Option<R>>,
    rejections: Vec<Vec<(String, String)>>,
    no_worker_since: Option<Duration>,
    failure: Option<String>,
}

impl<R> Scheduler<R> {
    pub fn new(settings: SchedulerSettings) -> Scheduler<R> {
        Scheduler {
            settings,
            workers: BTreeMap::new(),
            attempts: HashMap::new(),
            next_attempt: 0,
            batch: 0,
            robot: String::new(),
            queue: VecDeque::new(),
            results: Vec::new(),
            rejections: Vec::new(),
            no_worker_since: None,
            failure: None,
        }
    }

    pub fn settings(&self) -> &SchedulerSettings {
        &self.settings
    }

    /// Starts a batch of `episodes` episodes of `robot`. Answers still due from an earlier
    /// batch keep their slots until they arrive (and are then dropped).
    pub fn start_batch(&mut self, episodes: usize, robot: &str, now: Duration) {
        self.batch += 1;
        // Attempts of workers dropped since (kept for a late answer) are given up: an
        // answer of an earlier batch would be dropped anyway.
        let workers = &self.workers;
        self.attempts.retain(|_, a| workers.contains_key(&a.worker));
        self.robot = robot.to_string();
        self.queue = (0..episodes).collect();
        self.results = (0..episodes).map(|_| None).collect();
        self.rejections = vec![Vec::new(); episodes];
        self.no_worker_since = None;
        self.failure = None;
        self.update_waiting(now);
    }

    /// A status heartbeat of a worker: a new name joins, a new instance of a known name
    /// is a restart (what the old one ran is lost and re-queued).
    pub fn heartbeat(&mut self, now: Duration, info: WorkerInfo) -> Vec<PoolEvent> {
        let mut events = Vec::new();
        if let Some(w) = self.workers.get_mut(&info.name) {
            if w.info.instance == info.instance {
                w.last_seen = now;
                // A worker that says it runs nothing while episodes sent to it more than a
                // heartbeat timeout ago are unanswered never got them (a request sent
                // before its service was matched is lost): they go back to the queue.
                let lost: Vec<u64> = if info.busy == Some(0) {
                    w.running
                        .iter()
                        .copied()
                        .filter(|id| {
                            self.attempts.get(id).is_some_and(|a| {
                                now.saturating_sub(a.started) > self.settings.heartbeat_timeout
                            })
                        })
                        .collect()
                } else {
                    Vec::new()
                };
                w.info = info;
                let name = w.info.name.clone();
                for id in lost {
                    if let Some(w) = self.workers.get_mut(&name) {
                        w.running.remove(&id);
                    }
                    if let Some(a) = self.attempts.remove(&id)
                        && a.batch == self.batch
                        && self.requeue(a.episode)
                    {
                        events.push(PoolEvent::NeverReceived {
                            worker: name.clone(),
                            episode: a.episode,
                        });
                    }
                }
                self.update_waiting(now);
                return events;
            }
            let name = info.name.clone();
            events.push(self.drop_worker(&name, "restarted", false));
        }
        events.push(PoolEvent::Joined {
            worker: info.name.clone(),
            capacity: info.capacity,
        });
        self.workers.insert(
            info.name.clone(),
            Worker {
                info,
                last_seen: now,
                running: BTreeSet::new(),
            },
        );
        self.update_waiting(now);
        events
    }

    /// Drops the workers whose heartbeat stopped and re-queues the episodes that ran too
    /// long; call it regularly (every few ms to 100 ms).
    pub fn expire(&mut self, now: Duration) -> Vec<PoolEvent> {
        let mut events = Vec::new();
        let dead: Vec<String> = self
            .workers
            .iter()
            .filter(|(_, w)| now.saturating_sub(w.last_seen) > self.settings.heartbeat_timeout)
            .map(|(n, _)| n.clone())
            .collect();
        for name in dead {
            let reason = format!(
                "no heartbeat for {:.1} s",
                self.settings.heartbeat_timeout.as_secs_f64()
            );
            // A heartbeat late under load looks like a death: what it runs goes to
            // others, but its answers are still taken if they come first.
            events.push(self.drop_worker(&name, &reason, true));
        }
        let mut late: Vec<(u64, usize, String)> = self
            .attempts
            .iter()
            .filter(|(_, a)| {
                a.batch == self.batch
                    && !a.timed_out
                    && now.saturating_sub(a.started) > self.settings.episode_timeout
            })
            .map(|(id, a)| (*id, a.episode, a.worker.clone()))
            .collect();
        late.sort();
        for (id, episode, worker) in late {
            if let Some(a) = self.attempts.get_mut(&id) {
                a.timed_out = true;
            }
            if self.requeue(episode) {
                events.push(PoolEvent::TimedOut { worker, episode });
            }
        }
        self.update_waiting(now);
        events
    }

    /// Gives queued episodes to workers with free slots (the one with the most free slots
    /// first, so that work spreads). An episode rejected by a worker waits for one that
    /// has not rejected it while such a worker is alive (busy or not); only when every
    /// live worker has, it goes to any of them. Episodes behind a waiting one are not held
    /// up.
    pub fn assign(&mut self, now: Duration) -> Vec<Assignment> {
        let mut out = Vec::new();
        let mut k = 0;
        while k < self.queue.len() {
            let episode = self.queue[k];
            let Some(worker) = self.worker_for(episode) else {
                if self.rejections[episode].is_empty() {
                    // No free slot for a fresh episode: none for the others either.
                    break;
                }
                k += 1;
                continue;
            };
            self.queue.remove(k);
            let attempt = self.next_attempt;
            self.next_attempt += 1;
            self.attempts.insert(
                attempt,
                Attempt {
                    batch: self.batch,
                    episode,
                    worker: worker.clone(),
                    started: now,
                    timed_out: false,
                },
            );
            self.workers
                .get_mut(&worker)
                .expect("a candidate is a worker")
                .running
                .insert(attempt);
            out.push(Assignment {
                worker,
                episode,
                attempt,
            });
        }
        out
    }

    /// The worker with a free slot that should run `episode` now, if any.
    fn worker_for(&self, episode: usize) -> Option<String> {
        let rejected_by: BTreeSet<&str> = self.rejections[episode]
            .iter()
            .map(|(w, _)| w.as_str())
            .collect();
        let capable = |w: &&Worker| w.info.capacity > 0 && w.info.robots.contains(&self.robot);
        let untried_alive = self
            .workers
            .values()
            .filter(capable)
            .any(|w| !rejected_by.contains(w.info.name.as_str()));
        let free = |w: &Worker| w.info.capacity.saturating_sub(w.running.len());
        // Most free slots first; ties by name (the map's order: deterministic).
        self.workers
            .values()
            .filter(capable)
            .filter(|w| free(w) > 0)
            .filter(|w| !untried_alive || !rejected_by.contains(w.info.name.as_str()))
            .fold(None::<&Worker>, |best, w| match best {
                Some(b) if free(b) >= free(w) => Some(b),
                _ => Some(w),
            })
            .map(|w| w.info.name.clone())
    }

    /// The answer to `attempt`: `Ok` a result that passed validation, `Err` why it did not
    /// (or why the worker failed it).
    pub fn complete(&mut self, attempt: u64, answer: Result<R, String>) -> Verdict {
        let Some(a) = self.attempts.remove(&attempt) else {
            return Verdict::Unknown;
        };
        if let Some(w) = self.workers.get_mut(&a.worker) {
            w.running.remove(&attempt);
        }
        if a.batch != self.batch || self.results[a.episode].is_some() {
            return Verdict::Duplicate;
        }
        match answer {
            Ok(r) => {
                self.results[a.episode] = Some(r);
                self.queue.retain(|&e| e != a.episode);
                Verdict::Accepted
            }
            Err(reason) => {
                self.rejections[a.episode].push((a.worker.clone(), reason.clone()));
                if self.rejections[a.episode].len() >= self.settings.max_rejections as usize {
                    let all: Vec<String> = self.rejections[a.episode]
                        .iter()
                        .map(|(w, r)| format!("{w}: {r}"))
                        .collect();
                    self.failure = Some(format!(
                        "episode {} was rejected {} times: {}",
                        a.episode,
                        all.len(),
                        all.join("; ")
                    ));
                } else {
                    self.requeue(a.episode);
                }
                Verdict::Rejected(reason)
            }
        }
    }

    /// Every episode of the batch has its result.
    pub fn is_done(&self) -> bool {
        self.results.iter().all(Option::is_some)
    }

    /// The results in episode order, once [`Self::is_done`].
    pub fn take_results(&mut self) -> Option<Vec<R>> {
        if !self.is_done() {
            return None;
        }
        Some(
            std::mem::take(&mut self.results)
                .into_iter()
                .flatten()
                .collect(),
        )
    }

    /// Why the batch cannot finish: an episode rejected too often, or no worker for longer
    /// than allowed.
    pub fn failure(&self, now: Duration) -> Option<String> {
        if let Some(f) = &self.failure {
            return Some(f.clone());
        }
        match (self.no_worker_since, self.settings.max_wait_without_workers) {
            (Some(since), Some(limit)) if now.saturating_sub(since) > limit => Some(format!(
                "no episode worker for {} for {:.1} s (setting worker_wait_s)",
                self.robot,
                limit.as_secs_f64()
            )),
            _ => None,
        }
    }

    /// The batch has work left and no live worker that can run it.
    pub fn waiting_for_workers(&self) -> bool {
        self.no_worker_since.is_some()
    }

    /// Episodes waiting for a slot.
    pub fn queued(&self) -> usize {
        self.queue.len()
    }

    /// Names of the live workers with (capacity, episodes running).
    pub fn workers(&self) -> Vec<(String, usize, usize)> {
        self.workers
            .values()
            .map(|w| (w.info.name.clone(), w.info.capacity, w.running.len()))
            .collect()
    }

    /// The worker and episode of a pending attempt.
    pub fn attempt(&self, attempt: u64) -> Option<(&str, usize)> {
        self.attempts
            .get(&attempt)
            .map(|a| (a.worker.as_str(), a.episode))
    }

    fn has_capable_worker(&self) -> bool {
        self.workers
            .values()
            .any(|w| w.info.capacity > 0 && w.info.robots.contains(&self.robot))
    }

    fn update_waiting(&mut self, now: Duration) {
        let waiting = !self.is_done() && !self.has_capable_worker();
        self.no_worker_since = match (waiting, self.no_worker_since) {
            (false, _) => None,
            (true, Some(t)) => Some(t),
            (true, None) => Some(now),
        };
    }

    /// Puts `episode` back in the queue unless it has a result, is queued, or runs on a
    /// worker whose answer is still expected in time. True when it was queued.
    fn requeue(&mut self, episode: usize) -> bool {
        if self.results[episode].is_some() || self.queue.contains(&episode) {
            return false;
        }
        let running_in_time = self
            .attempts
            .values()
            .any(|a| a.batch == self.batch && a.episode == episode && !a.timed_out);
        if running_in_time {
            return false;
        }
        self.queue.push_back(episode);
        true
    }

    /// Forgets worker `name` and re-queues what it ran. With `keep_answers` (its heartbeat
    /// stopped: it may only be late) its attempts stay known, marked timed out, so that an
    /// answer still coming is accepted if it is the first; a restarted worker's are gone.
    fn drop_worker(&mut self, name: &str, reason: &str, keep_answers: bool) -> PoolEvent {
        let Some(w) = self.workers.remove(name) else {
            return PoolEvent::Lost {
                worker: name.into(),
                reason: reason.into(),
                requeued: 0,
                answers_kept: keep_answers,
            };
        };
        let mut lost: Vec<usize> = Vec::new();
        for id in &w.running {
            let episode = if keep_answers {
                self.attempts.get_mut(id).map(|a| {
                    a.timed_out = true;
                    (a.batch, a.episode)
                })
            } else {
                self.attempts.remove(id).map(|a| (a.batch, a.episode))
            };
            if let Some((batch, e)) = episode
                && batch == self.batch
            {
                lost.push(e);
            }
        }
        lost.sort_unstable();
        let requeued = lost.into_iter().filter(|&e| self.requeue(e)).count();
        PoolEvent::Lost {
            worker: name.into(),
            reason: reason.into(),
            requeued,
            answers_kept: keep_answers,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: Duration = Duration::from_millis(1);

    fn info(name: &str, capacity: usize) -> WorkerInfo {
        WorkerInfo {
            name: name.into(),
            instance: 1,
            capacity,
            robots: vec!["morf".into()],
            busy: None,
        }
    }

    fn settings() -> SchedulerSettings {
        SchedulerSettings {
            heartbeat_timeout: Duration::from_secs(1),
            episode_timeout: Duration::from_secs(10),
            ..SchedulerSettings::default()
        }
    }

    fn ms(n: u64) -> Duration {
        MS * n as u32
    }

    #[test]
    fn results_come_out_in_episode_order_whatever_the_answer_order() {
        let mut s = Scheduler::<usize>::new(settings());
        s.heartbeat(ms(0), info("a", 4));
        s.start_batch(4, "morf", ms(0));
        let given = s.assign(ms(0));
        assert_eq!(given.len(), 4);
        for a in given.iter().rev() {
            assert_eq!(s.complete(a.attempt, Ok(a.episode * 10)), Verdict::Accepted);
        }
        assert_eq!(s.take_results(), Some(vec![0, 10, 20, 30]));
    }

    #[test]
    fn work_spreads_by_free_slots_and_never_exceeds_capacity() {
        let mut s = Scheduler::<usize>::new(settings());
        s.heartbeat(ms(0), info("a", 1));
        s.heartbeat(ms(0), info("b", 3));
        s.start_batch(10, "morf", ms(0));
        let given = s.assign(ms(0));
        let on = |w: &str| given.iter().filter(|a| a.worker == w).count();
        assert_eq!((on("a"), on("b")), (1, 3));
        assert_eq!(s.queued(), 6);
        assert!(s.assign(ms(1)).is_empty(), "no free slot, nothing given");
        // One answer frees one slot of b: the next episode goes there.
        let b = given.iter().find(|a| a.worker == "b").unwrap();
        s.complete(b.attempt, Ok(0));
        let next = s.assign(ms(2));
        assert_eq!(next.len(), 1);
        assert_eq!(next[0].worker, "b");
    }

    #[test]
    fn the_timeout_runs_from_when_the_worker_took_the_episode() {
        // One worker, one slot, 8 episodes of 0.8 s, timeout 1 s: a timeout counted from
        // the start of the batch would re-send all but the first.
        let mut s = Scheduler::<usize>::new(SchedulerSettings {
            episode_timeout: Duration::from_secs(1),
            ..settings()
        });
        s.start_batch(8, "morf", ms(0));
        let mut now = ms(0);
        s.heartbeat(now, info("a", 1));
        while !s.is_done() {
            s.heartbeat(now, info("a", 1));
            assert!(s.expire(now).is_empty(), "nothing timed out at {now:?}");
            let a = s.assign(now);
            assert_eq!(a.len(), 1);
            now += ms(800);
            s.heartbeat(now, info("a", 1));
            assert!(s.expire(now).is_empty());
            assert_eq!(
                s.complete(a[0].attempt, Ok(a[0].episode)),
                Verdict::Accepted
            );
        }
        assert_eq!(s.take_results().unwrap(), (0..8).collect::<Vec<_>>());
    }

    #[test]
    fn a_dead_workers_episodes_go_to_the_others_after_the_heartbeat_timeout() {
        let mut s = Scheduler::<usize>::new(settings());
        s.heartbeat(ms(0), info("a", 2));
        s.heartbeat(ms(0), info("b", 2));
        s.start_batch(4, "morf", ms(0));
        let given = s.assign(ms(0));
        // b dies at once; a keeps beating and answers its two.
        for a in given.iter().filter(|a| a.worker == "a") {
            s.complete(a.attempt, Ok(a.episode));
        }
        let mut t = 0;
        let mut lost_at = None;
        while lost_at.is_none() {
            t += 100;
            s.heartbeat(ms(t), info("a", 2));
            let events = s.expire(ms(t));
            if let Some(PoolEvent::Lost {
                worker, requeued, ..
            }) = events.first()
            {
                assert_eq!((worker.as_str(), *requeued), ("b", 2));
                lost_at = Some(t);
            }
        }
        assert_eq!(
            lost_at,
            Some(1100),
            "lost within the heartbeat timeout + one beat"
        );
        let again = s.assign(ms(t));
        assert_eq!(again.len(), 2);
        assert!(again.iter().all(|a| a.worker == "a"));
        for a in &again {
            s.complete(a.attempt, Ok(a.episode));
        }
        assert_eq!(s.take_results().unwrap(), vec![0, 1, 2, 3]);
        assert_eq!(s.workers().len(), 1);
    }

    #[test]
    fn a_late_answer_of_a_re_sent_episode_is_dropped_and_the_first_kept() {
        let mut s = Scheduler::<&str>::new(SchedulerSettings {
            episode_timeout: Duration::from_secs(1),
            ..settings()
        });
        s.heartbeat(ms(0), info("slow", 1));
        s.heartbeat(ms(0), info("fast", 1));
        s.start_batch(1, "morf", ms(0));
        let first = s.assign(ms(0));
        assert_eq!(first.len(), 1);
        assert_eq!(first[0].worker, "fast", "ties go by name, most free first");
        s.heartbeat(ms(1500), info("slow", 1));
        s.heartbeat(ms(1500), info("fast", 1));
        let events = s.expire(ms(1500));
        assert_eq!(
            events,
            [PoolEvent::TimedOut {
                worker: "fast".into(),
                episode: 0
            }]
        );
        let second = s.assign(ms(1500));
        assert_eq!(second[0].worker, "slow", "fast's slot is still taken");
        assert_eq!(
            s.complete(second[0].attempt, Ok("second")),
            Verdict::Accepted
        );
        assert_eq!(
            s.complete(first[0].attempt, Ok("first")),
            Verdict::Duplicate
        );
        assert_eq!(s.take_results().unwrap(), ["second"]);
        // Both slots are free again.
        s.start_batch(2, "morf", ms(1600));
        assert_eq!(s.assign(ms(1600)).len(), 2);
    }

    #[test]
    fn a_late_heartbeat_drops_the_worker_but_its_late_answer_still_counts_if_first() {
        let mut s = Scheduler::<&str>::new(settings());
        s.heartbeat(ms(0), info("loaded", 1));
        s.start_batch(1, "morf", ms(0));
        let first = s.assign(ms(0));
        assert_eq!(first[0].worker, "loaded");
        // Its heartbeat is late (a loaded machine): dropped, the episode queued again.
        s.heartbeat(ms(100), info("spare", 1));
        s.heartbeat(ms(1100), info("spare", 1));
        let events = s.expire(ms(1200));
        assert_eq!(
            events,
            [PoolEvent::Lost {
                worker: "loaded".into(),
                reason: "no heartbeat for 1.0 s".into(),
                requeued: 1,
                answers_kept: true,
            }]
        );
        let second = s.assign(ms(1200));
        assert_eq!(second[0].worker, "spare");
        // The loaded worker answers first after all: taken, not thrown away; the re-run's
        // answer is the duplicate. The run goes on, nothing aborts.
        assert_eq!(s.complete(first[0].attempt, Ok("late")), Verdict::Accepted);
        assert_eq!(
            s.complete(second[0].attempt, Ok("re-run")),
            Verdict::Duplicate
        );
        assert_eq!(s.failure(ms(1300)), None);
        assert_eq!(s.take_results().unwrap(), ["late"]);
        // It beats again: back in the pool, its slot free.
        let back = s.heartbeat(ms(1400), info("loaded", 1));
        assert!(matches!(back[..], [PoolEvent::Joined { .. }]), "{back:?}");
        s.start_batch(2, "morf", ms(1400));
        assert_eq!(s.assign(ms(1400)).len(), 2);
        // A restarted worker's answers are not awaited.
        let restarted = s.heartbeat(
            ms(1500),
            WorkerInfo {
                instance: 2,
                ..info("loaded", 1)
            },
        );
        assert!(
            matches!(
                &restarted[0],
                PoolEvent::Lost {
                    answers_kept: false,
                    ..
                }
            ),
            "{restarted:?}"
        );
    }

    #[test]
    fn an_invalid_result_is_rejected_and_run_elsewhere() {
        let mut s = Scheduler::<usize>::new(settings());
        s.heartbeat(ms(0), info("liar", 1));
        s.heartbeat(ms(0), info("honest", 1));
        s.start_batch(2, "morf", ms(0));
        let given = s.assign(ms(0));
        let liar = given.iter().find(|a| a.worker == "liar").unwrap().clone();
        let honest = given.iter().find(|a| a.worker == "honest").unwrap().clone();
        assert!(matches!(
            s.complete(liar.attempt, Err("return is NaN".into())),
            Verdict::Rejected(_)
        ));
        // Both have a free slot; the rejected episode goes to the other one.
        s.complete(honest.attempt, Ok(honest.episode));
        let again = s.assign(ms(1));
        assert_eq!(again.len(), 1);
        assert_eq!(
            (again[0].worker.as_str(), again[0].episode),
            ("honest", liar.episode)
        );
        s.complete(again[0].attempt, Ok(again[0].episode));
        assert_eq!(s.take_results().unwrap(), vec![0, 1]);
        assert_eq!(s.failure(ms(1)), None);
    }

    #[test]
    fn a_rejected_episode_waits_for_a_busy_honest_worker_rather_than_the_liars_free_slots() {
        let mut s = Scheduler::<usize>::new(settings());
        s.heartbeat(ms(0), info("honest", 1));
        s.heartbeat(ms(0), info("liar", 4));
        s.start_batch(3, "morf", ms(0));
        let given = s.assign(ms(0));
        assert!(
            given.iter().all(|a| a.worker == "liar"),
            "most free slots first"
        );
        for a in &given {
            s.complete(a.attempt, Err("NaN".into()));
        }
        for k in 0..3 {
            let a = s.assign(ms(k + 1));
            assert_eq!(
                a.len(),
                1,
                "one at a time on the honest worker, none on the liar"
            );
            assert_eq!(a[0].worker, "honest");
            s.complete(a[0].attempt, Ok(a[0].episode));
        }
        assert_eq!(s.take_results().unwrap(), vec![0, 1, 2]);
    }

    #[test]
    fn an_episode_rejected_everywhere_ends_the_batch_with_the_reasons() {
        let mut s = Scheduler::<usize>::new(settings());
        s.heartbeat(ms(0), info("liar", 1));
        s.start_batch(1, "morf", ms(0));
        for k in 0..3 {
            assert_eq!(s.failure(ms(k)), None);
            let a = s.assign(ms(k));
            assert_eq!(a.len(), 1, "re-run on the only worker");
            s.complete(a[0].attempt, Err(format!("garbage {k}")));
        }
        let f = s.failure(ms(3)).expect("a failure");
        assert!(
            f.contains("rejected 3 times") && f.contains("liar: garbage 2"),
            "{f}"
        );
    }

    #[test]
    fn a_worker_that_joins_is_used_from_its_next_free_slot() {
        let mut s = Scheduler::<usize>::new(settings());
        s.heartbeat(ms(0), info("a", 1));
        s.start_batch(3, "morf", ms(0));
        assert_eq!(s.assign(ms(0)).len(), 1);
        let events = s.heartbeat(ms(50), info("b", 2));
        assert_eq!(
            events,
            [PoolEvent::Joined {
                worker: "b".into(),
                capacity: 2
            }]
        );
        let given = s.assign(ms(50));
        assert_eq!(given.len(), 2);
        assert!(given.iter().all(|a| a.worker == "b"));
    }

    #[test]
    fn workers_without_the_robot_are_not_used() {
        let mut s = Scheduler::<usize>::new(settings());
        s.heartbeat(
            ms(0),
            WorkerInfo {
                robots: vec!["laikago".into()],
                ..info("l", 4)
            },
        );
        s.start_batch(2, "morf", ms(0));
        assert!(s.assign(ms(0)).is_empty());
        assert!(s.waiting_for_workers());
    }

    #[test]
    fn with_no_worker_the_batch_waits_says_so_and_goes_on_when_one_comes() {
        let mut s = Scheduler::<usize>::new(settings());
        s.heartbeat(ms(0), info("a", 1));
        s.start_batch(2, "morf", ms(0));
        let first = s.assign(ms(0));
        assert!(!s.waiting_for_workers());
        s.expire(ms(1500)); // a died
        assert!(s.waiting_for_workers());
        assert_eq!(s.queued(), 2);
        // Waits as long as it takes (no bound by default).
        s.expire(ms(3_600_000));
        assert_eq!(s.failure(ms(3_600_000)), None);
        // An answer of a's after all (it was only late): the first for its episode, taken.
        assert_eq!(s.complete(first[0].attempt, Ok(9)), Verdict::Accepted);
        assert_eq!(s.queued(), 1);
        s.heartbeat(ms(3_600_001), info("b", 2));
        assert!(!s.waiting_for_workers());
        for a in s.assign(ms(3_600_001)) {
            s.complete(a.attempt, Ok(a.episode));
        }
        assert_eq!(s.take_results().unwrap(), vec![9, 1]);
    }

    #[test]
    fn the_wait_without_workers_is_bounded_when_the_setting_says_so() {
        let mut s = Scheduler::<usize>::new(SchedulerSettings {
            max_wait_without_workers: Some(Duration::from_secs(30)),
            ..settings()
        });
        s.start_batch(1, "morf", ms(0));
        assert_eq!(s.failure(ms(29_000)), None);
        let f = s.failure(ms(30_001)).expect("bounded");
        assert!(f.contains("worker_wait_s"), "{f}");
    }

    #[test]
    fn a_request_the_worker_never_got_is_sent_again_when_it_says_it_is_idle() {
        let mut s = Scheduler::<usize>::new(settings());
        s.heartbeat(ms(0), info("a", 1));
        s.start_batch(1, "morf", ms(0));
        let lost = s.assign(ms(0));
        let idle = WorkerInfo {
            busy: Some(0),
            ..info("a", 1)
        };
        // Within the heartbeat timeout an idle status may predate the request: kept.
        assert!(s.heartbeat(ms(900), idle.clone()).is_empty());
        assert_eq!(
            s.heartbeat(ms(1100), idle.clone()),
            [PoolEvent::NeverReceived {
                worker: "a".into(),
                episode: 0
            }]
        );
        let again = s.assign(ms(1100));
        assert_eq!(again.len(), 1, "the slot is free again");
        // A busy status keeps what runs.
        let busy = WorkerInfo {
            busy: Some(1),
            ..info("a", 1)
        };
        assert!(s.heartbeat(ms(5000), busy).is_empty());
        assert_eq!(s.complete(lost[0].attempt, Ok(1)), Verdict::Unknown);
        assert_eq!(s.complete(again[0].attempt, Ok(2)), Verdict::Accepted);
    }

    #[test]
    fn a_restarted_worker_loses_what_it_ran_and_is_used_again() {
        let mut s = Scheduler::<usize>::new(settings());
        s.heartbeat(ms(0), info("a", 2));
        s.start_batch(2, "morf", ms(0));
        let old = s.assign(ms(0));
        let events = s.heartbeat(
            ms(300),
            WorkerInfo {
                instance: 2,
                ..info("a", 2)
            },
        );
        assert!(matches!(
            &events[0],
            PoolEvent::Lost { requeued: 2, reason, .. } if reason == "restarted"
        ));
        assert_eq!(s.complete(old[0].attempt, Ok(0)), Verdict::Unknown);
        let new = s.assign(ms(300));
        assert_eq!(new.len(), 2);
        for a in new {
            s.complete(a.attempt, Ok(a.episode));
        }
        assert!(s.is_done());
    }

    #[test]
    fn answers_of_an_earlier_batch_are_dropped_but_free_their_slot() {
        let mut s = Scheduler::<usize>::new(SchedulerSettings {
            episode_timeout: Duration::from_secs(1),
            ..settings()
        });
        s.heartbeat(ms(0), info("a", 1));
        s.heartbeat(ms(0), info("b", 1));
        s.start_batch(1, "morf", ms(0));
        let slow = s.assign(ms(0));
        s.heartbeat(ms(1100), info("a", 1));
        s.heartbeat(ms(1100), info("b", 1));
        s.expire(ms(1100));
        let fast = s.assign(ms(1100));
        s.complete(fast[0].attempt, Ok(1));
        s.take_results().unwrap();
        s.start_batch(2, "morf", ms(1200));
        assert_eq!(s.assign(ms(1200)).len(), 1, "the slow slot is still taken");
        assert_eq!(s.complete(slow[0].attempt, Ok(7)), Verdict::Duplicate);
        assert_eq!(s.assign(ms(1201)).len(), 1);
    }

    /// A pool of simulated workers with fixed episode times: how busy the scheduler keeps
    /// them. Returns (utilisation, iterations, episodes accepted).
    struct PoolRun {
        utilisation: f64,
        batches: usize,
        stall_max: Duration,
    }

    fn simulated_pool(
        workers: usize,
        episodes_per_batch: usize,
        batches: usize,
        episode_time: Duration,
        kill: Option<(usize, Duration)>,
        join: Option<Duration>,
    ) -> PoolRun {
        struct Sim {
            info: WorkerInfo,
            born: Duration,
            died: Option<Duration>,
            running: Vec<(u64, usize, Duration)>,
        }
        let tick = ms(5);
        let beat = ms(100);
        let mut s = Scheduler::<usize>::new(SchedulerSettings {
            heartbeat_timeout: Duration::from_secs(1),
            episode_timeout: episode_time * 4,
            ..SchedulerSettings::default()
        });
        let mut pool: Vec<Sim> = (0..workers)
            .map(|k| Sim {
                info: info(&format!("w{k:02}"), 1),
                born: Duration::ZERO,
                died: None,
                running: Vec::new(),
            })
            .collect();
        let mut now = Duration::ZERO;
        let mut done = 0;
        let mut useful = Duration::ZERO;
        let mut last_accept = now;
        let mut stall_max = Duration::ZERO;
        s.start_batch(episodes_per_batch, "morf", now);
        let mut joined = false;
        while done < batches {
            if let Some((k, at)) = kill
                && now >= at
                && pool[k].died.is_none()
            {
                pool[k].died = Some(now);
                pool[k].running.clear();
            }
            if let Some(at) = join
                && now >= at
                && !joined
            {
                joined = true;
                pool.push(Sim {
                    info: info("late", 1),
                    born: now,
                    died: None,
                    running: Vec::new(),
                });
            }
            for w in pool.iter_mut().filter(|w| w.died.is_none()) {
                if (now - w.born).as_millis().is_multiple_of(beat.as_millis()) {
                    s.heartbeat(now, w.info.clone());
                }
                let finished: Vec<(u64, usize, Duration)> =
                    w.running.iter().filter(|r| r.2 <= now).copied().collect();
                w.running.retain(|r| r.2 > now);
                for (attempt, episode, _) in finished {
                    if s.complete(attempt, Ok(episode * 3)) == Verdict::Accepted {
                        useful += episode_time;
                        stall_max = stall_max.max(now - last_accept);
                        last_accept = now;
                    }
                }
            }
            s.expire(now);
            if s.is_done() {
                let r = s.take_results().unwrap();
                assert_eq!(
                    r,
                    (0..episodes_per_batch).map(|e| e * 3).collect::<Vec<_>>()
                );
                done += 1;
                s.start_batch(episodes_per_batch, "morf", now);
            }
            for a in s.assign(now) {
                let w = pool.iter_mut().find(|w| w.info.name == a.worker).unwrap();
                if w.died.is_none() {
                    w.running.push((a.attempt, a.episode, now + episode_time));
                }
            }
            now += tick;
        }
        let available: Duration = pool
            .iter()
            .map(|w| w.died.unwrap_or(now).saturating_sub(w.born))
            .sum();
        PoolRun {
            utilisation: useful.as_secs_f64() / available.as_secs_f64(),
            batches: done,
            stall_max,
        }
    }

    #[test]
    fn a_simulated_pool_of_32_stays_busy_with_one_killed_and_one_joining() {
        let episode = ms(165);
        let steady = simulated_pool(32, 320, 20, episode, None, None);
        let churn = simulated_pool(
            32,
            320,
            20,
            episode,
            Some((7, Duration::from_millis(5_080))),
            Some(Duration::from_millis(15_000)),
        );
        println!(
            "simulated pool, 32 workers x 1 slot, 165-ms episodes, 20 iterations x 320 episodes: \
             utilisation {:.3} steady, {:.3} with one killed at 5.08 s and one joining at 15 s \
             (longest gap between accepted results {:.0} ms)",
            steady.utilisation,
            churn.utilisation,
            churn.stall_max.as_secs_f64() * 1e3
        );
        assert_eq!(churn.batches, 20);
        assert!(steady.utilisation >= 0.95, "{}", steady.utilisation);
        assert!(churn.utilisation >= 0.9, "{}", churn.utilisation);
        // The killed worker's episode is re-run within heartbeat timeout + one episode.
        assert!(
            churn.stall_max <= Duration::from_millis(1_000 + 100 + 165 + 10),
            "{:?}",
            churn.stall_max
        );
    }
}

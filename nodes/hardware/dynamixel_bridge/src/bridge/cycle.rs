//! The control cycle, in phases: latched e-stop, goals (start-up ramp, watchdog, rate limit;
//! `crate::goals`), the goal write, the block read and its accounting, the status read and
//! the probe of excluded servos, the report.

use super::*;

/// What phase 3 of a cycle read.
#[derive(Debug)]
struct BlockRead {
    /// Every servo, configuration order.
    comm: Vec<CommStatus>,
    /// A reply carried the alert bit (a hardware error to read).
    alert: bool,
    /// No polled servo answered at all.
    bus_silent: bool,
}

/// No servo of several answered (every one timed out): a bus or timing fault.
fn no_servo_answered(ids: &[u8], out: &[ReadOutcome]) -> bool {
    ids.len() > 1
        && out.iter().all(|o| {
            matches!(
                o,
                ReadOutcome::Missing {
                    error: CommError::Timeout,
                    ..
                }
            )
        })
}

impl Bridge {
    /// One control cycle at time `now`: start-up move / watchdog / rate limiting, one
    /// SYNC_WRITE of goal positions (when torque is meant to be on), one SYNC_READ of the
    /// configured registers (replies matched by ID, each waited for at most
    /// `comm.reply_timeout_us` beyond its wire time; retries only for corrupt replies), a
    /// bounded probe ping of one excluded servo every `comm.probe_period_cycles`, and the
    /// periodic status read. A silent servo costs at most one reply timeout per cycle until
    /// it is excluded (`comm.exclude_after_missed_cycles`), then nothing but the probe.
    /// Per-servo problems are reported in the result, not as `Err`; `Err` means the port
    /// itself failed or the bridge is not configured.
    pub fn cycle(&mut self, now: Instant) -> Result<CycleReport, DxlError> {
        // Wall time, for the room left in this period (`now` may be synthetic in tests).
        let started = Instant::now();
        if self.state == BridgeState::Unconfigured {
            return Err(DxlError::WrongState {
                operation: "cycle",
                state: self.state,
            });
        }
        self.take_latched_estop();
        self.cycle += 1;

        // 1. What the goals should be (pure: `goals.rs`).
        let measured: Vec<Option<f64>> = self.reading.iter().map(|r| r.position_rad).collect();
        let step = self.goals.step(self.state, now, &measured);
        if step.started_up {
            self.state = BridgeState::Active;
        }

        let bus = self.bus("cycle")?;
        let mut bus = lock_bus(&bus);
        // 2. One sync write of goal positions (or torque off for the watchdog).
        if step.torque_off {
            self.watchdog_torque_off(&mut bus)?;
        } else {
            self.write_goals(&mut bus)?;
        }
        // 3. One sync read of the configured block, every ID accounted for.
        let read = self.read_block(&mut bus)?;
        // 4. Hardware error status: periodically, and at once on an alert bit.
        let status_read = self.read_status_if_due(&mut bus, read.alert)?;
        // 5. Now and then a probe ping of one excluded servo.
        self.probe_excluded(&mut bus, &read, started);
        drop(bus);

        Ok(self.report(read.comm, status_read))
    }

    /// Torque was turned off through a [`TorqueOffHandle`]: the bridge is e-stopped.
    fn take_latched_estop(&mut self) {
        if self.latch.load(Ordering::SeqCst) && self.state != BridgeState::EStopped {
            self.state = BridgeState::EStopped;
            self.goals.cancel_start_up();
            self.torque_on.iter_mut().for_each(|t| *t = false);
        }
    }

    /// Phase 2 when the watchdog asks: torque off on every servo, confirmed
    /// ([`torque_off_confirmed`]), state `Inactive`.
    fn watchdog_torque_off(&mut self, bus: &mut DxlBus) -> Result<(), DxlError> {
        let report = torque_off_confirmed(bus, &self.ids, self.config.comm.retries)?;
        log::warn!(
            "watchdog: no command for {} ms, torque off",
            self.config.watchdog.torque_off_after_ms
        );
        if !report.unconfirmed.is_empty() {
            log::error!(
                "watchdog torque off not confirmed for servo ids {:?}",
                report.unconfirmed
            );
        }
        self.goals.torque_turned_off();
        self.state = BridgeState::Inactive;
        self.torque_on.iter_mut().for_each(|t| *t = false);
        self.status_due = true;
        Ok(())
    }

    /// Phase 2: one sync write of every goal (ticks, within the limits) while torque is
    /// meant to be on (`Activating`, `Active`, no e-stop latched); nothing otherwise.
    fn write_goals(&mut self, bus: &mut DxlBus) -> Result<(), DxlError> {
        if !matches!(self.state, BridgeState::Activating | BridgeState::Active)
            || self.latch.load(Ordering::SeqCst)
        {
            return Ok(());
        }
        let goals: Vec<(u8, u32)> = self
            .joints
            .iter()
            .zip(self.goals.goal_rad())
            .map(|(j, &g)| (j.id, j.calibration.goal_ticks(g, g) as u32))
            .collect();
        port::sync_write_u32(bus, reg::GOAL_POSITION, &goals).map_err(|e| DxlError::BusWrite {
            operation: "write goal position",
            source: e,
        })
    }

    /// Phase 3: one sync read of the configured block of every servo not excluded, and
    /// each servo's reading or miss accounted. When no servo answered at all (a bus or
    /// timing fault, not 18 silent servos) the read is retried at once the first time (a
    /// hiccup of the adapter or of this process), and no servo's miss count advances
    /// while it lasts.
    fn read_block(&mut self, bus: &mut DxlBus) -> Result<BlockRead, DxlError> {
        let (idx, ids): (Vec<usize>, Vec<u8>) = (0..self.joints.len())
            .filter(|&i| !self.excluded[i])
            .map(|i| (i, self.joints[i].id))
            .unzip();
        let mut out = self.sync_read_block(bus, &ids)?;
        if no_servo_answered(&ids, &out) && self.bus_missed == 0 {
            out = self.sync_read_block(bus, &ids)?;
        }
        let bus_silent = no_servo_answered(&ids, &out);
        self.count_bus_silence(bus_silent);
        let (comm, alert) = self.account_reads(&idx, out, bus_silent);
        Ok(BlockRead {
            comm,
            alert,
            bus_silent,
        })
    }

    /// The sync read of the configured block of `ids`, each reply waited for at most
    /// `comm.reply_timeout_us` beyond its wire time.
    fn sync_read_block(&self, bus: &mut DxlBus, ids: &[u8]) -> Result<Vec<ReadOutcome>, DxlError> {
        let (address, len) = self.config.read.block();
        let retries = self.config.comm.retries;
        port::sync_read_bounded(
            bus,
            ids,
            address,
            len,
            retries,
            retries,
            &self.reply_timing(),
        )
        .map_err(|e| DxlError::BusRead {
            operation: "read present position",
            source: e,
        })
    }

    /// Counts (and logs) consecutive cycles in which no servo answered.
    fn count_bus_silence(&mut self, bus_silent: bool) {
        if bus_silent {
            self.bus_missed += 1;
            if self.bus_missed == 1 || self.bus_missed.is_power_of_two() {
                log::error!(
                    "no servo answers ({} cycles): bus, adapter or servo power",
                    self.bus_missed
                );
            }
        } else if self.bus_missed > 0 {
            log::info!("the bus answers again after {} cycles", self.bus_missed);
            self.bus_missed = 0;
        }
    }

    /// Each polled servo's reading (`out[k]` is servo `idx[k]`'s), its miss count and its
    /// exclusion after `comm.exclude_after_missed_cycles` misses (not while the whole bus
    /// is silent); the excluded ones have no reading. Returns every servo's comm status
    /// and whether a reply carried the alert bit.
    fn account_reads(
        &mut self,
        idx: &[usize],
        out: Vec<ReadOutcome>,
        bus_silent: bool,
    ) -> (Vec<CommStatus>, bool) {
        let mut comm: Vec<CommStatus> = (0..self.joints.len())
            .map(|i| CommStatus::Excluded {
                missed_cycles: self.missed[i],
            })
            .collect();
        let mut alert = false;
        for (&i, o) in idx.iter().zip(out) {
            match o {
                ReadOutcome::Ok {
                    data,
                    alert: a,
                    attempts,
                } => {
                    alert |= a;
                    self.missed[i] = 0;
                    self.reading[i] = self.decode_reading(i, &data);
                    comm[i] = CommStatus::Ok { attempts };
                }
                ReadOutcome::Missing { error, attempts } => {
                    self.reading[i] = Reading::default();
                    if !bus_silent {
                        log::warn!(
                            "servo {} ({}): no reading ({error})",
                            self.joints[i].id,
                            self.joints[i].name
                        );
                    }
                    comm[i] = CommStatus::Missing { error, attempts };
                    if !bus_silent {
                        self.count_miss(i);
                    }
                }
            }
        }
        for (i, c) in comm.iter().enumerate() {
            if self.excluded[i] && !matches!(c, CommStatus::Missing { .. }) {
                self.reading[i] = Reading::default();
            }
        }
        (comm, alert)
    }

    /// Servo `i`'s configured block (`config.read`: [current,] [velocity,] position,
    /// little-endian) in joint units.
    fn decode_reading(&self, i: usize, data: &[u8]) -> Reading {
        let c = self.joints[i].calibration;
        let (_, len) = self.config.read.block();
        let le32 = |o: usize| i32::from_le_bytes([data[o], data[o + 1], data[o + 2], data[o + 3]]);
        let pos_off = usize::from(len) - 4;
        let mut r = Reading {
            position_rad: Some(c.ticks_to_rad(le32(pos_off))),
            ..Reading::default()
        };
        if self.config.read.velocity || self.config.read.current {
            r.velocity_rad_s = Some(c.velocity_rad_s(le32(pos_off - 4)));
        }
        if self.config.read.current {
            r.current_a = Some(c.current_a(i16::from_le_bytes([data[0], data[1]])));
        }
        r
    }

    /// One more missed cycle of servo `i`; excluded after `comm.exclude_after_missed_cycles`.
    fn count_miss(&mut self, i: usize) {
        self.missed[i] += 1;
        if self.missed[i] >= self.config.comm.exclude_after_missed_cycles.max(1) {
            self.excluded[i] = true;
            log::error!(
                "servo {} ({}): excluded after {} missed cycles",
                self.joints[i].id,
                self.joints[i].name,
                self.missed[i]
            );
        }
    }

    /// Phase 4: Torque Enable .. Hardware Error Status, every `hardware_error_period_cycles`,
    /// at once on an alert bit, and after a torque change. Returns whether it was read.
    fn read_status_if_due(&mut self, bus: &mut DxlBus, alert: bool) -> Result<bool, DxlError> {
        let hw_period = u64::from(self.config.hardware_error_period_cycles);
        let due =
            alert || self.status_due || (hw_period > 0 && self.cycle.is_multiple_of(hw_period));
        if due {
            self.status_due = false;
            self.read_status(bus, true)?;
        }
        Ok(due)
    }

    /// Phase 5: one bounded ping of one excluded servo (in turn) every
    /// `comm.probe_period_cycles`, in the part of the period the cycle left free (so that
    /// it delays no cycle), or, when no cycle left room for a fifth of a probe period,
    /// anyway (at most one reply timeout then). None while the whole bus is silent. A servo
    /// that answers is polled again from the next cycle.
    fn probe_excluded(&mut self, bus: &mut DxlBus, read: &BlockRead, started: Instant) {
        let probe = u64::from(self.config.comm.probe_period_cycles.max(1));
        if self.cycle.is_multiple_of(probe) && self.probe_due_since.is_none() {
            self.probe_due_since = Some(self.cycle);
        }
        let Some(since) = self.probe_due_since else {
            return;
        };
        if read.bus_silent {
            return;
        }
        let candidates: Vec<usize> = (0..self.joints.len())
            .filter(|&i| self.excluded[i] && !matches!(read.comm[i], CommStatus::Missing { .. }))
            .collect();
        let timing = self.reply_timing();
        let fits = started.elapsed() + timing.ping_wait() <= self.period();
        if candidates.is_empty() {
            self.probe_due_since = None;
        } else if fits || self.cycle - since >= probe.div_ceil(5) {
            self.probe_due_since = None;
            let i = candidates[self.probe_turn % candidates.len()];
            self.probe_turn = self.probe_turn.wrapping_add(1);
            if port::ping_bounded(bus, self.joints[i].id, &timing).is_ok() {
                log::info!(
                    "servo {} ({}) answers again",
                    self.joints[i].id,
                    self.joints[i].name
                );
                self.excluded[i] = false;
                self.missed[i] = 0;
                self.status_due = true;
            }
        }
    }

    fn report(&self, comm: Vec<CommStatus>, status_read: bool) -> CycleReport {
        let active = matches!(self.state, BridgeState::Active | BridgeState::Activating);
        let mut legs: Vec<LegFault> = Vec::new();
        let mut joints = Vec::with_capacity(self.joints.len());
        for (i, (j, comm)) in self.joints.iter().zip(comm).enumerate() {
            let mut reasons = Vec::new();
            if !self.hw_error[i].is_empty() {
                reasons.push(LegFaultReason::HardwareError {
                    joint: j.name.clone(),
                    error: self.hw_error[i],
                });
            }
            if self.excluded[i] {
                reasons.push(LegFaultReason::Lost {
                    joint: j.name.clone(),
                });
            } else if active && !self.torque_on[i] && self.hw_error[i].is_empty() {
                reasons.push(LegFaultReason::TorqueLost {
                    joint: j.name.clone(),
                });
            }
            if !reasons.is_empty() {
                match legs.iter_mut().find(|l| l.leg == j.leg) {
                    Some(l) => l.reasons.extend(reasons),
                    None => legs.push(LegFault {
                        leg: j.leg.clone(),
                        reasons,
                    }),
                }
            }
            let r = self.reading[i];
            joints.push(JointStatus {
                name: j.name.clone(),
                id: j.id,
                leg: j.leg.clone(),
                position_rad: r.position_rad,
                velocity_rad_s: r.velocity_rad_s,
                current_a: r.current_a,
                goal_rad: self.goals.goal_rad()[i],
                comm,
                hardware_error: self.hw_error[i],
                torque_enabled: self.torque_on[i],
            });
        }
        CycleReport {
            cycle: self.cycle,
            state: self.state,
            watchdog: self.goals.watchdog(),
            joints,
            faulty_legs: legs,
            status_read,
            bus_missed_cycles: self.bus_missed,
        }
    }
}

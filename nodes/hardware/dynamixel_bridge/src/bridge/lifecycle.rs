//! The transitions after configure: activate (the start-up move), deactivate, e-stop and its
//! reset, recovery of faulted servos, shutdown.

use super::*;

impl Bridge {
    /// Turns torque on and starts the slow move from the present pose (read now, after
    /// torque on is checked) to `initial_rad` (configuration order, within the limits). The
    /// move advances one step of at most `startup_speed_rad_s x period` per
    /// [`Self::cycle`], whatever the time between cycles (or since `configure`). Commands are
    /// accepted once the move is done (state `Active`), which [`Self::cycle`] reports. `now`
    /// is the watchdog's reference until the first cycle.
    pub fn activate(&mut self, initial_rad: &[f64], now: Instant) -> Result<(), DxlError> {
        if self.latch.load(Ordering::SeqCst) {
            return Err(DxlError::EStopped {
                operation: "activate",
            });
        }
        if self.state != BridgeState::Inactive {
            return Err(DxlError::WrongState {
                operation: "activate",
                state: self.state,
            });
        }
        if initial_rad.len() != self.joints.len() {
            return Err(DxlError::LengthMismatch {
                names: self.joints.len(),
                values: initial_rad.len(),
            });
        }
        for (j, &v) in self.joints.iter().zip(initial_rad) {
            let c = &j.calibration;
            if !(v.is_finite() && (c.min_rad..=c.max_rad).contains(&v)) {
                return Err(DxlError::OutOfLimit {
                    joint: j.name.clone(),
                    value: v,
                    limit: (c.min_rad, c.max_rad),
                });
            }
        }
        let present = self.read_present_all("read present position")?;
        // A joint far outside its limits (put down folded) must be moved by hand first:
        // the first goal would otherwise jump.
        const TOLERANCE_RAD: f64 = 0.05;
        for (j, &p) in self.joints.iter().zip(&present) {
            let c = &j.calibration;
            if p < c.min_rad - TOLERANCE_RAD || p > c.max_rad + TOLERANCE_RAD {
                return Err(DxlError::OutOfLimit {
                    joint: j.name.clone(),
                    value: p,
                    limit: (c.min_rad, c.max_rad),
                });
            }
        }
        let bus = self.bus("activate")?;
        let mut bus = lock_bus(&bus);
        self.read_status(&mut bus, false)?;
        let faulty: Vec<DxlError> = (0..self.joints.len())
            .filter(|&i| !self.hw_error[i].is_empty())
            .map(|i| {
                self.servo_err(
                    i,
                    "activate",
                    format!("hardware error {}: call recover first", self.hw_error[i]),
                )
            })
            .collect();
        if !faulty.is_empty() {
            return Err(DxlError::Servos {
                operation: "activate",
                failures: faulty,
            });
        }
        // A servo whose torque is on (kept by configure: a restarted bridge) starts from
        // the goal it holds: writing its present position instead would let a loaded joint
        // give way by its tracking error, in one step. The others start from the present
        // position.
        let held = if self.torque_on.iter().any(|&t| t) {
            read_ticks(
                &mut bus,
                &self.ids,
                reg::GOAL_POSITION,
                self.config.comm.retries,
                "read goal position",
            )?
        } else {
            Vec::new()
        };
        let start: Vec<f64> = (0..self.joints.len())
            .map(|i| {
                let (c, p) = (&self.joints[i].calibration, present[i]);
                match held.get(i) {
                    Some(Ok(t)) if self.torque_on[i] => c.clamp_rad(c.ticks_to_rad(*t), p),
                    _ => c.clamp_rad(p, p),
                }
            })
            .collect();
        // Goal = the start before torque on, so that no servo jumps to a stale goal.
        let goals: Vec<(u8, u32)> = self
            .joints
            .iter()
            .zip(&start)
            .map(|(j, &r)| (j.id, j.calibration.goal_ticks(r, r) as u32))
            .collect();
        port::sync_write_u32(&mut bus, reg::GOAL_POSITION, &goals).map_err(|e| {
            DxlError::BusWrite {
                operation: "write goal position",
                source: e,
            }
        })?;
        if self.latch.load(Ordering::SeqCst) {
            return Err(DxlError::EStopped {
                operation: "activate",
            });
        }
        let mut failures = Vec::new();
        for i in 0..self.joints.len() {
            if let Err(e) = self.write_checked(&mut bus, i, reg::TORQUE_ENABLE, &[1], "torque on") {
                failures.push(e);
            }
        }
        if !failures.is_empty() {
            let _ = torque_off_confirmed(&mut bus, &self.ids, self.config.comm.retries);
            return Err(DxlError::Servos {
                operation: "torque on",
                failures,
            });
        }
        drop(bus);
        self.torque_on.iter_mut().for_each(|t| *t = true);
        self.goals.start_up(start, initial_rad, now);
        self.state = BridgeState::Activating;
        Ok(())
    }

    /// [`Self::activate`], then cycles at the control rate until `Active` (or `timeout`).
    pub fn activate_blocking(
        &mut self,
        initial_rad: &[f64],
        timeout: Duration,
    ) -> Result<CycleReport, DxlError> {
        let t0 = Instant::now();
        self.activate(initial_rad, t0)?;
        // The suite's tick rule (ticker): cycles on a fixed grid from t0; after a stall one
        // late cycle, never a burst (the move advances per cycle, so a burst would not move
        // faster, but it would crowd the bus).
        let mut schedule = ticker::TickSchedule::new(self.period(), 0);
        loop {
            let now = Instant::now();
            schedule.fire(ticker::nanos_since(t0, now));
            let report = self.cycle(now)?;
            if report.state != BridgeState::Activating {
                return Ok(report);
            }
            if now.duration_since(t0) > timeout {
                return Err(DxlError::WrongState {
                    operation: "finish the start-up move in time",
                    state: self.state,
                });
            }
            ticker::sleep_until_ns(t0, schedule.next_ns());
        }
    }

    /// Torque off for every servo, confirmed ([`torque_off_confirmed`]).
    fn torque_off_all(&mut self) -> Result<TorqueOffReport, DxlError> {
        let bus = self.bus("torque off")?;
        let mut bus = lock_bus(&bus);
        let report = torque_off_confirmed(&mut bus, &self.ids, self.config.comm.retries)?;
        for (i, id) in self.ids.iter().enumerate() {
            if report.confirmed.contains(id) {
                self.torque_on[i] = false;
            }
        }
        Ok(report)
    }

    /// Torque off, state `Inactive`.
    pub fn deactivate(&mut self) -> Result<TorqueOffReport, DxlError> {
        if self.state == BridgeState::Unconfigured {
            return Err(DxlError::WrongState {
                operation: "deactivate",
                state: self.state,
            });
        }
        let report = self.torque_off_all()?;
        if self.state != BridgeState::EStopped {
            self.state = BridgeState::Inactive;
        }
        self.goals.cancel_start_up();
        Ok(report)
    }

    /// E-stop: latch, torque off; commands and activation are refused until
    /// [`Self::reset_estop`]. Works in every state (without a port it only latches).
    pub fn estop(&mut self) -> Result<TorqueOffReport, DxlError> {
        self.latch.store(true, Ordering::SeqCst);
        self.goals.cancel_start_up();
        if self.bus.is_none() {
            self.state = BridgeState::EStopped;
            return Ok(TorqueOffReport {
                confirmed: Vec::new(),
                unconfirmed: self.ids.clone(),
            });
        }
        self.state = BridgeState::EStopped;
        self.torque_off_all()
    }

    /// Clears the e-stop latch; the bridge is `Inactive` (torque stays off: activate again).
    pub fn reset_estop(&mut self) -> Result<(), DxlError> {
        if self.state != BridgeState::EStopped && !self.latch.load(Ordering::SeqCst) {
            return Err(DxlError::WrongState {
                operation: "reset the e-stop",
                state: self.state,
            });
        }
        self.latch.store(false, Ordering::SeqCst);
        self.state = if self.bus.is_some() {
            BridgeState::Inactive
        } else {
            BridgeState::Unconfigured
        };
        Ok(())
    }

    /// Recovers faulty servos: REBOOT those with a hardware error (only a reboot clears
    /// it), re-ping and re-set-up excluded or rebooted ones; when the bridge is active, turns
    /// their torque back on with goal = present and brings them to their target at the
    /// start-up speed. The other servos keep going. Blocks while a servo boots: up to
    /// about 2 s for one that does not come back (it is then listed in `failed`).
    pub fn recover(&mut self, now: Instant) -> Result<RecoveryReport, DxlError> {
        let _ = now;
        if matches!(
            self.state,
            BridgeState::Unconfigured | BridgeState::EStopped
        ) {
            return Err(DxlError::WrongState {
                operation: "recover",
                state: self.state,
            });
        }
        let bus = self.bus("recover")?;
        let mut bus = lock_bus(&bus);
        self.read_status(&mut bus, false)?;
        let active = matches!(self.state, BridgeState::Active | BridgeState::Activating);
        let faulty: Vec<usize> = (0..self.joints.len())
            .filter(|&i| {
                !self.hw_error[i].is_empty() || self.excluded[i] || (active && !self.torque_on[i])
            })
            .collect();
        let mut report = RecoveryReport {
            recovered: Vec::new(),
            failed: Vec::new(),
        };
        for i in faulty {
            let id = self.joints[i].id;
            let name = self.joints[i].name.clone();
            let result = (|| -> Result<f64, DxlError> {
                if !self.hw_error[i].is_empty() {
                    bus.reboot(id).map_err(|e| {
                        self.servo_err(i, "reboot", CommError::from(&e).to_string())
                    })?;
                }
                // Wait for the servo to come back (a real one boots in well under 1 s).
                let mut back = false;
                for _ in 0..20 {
                    if bus.ping(id).is_ok() {
                        back = true;
                        break;
                    }
                    std::thread::sleep(Duration::from_millis(50));
                }
                if !back {
                    return Err(self.servo_err(i, "ping after reboot", "no answer".into()));
                }
                self.setup_servo(&mut bus, i, ConfigureTorque::Off)?;
                let data = self.read_checked(
                    &mut bus,
                    i,
                    reg::TORQUE_ENABLE,
                    crate::budget::STATUS_READ_LEN,
                    "read status",
                )?;
                if data[6] != 0 {
                    return Err(self.servo_err(
                        i,
                        "recover",
                        format!("hardware error {} persists", HardwareError(data[6])),
                    ));
                }
                let data = self.read_checked(
                    &mut bus,
                    i,
                    reg::PRESENT_POSITION,
                    4,
                    "read present position",
                )?;
                let ticks = i32::from_le_bytes([data[0], data[1], data[2], data[3]]);
                Ok(self.joints[i].calibration.ticks_to_rad(ticks))
            })();
            match result {
                Ok(present) => {
                    self.hw_error[i] = HardwareError::default();
                    self.excluded[i] = false;
                    self.missed[i] = 0;
                    self.reading[i].position_rad = Some(present);
                    let c = self.joints[i].calibration;
                    let start = c.clamp_rad(present, present);
                    if active && !self.latch.load(Ordering::SeqCst) {
                        let goal = c.goal_ticks(start, start) as u32;
                        let on = self
                            .write_checked(
                                &mut bus,
                                i,
                                reg::GOAL_POSITION,
                                &goal.to_le_bytes(),
                                "write goal position",
                            )
                            .and_then(|_| {
                                self.write_checked(
                                    &mut bus,
                                    i,
                                    reg::TORQUE_ENABLE,
                                    &[1],
                                    "torque on",
                                )
                            });
                        if let Err(e) = on {
                            report.failed.push((name, e.to_string()));
                            continue;
                        }
                        self.torque_on[i] = true;
                        self.goals.rejoin(i, start);
                    } else {
                        self.goals.set_goal(i, start);
                    }
                    report.recovered.push(name);
                }
                Err(e) => report.failed.push((name, e.to_string())),
            }
        }
        Ok(report)
    }

    /// Torque off and close the port (state `Unconfigured`). Safe to call in any state.
    pub fn shutdown(&mut self) -> Result<TorqueOffReport, DxlError> {
        let report = if self.bus.is_some() {
            self.torque_off_all()
        } else {
            Ok(TorqueOffReport {
                confirmed: Vec::new(),
                unconfirmed: Vec::new(),
            })
        };
        self.bus = None;
        self.goals.cancel_start_up();
        if self.state != BridgeState::EStopped {
            self.state = BridgeState::Unconfigured;
        }
        report
    }
}

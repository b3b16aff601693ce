//! Configure: every servo's EEPROM settings checked and written (torque off for the write),
//! the start-up reads, `Unconfigured -> Inactive`.

use super::*;

/// What the set-up of one servo did.
#[derive(Debug)]
pub(super) struct ServoSetup {
    writes: Vec<EepromWrite>,
    torque_kept_on: bool,
}

impl Bridge {
    /// The EEPROM settings the configuration wants on servo `i`: (register name, address,
    /// bytes). Operating mode, return delay and, with `write_position_limits`, the
    /// position limits.
    fn eeprom_wanted(&self, i: usize) -> Vec<(&'static str, u16, Vec<u8>)> {
        let rd = (self.config.return_delay_us / 2) as u8;
        let mut wanted = vec![
            (
                "operating mode",
                reg::OPERATING_MODE,
                vec![reg::MODE_POSITION],
            ),
            ("return delay time", reg::RETURN_DELAY_TIME, vec![rd]),
        ];
        if self.config.write_position_limits {
            let (lo, hi) = self.joints[i].calibration.limit_ticks();
            wanted.push((
                "min position limit",
                reg::MIN_POSITION_LIMIT,
                (lo as u32).to_le_bytes().to_vec(),
            ));
            wanted.push((
                "max position limit",
                reg::MAX_POSITION_LIMIT,
                (hi as u32).to_le_bytes().to_vec(),
            ));
        }
        wanted
    }

    /// Per-servo set-up after ping: reply to everything; reads the EEPROM settings
    /// (operating mode, return delay, position limits), which the X series lets us write
    /// only with torque off; torque off (always with [`ConfigureTorque::Off`], else only
    /// when a setting differs or torque is off anyway), the differing settings written
    /// (EEPROM wears out: those already right are left alone); RAM (profile velocity).
    pub(super) fn setup_servo(
        &self,
        bus: &mut DxlBus,
        i: usize,
        torque: ConfigureTorque,
    ) -> Result<ServoSetup, DxlError> {
        let id = self.joints[i].id;
        // Status Return Level first: at a lower level the servo does not answer writes.
        // Its own reply may therefore be missing: read it back instead.
        let _ = bus.write_u8(id, reg::STATUS_RETURN_LEVEL, reg::STATUS_RETURN_ALL);
        let srl = self.read_checked(
            bus,
            i,
            reg::STATUS_RETURN_LEVEL,
            1,
            "read status return level",
        )?;
        if srl != [reg::STATUS_RETURN_ALL] {
            return Err(self.servo_err(
                i,
                "set status return level",
                format!("reads back {srl:?}"),
            ));
        }
        let torque_was_on = match torque {
            ConfigureTorque::Off => false,
            ConfigureTorque::KeepIfSettingsMatch => {
                self.read_checked(bus, i, reg::TORQUE_ENABLE, 1, "read torque enable")? == [1]
            }
        };
        let mut differ = Vec::new();
        for (name, address, data) in self.eeprom_wanted(i) {
            let found = self.read_checked(bus, i, address, data.len() as u16, name)?;
            if found != data {
                differ.push((name, address, data, found));
            }
        }
        let keep = torque_was_on && differ.is_empty();
        if !keep {
            self.write_checked(bus, i, reg::TORQUE_ENABLE, &[0], "torque off")?;
        }
        let mut writes = Vec::with_capacity(differ.len());
        for (name, address, data, found) in differ {
            self.write_checked(bus, i, address, &data, name)?;
            let change = EepromWrite {
                joint: self.joints[i].name.clone(),
                id,
                register: name,
                found: le_u32(&found),
                written: le_u32(&data),
                torque_was_on,
            };
            if torque_was_on {
                log::warn!("{change}");
            } else {
                log::info!("{change}");
            }
            writes.push(change);
        }
        // Profile Velocity (RAM): the servo itself caps its speed at or just below the
        // bridge's rate limit, a second guard that is never looser than the first.
        let pv = self.config.profile_velocity_units();
        self.write_checked(
            bus,
            i,
            reg::PROFILE_VELOCITY,
            &pv.to_le_bytes(),
            "write profile velocity",
        )?;
        Ok(ServoSetup {
            writes,
            torque_kept_on: keep,
        })
    }

    /// [`Self::configure_with`] with [`ConfigureTorque::Off`]: torque off on every servo
    /// (the check and calibration tools).
    pub fn configure(&mut self) -> Result<ConfigureReport, DxlError> {
        self.configure_with(ConfigureTorque::Off)
    }

    /// Opens the port, pings every ID (checking the model), reads the EEPROM settings and
    /// writes those that differ (with torque off: the X series refuses EEPROM writes with
    /// torque on), RAM settings. `torque`: whether a servo whose torque is on and whose
    /// settings all match keeps it (a restarted bridge: the legs do not drop; the servo
    /// holds its own goal until [`Self::activate`] ramps from there, or
    /// [`Self::deactivate`]). Every servo is tried; all failures are reported together
    /// (torque off on every servo then). State `Inactive`.
    pub fn configure_with(&mut self, torque: ConfigureTorque) -> Result<ConfigureReport, DxlError> {
        if self.state != BridgeState::Unconfigured {
            return Err(DxlError::WrongState {
                operation: "configure",
                state: self.state,
            });
        }
        let mut bus = port::open(&self.config.port, self.config.baud_rate).map_err(|source| {
            DxlError::OpenPort {
                port: self.config.port.clone(),
                source,
            }
        })?;
        let expected = self.config.servo_model.model_number();
        let mut failures = Vec::new();
        let mut firmware = Vec::new();
        for i in 0..self.joints.len() {
            let id = self.joints[i].id;
            let mut last = String::new();
            let mut ping = None;
            for _ in 0..=self.config.comm.retries.max(2) {
                match bus.ping(id) {
                    Ok(p) => {
                        ping = Some(p);
                        break;
                    }
                    Err(e) => last = CommError::from(&e).to_string(),
                }
            }
            match ping {
                None => failures.push(self.servo_err(i, "ping", last)),
                Some(p) if p.data.model != expected => failures.push(DxlError::WrongModel {
                    id,
                    joint: self.joints[i].name.clone(),
                    found: p.data.model,
                    expected,
                    model: self.config.servo_model.name(),
                }),
                Some(p) => firmware.push((self.joints[i].name.clone(), p.data.firmware)),
            }
        }
        if !failures.is_empty() {
            return Err(DxlError::Servos {
                operation: "ping",
                failures,
            });
        }
        let mut eeprom_changes = Vec::new();
        let mut kept = vec![false; self.joints.len()];
        for (i, kept) in kept.iter_mut().enumerate() {
            match self.setup_servo(&mut bus, i, torque) {
                Ok(setup) => {
                    eeprom_changes.extend(setup.writes);
                    *kept = setup.torque_kept_on;
                }
                Err(e) => failures.push(e),
            }
        }
        if !failures.is_empty() {
            let _ = torque_off_confirmed(&mut bus, &self.ids, self.config.comm.retries);
            return Err(DxlError::Servos {
                operation: "set up",
                failures,
            });
        }
        self.bus = Some(Arc::new(Mutex::new(bus)));
        self.state = BridgeState::Inactive;
        self.torque_on.clone_from(&kept);
        let present = self.read_present_all("read present position")?;
        let torque_kept_on: Vec<String> = (0..self.joints.len())
            .filter(|&i| kept[i])
            .map(|i| self.joints[i].name.clone())
            .collect();
        if !torque_kept_on.is_empty() {
            // What the servos hold now (their own goal), for the reports until activate.
            let held = self.read_ticks_all(reg::GOAL_POSITION, "read goal position")?;
            for (i, t) in held.into_iter().enumerate() {
                if let (true, Ok(t)) = (kept[i], t) {
                    self.goals
                        .set_goal(i, self.joints[i].calibration.ticks_to_rad(t));
                }
            }
        }
        Ok(ConfigureReport {
            firmware,
            present_rad: present,
            eeprom_writes: eeprom_changes.len(),
            eeprom_changes,
            torque_kept_on,
        })
    }
}

//! One emulated X-series servo: an XM430-W350-like control table, its access rules, a
//! first-order position response and hardware-error shutdown.

use std::time::Instant;

/// Control table addresses (XM430-W350, Protocol 2.0 e-manual).
pub mod reg {
    pub const MODEL_NUMBER: u16 = 0;
    pub const FIRMWARE_VERSION: u16 = 6;
    pub const ID: u16 = 7;
    pub const BAUD_RATE: u16 = 8;
    pub const RETURN_DELAY_TIME: u16 = 9;
    pub const DRIVE_MODE: u16 = 10;
    pub const OPERATING_MODE: u16 = 11;
    pub const PROTOCOL_TYPE: u16 = 13;
    pub const HOMING_OFFSET: u16 = 20;
    pub const MOVING_THRESHOLD: u16 = 24;
    pub const TEMPERATURE_LIMIT: u16 = 31;
    pub const MAX_VOLTAGE_LIMIT: u16 = 32;
    pub const MIN_VOLTAGE_LIMIT: u16 = 34;
    pub const PWM_LIMIT: u16 = 36;
    pub const CURRENT_LIMIT: u16 = 38;
    pub const VELOCITY_LIMIT: u16 = 44;
    pub const MAX_POSITION_LIMIT: u16 = 48;
    pub const MIN_POSITION_LIMIT: u16 = 52;
    pub const SHUTDOWN: u16 = 63;
    pub const TORQUE_ENABLE: u16 = 64;
    pub const LED: u16 = 65;
    pub const STATUS_RETURN_LEVEL: u16 = 68;
    pub const REGISTERED_INSTRUCTION: u16 = 69;
    pub const HARDWARE_ERROR_STATUS: u16 = 70;
    pub const POSITION_P_GAIN: u16 = 84;
    pub const PROFILE_ACCELERATION: u16 = 108;
    pub const PROFILE_VELOCITY: u16 = 112;
    pub const GOAL_POSITION: u16 = 116;
    pub const REALTIME_TICK: u16 = 120;
    pub const MOVING: u16 = 122;
    pub const PRESENT_CURRENT: u16 = 126;
    pub const PRESENT_VELOCITY: u16 = 128;
    pub const PRESENT_POSITION: u16 = 132;
    pub const PRESENT_INPUT_VOLTAGE: u16 = 144;
    pub const PRESENT_TEMPERATURE: u16 = 146;
    /// Size of the table (last address + 1).
    pub const TABLE_SIZE: usize = 147;
    /// Addresses below this are EEPROM: writable only with torque off.
    pub const EEPROM_END: u16 = 64;
}

/// Hardware Error Status bits (register 70).
pub mod hw_error {
    pub const INPUT_VOLTAGE: u8 = 1 << 0;
    pub const OVERHEATING: u8 = 1 << 2;
    pub const MOTOR_ENCODER: u8 = 1 << 3;
    pub const ELECTRICAL_SHOCK: u8 = 1 << 4;
    pub const OVERLOAD: u8 = 1 << 5;
}

/// Model number of the XM430-W350.
pub const XM430_W350: u16 = 1020;

/// Read-only addresses (writes get an Access Error).
fn read_only(addr: u16) -> bool {
    matches!(addr, 0..=6 | 69..=70 | 120..=146)
}

/// The static description of an emulated servo.
#[derive(Debug, Clone)]
pub struct ServoSpec {
    pub id: u8,
    pub model_number: u16,
    pub firmware: u8,
    /// Initial shaft position (ticks).
    pub initial_position_ticks: i32,
    /// Speed cap of the motion model (ticks/s). XM430-W350: 46 rpm at 12 V = 3140 ticks/s.
    pub max_speed_ticks_s: f64,
    /// Time constant of the first-order position response (s).
    pub time_constant_s: f64,
}

impl ServoSpec {
    /// An XM430-W350 at 12 V with factory settings, its shaft at `position_ticks`.
    pub fn xm430_w350(id: u8, position_ticks: i32) -> Self {
        Self {
            id,
            model_number: XM430_W350,
            firmware: 48,
            initial_position_ticks: position_ticks,
            max_speed_ticks_s: 46.0 / 60.0 * 4096.0,
            time_constant_s: 0.02,
        }
    }
}

/// An emulated servo.
#[derive(Debug, Clone)]
pub struct Servo {
    pub spec: ServoSpec,
    table: [u8; reg::TABLE_SIZE],
    /// Shaft position (ticks, fractional).
    position: f64,
    velocity_ticks_s: f64,
    last_update: Option<Instant>,
}

/// Outcome of a register write.
pub type WriteResult = Result<(), u8>;

impl Servo {
    pub fn new(spec: ServoSpec) -> Self {
        let mut s = Self {
            position: f64::from(spec.initial_position_ticks),
            spec,
            table: [0; reg::TABLE_SIZE],
            velocity_ticks_s: 0.0,
            last_update: None,
        };
        s.factory_eeprom();
        s.reset_ram();
        s
    }

    fn factory_eeprom(&mut self) {
        let t = &mut self.table;
        t[0..2].copy_from_slice(&self.spec.model_number.to_le_bytes());
        t[reg::FIRMWARE_VERSION as usize] = self.spec.firmware;
        t[reg::ID as usize] = self.spec.id;
        t[reg::BAUD_RATE as usize] = 1; // 57600
        t[reg::RETURN_DELAY_TIME as usize] = 250; // 500 us
        t[reg::OPERATING_MODE as usize] = 3; // position control
        t[reg::PROTOCOL_TYPE as usize] = 2;
        t[reg::MOVING_THRESHOLD as usize] = 10;
        t[reg::TEMPERATURE_LIMIT as usize] = 80;
        self.put(reg::MAX_VOLTAGE_LIMIT, &160u16.to_le_bytes());
        self.put(reg::MIN_VOLTAGE_LIMIT, &95u16.to_le_bytes());
        self.put(reg::PWM_LIMIT, &885u16.to_le_bytes());
        self.put(reg::CURRENT_LIMIT, &1193u16.to_le_bytes());
        self.put(reg::VELOCITY_LIMIT, &200u32.to_le_bytes());
        self.put(reg::MAX_POSITION_LIMIT, &4095u32.to_le_bytes());
        self.put(reg::MIN_POSITION_LIMIT, &0u32.to_le_bytes());
        self.table[reg::SHUTDOWN as usize] =
            hw_error::OVERHEATING | hw_error::ELECTRICAL_SHOCK | hw_error::OVERLOAD;
    }

    /// RAM area to its power-on values (what a REBOOT does). The shaft stays where it is.
    pub fn reset_ram(&mut self) {
        for b in &mut self.table[reg::EEPROM_END as usize..] {
            *b = 0;
        }
        self.table[reg::STATUS_RETURN_LEVEL as usize] = 2;
        self.put(reg::POSITION_P_GAIN, &800u16.to_le_bytes());
        self.velocity_ticks_s = 0.0;
        let p = self.position.round() as i32;
        self.put(reg::GOAL_POSITION, &p.to_le_bytes());
        self.refresh_present();
        self.put(reg::PRESENT_INPUT_VOLTAGE, &120u16.to_le_bytes());
        self.table[reg::PRESENT_TEMPERATURE as usize] = 35;
    }

    fn put(&mut self, addr: u16, data: &[u8]) {
        let a = usize::from(addr);
        self.table[a..a + data.len()].copy_from_slice(data);
    }

    fn get_u32(&self, addr: u16) -> u32 {
        let a = usize::from(addr);
        u32::from_le_bytes([
            self.table[a],
            self.table[a + 1],
            self.table[a + 2],
            self.table[a + 3],
        ])
    }

    pub fn id(&self) -> u8 {
        self.table[reg::ID as usize]
    }

    pub fn torque_enabled(&self) -> bool {
        self.table[reg::TORQUE_ENABLE as usize] == 1
    }

    pub fn hardware_error(&self) -> u8 {
        self.table[reg::HARDWARE_ERROR_STATUS as usize]
    }

    pub fn status_return_level(&self) -> u8 {
        self.table[reg::STATUS_RETURN_LEVEL as usize]
    }

    /// Return delay (us), from register 9 (2 us units).
    pub fn return_delay_us(&self) -> u32 {
        u32::from(self.table[reg::RETURN_DELAY_TIME as usize]) * 2
    }

    pub fn goal_position_ticks(&self) -> i32 {
        self.get_u32(reg::GOAL_POSITION) as i32
    }

    pub fn present_position_ticks(&self) -> i32 {
        self.position.round() as i32
    }

    /// Moves the shaft by hand (e.g. the robot was put down in another pose).
    pub fn set_shaft_position(&mut self, ticks: i32) {
        self.position = f64::from(ticks);
        self.refresh_present();
    }

    /// A byte of the control table.
    pub fn register_u8(&self, addr: u16) -> u8 {
        self.table.get(usize::from(addr)).copied().unwrap_or(0)
    }

    /// Four bytes of the control table, little endian.
    pub fn register_u32(&self, addr: u16) -> u32 {
        if usize::from(addr) + 4 > reg::TABLE_SIZE {
            return 0;
        }
        self.get_u32(addr)
    }

    /// Error byte for status packets: the alert bit while a hardware error is latched.
    pub fn alert_bits(&self) -> u8 {
        if self.hardware_error() != 0 {
            crate::protocol::status_error::ALERT
        } else {
            0
        }
    }

    /// Latches hardware error bits; a bit that is in the Shutdown mask turns torque off.
    pub fn raise_hardware_error(&mut self, bits: u8) {
        let e = self.hardware_error() | bits;
        self.table[reg::HARDWARE_ERROR_STATUS as usize] = e;
        if e & self.table[reg::SHUTDOWN as usize] != 0 {
            self.table[reg::TORQUE_ENABLE as usize] = 0;
        }
    }

    /// Advances the motion model to `now`.
    pub fn update(&mut self, now: Instant) {
        let dt = match self.last_update {
            Some(t) => now.saturating_duration_since(t).as_secs_f64(),
            None => 0.0,
        };
        self.last_update = Some(now);
        if self.torque_enabled() && dt > 0.0 {
            let goal = f64::from(self.goal_position_ticks());
            let error = goal - self.position;
            let vmax = self.spec.max_speed_ticks_s;
            let v = (error / self.spec.time_constant_s).clamp(-vmax, vmax);
            let step = v * dt;
            self.position = if step.abs() >= error.abs() {
                goal
            } else {
                self.position + step
            };
            self.velocity_ticks_s = v;
        } else {
            self.velocity_ticks_s = 0.0;
        }
        self.refresh_present();
    }

    fn refresh_present(&mut self) {
        let p = self.position.round() as i32;
        self.put(reg::PRESENT_POSITION, &p.to_le_bytes());
        // Velocity unit 0.229 rpm = 0.229 * 4096 / 60 ticks/s.
        let v = (self.velocity_ticks_s / (0.229 * 4096.0 / 60.0)).round() as i32;
        self.put(reg::PRESENT_VELOCITY, &v.to_le_bytes());
        // A crude load model: current (2.69 mA units) proportional to speed, sign of motion,
        // and at least one unit while the servo moves (a truncated v / 4 gave 0 mA at the
        // slow start of a move, while the velocity already showed it).
        let c = if self.torque_enabled() {
            let c = (v / 4).clamp(-1193, 1193);
            if c == 0 { v.signum() } else { c }
        } else {
            0
        } as i16;
        self.put(reg::PRESENT_CURRENT, &c.to_le_bytes());
        let moving = u8::from(self.velocity_ticks_s.abs() > 1.0);
        self.table[reg::MOVING as usize] = moving;
    }

    /// Reads `len` bytes at `addr`, or a status error number.
    pub fn read(&self, addr: u16, len: u16) -> Result<Vec<u8>, u8> {
        let a = usize::from(addr);
        let n = usize::from(len);
        if n == 0 || a + n > reg::TABLE_SIZE {
            return Err(crate::protocol::status_error::DATA_RANGE);
        }
        Ok(self.table[a..a + n].to_vec())
    }

    /// Writes `data` at `addr` with the X-series rules: read-only registers and EEPROM with
    /// torque on give an Access Error; a goal position outside the position limits gives a
    /// Data Limit Error and is not applied.
    pub fn write(&mut self, addr: u16, data: &[u8]) -> WriteResult {
        use crate::protocol::status_error::{ACCESS, DATA_LIMIT, DATA_RANGE};
        let a = usize::from(addr);
        if data.is_empty() || a + data.len() > reg::TABLE_SIZE {
            return Err(DATA_RANGE);
        }
        let end = addr + data.len() as u16;
        if (addr..end).any(read_only) {
            return Err(ACCESS);
        }
        if addr < reg::EEPROM_END && self.torque_enabled() {
            return Err(ACCESS);
        }
        // Goal position range check (position control mode).
        if addr <= reg::GOAL_POSITION && end >= reg::GOAL_POSITION + 4 {
            let o = usize::from(reg::GOAL_POSITION - addr);
            let g = i32::from_le_bytes([data[o], data[o + 1], data[o + 2], data[o + 3]]);
            let max = self.get_u32(reg::MAX_POSITION_LIMIT) as i32;
            let min = self.get_u32(reg::MIN_POSITION_LIMIT) as i32;
            if g < min || g > max {
                return Err(DATA_LIMIT);
            }
        }
        if addr <= reg::TORQUE_ENABLE && end > reg::TORQUE_ENABLE {
            let t = data[usize::from(reg::TORQUE_ENABLE - addr)];
            if t > 1 {
                return Err(DATA_LIMIT);
            }
            // A latched shutdown error keeps torque off until reboot.
            if t == 1 && self.hardware_error() & self.table[reg::SHUTDOWN as usize] != 0 {
                return Err(crate::protocol::status_error::RESULT_FAIL);
            }
        }
        self.put(addr, data);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::status_error::{ACCESS, DATA_LIMIT};

    #[test]
    fn eeprom_is_writable_only_with_torque_off() {
        let mut s = Servo::new(ServoSpec::xm430_w350(1, 2048));
        assert_eq!(s.write(reg::RETURN_DELAY_TIME, &[0]), Ok(()));
        assert_eq!(s.write(reg::TORQUE_ENABLE, &[1]), Ok(()));
        assert_eq!(s.write(reg::RETURN_DELAY_TIME, &[10]), Err(ACCESS));
        assert_eq!(
            s.register_u8(reg::RETURN_DELAY_TIME),
            0,
            "rejected write was applied"
        );
    }

    #[test]
    fn read_only_registers_and_goal_limits_are_enforced() {
        let mut s = Servo::new(ServoSpec::xm430_w350(1, 2048));
        assert_eq!(s.write(reg::PRESENT_POSITION, &[0; 4]), Err(ACCESS));
        s.write(reg::MAX_POSITION_LIMIT, &3000u32.to_le_bytes())
            .unwrap();
        assert_eq!(
            s.write(reg::GOAL_POSITION, &3001u32.to_le_bytes()),
            Err(DATA_LIMIT)
        );
        assert_eq!(s.write(reg::GOAL_POSITION, &2999u32.to_le_bytes()), Ok(()));
    }

    #[test]
    fn overload_shuts_torque_off_until_reboot() {
        let mut s = Servo::new(ServoSpec::xm430_w350(1, 2048));
        s.write(reg::TORQUE_ENABLE, &[1]).unwrap();
        s.raise_hardware_error(hw_error::OVERLOAD);
        assert!(!s.torque_enabled());
        assert!(s.write(reg::TORQUE_ENABLE, &[1]).is_err());
        s.table[reg::HARDWARE_ERROR_STATUS as usize] = 0;
        s.reset_ram();
        assert_eq!(s.write(reg::TORQUE_ENABLE, &[1]), Ok(()));
    }

    #[test]
    fn position_follows_the_goal_at_most_at_max_speed() {
        let mut s = Servo::new(ServoSpec::xm430_w350(1, 2048));
        s.write(reg::TORQUE_ENABLE, &[1]).unwrap();
        s.write(reg::GOAL_POSITION, &3048u32.to_le_bytes()).unwrap();
        let t0 = Instant::now();
        s.update(t0);
        s.update(t0 + std::time::Duration::from_millis(100));
        let moved = s.present_position_ticks() - 2048;
        let cap = (s.spec.max_speed_ticks_s * 0.1).ceil() as i32;
        assert!(moved > 0 && moved <= cap, "moved {moved} ticks, cap {cap}");
        s.update(t0 + std::time::Duration::from_secs(2));
        assert_eq!(s.present_position_ticks(), 3048);
    }
}

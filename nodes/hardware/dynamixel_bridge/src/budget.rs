//! Bus budget: how long one control cycle occupies the half-duplex bus.
//!
//! One cycle = a SYNC_WRITE of every goal position (`10 + 4 + n x 5` bytes) + a SYNC_READ
//! instruction (`14 + n` bytes) + `n` status packets (`11 + read length` bytes each), each
//! byte 10 bits on the wire (8N1), plus every servo's return delay, plus the USB adapter's
//! latency once per cycle (the replies are flushed by the latency timer at the end of the
//! burst). The periodic status read (a SYNC_READ of Torque Enable .. Hardware Error
//! Status, 64..=70, [`STATUS_READ_LEN`] bytes, so that a servo that lost torque is seen
//! too) is counted amortised over its period. Byte stuffing is not counted (rare: a few
//! bytes at most).

use std::fmt;

/// Bytes of the periodic status read: Torque Enable (64) .. Hardware Error Status (70).
pub const STATUS_READ_LEN: u16 = 7;

/// Bytes of an instruction packet with `params` parameter bytes.
pub fn instruction_packet_bytes(params: usize) -> usize {
    10 + params
}

/// Bytes of a status packet with `params` parameter bytes.
pub fn status_packet_bytes(params: usize) -> usize {
    11 + params
}

/// What the budget depends on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BudgetInput {
    pub servos: usize,
    pub baud_rate: u32,
    /// Return delay of every servo (us).
    pub return_delay_us: u32,
    /// USB-serial adapter latency added once per read transaction (ms).
    pub usb_latency_ms: f64,
    /// Bytes read from every servo each cycle (4: position; 10: current + velocity +
    /// position, addresses 126..=135).
    pub read_len: usize,
    /// Bytes written to every servo each cycle (4: goal position).
    pub write_len: usize,
    /// The hardware error register is read every this many cycles (0: never).
    pub hardware_error_period_cycles: u32,
}

/// The computed budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BusBudget {
    pub input: BudgetInput,
    pub sync_write_bytes: usize,
    pub sync_read_bytes: usize,
    pub reply_bytes_each: usize,
    pub bytes_per_cycle: usize,
    /// Wire time of the bytes of one cycle (s).
    pub wire_s: f64,
    /// Sum of the servos' return delays in one cycle (s).
    pub return_delay_s: f64,
    pub usb_latency_s: f64,
    /// Hardware error read, amortised per cycle (s).
    pub hardware_error_s: f64,
    /// Total bus time of one cycle (s).
    pub cycle_s: f64,
}

impl BusBudget {
    pub fn compute(input: BudgetInput) -> Self {
        let n = input.servos;
        let bit_s = 10.0 / f64::from(input.baud_rate.max(1));
        let sync_write_bytes = instruction_packet_bytes(4 + n * (1 + input.write_len));
        let sync_read_bytes = instruction_packet_bytes(4 + n);
        let reply_bytes_each = status_packet_bytes(input.read_len);
        let bytes_per_cycle = sync_write_bytes + sync_read_bytes + n * reply_bytes_each;
        let wire_s = bytes_per_cycle as f64 * bit_s;
        let return_delay_s = n as f64 * f64::from(input.return_delay_us) * 1e-6;
        let usb_latency_s = input.usb_latency_ms.max(0.0) * 1e-3;
        let hardware_error_s = if input.hardware_error_period_cycles == 0 {
            0.0
        } else {
            let bytes = sync_read_bytes + n * status_packet_bytes(usize::from(STATUS_READ_LEN));
            (bytes as f64 * bit_s + return_delay_s + usb_latency_s)
                / f64::from(input.hardware_error_period_cycles)
        };
        let cycle_s = wire_s + return_delay_s + usb_latency_s + hardware_error_s;
        Self {
            input,
            sync_write_bytes,
            sync_read_bytes,
            reply_bytes_each,
            bytes_per_cycle,
            wire_s,
            return_delay_s,
            usb_latency_s,
            hardware_error_s,
            cycle_s,
        }
    }

    /// Highest rate the bus can carry if it may be busy `headroom` (0..=1) of each period.
    pub fn max_rate_hz(&self, headroom: f64) -> f64 {
        headroom / self.cycle_s
    }

    /// Whether `rate_hz` fits with the given headroom.
    pub fn fits(&self, rate_hz: f64, headroom: f64) -> bool {
        rate_hz > 0.0 && rate_hz <= self.max_rate_hz(headroom)
    }
}

impl fmt::Display for BusBudget {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let i = &self.input;
        writeln!(
            f,
            "bus budget: {} servos at {} baud, return delay {} us, usb latency {} ms",
            i.servos, i.baud_rate, i.return_delay_us, i.usb_latency_ms
        )?;
        writeln!(
            f,
            "  sync write {} B + sync read {} B + {} x {} B replies = {} B -> {:.3} ms on the wire",
            self.sync_write_bytes,
            self.sync_read_bytes,
            i.servos,
            self.reply_bytes_each,
            self.bytes_per_cycle,
            self.wire_s * 1e3
        )?;
        writeln!(
            f,
            "  + return delays {:.3} ms + usb latency {:.3} ms + status read {:.3} ms (every {} cycles)",
            self.return_delay_s * 1e3,
            self.usb_latency_s * 1e3,
            self.hardware_error_s * 1e3,
            i.hardware_error_period_cycles
        )?;
        write!(
            f,
            "  = {:.3} ms per cycle: at most {:.1} Hz",
            self.cycle_s * 1e3,
            1.0 / self.cycle_s
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(baud: u32, rd: u32, usb: f64, read_len: usize) -> BudgetInput {
        BudgetInput {
            servos: 18,
            baud_rate: baud,
            return_delay_us: rd,
            usb_latency_ms: usb,
            read_len,
            write_len: 4,
            hardware_error_period_cycles: 0,
        }
    }

    /// Cycle rates of MORF-like buses (18 servos; 1-3 Mbps, return delay 0/500 us, USB latency
    /// 0/1 ms, 4- or 10-byte reads): an independent tabulation of the frame arithmetic in
    /// the module doc, to within 3 % (the table's values are rounded).
    #[test]
    fn reproduces_the_cycle_rate_table() {
        let hz = |i| 1.0 / BusBudget::compute(i).cycle_s;
        let b = BusBudget::compute(input(1_000_000, 0, 0.0, 4));
        assert_eq!(
            (b.sync_write_bytes, b.sync_read_bytes, b.reply_bytes_each),
            (104, 32, 15)
        );
        let cases = [
            (input(1_000_000, 0, 0.0, 4), 246.0),
            (input(3_000_000, 0, 0.0, 4), 739.0),
            (input(1_000_000, 0, 1.0, 4), 198.0),
            (input(3_000_000, 0, 1.0, 4), 425.0),
            (input(1_000_000, 0, 1.0, 10), 163.0),
            (input(3_000_000, 0, 1.0, 10), 369.0),
            (input(1_000_000, 500, 1.0, 4), 70.0),
            (input(3_000_000, 500, 1.0, 4), 90.0),
            (input(57_600, 500, 1.0, 4), 12.0),
        ];
        for (i, expected) in cases {
            let got = hz(i);
            assert!(
                (got - expected).abs() < (0.03 * expected).max(0.5),
                "{i:?}: {got:.1} Hz, the table says {expected}"
            );
        }
    }

    #[test]
    fn headroom_scales_the_max_rate() {
        let b = BusBudget::compute(input(1_000_000, 0, 1.0, 4));
        assert!(b.fits(150.0, 0.8));
        assert!(!b.fits(190.0, 0.8));
        assert!(!b.fits(0.0, 0.8));
    }
}

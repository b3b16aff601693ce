//! Dynamixel Protocol 2.0 framing, written from the ROBOTIS e-manual and independent of
//! any Dynamixel library (so that it can check one).
//!
//! Instruction packet: `FF FF FD 00 | ID | LEN_L LEN_H | INST | PARAM.. | CRC_L CRC_H`,
//! status packet: `FF FF FD 00 | ID | LEN_L LEN_H | 0x55 | ERR | PARAM.. | CRC_L CRC_H`.
//! LEN counts everything after itself (instruction, error, stuffed parameters, CRC).
//! Byte stuffing: inside the instruction/error/parameter field every `FF FF FD` is followed
//! by an extra `FD`; LEN and the CRC cover the stuffed bytes.

/// Packet header prefix.
pub const HEADER: [u8; 4] = [0xFF, 0xFF, 0xFD, 0x00];
/// Broadcast packet ID.
pub const BROADCAST_ID: u8 = 0xFE;

/// Instruction codes.
pub mod instruction {
    pub const PING: u8 = 0x01;
    pub const READ: u8 = 0x02;
    pub const WRITE: u8 = 0x03;
    pub const REG_WRITE: u8 = 0x04;
    pub const ACTION: u8 = 0x05;
    pub const FACTORY_RESET: u8 = 0x06;
    pub const REBOOT: u8 = 0x08;
    pub const CLEAR: u8 = 0x10;
    pub const STATUS: u8 = 0x55;
    pub const SYNC_READ: u8 = 0x82;
    pub const SYNC_WRITE: u8 = 0x83;
    pub const BULK_READ: u8 = 0x92;
    pub const BULK_WRITE: u8 = 0x93;
}

/// Error numbers of a status packet (lower 7 bits of the error byte).
pub mod status_error {
    pub const RESULT_FAIL: u8 = 0x01;
    pub const INSTRUCTION: u8 = 0x02;
    pub const CRC: u8 = 0x03;
    pub const DATA_RANGE: u8 = 0x04;
    pub const DATA_LENGTH: u8 = 0x05;
    pub const DATA_LIMIT: u8 = 0x06;
    pub const ACCESS: u8 = 0x07;
    /// Alert bit: the device has a hardware error (see register 70).
    pub const ALERT: u8 = 0x80;
}

/// CRC-16 of Protocol 2.0 (polynomial 0x8005, initial value 0, not reflected).
pub fn crc16(data: &[u8]) -> u16 {
    let mut crc: u16 = 0;
    for &byte in data {
        crc ^= u16::from(byte) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x8005
            } else {
                crc << 1
            };
        }
    }
    crc
}

/// Adds byte stuffing: after every `FF FF FD` an extra `FD`.
pub fn stuff(body: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(body.len() + body.len() / 3);
    for &b in body {
        out.push(b);
        let n = out.len();
        if n >= 3 && out[n - 3..] == [0xFF, 0xFF, 0xFD] {
            out.push(0xFD);
        }
    }
    out
}

/// Removes byte stuffing: every `FF FF FD FD` becomes `FF FF FD`.
pub fn unstuff(body: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(body.len());
    let mut i = 0;
    while i < body.len() {
        out.push(body[i]);
        let n = out.len();
        if n >= 3 && out[n - 3..] == [0xFF, 0xFF, 0xFD] && body.get(i + 1) == Some(&0xFD) {
            i += 1; // skip the stuffing byte
        }
        i += 1;
    }
    out
}

/// Builds a complete packet: header, `id`, length, stuffed `body` (instruction or
/// 0x55 + error, then parameters), CRC.
pub fn encode(id: u8, body: &[u8]) -> Vec<u8> {
    let stuffed = stuff(body);
    let len = (stuffed.len() + 2) as u16;
    let mut p = Vec::with_capacity(9 + stuffed.len());
    p.extend_from_slice(&HEADER);
    p.push(id);
    p.extend_from_slice(&len.to_le_bytes());
    p.extend_from_slice(&stuffed);
    let crc = crc16(&p);
    p.extend_from_slice(&crc.to_le_bytes());
    p
}

/// Builds an instruction packet.
pub fn encode_instruction(id: u8, instruction: u8, params: &[u8]) -> Vec<u8> {
    let mut body = Vec::with_capacity(params.len() + 1);
    body.push(instruction);
    body.extend_from_slice(params);
    encode(id, &body)
}

/// Builds a status packet.
pub fn encode_status(id: u8, error: u8, params: &[u8]) -> Vec<u8> {
    let mut body = Vec::with_capacity(params.len() + 2);
    body.push(instruction::STATUS);
    body.push(error);
    body.extend_from_slice(params);
    encode(id, &body)
}

/// A packet taken off the wire.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Packet {
    pub id: u8,
    /// Instruction code (0x55 for a status packet).
    pub instruction: u8,
    /// Parameters with byte stuffing removed (for a status packet: error byte first).
    pub params: Vec<u8>,
    /// Whether the CRC matched.
    pub crc_ok: bool,
    /// The bytes exactly as received (stuffed, with CRC).
    pub raw: Vec<u8>,
}

/// Incremental packet parser: push bytes in, take packets out. Garbage before a header is
/// skipped.
#[derive(Debug, Default)]
pub struct Parser {
    buf: Vec<u8>,
}

impl Parser {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// Bytes received but not yet part of a complete packet.
    pub fn pending(&self) -> usize {
        self.buf.len()
    }

    /// The next complete packet, if any.
    pub fn next_packet(&mut self) -> Option<Packet> {
        loop {
            let start = find_header(&self.buf);
            self.buf.drain(..start);
            if self.buf.len() < 7 {
                return None;
            }
            let len = usize::from(u16::from_le_bytes([self.buf[5], self.buf[6]]));
            if len < 3 {
                // Not a real packet: drop the header and resynchronise.
                self.buf.drain(..4);
                continue;
            }
            let total = 7 + len;
            if self.buf.len() < total {
                return None;
            }
            let raw: Vec<u8> = self.buf.drain(..total).collect();
            let crc = u16::from_le_bytes([raw[total - 2], raw[total - 1]]);
            let crc_ok = crc == crc16(&raw[..total - 2]);
            let body = unstuff(&raw[7..total - 2]);
            return Some(Packet {
                id: raw[4],
                instruction: body[0],
                params: body[1..].to_vec(),
                crc_ok,
                raw,
            });
        }
    }
}

/// Index of the first possible header start (a partial header at the end counts).
fn find_header(buf: &[u8]) -> usize {
    (0..buf.len())
        .find(|&i| {
            let n = HEADER.len().min(buf.len() - i);
            buf[i..i + n] == HEADER[..n]
        })
        .unwrap_or(buf.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_matches_the_e_manual_ping_example() {
        // e-manual, Protocol 2.0, ping example: FF FF FD 00 01 03 00 01 19 4E.
        let p = encode_instruction(1, instruction::PING, &[]);
        assert_eq!(
            p,
            [0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0x19, 0x4E]
        );
    }

    #[test]
    fn stuffing_round_trips_and_adds_fd_after_the_pattern() {
        let body = [0x03, 0x74, 0x00, 0xFF, 0xFF, 0xFD, 0x00];
        let s = stuff(&body);
        assert_eq!(s, [0x03, 0x74, 0x00, 0xFF, 0xFF, 0xFD, 0xFD, 0x00]);
        assert_eq!(unstuff(&s), body);
        // Two patterns back to back.
        let body2 = [0xFF, 0xFF, 0xFD, 0xFF, 0xFF, 0xFD];
        assert_eq!(unstuff(&stuff(&body2)), body2);
    }

    #[test]
    fn parser_skips_garbage_and_splits_packets() {
        let a = encode_status(3, 0, &[1, 2, 3]);
        let b = encode_instruction(4, instruction::READ, &[132, 0, 4, 0]);
        let mut bytes = vec![0x00, 0xFF, 0x12];
        bytes.extend_from_slice(&a);
        bytes.extend_from_slice(&b[..5]);
        let mut parser = Parser::new();
        parser.push(&bytes);
        let pa = parser.next_packet().expect("first packet");
        assert_eq!(
            (pa.id, pa.instruction, pa.params.as_slice()),
            (3, 0x55, &[0, 1, 2, 3][..])
        );
        assert!(pa.crc_ok);
        assert!(
            parser.next_packet().is_none(),
            "second packet is incomplete"
        );
        parser.push(&b[5..]);
        let pb = parser.next_packet().expect("second packet");
        assert_eq!(pb.params, [132, 0, 4, 0]);
    }

    #[test]
    fn parser_flags_a_bad_crc() {
        let mut a = encode_instruction(1, instruction::PING, &[]);
        let n = a.len();
        a[n - 1] ^= 0xFF;
        let mut parser = Parser::new();
        parser.push(&a);
        assert!(!parser.next_packet().expect("packet").crc_ok);
    }
}

//! The bridge's use of `dynamixel2` 0.9.1, in one place, working around its known defects
//! (each pinned by a test in `tests/library_pins.rs`):
//! - `sync_read`/`sync_read_u32` drop per-servo errors: only `sync_read_cb` is used; its
//!   callback runs once per requested ID, in order, so the k-th call is the k-th ID and
//!   every ID is accounted for; failed IDs are retried with individual READs.
//! - after a silent servo the later IDs of the same sync read fail with "invalid packet
//!   ID" (each read consumes the next reply): the individual retries recover them.
//! - default 128-byte buffers: the bus is opened with [`BUFFER_BYTES`]-byte buffers.
//! - multi-entry `bulk_read` sends a corrupt packet: never used.
//!
//! - its reads wait a flat 34 ms (+ wire time) for a reply, and a sync read reads the k-th
//!   reply as the k-th ID: a silent servo costs its timeouts and the later IDs' retries
//!   (issue 11: 75-160 ms cycles). The control cycle therefore uses [`sync_read_bounded`],
//!   [`read_bounded`] and [`ping_bounded`]: replies matched by packet ID, each waited for
//!   at most [`ReplyTiming::reply`]. Start-up, torque-off read-back and recovery keep the
//!   library's reads (their 34 ms are no cost there).
//!
//! `tests/library_pins.rs` pins each of these behaviours against the emulator.

use std::path::Path;
use std::time::{Duration, Instant};

use dynamixel2::instructions::{SyncWriteData, instruction_id, packet_id};
use dynamixel2::{InvalidMessage, ReadError, TransferError};
use serde::Serialize;

/// The bus type used by the bridge.
pub type DxlBus = dynamixel2::Bus<Vec<u8>, Vec<u8>>;

/// Read and write buffer size: a sync write of 18 servos x 8 bytes with stuffing, or a
/// whole burst of 18 x 21-byte replies, fit with room to spare.
pub const BUFFER_BYTES: usize = 1024;

/// Opens the serial port exactly as for `/dev/ttyUSB0` (raw, 8N1, `baud_rate`).
pub fn open(path: &Path, baud_rate: u32) -> std::io::Result<DxlBus> {
    dynamixel2::Bus::open_with_buffers(
        path,
        baud_rate,
        vec![0; BUFFER_BYTES],
        vec![0; BUFFER_BYTES],
    )
}

/// Why a servo's reply is missing or unusable.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[non_exhaustive]
pub enum CommError {
    /// No (complete) reply before the deadline.
    Timeout,
    /// The reply's CRC did not match.
    Crc,
    /// A reply from another servo arrived instead (after a silent servo in a sync read).
    WrongId { actual: u8 },
    /// The servo answered with an error number (lower 7 bits of the status error byte).
    Status { error: u8 },
    /// Anything else the library reported.
    Other(String),
}

impl std::fmt::Display for CommError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CommError::Timeout => write!(f, "timeout"),
            CommError::Crc => write!(f, "bad crc"),
            CommError::WrongId { actual } => write!(f, "reply from id {actual} instead"),
            CommError::Status { error } => write!(f, "status error 0x{error:02x}"),
            CommError::Other(m) => write!(f, "{m}"),
        }
    }
}

impl From<&ReadError> for CommError {
    fn from(e: &ReadError) -> Self {
        match e {
            ReadError::Io(io) if io.kind() == std::io::ErrorKind::TimedOut => CommError::Timeout,
            ReadError::InvalidMessage(InvalidMessage::InvalidChecksum(_)) => CommError::Crc,
            ReadError::InvalidMessage(InvalidMessage::InvalidPacketId(p)) => {
                CommError::WrongId { actual: p.actual }
            }
            ReadError::MotorError(m) => CommError::Status {
                error: m.error_number(),
            },
            other => CommError::Other(other.to_string()),
        }
    }
}

impl From<&TransferError> for CommError {
    fn from(e: &TransferError) -> Self {
        match e {
            TransferError::ReadError(r) => r.into(),
            TransferError::WriteError(w) => CommError::Other(w.to_string()),
        }
    }
}

/// A servo's answer to one read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ReadOutcome {
    /// `data` has exactly the requested length; `alert` is the status packet's alert bit
    /// (a hardware error is latched); `attempts` counts the sync read as 1.
    Ok {
        data: Vec<u8>,
        alert: bool,
        attempts: u32,
    },
    /// No usable reply after `attempts` tries; `error` is the last failure.
    Missing { error: CommError, attempts: u32 },
}

/// SYNC_READ of `len` bytes at `address` from every ID, then up to `retries` individual
/// READs for each ID that failed. The result has one entry per ID, in order. `Err` only
/// when the instruction could not be written (the port itself failed).
pub fn sync_read_accounted(
    bus: &mut DxlBus,
    ids: &[u8],
    address: u16,
    len: u16,
    retries: u32,
) -> Result<Vec<ReadOutcome>, dynamixel2::WriteError> {
    let mut out: Vec<Option<ReadOutcome>> = vec![None; ids.len()];
    if !ids.is_empty() {
        let mut k = 0usize;
        bus.sync_read_cb(ids, address, len, |r| {
            if let Some(slot) = out.get_mut(k) {
                *slot = Some(match r {
                    Ok(resp) if resp.data.len() == usize::from(len) => ReadOutcome::Ok {
                        data: resp.data.to_vec(),
                        alert: resp.alert,
                        attempts: 1,
                    },
                    Ok(resp) => ReadOutcome::Missing {
                        error: CommError::Other(format!(
                            "{} bytes instead of {len}",
                            resp.data.len()
                        )),
                        attempts: 1,
                    },
                    Err(e) => ReadOutcome::Missing {
                        error: (&e).into(),
                        attempts: 1,
                    },
                });
            }
            k += 1;
        })?;
    }
    let mut result = Vec::with_capacity(ids.len());
    for (slot, &id) in out.into_iter().zip(ids) {
        let mut outcome = slot.unwrap_or(ReadOutcome::Missing {
            error: CommError::Other("no callback for this id".into()),
            attempts: 1,
        });
        let mut attempts = 1;
        while let ReadOutcome::Missing { .. } = outcome {
            if attempts > retries {
                break;
            }
            attempts += 1;
            outcome = match bus.read(id, address, len) {
                Ok(resp) => ReadOutcome::Ok {
                    data: resp.data,
                    alert: resp.alert,
                    attempts,
                },
                Err(e) => ReadOutcome::Missing {
                    error: (&e).into(),
                    attempts,
                },
            };
        }
        result.push(outcome);
    }
    Ok(result)
}

/// How long the control cycle waits for one reply.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplyTiming {
    pub baud_rate: u32,
    /// The servos' return delay.
    pub return_delay: Duration,
    /// USB-serial adapter latency.
    pub usb_latency: Duration,
    /// Allowed beyond the expected arrival of a reply (scheduling, adapter jitter).
    pub slack: Duration,
}

/// Bytes of a status packet with `params` parameters (header, ID, length, instruction,
/// error, CRC; no stuffing).
const fn status_bytes(params: usize) -> usize {
    11 + params
}

impl ReplyTiming {
    /// Wire time of `bytes` bytes (8N1).
    pub fn transfer(&self, bytes: usize) -> Duration {
        Duration::from_secs_f64(bytes as f64 * 10.0 / f64::from(self.baud_rate.max(1)))
    }

    /// The longest wait for one reply of `params` parameters after the previous event on
    /// the bus (the instruction sent, or the previous reply received).
    pub fn reply(&self, params: u16) -> Duration {
        self.transfer(status_bytes(usize::from(params)))
            + self.return_delay
            + self.usb_latency
            + self.slack
    }

    /// The longest a [`ping_bounded`] takes: the instruction (10 bytes) and the reply.
    pub fn ping_wait(&self) -> Duration {
        self.transfer(10) + self.reply(3)
    }
}

fn read_error_is_timeout(e: &ReadError) -> bool {
    matches!(e, ReadError::Io(io) if io.kind() == std::io::ErrorKind::TimedOut)
}

/// SYNC_READ of `len` bytes at `address` from every ID, each reply waited for at most
/// `timing.reply(len)` after the previous one, replies matched by packet ID in any order:
/// a reply from an ID not asked for, or a second reply from one ID (a late reply to an
/// earlier instruction: the protocol has no sequence numbers), never stands for another
/// servo, so a late reply cannot make a healthy servo look silent. The read ends when every
/// ID has answered, or on the first reply timeout: a silent servo costs at most one reply
/// timeout per call, wherever it is in the list.
///
/// When some replies came but more than one ID is left unanswered (servos that wait for
/// the silent one before answering, or a hiccup of the adapter or of this process), up to
/// `followups` more SYNC_READs ask the unanswered IDs but the first (the presumably silent
/// one; it is not asked again in this call). Nothing at all answering is not followed up:
/// the caller decides (a bus or timing fault, see `Bridge::cycle`). Then up to `retries`
/// bounded individual READs for each ID whose reply was corrupt (CRC, status error,
/// length).
///
/// The result has one entry per ID, in order. `Err` only when the instruction could not be
/// written (the port itself failed).
pub fn sync_read_bounded(
    bus: &mut DxlBus,
    ids: &[u8],
    address: u16,
    len: u16,
    retries: u32,
    followups: u32,
    timing: &ReplyTiming,
) -> Result<Vec<ReadOutcome>, dynamixel2::WriteError> {
    let timeout = ReadOutcome::Missing {
        error: CommError::Timeout,
        attempts: 1,
    };
    let mut out: Vec<Option<ReadOutcome>> = vec![None; ids.len()];
    if !ids.is_empty() {
        let all: Vec<usize> = (0..ids.len()).collect();
        sync_read_segment(bus, ids, &all, address, len, timing, &mut out)?;
    }
    for _ in 0..followups {
        let unanswered: Vec<usize> = (0..ids.len()).filter(|&k| out[k].is_none()).collect();
        if unanswered.len() < 2 || unanswered.len() == ids.len() {
            break;
        }
        out[unanswered[0]] = Some(timeout.clone());
        sync_read_segment(bus, ids, &unanswered[1..], address, len, timing, &mut out)?;
    }
    let mut result = Vec::with_capacity(ids.len());
    for (slot, &id) in out.into_iter().zip(ids) {
        let mut outcome = slot.unwrap_or_else(|| timeout.clone());
        let mut attempts = 1;
        while let ReadOutcome::Missing { error, .. } = &outcome {
            if attempts > retries || *error == CommError::Timeout {
                break;
            }
            attempts += 1;
            outcome = match read_bounded(bus, id, address, len, timing) {
                Ok((data, alert)) => ReadOutcome::Ok {
                    data,
                    alert,
                    attempts,
                },
                Err(error) => ReadOutcome::Missing { error, attempts },
            };
        }
        result.push(outcome);
    }
    Ok(result)
}

/// One SYNC_READ of `ids[k]` for every `k` in `ask`, filling `out[k]` as replies come,
/// until every asked ID has a reply or a reply timeout passes.
fn sync_read_segment(
    bus: &mut DxlBus,
    ids: &[u8],
    ask: &[usize],
    address: u16,
    len: u16,
    timing: &ReplyTiming,
    out: &mut [Option<ReadOutcome>],
) -> Result<(), dynamixel2::WriteError> {
    bus.write_instruction(
        packet_id::BROADCAST,
        instruction_id::SYNC_READ,
        4 + ask.len(),
        |buffer| {
            buffer[0..2].copy_from_slice(&address.to_le_bytes());
            buffer[2..4].copy_from_slice(&len.to_le_bytes());
            for (b, &k) in buffer[4..].iter_mut().zip(ask) {
                *b = ids[k];
            }
        },
    )?;
    let per_reply = timing.reply(len);
    // The instruction itself: header 4, id 1, length 2, instruction 1, address 2, length 2,
    // the ids, crc 2.
    let mut deadline = Instant::now() + timing.transfer(14 + ask.len()) + per_reply;
    let mut pending: Vec<usize> = ask.to_vec();
    while !pending.is_empty() {
        match bus.read_status_response_deadline(deadline) {
            Ok(packet) => {
                let id = packet.packet_id();
                let params = packet.parameters();
                // A reply from an ID not asked for or already answered, or of another
                // length (a late reply to another read), is ignored.
                if params.len() == usize::from(len)
                    && let Some(p) = pending.iter().position(|&k| ids[k] == id)
                {
                    out[pending[p]] = Some(ReadOutcome::Ok {
                        data: params.to_vec(),
                        alert: packet.alert(),
                        attempts: 1,
                    });
                    pending.remove(p);
                }
            }
            Err(e) if read_error_is_timeout(&e) => break,
            Err(e) => {
                // A corrupt reply or a status error (the library does not say whose):
                // taken as the next expected ID's (replies come in order), which is then
                // retried individually.
                let k = pending.remove(0);
                out[k] = Some(ReadOutcome::Missing {
                    error: (&e).into(),
                    attempts: 1,
                });
            }
        }
        deadline = Instant::now() + per_reply;
    }
    Ok(())
}

/// One READ of `len` bytes at `address`, the reply waited for at most `timing.reply(len)`
/// after the instruction. Returns the data and the alert bit.
pub fn read_bounded(
    bus: &mut DxlBus,
    id: u8,
    address: u16,
    len: u16,
    timing: &ReplyTiming,
) -> Result<(Vec<u8>, bool), CommError> {
    bus.write_instruction(id, instruction_id::READ, 4, |buffer| {
        buffer[0..2].copy_from_slice(&address.to_le_bytes());
        buffer[2..4].copy_from_slice(&len.to_le_bytes());
    })
    .map_err(|e| CommError::Other(e.to_string()))?;
    let deadline = Instant::now() + timing.transfer(14) + timing.reply(len);
    reply_from(bus, id, len, deadline)
}

/// The first reply from `id` with `params` parameters before `deadline`; replies from
/// other IDs or of another length (late replies to earlier instructions) are skipped.
fn reply_from(
    bus: &mut DxlBus,
    id: u8,
    params: u16,
    deadline: Instant,
) -> Result<(Vec<u8>, bool), CommError> {
    let mut other = None;
    loop {
        match bus.read_status_response_deadline(deadline) {
            Ok(packet) => {
                if packet.packet_id() == id && packet.parameters().len() == usize::from(params) {
                    return Ok((packet.parameters().to_vec(), packet.alert()));
                }
                other = Some(packet.packet_id());
            }
            Err(e) if read_error_is_timeout(&e) => {
                return Err(match other {
                    Some(actual) if actual != id => CommError::WrongId { actual },
                    _ => CommError::Timeout,
                });
            }
            Err(e) => return Err(CommError::from(&e)),
        }
    }
}

/// One PING, the reply waited for at most [`ReplyTiming::ping_wait`] (the library's ping
/// waits 34 ms).
pub fn ping_bounded(bus: &mut DxlBus, id: u8, timing: &ReplyTiming) -> Result<(), CommError> {
    bus.write_instruction(id, instruction_id::PING, 0, |_| {})
        .map_err(|e| CommError::Other(e.to_string()))?;
    let deadline = Instant::now() + timing.ping_wait();
    reply_from(bus, id, 3, deadline).map(|_| ())
}

/// One SYNC_WRITE of a 4-byte value to every `(id, value)`.
pub fn sync_write_u32(
    bus: &mut DxlBus,
    address: u16,
    values: &[(u8, u32)],
) -> Result<(), dynamixel2::WriteError> {
    bus.sync_write_u32(
        address,
        values
            .iter()
            .map(|&(motor_id, data)| SyncWriteData { motor_id, data })
            .collect::<Vec<_>>(),
    )
}

/// One SYNC_WRITE of a 1-byte value to every ID.
pub fn sync_write_u8_all(
    bus: &mut DxlBus,
    address: u16,
    ids: &[u8],
    value: u8,
) -> Result<(), dynamixel2::WriteError> {
    bus.sync_write_u8(
        address,
        ids.iter()
            .map(|&motor_id| SyncWriteData {
                motor_id,
                data: value,
            })
            .collect::<Vec<_>>(),
    )
}

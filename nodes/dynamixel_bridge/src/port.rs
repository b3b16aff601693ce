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
//! `tests/library_pins.rs` pins each of these behaviours against the emulator.

use std::path::Path;

use dynamixel2::instructions::SyncWriteData;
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

#![doc = include_str!("../README.md")]

pub mod protocol;
pub mod servo;

use std::collections::BTreeMap;
use std::os::fd::{AsFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use nix::poll::{PollFd, PollFlags, PollTimeout, poll};
use nix::sys::termios::{SetArg, cfmakeraw, tcgetattr, tcsetattr};

use protocol::{BROADCAST_ID, Packet, Parser, encode_status, instruction, status_error};
pub use servo::{Servo, ServoSpec, hw_error, reg};

/// The one error type of the emulator.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EmulatorError {
    #[error("cannot create the pseudo-terminal: {0}")]
    Pty(#[source] nix::Error),
    #[error("cannot start the emulator thread: {0}")]
    Thread(#[source] std::io::Error),
    #[error("servo id {id} is used twice")]
    DuplicateId { id: u8 },
}

/// Simulated wire timing (half-duplex bus, 8N1 framing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WireTiming {
    pub baud_rate: u32,
    /// Added to the delivery of every reply (USB-serial adapter latency timer).
    pub usb_latency: Duration,
}

impl WireTiming {
    /// Time to send `bytes` bytes: 10 bits each (start, 8 data, stop).
    pub fn transfer_time(&self, bytes: usize) -> Duration {
        Duration::from_secs_f64(bytes as f64 * 10.0 / f64::from(self.baud_rate.max(1)))
    }
}

/// How long an injected fault lasts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FaultBudget {
    #[default]
    Off,
    /// For the next N packets the servo would answer.
    Next(u32),
    Always,
}

impl FaultBudget {
    /// Whether the fault applies now; consumes one unit of a `Next` budget.
    fn take(&mut self) -> bool {
        match self {
            FaultBudget::Off => false,
            FaultBudget::Always => true,
            FaultBudget::Next(n) => {
                *n -= 1;
                if *n == 0 {
                    *self = FaultBudget::Off;
                }
                true
            }
        }
    }
}

/// Injectable faults of one servo.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Faults {
    /// The servo neither executes nor answers (unplugged, dead).
    pub silent: FaultBudget,
    /// The servo executes but its reply has a corrupt CRC.
    pub bad_crc: FaultBudget,
}

/// Something the emulator saw or did, in order.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// A packet arrived (raw bytes kept in `packet.raw`).
    Received(Packet),
    /// A register write by WRITE, SYNC_WRITE or BULK_WRITE; `result` is the status error.
    Write {
        id: u8,
        address: u16,
        data: Vec<u8>,
        torque_was_on: bool,
        result: Result<(), u8>,
    },
    Ping {
        id: u8,
    },
    Read {
        id: u8,
        address: u16,
        len: u16,
    },
    Reboot {
        id: u8,
    },
}

/// What to emulate.
#[derive(Debug, Clone, Default)]
pub struct EmulatorConfig {
    pub servos: Vec<ServoSpec>,
    /// `None`: reply as fast as possible (tests). `Some`: delay replies like a real bus.
    pub wire: Option<WireTiming>,
}

impl EmulatorConfig {
    /// XM430-W350s with the given IDs, all at the centre position (2048).
    pub fn xm430_w350(ids: impl IntoIterator<Item = u8>) -> Self {
        Self::xm430_w350_at(ids.into_iter().map(|id| (id, 0.0)))
    }

    /// XM430-W350s with the given IDs, each shaft at an angle (rad from the centre position,
    /// direction 1, no offset: 2048 + angle / (2 pi / 4096) ticks), e.g. a robot resting in
    /// its standing pose at power-on.
    pub fn xm430_w350_at(servos: impl IntoIterator<Item = (u8, f64)>) -> Self {
        Self {
            servos: servos
                .into_iter()
                .map(|(id, rad)| {
                    let ticks = 2048.0 + rad * 4096.0 / std::f64::consts::TAU;
                    ServoSpec::xm430_w350(id, ticks.round().clamp(0.0, 4095.0) as i32)
                })
                .collect(),
            wire: None,
        }
    }
}

#[derive(Debug)]
struct BusState {
    servos: BTreeMap<u8, Servo>,
    faults: BTreeMap<u8, Faults>,
    /// Events with the time each happened.
    log: Vec<(Instant, Event)>,
}

/// A running emulated bus. Dropping it stops the thread and closes the pty.
#[derive(Debug)]
pub struct Emulator {
    path: PathBuf,
    state: Arc<Mutex<BusState>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    _slave: Arc<OwnedFd>,
}

impl Emulator {
    /// Opens a pty pair and starts serving the bus on its master side.
    pub fn spawn(config: EmulatorConfig) -> Result<Self, EmulatorError> {
        let mut servos = BTreeMap::new();
        for spec in config.servos {
            let id = spec.id;
            if servos.insert(id, Servo::new(spec)).is_some() {
                return Err(EmulatorError::DuplicateId { id });
            }
        }
        let pty = nix::pty::openpty(None, None).map_err(EmulatorError::Pty)?;
        // Raw mode on the slave so that nothing is echoed or translated before (or after)
        // the code under test configures the port.
        let mut t = tcgetattr(pty.slave.as_fd()).map_err(EmulatorError::Pty)?;
        cfmakeraw(&mut t);
        tcsetattr(pty.slave.as_fd(), SetArg::TCSANOW, &t).map_err(EmulatorError::Pty)?;
        let path = nix::unistd::ttyname(pty.slave.as_fd()).map_err(EmulatorError::Pty)?;
        let state = Arc::new(Mutex::new(BusState {
            servos,
            faults: BTreeMap::new(),
            log: Vec::new(),
        }));
        let stop = Arc::new(AtomicBool::new(false));
        let slave = Arc::new(pty.slave);
        let thread = {
            let state = Arc::clone(&state);
            let stop = Arc::clone(&stop);
            let master = pty.master;
            let wire = config.wire;
            std::thread::Builder::new()
                .name("servo-bus-emulator".into())
                .spawn(move || serve(master, state, stop, wire))
                .map_err(EmulatorError::Thread)?
        };
        Ok(Self {
            path,
            state,
            stop,
            thread: Some(thread),
            _slave: slave,
        })
    }

    /// The pty slave path to open as a serial port.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn lock(&self) -> MutexGuard<'_, BusState> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Runs `f` on servo `id` (motion brought up to date first).
    pub fn with_servo<R>(&self, id: u8, f: impl FnOnce(&mut Servo) -> R) -> Option<R> {
        let mut st = self.lock();
        let now = Instant::now();
        st.servos.get_mut(&id).map(|s| {
            s.update(now);
            f(s)
        })
    }

    /// A copy of servo `id`.
    pub fn servo(&self, id: u8) -> Option<Servo> {
        self.with_servo(id, |s| s.clone())
    }

    /// Replaces the injected faults of servo `id`.
    pub fn set_faults(&self, id: u8, faults: Faults) {
        self.lock().faults.insert(id, faults);
    }

    /// Makes servo `id` silent (or talkative again).
    pub fn set_silent(&self, id: u8, silent: FaultBudget) {
        self.lock().faults.entry(id).or_default().silent = silent;
    }

    /// Corrupts the CRC of servo `id`'s replies.
    pub fn set_bad_crc(&self, id: u8, bad_crc: FaultBudget) {
        self.lock().faults.entry(id).or_default().bad_crc = bad_crc;
    }

    /// Latches hardware error bits (e.g. [`hw_error::OVERLOAD`]) on servo `id`; a bit in its
    /// Shutdown mask turns torque off until a REBOOT.
    pub fn inject_hardware_error(&self, id: u8, bits: u8) {
        self.with_servo(id, |s| s.raise_hardware_error(bits));
    }

    /// The event log so far.
    pub fn log(&self) -> Vec<Event> {
        self.lock().log.iter().map(|(_, e)| e.clone()).collect()
    }

    /// The event log so far, each event with the time it happened (when the emulator
    /// handled it: a packet's events at the time the packet was executed).
    pub fn timed_log(&self) -> Vec<(Instant, Event)> {
        self.lock().log.clone()
    }

    /// Clears the event log.
    pub fn clear_log(&self) {
        self.lock().log.clear();
    }

    /// Raw bytes of every packet received so far, in order.
    pub fn received_packets(&self) -> Vec<Vec<u8>> {
        self.lock()
            .log
            .iter()
            .filter_map(|(_, e)| match e {
                Event::Received(p) => Some(p.raw.clone()),
                _ => None,
            })
            .collect()
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Sleeps until `deadline`: a coarse sleep while far away, then a busy wait, because a
/// sleep or a yield overshoots by more than one reply takes on the wire.
fn sleep_until(deadline: Instant) {
    loop {
        let now = Instant::now();
        if now >= deadline {
            return;
        }
        let left = deadline - now;
        if left > Duration::from_millis(2) {
            std::thread::sleep(left - Duration::from_millis(1));
        } else {
            // Busy wait: a yield on a loaded machine can lose the CPU for milliseconds.
            std::hint::spin_loop();
        }
    }
}

fn serve(
    master: OwnedFd,
    state: Arc<Mutex<BusState>>,
    stop: Arc<AtomicBool>,
    wire: Option<WireTiming>,
) {
    let mut parser = Parser::new();
    let mut buf = [0u8; 4096];
    let mut bus_free_at = Instant::now();
    while !stop.load(Ordering::SeqCst) {
        let mut fds = [PollFd::new(master.as_fd(), PollFlags::POLLIN)];
        match poll(&mut fds, PollTimeout::from(20u16)) {
            Ok(0) => continue,
            Ok(_) => {}
            Err(nix::errno::Errno::EINTR) => continue,
            Err(e) => {
                log::error!("emulator poll failed: {e}");
                return;
            }
        }
        let revents = fds[0].revents().unwrap_or(PollFlags::empty());
        if !revents.contains(PollFlags::POLLIN) {
            // POLLHUP while no process has the slave open: nothing to read, wait.
            std::thread::sleep(Duration::from_millis(5));
            continue;
        }
        let n = match nix::unistd::read(&master, &mut buf) {
            Ok(n) => n,
            Err(nix::errno::Errno::EINTR | nix::errno::Errno::EAGAIN) => continue,
            Err(nix::errno::Errno::EIO) => {
                std::thread::sleep(Duration::from_millis(5));
                continue;
            }
            Err(e) => {
                log::error!("emulator read failed: {e}");
                return;
            }
        };
        let arrived = Instant::now();
        parser.push(&buf[..n]);
        while let Some(packet) = parser.next_packet() {
            let packet_len = packet.raw.len();
            let replies = {
                let mut st = state.lock().unwrap_or_else(|e| e.into_inner());
                handle(&mut st, packet, Instant::now())
            };
            match wire {
                None => {
                    for r in &replies {
                        write_all(&master, &r.bytes);
                    }
                }
                Some(w) => {
                    let mut t = arrived.max(bus_free_at) + w.transfer_time(packet_len);
                    for r in &replies {
                        t += Duration::from_micros(u64::from(r.return_delay_us));
                        t += w.transfer_time(r.bytes.len());
                        sleep_until(t + w.usb_latency);
                        write_all(&master, &r.bytes);
                    }
                    bus_free_at = t;
                }
            }
        }
    }
}

fn write_all(fd: &OwnedFd, mut bytes: &[u8]) {
    while !bytes.is_empty() {
        match nix::unistd::write(fd, bytes) {
            Ok(n) => bytes = &bytes[n..],
            Err(nix::errno::Errno::EINTR | nix::errno::Errno::EAGAIN) => {
                std::thread::sleep(Duration::from_micros(100))
            }
            Err(e) => {
                log::error!("emulator write failed: {e}");
                return;
            }
        }
    }
}

/// Events kept in the log; beyond this the older half is dropped.
pub const LOG_CAPACITY: usize = 1_000_000;

struct Reply {
    bytes: Vec<u8>,
    return_delay_us: u32,
}

fn u16_at(p: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([p[i], p[i + 1]])
}

/// Executes one instruction packet; returns the status packets to send, in order.
fn handle(st: &mut BusState, packet: Packet, now: Instant) -> Vec<Reply> {
    if st.log.len() >= LOG_CAPACITY {
        // A long-running emulator (the binary) must not grow without bound.
        st.log.drain(..LOG_CAPACITY / 2);
    }
    st.log
        .push((Instant::now(), Event::Received(packet.clone())));
    let mut replies = Vec::new();
    if packet.instruction == instruction::STATUS {
        return replies;
    }
    let ids: Vec<u8> = st.servos.keys().copied().collect();
    for s in st.servos.values_mut() {
        s.update(now);
    }
    let p = &packet.params;
    if !packet.crc_ok {
        if packet.id != BROADCAST_ID {
            reply_to(st, packet.id, status_error::CRC, &[], false, &mut replies);
        }
        return replies;
    }
    match packet.instruction {
        instruction::PING => {
            for id in addressed(st, packet.id, ids) {
                let s = &st.servos[&id];
                let mut data = s.spec.model_number.to_le_bytes().to_vec();
                data.push(s.spec.firmware);
                st.log.push((Instant::now(), Event::Ping { id }));
                reply_to(st, id, 0, &data, true, &mut replies);
            }
        }
        instruction::READ if p.len() == 4 && packet.id != BROADCAST_ID => {
            let id = packet.id;
            read_one(st, id, u16_at(p, 0), u16_at(p, 2), &mut replies);
        }
        instruction::WRITE if p.len() >= 3 => {
            for id in addressed(st, packet.id, ids) {
                let result = write_one(st, id, u16_at(p, 0), &p[2..]);
                if packet.id != BROADCAST_ID && level(st, id) >= 2 {
                    reply_to(st, id, result.err().unwrap_or(0), &[], false, &mut replies);
                }
            }
        }
        instruction::REBOOT => {
            for id in addressed(st, packet.id, ids) {
                if packet.id != BROADCAST_ID && level(st, id) >= 2 {
                    reply_to(st, id, 0, &[], false, &mut replies);
                }
                st.log.push((Instant::now(), Event::Reboot { id }));
                if let Some(s) = st.servos.get_mut(&id) {
                    s.reset_ram();
                }
            }
        }
        instruction::SYNC_READ if packet.id == BROADCAST_ID && p.len() >= 4 => {
            let (addr, len) = (u16_at(p, 0), u16_at(p, 2));
            for &id in &p[4..] {
                read_one(st, id, addr, len, &mut replies);
            }
        }
        instruction::SYNC_WRITE if packet.id == BROADCAST_ID && p.len() >= 4 => {
            let (addr, len) = (u16_at(p, 0), usize::from(u16_at(p, 2)));
            if len > 0 {
                for chunk in p[4..].chunks_exact(len + 1) {
                    let id = chunk[0];
                    if st.servos.contains_key(&id) && !is_silent(st, id) {
                        let _ = write_one(st, id, addr, &chunk[1..]);
                    }
                }
            }
        }
        instruction::BULK_READ if packet.id == BROADCAST_ID => {
            for e in p.chunks_exact(5) {
                read_one(st, e[0], u16_at(e, 1), u16_at(e, 3), &mut replies);
            }
        }
        instruction::BULK_WRITE if packet.id == BROADCAST_ID => {
            let mut i = 0;
            while i + 5 <= p.len() {
                let (id, addr, len) = (p[i], u16_at(p, i + 1), usize::from(u16_at(p, i + 3)));
                let Some(data) = p.get(i + 5..i + 5 + len) else {
                    break;
                };
                if st.servos.contains_key(&id) && !is_silent(st, id) {
                    let _ = write_one(st, id, addr, data);
                }
                i += 5 + len;
            }
        }
        _ => {
            if packet.id != BROADCAST_ID && st.servos.contains_key(&packet.id) {
                let id = packet.id;
                if !is_silent(st, id) {
                    reply_to(st, id, status_error::INSTRUCTION, &[], false, &mut replies);
                }
            }
        }
    }
    replies
}

/// The servos that take a packet sent to `id` (every one on the bus, `all`, for a
/// broadcast): those present and not silenced for this packet (a silenced one uses up its
/// silence here).
fn addressed(st: &mut BusState, id: u8, all: Vec<u8>) -> Vec<u8> {
    let targets = if id == BROADCAST_ID { all } else { vec![id] };
    targets
        .into_iter()
        .filter(|&t| st.servos.contains_key(&t) && !is_silent(st, t))
        .collect()
}

fn is_silent(st: &mut BusState, id: u8) -> bool {
    st.faults.get_mut(&id).is_some_and(|f| f.silent.take())
}

fn level(st: &BusState, id: u8) -> u8 {
    st.servos.get(&id).map_or(0, |s| s.status_return_level())
}

fn read_one(st: &mut BusState, id: u8, addr: u16, len: u16, replies: &mut Vec<Reply>) {
    if !st.servos.contains_key(&id) || is_silent(st, id) || level(st, id) < 1 {
        return;
    }
    st.log.push((
        Instant::now(),
        Event::Read {
            id,
            address: addr,
            len,
        },
    ));
    let result = st.servos[&id].read(addr, len);
    match result {
        Ok(data) => reply_to(st, id, 0, &data, true, replies),
        Err(e) => reply_to(st, id, e, &[], true, replies),
    }
}

fn write_one(st: &mut BusState, id: u8, addr: u16, data: &[u8]) -> Result<(), u8> {
    let Some(s) = st.servos.get_mut(&id) else {
        return Err(status_error::RESULT_FAIL);
    };
    let torque_was_on = s.torque_enabled();
    let result = s.write(addr, data);
    st.log.push((
        Instant::now(),
        Event::Write {
            id,
            address: addr,
            data: data.to_vec(),
            torque_was_on,
            result,
        },
    ));
    result
}

/// Queues a status packet from `id` (unless its Status Return Level forbids it).
fn reply_to(
    st: &mut BusState,
    id: u8,
    error: u8,
    data: &[u8],
    is_read_or_ping: bool,
    replies: &mut Vec<Reply>,
) {
    let Some(s) = st.servos.get(&id) else {
        return;
    };
    if !is_read_or_ping && s.status_return_level() < 2 {
        return;
    }
    let error = error | s.alert_bits();
    let return_delay_us = s.return_delay_us();
    let mut bytes = encode_status(id, error, data);
    if st.faults.get_mut(&id).is_some_and(|f| f.bad_crc.take()) {
        let n = bytes.len();
        bytes[n - 1] ^= 0x5A;
    }
    replies.push(Reply {
        bytes,
        return_delay_us,
    });
}

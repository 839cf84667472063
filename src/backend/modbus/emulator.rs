//! The rig emulator: a Modbus TCP server that serves a channel map from a simulated rig (the
//! standalone plant, or the rapier twin through [`Emulator::start_with_plant`]), for
//! commissioning and for CI.
//!
//! Each plant step of T = the map's `period_s`:
//! 1. u_i = the valve register of cylinder i decoded to volts, or 0 V (safe) when the enable
//!    coil is off or no valve write came within `device_timeout_s` (the DAQ's own output
//!    watchdog);
//! 2. the plant integrates over T with u held — when free-running and a valve write arrived τ
//!    after the previous step, the old u is held over [0, τ) and the new one over [τ, T), as
//!    a DAC that updates on the write would;
//! 3. the sensors are sampled — y_i + noise (the scenario's sensor noise) — and encoded into the
//!    registers, which quantises them to the map's counts (16-bit for `u16`); pressures
//!    likewise; the scan counter advances.
//!
//! Clocking: **free-running** steps on the monotonic clock every T, like a real rig;
//! **lockstep** steps once per client cycle, when a read request covering cylinder 1's
//! position arrives (not before the first), so a run is reproducible sample for sample.
//!
//! Every reply is delayed by the configured latency; faults ([`super::fault`]) drop or delay
//! replies, freeze a sensor or disconnect. The server binds where it is told (loopback by
//! default on the command line).
//!
//! One writer at a time, as a DAQ gateway takes one: the first connection that sends a write
//! request (function 0x05, 0x06, 0x0F, 0x10, 0x16 or 0x17) becomes the writer and stays the
//! writer until its connection closes. While it is open, another connection's write requests
//! are refused with exception 0x06 (server device busy: the client may retry once the writer
//! has gone) and change nothing; its reads are served. One kind of write is never refused: a
//! request that only drives outputs to their safe state — whole valve registers written with
//! the counts of 0 V, the enable coil written off — because a device must never refuse a
//! stop, and because a client that lost its connection reconnects to disarm before the
//! emulator may have noticed the old connection close (a delayed reply holds it open). Such
//! a write does not make its connection the writer. Claims, releases and refusals are logged
//! (`log`: a connection's first refusal at WARN, the rest at TRACE) and show in
//! [`EmulatorSnapshot`].

use super::fault::{Fault, FaultKind};
use super::map::{ChannelMap, Register, Table};
use crate::backend::{Backend, PlantBackend, Readings};
use crate::scenario::Scenario;
use std::future::Future;
use std::net::SocketAddr;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};
use tokio_modbus::{ExceptionCode, Request, Response, SlaveRequest};

/// How the emulated plant keeps time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Clocking {
    /// One step every period on the monotonic clock.
    FreeRunning,
    /// One step per client cycle (see the module doc).
    Lockstep,
}

/// What the emulator serves and how.
#[derive(Debug, Clone)]
pub struct EmulatorConfig {
    /// The register map.
    pub map: ChannelMap,
    /// Plant, loads, initial position and sensor noise (its quantisation is replaced by the
    /// map's encoding).
    pub scenario: Scenario,
    /// Where to listen.
    pub listen: SocketAddr,
    /// Clocking.
    pub clocking: Clocking,
    /// Added to every reply [s].
    pub latency_s: f64,
    /// Faults to inject.
    pub faults: Vec<Fault>,
}

/// Why the emulator could not start.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EmulatorError {
    /// Binding or starting the server failed.
    #[error("rig emulator on {addr}: {source}")]
    Io {
        /// Address.
        addr: SocketAddr,
        /// Cause.
        source: std::io::Error,
    },
    /// The map and the scenario disagree.
    #[error("rig emulator: the map has {map} cylinders, the scenario {scenario}")]
    Cylinders {
        /// Map's.
        map: usize,
        /// Scenario's.
        scenario: usize,
    },
}

/// What an observer sees of the emulated rig.
#[derive(Debug, Clone, PartialEq)]
pub struct EmulatorSnapshot {
    /// Plant time [s].
    pub plant_time_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// The enable coil.
    pub enabled: bool,
    /// The valve registers decoded [V].
    pub valve_registers_v: Vec<f64>,
    /// What the valves actually receive after the enable and device watchdog [V].
    pub output_v: Vec<f64>,
    /// True rod positions [m].
    pub positions_m: Vec<f64>,
    /// Requests served.
    pub requests: u64,
    /// The listener was closed by a disconnect fault.
    pub disconnected: bool,
    /// The peer address of the connection that holds the writes (see the module doc).
    pub writer: Option<SocketAddr>,
    /// Write requests refused because another connection is the writer.
    pub refused_writes: u64,
}

/// One client connection.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Connection {
    /// Unique for the emulator's lifetime.
    id: u64,
    /// Its peer address.
    peer: SocketAddr,
}

struct Bank {
    input: Vec<u16>,
    holding: Vec<u16>,
    coils: Vec<bool>,
    discrete: Vec<bool>,
}

impl Bank {
    fn new() -> Self {
        Self {
            input: vec![0; 65_536],
            holding: vec![0; 65_536],
            coils: vec![false; 65_536],
            discrete: vec![false; 65_536],
        }
    }
    fn words_mut(&mut self, t: Table) -> &mut Vec<u16> {
        match t {
            Table::Holding => &mut self.holding,
            _ => &mut self.input,
        }
    }
}

struct State {
    map: ChannelMap,
    plant: Box<dyn Backend>,
    readings: Readings,
    bank: Bank,
    t_s: f64,
    steps: u64,
    heartbeat: u32,
    frozen: Vec<bool>,
    faults: Vec<Fault>,
    last_valve_write: Option<Instant>,
    output_v: Vec<f64>,
    previous_output_v: Vec<f64>,
    last_step: Instant,
    write_offset_s: Option<f64>,
    clocking: Clocking,
    first_read_seen: bool,
    requests: u64,
    disconnect: bool,
    disconnected: bool,
    writer: Option<Connection>,
    refused_writes: u64,
}

/// The requests that change the device's outputs.
fn is_write(req: &Request<'_>) -> bool {
    matches!(
        req,
        Request::WriteSingleCoil(..)
            | Request::WriteMultipleCoils(..)
            | Request::WriteSingleRegister(..)
            | Request::WriteMultipleRegisters(..)
            | Request::MaskWriteRegister(..)
            | Request::ReadWriteMultipleRegisters(..)
    )
}

impl State {
    fn put(&mut self, reg: Register, words: [u16; 2]) {
        let w = usize::from(reg.value_type.width());
        let a = usize::from(reg.address);
        self.bank.words_mut(reg.table)[a..a + w].copy_from_slice(&words[..w]);
    }

    fn valve_registers_v(&self) -> Vec<f64> {
        let order = self.map.word_order;
        self.map
            .valves
            .iter()
            .map(|v| {
                let a = usize::from(v.channel.register.address);
                v.channel.read_si(&self.bank.holding[a..], order)
            })
            .collect()
    }

    fn outputs_live(&self) -> bool {
        let enabled = self
            .map
            .enable
            .is_none_or(|b| self.bank.coils[usize::from(b.address)]);
        let fresh = self
            .last_valve_write
            .is_some_and(|t| t.elapsed().as_secs_f64() <= self.map.device_timeout_s);
        enabled && fresh && !self.disconnected
    }

    /// Sample the sensors into the registers.
    fn publish(&mut self) {
        let order = self.map.word_order;
        // The plant backend reads noise-free-quantisation positions and exact pressures.
        let _ = self.plant.read(self.t_s, &mut self.readings);
        for i in 0..self.map.cylinders() {
            if !self.frozen[i] {
                let ch = self.map.positions[i].channel.clone();
                let y = self.readings.positions_m[i];
                self.put(ch.register, ch.encode_si(y, order));
            }
            if let (Some(pair), Some(p)) =
                (self.map.pressures[i].clone(), self.readings.pressures[i])
            {
                self.put(pair.cap.register, pair.cap.encode_si(p.cap_pa, order));
                self.put(pair.rod.register, pair.rod.encode_si(p.rod_pa, order));
            }
        }
        if let Some(h) = self.map.heartbeat {
            self.put(h, h.encode(f64::from(self.heartbeat), order));
        }
    }

    /// One plant step (see the module doc).
    fn step(&mut self) {
        let live = self.outputs_live();
        let regs = self.valve_registers_v();
        for (o, (u, v)) in self
            .output_v
            .iter_mut()
            .zip(regs.iter().zip(&self.map.valves))
        {
            *o = if live && u.is_finite() {
                u.clamp(v.limits.min_v, v.limits.max_v)
            } else {
                0.0
            };
        }
        let t = self.map.period_s;
        match self.write_offset_s.take() {
            // The DAC changed part-way through the period: hold the old value until then.
            Some(tau) if tau > 0.0 && tau < t => {
                let _ = self.plant.write(&self.previous_output_v);
                let _ = self.plant.advance(self.t_s, tau);
                let _ = self.plant.write(&self.output_v);
                let _ = self.plant.advance(self.t_s + tau, t - tau);
            }
            _ => {
                let _ = self.plant.write(&self.output_v);
                let _ = self.plant.advance(self.t_s, t);
            }
        }
        self.previous_output_v.clone_from(&self.output_v);
        self.last_step = Instant::now();
        self.steps += 1;
        self.t_s = self.steps as f64 * t;
        self.heartbeat = self.heartbeat.wrapping_add(1);
        for f in &self.faults {
            match f.kind {
                FaultKind::Freeze { cylinder } if f.active(self.t_s) => {
                    if let Some(z) = self.frozen.get_mut(cylinder - 1) {
                        *z = true;
                    }
                }
                FaultKind::Disconnect if f.active(self.t_s) => self.disconnect = true,
                _ => {}
            }
        }
        self.publish();
    }

    fn reply_delay_s(&self) -> Option<f64> {
        let mut d = 0.0;
        for f in &self.faults {
            match f.kind {
                FaultKind::Drop { .. } if f.active(self.t_s) => return None,
                FaultKind::Delay { delay_s, .. } if f.active(self.t_s) => d += delay_s,
                _ => {}
            }
        }
        Some(d)
    }

    fn covers_first_position(&self, table: Table, addr: u16, cnt: u16) -> bool {
        let r = self.map.positions[0].channel.register;
        r.table == table
            && r.address >= addr
            && u32::from(r.address) < u32::from(addr) + u32::from(cnt)
    }

    /// True when `req` only drives outputs to their safe state: the enable coil off, or whole
    /// valve registers (starting at a valve's first register) set to the counts of 0 V.
    fn only_safe_outputs(&self, req: &Request<'_>) -> bool {
        let enable_off = |addr: u16, coils: &[bool]| {
            self.map
                .enable
                .is_some_and(|b| b.address == addr && coils.len() == 1 && !coils[0])
        };
        match req {
            Request::WriteSingleCoil(addr, on) => enable_off(*addr, &[*on]),
            Request::WriteMultipleCoils(addr, coils) => enable_off(*addr, coils),
            Request::WriteSingleRegister(addr, w) => self.writes_zero_volts(*addr, &[*w]),
            Request::WriteMultipleRegisters(addr, words) => self.writes_zero_volts(*addr, words),
            _ => false,
        }
    }

    fn writes_zero_volts(&self, addr: u16, words: &[u16]) -> bool {
        let order = self.map.word_order;
        let mut at = 0;
        while at < words.len() {
            let reg = usize::from(addr) + at;
            let Some(v) = self
                .map
                .valves
                .iter()
                .find(|v| usize::from(v.channel.register.address) == reg)
            else {
                return false;
            };
            let width = usize::from(v.channel.register.value_type.width());
            let zero = v.channel.encode_si(0.0, order);
            if words.get(at..at + width) != Some(&zero[..width]) {
                return false;
            }
            at += width;
        }
        !words.is_empty()
    }

    /// The one-writer rule (see the module doc): `Err` refuses `req` from `from`.
    fn admit(&mut self, req: &Request<'_>, from: &Service) -> Result<(), ExceptionCode> {
        if !is_write(req) {
            return Ok(());
        }
        let me = from.connection;
        match self.writer {
            None => {
                log::info!("rig emulator: {} is the writer", me.peer);
                self.writer = Some(me);
                Ok(())
            }
            Some(w) if w.id == me.id => Ok(()),
            Some(w) if self.only_safe_outputs(req) => {
                log::info!(
                    "rig emulator: safe-state write from {} accepted while {} is the writer",
                    me.peer,
                    w.peer
                );
                Ok(())
            }
            Some(w) => {
                self.refused_writes += 1;
                if from.refused.fetch_add(1, Ordering::Relaxed) == 0 {
                    log::warn!(
                        "rig emulator: write from {} refused (server device busy): {} is the \
                         writer",
                        me.peer,
                        w.peer
                    );
                } else {
                    log::trace!("rig emulator: write from {} refused", me.peer);
                }
                Err(ExceptionCode::ServerDeviceBusy)
            }
        }
    }

    fn handle(&mut self, req: Request<'static>, from: &Service) -> Result<Response, ExceptionCode> {
        self.requests += 1;
        self.admit(&req, from)?;
        let span = |addr: u16, cnt: u16| -> Result<std::ops::Range<usize>, ExceptionCode> {
            let end = usize::from(addr) + usize::from(cnt);
            if cnt == 0 || end > 65_536 {
                Err(ExceptionCode::IllegalDataAddress)
            } else {
                Ok(usize::from(addr)..end)
            }
        };
        match req {
            Request::ReadInputRegisters(addr, cnt) | Request::ReadHoldingRegisters(addr, cnt) => {
                let table = if matches!(req, Request::ReadInputRegisters(..)) {
                    Table::Input
                } else {
                    Table::Holding
                };
                if self.clocking == Clocking::Lockstep
                    && self.covers_first_position(table, addr, cnt)
                {
                    if self.first_read_seen {
                        self.step();
                    }
                    self.first_read_seen = true;
                }
                let r = span(addr, cnt)?;
                let words = self.bank.words_mut(table)[r].to_vec();
                Ok(if table == Table::Input {
                    Response::ReadInputRegisters(words)
                } else {
                    Response::ReadHoldingRegisters(words)
                })
            }
            Request::ReadCoils(addr, cnt) => {
                let r = span(addr, cnt)?;
                Ok(Response::ReadCoils(self.bank.coils[r].to_vec()))
            }
            Request::ReadDiscreteInputs(addr, cnt) => {
                let r = span(addr, cnt)?;
                Ok(Response::ReadDiscreteInputs(self.bank.discrete[r].to_vec()))
            }
            Request::WriteSingleCoil(addr, on) => {
                self.bank.coils[usize::from(addr)] = on;
                Ok(Response::WriteSingleCoil(addr, on))
            }
            Request::WriteSingleRegister(addr, w) => {
                self.write_words(addr, &[w]);
                Ok(Response::WriteSingleRegister(addr, w))
            }
            Request::WriteMultipleRegisters(addr, words) => {
                span(addr, words.len() as u16)?;
                self.write_words(addr, &words);
                Ok(Response::WriteMultipleRegisters(addr, words.len() as u16))
            }
            _ => Err(ExceptionCode::IllegalFunction),
        }
    }

    fn write_words(&mut self, addr: u16, words: &[u16]) {
        let a = usize::from(addr);
        self.bank.holding[a..a + words.len()].copy_from_slice(words);
        let touches_valve = self.map.valves.iter().any(|v| {
            let va = usize::from(v.channel.register.address);
            va >= a && va < a + words.len()
        });
        if touches_valve {
            let now = Instant::now();
            self.last_valve_write = Some(now);
            if self.clocking == Clocking::FreeRunning {
                self.write_offset_s = Some((now - self.last_step).as_secs_f64());
            }
        }
    }
}

struct Shared {
    state: Mutex<State>,
    stop: AtomicBool,
    connections: AtomicU64,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        // A panic while holding the lock cannot leave the registers half-written in a way
        // that matters for an emulator: keep serving.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

type Reply = Pin<Box<dyn Future<Output = Result<Option<Response>, ExceptionCode>> + Send>>;

/// One connection's server side; dropped when the connection closes.
struct Service {
    shared: Arc<Shared>,
    unit_id: u8,
    latency_s: f64,
    connection: Connection,
    /// Its writes refused so far.
    refused: AtomicU64,
}

impl Drop for Service {
    fn drop(&mut self) {
        let mut s = self.shared.lock();
        if s.writer.is_some_and(|w| w.id == self.connection.id) {
            s.writer = None;
            log::info!(
                "rig emulator: writer {} disconnected; the next to write becomes the writer",
                self.connection.peer
            );
        }
    }
}

impl tokio_modbus::server::Service for Service {
    type Request = SlaveRequest<'static>;
    type Response = Option<Response>;
    type Exception = ExceptionCode;
    type Future = Reply;

    fn call(&self, req: Self::Request) -> Self::Future {
        if req.slave != self.unit_id {
            return Box::pin(std::future::ready(Err(ExceptionCode::GatewayTargetDevice)));
        }
        let (delay, result) = {
            let mut s = self.shared.lock();
            match s.reply_delay_s() {
                None => {
                    s.requests += 1;
                    return Box::pin(std::future::ready(Ok(None)));
                }
                Some(d) => (d + self.latency_s, s.handle(req.request, self)),
            }
        };
        let result = result.map(Some);
        if delay > 0.0 {
            Box::pin(async move {
                tokio::time::sleep(Duration::from_secs_f64(delay)).await;
                result
            })
        } else {
            Box::pin(std::future::ready(result))
        }
    }
}

/// A running emulator; stops when dropped.
pub struct Emulator {
    addr: SocketAddr,
    shared: Arc<Shared>,
    threads: Vec<std::thread::JoinHandle<()>>,
}

impl std::fmt::Debug for Emulator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Emulator")
            .field("addr", &self.addr)
            .finish()
    }
}

impl Emulator {
    /// Bind and start serving (the server and, when free-running, the plant clock run on
    /// their own threads).
    pub fn start(cfg: EmulatorConfig) -> Result<Self, EmulatorError> {
        let mut scenario = cfg.scenario.clone();
        scenario.sensor.quantisation_m = 0.0;
        scenario.computation_delay_samples = 0;
        let plant = Box::new(PlantBackend::from_scenario(&scenario));
        Self::start_with_plant(cfg, plant)
    }

    /// As [`Emulator::start`], serving `plant` (any simulated backend, e.g. the rapier twin,
    /// [`crate::backend::TwinBackend`]) instead of the scenario's standalone plant. Its sensor
    /// should not quantise (the map's encoding does) and it should add no computation delay.
    pub fn start_with_plant(
        cfg: EmulatorConfig,
        plant: Box<dyn Backend>,
    ) -> Result<Self, EmulatorError> {
        let n = cfg.map.cylinders();
        if plant.cylinders() != n {
            return Err(EmulatorError::Cylinders {
                map: n,
                scenario: plant.cylinders(),
            });
        }
        if cfg.scenario.cylinders != n {
            return Err(EmulatorError::Cylinders {
                map: n,
                scenario: cfg.scenario.cylinders,
            });
        }
        let io = |source| EmulatorError::Io {
            addr: cfg.listen,
            source,
        };
        let listener = std::net::TcpListener::bind(cfg.listen).map_err(io)?;
        listener.set_nonblocking(true).map_err(io)?;
        let addr = listener.local_addr().map_err(io)?;
        let mut state = State {
            plant,
            readings: Readings::new(n),
            bank: Bank::new(),
            t_s: 0.0,
            steps: 0,
            heartbeat: 0,
            frozen: vec![false; n],
            faults: cfg.faults.clone(),
            last_valve_write: None,
            output_v: vec![0.0; n],
            previous_output_v: vec![0.0; n],
            last_step: Instant::now(),
            write_offset_s: None,
            clocking: cfg.clocking,
            first_read_seen: false,
            requests: 0,
            disconnect: false,
            disconnected: false,
            writer: None,
            refused_writes: 0,
            map: cfg.map.clone(),
        };
        state.publish();
        let shared = Arc::new(Shared {
            state: Mutex::new(state),
            stop: AtomicBool::new(false),
            connections: AtomicU64::new(0),
        });
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(io)?;
        let mut threads = Vec::new();
        let sh = shared.clone();
        let (unit_id, latency_s) = (cfg.map.unit_id, cfg.latency_s.max(0.0));
        threads.push(std::thread::spawn(move || {
            runtime.block_on(serve(listener, sh, unit_id, latency_s));
        }));
        if cfg.clocking == Clocking::FreeRunning {
            let sh = shared.clone();
            let period_s = cfg.map.period_s;
            threads.push(std::thread::spawn(move || free_run(&sh, period_s)));
        }
        Ok(Self {
            addr,
            shared,
            threads,
        })
    }

    /// The address it listens on (the real port when 0 was asked for).
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The emulated rig's state now.
    pub fn snapshot(&self) -> EmulatorSnapshot {
        let s = self.shared.lock();
        EmulatorSnapshot {
            plant_time_s: s.t_s,
            steps: s.steps,
            enabled: s
                .map
                .enable
                .is_none_or(|b| s.bank.coils[usize::from(b.address)]),
            valve_registers_v: s.valve_registers_v(),
            output_v: if s.outputs_live() {
                s.output_v.clone()
            } else {
                vec![0.0; s.output_v.len()]
            },
            positions_m: (0..s.plant.cylinders())
                .map(|i| s.plant.truth(i, s.t_s).map_or(f64::NAN, |t| t.position_m))
                .collect(),
            requests: s.requests,
            disconnected: s.disconnected,
            writer: s.writer.map(|w| w.peer),
            refused_writes: s.refused_writes,
        }
    }

    /// Press (true) or release the e-stop input.
    pub fn set_estop(&self, pressed: bool) {
        let mut s = self.shared.lock();
        if let Some(e) = s.map.estop {
            let v = if pressed {
                e.active_when
            } else {
                !e.active_when
            };
            let a = usize::from(e.bit.address);
            match e.bit.table {
                Table::Coil => s.bank.coils[a] = v,
                _ => s.bank.discrete[a] = v,
            }
        }
    }

    /// Stop serving and join the threads.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        self.shutdown();
    }
}

fn free_run(shared: &Shared, period_s: f64) {
    let start = Instant::now();
    let mut k: u64 = 0;
    while !shared.stop.load(Ordering::SeqCst) {
        k += 1;
        let deadline = Duration::from_secs_f64(k as f64 * period_s);
        if let Some(wait) = deadline.checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
        shared.lock().step();
    }
}

async fn serve(listener: std::net::TcpListener, shared: Arc<Shared>, unit_id: u8, latency_s: f64) {
    let Ok(listener) = tokio::net::TcpListener::from_std(listener) else {
        return;
    };
    let server = tokio_modbus::server::tcp::Server::new(listener);
    let sh = shared.clone();
    let new_service = move |peer: SocketAddr| {
        let id = sh.connections.fetch_add(1, Ordering::Relaxed);
        Ok(Some(Service {
            shared: sh.clone(),
            unit_id,
            latency_s,
            connection: Connection { id, peer },
            refused: AtomicU64::new(0),
        }))
    };
    let on_connected = |stream: tokio::net::TcpStream, addr| {
        let svc = new_service.clone();
        // Replies go out at once (no Nagle coalescing behind an unacknowledged segment).
        let _ = stream.set_nodelay(true);
        async move { tokio_modbus::server::tcp::accept_tcp_connection(stream, addr, svc) }
    };
    let sh = shared.clone();
    let abort = async move {
        loop {
            if sh.stop.load(Ordering::SeqCst) || sh.lock().disconnect {
                break;
            }
            tokio::time::sleep(Duration::from_millis(1)).await;
        }
    };
    let _ = server.serve_until(&on_connected, |_err| {}, abort).await;
    shared.lock().disconnected = true;
    // Keep the thread (and its runtime) until asked to stop, so a disconnect stays a
    // disconnect instead of a server restart.
    while !shared.stop.load(Ordering::SeqCst) {
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
}

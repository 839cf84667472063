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
//!
//! The register state and the plant step are in `state`, the one-writer rule in `writer`,
//! the Modbus TCP server and the plant clock in `server`; times in s, valve commands in V,
//! positions in m.

mod server;
mod state;
mod writer;

use super::fault::Fault;
use super::map::{ChannelMap, Table};
use crate::backend::{Backend, PlantBackend, Readings};
use crate::scenario::Scenario;
use server::{free_run, serve, Shared};
use state::{Bank, State};
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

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

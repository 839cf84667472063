//! A real DAQ (or the emulator) over Modbus TCP as a [`Backend`].
//!
//! Per cycle:
//! - **read**: one read request per word table that holds sensors (positions, pressures, scan
//!   counter; planned in [`ChannelMap::read_blocks`]) plus one bit read for the e-stop, each
//!   with the map's `read_timeout_s`; values are decoded and scaled to SI
//!   (see [`super::map`]).
//! - **write**: only while armed; the valve commands are encoded (quantised to counts) and
//!   written in one request when the valve registers are contiguous, else one per valve.
//! - **arm**: valves to 0 V, then the enable coil on. **disarm**: valves to 0 V, then the enable
//!   coil off; if the connection is broken it reconnects once and tries again. A backend that
//!   was never armed writes nothing, ever: its disarm is a no-op (a monitor must not stop a
//!   rig that another controller drives).
//! - **e-stop**: fail-safe. A reply that carries no bit counts as pressed, as does the active
//!   level; a failed read is a failed read (the loop trips on it).
//!
//! Timestamps are on the monotonic clock, seconds since the backend connected.

use super::map::{ChannelMap, Register, Table};
use crate::backend::{Backend, BackendError, Readings};
use crate::hydraulics::ChamberPressures;
use std::net::SocketAddr;
use std::time::{Duration, Instant};
use tokio_modbus::client::sync::{self, Reader, Writer};
use tokio_modbus::Slave;

/// The Modbus TCP client backend.
pub struct ModbusBackend {
    map: ChannelMap,
    addr: SocketAddr,
    ctx: Option<sync::Context>,
    armed: bool,
    /// Armed at least once: only then may disarm write the safe state.
    ever_armed: bool,
    applied_v: Vec<f64>,
    blocks: Vec<(super::map::ReadBlock, Vec<u16>)>,
    write_words: Vec<u16>,
    start: Instant,
}

impl std::fmt::Debug for ModbusBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModbusBackend")
            .field("map", &self.map.name)
            .field("addr", &self.addr)
            .field("connected", &self.ctx.is_some())
            .field("armed", &self.armed)
            .finish()
    }
}

fn map_err<T>(what: &str, timeout_s: f64, r: tokio_modbus::Result<T>) -> Result<T, BackendError> {
    match r {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(exception)) => Err(BackendError::Device {
            what: what.to_string(),
            message: format!("exception {exception}"),
        }),
        Err(tokio_modbus::Error::Transport(e)) if e.kind() == std::io::ErrorKind::TimedOut => {
            Err(BackendError::Timeout {
                what: what.to_string(),
                timeout_s,
            })
        }
        Err(e) => Err(BackendError::Transport {
            what: what.to_string(),
            message: e.to_string(),
        }),
    }
}

impl ModbusBackend {
    /// Connect to the device at `addr` described by `map` (timeout: the map's
    /// `read_timeout_s`, at least 0.5 s for the connection itself). Outputs stay disarmed.
    pub fn connect(map: ChannelMap, addr: SocketAddr) -> Result<Self, BackendError> {
        let n = map.cylinders();
        let blocks = map
            .read_blocks
            .iter()
            .map(|b| (*b, vec![0u16; usize::from(b.count)]))
            .collect();
        let mut me = Self {
            map,
            addr,
            ctx: None,
            armed: false,
            ever_armed: false,
            applied_v: vec![0.0; n],
            blocks,
            write_words: Vec::new(),
            start: Instant::now(),
        };
        me.reconnect()?;
        Ok(me)
    }

    /// The channel map.
    pub fn map(&self) -> &ChannelMap {
        &self.map
    }

    /// True while the outputs are enabled.
    pub fn is_armed(&self) -> bool {
        self.armed
    }

    fn reconnect(&mut self) -> Result<(), BackendError> {
        self.ctx = None;
        let timeout = Duration::from_secs_f64(self.map.read_timeout_s.max(0.5));
        let mut ctx = sync::tcp::connect_slave_with_timeout(
            self.addr,
            Slave(self.map.unit_id),
            Some(timeout),
        )
        .map_err(|e| BackendError::Transport {
            what: format!("connect to {}", self.addr),
            message: e.to_string(),
        })?;
        ctx.set_timeout(Duration::from_secs_f64(self.map.read_timeout_s));
        self.ctx = Some(ctx);
        Ok(())
    }

    fn ctx(&mut self, what: &str) -> Result<&mut sync::Context, BackendError> {
        self.ctx.as_mut().ok_or_else(|| BackendError::Transport {
            what: what.to_string(),
            message: "not connected".into(),
        })
    }

    fn write_valves(&mut self, commands_v: &[f64]) -> Result<(), BackendError> {
        let order = self.map.word_order;
        let timeout_s = self.map.read_timeout_s;
        let valves = self.map.valves.clone();
        let contiguous = valves.windows(2).all(|w| {
            let a = w[0].channel.register;
            u32::from(a.address) + u32::from(a.value_type.width())
                == u32::from(w[1].channel.register.address)
        });
        self.write_words.clear();
        for (v, &u) in valves.iter().zip(commands_v) {
            let words = v.channel.encode_si(u, order);
            let width = usize::from(v.channel.register.value_type.width());
            self.write_words.extend_from_slice(&words[..width]);
        }
        let words = std::mem::take(&mut self.write_words);
        let result = if contiguous {
            let start = valves[0].channel.register.address;
            let ctx = self.ctx("write valves")?;
            map_err(
                "write valves",
                timeout_s,
                ctx.write_multiple_registers(start, &words),
            )
        } else {
            let mut at = 0;
            let mut r = Ok(());
            for v in &valves {
                let reg = v.channel.register;
                let width = usize::from(reg.value_type.width());
                let ctx = self.ctx("write valve")?;
                r = map_err(
                    &format!("write {}", v.channel.name),
                    timeout_s,
                    ctx.write_multiple_registers(reg.address, &words[at..at + width]),
                );
                at += width;
                if r.is_err() {
                    break;
                }
            }
            r
        };
        self.write_words = words;
        result?;
        // What the DAC puts out: the command as the counts written represent it.
        for ((a, &u), v) in self.applied_v.iter_mut().zip(commands_v).zip(&valves) {
            *a = v.channel.read_si(&v.channel.encode_si(u, order), order);
        }
        Ok(())
    }

    fn write_enable(&mut self, on: bool) -> Result<(), BackendError> {
        let Some(bit) = self.map.enable else {
            return Ok(());
        };
        let timeout_s = self.map.read_timeout_s;
        let ctx = self.ctx("write enable coil")?;
        map_err(
            "write enable coil",
            timeout_s,
            ctx.write_single_coil(bit.address, on),
        )
    }

    /// Valves to 0 V, then the enable coil off — the second is tried even when the first
    /// failed (a late reply still means the device applied the write).
    fn safe_outputs(&mut self) -> Result<(), BackendError> {
        let zeros = vec![0.0; self.map.cylinders()];
        let valves = self.write_valves(&zeros);
        let enable = self.write_enable(false);
        valves.and(enable)
    }

    fn decode(&self, reg: &Register) -> f64 {
        for (b, words) in &self.blocks {
            if b.table == reg.table
                && reg.address >= b.start
                && reg.address + reg.value_type.width() <= b.start + b.count
            {
                let at = usize::from(reg.address - b.start);
                return reg.decode(&words[at..], self.map.word_order);
            }
        }
        f64::NAN
    }
}

impl Backend for ModbusBackend {
    fn describe(&self) -> String {
        format!(
            "modbus {} unit {} (map {})",
            self.addr, self.map.unit_id, self.map.name
        )
    }

    fn cylinders(&self) -> usize {
        self.map.cylinders()
    }

    fn arm(&mut self) -> Result<(), BackendError> {
        // From the first write on, disarm must write the safe state, even if arming fails.
        self.ever_armed = true;
        let zeros = vec![0.0; self.map.cylinders()];
        self.write_valves(&zeros)?;
        self.write_enable(true)?;
        self.armed = true;
        Ok(())
    }

    fn disarm(&mut self) -> Result<(), BackendError> {
        self.armed = false;
        if !self.ever_armed {
            return Ok(());
        }
        if self.safe_outputs().is_ok() {
            return Ok(());
        }
        // A timed-out request leaves its late reply in the stream; start afresh once.
        self.reconnect()?;
        self.safe_outputs()
    }

    fn read(&mut self, _t_s: f64, r: &mut Readings) -> Result<(), BackendError> {
        let timeout_s = self.map.read_timeout_s;
        r.t_s = self.start.elapsed().as_secs_f64();
        let mut blocks = std::mem::take(&mut self.blocks);
        let mut result = Ok(());
        for (b, words) in blocks.iter_mut() {
            let what = format!("read {:?} registers {}+{}", b.table, b.start, b.count);
            let got = match self.ctx(&what) {
                Ok(ctx) => match b.table {
                    Table::Holding => map_err(
                        &what,
                        timeout_s,
                        ctx.read_holding_registers(b.start, b.count),
                    ),
                    _ => map_err(&what, timeout_s, ctx.read_input_registers(b.start, b.count)),
                },
                Err(e) => Err(e),
            };
            match got {
                Ok(v) if v.len() == words.len() => words.copy_from_slice(&v),
                Ok(v) => {
                    result = Err(BackendError::Device {
                        what,
                        message: format!("{} registers instead of {}", v.len(), words.len()),
                    });
                    break;
                }
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        self.blocks = blocks;
        result?;
        for (i, p) in self.map.positions.iter().enumerate() {
            let raw = self.decode(&p.channel.register);
            r.positions_m[i] = p.channel.scaling.to_si(raw);
        }
        for (i, pair) in self.map.pressures.iter().enumerate() {
            r.pressures[i] = pair.as_ref().map(|pp| ChamberPressures {
                cap_pa: pp.cap.scaling.to_si(self.decode(&pp.cap.register)),
                rod_pa: pp.rod.scaling.to_si(self.decode(&pp.rod.register)),
            });
        }
        r.heartbeat = self.map.heartbeat.map(|h| self.decode(&h) as u32);
        if let Some(e) = self.map.estop {
            let what = "read e-stop";
            let ctx = self.ctx(what)?;
            let bits = match e.bit.table {
                Table::Coil => map_err(what, timeout_s, ctx.read_coils(e.bit.address, 1))?,
                _ => map_err(what, timeout_s, ctx.read_discrete_inputs(e.bit.address, 1))?,
            };
            // No bit in the reply: pressed (fail-safe).
            r.estop_active = bits.first().is_none_or(|&b| b == e.active_when);
        }
        Ok(())
    }

    fn write(&mut self, commands_v: &[f64]) -> Result<(), BackendError> {
        if !self.armed {
            return Err(BackendError::Usage("write while disarmed".into()));
        }
        if commands_v.len() != self.map.cylinders() {
            return Err(BackendError::Usage(format!(
                "{} commands for {} valves",
                commands_v.len(),
                self.map.cylinders()
            )));
        }
        self.write_valves(commands_v)
    }

    fn applied_v(&self, i: usize) -> f64 {
        self.applied_v.get(i).copied().unwrap_or(0.0)
    }
}

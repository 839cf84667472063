//! The emulated rig's register state: the four Modbus tables, the plant behind them, its step
//! of one map period [s] (valve registers decoded to V, sensors encoded from m and Pa), the
//! reply faults and the serving of read and write requests.

use super::server::Service;
use super::writer::Connection;
use super::Clocking;
use crate::backend::modbus::fault::{Fault, FaultKind};
use crate::backend::modbus::map::{ChannelMap, Register, Table};
use crate::backend::{Backend, Readings};
use std::time::Instant;
use tokio_modbus::{ExceptionCode, Request, Response};

/// The four Modbus tables, every address present.
pub(super) struct Bank {
    pub(super) input: Vec<u16>,
    pub(super) holding: Vec<u16>,
    pub(super) coils: Vec<bool>,
    pub(super) discrete: Vec<bool>,
}

impl Bank {
    pub(super) fn new() -> Self {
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

/// The emulated rig: its map, its plant, its registers and what the server has seen.
pub(super) struct State {
    pub(super) map: ChannelMap,
    pub(super) plant: Box<dyn Backend>,
    pub(super) readings: Readings,
    pub(super) bank: Bank,
    pub(super) t_s: f64,
    pub(super) steps: u64,
    pub(super) heartbeat: u32,
    pub(super) frozen: Vec<bool>,
    pub(super) faults: Vec<Fault>,
    pub(super) last_valve_write: Option<Instant>,
    pub(super) output_v: Vec<f64>,
    pub(super) previous_output_v: Vec<f64>,
    pub(super) last_step: Instant,
    pub(super) write_offset_s: Option<f64>,
    pub(super) clocking: Clocking,
    pub(super) first_read_seen: bool,
    pub(super) requests: u64,
    pub(super) disconnect: bool,
    pub(super) disconnected: bool,
    pub(super) writer: Option<Connection>,
    pub(super) refused_writes: u64,
}

impl State {
    fn put(&mut self, reg: Register, words: [u16; 2]) {
        let w = usize::from(reg.value_type.width());
        let a = usize::from(reg.address);
        self.bank.words_mut(reg.table)[a..a + w].copy_from_slice(&words[..w]);
    }

    pub(super) fn valve_registers_v(&self) -> Vec<f64> {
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

    pub(super) fn outputs_live(&self) -> bool {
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
    pub(super) fn publish(&mut self) {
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
    pub(super) fn step(&mut self) {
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

    pub(super) fn reply_delay_s(&self) -> Option<f64> {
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

    /// Serve one request (after the one-writer rule); lockstep steps the plant on a read of
    /// cylinder 1's position.
    pub(super) fn handle(
        &mut self,
        req: Request<'static>,
        from: &Service,
    ) -> Result<Response, ExceptionCode> {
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

//! The one-writer rule (see the module doc of [`super`]): which requests write, which only
//! drive the outputs safe (0 V, enable off), and the admission of a connection's writes.

use super::server::Service;
use super::state::State;
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use tokio_modbus::{ExceptionCode, Request};

/// One client connection.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Connection {
    /// Unique for the emulator's lifetime.
    pub(super) id: u64,
    /// Its peer address.
    pub(super) peer: SocketAddr,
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
    pub(super) fn admit(&mut self, req: &Request<'_>, from: &Service) -> Result<(), ExceptionCode> {
        if !is_write(req) {
            return Ok(());
        }
        let me = from.connection;
        match self.writer {
            None => {
                tracing::info!("rig emulator: {} is the writer", me.peer);
                self.writer = Some(me);
                Ok(())
            }
            Some(w) if w.id == me.id => Ok(()),
            Some(w) if self.only_safe_outputs(req) => {
                tracing::info!(
                    "rig emulator: safe-state write from {} accepted while {} is the writer",
                    me.peer,
                    w.peer
                );
                Ok(())
            }
            Some(w) => {
                self.refused_writes += 1;
                if from.refused.fetch_add(1, Ordering::Relaxed) == 0 {
                    tracing::warn!(
                        "rig emulator: write from {} refused (server device busy): {} is the \
                         writer",
                        me.peer,
                        w.peer
                    );
                } else {
                    tracing::trace!("rig emulator: write from {} refused", me.peer);
                }
                Err(ExceptionCode::ServerDeviceBusy)
            }
        }
    }
}

//! The DAQ's conversions as a decorator around any backend: every position and pressure read
//! and every valve command written goes through the channel map's encoding and back, so a
//! simulated backend sees exactly the 16-bit counts a Modbus DAQ with that map would give
//! (x_out = decode(encode(x)), see [`super::map`]). The in-process run that a rig run should
//! reproduce is the standalone plant behind this decorator.

use super::map::ChannelMap;
use crate::backend::{Backend, BackendError, PlantTruth, Readings};

/// Quantises readings and commands to the map's registers.
#[derive(Debug)]
pub struct DaqModel<B> {
    inner: B,
    map: ChannelMap,
    scratch_v: Vec<f64>,
}

impl<B: Backend> DaqModel<B> {
    /// Put `map`'s conversions around `inner`.
    pub fn new(inner: B, map: ChannelMap) -> Self {
        let n = map.cylinders();
        Self {
            inner,
            map,
            scratch_v: vec![0.0; n],
        }
    }
}

impl<B: Backend> Backend for DaqModel<B> {
    fn describe(&self) -> String {
        format!(
            "{} (through the {} map's conversions)",
            self.inner.describe(),
            self.map.name
        )
    }
    fn cylinders(&self) -> usize {
        self.inner.cylinders()
    }
    fn arm(&mut self) -> Result<(), BackendError> {
        self.inner.arm()
    }
    fn disarm(&mut self) -> Result<(), BackendError> {
        self.inner.disarm()
    }
    fn read(&mut self, t_s: f64, r: &mut Readings) -> Result<(), BackendError> {
        self.inner.read(t_s, r)?;
        let order = self.map.word_order;
        for (i, p) in self.map.positions.iter().enumerate() {
            let ch = &p.channel;
            r.positions_m[i] = ch.read_si(&ch.encode_si(r.positions_m[i], order), order);
        }
        for (i, pair) in self.map.pressures.iter().enumerate() {
            r.pressures[i] = match (pair, r.pressures[i]) {
                (Some(pp), Some(mut p)) => {
                    p.cap_pa = pp.cap.read_si(&pp.cap.encode_si(p.cap_pa, order), order);
                    p.rod_pa = pp.rod.read_si(&pp.rod.encode_si(p.rod_pa, order), order);
                    Some(p)
                }
                _ => None,
            };
        }
        Ok(())
    }
    fn write(&mut self, commands_v: &[f64]) -> Result<(), BackendError> {
        let order = self.map.word_order;
        for ((s, &u), v) in self
            .scratch_v
            .iter_mut()
            .zip(commands_v)
            .zip(&self.map.valves)
        {
            let ch = &v.channel;
            *s = ch.read_si(&ch.encode_si(u, order), order);
        }
        self.inner.write(&self.scratch_v)
    }
    fn applied_v(&self, i: usize) -> f64 {
        self.inner.applied_v(i)
    }
    fn accepted_v(&self, i: usize) -> f64 {
        self.inner.accepted_v(i)
    }
    fn truth(&self, i: usize, t_s: f64) -> Option<PlantTruth> {
        self.inner.truth(i, t_s)
    }
    fn advance(&mut self, t_s: f64, period_s: f64) -> Result<(), BackendError> {
        self.inner.advance(t_s, period_s)
    }
}

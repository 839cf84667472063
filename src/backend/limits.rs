//! Command limits as a decorator around any backend: saturation and slew-rate limiting of the
//! valve commands, applied on their way to the hardware.
//!
//! For cylinder i with limits [u_min,i, u_max,i] [V] and slew rate r_i [V/s] at period T [s]:
//!
//!   u_out,i(k) = clamp( clamp(u_i(k), u_out,i(k−1) − r_i·T, u_out,i(k−1) + r_i·T), u_min,i, u_max,i )
//!
//! with u_out,i(−1) = 0 (the safe value). A non-finite command is replaced by 0 V. `disarm`
//! resets u_out to 0 V without slewing: stopping the valve always wins over smoothness.

use super::{Backend, BackendError, PlantTruth, Readings};

/// One channel's limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelLimits {
    /// Lowest command [V].
    pub min_v: f64,
    /// Highest command [V].
    pub max_v: f64,
    /// Largest change per second [V/s] (∞ = no slew limit).
    pub slew_v_per_s: f64,
}

/// Wraps a backend and limits every command written through it.
#[derive(Debug)]
pub struct CommandLimiter<B> {
    inner: B,
    limits: Vec<ChannelLimits>,
    period_s: f64,
    last_v: Vec<f64>,
    scratch_v: Vec<f64>,
}

impl<B: Backend> CommandLimiter<B> {
    /// Limit `inner`'s commands with one `limits` entry per cylinder at loop period `period_s`.
    pub fn new(inner: B, limits: Vec<ChannelLimits>, period_s: f64) -> Self {
        let n = limits.len();
        Self {
            inner,
            limits,
            period_s,
            last_v: vec![0.0; n],
            scratch_v: vec![0.0; n],
        }
    }

    /// The wrapped backend.
    pub fn inner(&self) -> &B {
        &self.inner
    }

    /// The limited command for channel `i` given the request `u_v`.
    pub fn limit(&self, i: usize, u_v: f64) -> f64 {
        let l = self.limits[i];
        let u = if u_v.is_finite() { u_v } else { 0.0 };
        let step = l.slew_v_per_s * self.period_s;
        let last = self.last_v[i];
        u.clamp(last - step, last + step).clamp(l.min_v, l.max_v)
    }
}

impl<B: Backend> Backend for CommandLimiter<B> {
    fn describe(&self) -> String {
        format!("{} (command limits)", self.inner.describe())
    }
    fn cylinders(&self) -> usize {
        self.inner.cylinders()
    }
    fn arm(&mut self) -> Result<(), BackendError> {
        self.inner.arm()
    }
    fn disarm(&mut self) -> Result<(), BackendError> {
        self.last_v.iter_mut().for_each(|u| *u = 0.0);
        self.inner.disarm()
    }
    fn read(&mut self, t_s: f64, readings: &mut Readings) -> Result<(), BackendError> {
        self.inner.read(t_s, readings)
    }
    fn write(&mut self, commands_v: &[f64]) -> Result<(), BackendError> {
        if commands_v.len() != self.limits.len() {
            return Err(BackendError::Usage(format!(
                "{} commands for {} limited channels",
                commands_v.len(),
                self.limits.len()
            )));
        }
        for (i, &u) in commands_v.iter().enumerate() {
            self.scratch_v[i] = self.limit(i, u);
        }
        self.inner.write(&self.scratch_v)?;
        self.last_v.copy_from_slice(&self.scratch_v);
        Ok(())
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

//! Backends: what the run loop drives. A backend reads the rod positions (and the chamber
//! pressures where sensors are fitted) with a timestamp, takes one valve command per cylinder,
//! and can be armed and disarmed. The standalone hydraulic plant ([`plant::PlantBackend`]), a
//! real DAQ over Modbus TCP ([`modbus::ModbusBackend`]) and the rapier twin
//! ([`twin::TwinBackend`]) implement the same trait, so the run loop ([`crate::sim::run_loop`]) and the controllers never know
//! which one they drive.
//!
//! In the loop a backend serves the **measure** phase ([`Backend::read`]), the **actuate**
//! phase ([`Backend::write`]) and the **integrate** phase ([`Backend::advance`], a no-op on
//! hardware, where time passes by itself). Limits are decorators around any backend
//! ([`limits::CommandLimiter`]); the safety checks live in [`watchdog::Watchdog`].

pub mod clock;
pub mod delay;
pub mod limits;
pub mod modbus;
pub mod plant;
pub mod twin;
pub mod watchdog;

pub use clock::{LoopTiming, Pacer, RealTimeClock, SimulatedClock, Wake};
pub use limits::CommandLimiter;
pub use plant::PlantBackend;
pub use twin::TwinBackend;
pub use watchdog::{TripReason, Watchdog, WatchdogConfig};

use crate::hydraulics::ChamberPressures;

/// Why a backend could not read, write, arm or disarm.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BackendError {
    /// No answer within the read/write timeout.
    #[error("{what}: no reply within {timeout_s} s")]
    Timeout {
        /// The request.
        what: String,
        /// The timeout [s].
        timeout_s: f64,
    },
    /// The connection failed or was closed.
    #[error("{what}: {message}")]
    Transport {
        /// The request.
        what: String,
        /// The cause.
        message: String,
    },
    /// The device answered with a Modbus exception or a malformed reply.
    #[error("{what}: device answered {message}")]
    Device {
        /// The request.
        what: String,
        /// The exception or the mismatch.
        message: String,
    },
    /// A call that does not fit the backend (wrong number of commands, …).
    #[error("{0}")]
    Usage(String),
}

/// One cylinder's true state, known only to simulated backends (recorded beside the
/// measurements; hardware returns `None`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantTruth {
    /// Rod position y [m].
    pub position_m: f64,
    /// Rod velocity ẏ [m/s].
    pub velocity_m_s: f64,
    /// Rod acceleration ÿ [m/s²].
    pub accel_m_s2: f64,
    /// Chamber pressures [Pa].
    pub pressures: ChamberPressures,
    /// Rod jerk d³y/dt³ under the applied command [m/s³] (NaN where the backend does not know
    /// it). The lumped disturbance D of eq 5 is formed from it and a model where the metrics
    /// are computed ([`crate::sim::Recording::form_true_disturbance`]).
    pub jerk_m_s3: f64,
}

impl PlantTruth {
    /// The part of the truth a controller may be given ([`crate::control::TrueState`]).
    pub fn state(&self) -> crate::control::TrueState {
        crate::control::TrueState {
            position_m: self.position_m,
            velocity_m_s: self.velocity_m_s,
            accel_m_s2: self.accel_m_s2,
            pressures: self.pressures,
        }
    }
}

/// What one read returns. Buffers are reused from sample to sample.
#[derive(Debug, Clone, Default)]
pub struct Readings {
    /// When the values were sampled, on the backend's clock [s] (simulated time for a
    /// simulated backend, monotonic time since the loop started for hardware).
    pub t_s: f64,
    /// Measured rod position of each cylinder [m].
    pub positions_m: Vec<f64>,
    /// Measured chamber pressures of each cylinder [Pa]; `None` where no sensors are fitted.
    pub pressures: Vec<Option<ChamberPressures>>,
    /// A counter the device advances once per sample (a DAQ's scan counter), where it has one:
    /// unchanged across reads means the values are stale.
    pub heartbeat: Option<u32>,
    /// The device's emergency-stop input is active.
    pub estop_active: bool,
}

impl Readings {
    /// Empty readings for `cylinders` cylinders.
    pub fn new(cylinders: usize) -> Self {
        Self {
            t_s: 0.0,
            positions_m: vec![0.0; cylinders],
            pressures: vec![None; cylinders],
            heartbeat: None,
            estop_active: false,
        }
    }
}

/// The one interface every rig — simulated or real — implements.
///
/// Contract: `read` fills every cylinder's position (NaN is allowed and is caught by the
/// watchdog); `write` takes exactly one command per cylinder [V] and returns only once the
/// device has accepted it; `disarm` drives every valve to its safe value before it drops the
/// enable output, and must be callable at any time, repeatedly, even after errors.
pub trait Backend: Send {
    /// A short description for logs ("standalone plant", "modbus 127.0.0.1:5020 unit 1").
    fn describe(&self) -> String;
    /// Number of cylinders.
    fn cylinders(&self) -> usize;
    /// Enable the valve outputs (enable coil on). Before this, `write` must not be called.
    fn arm(&mut self) -> Result<(), BackendError>;
    /// Drive every valve to its safe value, then disable the outputs.
    fn disarm(&mut self) -> Result<(), BackendError>;
    /// **measure**: sample the sensors at loop time `t_s` [s] into `readings`.
    fn read(&mut self, t_s: f64, readings: &mut Readings) -> Result<(), BackendError>;
    /// **actuate**: send one valve command per cylinder [V].
    fn write(&mut self, commands_v: &[f64]) -> Result<(), BackendError>;
    /// The command that reaches cylinder `i`'s valve over the coming period [V] (after any
    /// simulated computation delay); for hardware, the last value written.
    fn applied_v(&self, i: usize) -> f64;
    /// The command that cylinder `i`'s last write became as the device took it: after any
    /// limiter and the output's quantisation, before any simulated transport delay [V]. The
    /// loop hands it back to the controllers ([`crate::control::Controller::observe_applied`]).
    fn accepted_v(&self, i: usize) -> f64 {
        self.applied_v(i)
    }
    /// What the backend itself asks of its cylinders, where it decides that (the face: its
    /// sequencer's references, the legs' open-loop valves, the start of each move); `None`:
    /// the loop's own reference for every cylinder.
    fn demands(&self) -> Option<&dyn crate::control::Demands> {
        None
    }
    /// The true state of cylinder `i` at loop time `t_s`, where the backend knows it.
    fn truth(&self, _i: usize, _t_s: f64) -> Option<PlantTruth> {
        None
    }
    /// **integrate**: let `period_s` pass from `t_s`. A simulated backend integrates its
    /// plant; hardware does nothing (the pacer waits).
    fn advance(&mut self, _t_s: f64, _period_s: f64) -> Result<(), BackendError> {
        Ok(())
    }
}

impl<B: Backend + ?Sized> Backend for Box<B> {
    fn describe(&self) -> String {
        (**self).describe()
    }
    fn cylinders(&self) -> usize {
        (**self).cylinders()
    }
    fn arm(&mut self) -> Result<(), BackendError> {
        (**self).arm()
    }
    fn disarm(&mut self) -> Result<(), BackendError> {
        (**self).disarm()
    }
    fn read(&mut self, t_s: f64, readings: &mut Readings) -> Result<(), BackendError> {
        (**self).read(t_s, readings)
    }
    fn write(&mut self, commands_v: &[f64]) -> Result<(), BackendError> {
        (**self).write(commands_v)
    }
    fn applied_v(&self, i: usize) -> f64 {
        (**self).applied_v(i)
    }
    fn accepted_v(&self, i: usize) -> f64 {
        (**self).accepted_v(i)
    }
    fn demands(&self) -> Option<&dyn crate::control::Demands> {
        (**self).demands()
    }
    fn truth(&self, i: usize, t_s: f64) -> Option<PlantTruth> {
        (**self).truth(i, t_s)
    }
    fn advance(&mut self, t_s: f64, period_s: f64) -> Result<(), BackendError> {
        (**self).advance(t_s, period_s)
    }
}

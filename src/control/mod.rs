//! Controllers: measurement in, command out. A controller never sees the plant's state; it gets
//! the measured rod position (and the chamber pressures where sensors are fitted), the
//! reference and its neighbours' tracking-error estimates, and returns a valve command. This is
//! the "control" phase of the loop (measure → **control** → actuate → integrate → record).
//!
//! The one exception is the [`ideal::IdealController`], a measuring stick and not a controller
//! to ship: it asks for the simulated plant's true state ([`Controller::needs_true_state`]),
//! which only a simulated backend can give.

pub mod differentiator;
pub mod group;
pub mod ideal;
pub mod model;
pub mod pi;
pub mod rbf;
pub mod roc;

use crate::hydraulics::ChamberPressures;
use crate::reference::ReferenceSample;
use serde::Serialize;

pub use differentiator::{Discretisation, LevantDifferentiator};
pub use group::{ControlGroup, Demands, Measurement, NoDemands};
pub use ideal::{IdealConfig, IdealController};
pub use model::NominalModel;
pub use pi::{PiConfig, PiController};
pub use rbf::{RbfConfig, RbfNetwork};
pub use roc::{RocConfig, RocController};

/// A cylinder's tracking error e = y − y_d and its first two derivatives, as its controller
/// estimates them; shared with adjacent cylinders for cross-coupled synchronisation.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct TrackingEstimate {
    /// e [m].
    pub error_m: f64,
    /// ė [m/s].
    pub error_rate_m_s: f64,
    /// ë [m/s²].
    pub error_accel_m_s2: f64,
}

/// What a controller gets at one sample.
#[derive(Debug, Clone, Copy)]
pub struct ControlInput<'a> {
    /// Sample time [s].
    pub t_s: f64,
    /// Measured rod position [m].
    pub measured_position_m: f64,
    /// Measured chamber pressures [Pa], where the backend has pressure sensors.
    pub measured_pressures: Option<ChamberPressures>,
    /// The plant's true state, given only to a controller that asks for it
    /// ([`Controller::needs_true_state`]) on a backend that knows it.
    pub true_state: Option<TrueState>,
    /// Desired trajectory at `t_s + reference_lead_s()`.
    pub reference: ReferenceSample,
    /// Adjacent cylinders' estimates from the previous sample (empty for a single cylinder).
    pub neighbours: &'a [TrackingEstimate],
}

/// A cylinder's true state, which only a simulated backend knows (see [`ideal`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrueState {
    /// Rod position y [m].
    pub position_m: f64,
    /// Rod velocity ẏ [m/s].
    pub velocity_m_s: f64,
    /// Rod acceleration ÿ [m/s²] (on the face: the mean over the last physics step).
    pub accel_m_s2: f64,
    /// Chamber pressures [Pa].
    pub pressures: ChamberPressures,
}

/// What a controller returns at one sample.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ControlOutput {
    /// Valve command [V], within the controller's output limit.
    pub command_v: f64,
    /// This cylinder's tracking-error estimate, for its neighbours.
    pub tracking: TrackingEstimate,
    /// Estimated [position m, velocity m/s, acceleration m/s²] where the controller estimates them.
    pub state_estimate: Option<[f64; 3]>,
    /// Estimated lumped disturbance D̂ [m/s³] where the controller estimates it.
    pub disturbance_estimate_m_s3: Option<f64>,
}

/// The one interface every controller implements.
pub trait Controller: Send {
    /// Short name ("pi", "roc").
    fn name(&self) -> &'static str;
    /// Forget all internal state; the next measurement is `initial_position_m`.
    fn reset(&mut self, initial_position_m: f64);
    /// How far ahead of the sample time the reference should be taken [s] (delay compensation).
    fn reference_lead_s(&self) -> f64 {
        0.0
    }
    /// Whether this controller needs the plant's true state in its input (only the
    /// [`ideal::IdealController`], a reference that a rig cannot run).
    fn needs_true_state(&self) -> bool {
        false
    }
    /// Compute the command for one sample.
    fn update(&mut self, input: &ControlInput) -> ControlOutput;
    /// The command that the last [`Controller::update`] became on its way to the valve, after
    /// the loop's limiter, the output's saturation and quantisation [V]. A controller whose
    /// learning depends on saturation (PI's anti-windup, the ROC's adaptation freeze) acts on
    /// this, not on its own clamp: an integration or adaptation step that the applied command
    /// did not carry out is dropped. A driver that never calls it gets the controller's own
    /// clamp (the step is committed at the next update, with the same numbers).
    fn observe_applied(&mut self, _applied_v: f64) {}
    /// The loop missed `periods` samples (an overrun on hardware): the valve held its last
    /// command and no measurement came. The controller advances its internal clocks over
    /// them without correcting anything, so that its next update sees the elapsed time.
    fn skip(&mut self, _periods: usize) {}
}

/// How far the applied command may differ from the requested one before it counts as limited
/// [V]: above half a count of a 12-bit ±10 V output (2.4 mV), so quantisation alone never
/// freezes learning, and far below any limiter's effect that matters.
pub const APPLIED_TOLERANCE_V: f64 = 0.01;

/// Whether `applied_v` falls short of `command_v` in the direction in which `push` would
/// drive it further (the command was limited and the step would wind it up).
pub fn limited_towards(command_v: f64, applied_v: f64, push: f64) -> bool {
    let shortfall_v = command_v - applied_v;
    shortfall_v.abs() > APPLIED_TOLERANCE_V && shortfall_v * push > 0.0
}

/// Cross-coupling synchronisation between adjacent cylinders (Remark 4 promises it; the printed
/// law has none): each cylinder adds k_sync·Σ_j (e − e_j) to its own error, so a cylinder that
/// runs ahead of its neighbours is slowed and one that lags is sped up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SyncConfig {
    /// Switch.
    pub enabled: bool,
    /// Coupling gain k_sync [-].
    pub gain: f64,
}

impl SyncConfig {
    /// The coupling terms Σ_j (e − e_j) and their two derivatives.
    pub fn coupling(&self, own: &TrackingEstimate, neighbours: &[TrackingEstimate]) -> [f64; 3] {
        if !self.enabled {
            return [0.0; 3];
        }
        let mut s = [0.0; 3];
        for n in neighbours {
            s[0] += own.error_m - n.error_m;
            s[1] += own.error_rate_m_s - n.error_rate_m_s;
            s[2] += own.error_accel_m_s2 - n.error_accel_m_s2;
        }
        s.map(|x| self.gain * x)
    }
}

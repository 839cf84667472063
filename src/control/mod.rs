//! Controllers: measurement in, command out. A controller never sees the plant's state; it gets
//! the measured rod position, the reference and its neighbours' tracking-error estimates, and
//! returns a valve command. This is the "control" phase of the loop
//! (measure → **control** → actuate → integrate → record).

pub mod differentiator;
pub mod model;
pub mod pi;
pub mod rbf;
pub mod roc;

use crate::reference::ReferenceSample;
use serde::Serialize;

pub use differentiator::{Discretisation, LevantDifferentiator};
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
    /// Desired trajectory at `t_s + reference_lead_s()`.
    pub reference: ReferenceSample,
    /// Adjacent cylinders' estimates from the previous sample (empty for a single cylinder).
    pub neighbours: &'a [TrackingEstimate],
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
    /// Compute the command for one sample.
    fn update(&mut self, input: &ControlInput) -> ControlOutput;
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

//! PI position controller with conditional-integration anti-windup (the paper's baseline).
//!
//! u = sat(k_p·ε + k_i·∫ε dt), ε = (y_d − y) − k_sync·Σ_j (e − e_j)
//!
//! The integrator is frozen while the output is saturated and the error would drive it further
//! into saturation, so leaving saturation takes no unwinding time.

use super::{ControlInput, ControlOutput, Controller, SyncConfig, TrackingEstimate};
use serde::Serialize;

/// PI gains and limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PiConfig {
    /// Proportional gain k_p [V/m] (paper: 300 in simulation, 150 on the rig).
    pub kp_v_per_m: f64,
    /// Integral gain k_i [V/(m·s)] (paper: 10 in simulation, 20 on the rig).
    pub ki_v_per_m_s: f64,
    /// Output limit [V].
    pub command_limit_v: f64,
    /// Sample period [s].
    pub sample_period_s: f64,
    /// Cross-coupling.
    pub sync: SyncConfig,
}

/// The PI controller.
#[derive(Debug, Clone)]
pub struct PiController {
    cfg: PiConfig,
    integral_m_s: f64,
    last_error_m: f64,
}

impl PiController {
    /// A controller with a zero integrator.
    pub fn new(cfg: PiConfig) -> Self {
        Self {
            cfg,
            integral_m_s: 0.0,
            last_error_m: 0.0,
        }
    }

    /// Current integrator state ∫ε dt [m·s].
    pub fn integral_m_s(&self) -> f64 {
        self.integral_m_s
    }
}

impl Controller for PiController {
    fn name(&self) -> &'static str {
        "pi"
    }

    fn reset(&mut self, _initial_position_m: f64) {
        self.integral_m_s = 0.0;
        self.last_error_m = 0.0;
    }

    fn update(&mut self, input: &ControlInput) -> ControlOutput {
        let c = &self.cfg;
        let e_m = input.measured_position_m - input.reference.position_m;
        let rate = (e_m - self.last_error_m) / c.sample_period_s;
        self.last_error_m = e_m;
        let own = TrackingEstimate {
            error_m: e_m,
            error_rate_m_s: rate,
            error_accel_m_s2: 0.0,
        };
        let eps_m = -e_m - c.sync.coupling(&own, input.neighbours)[0];
        let unsat = c.kp_v_per_m * eps_m + c.ki_v_per_m_s * self.integral_m_s;
        let u = unsat.clamp(-c.command_limit_v, c.command_limit_v);
        let saturated_same_way = unsat != u && eps_m.signum() == unsat.signum();
        if !saturated_same_way {
            self.integral_m_s += eps_m * c.sample_period_s;
        }
        ControlOutput {
            command_v: u,
            tracking: own,
            state_estimate: None,
            disturbance_estimate_m_s3: None,
        }
    }
}

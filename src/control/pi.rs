//! PI position controller with conditional-integration anti-windup (the paper's baseline).
//!
//! u = sat(k_p·ε + k_i·∫ε dt), ε = (y_d − y) − k_sync·Σ_j (e − e_j)
//!
//! The integrator is frozen while the output is saturated and the error would drive it further
//! into saturation, so leaving saturation takes no unwinding time. Saturation is the command's
//! own clamp and, where the loop reports it ([`Controller::observe_applied`]), the command the
//! valve really got (after the loop's limiter, the arming ramp, the output's quantisation): the
//! sample's integration step ε·T is held until then and dropped when the applied command fell
//! short in the direction ε pushes.

use super::{
    limited_towards, ControlInput, ControlOutput, Controller, SyncConfig, TrackingEstimate,
};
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
    /// The last update's integration step and its command, until the loop reports what was
    /// applied (or the next update commits it).
    pending: Option<PendingStep>,
}

/// An integration step waiting for the applied command.
#[derive(Debug, Clone, Copy)]
struct PendingStep {
    /// ε [m].
    eps_m: f64,
    /// The command returned [V].
    command_v: f64,
}

impl PiController {
    /// A controller with a zero integrator.
    pub fn new(cfg: PiConfig) -> Self {
        Self {
            cfg,
            integral_m_s: 0.0,
            last_error_m: 0.0,
            pending: None,
        }
    }

    fn commit_pending(&mut self) {
        if let Some(p) = self.pending.take() {
            self.integral_m_s += p.eps_m * self.cfg.sample_period_s;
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
        self.pending = None;
    }

    fn observe_applied(&mut self, applied_v: f64) {
        if let Some(p) = self.pending {
            if limited_towards(p.command_v, applied_v, p.eps_m) {
                self.pending = None;
            } else {
                self.commit_pending();
            }
        }
    }

    fn skip(&mut self, _periods: usize) {
        // The held command carried the last step; the missed samples add no area (no error was
        // measured over them).
        self.commit_pending();
    }

    fn update(&mut self, input: &ControlInput) -> ControlOutput {
        self.commit_pending();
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
            self.pending = Some(PendingStep {
                eps_m,
                command_v: u,
            });
        }
        ControlOutput {
            command_v: u,
            tracking: own,
            state_estimate: None,
            disturbance_estimate_m_s3: None,
        }
    }
}

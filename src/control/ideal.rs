//! The ideal reference: the ROC's backstepping law (eqs 16–26) on the plant's **true** state
//! instead of the differentiator's estimate, with the chamber pressures measured instead of
//! inferred, and the lumped disturbance D of eq 10 measured one sample late instead of learnt.
//! It answers "what could any controller of this loop reach on this plant?" and is a measuring
//! stick for the targets, not a controller to ship: no rig gives it its input, and the loop
//! refuses to run it on one.
//!
//! Per sample, with the true (y, ẏ, ÿ) and (P1, P2) at t, F_h = A1·P1 − A2·P2 [N]:
//!
//! F_L = F̄_h − m·ÿ − b·ẏ                         (the measured load force: contact, grip and
//!                                                 floor friction of the twin; F̄_h the mean of
//!                                                 the last period's ends) [N]
//! F̂_L: F_L through a first-order filter τ_D     (the rapier contact forces jump from step to
//!                                                 step; τ_D of a few periods)
//! x_3 = (F_h − b·ẏ − F̂_L)/m                     (the acceleration the pressures give) [m/s²]
//! D̂ = −(dF̂_L/dt)/m                              (the load's force rate fed forward) [m/s³]
//! z = (y + h·ẏ + h²/2·x_3, ẏ + h·x_3, x_3)       (prediction over the loop latency h, as the ROC)
//!
//! The acceleration is formed from the pressures and the measured load rather than taken from
//! the rigid bodies' velocity change, which on a sliding base jumps with every contact
//! impulse: fed back through k_3 it makes the valve chatter between its limits. With
//! f_1, f_2, H of eq 10 at the measured pressures, ẋ_3 = f_1·u + f_2·ẏ + f_3·x_3 + H + D with
//! D = −Ḟ_L/m exactly, so the command is eq 26 with D̂ in place of the compensator's output
//! and no robust term. Units as in [`super::roc`].

use super::model::{NominalModel, PreparedModel};
use super::roc::Backstepping;
use super::{ControlInput, ControlOutput, Controller, SyncConfig, TrueState};
use serde::Serialize;

/// Settings of the ideal reference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IdealConfig {
    /// k_1 [1/s].
    pub k1_per_s: f64,
    /// k_2 [1/s].
    pub k2_per_s: f64,
    /// k_3 [1/s].
    pub k3_per_s: f64,
    /// Feed the measured load's force rate forward as D̂ (false: D̂ = 0, the load enters
    /// x_3 alone).
    pub disturbance_feedforward: bool,
    /// Time constant τ_D of the filter on the measured load force [s] (0: none).
    pub disturbance_filter_s: f64,
    /// Prediction horizon h [s] (the ROC's).
    pub prediction_horizon_s: f64,
    /// The cylinder model (the ROC's, with the moved mass of the move).
    pub model: NominalModel,
    /// Output limit [V].
    pub command_limit_v: f64,
    /// Sample period T [s].
    pub sample_period_s: f64,
    /// Cross-coupling (the ROC's).
    pub sync: SyncConfig,
}

/// The ideal reference controller.
#[derive(Debug, Clone)]
pub struct IdealController {
    cfg: IdealConfig,
    model: PreparedModel,
    /// F_h at the last sample [N] (`None`: no sample since the reset).
    previous_force_n: Option<f64>,
    /// The filtered load force F̂_L [N].
    load_n: f64,
}

impl IdealController {
    /// A controller with no history (the first sample takes its load as measured).
    pub fn new(cfg: IdealConfig) -> Self {
        Self {
            model: cfg.model.prepare(),
            cfg,
            previous_force_n: None,
            load_n: 0.0,
        }
    }

    /// Update F̂_L from this sample's truth (τ_D·dF̂_L/dt = F_L − F̂_L, backward Euler) and
    /// return D̂ = −(dF̂_L/dt)/m [m/s³] (0 without feed-forward or at the first sample).
    fn update_load(&mut self, force_n: f64, v_m_s: f64, a_m_s2: f64) -> f64 {
        let c = &self.cfg;
        let p = &c.model.params;
        let mean_force_n = self
            .previous_force_n
            .map_or(force_n, |f| 0.5 * (f + force_n));
        let measured_n = mean_force_n - p.mass_kg * a_m_s2 - p.viscous_damping_n_s_per_m * v_m_s;
        if !measured_n.is_finite() {
            return 0.0;
        }
        let Some(_) = self.previous_force_n.replace(force_n) else {
            self.load_n = measured_n;
            return 0.0;
        };
        let w = c.sample_period_s / (c.disturbance_filter_s + c.sample_period_s);
        let step_n = w * (measured_n - self.load_n);
        self.load_n += step_n;
        if c.disturbance_feedforward {
            -step_n / (c.sample_period_s * p.mass_kg)
        } else {
            0.0
        }
    }
}

impl Controller for IdealController {
    fn name(&self) -> &'static str {
        "ideal"
    }

    fn reset(&mut self, _initial_position_m: f64) {
        self.previous_force_n = None;
    }

    fn needs_true_state(&self) -> bool {
        true
    }

    fn reference_lead_s(&self) -> f64 {
        self.cfg.prediction_horizon_s
    }

    fn skip(&mut self, _periods: usize) {
        self.previous_force_n = None;
    }

    fn update(&mut self, input: &ControlInput) -> ControlOutput {
        let c = self.cfg;
        let Some(TrueState {
            position_m: y,
            velocity_m_s: v,
            accel_m_s2: a,
            pressures,
        }) = input.true_state
        else {
            // no truth (a backend that does not know it): nothing to act on
            self.previous_force_n = None;
            return ControlOutput::default();
        };
        let params = &c.model.params;
        let force_n = pressures.force_n(params);
        let d_hat = self.update_load(force_n, v, a);
        let x3 = (force_n - params.viscous_damping_n_s_per_m * v - self.load_n) / params.mass_kg;
        let h = c.prediction_horizon_s;
        let z = [y + h * v + 0.5 * h * h * x3, v + h * x3, x3];
        let r = &input.reference;

        let b = Backstepping::of(
            z,
            r,
            (c.k1_per_s, c.k2_per_s),
            (&c.sync, input.neighbours),
            [0.0; 3],
        );
        let (own, e2, dalpha2, e3) = (b.own, b.e2, b.dalpha2, b.e3);

        // the model's terms at the true state and the measured pressures (eq 10)
        let st = self.model.state_terms(y, v, x3);
        let p = (pressures.cap_pa, pressures.rod_pa);
        let f1 = (
            self.model.valve_term(&st, p, true),
            self.model.valve_term(&st, p, false),
        );
        let numerator =
            dalpha2 - e2 - c.k3_per_s * e3 - st.f2 * z[1] - st.f3 * z[2] - st.h(p) - d_hat;
        let unsat = numerator / if numerator >= 0.0 { f1.0 } else { f1.1 };
        let u = if unsat.is_finite() {
            unsat.clamp(-c.command_limit_v, c.command_limit_v)
        } else {
            0.0
        };
        ControlOutput {
            command_v: u,
            tracking: own,
            state_estimate: Some(z),
            disturbance_estimate_m_s3: Some(d_hat),
        }
    }
}

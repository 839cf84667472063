//! The robust output-feedback controller (ROC): high-order differentiator + RBF compensator +
//! backstepping (paper eqs 12–29), using only the measured rod position.
//!
//! Per sample, with ẑ from the differentiator (eq 12) and the reference y_d:
//!
//! e_1 = ẑ_1 − y_d                                   (eq 16)
//! α_1 = −k_1·e_1 − s_0 + ẏ_d                        (eq 18, s = sync coupling)
//! e_2 = ẑ_2 − α_1                                   (eq 19)
//! α_2 = −e_1 − k_2·e_2 + α̇_1                       (eq 22; the printed "x_2" is α_2)
//! e_3 = ẑ_3 − α_2                                   (eq 23)
//! u = (−f_2·ẑ_2 − f_3·ẑ_3 − H − D̂ + α̇_2 − e_2 − k_3·e_3 − ε_N·sat(e_3/φ)) / f_1   (eq 26)
//! dŴ/dt = γ·e_3·h(λ) (eq 29, with leakage and projection, see [`super::rbf`])
//!
//! α̇_1 and α̇_2 are formed analytically from ẑ and the reference derivatives
//! (α̇_1 = −k_1·ė_1 − s_1 + ÿ_d, α̇_2 = −ė_1 − k_2·(ẑ_3 − α̇_1) + α̈_1,
//! α̈_1 = −k_1·ë_1 − s_2 + y⃛_d), never by numerical differentiation.
//!
//! Departures from the printed law, each a setting:
//! * ε_N·sign(e_3) becomes ε_N·sat(e_3/φ) (boundary layer φ): a discrete-time sign term at
//!   0.5–5 ms chatters the valve.
//! * Delay handling: with a known loop latency h (computation delay + valve lag, which at
//!   frequencies well below 1/τ acts like a delay τ), the law is evaluated on the state
//!   predicted h ahead by the differentiator's own Taylor series and on y_d(t + h).
//! * Adaptation is frozen while the command is saturated (no learning of what the valve
//!   could not deliver): the command's own clamp and, where the loop reports it
//!   ([`Controller::observe_applied`]), the command the valve really got. A sample's
//!   adaptation step waits for that report (or is made at the next update, with the same
//!   numbers, where no report comes).
//! * Pressure feedback (beyond the paper; `pressure_feedback`, off by default): where the
//!   backend reads the chamber pressures, f_1 and H of eq 26 are formed at the measured
//!   (P1, P2) instead of the inferred ones, and the state the law acts on comes from an
//!   extended state observer driven by the hydraulic force F_h = A1·P1 − A2·P2 instead of the
//!   differentiator of a noisy position. With a_h = (F_h − b·v̂)/m [m/s²], ε = y − ŷ and the
//!   observer bandwidth ω_o [rad/s] (all three poles at −ω_o):
//!
//!   dŷ/dt = v̂ + 3ω_o·ε,  dv̂/dt = a_h + d̂ + 3ω_o²·ε,  dd̂/dt = ω_o³·ε
//!
//!   so d̂ [m/s²] carries the load the pressures push against (−F_L/m), and
//!   z = (ŷ, v̂, a_h + d̂), predicted over h as the differentiator's. The differentiator runs
//!   beside it and takes over on a sample without valid pressures.
//! * Integral action (beyond the paper; `integral_gain_per_s2` = λ, 0 by default): with
//!   χ = ∫e_1 dt since the move's reset, α_1 = −k_1·e_1 − λ·χ − s_0 + ẏ_d (so α̇_1 gains
//!   −λ·e_1 and α̈_1 −λ·ė_1). Backstepping alone leaves a steady e_1 of
//!   ΔD/(k_1 + k_3 + k_1·k_2·k_3) for a constant model error ΔD [m/s³]; with χ it goes to zero.
//!   |λ·χ| is held within [`INTEGRAL_AUTHORITY_M_S`].
//! * Missed samples ([`Controller::skip`], an overrun on hardware) advance the differentiator
//!   by prediction alone (no correction), so its estimates stay on the elapsed time.
//!
//! Units: e_1 [m], e_2 [m/s], e_3 [m/s²], D̂ [m/s³], u [V], k_i [1/s].

use super::differentiator::{Discretisation, LevantDifferentiator, MAX_ORDER};
use super::model::{NominalModel, PreparedModel};
use super::rbf::{RbfConfig, RbfNetwork, MAX_INPUTS};
use super::{
    ControlInput, ControlOutput, Controller, SyncConfig, TrackingEstimate, APPLIED_TOLERANCE_V,
};
use serde::Serialize;

/// The most the integral action may add to α_1, λ·|χ| [m/s]: a tenth of a pull's peak speed,
/// so that what it winds up while the valve saturates cannot drive the rod on its own.
const INTEGRAL_AUTHORITY_M_S: f64 = 0.02;

/// A signal that can feed the compensator's input λ.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum RbfSignal {
    /// ẑ_1 [m].
    Position,
    /// ẑ_2 [m/s].
    Velocity,
    /// ẑ_3 [m/s²].
    Acceleration,
    /// e_1 [m].
    PositionError,
    /// e_2 [m/s].
    VelocityError,
    /// ẏ_d [m/s].
    ReferenceVelocity,
}

impl RbfSignal {
    /// Position in the signal vector [ẑ_1, ẑ_2, ẑ_3, e_1, e_2, ẏ_d] the controller forms.
    pub fn index(self) -> usize {
        match self {
            Self::Position => 0,
            Self::Velocity => 1,
            Self::Acceleration => 2,
            Self::PositionError => 3,
            Self::VelocityError => 4,
            Self::ReferenceVelocity => 5,
        }
    }
}

/// Differentiator settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HodConfig {
    /// Order n (estimates n derivatives; n ≥ 2 for the ROC, which needs ÿ).
    pub order: usize,
    /// Base gains λ_1…λ_{n+1}, first line first.
    pub lambdas: Vec<f64>,
    /// Lipschitz constant L ≥ |y⁽ⁿ⁺¹⁾| [m/sⁿ⁺¹].
    pub lipschitz: f64,
    /// Internal steps per sample.
    pub substeps: usize,
    /// Discretisation.
    pub discretisation: Discretisation,
}

/// ROC settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RocConfig {
    /// k_1 [1/s].
    pub k1_per_s: f64,
    /// k_2 [1/s].
    pub k2_per_s: f64,
    /// k_3 [1/s].
    pub k3_per_s: f64,
    /// ε_N [m/s³].
    pub robust_gain_m_s3: f64,
    /// Boundary layer φ of the robust term [m/s²].
    pub robust_boundary_m_s2: f64,
    /// Prediction horizon h for delay handling [s] (0 = none).
    pub prediction_horizon_s: f64,
    /// Differentiator.
    pub hod: HodConfig,
    /// Compensator switch.
    pub nnc_enabled: bool,
    /// Compensator network.
    pub nnc: RbfConfig,
    /// Compensator inputs and the scale each is divided by (λ_d = signal/scale).
    pub nnc_inputs: Vec<(RbfSignal, f64)>,
    /// The controller's nominal cylinder model.
    pub model: NominalModel,
    /// Output limit [V].
    pub command_limit_v: f64,
    /// Sample period [s].
    pub sample_period_s: f64,
    /// Cross-coupling.
    pub sync: SyncConfig,
    /// Pressure feedback: the observer's bandwidth ω_o [rad/s] (`None`: off, the paper's
    /// output feedback).
    pub pressure_observer_rad_s: Option<f64>,
    /// The model-based state observer in place of the differentiator: its bandwidth ω_m
    /// [rad/s] (`None`: off, the paper's differentiator).
    pub model_observer_rad_s: Option<f64>,
    /// Integral action λ on e_1 [1/s²] (0: none, the paper's law; module doc).
    pub integral_gain_per_s2: f64,
}

/// The ROC.
#[derive(Debug, Clone)]
pub struct RocController {
    cfg: RocConfig,
    hod: LevantDifferentiator,
    nnc: RbfNetwork,
    model: PreparedModel,
    /// 1/scale of each compensator input.
    nnc_inverse_scales: [f64; MAX_INPUTS],
    /// Which signal feeds each compensator input ([`RbfSignal::index`]).
    nnc_signal_index: [usize; MAX_INPUTS],
    /// Number of compensator inputs.
    nnc_input_count: usize,
    /// h^k/k! for the prediction over the horizon h, k = 0 … n.
    horizon_taylor: [f64; MAX_ORDER + 1],
    /// 1/φ of the robust term [s²/m].
    inv_robust_boundary: f64,
    /// The last update's adaptation (e_3 [m/s²], command [V]) waiting for the applied command.
    pending_adaptation: Option<(f64, f64)>,
    /// The pressure feedback's observer (`None` until the first pressures).
    observer: Option<ForceObserver>,
    /// The model-based observer's state (ŷ, v̂, â, D̂) [m, m/s, m/s², m/s³] (`None` until the
    /// first sample).
    model_observer: Option<[f64; 4]>,
    /// The command the valve got over the last period [V].
    last_command_v: f64,
    /// χ = ∫e_1 dt since the reset [m·s], for the integral action.
    error_integral_m_s: f64,
}

/// The error chain of eqs 16–23 at one sample, shared by the ROC and the ideal reference:
/// with z = (z_1, z_2, z_3) and the reference y_d, e_1 = z_1 − y_d, α_1 = −k_1·e_1 − s_0 + ẏ_d,
/// e_2 = z_2 − α_1, α_2 = −e_1 − k_2·e_2 + α̇_1, e_3 = z_3 − α_2, with α̇_1 and α̇_2 formed
/// analytically (module doc) and s the synchronisation coupling plus the integral action's
/// (λ·χ, λ·e_1, λ·ė_1).
#[derive(Debug, Clone, Copy)]
pub(super) struct Backstepping {
    /// e_1 and its two derivatives (this cylinder's estimate, for its neighbours).
    pub(super) own: TrackingEstimate,
    /// e_2 [m/s].
    pub(super) e2: f64,
    /// α̇_2 [m/s³].
    pub(super) dalpha2: f64,
    /// e_3 [m/s²].
    pub(super) e3: f64,
}

impl Backstepping {
    /// The chain for the state `z`, the reference `r`, the gains (k_1, k_2) [1/s] and the
    /// coupling `sync` to `neighbours`.
    #[inline]
    pub(super) fn of(
        z: [f64; 3],
        r: &crate::reference::ReferenceSample,
        (k1, k2): (f64, f64),
        (sync, neighbours): (&SyncConfig, &[TrackingEstimate]),
        integral: [f64; 3],
    ) -> Self {
        let own = TrackingEstimate {
            error_m: z[0] - r.position_m,
            error_rate_m_s: z[1] - r.velocity_m_s,
            error_accel_m_s2: z[2] - r.acceleration_m_s2,
        };
        let c = sync.coupling(&own, neighbours);
        let s = [c[0] + integral[0], c[1] + integral[1], c[2] + integral[2]];
        let (e1, de1, dde1) = (own.error_m, own.error_rate_m_s, own.error_accel_m_s2);
        let alpha1 = -k1 * e1 - s[0] + r.velocity_m_s;
        let dalpha1 = -k1 * de1 - s[1] + r.acceleration_m_s2;
        let ddalpha1 = -k1 * dde1 - s[2] + r.jerk_m_s3;
        let e2 = z[1] - alpha1;
        let de2 = z[2] - dalpha1;
        let alpha2 = -e1 - k2 * e2 + dalpha1;
        let dalpha2 = -de1 - k2 * de2 + ddalpha1;
        Self {
            own,
            e2,
            dalpha2,
            e3: z[2] - alpha2,
        }
    }
}

/// What the pressure feedback gives the law at one sample.
#[derive(Debug, Clone, Copy)]
struct Observed {
    /// (ŷ [m], v̂ [m/s], x_3 [m/s²]) at t.
    state: [f64; 3],
    /// The same predicted over h.
    predicted: [f64; 3],
    /// The measured (P1, P2) [Pa].
    pressures_pa: (f64, f64),
}

/// The pressure feedback's extended state observer (module doc).
#[derive(Debug, Clone, Copy)]
struct ForceObserver {
    /// ŷ [m].
    y_m: f64,
    /// v̂ [m/s].
    v_m_s: f64,
    /// d̂ [m/s²].
    d_m_s2: f64,
}

impl RocController {
    /// A controller with the differentiator uninitialised and zero weights.
    pub fn new(cfg: RocConfig) -> Self {
        let h = &cfg.hod;
        let hod = LevantDifferentiator::new(
            h.order,
            &h.lambdas,
            h.lipschitz,
            cfg.sample_period_s,
            h.substeps,
            h.discretisation,
        );
        let nnc = RbfNetwork::new(cfg.nnc);
        let mut horizon_taylor = [0.0; MAX_ORDER + 1];
        let mut coef = 1.0;
        for (k, t) in horizon_taylor.iter_mut().enumerate() {
            if k > 0 {
                coef *= cfg.prediction_horizon_s / k as f64;
            }
            *t = coef;
        }
        let mut nnc_inverse_scales = [0.0; MAX_INPUTS];
        let mut nnc_signal_index = [0; MAX_INPUTS];
        for ((inv, index), (signal, scale)) in nnc_inverse_scales
            .iter_mut()
            .zip(&mut nnc_signal_index)
            .zip(&cfg.nnc_inputs)
        {
            *inv = 1.0 / scale;
            *index = signal.index();
        }
        Self {
            model: cfg.model.prepare(),
            inv_robust_boundary: 1.0 / cfg.robust_boundary_m_s2,
            nnc_inverse_scales,
            nnc_signal_index,
            nnc_input_count: cfg.nnc_inputs.len().min(MAX_INPUTS),
            cfg,
            hod,
            nnc,
            horizon_taylor,
            pending_adaptation: None,
            observer: None,
            model_observer: None,
            last_command_v: 0.0,
            error_integral_m_s: 0.0,
        }
    }

    /// Make the pending adaptation step (eq 29) with the factors of the last evaluation.
    fn commit_adaptation(&mut self) {
        if let Some((e3, _)) = self.pending_adaptation.take() {
            self.nnc.adapt(e3, self.cfg.sample_period_s);
        }
    }

    /// The compensator's weights, node by node.
    pub fn weights(&self) -> Vec<f64> {
        self.nnc.weights()
    }

    /// The pressure feedback's state (ŷ, v̂, a_h + d̂) at t, the same predicted to t + h, and
    /// the measured (P1, P2) [Pa], after one observer step on the measured position `y_m` and `pressures`; `None`
    /// where it is off or the readings are not valid. `estimate` (the differentiator's)
    /// starts the observer.
    fn pressure_state(
        &mut self,
        y_m: f64,
        pressures: Option<crate::hydraulics::ChamberPressures>,
        estimate: [f64; 3],
    ) -> Option<Observed> {
        let w = self.cfg.pressure_observer_rad_s?;
        let p = pressures.filter(|p| p.cap_pa.is_finite() && p.rod_pa.is_finite())?;
        if !y_m.is_finite() {
            return None;
        }
        let params = &self.cfg.model.params;
        let (m, b) = (params.mass_kg, params.viscous_damping_n_s_per_m);
        let force_n = p.force_n(params);
        let t = self.cfg.sample_period_s;
        let o = self.observer.get_or_insert(ForceObserver {
            y_m: estimate[0],
            v_m_s: estimate[1],
            d_m_s2: estimate[2] - (force_n - b * estimate[1]) / m,
        });
        // explicit Euler in sub-steps of at most 0.1/ω_o, on the sample held over the period
        let steps = (10.0 * w * t).ceil().max(1.0);
        let dt = t / steps;
        for _ in 0..steps as usize {
            let a_h = (force_n - b * o.v_m_s) / m;
            let eps = y_m - o.y_m;
            o.y_m += dt * (o.v_m_s + 3.0 * w * eps);
            o.v_m_s += dt * (a_h + o.d_m_s2 + 3.0 * w * w * eps);
            o.d_m_s2 += dt * w * w * w * eps;
        }
        let x3 = (force_n - b * o.v_m_s) / m + o.d_m_s2;
        let h = self.cfg.prediction_horizon_s;
        let z = [o.y_m + h * o.v_m_s + 0.5 * h * h * x3, o.v_m_s + h * x3, x3];
        Some(Observed {
            state: [o.y_m, o.v_m_s, x3],
            predicted: z,
            pressures_pa: (p.cap_pa, p.rod_pa),
        })
    }

    /// The model-based observer's state (ŷ, v̂, â) at t and the same predicted to t + h, after
    /// one step on the measured position `y_m` with the command of the last period; `None`
    /// where it is off. `estimate` (the differentiator's) starts it.
    ///
    /// The extended state observer of eq 10 (beyond the paper: the paper's differentiator
    /// knows nothing of the valve), all four poles at −ω_m, with ε = y − ŷ:
    ///
    /// dŷ/dt = v̂ + 4ω_m·ε,  dv̂/dt = â + 6ω_m²·ε,
    /// dâ/dt = f_1·u + f_2·v̂ + f_3·â + H + D̂ + 4ω_m³·ε,  dD̂/dt = ω_m⁴·ε
    ///
    /// with f_1, f_2, f_3 and H of the nominal model at the observer's own state and the
    /// command's direction (pressures inferred as the law infers them). So the valve's effect
    /// on the acceleration is predicted, and only what the model misses (the load's changes,
    /// D of eq 10) has to be found from the noisy position.
    fn model_state(&mut self, y_m: f64, estimate: [f64; 3]) -> Option<([f64; 3], [f64; 3])> {
        let w = self.cfg.model_observer_rad_s?;
        let t = self.cfg.sample_period_s;
        let u = self.last_command_v;
        let positive = u >= 0.0;
        let x = self
            .model_observer
            .get_or_insert([estimate[0], estimate[1], estimate[2], 0.0]);
        // explicit Euler in sub-steps of at most 0.1/ω_m, on the sample held over the period
        let steps = (10.0 * w * t).ceil().max(1.0);
        let dt = t / steps;
        let (l1, l2, l3, l4) = (4.0 * w, 6.0 * w * w, 4.0 * w * w * w, w * w * w * w);
        for _ in 0..steps as usize {
            let st = self.model.state_terms(x[0], x[1], x[2]);
            let p = self.model.pressures_for_force_pa(st.force_n, positive);
            let f1 = self.model.valve_term(&st, p, positive);
            let jerk = f1 * u + st.f2 * x[1] + st.f3 * x[2] + st.h(p) + x[3];
            let eps = if y_m.is_finite() { y_m - x[0] } else { 0.0 };
            x[0] += dt * (x[1] + l1 * eps);
            x[1] += dt * (x[2] + l2 * eps);
            x[2] += dt * (jerk + l3 * eps);
            x[3] += dt * l4 * eps;
        }
        let h = self.cfg.prediction_horizon_s;
        let state = [x[0], x[1], x[2]];
        let z = [x[0] + h * x[1] + 0.5 * h * h * x[2], x[1] + h * x[2], x[2]];
        Some((state, z))
    }

    /// ẑ_i(t + h) = Σ_{s ≥ i} h^{s−i}/(s−i)!·ẑ_s for i = 0, 1, 2, over all MAX_ORDER + 1 slots
    /// (those above the order hold zero), so the loops have a fixed length.
    fn predicted_state(&self) -> [f64; 3] {
        let z = self.hod.state();
        if self.cfg.prediction_horizon_s == 0.0 {
            return [z[0], z[1], z[2]];
        }
        let mut out = [0.0; 3];
        for (i, o) in out.iter_mut().enumerate() {
            let mut acc = 0.0;
            for (zs, coef) in z[i..].iter().zip(&self.horizon_taylor) {
                acc += coef * zs;
            }
            *o = acc;
        }
        out
    }
}

impl Controller for RocController {
    fn name(&self) -> &'static str {
        "roc"
    }

    fn reset(&mut self, initial_position_m: f64) {
        self.hod.reset();
        self.hod.set_state(&[initial_position_m]);
        self.nnc.reset();
        self.pending_adaptation = None;
        self.observer = None;
        self.model_observer = None;
        self.last_command_v = 0.0;
        self.error_integral_m_s = 0.0;
    }

    fn observe_applied(&mut self, applied_v: f64) {
        if applied_v.is_finite() {
            self.last_command_v = applied_v;
        }
        if let Some((_, command_v)) = self.pending_adaptation {
            if (command_v - applied_v).abs() > APPLIED_TOLERANCE_V {
                self.pending_adaptation = None;
            } else {
                self.commit_adaptation();
            }
        }
    }

    fn skip(&mut self, periods: usize) {
        self.commit_adaptation();
        for _ in 0..periods {
            self.hod.update(f64::NAN);
        }
    }

    fn reference_lead_s(&self) -> f64 {
        self.cfg.prediction_horizon_s
    }

    fn update(&mut self, input: &ControlInput) -> ControlOutput {
        self.commit_adaptation();
        let y = if input.measured_position_m.is_finite() {
            input.measured_position_m
        } else {
            self.hod.estimates()[0]
        };
        self.hod.update(y);
        let raw = self.hod.estimates();
        let mut estimate = [raw[0], raw[1], raw[2]];
        let mut z = self.predicted_state();
        if let Some(m) = self.model_state(input.measured_position_m, estimate) {
            (estimate, z) = m;
        }
        let measured = self.pressure_state(y, input.measured_pressures, estimate);
        if let Some(o) = &measured {
            (estimate, z) = (o.state, o.predicted);
        }
        let c = &self.cfg;
        let r = &input.reference;

        let integral = if c.integral_gain_per_s2 > 0.0 {
            let lambda = c.integral_gain_per_s2;
            let limit = INTEGRAL_AUTHORITY_M_S / lambda;
            let (e1, de1) = (z[0] - r.position_m, z[1] - r.velocity_m_s);
            self.error_integral_m_s =
                (self.error_integral_m_s + e1 * c.sample_period_s).clamp(-limit, limit);
            [lambda * self.error_integral_m_s, lambda * e1, lambda * de1]
        } else {
            [0.0; 3]
        };
        let b = Backstepping::of(
            z,
            r,
            (c.k1_per_s, c.k2_per_s),
            (&c.sync, input.neighbours),
            integral,
        );
        let (own, e1, e2, dalpha2, e3) = (b.own, b.own.error_m, b.e2, b.dalpha2, b.e3);

        let d_hat = if c.nnc_enabled {
            // λ_d = signal_d/scale_d, the signals in the order of [`RbfSignal::index`]
            let signals = [z[0], z[1], z[2], e1, e2, r.velocity_m_s];
            let mut lambda = [0.0; MAX_INPUTS];
            for ((l, &k), inv_scale) in lambda
                .iter_mut()
                .zip(&self.nnc_signal_index)
                .zip(&self.nnc_inverse_scales)
            {
                *l = signals[k] * inv_scale;
            }
            self.nnc.evaluate(&lambda[..self.nnc_input_count])
        } else {
            0.0
        };

        // The model's terms depend on the state alone, so both directions' f_1 (through the
        // inferred pressures) are formed, and inverted, before the direction is known. (After
        // the compensator's call rather than before it: fewer values to keep across the call.)
        let st = self.model.state_terms(z[0], z[1], z[2]);
        let (up, down) = match measured {
            Some(Observed { pressures_pa, .. }) => (pressures_pa, pressures_pa),
            None => (
                self.model.pressures_for_force_pa(st.force_n, true),
                self.model.pressures_for_force_pa(st.force_n, false),
            ),
        };
        let (h_up, h_down) = (st.h(up), st.h(down));
        let inv_f1_up = 1.0 / self.model.valve_term(&st, up, true);
        let inv_f1_down = 1.0 / self.model.valve_term(&st, down, false);

        let robust = c.robust_gain_m_s3 * (e3 * self.inv_robust_boundary).clamp(-1.0, 1.0);
        // f_1 depends on the direction of the command through R1, R2; f_1 > 0 for both, so
        // the direction is that of the numerator. f_2, f_3 do not depend on it. Every term
        // but D̂ is summed first, so that only two subtractions wait for the compensator.
        let known = dalpha2 - e2 - c.k3_per_s * e3 - robust - st.f2 * z[1] - st.f3 * z[2];
        let numerator_up = known - h_up - d_hat;
        let unsat = if numerator_up >= 0.0 {
            numerator_up * inv_f1_up
        } else {
            (known - h_down - d_hat) * inv_f1_down
        };
        let u = if unsat.is_finite() {
            unsat.clamp(-c.command_limit_v, c.command_limit_v)
        } else {
            0.0
        };
        if c.nnc_enabled && unsat == u {
            self.pending_adaptation = Some((e3, u));
        }
        self.last_command_v = u;
        ControlOutput {
            command_v: u,
            tracking: own,
            state_estimate: Some(estimate),
            disturbance_estimate_m_s3: c.nnc_enabled.then_some(d_hat),
        }
    }
}

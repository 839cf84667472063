//! A hydraulic cylinder as a force element between two rigid bodies (the twin's "actuate"
//! phase): the multibody engine supplies the joint stroke y and its rate ẏ, the element
//! integrates its valve and chambers (eqs 2–3) at its own sub-step across one physics step and
//! returns the force A1·P1 − A2·P2 to apply, equal and opposite, along the joint axis.
//!
//! Within a physics step of length Δt the rod is taken to move at the constant rate ẏ from y
//! (y(τ) = y + ẏ·τ), which is what the engine's integrator assumes too; the returned force is
//! the mean over the sub-steps, so the impulse handed to the engine equals the one the chambers
//! delivered.

use super::chambers::{
    substep_valve_and_chambers, ChamberLimits, ChamberPressures, ChamberStep, Valve,
};
use super::params::CylinderParams;

/// How far above cracking the cap pressure must stand for the yield valve to count as open
/// [Pa]: its relief decays towards P_y without reaching it, and 0.05 MPa (at the default
/// characteristic 0.25 % of the rated flow) separates a valve that is relieving from one
/// that has reseated.
pub const YIELD_OPEN_PA: f64 = 5e4;

/// Valve and chamber state of one cylinder whose rod motion comes from outside.
#[derive(Debug, Clone)]
pub struct CylinderForceElement {
    /// Parameters (the mass and damping fields are unused: the engine carries the bodies).
    pub params: CylinderParams,
    /// Chamber pressures [Pa].
    pub pressures: ChamberPressures,
    /// Valve opening [V].
    pub valve_opening_v: f64,
    /// How the pressures are bounded.
    pub limits: ChamberLimits,
    /// Whether the yield valve was open (P1 above cracking) at the end of the last advance.
    pub yielding: bool,
    /// Oil the yield valve has let out since the element was made [m³].
    pub relieved_m3: f64,
}

impl CylinderForceElement {
    /// An element whose pressures hold `force_n` with the flow-matched split of eq 7.
    pub fn new(params: CylinderParams, force_n: f64) -> Self {
        Self {
            params,
            pressures: ChamberPressures::balanced(&params, force_n),
            valve_opening_v: 0.0,
            limits: ChamberLimits::Clamped,
            yielding: false,
            relieved_m3: 0.0,
        }
    }

    /// The same with its pressures bounded by `limits` (the face's legs and rams:
    /// [`ChamberLimits::Physical`]).
    pub fn with_limits(mut self, limits: ChamberLimits) -> Self {
        self.limits = limits;
        self
    }

    /// Hydraulic force now [N].
    pub fn force_n(&self) -> f64 {
        self.pressures.force_n(&self.params)
    }

    /// Advance the chambers over `duration_s` in sub-steps of at most `substep_s`, with the
    /// rod at `y_m` moving at `v_m_s` and the valve commanded `command_v`; returns the mean
    /// force over the interval [N].
    pub fn advance(
        &mut self,
        y_m: f64,
        v_m_s: f64,
        command_v: f64,
        duration_s: f64,
        substep_s: f64,
    ) -> f64 {
        let p = self.params;
        let n = (duration_s / substep_s * (1.0 - 1e-9)).ceil().max(1.0) as usize;
        let h = duration_s / n as f64;
        let u = Valve::saturate(&p, command_v);
        let step = ChamberStep::new(&p, h, p.laminar_region()).with_limits(self.limits);
        let yield_valve = match self.limits {
            ChamberLimits::Physical { yield_valve, .. } => yield_valve,
            ChamberLimits::Clamped => None,
        };
        let mut sum_force = 0.0;
        for i in 0..n {
            let y = y_m + v_m_s * (i as f64 + 0.5) * h;
            substep_valve_and_chambers(
                &p,
                y,
                v_m_s,
                u,
                &step,
                (&mut self.valve_opening_v, &mut self.pressures),
            );
            sum_force += self.pressures.force_n(&p);
            if let Some(v) = yield_valve {
                let over_pa = self.pressures.cap_pa - v.cracking_pa;
                if over_pa > 0.0 {
                    self.relieved_m3 += v.flow_gradient_m3_s_pa * over_pa * h;
                }
            }
        }
        self.yielding =
            yield_valve.is_some_and(|v| self.pressures.cap_pa > v.cracking_pa + YIELD_OPEN_PA);
        sum_force / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_valve_on_a_still_rod_keeps_its_force() {
        let p = CylinderParams::simulation();
        let mut e = CylinderForceElement::new(p, 50_000.0);
        let f = e.advance(0.3, 0.0, 0.0, 1e-3, 1e-4);
        assert!((f - 50_000.0).abs() < 1.0, "force {f}");
    }

    #[test]
    fn compressing_a_closed_cylinder_raises_its_force_like_an_oil_spring() {
        // dF/dy = −β(A1²/V1 + A2²/V2) for a closed valve (eq 3 with Q = 0, C_t ≈ 0)
        let mut p = CylinderParams::simulation();
        p.leakage_m3_per_s_pa = 0.0;
        let mut e = CylinderForceElement::new(p, 50_000.0);
        let y = 0.3;
        let v = -0.01;
        let f0 = e.force_n();
        let f1 = e.advance(y, v, 0.0, 1e-2, 1e-5);
        let k = p.bulk_modulus_pa
            * (p.piston_area_m2.powi(2) / p.cap_volume_m3(y)
                + p.annulus_area_m2.powi(2) / p.rod_volume_m3(y));
        // mean over the interval: half the displacement
        let want = f0 - k * v * 0.5e-2;
        assert!(
            ((f1 - want) / (want - f0)).abs() < 0.02,
            "got {f1}, want {want}"
        );
    }
}

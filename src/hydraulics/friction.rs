//! Seal friction of the cylinder: a Stribeck curve whose Coulomb level rises with the chamber
//! pressures, as Simscape's cylinder friction models it. It is an option beside the loads'
//! tanh friction ([`crate::load::FrictionLoad`]); the viscous part is the plant's b.
//!
//! The force on the rod at velocity v [m/s] with chamber pressures P1, P2 [Pa]:
//!
//! F_seal = −[ F_C·tanh(v/v_C) + (F_brk − F_C)·√(2e)·exp(−(v/v_St)²)·v/v_St ]
//!
//! with F_C = F_0 + f·(P1 + P2) (Coulomb, [N]), F_brk = r_brk·F_C (breakaway, [N]),
//! v_St = √2·v_brk (Stribeck velocity) and v_C = v_brk/10 (Coulomb velocity), v_brk the
//! breakaway velocity. The Stribeck term peaks at v = v_brk with F_brk − F_C, so a rod must be
//! pushed with ≈ F_brk to break loose and drags ≈ F_C once sliding well above v_brk.

use serde::Serialize;

/// √(2e): scales x·e^(−x²) to a peak of 1 at x = 1/√2.
const SQRT_2E: f64 = 2.331_643_981_597_124;

/// Stribeck seal friction with pressure-dependent Coulomb level.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StribeckFriction {
    /// Preload (pressure-free) Coulomb friction F_0 [N].
    pub preload_n: f64,
    /// Coulomb friction per pressure f [N/Pa]: F_C = F_0 + f·(P1 + P2).
    pub pressure_coefficient_n_per_pa: f64,
    /// Breakaway over Coulomb friction r_brk = F_brk/F_C [-] (≥ 1).
    pub breakaway_ratio: f64,
    /// Breakaway velocity v_brk [m/s]: the Stribeck peak's velocity.
    pub breakaway_velocity_m_s: f64,
}

impl StribeckFriction {
    /// Coulomb level F_C = F_0 + f·(P1 + P2) [N] at the pressure sum `pressure_sum_pa` [Pa].
    #[inline]
    pub fn coulomb_n(&self, pressure_sum_pa: f64) -> f64 {
        self.preload_n + self.pressure_coefficient_n_per_pa * pressure_sum_pa
    }

    /// Breakaway level F_brk = r_brk·F_C [N].
    #[inline]
    pub fn breakaway_n(&self, pressure_sum_pa: f64) -> f64 {
        self.breakaway_ratio * self.coulomb_n(pressure_sum_pa)
    }

    /// The seal force on the rod (opposing v) [N] (see the module doc).
    #[inline]
    pub fn force_n(&self, v_m_s: f64, pressure_sum_pa: f64) -> f64 {
        let f_c = self.coulomb_n(pressure_sum_pa);
        let v_brk = self.breakaway_velocity_m_s;
        let x = v_m_s / (std::f64::consts::SQRT_2 * v_brk);
        let stribeck = (self.breakaway_ratio - 1.0) * f_c * SQRT_2E * crate::math::exp(-x * x) * x;
        let coulomb = f_c * crate::load::fast_tanh(v_m_s * 10.0 / v_brk);
        -(coulomb + stribeck)
    }

    /// The largest slope |dF/dv| of the curve (at v = 0) [N·s/m], for the step-size check:
    /// F_C·10/v_brk + (F_brk − F_C)·√(2e)/v_St at the pressure sum `pressure_sum_pa`.
    pub fn peak_slope_n_s_per_m(&self, pressure_sum_pa: f64) -> f64 {
        let f_c = self.coulomb_n(pressure_sum_pa);
        let v_brk = self.breakaway_velocity_m_s;
        f_c * 10.0 / v_brk
            + (self.breakaway_ratio - 1.0) * f_c * SQRT_2E / (std::f64::consts::SQRT_2 * v_brk)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sqrt_2e_is_right() {
        assert!((SQRT_2E - (2.0 * std::f64::consts::E).sqrt()).abs() < 1e-15);
    }
}

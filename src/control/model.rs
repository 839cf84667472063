//! The controller's nominal model of a cylinder in Brunovsky form (paper eqs 4–11).
//!
//! With z = [y, ẏ, ÿ] the plant obeys ż_3 = f_1·u + f_2·z_2 + f_3·z_3 + H + D (eq 10), where
//! differentiating eq 1 with eq 3 gives (Δ1 = Δ2 = 0, d1 = −F_d/m):
//!
//! f_1 = g_1 = (k_t·β_e/m)·(A1·R1/V1 + A2·R2/V2)           [m/(s³·V)]
//! f_2 = −g_2 = −(β_e/m)·(A1²/V1 + A2²/V2)                [1/s²]
//! f_3 = −B = −b/m                                         [1/s]
//! H = −g_3·(P1 − P2),  g_3 = (β_e·C_t/m)·(A1/V1 + A2/V2)  [m/s³]
//! D = ḋ_1 + d_2 + everything the nominal model misses     [m/s³]
//!
//! with V1 = V01 + A1·y, V2 = V02 − A2·y and R1, R2 the square roots of the valve's metering
//! drops (eq 5). The controller measures no pressure, so it infers them the way eqs 7–9 do: the
//! hydraulic force is taken as F̂ = m·(z_3 + B·z_2) (the load is the unknown part of D), and the
//! flow match Q2/Q1 = n = A2/A1 (eq 7) fixes the split between P1 and P2. Instead of the
//! extraction-garbled closed form of eq 9 we solve the two linear relations directly:
//!
//! u ≥ 0: P2 − P_r = n²·(P_s − P1),  u < 0: P_s − P2 = n²·(P1 − P_r),  A1·P1 − A2·P2 = F̂.
//!
//! The same functions, evaluated at the true kinematic state, define the "true" D that the
//! metrics compare D̂ against.

use crate::hydraulics::orifice::regularised_sqrt;
use crate::hydraulics::CylinderParams;

/// The model terms of eq 10 at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelTerms {
    /// f_1 [m/(s³·V)] (> 0).
    pub f1: f64,
    /// f_2 [1/s²].
    pub f2: f64,
    /// f_3 [1/s].
    pub f3: f64,
    /// H [m/s³].
    pub h: f64,
}

/// Nominal cylinder parameters as the controller believes them.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct NominalModel {
    /// Parameters (may differ from the plant's: valve-gain mismatch, etc.).
    pub params: CylinderParams,
}

impl NominalModel {
    /// Inferred chamber pressures (P1, P2) [Pa] for position `y_m`, velocity, acceleration and
    /// the direction of the valve command.
    #[inline]
    pub fn inferred_pressures_pa(
        &self,
        v_m_s: f64,
        a_m_s2: f64,
        command_positive: bool,
    ) -> (f64, f64) {
        let p = &self.params;
        let n = p.area_ratio();
        let n2 = n * n;
        let (a1, a2) = (p.piston_area_m2, p.annulus_area_m2);
        let force_n = p.mass_kg * a_m_s2 + p.viscous_damping_n_s_per_m * v_m_s;
        let (ps, pr) = (p.supply_pressure_pa, p.return_pressure_pa);
        let p1 = if command_positive {
            (force_n + a2 * pr + a2 * n2 * ps) / (a1 + a2 * n2)
        } else {
            (force_n + a2 * ps + a2 * n2 * pr) / (a1 + a2 * n2)
        }
        .clamp(pr, ps);
        let p2 = ((a1 * p1 - force_n) / a2).clamp(pr, ps);
        (p1, p2)
    }

    /// f_1, f_2, f_3 and H at position `y_m`, velocity `v_m_s`, acceleration `a_m_s2`, for a
    /// command of sign `command_positive`.
    #[inline]
    pub fn terms(&self, y_m: f64, v_m_s: f64, a_m_s2: f64, command_positive: bool) -> ModelTerms {
        let p = &self.params;
        let (p1, p2) = self.inferred_pressures_pa(v_m_s, a_m_s2, command_positive);
        let (ps, pr, lam) = (
            p.supply_pressure_pa,
            p.return_pressure_pa,
            p.laminar_pressure_pa,
        );
        let (r1, r2) = if command_positive {
            (
                regularised_sqrt(ps - p1, lam),
                regularised_sqrt(p2 - pr, lam),
            )
        } else {
            (
                regularised_sqrt(p1 - pr, lam),
                regularised_sqrt(ps - p2, lam),
            )
        };
        let (v1, v2) = (p.cap_volume_m3(y_m), p.rod_volume_m3(y_m));
        let inv_v1v2 = 1.0 / (v1 * v2);
        let (inv_v1, inv_v2) = (v2 * inv_v1v2, v1 * inv_v1v2);
        let (a1, a2) = (p.piston_area_m2, p.annulus_area_m2);
        let beta_m = p.bulk_modulus_pa / p.mass_kg;
        let g1 = p.valve_gain_m3_per_s_v_sqrt_pa * beta_m * (a1 * r1 * inv_v1 + a2 * r2 * inv_v2);
        let g2 = beta_m * (a1 * a1 * inv_v1 + a2 * a2 * inv_v2);
        let g3 = beta_m * p.leakage_m3_per_s_pa * (a1 * inv_v1 + a2 * inv_v2);
        ModelTerms {
            f1: g1.max(f64::MIN_POSITIVE),
            f2: -g2,
            f3: -p.viscous_damping_n_s_per_m / p.mass_kg,
            h: -g3 * (p1 - p2),
        }
    }

    /// The part of the jerk the model does not explain: D = y⃛ − (f_1·u + f_2·ẏ + f_3·ÿ + H).
    pub fn lumped_disturbance_m_s3(
        &self,
        y: f64,
        v: f64,
        a: f64,
        jerk: f64,
        command_v: f64,
    ) -> f64 {
        let t = self.terms(y, v, a, command_v >= 0.0);
        jerk - (t.f1 * command_v + t.f2 * v + t.f3 * a + t.h)
    }
}

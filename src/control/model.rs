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

use crate::hydraulics::orifice::LaminarRegion;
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
    /// The Coulomb load F_c the rod is believed to drag [N] (≥ 0; 0: none, the paper's
    /// model): F_ext = F_c·tanh(ẏ/v_c) opposes the motion (see [`COULOMB_VELOCITY_M_S`]).
    pub coulomb_load_n: f64,
}

/// The velocity over which the model's Coulomb load turns from one direction to the other,
/// v_c [m/s]: well below a move's speed (0.1–0.2 m/s on the face), above the differentiator's
/// velocity noise.
pub const COULOMB_VELOCITY_M_S: f64 = 0.01;

impl NominalModel {
    /// The model with its constant factors worked out once, for evaluation every sample.
    pub fn prepare(&self) -> PreparedModel {
        PreparedModel::new(self.params).with_coulomb_load(self.coulomb_load_n)
    }

    /// Inferred chamber pressures (P1, P2) [Pa] for the velocity `v_m_s`, the acceleration
    /// `a_m_s2` and the direction of the valve command.
    pub fn inferred_pressures_pa(
        &self,
        v_m_s: f64,
        a_m_s2: f64,
        command_positive: bool,
    ) -> (f64, f64) {
        let m = self.prepare();
        m.pressures_for_force_pa(m.hydraulic_force_n(v_m_s, a_m_s2), command_positive)
    }

    /// f_1, f_2, f_3 and H at position `y_m`, velocity `v_m_s`, acceleration `a_m_s2`, for a
    /// command of sign `command_positive` (see [`PreparedModel::terms`]).
    pub fn terms(&self, y_m: f64, v_m_s: f64, a_m_s2: f64, command_positive: bool) -> ModelTerms {
        self.prepare().terms(y_m, v_m_s, a_m_s2, command_positive)
    }

    /// The part of the jerk the model does not explain (see
    /// [`PreparedModel::lumped_disturbance_m_s3`]).
    pub fn lumped_disturbance_m_s3(
        &self,
        y: f64,
        v: f64,
        a: f64,
        jerk: f64,
        command_v: f64,
    ) -> f64 {
        self.prepare()
            .lumped_disturbance_m_s3(y, v, a, jerk, command_v)
    }
}

/// The direction-independent part of eq 10 at one state (f_2, f_3 and the factors of g_1, g_3),
/// and the hydraulic force F̂ = m·(z_3 + B·z_2) the pressures are inferred from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateTerms {
    /// f_2 [1/s²].
    pub f2: f64,
    /// f_3 [1/s].
    pub f3: f64,
    /// F̂ [N].
    pub force_n: f64,
    /// g_3 [m/(s³·Pa)].
    g3: f64,
    /// 1/V1 [1/m³].
    inv_v1: f64,
    /// 1/V2 [1/m³].
    inv_v2: f64,
}

impl StateTerms {
    /// H = −g_3·(P1 − P2) [m/s³] for the inferred pressures `(p1, p2)` [Pa].
    #[inline]
    pub fn h(&self, (p1, p2): (f64, f64)) -> f64 {
        -self.g3 * (p1 - p2)
    }
}

/// A [`NominalModel`] with the quotients of its parameters taken once: the model's equations
/// (module doc) evaluated with multiplications where the parameters alone are divided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedModel {
    params: CylinderParams,
    /// n² = (A2/A1)².
    n2: f64,
    /// 1/(A1 + A2·n²) [1/m²].
    inv_split_m2: f64,
    /// 1/A2 [1/m²].
    inv_a2_m2: f64,
    /// β_e/m [Pa/kg].
    beta_m: f64,
    /// k_t·β_e/m.
    gain_beta_m: f64,
    /// β_e·C_t/m.
    leak_beta_m: f64,
    /// f_3 = −b/m [1/s].
    f3: f64,
    /// The orifice law's laminar region.
    laminar: LaminarRegion,
    /// F_c [N].
    coulomb_load_n: f64,
}

impl PreparedModel {
    /// The prepared form of the nominal parameters `params`.
    pub fn new(params: CylinderParams) -> Self {
        let p = &params;
        let n = p.area_ratio();
        let n2 = n * n;
        let beta_m = p.bulk_modulus_pa / p.mass_kg;
        Self {
            params,
            n2,
            inv_split_m2: 1.0 / (p.piston_area_m2 + p.annulus_area_m2 * n2),
            inv_a2_m2: 1.0 / p.annulus_area_m2,
            beta_m,
            gain_beta_m: p.valve_gain_m3_per_s_v_sqrt_pa * beta_m,
            leak_beta_m: beta_m * p.leakage_m3_per_s_pa,
            f3: -p.viscous_damping_n_s_per_m / p.mass_kg,
            laminar: p.laminar_region(),
            coulomb_load_n: 0.0,
        }
    }

    /// The same with the Coulomb load F_c = `coulomb_load_n` [N].
    pub fn with_coulomb_load(mut self, coulomb_load_n: f64) -> Self {
        self.coulomb_load_n = coulomb_load_n;
        self
    }

    /// F̂ = m·ÿ + b·ẏ + F_c·tanh(ẏ/v_c) [N] for velocity `v_m_s` and acceleration `a_m_s2`.
    #[inline]
    pub fn hydraulic_force_n(&self, v_m_s: f64, a_m_s2: f64) -> f64 {
        let p = &self.params;
        let load = if self.coulomb_load_n > 0.0 {
            self.coulomb_load_n * (v_m_s / COULOMB_VELOCITY_M_S).tanh()
        } else {
            0.0
        };
        p.mass_kg * a_m_s2 + p.viscous_damping_n_s_per_m * v_m_s + load
    }

    /// (P1, P2) [Pa] that deliver the hydraulic force `force_n` [N] with the flow match of the
    /// command's direction (the two linear relations of the module doc), held in [P_r, P_s].
    #[inline]
    pub fn pressures_for_force_pa(&self, force_n: f64, command_positive: bool) -> (f64, f64) {
        let p = &self.params;
        let (a1, a2, n2) = (p.piston_area_m2, p.annulus_area_m2, self.n2);
        let (ps, pr) = (p.supply_pressure_pa, p.return_pressure_pa);
        let p1 = if command_positive {
            (force_n + a2 * pr + a2 * n2 * ps) * self.inv_split_m2
        } else {
            (force_n + a2 * ps + a2 * n2 * pr) * self.inv_split_m2
        }
        .clamp(pr, ps);
        let p2 = ((a1 * p1 - force_n) * self.inv_a2_m2).clamp(pr, ps);
        (p1, p2)
    }

    /// The direction-independent terms at position `y_m`, velocity `v_m_s`, acceleration
    /// `a_m_s2`.
    #[inline]
    pub fn state_terms(&self, y_m: f64, v_m_s: f64, a_m_s2: f64) -> StateTerms {
        let p = &self.params;
        let (v1, v2) = (p.cap_volume_m3(y_m), p.rod_volume_m3(y_m));
        let inv_v1v2 = 1.0 / (v1 * v2);
        let (inv_v1, inv_v2) = (v2 * inv_v1v2, v1 * inv_v1v2);
        let (a1, a2) = (p.piston_area_m2, p.annulus_area_m2);
        StateTerms {
            f2: -self.beta_m * (a1 * a1 * inv_v1 + a2 * a2 * inv_v2),
            f3: self.f3,
            force_n: self.hydraulic_force_n(v_m_s, a_m_s2),
            g3: self.leak_beta_m * (a1 * inv_v1 + a2 * inv_v2),
            inv_v1,
            inv_v2,
        }
    }

    /// f_1 [m/(s³·V)] (> 0) at the state of `st` with the inferred pressures `(p1, p2)` of a
    /// command of sign `command_positive`.
    #[inline]
    pub fn valve_term(&self, st: &StateTerms, (p1, p2): (f64, f64), command_positive: bool) -> f64 {
        let p = &self.params;
        let (ps, pr, lam) = (p.supply_pressure_pa, p.return_pressure_pa, self.laminar);
        let (r1, r2) = if command_positive {
            (lam.root(ps - p1), lam.root(p2 - pr))
        } else {
            (lam.root(p1 - pr), lam.root(ps - p2))
        };
        let (a1, a2) = (p.piston_area_m2, p.annulus_area_m2);
        let g1 = self.gain_beta_m * (a1 * r1 * st.inv_v1 + a2 * r2 * st.inv_v2);
        g1.max(f64::MIN_POSITIVE)
    }

    /// f_1, f_2, f_3 and H at position `y_m`, velocity `v_m_s`, acceleration `a_m_s2`, for a
    /// command of sign `command_positive`.
    #[inline]
    pub fn terms(&self, y_m: f64, v_m_s: f64, a_m_s2: f64, command_positive: bool) -> ModelTerms {
        let st = self.state_terms(y_m, v_m_s, a_m_s2);
        let pressures = self.pressures_for_force_pa(st.force_n, command_positive);
        ModelTerms {
            f1: self.valve_term(&st, pressures, command_positive),
            f2: st.f2,
            f3: st.f3,
            h: st.h(pressures),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A rod retracting steadily against a Coulomb load F_c: the inferred pressures carry it,
    /// A1·P1 − A2·P2 = b·v + F_c·tanh(v/v_c) (< 0), and the rod side's metering drop shrinks, so
    /// f_1 of a retracting command falls below the load-free model's.
    #[test]
    fn a_coulomb_load_is_carried_by_the_inferred_pressures() {
        let p = CylinderParams::simulation();
        let free = NominalModel {
            params: p,
            coulomb_load_n: 0.0,
        };
        let loaded = NominalModel {
            params: p,
            coulomb_load_n: 35_000.0,
        };
        let v = -0.15;
        let (p1, p2) = loaded.inferred_pressures_pa(v, 0.0, false);
        let force = p.piston_area_m2 * p1 - p.annulus_area_m2 * p2;
        let expect = p.viscous_damping_n_s_per_m * v + 35_000.0 * (v / COULOMB_VELOCITY_M_S).tanh();
        assert!(
            (force - expect).abs() < 1e-6 * 35_000.0,
            "{force} vs {expect}"
        );
        assert!(force < -34_000.0);
        let f1_free = free.terms(0.3, v, 0.0, false).f1;
        let f1_loaded = loaded.terms(0.3, v, 0.0, false).f1;
        assert!(f1_loaded < f1_free, "{f1_loaded} vs {f1_free}");
        // at rest the load is undecided: no force
        let (p1, p2) = loaded.inferred_pressures_pa(0.0, 0.0, false);
        assert!((p.piston_area_m2 * p1 - p.annulus_area_m2 * p2).abs() < 1e-6);
    }
}

//! Physical parameters of a valve-controlled asymmetric single-rod cylinder (paper eqs 1–3).
//!
//! Two named sets ship: [`CylinderParams::simulation`] (Section 4, the ZY3200/08/18D advancing
//! cylinder) and [`CylinderParams::rig`] (Section 5, Table 1). All values are SI.

use super::orifice::LaminarRegion;
use serde::Serialize;

/// Parameters of one cylinder, its servo valve and its stroke end stops.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CylinderParams {
    /// Piston (cap-side) area A1 [m²].
    pub piston_area_m2: f64,
    /// Annulus (rod-side) area A2 [m²].
    pub annulus_area_m2: f64,
    /// Moving mass m [kg].
    pub mass_kg: f64,
    /// Viscous damping b [N·s/m].
    pub viscous_damping_n_s_per_m: f64,
    /// Supply pressure P_s [Pa].
    pub supply_pressure_pa: f64,
    /// Return (tank) pressure P_r [Pa].
    pub return_pressure_pa: f64,
    /// Effective bulk modulus β_e [Pa].
    pub bulk_modulus_pa: f64,
    /// Cap-side dead volume V01 at y = 0 [m³].
    pub dead_volume_cap_m3: f64,
    /// Rod-side volume V02 at y = 0 [m³].
    pub dead_volume_rod_m3: f64,
    /// Internal leakage coefficient C_t [m³/(s·Pa)].
    pub leakage_m3_per_s_pa: f64,
    /// Valve flow gain k_t = k_q·k_v [m³/(s·V·√Pa)]: Q = k_t·u·√Δp.
    pub valve_gain_m3_per_s_v_sqrt_pa: f64,
    /// Command saturation |u| ≤ u_max [V].
    pub command_limit_v: f64,
    /// First-order valve lag time constant [s]; 0 means the paper's x_v = k_v·u.
    pub valve_time_constant_s: f64,
    /// Pressure drop below which the orifice flow is laminar (linear in Δp) [Pa].
    pub laminar_pressure_pa: f64,
    /// Stroke: the rod position range [y_min, y_max] [m].
    pub stroke_min_m: f64,
    /// Upper end of the stroke [m].
    pub stroke_max_m: f64,
    /// End-stop contact stiffness [N/m].
    pub end_stop_stiffness_n_per_m: f64,
    /// End-stop contact damping [N·s/m].
    pub end_stop_damping_n_s_per_m: f64,
}

impl CylinderParams {
    /// The orifice law's laminar region below [`Self::laminar_pressure_pa`].
    #[inline]
    pub fn laminar_region(&self) -> LaminarRegion {
        LaminarRegion::new(self.laminar_pressure_pa)
    }

    /// Section 4 simulation set (ZY3200/08/18D advancing cylinder, 12 t moving mass).
    ///
    /// The paper omits the valve gain. We take k_t = 5·10⁻⁸ m³/(s·V·√Pa): at 10 V and the ~26 MPa
    /// metering drop of a loaded extension it passes ≈ 2.5·10⁻³ m³/s (150 L/min, a typical
    /// proportional valve for a shield's advancing ram) and gives a velocity gain of
    /// ≈ 0.0166 m/(s·V). The paper's PI (k_p = 300 V/m) then closes the position loop at
    /// ≈ 5 rad/s, well below the ≈ 30 rad/s hydraulic natural frequency (stable), and lags a
    /// 0.6 m / 9 s quintic advance (peak 0.125 m/s) by ≈ 25 mm — the lag Fig. 2 shows.
    pub fn simulation() -> Self {
        Self {
            piston_area_m2: 0.0154,
            annulus_area_m2: 0.0083,
            mass_kg: 12_000.0,
            viscous_damping_n_s_per_m: 1_000.0,
            supply_pressure_pa: 31.5e6,
            return_pressure_pa: 0.0,
            bulk_modulus_pa: 7.0e8,
            dead_volume_cap_m3: 0.02,
            dead_volume_rod_m3: 0.02,
            leakage_m3_per_s_pa: 4.0e-13,
            valve_gain_m3_per_s_v_sqrt_pa: 1.5e-8,
            command_limit_v: 10.0,
            valve_time_constant_s: 0.0,
            laminar_pressure_pa: 1.0e5,
            stroke_min_m: 0.0,
            stroke_max_m: 0.7,
            end_stop_stiffness_n_per_m: 1.0e9,
            end_stop_damping_n_s_per_m: 2.0e6,
        }
    }

    /// Section 5 rig set (Table 1): a 50/35 mm bore/rod cylinder with a 300 mm stroke, 90 kg.
    pub fn rig() -> Self {
        Self {
            piston_area_m2: 1.9625e-3,
            annulus_area_m2: 1.000875e-3,
            mass_kg: 90.0,
            viscous_damping_n_s_per_m: 4_500.0,
            supply_pressure_pa: 5.0e6,
            return_pressure_pa: 0.0,
            bulk_modulus_pa: 7.0e8,
            dead_volume_cap_m3: 3.0e-3,
            dead_volume_rod_m3: 3.0e-3,
            leakage_m3_per_s_pa: 4.0e-13,
            valve_gain_m3_per_s_v_sqrt_pa: 8.43e-8,
            command_limit_v: 10.0,
            valve_time_constant_s: 0.0,
            laminar_pressure_pa: 2.0e4,
            stroke_min_m: 0.0,
            stroke_max_m: 0.3,
            end_stop_stiffness_n_per_m: 5.0e7,
            end_stop_damping_n_s_per_m: 5.0e4,
        }
    }

    /// Area ratio n = A2/A1 (eq 7).
    pub fn area_ratio(&self) -> f64 {
        self.annulus_area_m2 / self.piston_area_m2
    }

    /// Cap-side chamber volume V01 + A1·y [m³].
    #[inline]
    pub fn cap_volume_m3(&self, y_m: f64) -> f64 {
        self.dead_volume_cap_m3 + self.piston_area_m2 * y_m
    }

    /// Rod-side chamber volume V02 − A2·y [m³].
    #[inline]
    pub fn rod_volume_m3(&self, y_m: f64) -> f64 {
        self.dead_volume_rod_m3 - self.annulus_area_m2 * y_m
    }

    /// Hydraulic natural frequency ω_h = √(β(A1²/V1 + A2²/V2)/m) at position y [rad/s].
    pub fn hydraulic_natural_frequency_rad_s(&self, y_m: f64) -> f64 {
        let a1 = self.piston_area_m2;
        let a2 = self.annulus_area_m2;
        (self.bulk_modulus_pa
            * (a1 * a1 / self.cap_volume_m3(y_m) + a2 * a2 / self.rod_volume_m3(y_m))
            / self.mass_kg)
            .sqrt()
    }
}

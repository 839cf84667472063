//! The advancing ram of one support: a valve-controlled double-acting cylinder and its PI
//! position loop, exactly as the benchmark scene specifies them.
//!
//! In the step loop this block sits between *measure* (ram position `q` and velocity `v` read
//! from the physics engine) and *actuate* (the force `F` applied on the ram joint):
//! `PI(e) → u → F = A1·P1 − A2·P2 → explicit-Euler pressure update`.

/// Parameters of the advancing cylinder (valve, chambers, oil).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RamCylinderParams {
    /// Piston (cap-side) area A1, m².
    pub piston_area_m2: f64,
    /// Annulus (rod-side) area A2, m².
    pub annulus_area_m2: f64,
    /// Supply pressure Ps, Pa.
    pub supply_pa: f64,
    /// Tank pressure Pt, Pa.
    pub tank_pa: f64,
    /// Effective bulk modulus β of the oil, Pa.
    pub bulk_modulus_pa: f64,
    /// Dead volume V0 of each chamber, m³.
    pub dead_volume_m3: f64,
    /// Valve flow gain kq, m³/s/√Pa.
    pub flow_gain: f64,
    /// Cylinder extension at ram position q = 0, m (`y_cyl = offset + q`).
    pub extension_offset_m: f64,
    /// Initial cap-side pressure P1(0), Pa; P2(0) = P1(0)·A1/A2 so that F(0) = 0.
    pub initial_cap_pa: f64,
}

impl Default for RamCylinderParams {
    /// The benchmark cylinder: A1 = 0.0154 m², A2 = 0.0083 m², Ps = 31.5 MPa, Pt = 0,
    /// β = 7e8 Pa, V0 = 0.02 m³, kq = 5e-7 m³/s/√Pa, y_cyl = 0.7 m + q, P1(0) = 2 MPa.
    fn default() -> Self {
        Self {
            piston_area_m2: 0.0154,
            annulus_area_m2: 0.0083,
            supply_pa: 31.5e6,
            tank_pa: 0.0,
            bulk_modulus_pa: 7e8,
            dead_volume_m3: 0.02,
            flow_gain: 5e-7,
            extension_offset_m: 0.7,
            initial_cap_pa: 2e6,
        }
    }
}

/// Chamber pressures of one cylinder (its whole run-time state).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RamCylinder {
    /// Cap-side pressure P1, Pa.
    pub cap_pa: f64,
    /// Rod-side pressure P2, Pa.
    pub rod_pa: f64,
}

/// `sign(x)·√|x|`, the valve's orifice law.
fn signed_sqrt(x: f64) -> f64 {
    x.signum() * x.abs().sqrt()
}

impl RamCylinder {
    /// The initial state: P1 = P1(0), P2 = P1·A1/A2, so the ram force starts at zero.
    pub fn new(params: &RamCylinderParams) -> Self {
        Self {
            cap_pa: params.initial_cap_pa,
            rod_pa: params.initial_cap_pa * params.piston_area_m2 / params.annulus_area_m2,
        }
    }

    /// Ram force `F = A1·P1 − A2·P2`, N (positive extends the cylinder).
    pub fn force_n(&self, params: &RamCylinderParams) -> f64 {
        params.piston_area_m2 * self.cap_pa - params.annulus_area_m2 * self.rod_pa
    }

    /// One explicit-Euler step of the chamber pressures.
    ///
    /// Valve flows (signed square roots), for `u ≥ 0`:
    /// `Q1 = kq·u·√(Ps − P1)`, `Q2 = kq·u·√(P2 − Pt)`; for `u < 0`:
    /// `Q1 = kq·u·√(P1 − Pt)`, `Q2 = kq·u·√(Ps − P2)`.
    /// Continuity, with `y = offset + q`:
    /// `P1 += dt·β/(V0 + A1·y)·(Q1 − A1·v)`, `P2 += dt·β/(V0 − A2·y)·(−Q2 + A2·v)`,
    /// then both are clipped to [0, 1.1·Ps].
    ///
    /// `valve` is the spool command u ∈ [−1, 1], `ram_m` and `ram_m_per_s` the ram position q
    /// and velocity v, `dt_s` the step.
    pub fn step(
        &mut self,
        params: &RamCylinderParams,
        valve: f64,
        ram_m: f64,
        ram_m_per_s: f64,
        dt_s: f64,
    ) {
        let p = params;
        let (q1, q2) = if valve >= 0.0 {
            (
                p.flow_gain * valve * signed_sqrt(p.supply_pa - self.cap_pa),
                p.flow_gain * valve * signed_sqrt(self.rod_pa - p.tank_pa),
            )
        } else {
            (
                p.flow_gain * valve * signed_sqrt(self.cap_pa - p.tank_pa),
                p.flow_gain * valve * signed_sqrt(p.supply_pa - self.rod_pa),
            )
        };
        let extension_m = p.extension_offset_m + ram_m;
        let cap_volume_m3 = p.dead_volume_m3 + p.piston_area_m2 * extension_m;
        let rod_volume_m3 = p.dead_volume_m3 - p.annulus_area_m2 * extension_m;
        let max_pa = 1.1 * p.supply_pa;
        self.cap_pa +=
            dt_s * p.bulk_modulus_pa / cap_volume_m3 * (q1 - p.piston_area_m2 * ram_m_per_s);
        self.rod_pa +=
            dt_s * p.bulk_modulus_pa / rod_volume_m3 * (-q2 + p.annulus_area_m2 * ram_m_per_s);
        self.cap_pa = self.cap_pa.clamp(0.0, max_pa);
        self.rod_pa = self.rod_pa.clamp(0.0, max_pa);
    }
}

/// PI position loop with conditional integration (anti-windup).
///
/// `u = clip(kp·e + ki·∫e, −1, 1)`; the integral only accumulates (`∫e += e·dt`) on steps where
/// `kp·e + ki·∫e` lies strictly inside (−1, 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RamPi {
    /// Proportional gain kp, 1/m (benchmark: 20).
    pub kp_per_m: f64,
    /// Integral gain ki, 1/(m·s) (benchmark: 2).
    pub ki_per_m_s: f64,
    /// The accumulated ∫e, m·s.
    pub integral_m_s: f64,
}

impl Default for RamPi {
    fn default() -> Self {
        Self {
            kp_per_m: 20.0,
            ki_per_m_s: 2.0,
            integral_m_s: 0.0,
        }
    }
}

impl RamPi {
    /// The valve command for position error `error_m = r − q`; advances the integral by `dt_s`
    /// unless the output saturates.
    pub fn update(&mut self, error_m: f64, dt_s: f64) -> f64 {
        let raw = self.kp_per_m * error_m + self.ki_per_m_s * self.integral_m_s;
        if raw.abs() < 1.0 {
            self.integral_m_s += error_m * dt_s;
        }
        raw.clamp(-1.0, 1.0)
    }
}

/// The benchmark's ram reference `r(t) = −0.6·min(t/6, 1)`, m: a 0.6 m pull over 6 s, then hold.
pub fn ram_reference_m(time_s: f64) -> f64 {
    -0.6 * (time_s / 6.0).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn initial_force_is_zero() {
        let p = RamCylinderParams::default();
        assert!(RamCylinder::new(&p).force_n(&p).abs() < 1e-6);
    }

    #[test]
    fn blocked_ram_pulls_when_valve_negative() {
        let p = RamCylinderParams::default();
        let mut c = RamCylinder::new(&p);
        for _ in 0..100 {
            c.step(&p, -1.0, 0.0, 0.0, 1e-3);
        }
        assert!(c.force_n(&p) < -1e4);
    }
}

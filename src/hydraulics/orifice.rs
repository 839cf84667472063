//! Turbulent orifice flow with a laminar region near zero pressure drop (paper eq 2).

/// The laminar region of the orifice law: below the drop Δp_lam the flow is linear in Δp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaminarRegion {
    /// Δp_lam [Pa].
    drop_pa: f64,
    /// 1/√Δp_lam, the slope of the linear law [1/√Pa].
    slope_per_sqrt_pa: f64,
}

impl LaminarRegion {
    /// The region below `drop_pa` [Pa] (> 0); its slope is worked out once here, so that
    /// [`Self::root`] multiplies where it would otherwise divide and take a square root.
    #[inline]
    pub fn new(drop_pa: f64) -> Self {
        Self {
            drop_pa,
            slope_per_sqrt_pa: 1.0 / drop_pa.sqrt(),
        }
    }

    /// Signed square root √|Δp|·sign(Δp), replaced by the linear law Δp/√Δp_lam for
    /// |Δp| < Δp_lam.
    ///
    /// The two branches meet at |Δp| = Δp_lam, so the flow is continuous and Lipschitz (slope
    /// 1/√Δp_lam) instead of having the infinite slope of √Δp at zero drop — which would make
    /// the chamber equations infinitely stiff when a valve port is nearly balanced.
    ///
    /// `dp_pa` in Pa; returns √Pa.
    #[inline]
    pub fn root(&self, dp_pa: f64) -> f64 {
        let magnitude = dp_pa.abs();
        if magnitude >= self.drop_pa {
            magnitude.sqrt().copysign(dp_pa)
        } else {
            dp_pa * self.slope_per_sqrt_pa
        }
    }
}

/// The regularised square roots (r_1, r_2) of the two metering drops of a critically lapped
/// 4/3 valve at opening `u_v` [V] (eq 2 generalised to a non-zero return pressure):
///
/// u ≥ 0: r_1 = r(P_s − P1), r_2 = r(P2 − P_r);  u < 0: r_1 = r(P1 − P_r), r_2 = r(P_s − P2)
///
/// with r = [`LaminarRegion::root`]. The port flows are Q1 = k_t·u·r_1 and Q2 = k_t·u·r_2. In √Pa.
#[inline]
pub fn port_roots(
    u_v: f64,
    cap_pa: f64,
    rod_pa: f64,
    supply_pa: f64,
    return_pa: f64,
    laminar: LaminarRegion,
) -> (f64, f64) {
    let (dp1, dp2) = if u_v >= 0.0 {
        (supply_pa - cap_pa, rod_pa - return_pa)
    } else {
        (cap_pa - return_pa, supply_pa - rod_pa)
    };
    (laminar.root(dp1), laminar.root(dp2))
}

/// Port flows (Q1 into the cap side, Q2 out of the rod side) of a critically lapped 4/3 valve
/// driven at `u_v` volts, eq 2 generalised to a non-zero return pressure:
///
/// u ≥ 0: Q1 = k_t·u·√(P_s − P1),  Q2 = k_t·u·√(P2 − P_r)
/// u < 0: Q1 = k_t·u·√(P1 − P_r),  Q2 = k_t·u·√(P_s − P2)
///
/// Returns (Q1, Q2) in m³/s.
#[inline]
pub fn valve_flows_m3_s(
    gain_m3_per_s_v_sqrt_pa: f64,
    u_v: f64,
    cap_pa: f64,
    rod_pa: f64,
    supply_pa: f64,
    return_pa: f64,
    laminar: LaminarRegion,
) -> (f64, f64) {
    let (r1, r2) = port_roots(u_v, cap_pa, rod_pa, supply_pa, return_pa, laminar);
    let k = gain_m3_per_s_v_sqrt_pa * u_v;
    (k * r1, k * r2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn continuous_at_the_laminar_boundary() {
        let lam = 1.0e5;
        let region = LaminarRegion::new(lam);
        let below = region.root(lam * (1.0 - 1e-12));
        let above = region.root(lam * (1.0 + 1e-12));
        assert!((below - above).abs() < 1e-6);
        assert_eq!(region.root(-4.0e6), -2000.0);
        assert_eq!(region.root(0.0), 0.0);
        assert!((region.root(-0.5 * lam) + 0.5 * lam.sqrt()).abs() < 1e-9);
    }
}

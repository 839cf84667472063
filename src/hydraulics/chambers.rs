//! Chamber pressure dynamics of the asymmetric cylinder (paper eq 3) and the valve (x_v = k_v·u,
//! optional first-order lag).

use super::orifice::{port_roots, valve_flows_m3_s, LaminarRegion};
use super::params::CylinderParams;

/// Pressures in the two chambers [Pa].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChamberPressures {
    /// Cap-side pressure P1 [Pa].
    pub cap_pa: f64,
    /// Rod-side pressure P2 [Pa].
    pub rod_pa: f64,
}

impl ChamberPressures {
    /// Hydraulic force on the rod, A1·P1 − A2·P2 [N].
    #[inline]
    pub fn force_n(&self, p: &CylinderParams) -> f64 {
        p.piston_area_m2 * self.cap_pa - p.annulus_area_m2 * self.rod_pa
    }

    /// Both pressures held within [P_r, P_s] (Assumption 1; stands in for cavitation and relief).
    #[inline]
    pub fn clamped(self, p: &CylinderParams) -> Self {
        Self {
            cap_pa: self
                .cap_pa
                .clamp(p.return_pressure_pa, p.supply_pressure_pa),
            rod_pa: self
                .rod_pa
                .clamp(p.return_pressure_pa, p.supply_pressure_pa),
        }
    }

    /// Pressures that hold a force `force_n` at rest with the same flow-matched relation as
    /// a moving extension: P2 = n²(P_s − P1) (from Q2/Q1 = n, eq 7). Used for initial states.
    pub fn balanced(p: &CylinderParams, force_n: f64) -> Self {
        let n = p.area_ratio();
        let a1 = p.piston_area_m2;
        let a2 = p.annulus_area_m2;
        let cap = (force_n + a2 * n * n * p.supply_pressure_pa) / (a1 + a2 * n * n);
        Self {
            cap_pa: cap,
            rod_pa: n * n * (p.supply_pressure_pa - cap),
        }
        .clamped(p)
    }
}

/// Oil stiffness per chamber volume, (β/V1, β/V2) with V1 = V01 + A1·y, V2 = V02 − A2·y, at
/// rod position `y_m` [m], in Pa/m³ (two divisions side by side: the position reaches the
/// pressures, and through them the next velocity, sooner than through one division by V1·V2).
#[inline]
fn stiffness_per_volume(p: &CylinderParams, y_m: f64) -> (f64, f64) {
    (
        p.bulk_modulus_pa / p.cap_volume_m3(y_m),
        p.bulk_modulus_pa / p.rod_volume_m3(y_m),
    )
}

/// Rates of change of the chamber pressures, eq 3 (modelling errors Δ1 = Δ2 = 0):
///
/// dP1/dt = β/(V01 + A1·y)·(Q1 − A1·ẏ − C_t·(P1 − P2))
/// dP2/dt = β/(V02 − A2·y)·(−Q2 + A2·ẏ + C_t·(P1 − P2))
///
/// Inputs: rod position `y_m` [m], velocity `v_m_s` [m/s], valve opening `u_v` [V] (already
/// saturated and lagged), the pressures. Returns (dP1/dt, dP2/dt) in Pa/s.
///
/// Blocked-rod equilibrium (ẏ = 0, u > 0): only the leakage flows, so
/// k_t·u·r(P_s − P1) = C_t·(P1 − P2) = k_t·u·r(P2 − P_r) with r the regularised square root;
/// hence P1 = P_s − x and P2 = P_r + x, where x solves k_t·u·r(x) = C_t·(P_s − P_r − 2x)
/// (x → 0 as C_t → 0: the cap side reaches supply pressure, the rod side tank pressure).
#[inline]
pub fn pressure_rates_pa_s(
    p: &CylinderParams,
    y_m: f64,
    v_m_s: f64,
    u_v: f64,
    pressures: ChamberPressures,
) -> (f64, f64) {
    let (q1, q2) = valve_flows_m3_s(
        p.valve_gain_m3_per_s_v_sqrt_pa,
        u_v,
        pressures.cap_pa,
        pressures.rod_pa,
        p.supply_pressure_pa,
        p.return_pressure_pa,
        p.laminar_region(),
    );
    let leak = p.leakage_m3_per_s_pa * (pressures.cap_pa - pressures.rod_pa);
    let (beta_v1, beta_v2) = stiffness_per_volume(p, y_m);
    let dp1 = beta_v1 * (q1 - p.piston_area_m2 * v_m_s - leak);
    let dp2 = beta_v2 * (-q2 + p.annulus_area_m2 * v_m_s + leak);
    (dp1, dp2)
}

/// The valve: saturation |u| ≤ u_max, then x_v = k_v·u either at once (τ = 0, the paper's
/// approximation) or through a first-order lag τ·du_v/dt = sat(u) − u_v.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Valve {
    /// Effective spool opening, expressed as the command it follows [V].
    pub opening_v: f64,
}

impl Valve {
    /// Saturated command [V].
    #[inline]
    pub fn saturate(p: &CylinderParams, command_v: f64) -> f64 {
        if command_v.is_nan() {
            return 0.0;
        }
        command_v.clamp(-p.command_limit_v, p.command_limit_v)
    }

    /// Weight of the new command in one backward-Euler step of the lag over `dt_s`
    /// (u_v ← u_v + w·(u − u_v); w = 1 without lag), stable for any step.
    #[inline]
    pub fn lag_weight(p: &CylinderParams, dt_s: f64) -> f64 {
        if p.valve_time_constant_s > 0.0 {
            dt_s / (p.valve_time_constant_s + dt_s)
        } else {
            1.0
        }
    }
}

/// A leg's yield (pressure-relief) valve on its cap side: closed below the cracking pressure
/// P_y, above it relieving to tank along the linear flow–pressure characteristic
/// Q_y = g·(P1 − P_y) [m³/s], g = Q_rated/ΔP_band: at rated flow the pressure stands ΔP_band
/// above cracking.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct YieldValve {
    /// Cracking pressure P_y [Pa].
    pub cracking_pa: f64,
    /// Flow gradient g [m³/(s·Pa)].
    pub flow_gradient_m3_s_pa: f64,
}

/// How the chamber pressures are bounded.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum ChamberLimits {
    /// Both held within [P_r, P_s]: the paper's Assumption 1, kept for its cylinder cases.
    Clamped,
    /// The physics of a locked chamber: it compresses with its oil and may rise above supply;
    /// an anti-cavitation check valve refills each chamber from tank, so neither falls below
    /// P_r; where a yield valve is fitted, it relieves the cap side above P_y; where the rod
    /// side's line has a relief (a leg's rod side is not locked by a check valve: its line
    /// relieves at the supply's setting), the rod side is held at or below it.
    Physical {
        /// The cap side's yield valve, if fitted.
        yield_valve: Option<YieldValve>,
        /// The rod side's relief pressure [Pa], if its line has one.
        rod_relief_pa: Option<f64>,
    },
}

impl ChamberLimits {
    /// Bound the pressures after an explicit step; `c1` is that step's h·β/V1 [Pa/m³]. The
    /// yield valve's relief is taken implicitly: P1 ← (P1 + c1·g·P_y)/(1 + c1·g), stable for any
    /// step and exact for a linear characteristic over it.
    #[inline(always)]
    fn bound(&self, p: &CylinderParams, c1: f64, pressures: ChamberPressures) -> ChamberPressures {
        match self {
            Self::Clamped => pressures.clamped(p),
            Self::Physical {
                yield_valve,
                rod_relief_pa,
            } => {
                let mut cap_pa = pressures.cap_pa;
                if let Some(y) = yield_valve {
                    if cap_pa > y.cracking_pa {
                        let k = c1 * y.flow_gradient_m3_s_pa;
                        cap_pa = (cap_pa + k * y.cracking_pa) / (1.0 + k);
                    }
                }
                let rod_pa = match rod_relief_pa {
                    Some(r) => pressures.rod_pa.min(*r),
                    None => pressures.rod_pa,
                };
                ChamberPressures {
                    cap_pa: cap_pa.max(p.return_pressure_pa),
                    rod_pa: rod_pa.max(p.return_pressure_pa),
                }
            }
        }
    }
}

/// What every chamber sub-step of one interval shares, worked out once per interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChamberStep {
    /// Sub-step h [s].
    pub dt_s: f64,
    /// h·β [Pa·s].
    pub dt_bulk_modulus_pa_s: f64,
    /// [`Valve::lag_weight`] for h.
    pub lag_weight: f64,
    /// The orifice law's laminar region.
    pub laminar: LaminarRegion,
    /// How the pressures are bounded ([`ChamberLimits::Clamped`] unless set).
    pub limits: ChamberLimits,
}

impl ChamberStep {
    /// The constants of sub-steps of `dt_s` for the cylinder `p` whose orifices have the
    /// laminar region `laminar` ([`CylinderParams::laminar_region`]).
    #[inline]
    pub fn new(p: &CylinderParams, dt_s: f64, laminar: LaminarRegion) -> Self {
        Self {
            dt_s,
            dt_bulk_modulus_pa_s: dt_s * p.bulk_modulus_pa,
            lag_weight: Valve::lag_weight(p, dt_s),
            laminar,
            limits: ChamberLimits::Clamped,
        }
    }

    /// The same with the pressures bounded by `limits`.
    #[inline]
    pub fn with_limits(mut self, limits: ChamberLimits) -> Self {
        self.limits = limits;
        self
    }
}

/// One sub-step of `step.dt_s` of the valve and both chambers with the rod at `y_m` moving at
/// `v_m_s`: the opening follows the saturated command `u_sat` with weight `step.lag_weight`
/// ([`Valve::lag_weight`]), then the pressures take an explicit step of eq 3 and are bounded
/// by `step.limits` (held in [P_r, P_s] for the paper's cases). Shared by the standalone plant
/// and the engine-driven force element.
///
/// The step is eq 3 as in [`pressure_rates_pa_s`], arranged for the chain of dependent
/// operations from one sub-step to the next: with c_i = (h·β)/V_i and k = k_t·u_v,
/// P1 ← P1 − c_1·(A1·ẏ + C_t·(P1 − P2)) + (c_1·k)·r_1 and
/// P2 ← P2 + c_2·(A2·ẏ + C_t·(P1 − P2)) − (c_2·k)·r_2, so only one multiply and one add
/// follow each square root r_i.
#[inline(always)]
pub fn substep_valve_and_chambers(
    p: &CylinderParams,
    y_m: f64,
    v_m_s: f64,
    u_sat: f64,
    step: &ChamberStep,
    (opening_v, pressures): (&mut f64, &mut ChamberPressures),
) {
    *opening_v += step.lag_weight * (u_sat - *opening_v);
    let u_v = *opening_v;
    let (cap_pa, rod_pa) = (pressures.cap_pa, pressures.rod_pa);
    let (r1, r2) = port_roots(
        u_v,
        cap_pa,
        rod_pa,
        p.supply_pressure_pa,
        p.return_pressure_pa,
        step.laminar,
    );
    // (h·β)/V_i as in `stiffness_per_volume`, with h·β taken once per interval
    let c1 = step.dt_bulk_modulus_pa_s / p.cap_volume_m3(y_m);
    let c2 = step.dt_bulk_modulus_pa_s / p.rod_volume_m3(y_m);
    let k = p.valve_gain_m3_per_s_v_sqrt_pa * u_v;
    let leak = p.leakage_m3_per_s_pa * (cap_pa - rod_pa);
    let cap_base = cap_pa - c1 * (p.piston_area_m2 * v_m_s + leak);
    let rod_base = rod_pa + c2 * (p.annulus_area_m2 * v_m_s + leak);
    *pressures = step.limits.bound(
        p,
        c1,
        ChamberPressures {
            cap_pa: cap_base + (c1 * k) * r1,
            rod_pa: rod_base - (c2 * k) * r2,
        },
    );
}

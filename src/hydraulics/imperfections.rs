//! The imperfections of a real rig that the paper's plant leaves out, together: the valve's
//! hysteresis, dead band and per-direction gain ([`ValveImperfections`]), the seals' Stribeck
//! friction ([`StribeckFriction`]) and the supply's ripple ([`SupplyRipple`]). With the valve
//! lag (`plant.valve_time_constant_s`) and the sensor's noise and quantisation they make the
//! realistic rig (`assets/scenarios/paper-rig-real.toml`). Every one is off unless a scenario's
//! `[imperfections]` turns it on, and a plant without them takes the paper's sub-step
//! ([`super::cylinder`]), so the paper's cases are unchanged to the bit.
//!
//! The realistic sub-step of length h from t (same order as the paper's: valve, pressures with
//! the old velocity, velocity with the new pressures, position):
//! 1. the valve chain of [`super::valve_imperfections`]: hysteresis w, lag x, dead band u_e,
//!    the gain k of u_e's direction;
//! 2. eq 3 with the supply P_s(t + h/2) and k: P1 ← P1 + c1·(k·u_e·r_1 − A1·ẏ − C_t·(P1 − P2)),
//!    P2 ← P2 − c2·(k·u_e·r_2 − A2·ẏ − C_t·(P1 − P2)), c_i = h·β/V_i, both held in
//!    [P_r, P_s + |A|];
//! 3. m·ÿ = A1P1 − A2P2 − b·ẏ + F_load(ẏ, t) + F_seal(ẏ, P1 + P2) + F_stop, explicit in ẏ;
//! 4. y ← y + h·ẏ.

pub use super::friction::StribeckFriction;
pub use super::supply::SupplyRipple;
pub use super::valve_imperfections::ValveImperfections;
use serde::Serialize;

/// The realistic rig's settings (all off by default).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct RigImperfections {
    /// The valve's hysteresis, dead band and per-direction gain.
    pub valve: ValveImperfections,
    /// Stribeck seal friction, where modelled (`None`: only the loads' tanh friction).
    pub seal_friction: Option<StribeckFriction>,
    /// Supply ripple.
    pub supply_ripple: SupplyRipple,
}

impl RigImperfections {
    /// Whether nothing is turned on (the paper's plant).
    pub fn is_none(&self) -> bool {
        self.valve.is_none()
            && self.seal_friction.is_none()
            && self.supply_ripple.amplitude_pa == 0.0
    }
}

use super::chambers::{ChamberPressures, Valve};
use super::cylinder::{CylinderPlant, CylinderState};
use super::orifice::{port_roots, LaminarRegion};
use super::params::CylinderParams;
use crate::load::FrictionLoad;

/// What the realistic sub-steps of one interval share.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RealStep {
    /// Sub-step h [s].
    pub dt_s: f64,
    /// h·β [Pa·s].
    pub dt_bulk_modulus_pa_s: f64,
    /// The lag's weight for h ([`Valve::lag_weight`]).
    pub lag_weight: f64,
    /// h/m [s/kg].
    pub dt_over_mass_s_kg: f64,
    /// The orifices' laminar region.
    pub laminar: LaminarRegion,
}

impl RealStep {
    pub(crate) fn new(p: &CylinderParams, dt_s: f64) -> Self {
        Self {
            dt_s,
            dt_bulk_modulus_pa_s: dt_s * p.bulk_modulus_pa,
            lag_weight: Valve::lag_weight(p, dt_s),
            dt_over_mass_s_kg: dt_s / p.mass_kg,
            laminar: p.laminar_region(),
        }
    }
}

/// The valve chain's effective opening u_e [V] and its gain k [m³/(s·V·√Pa)] for the opening
/// (lag state) `opening_v`.
#[inline]
pub(crate) fn effective_valve(
    p: &CylinderParams,
    imp: &RigImperfections,
    opening_v: f64,
) -> (f64, f64) {
    let u_e = imp.valve.effective_opening_v(opening_v);
    (
        u_e,
        imp.valve
            .gain_m3_per_s_v_sqrt_pa(p.valve_gain_m3_per_s_v_sqrt_pa, u_e),
    )
}

/// One realistic sub-step from `t_s` (see the module doc): `hysteresis_v` is the play
/// operator's output, `u_sat` the saturated command [V], `disturbance_n` the load's
/// time-varying force at the sub-step's midpoint [N].
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn substep(
    p: &CylinderParams,
    imp: &RigImperfections,
    step: &RealStep,
    s: &mut CylinderState,
    hysteresis_v: &mut f64,
    t_s: f64,
    u_sat: f64,
    load: &FrictionLoad,
    disturbance_n: f64,
) {
    let h = step.dt_s;
    // 1. valve chain
    *hysteresis_v = imp.valve.hysteresis_output_v(*hysteresis_v, u_sat);
    s.valve_opening_v += step.lag_weight * (*hysteresis_v - s.valve_opening_v);
    let (u_e, k) = effective_valve(p, imp, s.valve_opening_v);
    // 2. chambers, eq 3 with the rippled supply
    let supply_pa = p.supply_pressure_pa + imp.supply_ripple.offset_pa(t_s + 0.5 * h);
    let ceiling_pa = p.supply_pressure_pa + imp.supply_ripple.amplitude_pa.abs();
    let ChamberPressures { cap_pa, rod_pa } = s.pressures;
    let (r1, r2) = port_roots(
        u_e,
        cap_pa,
        rod_pa,
        supply_pa,
        p.return_pressure_pa,
        step.laminar,
    );
    let v = s.velocity_m_s;
    let c1 = step.dt_bulk_modulus_pa_s / p.cap_volume_m3(s.position_m);
    let c2 = step.dt_bulk_modulus_pa_s / p.rod_volume_m3(s.position_m);
    let leak = p.leakage_m3_per_s_pa * (cap_pa - rod_pa);
    let q = k * u_e;
    s.pressures = ChamberPressures {
        cap_pa: (cap_pa + c1 * (q * r1 - p.piston_area_m2 * v - leak))
            .clamp(p.return_pressure_pa, ceiling_pa),
        rod_pa: (rod_pa - c2 * (q * r2 - p.annulus_area_m2 * v - leak))
            .clamp(p.return_pressure_pa, ceiling_pa),
    };
    // 3. rod
    let force_n = rod_force_n(p, imp, s, load, disturbance_n);
    s.velocity_m_s = v + step.dt_over_mass_s_kg * force_n;
    // 4. position
    s.position_m += h * s.velocity_m_s;
}

/// The net force on the rod with the seal friction: A1P1 − A2P2 − b·ẏ + F_load + F_seal +
/// F_stop [N], at the state `s` with the load's time-varying part `disturbance_n`.
#[inline]
pub(crate) fn rod_force_n(
    p: &CylinderParams,
    imp: &RigImperfections,
    s: &CylinderState,
    load: &FrictionLoad,
    disturbance_n: f64,
) -> f64 {
    let v = s.velocity_m_s;
    let seal_n = imp.seal_friction.map_or(0.0, |f| {
        f.force_n(v, s.pressures.cap_pa + s.pressures.rod_pa)
    });
    s.pressures.force_n(p) - p.viscous_damping_n_s_per_m * v
        + load.friction_force_n(v)
        + seal_n
        + disturbance_n
        + CylinderPlant::end_stop_force_n(p, s.position_m, v)
}

/// ÿ and y⃛ of the realistic plant at `t_s` [m/s², m/s³]: eq 1's derivative with the valve's
/// effective opening and gain, the rippled supply, and the seal friction's slopes in ẏ (taken
/// by a central difference) and in the pressures.
pub(crate) fn acceleration_and_jerk(
    p: &CylinderParams,
    imp: &RigImperfections,
    s: &CylinderState,
    t_s: f64,
    load: &FrictionLoad,
) -> (f64, f64) {
    let l = load.sample(t_s, s.velocity_m_s);
    let a = rod_force_n(p, imp, s, load, l.disturbance_n) / p.mass_kg;
    let (u_e, k) = effective_valve(p, imp, s.valve_opening_v);
    let mut q = *p;
    q.valve_gain_m3_per_s_v_sqrt_pa = k;
    q.supply_pressure_pa += imp.supply_ripple.offset_pa(t_s);
    let (dp1, dp2) =
        super::chambers::pressure_rates_pa_s(&q, s.position_m, s.velocity_m_s, u_e, s.pressures);
    let seal_rate_n_s = imp.seal_friction.map_or(0.0, |f| {
        let sum = s.pressures.cap_pa + s.pressures.rod_pa;
        let dv = 1e-6;
        let slope = (f.force_n(s.velocity_m_s + dv, sum) - f.force_n(s.velocity_m_s - dv, sum))
            / (2.0 * dv);
        let dsum = 1.0;
        let per_pa =
            (f.force_n(s.velocity_m_s, sum + dsum) - f.force_n(s.velocity_m_s, sum)) / dsum;
        slope * a + per_pa * (dp1 + dp2)
    });
    let jerk = (p.piston_area_m2 * dp1 - p.annulus_area_m2 * dp2 - p.viscous_damping_n_s_per_m * a
        + l.rate_n_s(a)
        + seal_rate_n_s)
        / p.mass_kg;
    (a, jerk)
}

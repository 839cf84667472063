//! The standalone valve-controlled cylinder: rod load dynamics (eq 1) + chambers (eq 3) + valve,
//! integrated at a fixed sub-step.
//!
//! Integrator: semi-implicit (symplectic) Euler. Per sub-step h: the valve opening moves first
//! (backward Euler on its lag, stable for any h), then the pressures with the old velocity,
//! then the velocity with the new pressures, then the position with the new velocity. On the
//! oil-spring/mass oscillator (P ↔ ẏ) this ordering neither adds nor removes energy, so the
//! lightly damped hydraulic mode of a 12 t load is neither damped away nor excited by the
//! integrator; it needs one evaluation of the flows and of the friction per sub-step. The
//! time-varying disturbance is sampled at each sub-step's midpoint.

use super::chambers::{
    pressure_rates_pa_s, substep_valve_and_chambers, ChamberPressures, ChamberStep, Valve,
};
use super::imperfections::{self, RealStep, RigImperfections};
use super::orifice::LaminarRegion;
use super::params::CylinderParams;
use crate::load::{DisturbanceSampler, FrictionLoad};

/// The plant's continuous state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CylinderState {
    /// Rod position y [m] (0 = fully retracted).
    pub position_m: f64,
    /// Rod velocity ẏ [m/s].
    pub velocity_m_s: f64,
    /// Chamber pressures [Pa].
    pub pressures: ChamberPressures,
    /// Valve opening (lagged command) [V].
    pub valve_opening_v: f64,
}

/// What a sub-step of length h needs beyond the state, fixed over an interval: divisions taken
/// once instead of once per sub-step.
#[derive(Debug, Clone, Copy)]
struct RodConstants {
    /// The chambers' constants for h, h among them.
    chambers: ChamberStep,
    /// h/m [s/kg].
    dt_over_mass_s_kg: f64,
    /// −2/v_s, the factor of |ẏ| in the exponent of the friction's tanh [s/m].
    tanh_exponent_s_m: f64,
    /// h·F_c/m, the velocity change full friction causes in one sub-step [m/s].
    friction_dv_m_s: f64,
}

impl RodConstants {
    fn new(p: &CylinderParams, fixed: &FixedConstants, load: &FrictionLoad, dt_s: f64) -> Self {
        let dt_over_mass_s_kg = dt_s * fixed.inv_mass_per_kg;
        Self {
            chambers: ChamberStep::new(p, dt_s, fixed.laminar),
            dt_over_mass_s_kg,
            tanh_exponent_s_m: -2.0 * (1.0 / load.friction_velocity_m_s),
            friction_dv_m_s: dt_over_mass_s_kg * load.friction_n,
        }
    }
}

/// What the sub-steps need of the parameters alone, worked out when the plant is made.
#[derive(Debug, Clone, Copy)]
struct FixedConstants {
    /// 1/m [1/kg].
    inv_mass_per_kg: f64,
    /// The orifices' laminar region.
    laminar: LaminarRegion,
}

impl FixedConstants {
    fn new(p: &CylinderParams) -> Self {
        Self {
            inv_mass_per_kg: 1.0 / p.mass_kg,
            laminar: p.laminar_region(),
        }
    }
}

/// A single cylinder with its parameters and state.
#[derive(Debug, Clone)]
pub struct CylinderPlant {
    /// Physical parameters, fixed for the plant's life (see [`Self::params`]).
    params: CylinderParams,
    /// What the sub-steps need of `params` alone.
    fixed: FixedConstants,
    /// Current state.
    pub state: CylinderState,
    /// The disturbance phasor's rotation per sub-step, kept across intervals: (ω·h, sin ω·h,
    /// cos ω·h) of the last interval.
    disturbance_rotation: (f64, f64, f64),
    /// The realistic rig's imperfections, where any is on (`None`: the paper's plant and its
    /// sub-step, unchanged).
    imperfections: Option<RigImperfections>,
    /// The valve's hysteresis (play) output [V] (0 without imperfections).
    hysteresis_v: f64,
}

impl CylinderPlant {
    /// A plant at rest at `position_m` whose pressures hold the force `force_n` (0 for an
    /// unloaded rod) with the flow-matched pressure split of eq 7.
    pub fn at_rest(params: CylinderParams, position_m: f64, force_n: f64) -> Self {
        Self {
            params,
            fixed: FixedConstants::new(&params),
            state: CylinderState {
                position_m,
                velocity_m_s: 0.0,
                pressures: ChamberPressures::balanced(&params, force_n),
                valve_opening_v: 0.0,
            },
            disturbance_rotation: (f64::NAN, 0.0, 1.0),
            imperfections: None,
            hysteresis_v: 0.0,
        }
    }

    /// The same plant with the realistic rig's imperfections `imp` (none turned on: the
    /// paper's plant, bit for bit).
    pub fn with_imperfections(mut self, imp: RigImperfections) -> Self {
        self.imperfections = (!imp.is_none()).then_some(imp);
        self
    }

    /// Set the valve's hysteresis (play) output [V], for a plant started mid-run (no effect
    /// without imperfections).
    pub fn set_hysteresis_output_v(&mut self, w_v: f64) {
        self.hysteresis_v = w_v;
    }

    /// The imperfections in effect, if any.
    pub fn imperfections(&self) -> Option<&RigImperfections> {
        self.imperfections.as_ref()
    }

    /// The opening the metering edges see [V]: the lagged opening after any dead band (the
    /// lagged opening itself without imperfections).
    pub fn effective_opening_v(&self) -> f64 {
        match &self.imperfections {
            Some(imp) => imp.valve.effective_opening_v(self.state.valve_opening_v),
            None => self.state.valve_opening_v,
        }
    }

    /// The supply pressure the valve sees at `t_s`, with any ripple [Pa].
    pub fn supply_pressure_pa(&self, t_s: f64) -> f64 {
        self.params.supply_pressure_pa
            + self
                .imperfections
                .map_or(0.0, |i| i.supply_ripple.offset_pa(t_s))
    }

    /// The plant's physical parameters.
    pub fn params(&self) -> &CylinderParams {
        &self.params
    }

    /// End-stop force [N]: a stiff, damped contact that only pushes (no sticking), active
    /// outside [y_min, y_max].
    #[inline]
    pub fn end_stop_force_n(p: &CylinderParams, y: f64, v: f64) -> f64 {
        if y < p.stroke_min_m {
            let f = p.end_stop_stiffness_n_per_m * (p.stroke_min_m - y)
                - p.end_stop_damping_n_s_per_m * v;
            f.max(0.0)
        } else if y > p.stroke_max_m {
            let f = p.end_stop_stiffness_n_per_m * (y - p.stroke_max_m)
                + p.end_stop_damping_n_s_per_m * v;
            -f.max(0.0)
        } else {
            0.0
        }
    }

    /// Net force on the rod from eq 1: A1P1 − A2P2 − b·ẏ + F_friction + F_disturbance + F_stop [N].
    #[inline]
    fn net_force_n(&self, load: &FrictionLoad, disturbance_n: f64) -> f64 {
        let p = &self.params;
        let s = &self.state;
        s.pressures.force_n(p) - p.viscous_damping_n_s_per_m * s.velocity_m_s
            + load.friction_force_n(s.velocity_m_s)
            + disturbance_n
            + Self::end_stop_force_n(p, s.position_m, s.velocity_m_s)
    }

    /// One sub-step (see the module doc for its order). `rod` holds the quotients the rod
    /// equation needs, taken once per interval; the friction is −F_c·tanh(ẏ/v_s) as in
    /// [`FrictionLoad::friction_force_n`].
    #[inline(always)]
    fn substep(&mut self, rod: &RodConstants, u_sat: f64, disturbance_n: f64) {
        let Self {
            params: p,
            state: s,
            ..
        } = self;
        let dt_s = rod.chambers.dt_s;
        substep_valve_and_chambers(
            p,
            s.position_m,
            s.velocity_m_s,
            u_sat,
            &rod.chambers,
            (&mut s.valve_opening_v, &mut s.pressures),
        );
        let v = s.velocity_m_s;
        let other_n = s.pressures.force_n(p) - p.viscous_damping_n_s_per_m * v
            + disturbance_n
            + Self::end_stop_force_n(p, s.position_m, v);
        // the friction (an exponential and a division) is the longest path from one velocity
        // to the next, so it comes last, as one multiply-subtract: h·F_c/m·tanh(ẏ/v_s), with
        // tanh as in `fast_tanh` and −2/v_s folded into one factor (the same numbers)
        let e = crate::math::exp(v.abs() * rod.tanh_exponent_s_m);
        let tanh = ((1.0 - e) / (1.0 + e)).copysign(v);
        s.velocity_m_s = (v + rod.dt_over_mass_s_kg * other_n) - rod.friction_dv_m_s * tanh;
        s.position_m += dt_s * s.velocity_m_s;
    }

    /// One sub-step of `dt_s` from time `t_s` with the command `command_v` held.
    pub fn step(&mut self, t_s: f64, dt_s: f64, command_v: f64, load: &FrictionLoad) {
        let u = Valve::saturate(&self.params, command_v);
        if let Some(imp) = self.imperfections {
            let step = RealStep::new(&self.params, dt_s);
            let d = load.disturbance_force_n(t_s + 0.5 * dt_s);
            imperfections::substep(
                &self.params,
                &imp,
                &step,
                &mut self.state,
                &mut self.hysteresis_v,
                t_s,
                u,
                load,
                d,
            );
            return;
        }
        let rod = RodConstants::new(&self.params, &self.fixed, load, dt_s);
        let d = load.disturbance_force_n(t_s + 0.5 * dt_s);
        self.substep(&rod, u, d);
    }

    /// Integrate over `duration_s` in equal sub-steps of at most `substep_s`, the command held
    /// (zero-order hold of the D/A output).
    pub fn advance_by(
        &mut self,
        t_s: f64,
        duration_s: f64,
        substep_s: f64,
        command_v: f64,
        load: &FrictionLoad,
    ) {
        Self::advance_together(
            std::slice::from_mut(self),
            std::slice::from_ref(load),
            &[command_v],
            t_s,
            duration_s,
            substep_s,
        );
    }

    /// [`Self::advance_by`] for several independent plants at once (plant i with `loads[i]` and
    /// `commands_v[i]`; the shortest of the three slices counts). Each plant's arithmetic is
    /// exactly that of `advance_by`, but the plants take their sub-steps in lockstep: a
    /// sub-step is a chain of dependent operations (the friction's exponential and division
    /// above all), and interleaving independent chains lets the processor overlap them.
    pub fn advance_together(
        plants: &mut [CylinderPlant],
        loads: &[FrictionLoad],
        commands_v: &[f64],
        t_s: f64,
        duration_s: f64,
        substep_s: f64,
    ) {
        // plants per lockstep group: enough independent chains to fill the out-of-order window
        const GROUP: usize = 4;
        if plants.iter().any(|p| p.imperfections.is_some()) {
            for ((plant, load), &u) in plants.iter_mut().zip(loads).zip(commands_v) {
                if plant.imperfections.is_some() {
                    plant.advance_real(t_s, duration_s, substep_s, u, load);
                } else {
                    Self::advance_together(
                        std::slice::from_mut(plant),
                        std::slice::from_ref(load),
                        &[u],
                        t_s,
                        duration_s,
                        substep_s,
                    );
                }
            }
            return;
        }
        let n = (duration_s / substep_s * (1.0 - 1e-9)).ceil().max(1.0) as usize;
        let h = duration_s / n as f64;
        for ((group, loads), commands_v) in plants
            .chunks_mut(GROUP)
            .zip(loads.chunks(GROUP))
            .zip(commands_v.chunks(GROUP))
        {
            let mut lanes = [None; GROUP];
            for ((lane, plant), (load, &command_v)) in lanes
                .iter_mut()
                .zip(group.iter_mut())
                .zip(loads.iter().zip(commands_v))
            {
                *lane = Some(plant.interval(t_s, h, command_v, load));
            }
            for _ in 0..n {
                for (plant, lane) in group.iter_mut().zip(lanes.iter_mut()) {
                    if let Some((rod, u, disturbance)) = lane {
                        let d = disturbance.next_n();
                        plant.substep(rod, *u, d);
                    }
                }
            }
        }
    }

    /// [`Self::advance_by`] for a plant with imperfections: the realistic sub-step of
    /// [`imperfections`], the same sub-step count and disturbance samples as the paper's.
    fn advance_real(
        &mut self,
        t_s: f64,
        duration_s: f64,
        substep_s: f64,
        command_v: f64,
        load: &FrictionLoad,
    ) {
        let Some(imp) = self.imperfections else {
            return;
        };
        let n = (duration_s / substep_s * (1.0 - 1e-9)).ceil().max(1.0) as usize;
        let h = duration_s / n as f64;
        let u = Valve::saturate(&self.params, command_v);
        let step = RealStep::new(&self.params, h);
        let mut disturbance = load.disturbance_sampler(t_s, h);
        for i in 0..n {
            let d = disturbance.next_n();
            imperfections::substep(
                &self.params,
                &imp,
                &step,
                &mut self.state,
                &mut self.hysteresis_v,
                t_s + i as f64 * h,
                u,
                load,
                d,
            );
        }
    }

    /// What the sub-steps of `h_s` from `t_s` under `command_v` share: the rod constants, the
    /// saturated command and the disturbance sampler.
    fn interval(
        &mut self,
        t_s: f64,
        h_s: f64,
        command_v: f64,
        load: &FrictionLoad,
    ) -> (RodConstants, f64, DisturbanceSampler) {
        let u = Valve::saturate(&self.params, command_v);
        let rod = RodConstants::new(&self.params, &self.fixed, load, h_s);
        let angle_rad = load.disturbance_frequency_rad_s * h_s;
        if self.disturbance_rotation.0 != angle_rad {
            let (sin, cos) = load.disturbance_rotation(h_s);
            self.disturbance_rotation = (angle_rad, sin, cos);
        }
        let (_, sin, cos) = self.disturbance_rotation;
        (rod, u, load.disturbance_sampler_with(t_s, h_s, (sin, cos)))
    }

    /// Current acceleration ÿ [m/s²].
    pub fn acceleration_m_s2(&self, t_s: f64, load: &FrictionLoad) -> f64 {
        if let Some(imp) = &self.imperfections {
            let d = load.disturbance_force_n(t_s);
            return imperfections::rod_force_n(&self.params, imp, &self.state, load, d)
                / self.params.mass_kg;
        }
        self.net_force_n(load, load.disturbance_force_n(t_s)) / self.params.mass_kg
    }

    /// Current jerk y⃛ [m/s³] under the command `command_v`, from the analytic derivative of
    /// eq 1 (end stops excluded): m·y⃛ = A1·dP1/dt − A2·dP2/dt − b·ÿ + dF_load/dt. With a
    /// lagged valve the flows follow its current opening, otherwise the saturated command.
    pub fn jerk_m_s3(&self, t_s: f64, command_v: f64, load: &FrictionLoad) -> f64 {
        self.acceleration_and_jerk(t_s, command_v, load).1
    }

    /// [`Self::acceleration_m_s2`] and [`Self::jerk_m_s3`] together, from one evaluation of the
    /// load (one sin/cos, one tanh).
    pub fn acceleration_and_jerk(
        &self,
        t_s: f64,
        command_v: f64,
        load: &FrictionLoad,
    ) -> (f64, f64) {
        let p = &self.params;
        let s = &self.state;
        if let Some(imp) = &self.imperfections {
            return imperfections::acceleration_and_jerk(p, imp, s, t_s, load);
        }
        let l = load.sample(t_s, s.velocity_m_s);
        let force_n = s.pressures.force_n(p) - p.viscous_damping_n_s_per_m * s.velocity_m_s
            + l.friction_n
            + l.disturbance_n
            + Self::end_stop_force_n(p, s.position_m, s.velocity_m_s);
        let a = force_n / p.mass_kg;
        let opening = if p.valve_time_constant_s > 0.0 {
            s.valve_opening_v
        } else {
            Valve::saturate(p, command_v)
        };
        let (dp1, dp2) = pressure_rates_pa_s(p, s.position_m, s.velocity_m_s, opening, s.pressures);
        let jerk =
            (p.piston_area_m2 * dp1 - p.annulus_area_m2 * dp2 - p.viscous_damping_n_s_per_m * a
                + l.rate_n_s(a))
                / p.mass_kg;
        (a, jerk)
    }
}

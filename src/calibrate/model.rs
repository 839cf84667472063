//! The model `calibrate` fits: the scenario's cylinder ([`CylinderPlant`] with its
//! imperfections, the same code as the simulated rig) with the identified parameters set, driven
//! by the logged commands. A parameter vector θ holds, in this order (see [`Param`]):
//!
//! k_ext, k_ret [m³/(s·V·√Pa)], d [V], τ [s], b [N·s/m], F_0 [N], r_brk [-], C_t [m³/(s·Pa)]
//! and, with pressures, β [Pa].
//!
//! The rest (areas, mass, volumes, supply, hysteresis, the seals' pressure coefficient f and
//! breakaway velocity, the loads) is the nominal scenario's.
//!
//! Simulation is by multiple shooting: the log is cut into segments of `segment_s`, each started
//! from the measured state (position and velocity from a local quadratic fit of the measured
//! position, the measured pressures, the valve's hysteresis and lag run over the commands of
//! the 0.2 s before) and driven open loop by the logged commands, so a small gain error shows
//! as a drift within a segment instead of accumulating over the run.

use super::log::{CylinderLog, RunLog};
use super::smooth::LocalFit;
use crate::hydraulics::imperfections::{RigImperfections, StribeckFriction};
use crate::hydraulics::{ChamberPressures, CylinderParams, CylinderPlant, CylinderState, Valve};
use crate::load::FrictionLoad;
use rayon::prelude::*;

/// One identified parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Param {
    /// Valve flow gain extending k_ext [m³/(s·V·√Pa)].
    ExtensionGain,
    /// Valve flow gain retracting k_ret [m³/(s·V·√Pa)].
    RetractionGain,
    /// Valve dead band half-width d [V].
    DeadBand,
    /// Valve lag τ [s].
    ValveLag,
    /// Viscous damping b [N·s/m].
    ViscousDamping,
    /// Seal preload (Coulomb at zero pressure) F_0 [N].
    SealCoulomb,
    /// Breakaway over Coulomb friction r_brk [-].
    BreakawayRatio,
    /// Internal leakage C_t [m³/(s·Pa)].
    Leakage,
    /// Effective bulk modulus β [Pa].
    BulkModulus,
}

impl Param {
    /// The parameters identified with pressures: those of positions alone, then β.
    pub const WITH_PRESSURES: [Param; 9] = [
        Param::ExtensionGain,
        Param::RetractionGain,
        Param::DeadBand,
        Param::ValveLag,
        Param::ViscousDamping,
        Param::SealCoulomb,
        Param::BreakawayRatio,
        Param::Leakage,
        Param::BulkModulus,
    ];

    /// The parameters identified from positions alone (all but β).
    pub fn without_pressures() -> &'static [Param] {
        &Self::WITH_PRESSURES[..8]
    }

    /// The key in `calibration.toml`.
    pub fn key(self) -> &'static str {
        match self {
            Param::ExtensionGain => "valve_gain_extension_m3_per_s_v_sqrt_pa",
            Param::RetractionGain => "valve_gain_retraction_m3_per_s_v_sqrt_pa",
            Param::DeadBand => "dead_band_v",
            Param::ValveLag => "valve_time_constant_s",
            Param::ViscousDamping => "viscous_damping_n_s_per_m",
            Param::SealCoulomb => "seal_preload_n",
            Param::BreakawayRatio => "breakaway_ratio",
            Param::Leakage => "leakage_m3_per_s_pa",
            Param::BulkModulus => "bulk_modulus_pa",
        }
    }

    /// Its value in `m`.
    pub fn get(self, m: &Model) -> f64 {
        let seal = m.imperfections.seal_friction.unwrap_or(DEFAULT_SEAL);
        match self {
            Param::ExtensionGain => m.params.valve_gain_m3_per_s_v_sqrt_pa,
            Param::RetractionGain => {
                m.params.valve_gain_m3_per_s_v_sqrt_pa * m.imperfections.valve.retraction_gain_ratio
            }
            Param::DeadBand => m.imperfections.valve.dead_band_v,
            Param::ValveLag => m.params.valve_time_constant_s,
            Param::ViscousDamping => m.params.viscous_damping_n_s_per_m,
            Param::SealCoulomb => seal.preload_n,
            Param::BreakawayRatio => seal.breakaway_ratio,
            Param::Leakage => m.params.leakage_m3_per_s_pa,
            Param::BulkModulus => m.params.bulk_modulus_pa,
        }
    }

    /// Set it in `m` (the retraction gain after the extension gain).
    fn set(self, m: &mut Model, v: f64) {
        let mut seal = m.imperfections.seal_friction.unwrap_or(DEFAULT_SEAL);
        match self {
            Param::ExtensionGain => m.params.valve_gain_m3_per_s_v_sqrt_pa = v,
            Param::RetractionGain => {
                m.imperfections.valve.retraction_gain_ratio =
                    v / m.params.valve_gain_m3_per_s_v_sqrt_pa
            }
            Param::DeadBand => m.imperfections.valve.dead_band_v = v,
            Param::ValveLag => m.params.valve_time_constant_s = v,
            Param::ViscousDamping => m.params.viscous_damping_n_s_per_m = v,
            Param::SealCoulomb => seal.preload_n = v,
            Param::BreakawayRatio => seal.breakaway_ratio = v,
            Param::Leakage => m.params.leakage_m3_per_s_pa = v,
            Param::BulkModulus => m.params.bulk_modulus_pa = v,
        }
        if matches!(self, Param::SealCoulomb | Param::BreakawayRatio) {
            m.imperfections.seal_friction = Some(seal);
        }
    }

    /// Its least physical value (also its least for the fit).
    pub fn lower_bound(self) -> f64 {
        match self {
            Param::BreakawayRatio => 1.0,
            Param::BulkModulus => 1e7,
            _ => 0.0,
        }
    }

    /// The scale the fit works in: the nominal value, or a typical one where that is 0.
    pub fn scale(self, nominal: f64) -> f64 {
        let typical = match self {
            Param::DeadBand => 0.1,
            Param::ValveLag => 0.005,
            Param::ViscousDamping => 1000.0,
            Param::SealCoulomb => 100.0,
            Param::BreakawayRatio => 1.0,
            Param::Leakage => 1e-12,
            _ => 1.0,
        };
        if nominal.abs() > 0.0 {
            nominal.abs()
        } else {
            typical
        }
    }

    /// The value's unit, for reports.
    pub fn unit(self) -> &'static str {
        match self {
            Param::ExtensionGain | Param::RetractionGain => "m³/(s·V·√Pa)",
            Param::DeadBand => "V",
            Param::ValveLag => "s",
            Param::ViscousDamping => "N·s/m",
            Param::SealCoulomb => "N",
            Param::BreakawayRatio => "-",
            Param::Leakage => "m³/(s·Pa)",
            Param::BulkModulus => "Pa",
        }
    }
}

/// The seal a model without one starts from: 100 N, no pressure dependence, 1.2 × to break loose
/// at 10 mm/s.
const DEFAULT_SEAL: StribeckFriction = StribeckFriction {
    preload_n: 100.0,
    pressure_coefficient_n_per_pa: 0.0,
    breakaway_ratio: 1.2,
    breakaway_velocity_m_s: 0.01,
};

/// The plant a parameter vector stands for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    /// Plant parameters.
    pub params: CylinderParams,
    /// Imperfections.
    pub imperfections: RigImperfections,
}

impl Model {
    /// `self` with the values `theta` of `params` set.
    pub fn with(&self, params: &[Param], theta: &[f64]) -> Self {
        let mut m = *self;
        for (&p, &v) in params.iter().zip(theta) {
            p.set(&mut m, v);
        }
        m
    }

    /// The values of `params` in `self`.
    pub fn values(&self, params: &[Param]) -> Vec<f64> {
        params.iter().map(|p| p.get(self)).collect()
    }
}

/// How the log is cut and weighted.
#[derive(Debug, Clone, Copy)]
pub struct Shooting {
    /// Segment length [samples].
    pub segment_samples: usize,
    /// Plant sub-step [s].
    pub substep_s: f64,
    /// Position residual scale [m].
    pub position_scale_m: f64,
    /// Pressure residual scale [Pa] (`None`: positions only).
    pub pressure_scale_pa: Option<f64>,
}

/// Samples of valve history run before each segment.
const VALVE_HISTORY: usize = 40;

/// One segment's start.
#[derive(Debug, Clone, Copy)]
struct Segment {
    cylinder: usize,
    start: usize,
    len: usize,
}

/// A log prepared for simulation: the segments and their measured initial states.
#[derive(Debug, Clone)]
pub struct Prepared<'a> {
    log: &'a RunLog,
    loads: Vec<FrictionLoad>,
    fits: Vec<LocalFit>,
    segments: Vec<Segment>,
    shooting: Shooting,
}

/// What a simulation of the log gives, per cylinder and sample (NaN where not simulated).
#[derive(Debug, Clone)]
pub struct Simulated {
    /// Position [m].
    pub position_m: Vec<Vec<f64>>,
    /// Cap and rod pressures [Pa].
    pub pressures_pa: Vec<(Vec<f64>, Vec<f64>)>,
}

impl<'a> Prepared<'a> {
    /// Cut `log` (samples `range` of it) into segments for the cylinders' `loads`.
    pub fn new(
        log: &'a RunLog,
        loads: &[FrictionLoad],
        range: std::ops::Range<usize>,
        shooting: Shooting,
    ) -> Self {
        let fits: Vec<LocalFit> = log
            .cylinders
            .iter()
            .map(|c| LocalFit::new(&c.measured_m, log.period_s, super::smooth::HALF_WINDOW))
            .collect();
        let first = range
            .start
            .max(VALVE_HISTORY)
            .max(super::smooth::HALF_WINDOW);
        let last = range
            .end
            .min(log.len().saturating_sub(super::smooth::HALF_WINDOW));
        let mut segments = Vec::new();
        for cylinder in 0..log.cylinders.len() {
            let mut start = first;
            while start + 2 <= last {
                let len = shooting.segment_samples.min(last - start);
                if len >= 2 {
                    segments.push(Segment {
                        cylinder,
                        start,
                        len,
                    });
                }
                start += shooting.segment_samples;
            }
        }
        let loads = (0..log.cylinders.len())
            .map(|i| {
                loads
                    .get(i)
                    .or(loads.last())
                    .copied()
                    .unwrap_or(FrictionLoad::none())
            })
            .collect();
        Self {
            log,
            loads,
            fits,
            segments,
            shooting,
        }
    }

    /// Residuals per sample: position / position scale, then (with pressures) each pressure
    /// / pressure scale, segment by segment.
    pub fn residuals(&self, model: &Model) -> Vec<f64> {
        let parts: Vec<Vec<f64>> = self
            .segments
            .par_iter()
            .map(|s| self.segment_residuals(model, s))
            .collect();
        parts.concat()
    }

    fn segment_residuals(&self, model: &Model, seg: &Segment) -> Vec<f64> {
        let c = &self.log.cylinders[seg.cylinder];
        let sim = self.simulate_segment(model, seg);
        let mut r = Vec::with_capacity(sim.len() * 3);
        for (j, s) in sim.iter().enumerate() {
            let k = seg.start + 1 + j;
            r.push((s.position_m - c.measured_m[k]) / self.shooting.position_scale_m);
            if let (Some(scale), Some((p1, p2))) =
                (self.shooting.pressure_scale_pa, &c.pressures_pa)
            {
                r.push((s.pressures.cap_pa - p1[k]) / scale);
                r.push((s.pressures.rod_pa - p2[k]) / scale);
            }
        }
        r
    }

    /// The states after samples start+1 … start+len of one segment.
    fn simulate_segment(&self, model: &Model, seg: &Segment) -> Vec<CylinderState> {
        let log = self.log;
        let c: &CylinderLog = &log.cylinders[seg.cylinder];
        let load = &self.loads[seg.cylinder];
        let mut plant = initial_plant(
            model,
            c,
            &self.fits[seg.cylinder],
            seg.start,
            log.period_s,
            self.shooting.substep_s,
        );
        let mut out = Vec::with_capacity(seg.len);
        for k in seg.start..seg.start + seg.len - 1 {
            let dt = log.time_s[k + 1] - log.time_s[k];
            plant.advance_by(
                log.time_s[k],
                dt,
                self.shooting.substep_s,
                c.command_v[k],
                load,
            );
            let s = plant.state;
            if !(s.position_m.is_finite() && s.velocity_m_s.is_finite()) {
                // a diverged candidate: its residuals are large, not NaN
                out.push(CylinderState {
                    position_m: 1e3,
                    velocity_m_s: 0.0,
                    pressures: ChamberPressures {
                        cap_pa: 1e12,
                        rod_pa: 1e12,
                    },
                    valve_opening_v: 0.0,
                });
                continue;
            }
            out.push(s);
        }
        out
    }

    /// The whole log simulated segment by segment.
    pub fn simulate(&self, model: &Model) -> Simulated {
        let n = self.log.len();
        let m = self.log.cylinders.len();
        let mut out = Simulated {
            position_m: vec![vec![f64::NAN; n]; m],
            pressures_pa: vec![(vec![f64::NAN; n], vec![f64::NAN; n]); m],
        };
        let runs: Vec<(Segment, Vec<CylinderState>)> = self
            .segments
            .par_iter()
            .map(|s| (*s, self.simulate_segment(model, s)))
            .collect();
        for (seg, states) in runs {
            let i = seg.cylinder;
            for (j, s) in states.iter().enumerate() {
                let k = seg.start + 1 + j;
                out.position_m[i][k] = s.position_m;
                out.pressures_pa[i].0[k] = s.pressures.cap_pa;
                out.pressures_pa[i].1[k] = s.pressures.rod_pa;
            }
        }
        out
    }
}

/// The plant of `model` at the measured state of sample `k`: position and velocity from the
/// local fit, the logged pressures (or a balance at half supply where not logged), the valve's
/// hysteresis and lag run over the commands before k.
fn initial_plant(
    model: &Model,
    c: &CylinderLog,
    fit: &LocalFit,
    k: usize,
    period_s: f64,
    substep_s: f64,
) -> CylinderPlant {
    let p = &model.params;
    let (y, v) = (fit.value(k), fit.slope(k));
    let pressures = match &c.pressures_pa {
        Some((p1, p2)) => ChamberPressures {
            cap_pa: p1[k],
            rod_pa: p2[k],
        },
        None => {
            let rod_pa = 0.5 * p.supply_pressure_pa;
            ChamberPressures {
                cap_pa: rod_pa * p.area_ratio(),
                rod_pa,
            }
        }
    };
    let (w, x) = valve_state(
        model,
        &c.command_v[k.saturating_sub(VALVE_HISTORY)..k],
        period_s,
        substep_s,
    );
    let mut plant = CylinderPlant::at_rest(*p, y, 0.0).with_imperfections(model.imperfections);
    plant.state = CylinderState {
        position_m: y,
        velocity_m_s: v,
        pressures,
        valve_opening_v: x,
    };
    plant.set_hysteresis_output_v(w);
    plant
}

/// The valve chain's play output w and lag state x after `commands_v`, each held one period
/// in sub-steps (as the plant's realistic sub-step runs them), from rest at the first.
fn valve_state(model: &Model, commands_v: &[f64], period_s: f64, substep_s: f64) -> (f64, f64) {
    let p = &model.params;
    let n = (period_s / substep_s * (1.0 - 1e-9)).ceil().max(1.0) as usize;
    let h = period_s / n as f64;
    let lag = Valve::lag_weight(p, h);
    let first = commands_v.first().copied().unwrap_or(0.0);
    let (mut w, mut x) = (first, first);
    for &u in commands_v {
        let u = Valve::saturate(p, u);
        for _ in 0..n {
            w = model.imperfections.valve.hysteresis_output_v(w, u);
            x += lag * (w - x);
        }
    }
    (w, x)
}

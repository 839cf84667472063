//! A parsed scenario file turned into a [`Scenario`]: every value checked against its range
//! (the plant's preset and overrides, the sensor, the reference inside the stroke, the loads,
//! the controller and the ROC's differentiator and network) before a run is built from it.

use super::check::{name_or_stem, Checker};
use super::file::{
    HodSection, ImperfectionsSection, NncSection, PlantSection, ReferenceSection, RocSection,
    ScenarioFile, SensorSection,
};
use super::{
    ControllerKind, NoiseKind, Scenario, ScenarioError, SensorConfig, MAX_CONTROL_PERIOD_S,
    MAX_CYLINDERS, MAX_DELAY_SAMPLES, MAX_DURATION_S, MAX_HOD_SUBSTEPS,
    MAX_RECORDED_CYLINDER_SAMPLES, MAX_VALVE_TIME_CONSTANT_S, MIN_CONTROL_PERIOD_S,
};
use crate::control::rbf::{MAX_CENTRES_PER_AXIS, MAX_INPUTS};
use crate::control::roc::RbfSignal;
use crate::control::SyncConfig;
use crate::hydraulics::CylinderParams;
use crate::load::FrictionLoad;
use crate::reference::{PointToPoint, ProfileShape};
use std::path::Path;

impl Scenario {
    /// Validate an already parsed file (also used for the rams of a face scenario).
    pub(crate) fn validate(raw: ScenarioFile, path: &Path) -> Result<Self, ScenarioError> {
        let c = Checker { path };
        let duration_s = c.within("duration_s", raw.duration_s, 0.0, MAX_DURATION_S)?;
        let control_period_s = c.range(
            "control_period_s",
            raw.control_period_s,
            MIN_CONTROL_PERIOD_S,
            MAX_CONTROL_PERIOD_S,
        )?;
        let plant_substep_s = c.substep(
            "plant_substep_s",
            raw.plant_substep_s,
            "control_period_s",
            control_period_s,
        )?;
        c.count(
            "computation_delay_samples",
            raw.computation_delay_samples,
            0,
            MAX_DELAY_SAMPLES,
        )?;
        c.count("cylinders", raw.cylinders, 1, MAX_CYLINDERS)?;
        let plant = plant_params(&c, &raw.plant, "plant")?;
        let imperfections = imperfections(&c, &raw.imperfections, &plant, plant_substep_s)?;
        let sensor = sensor(&c, &raw.sensor)?;
        let reference = reference(&c, &raw.reference, &plant)?;
        let loads = loads(&c, &raw)?;
        let ctl = &raw.controller;
        let controller_kind = controller_kind(&c, &ctl.kind)?;
        let command_limit_v = c.positive("controller.command_limit_v", ctl.command_limit_v)?;
        let sync = SyncConfig {
            enabled: ctl.sync.enabled,
            gain: c.non_negative("controller.sync.gain", ctl.sync.gain)?,
        };
        let pi_gains = (
            c.non_negative("controller.pi.kp_v_per_m", ctl.pi.kp_v_per_m)?,
            c.non_negative("controller.pi.ki_v_per_m_s", ctl.pi.ki_v_per_m_s)?,
        );
        validate_roc(&c, &ctl.roc)?;
        c.positive("controller.ideal.k1_per_s", ctl.ideal.k1_per_s)?;
        c.positive("controller.ideal.k2_per_s", ctl.ideal.k2_per_s)?;
        c.positive("controller.ideal.k3_per_s", ctl.ideal.k3_per_s)?;
        c.non_negative(
            "controller.ideal.disturbance_filter_s",
            ctl.ideal.disturbance_filter_s,
        )?;
        Ok(Self {
            name: name_or_stem(raw.name.as_deref(), path, "scenario"),
            description: raw.description.clone(),
            seed: raw.seed,
            duration_s,
            control_period_s,
            plant_substep_s,
            computation_delay_samples: raw.computation_delay_samples,
            cylinders: raw.cylinders,
            plant,
            imperfections,
            sensor,
            reference,
            loads,
            controller_kind,
            command_limit_v,
            sync,
            pi_gains,
            roc: ctl.roc.clone(),
            ideal: ctl.ideal,
            source: path.to_path_buf(),
        })
    }
}

/// The sensor section: its noise kind and amplitudes.
fn sensor(c: &Checker, s: &SensorSection) -> Result<SensorConfig, ScenarioError> {
    Ok(SensorConfig {
        noise: match s.noise.as_str() {
            "none" => NoiseKind::None,
            "uniform" => NoiseKind::Uniform,
            "gaussian" => NoiseKind::Gaussian,
            other => {
                return Err(c.fail(
                    "sensor.noise",
                    format!("must be \"none\", \"uniform\" or \"gaussian\" (got \"{other}\")"),
                ))
            }
        },
        noise_amplitude_m: c.non_negative("sensor.noise_amplitude_m", s.noise_amplitude_m)?,
        quantisation_m: c.non_negative("sensor.quantisation_m", s.quantisation_m)?,
    })
}

/// The reference: its profile, and the start and end positions inside the cylinder stroke.
fn reference(
    c: &Checker,
    r: &ReferenceSection,
    plant: &CylinderParams,
) -> Result<PointToPoint, ScenarioError> {
    let shape = match r.profile.as_str() {
        "quintic" => ProfileShape::Quintic,
        "excitation" => return excitation(c, r, plant),
        "s-curve" => ProfileShape::SCurve {
            accel_fraction: c.within("reference.accel_fraction", r.accel_fraction, 0.0, 0.5)?,
            jerk_fraction: c.within("reference.jerk_fraction", r.jerk_fraction, 0.0, 0.5)?,
        },
        other => {
            return Err(c.fail(
                "reference.profile",
                format!("must be \"quintic\", \"s-curve\" or \"excitation\" (got \"{other}\")"),
            ))
        }
    };
    let initial = c.finite("reference.initial_m", r.initial_m)?;
    let stroke = c.finite("reference.stroke_m", r.stroke_m)?;
    for (key, y) in [
        ("reference.initial_m", initial),
        ("reference.stroke_m", initial + stroke),
    ] {
        if y < plant.stroke_min_m || y > plant.stroke_max_m {
            return Err(c.fail(
                key,
                format!(
                    "puts the target at {y} m, outside the cylinder stroke [{}, {}] m",
                    plant.stroke_min_m, plant.stroke_max_m
                ),
            ));
        }
    }
    Ok(PointToPoint::new(
        initial,
        stroke,
        c.range("reference.start_s", r.start_s, 0.0, MAX_DURATION_S)?,
        c.range(
            "reference.duration_s",
            r.duration_s,
            MIN_CONTROL_PERIOD_S,
            MAX_DURATION_S,
        )?,
        shape,
    ))
}

/// `profile = "excitation"`: the staircase and multisine of [`crate::reference::excitation`],
/// whole inside the cylinder's stroke.
fn excitation(
    c: &Checker,
    r: &ReferenceSection,
    plant: &CylinderParams,
) -> Result<PointToPoint, ScenarioError> {
    let centre = c.finite("reference.initial_m", r.initial_m)?;
    let stroke = c.finite("reference.stroke_m", r.stroke_m)?;
    let duration = c.range(
        "reference.duration_s",
        r.duration_s,
        MIN_CONTROL_PERIOD_S,
        MAX_DURATION_S,
    )?;
    let ramp = c.within("reference.ramp_s", r.ramp_s, 0.0, 0.5 * duration)?;
    let step_move = c.within("reference.step_move_s", r.step_move_s, 0.0, MAX_DURATION_S)?;
    let step_period = c.range(
        "reference.step_period_s",
        r.step_period_s,
        step_move,
        MAX_DURATION_S,
    )?;
    if r.step_levels.len() as f64 * step_period > duration + 1e-9 {
        return Err(c.fail(
            "reference.step_levels",
            format!(
                "{} steps of {step_period} s do not fit the {duration} s duration",
                r.step_levels.len()
            ),
        ));
    }
    for &l in &r.step_levels {
        c.range("reference.step_levels", l, -1.0, 1.0)?;
    }
    for &f in &r.tone_frequencies_hz {
        c.within(
            "reference.tone_frequencies_hz",
            f,
            0.0,
            0.1 / MIN_CONTROL_PERIOD_S,
        )?;
    }
    let e = crate::reference::Excitation {
        start_s: c.range("reference.start_s", r.start_s, 0.0, MAX_DURATION_S)?,
        duration_s: duration,
        centre_m: centre,
        step_levels_m: r.step_levels.iter().map(|l| l * stroke).collect(),
        step_period_s: step_period,
        step_move_s: step_move,
        tone_amplitude_m: c.range("reference.tone_amplitude_m", r.tone_amplitude_m, 0.0, 1.0)?,
        tone_frequencies_hz: r.tone_frequencies_hz.clone(),
        ramp_s: ramp,
    };
    let (lo, hi) = e.excursion_m();
    if centre + lo < plant.stroke_min_m || centre + hi > plant.stroke_max_m {
        return Err(c.fail(
            "reference.stroke_m",
            format!(
                "takes the excitation over [{}, {}] m, outside the cylinder stroke [{}, {}] m",
                centre + lo,
                centre + hi,
                plant.stroke_min_m,
                plant.stroke_max_m
            ),
        ));
    }
    Ok(PointToPoint::excitation(e))
}

/// The controller's kind.
fn controller_kind(c: &Checker, kind: &str) -> Result<ControllerKind, ScenarioError> {
    Ok(match kind {
        "pi" => ControllerKind::Pi,
        "roc" => ControllerKind::Roc,
        "ideal" => ControllerKind::Ideal,
        other => {
            return Err(c.fail(
                "controller.kind",
                format!("must be \"pi\", \"roc\" or \"ideal\" (got \"{other}\")"),
            ))
        }
    })
}

pub(super) fn signal(name: &str) -> Option<RbfSignal> {
    Some(match name {
        "position" => RbfSignal::Position,
        "velocity" => RbfSignal::Velocity,
        "acceleration" => RbfSignal::Acceleration,
        "position_error" => RbfSignal::PositionError,
        "velocity_error" => RbfSignal::VelocityError,
        "reference_velocity" => RbfSignal::ReferenceVelocity,
        _ => return None,
    })
}

/// A preset plus overrides; `table` names the TOML table in messages.
pub(crate) fn plant_params(
    c: &Checker,
    s: &PlantSection,
    table: &str,
) -> Result<CylinderParams, ScenarioError> {
    let mut p = match s.preset.as_deref() {
        None | Some("simulation") => CylinderParams::simulation(),
        Some("rig") => CylinderParams::rig(),
        Some(other) => {
            return Err(c.fail(
                &format!("{table}.preset"),
                format!("must be \"simulation\" or \"rig\" (got \"{other}\")"),
            ))
        }
    };
    macro_rules! set {
        ($field:ident, $check:ident) => {
            if let Some(v) = s.$field {
                p.$field = c.$check(&format!("{table}.{}", stringify!($field)), v)?;
            }
        };
    }
    set!(piston_area_m2, positive);
    set!(annulus_area_m2, positive);
    set!(mass_kg, positive);
    set!(viscous_damping_n_s_per_m, non_negative);
    set!(supply_pressure_pa, positive);
    set!(return_pressure_pa, non_negative);
    set!(bulk_modulus_pa, positive);
    set!(dead_volume_cap_m3, positive);
    set!(dead_volume_rod_m3, positive);
    set!(leakage_m3_per_s_pa, non_negative);
    set!(valve_gain_m3_per_s_v_sqrt_pa, positive);
    set!(command_limit_v, positive);
    if let Some(v) = s.valve_time_constant_s {
        p.valve_time_constant_s = c.range(
            &format!("{table}.valve_time_constant_s"),
            v,
            0.0,
            MAX_VALVE_TIME_CONSTANT_S,
        )?;
    }
    set!(laminar_pressure_pa, positive);
    set!(stroke_min_m, finite);
    set!(stroke_max_m, finite);
    set!(end_stop_stiffness_n_per_m, positive);
    set!(end_stop_damping_n_s_per_m, non_negative);
    if p.annulus_area_m2 >= p.piston_area_m2 {
        return Err(c.fail(
            "plant.annulus_area_m2",
            "must be smaller than plant.piston_area_m2",
        ));
    }
    if p.return_pressure_pa >= p.supply_pressure_pa {
        return Err(c.fail(
            "plant.return_pressure_pa",
            "must be below plant.supply_pressure_pa",
        ));
    }
    if p.stroke_max_m <= p.stroke_min_m {
        return Err(c.fail(&format!("{table}.stroke_max_m"), "must exceed stroke_min_m"));
    }
    if p.rod_volume_m3(p.stroke_max_m) <= 0.0 || p.cap_volume_m3(p.stroke_min_m) <= 0.0 {
        return Err(c.fail(
            &format!("{table}.dead_volume_rod_m3"),
            "leaves a chamber with no volume within the stroke",
        ));
    }
    Ok(p)
}

/// The recording of a standalone run of `duration_s` (named `key`) fits
/// [`MAX_RECORDED_CYLINDER_SAMPLES`]. A face's rams are not checked: the face records every
/// `log_every_steps` and streams its rows out.
pub(crate) fn check_recording(
    c: &Checker,
    key: &str,
    duration_s: f64,
    s: &Scenario,
) -> Result<(), ScenarioError> {
    let samples = (duration_s / s.control_period_s).round() + 1.0;
    let recorded = samples * s.cylinders as f64;
    if recorded > MAX_RECORDED_CYLINDER_SAMPLES {
        return Err(c.fail(
            key,
            format!(
                "records {samples:.0} samples × {} cylinders = {recorded:.3e} cylinder-samples at \
                 control_period_s {}; at most {MAX_RECORDED_CYLINDER_SAMPLES:e} (≈ 0.9 GB): \
                 shorten the run, lengthen the period or split the cylinders",
                s.cylinders, s.control_period_s
            ),
        ));
    }
    Ok(())
}

impl Scenario {
    /// Whether a run of this scenario for `duration_s` (an override of its own duration, e.g.
    /// `facetwin rig --duration-s`) keeps to [`MAX_DURATION_S`] and to the recording bound; the
    /// error names `key`.
    pub fn check_duration(&self, key: &str, duration_s: f64) -> Result<(), ScenarioError> {
        let c = Checker { path: &self.source };
        c.within(key, duration_s, 0.0, MAX_DURATION_S)?;
        check_recording(&c, key, duration_s, self)
    }
}

fn loads(c: &Checker, raw: &ScenarioFile) -> Result<Vec<FrictionLoad>, ScenarioError> {
    let n = raw.cylinders;
    if !(raw.load.is_empty() || raw.load.len() == 1 || raw.load.len() == n) {
        return Err(c.fail(
            "load",
            format!(
                "has {} tables; give none, one for all, or one per cylinder ({n})",
                raw.load.len()
            ),
        ));
    }
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let Some(l) = raw.load.get(i).or_else(|| raw.load.first()) else {
            out.push(FrictionLoad::none());
            continue;
        };
        let k = |f: &str| format!("load[{i}].{f}");
        out.push(FrictionLoad {
            friction_n: c.non_negative(&k("friction_n"), l.friction_n)?,
            friction_velocity_m_s: c
                .positive(&k("friction_velocity_m_s"), l.friction_velocity_m_s)?,
            disturbance_amplitude_n: c
                .finite(&k("disturbance_amplitude_n"), l.disturbance_amplitude_n)?,
            disturbance_frequency_rad_s: c.non_negative(
                &k("disturbance_frequency_rad_s"),
                l.disturbance_frequency_rad_s,
            )?,
            disturbance_phase_rad: c
                .finite(&k("disturbance_phase_rad"), l.disturbance_phase_rad)?,
        });
    }
    Ok(out)
}

fn validate_roc(c: &Checker, r: &RocSection) -> Result<(), ScenarioError> {
    c.positive("controller.roc.k1_per_s", r.k1_per_s)?;
    c.positive("controller.roc.k2_per_s", r.k2_per_s)?;
    c.positive("controller.roc.k3_per_s", r.k3_per_s)?;
    c.non_negative("controller.roc.robust_gain_m_s3", r.robust_gain_m_s3)?;
    c.positive(
        "controller.roc.pressure_observer_rad_s",
        r.pressure_observer_rad_s,
    )?;
    c.positive(
        "controller.roc.model_observer_rad_s",
        r.model_observer_rad_s,
    )?;
    c.non_negative(
        "controller.roc.integral_gain_per_s2",
        r.integral_gain_per_s2,
    )?;
    c.positive(
        "controller.roc.robust_boundary_m_s2",
        r.robust_boundary_m_s2,
    )?;
    c.positive("controller.roc.gain_scale", r.gain_scale)?;
    c.positive(
        "controller.roc.model_valve_gain_scale",
        r.model_valve_gain_scale,
    )?;
    if let Some(t) = r.model_valve_time_constant_s {
        c.range(
            "controller.roc.model_valve_time_constant_s",
            t,
            0.0,
            MAX_VALVE_TIME_CONSTANT_S,
        )?;
    }
    c.range(
        "controller.roc.model_coulomb_load_n",
        r.model_coulomb_load_n,
        0.0,
        1e7,
    )?;
    validate_hod(c, &r.hod)?;
    validate_nnc(c, &r.nnc)
}

/// The differentiator of the ROC: its order, gains, sub-steps and discretisation.
fn validate_hod(c: &Checker, h: &HodSection) -> Result<(), ScenarioError> {
    if !(2..=crate::control::differentiator::MAX_ORDER).contains(&h.order) {
        return Err(c.fail(
            "controller.roc.hod.order",
            format!("must be 2 to 5 (got {})", h.order),
        ));
    }
    if h.lambdas.len() != h.order + 1 {
        return Err(c.fail(
            "controller.roc.hod.lambdas",
            format!(
                "needs order + 1 = {} gains (got {})",
                h.order + 1,
                h.lambdas.len()
            ),
        ));
    }
    for (i, l) in h.lambdas.iter().enumerate() {
        c.positive(&format!("controller.roc.hod.lambdas[{i}]"), *l)?;
    }
    c.positive("controller.roc.hod.lipschitz", h.lipschitz)?;
    c.count(
        "controller.roc.hod.substeps",
        h.substeps,
        1,
        MAX_HOD_SUBSTEPS,
    )?;
    if h.discretisation != "euler" && h.discretisation != "homogeneous" {
        return Err(c.fail(
            "controller.roc.hod.discretisation",
            format!(
                "must be \"euler\" or \"homogeneous\" (got \"{}\")",
                h.discretisation
            ),
        ));
    }
    Ok(())
}

/// The ROC's neural network: its input signals and scales, centres and widths, adaptation.
fn validate_nnc(c: &Checker, n: &NncSection) -> Result<(), ScenarioError> {
    if n.inputs.is_empty() || n.inputs.len() > MAX_INPUTS {
        return Err(c.fail(
            "controller.roc.nnc.inputs",
            format!("must list 1 to {MAX_INPUTS} signals"),
        ));
    }
    for (i, name) in n.inputs.iter().enumerate() {
        if signal(name).is_none() {
            return Err(c.fail(
                &format!("controller.roc.nnc.inputs[{i}]"),
                format!("unknown signal \"{name}\" (position, velocity, acceleration, position_error, velocity_error, reference_velocity)"),
            ));
        }
    }
    if n.input_scales.len() != n.inputs.len() {
        return Err(c.fail(
            "controller.roc.nnc.input_scales",
            "needs one scale per input",
        ));
    }
    for (i, s) in n.input_scales.iter().enumerate() {
        c.positive(&format!("controller.roc.nnc.input_scales[{i}]"), *s)?;
    }
    if !(2..=MAX_CENTRES_PER_AXIS).contains(&n.centres_per_axis) {
        return Err(c.fail(
            "controller.roc.nnc.centres_per_axis",
            format!("must be 2 to {MAX_CENTRES_PER_AXIS}"),
        ));
    }
    c.finite("controller.roc.nnc.centre_min", n.centre_min)?;
    if !(n.centre_max.is_finite() && n.centre_max > n.centre_min) {
        return Err(c.fail("controller.roc.nnc.centre_max", "must exceed centre_min"));
    }
    c.positive("controller.roc.nnc.width", n.width)?;
    // Narrower nodes than a quarter of the centre spacing leave gaps between them (e^−4 of a
    // node's peak half-way), and the network's Gaussian recurrence would underflow.
    let spacing = (n.centre_max - n.centre_min) / (n.centres_per_axis - 1) as f64;
    if n.width < 0.25 * spacing {
        return Err(c.fail(
            "controller.roc.nnc.width",
            format!(
                "must be at least a quarter of the centre spacing ({:.4}) (got {})",
                0.25 * spacing,
                n.width
            ),
        ));
    }
    c.non_negative("controller.roc.nnc.adaptation_gain", n.adaptation_gain)?;
    c.non_negative("controller.roc.nnc.leakage_per_s", n.leakage_per_s)?;
    c.positive("controller.roc.nnc.weight_limit", n.weight_limit)?;
    Ok(())
}

/// Most breakaway over Coulomb friction.
const MAX_BREAKAWAY_RATIO: f64 = 10.0;
/// Most retraction over extension valve gain (and least, its inverse).
const MAX_GAIN_RATIO: f64 = 10.0;
/// The explicit velocity update is stable for h·|dF/dv|/m < 2; the seal friction's steepest
/// slope must stay below this, with a margin.
const MAX_FRICTION_STEP_FACTOR: f64 = 1.0;

/// `[imperfections]`: each value in its range, the ripple below the sub-step's Nyquist
/// frequency and the seal friction's slope explicit-stable at the sub-step.
fn imperfections(
    c: &Checker,
    s: &ImperfectionsSection,
    plant: &CylinderParams,
    substep_s: f64,
) -> Result<crate::hydraulics::RigImperfections, ScenarioError> {
    use crate::hydraulics::imperfections::{StribeckFriction, SupplyRipple, ValveImperfections};
    let u_max = plant.command_limit_v;
    let valve = ValveImperfections {
        dead_band_v: c.range("imperfections.dead_band_v", s.dead_band_v, 0.0, 0.5 * u_max)?,
        hysteresis_v: c.range(
            "imperfections.hysteresis_v",
            s.hysteresis_v,
            0.0,
            0.5 * u_max,
        )?,
        retraction_gain_ratio: c.range(
            "imperfections.retraction_gain_ratio",
            s.retraction_gain_ratio,
            1.0 / MAX_GAIN_RATIO,
            MAX_GAIN_RATIO,
        )?,
    };
    let seal_friction = match s.friction.as_str() {
        "tanh" => None,
        "stribeck" => {
            let f = StribeckFriction {
                preload_n: c.range("imperfections.seal_preload_n", s.seal_preload_n, 0.0, 1e7)?,
                pressure_coefficient_n_per_pa: c.range(
                    "imperfections.seal_pressure_coefficient_n_per_pa",
                    s.seal_pressure_coefficient_n_per_pa,
                    0.0,
                    1.0,
                )?,
                breakaway_ratio: c.range(
                    "imperfections.breakaway_ratio",
                    s.breakaway_ratio,
                    1.0,
                    MAX_BREAKAWAY_RATIO,
                )?,
                breakaway_velocity_m_s: c.within(
                    "imperfections.breakaway_velocity_m_s",
                    s.breakaway_velocity_m_s,
                    0.0,
                    10.0,
                )?,
            };
            let factor =
                substep_s * f.peak_slope_n_s_per_m(2.0 * plant.supply_pressure_pa) / plant.mass_kg;
            if factor > MAX_FRICTION_STEP_FACTOR {
                return Err(c.fail(
                    "imperfections.breakaway_velocity_m_s",
                    format!(
                        "makes the seal friction too steep for plant_substep_s {substep_s}: \
                         h·|dF/dv|/m = {factor:.3} > {MAX_FRICTION_STEP_FACTOR} at the highest \
                         pressures; raise the breakaway velocity or shorten the sub-step"
                    ),
                ));
            }
            Some(f)
        }
        other => {
            return Err(c.fail(
                "imperfections.friction",
                format!("must be \"tanh\" or \"stribeck\" (got \"{other}\")"),
            ))
        }
    };
    let nyquist_hz = 0.5 / substep_s;
    let supply_ripple = SupplyRipple {
        amplitude_pa: c.range(
            "imperfections.supply_ripple_amplitude_pa",
            s.supply_ripple_amplitude_pa,
            0.0,
            0.5 * plant.supply_pressure_pa,
        )?,
        frequency_hz: c.range(
            "imperfections.supply_ripple_frequency_hz",
            s.supply_ripple_frequency_hz,
            0.0,
            0.1 * nyquist_hz,
        )?,
        phase_rad: c.finite(
            "imperfections.supply_ripple_phase_rad",
            s.supply_ripple_phase_rad,
        )?,
    };
    Ok(crate::hydraulics::RigImperfections {
        valve,
        seal_friction,
        supply_ripple,
    })
}

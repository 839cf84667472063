//! The checks that turn a [`FaceFile`] into a [`FaceScenario`], one step per TOML table:
//! the timing [s], the floor friction, the legs [Pa, V, m], the advance sequence [m, s, m/s],
//! the rams as a standalone scenario, the ram disturbance [N, Hz] and the face alignment [m, s].
//! The steps run in that order, so a file with several faults reports the same first one.

use crate::face::floor::{FloorProfile, FloorShape, SurveyGrid};
use crate::face::roof::WeightingConfig;

/// 1 mm/h in m/s.
const MM_PER_H: f64 = 1e-3 / 3600.0;
/// The fastest roof convergence a file may ask for [mm/h]: 10 mm/s, a rock burst's pace,
/// far above a face's 1–100 mm/h, for tests that want a leg to yield in seconds.
const MAX_CONVERGENCE_MM_PER_H: f64 = 36_000.0;
use super::file::{
    AdvanceSection, AlignmentSection, DisturbanceSection, FaceFile, FloorSection, LegsSection,
    RamReliefSection, SoftSection,
};
use super::{
    leg_params, AdvanceConfig, AlignmentConfig, FaceScenario, FrictionDistribution, LegConfig,
    RamDisturbance, MAX_CORRECTIONS, MAX_CYCLES, MAX_GROUP_SIZE, MAX_LOG_EVERY_STEPS,
    MAX_LOG_POSE_RATE_HZ, MAX_PHYSICS_DT_S, MAX_PHYSICS_STEPS, MAX_SUPPORTS, MIN_MOVE_DURATION_S,
    MIN_PHYSICS_DT_S,
};
use crate::face::soft_floor::SoftFloorConfig;
use crate::face::world::{PAN_YAW_LIMIT_RAD, PITCH_M};
use crate::hydraulics::{ChamberLimits, YieldValve};
use crate::scenario::file::{ReferenceSection, ScenarioFile};
use crate::scenario::{
    name_or_stem, parse_toml, plant_params, Checker, Scenario, ScenarioError, MAX_DURATION_S,
};
use std::path::{Path, PathBuf};

/// The ram's reserve with face alignment on (without it a pull ends on the end stop).
const ALIGNED_RAM_RESERVE_M: f64 = 0.06;

/// The top-level timing keys, checked [s] (the logging period in physics steps).
struct Timing {
    physics_dt_s: f64,
    hydraulic_substep_s: f64,
    settle_s: f64,
    max_duration_s: f64,
    log_every_steps: usize,
    log_pose_rate_hz: f64,
}

/// `[floor]`'s friction draw under the bases, checked.
struct FloorFriction {
    distribution: FrictionDistribution,
    mean: f64,
    spread: f64,
}

impl FaceScenario {
    /// Parse and validate TOML text.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        let raw: FaceFile = parse_toml(text, path)?;
        let c = Checker { path };
        let timing = timing(&c, &raw)?;
        let floor = floor_friction(&c, &raw.floor)?;
        let legs = legs(&c, &raw.legs)?;
        let floor_profile = floor_profile(&c, &raw, path)?;
        let advance = advance(&c, &raw.advance, raw.supports, raw.alignment.enabled)?;
        let rams = rams(&c, &raw, &timing, &advance)?;
        let ram_limits = ram_limits(&c, &raw.ram_relief, rams.plant.supply_pressure_pa)?;
        let disturbance = disturbance(&c, &raw.disturbance)?;
        let alignment = alignment(&c, &raw.alignment)?;
        Ok(Self {
            name: name_or_stem(raw.name.as_deref(), path, "face"),
            description: raw.description,
            seed: raw.seed,
            supports: raw.supports,
            physics_dt_s: timing.physics_dt_s,
            hydraulic_substep_s: timing.hydraulic_substep_s,
            settle_s: timing.settle_s,
            max_duration_s: timing.max_duration_s,
            log_every_steps: timing.log_every_steps.max(1),
            log_pose_rate_hz: timing.log_pose_rate_hz,
            support_urdf: resolve(&raw.urdf.support),
            pan_urdf: resolve(&raw.urdf.pan),
            friction_mean: floor.mean,
            friction_spread: floor.spread,
            friction_distribution: floor.distribution,
            pan_friction: c.within("floor.pan_friction", raw.floor.pan_friction, 0.0, 1.5)?,
            floor_profile,
            soft_floor: soft_floor(&c, raw.floor.soft.as_ref(), timing.physics_dt_s)?,
            roof_height_m: c.within("roof.height_m", raw.roof.height_m, 0.8, 1.8)?,
            roof_friction: c.within("roof.friction", raw.roof.friction, 0.0, 1.5)?,
            roof_convergence_m_s: c.range(
                "roof.convergence_mm_per_h",
                raw.roof.convergence_mm_per_h,
                0.0,
                MAX_CONVERGENCE_MM_PER_H,
            )? * MM_PER_H,
            roof_weighting: match &raw.roof.weighting {
                None => None,
                Some(w) => Some(WeightingConfig {
                    interval_s: c.within("roof.weighting.interval_s", w.interval_s, 1e-3, 1e6)?,
                    duration_s: c.within("roof.weighting.duration_s", w.duration_s, 1e-3, 1e6)?,
                    span_supports: c.count(
                        "roof.weighting.span_supports",
                        w.span_supports,
                        1,
                        raw.supports.max(1),
                    )?,
                    rate_m_s: c.range(
                        "roof.weighting.rate_mm_per_h",
                        w.rate_mm_per_h,
                        0.0,
                        MAX_CONVERGENCE_MM_PER_H,
                    )? * MM_PER_H,
                    first_s: c.range("roof.weighting.first_s", w.first_s, 0.0, 1e6)?,
                }),
            },
            legs,
            advance,
            disturbance,
            alignment,
            ram_limits,
            rams,
            source: path.to_path_buf(),
        })
    }
}

/// Softest floor a file may give [Pa/m]: 1 MPa/m sinks a base a metre under its set load.
const MIN_FLOOR_MODULUS_PA_PER_M: f64 = 1e6;
/// Stiffest [Pa/m]: 1 TPa/m is rigid to the micrometre.
const MAX_FLOOR_MODULUS_PA_PER_M: f64 = 1e12;

/// The floor's time constant is at least this many physics steps: the sinkage is set from
/// the last step's contact force, and within a step or two of lag that force carries the
/// base's own inertia back into its sinkage (at a 2 ms step a pressed base settled with
/// τ = 5 ms and was thrown off with τ = 2 ms).
const MIN_FLOOR_TIME_CONSTANT_STEPS: f64 = 10.0;

/// `[floor.soft]`, checked (none unless enabled: a rigid floor) for a physics step
/// `physics_dt_s` [s].
fn soft_floor(
    c: &Checker<'_>,
    raw: Option<&SoftSection>,
    physics_dt_s: f64,
) -> Result<Option<SoftFloorConfig>, ScenarioError> {
    let Some(s) = raw else {
        return Ok(None);
    };
    let config = SoftFloorConfig {
        modulus_pa_per_m: c.range(
            "floor.soft.modulus_pa_per_m",
            s.modulus_pa_per_m,
            MIN_FLOOR_MODULUS_PA_PER_M,
            MAX_FLOOR_MODULUS_PA_PER_M,
        )?,
        time_constant_s: c.range(
            "floor.soft.time_constant_s",
            s.time_constant_s,
            MIN_FLOOR_TIME_CONSTANT_STEPS * physics_dt_s,
            600.0,
        )?,
    };
    Ok(s.enabled.then_some(config))
}

/// `[floor.profile]` and the seam's variation of `[roof]`.
fn floor_profile(
    c: &Checker<'_>,
    raw: &FaceFile,
    path: &Path,
) -> Result<FloorProfile, ScenarioError> {
    let seam_amplitude_m = c.range("roof.seam_amplitude_m", raw.roof.seam_amplitude_m, 0.0, 0.3)?;
    let seam_wavelength_m = c.within(
        "roof.seam_wavelength_m",
        raw.roof.seam_wavelength_m,
        1.0,
        10_000.0,
    )?;
    let shape = match &raw.floor.profile {
        None => FloorShape::Flat,
        Some(p) => match p.kind.as_str() {
            "flat" => FloorShape::Flat,
            "random" => FloorShape::Random {
                amplitude_m: c.range("floor.profile.amplitude_m", p.amplitude_m, 0.0, 1.0)?,
                wavelength_along_m: c.within(
                    "floor.profile.wavelength_along_m",
                    p.wavelength_along_m,
                    5.0,
                    10_000.0,
                )?,
                wavelength_across_m: c.within(
                    "floor.profile.wavelength_across_m",
                    p.wavelength_across_m,
                    5.0,
                    10_000.0,
                )?,
            },
            "survey" => {
                let Some(file) = &p.survey else {
                    return Err(
                        c.fail("floor.profile.survey", "is required with kind = \"survey\"")
                    );
                };
                let file = if file.is_absolute() {
                    file.clone()
                } else {
                    path.parent().unwrap_or(Path::new(".")).join(file)
                };
                FloorShape::Survey(read_survey(c, &file)?)
            }
            other => {
                return Err(c.fail(
                    "floor.profile.kind",
                    format!("must be \"flat\", \"random\" or \"survey\" (got \"{other}\")"),
                ))
            }
        },
    };
    Ok(FloorProfile::new(
        shape,
        seam_amplitude_m,
        seam_wavelength_m,
        raw.seed,
    ))
}

/// A survey CSV: a `x_m,y_m,z_m` header, then one finite point per line on a regular grid.
fn read_survey(c: &Checker<'_>, file: &Path) -> Result<SurveyGrid, ScenarioError> {
    let key = "floor.profile.survey";
    let text = std::fs::read_to_string(file)
        .map_err(|e| c.fail(key, format!("{}: {e}", file.display())))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    match lines.next() {
        Some((_, h)) if h.split(',').map(str::trim).eq(["x_m", "y_m", "z_m"]) => {}
        _ => {
            return Err(c.fail(
                key,
                format!("{}: line 1 must be the header x_m,y_m,z_m", file.display()),
            ))
        }
    }
    let mut points = Vec::new();
    for (n, line) in lines {
        let v: Vec<f64> = line
            .split(',')
            .map(|f| f.trim().parse::<f64>().unwrap_or(f64::NAN))
            .collect();
        if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
            return Err(c.fail(
                key,
                format!(
                    "{}: line {}: want three finite numbers x_m,y_m,z_m",
                    file.display(),
                    n + 1
                ),
            ));
        }
        points.push((v[0], v[1], v[2]));
    }
    SurveyGrid::from_points(&points).map_err(|e| c.fail(key, format!("{}: {e}", file.display())))
}

/// The support count and the top-level timing: steps, settling, duration and logging.
fn timing(c: &Checker<'_>, raw: &FaceFile) -> Result<Timing, ScenarioError> {
    c.count("supports", raw.supports, 1, MAX_SUPPORTS)?;
    let physics_dt_s = c.range(
        "physics_dt_s",
        raw.physics_dt_s,
        MIN_PHYSICS_DT_S,
        MAX_PHYSICS_DT_S,
    )?;
    let hydraulic_substep_s = c.substep(
        "hydraulic_substep_s",
        raw.hydraulic_substep_s,
        "physics_dt_s",
        physics_dt_s,
    )?;
    let settle_s = c.range("settle_s", raw.settle_s, 0.0, MAX_DURATION_S)?;
    let max_duration_s = c.within("max_duration_s", raw.max_duration_s, 0.0, MAX_DURATION_S)?;
    if max_duration_s / physics_dt_s > MAX_PHYSICS_STEPS {
        return Err(c.fail(
            "max_duration_s",
            format!(
                "takes {:.3e} physics steps of physics_dt_s {physics_dt_s}; at most \
                 {MAX_PHYSICS_STEPS:e}",
                max_duration_s / physics_dt_s
            ),
        ));
    }
    let log_every_steps = c.count(
        "log_every_steps",
        raw.log_every_steps,
        0,
        MAX_LOG_EVERY_STEPS,
    )?;
    let log_pose_rate_hz = c.within(
        "log_pose_rate_hz",
        raw.log_pose_rate_hz,
        0.0,
        MAX_LOG_POSE_RATE_HZ,
    )?;
    Ok(Timing {
        physics_dt_s,
        hydraulic_substep_s,
        settle_s,
        max_duration_s,
        log_every_steps,
        log_pose_rate_hz,
    })
}

/// `[floor]`: the distribution, mean and spread of the friction under the bases.
fn floor_friction(c: &Checker<'_>, f: &FloorSection) -> Result<FloorFriction, ScenarioError> {
    let distribution = match f.distribution.as_str() {
        "uniform" => FrictionDistribution::Uniform,
        "normal" => FrictionDistribution::Normal,
        other => {
            return Err(c.fail(
                "floor.distribution",
                format!("must be \"uniform\" or \"normal\" (got \"{other}\")"),
            ))
        }
    };
    let mean = c.within("floor.friction_mean", f.friction_mean, 0.0, 1.5)?;
    let spread = c.non_negative("floor.friction_spread", f.friction_spread)?;
    if distribution == FrictionDistribution::Uniform && spread >= mean {
        return Err(c.fail(
            "floor.friction_spread",
            "must be below floor.friction_mean for a uniform draw",
        ));
    }
    Ok(FloorFriction {
        distribution,
        mean,
        spread,
    })
}

/// `[legs]`: the leg cylinders' valve gain, setting pressure and commands, lowering distance.
fn legs(c: &Checker<'_>, l: &LegsSection) -> Result<LegConfig, ScenarioError> {
    Ok(LegConfig {
        params: leg_params(c.positive(
            "legs.valve_gain_m3_per_s_v_sqrt_pa",
            l.valve_gain_m3_per_s_v_sqrt_pa,
        )?),
        set_pressure_pa: c.within("legs.set_pressure_pa", l.set_pressure_pa, 0.0, 31.5e6)?,
        set_command_v: c.within("legs.set_command_v", l.set_command_v, 0.0, 10.0)?,
        lower_command_v: -c.within("legs.lower_command_v", -l.lower_command_v, 0.0, 10.0)?,
        lower_distance_m: c.within("legs.lower_distance_m", l.lower_distance_m, 0.0, 0.5)?,
        yield_valve: relief_valve(
            c,
            (
                "legs.yield_pressure_pa",
                l.yield_pressure_pa,
                l.set_pressure_pa,
            ),
            ("legs.yield_rated_flow_m3_s", l.yield_rated_flow_m3_s),
            ("legs.yield_band_pa", l.yield_band_pa),
        )?,
    })
}

/// A relief valve of the characteristic Q = g·(P − P_y), g = Q_rated/ΔP_band, from its
/// cracking pressure (key, value, the pressure it must exceed) [Pa], rated flow (key, value)
/// [m³/s] and band (key, value) [Pa]: the legs' yield valves and the rams' port reliefs.
fn relief_valve(
    c: &Checker<'_>,
    (cracking_key, cracking_pa, above_pa): (&str, f64, f64),
    (flow_key, rated_flow_m3_s): (&str, f64),
    (band_key, band_pa): (&str, f64),
) -> Result<YieldValve, ScenarioError> {
    Ok(YieldValve {
        cracking_pa: c.within(cracking_key, cracking_pa, above_pa, 100e6)?,
        flow_gradient_m3_s_pa: c.within(flow_key, rated_flow_m3_s, 1e-6, 0.1)?
            / c.within(band_key, band_pa, 1e4, 20e6)?,
    })
}

/// `[ram_relief]`: how the rams' chambers are bounded. Off, the clamp to [P_r, P_s]; on,
/// the physics of [`ChamberLimits::Physical`] with a relief on each port: the cap side's along
/// its flow–pressure characteristic (cracking at `pressure_pa`, `rated_flow_m3_s` at
/// `band_pa` above it), the rod side's held at the cracking pressure. The cracking pressure
/// must lie above the supply `supply_pa`: below it the relief would open on the pump's own
/// pressure.
fn ram_limits(
    c: &Checker<'_>,
    r: &RamReliefSection,
    supply_pa: f64,
) -> Result<ChamberLimits, ScenarioError> {
    if !r.enabled {
        return Ok(ChamberLimits::Clamped);
    }
    let valve = relief_valve(
        c,
        ("ram_relief.pressure_pa", r.pressure_pa, supply_pa),
        ("ram_relief.rated_flow_m3_s", r.rated_flow_m3_s),
        ("ram_relief.band_pa", r.band_pa),
    )?;
    Ok(ChamberLimits::Physical {
        yield_valve: Some(valve),
        rod_relief_pa: Some(valve.cracking_pa),
    })
}

/// `[advance]`: the supports that advance, the group, cycle and spacing counts, the step and
/// its move profile, the snake, the ram's reserve, the move durations and the shearer speed.
fn advance(
    c: &Checker<'_>,
    a: &AdvanceSection,
    supports: usize,
    alignment_enabled: bool,
) -> Result<AdvanceConfig, ScenarioError> {
    let last_support = a.last_support.unwrap_or(supports - 1);
    if last_support >= supports || a.first_support > last_support {
        return Err(c.fail(
            "advance.last_support",
            format!("must satisfy first_support ≤ last_support < supports ({supports})"),
        ));
    }
    c.count("advance.group_size", a.group_size, 1, MAX_GROUP_SIZE)?;
    c.count("advance.cycles", a.cycles, 1, MAX_CYCLES)?;
    c.count("advance.trail_supports", a.trail_supports, 0, MAX_SUPPORTS)?;
    c.count("advance.snake_supports", a.snake_supports, 0, MAX_SUPPORTS)?;
    let step_m = c.within("advance.step_m", a.step_m, 0.0, 0.69)?;
    let s_curve = match a.profile.as_str() {
        "quintic" => false,
        "s-curve" => true,
        other => {
            return Err(c.fail(
                "advance.profile",
                format!("must be \"quintic\" or \"s-curve\" (got \"{other}\")"),
            ))
        }
    };
    check_snake(c, step_m, a.snake_supports)?;
    Ok(AdvanceConfig {
        step_m,
        ram_reserve_m: match a.ram_reserve_m {
            Some(r) => c.non_negative("advance.ram_reserve_m", r)?,
            None if alignment_enabled => ALIGNED_RAM_RESERVE_M,
            None => 0.0,
        },
        pull_duration_s: c.range(
            "advance.pull_duration_s",
            a.pull_duration_s,
            MIN_MOVE_DURATION_S,
            MAX_DURATION_S,
        )?,
        push_duration_s: c.range(
            "advance.push_duration_s",
            a.push_duration_s,
            MIN_MOVE_DURATION_S,
            MAX_DURATION_S,
        )?,
        s_curve,
        group_size: a.group_size,
        shearer_speed_m_s: c.positive("advance.shearer_speed_m_s", a.shearer_speed_m_s)?,
        trail_supports: a.trail_supports,
        snake_supports: a.snake_supports.max(1),
        cycles: a.cycles,
        first_support: a.first_support,
        last_support,
        preload_fraction: c.range("advance.preload_fraction", a.preload_fraction, 0.0, 1.0)?,
        pull_model_load: a.pull_model_load,
        pull_model_mass_kg: a
            .pull_model_mass_kg
            .map(|m| c.positive("advance.pull_model_mass_kg", m))
            .transpose()?,
        push_model_pan_mass: a.push_model_pan_mass,
        preload_command_v: c.within("advance.preload_command_v", a.preload_command_v, 0.0, 10.0)?,
    })
}

/// The snake's steepest slope 1.875·step/L must fit the chain's yaw freedom.
fn check_snake(c: &Checker<'_>, step_m: f64, snake_supports: usize) -> Result<(), ScenarioError> {
    let slope = 1.875 * step_m / (snake_supports.max(1) as f64 * PITCH_M);
    if slope > f64::from(PAN_YAW_LIMIT_RAD).tan() {
        return Err(c.fail(
            "advance.snake_supports",
            format!(
                "is too short: the snake's slope {:.1}° exceeds the conveyor's ±3° (use ≥ {})",
                slope.atan().to_degrees(),
                (1.875 * step_m / (f64::from(PAN_YAW_LIMIT_RAD).tan() * PITCH_M)).ceil()
            ),
        ));
    }
    Ok(())
}

/// `[ram]`, `[sensor]` and `[controller]`: the rams as a standalone scenario, one cylinder per
/// support, with the same validation and controller construction; the ram's stroke must hold
/// the step and the reserve.
fn rams(
    c: &Checker<'_>,
    raw: &FaceFile,
    timing: &Timing,
    advance: &AdvanceConfig,
) -> Result<Scenario, ScenarioError> {
    let ram_plant = plant_params(c, &raw.ram, "ram")?;
    if ram_plant.stroke_max_m < advance.step_m {
        return Err(c.fail("ram.stroke_max_m", "must be at least advance.step_m"));
    }
    if ram_plant.stroke_max_m < advance.step_m + advance.ram_reserve_m {
        return Err(c.fail(
            "advance.ram_reserve_m",
            format!(
                "step + reserve must fit the ram's {} m stroke (got {} + {})",
                ram_plant.stroke_max_m, advance.step_m, advance.ram_reserve_m
            ),
        ));
    }
    let mut ram_section = raw.ram.clone();
    if ram_section.preset.is_none() {
        ram_section.preset = Some("simulation".into());
    }
    let rams_file = ScenarioFile {
        name: Some("rams".into()),
        description: String::new(),
        seed: raw.seed,
        duration_s: timing.max_duration_s,
        control_period_s: timing.physics_dt_s,
        plant_substep_s: timing.hydraulic_substep_s,
        computation_delay_samples: 0,
        cylinders: raw.supports,
        plant: ram_section,
        sensor: raw.sensor.clone(),
        reference: ReferenceSection {
            profile: "quintic".into(),
            initial_m: advance.step_m + advance.ram_reserve_m,
            stroke_m: -advance.step_m,
            start_s: 0.0,
            duration_s: advance.pull_duration_s,
            accel_fraction: 0.3,
            jerk_fraction: 0.25,
            ..ReferenceSection::default()
        },
        load: Vec::new(),
        controller: raw.controller.clone(),
        imperfections: Default::default(),
    };
    Scenario::validate(rams_file, c.path)
}

/// `[disturbance]`: the rams' disturbance amplitude [N], its spread (0 to 1), its frequency [Hz].
fn disturbance(c: &Checker<'_>, d: &DisturbanceSection) -> Result<RamDisturbance, ScenarioError> {
    Ok(RamDisturbance {
        amplitude_n: c.non_negative("disturbance.ram_amplitude_n", d.ram_amplitude_n)?,
        amplitude_spread: {
            let s = c.non_negative("disturbance.ram_amplitude_spread", d.ram_amplitude_spread)?;
            if s > 1.0 {
                return Err(c.fail(
                    "disturbance.ram_amplitude_spread",
                    format!("must be 0 to 1 (got {s})"),
                ));
            }
            s
        },
        frequency_hz: c.non_negative("disturbance.frequency_hz", d.frequency_hz)?,
    })
}

/// `[alignment]`: the tolerance [m], the corrections, the approach [m], the shortest
/// correction [s] and the survey noise [m].
fn alignment(c: &Checker<'_>, a: &AlignmentSection) -> Result<AlignmentConfig, ScenarioError> {
    Ok(AlignmentConfig {
        enabled: a.enabled,
        tolerance_m: c.within("alignment.tolerance_m", a.tolerance_m, 1e-6, 0.05)?,
        max_corrections: c.count(
            "alignment.max_corrections",
            a.max_corrections,
            0,
            MAX_CORRECTIONS,
        )?,
        correction_gain: c.within("alignment.correction_gain", a.correction_gain, 0.0, 1.0)?,
        approach_short_m: c.within("alignment.approach_short_m", a.approach_short_m, 0.0, 0.1)?,
        correction_min_duration_s: c.within(
            "alignment.correction_min_duration_s",
            a.correction_min_duration_s,
            0.05,
            60.0,
        )?,
        survey_noise_m: {
            let v = c.non_negative("alignment.survey_noise_m", a.survey_noise_m)?;
            if v > 0.05 {
                return Err(c.fail(
                    "alignment.survey_noise_m",
                    format!("must be 0 to 0.05 m (got {v})"),
                ));
            }
            v
        },
    })
}

/// A relative path as given if it exists from here, else from the crate root.
fn resolve(p: &Path) -> PathBuf {
    if p.is_absolute() {
        return p.to_path_buf();
    }
    crate::assets::locate(p).unwrap_or_else(|| p.to_path_buf())
}

//! Scenarios: everything one run needs — plant, loads, reference, sensor, controller, timing —
//! read from TOML (`assets/scenarios/`), validated, and turned into the run's blocks.
//!
//! Errors name the file and the key (`controller.roc.k1_per_s`); TOML syntax errors and unknown
//! keys carry the parser's line and column.

pub mod file;

use crate::control::rbf::{RbfConfig, MAX_CENTRES_PER_AXIS, MAX_INPUTS};
use crate::control::roc::{HodConfig, RbfSignal};
use crate::control::{
    Controller, Discretisation, NominalModel, PiConfig, PiController, RocConfig, RocController,
    SyncConfig,
};
use crate::hydraulics::CylinderParams;
use crate::load::FrictionLoad;
use crate::reference::{PointToPoint, ProfileShape};
use file::{PlantSection, RocSection, ScenarioFile};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Longest simulated time a run may ask for [s]: one day. The longest shipped runs are 1000 s;
/// a face of 300 supports making the 20 cycles a face file allows takes some six hours.
pub const MAX_DURATION_S: f64 = 86_400.0;
/// Shortest control sample period [s] (100 kHz).
pub const MIN_CONTROL_PERIOD_S: f64 = 1e-5;
/// Longest control sample period [s] (10 Hz).
pub const MAX_CONTROL_PERIOD_S: f64 = 0.1;
/// Shortest plant integration sub-step [s].
pub const MIN_SUBSTEP_S: f64 = 1e-6;
/// Longest plant integration sub-step [s].
pub const MAX_SUBSTEP_S: f64 = 0.01;
/// Most plant sub-steps per control period (control_period_s / plant_substep_s): 10 000
/// sub-steps of every cylinder between two samples is already some milliseconds of work per
/// sample; a ratio of 10¹² (a 1e-15 s sub-step) would never finish a sample.
pub const MAX_SUBSTEPS_PER_PERIOD: f64 = 10_000.0;
/// Most cylinders of one scenario.
pub const MAX_CYLINDERS: usize = 300;
/// Longest computation delay [samples].
pub const MAX_DELAY_SAMPLES: usize = 100;
/// Most recorded cylinder-samples of a standalone run, (duration / period + 1) × cylinders. The
/// recording holds 11 `f64` channels per cylinder and sample in memory until the run ends (and
/// `timeseries.csv` some 17 bytes per value), so 10⁷ is ≈ 0.9 GB of memory and ≈ 1.9 GB of CSV:
/// 2 cylinders at 1 kHz for 83 minutes, or at 200 Hz for 7 hours.
pub const MAX_RECORDED_CYLINDER_SAMPLES: f64 = 1e7;
/// Longest valve time constant, of the plant or the controller's model [s] (a servo valve's
/// is milliseconds).
pub const MAX_VALVE_TIME_CONSTANT_S: f64 = 10.0;
/// Most internal steps of the differentiator per control sample.
pub const MAX_HOD_SUBSTEPS: usize = 100;

/// Why a scenario could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// TOML syntax, a wrong type or an unknown key (the message has line and column).
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// A value out of range or inconsistent with another.
    #[error("{path}: `{key}` {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Dotted key.
        key: String,
        /// What is wrong.
        message: String,
    },
}

/// Which controller drives the cylinders.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ControllerKind {
    /// PI baseline.
    Pi,
    /// Robust output-feedback controller.
    Roc,
}

impl ControllerKind {
    /// "pi" / "roc".
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Pi => "pi",
            Self::Roc => "roc",
        }
    }
}

/// Sensor noise distribution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum NoiseKind {
    /// No noise.
    None,
    /// Uniform in ±amplitude.
    Uniform,
    /// Gaussian with σ = amplitude.
    Gaussian,
}

/// The position sensor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SensorConfig {
    /// Distribution.
    pub noise: NoiseKind,
    /// Amplitude [m].
    pub noise_amplitude_m: f64,
    /// Quantisation step [m] (0 = none).
    pub quantisation_m: f64,
}

/// A validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Seed.
    pub seed: u64,
    /// Simulated time [s].
    pub duration_s: f64,
    /// Control sample period [s].
    pub control_period_s: f64,
    /// Plant sub-step [s].
    pub plant_substep_s: f64,
    /// Computation delay [samples].
    pub computation_delay_samples: usize,
    /// Number of cylinders.
    pub cylinders: usize,
    /// Plant parameters (shared by all cylinders, Assumption 1).
    pub plant: CylinderParams,
    /// Sensor.
    pub sensor: SensorConfig,
    /// Reference.
    pub reference: PointToPoint,
    /// One load per cylinder.
    pub loads: Vec<FrictionLoad>,
    /// Controller in use.
    pub controller_kind: ControllerKind,
    /// Output limit [V].
    pub command_limit_v: f64,
    /// Cross-coupling.
    pub sync: SyncConfig,
    /// PI gains (k_p [V/m], k_i [V/(m·s)]).
    pub pi_gains: (f64, f64),
    /// ROC settings as written (turned into a [`RocConfig`] by [`Scenario::roc_config`]).
    pub roc: RocSection,
    /// Where it came from.
    pub source: PathBuf,
}

/// Range checks that name the file and key of a failing value.
pub(crate) struct Checker<'a> {
    pub(crate) path: &'a Path,
}

impl Checker<'_> {
    pub(crate) fn fail(&self, key: &str, message: impl Into<String>) -> ScenarioError {
        ScenarioError::Invalid {
            path: self.path.to_path_buf(),
            key: key.to_string(),
            message: message.into(),
        }
    }
    pub(crate) fn positive(&self, key: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.fail(
                key,
                format!("must be a finite number > 0 (got {})", show(v)),
            ))
        }
    }
    pub(crate) fn non_negative(&self, key: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.fail(
                key,
                format!("must be a finite number ≥ 0 (got {})", show(v)),
            ))
        }
    }
    pub(crate) fn finite(&self, key: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.fail(key, format!("must be finite (got {})", show(v))))
        }
    }
    pub(crate) fn within(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v > lo && v <= hi {
            Ok(v)
        } else {
            Err(self.fail(
                key,
                format!("must be in ({}, {}] (got {})", show(lo), show(hi), show(v)),
            ))
        }
    }
    /// `v` in the closed range [lo, hi].
    pub(crate) fn range(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(v)
        } else {
            Err(self.fail(
                key,
                format!("must be in [{}, {}] (got {})", show(lo), show(hi), show(v)),
            ))
        }
    }
    /// A count `n` from `lo` to `hi`.
    pub(crate) fn count(
        &self,
        key: &str,
        n: usize,
        lo: usize,
        hi: usize,
    ) -> Result<usize, ScenarioError> {
        if (lo..=hi).contains(&n) {
            Ok(n)
        } else {
            Err(self.fail(key, format!("must be {lo} to {hi} (got {n})")))
        }
    }
    /// A plant sub-step that fits its period: at most the period and at most
    /// [`MAX_SUBSTEPS_PER_PERIOD`] of them in it (`period_key` names the period in messages).
    pub(crate) fn substep(
        &self,
        key: &str,
        substep_s: f64,
        period_key: &str,
        period_s: f64,
    ) -> Result<f64, ScenarioError> {
        let substep_s = self.range(key, substep_s, MIN_SUBSTEP_S, MAX_SUBSTEP_S)?;
        if substep_s > period_s * (1.0 + 1e-9) {
            return Err(self.fail(
                key,
                format!(
                    "must not exceed {period_key} ({}) (got {})",
                    show(period_s),
                    show(substep_s)
                ),
            ));
        }
        let ratio = period_s / substep_s;
        if ratio > MAX_SUBSTEPS_PER_PERIOD * (1.0 + 1e-9) {
            return Err(self.fail(
                key,
                format!(
                    "gives {} sub-steps per {period_key} ({}); at most \
                     {MAX_SUBSTEPS_PER_PERIOD} (use a sub-step ≥ {})",
                    show(ratio.round()),
                    show(period_s),
                    show(period_s / MAX_SUBSTEPS_PER_PERIOD)
                ),
            ));
        }
        Ok(substep_s)
    }
}

/// `v` for a message: as written for everyday magnitudes, in exponent form for the very large
/// and very small (`1e300`, not three hundred digits).
pub(crate) fn show(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e7).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A scenario file's text, or an error naming the file.
pub(crate) fn read_file(path: &Path) -> Result<String, ScenarioError> {
    std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// TOML text into `T`, syntax errors and unknown keys reported with `path`, line and column.
pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(
    text: &str,
    path: &Path,
) -> Result<T, ScenarioError> {
    toml::from_str(text).map_err(|e| ScenarioError::Parse {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })
}

/// The written name, else the file stem, else `fallback`.
pub(crate) fn name_or_stem(name: Option<&str>, path: &Path, fallback: &str) -> String {
    name.map(str::to_string).unwrap_or_else(|| {
        path.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| fallback.into())
    })
}

impl Scenario {
    /// Read and validate a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        Self::from_toml(&read_file(path)?, path)
    }

    /// Parse and validate TOML text; `path` is used for messages and the default name.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        let s = Self::validate(parse_toml(text, path)?, path)?;
        check_recording(&Checker { path }, "duration_s", s.duration_s, &s)?;
        Ok(s)
    }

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
        let sensor = SensorConfig {
            noise: match raw.sensor.noise.as_str() {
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
            noise_amplitude_m: c
                .non_negative("sensor.noise_amplitude_m", raw.sensor.noise_amplitude_m)?,
            quantisation_m: c.non_negative("sensor.quantisation_m", raw.sensor.quantisation_m)?,
        };
        let r = &raw.reference;
        let shape = match r.profile.as_str() {
            "quintic" => ProfileShape::Quintic,
            "s-curve" => ProfileShape::SCurve {
                accel_fraction: c.within("reference.accel_fraction", r.accel_fraction, 0.0, 0.5)?,
                jerk_fraction: c.within("reference.jerk_fraction", r.jerk_fraction, 0.0, 0.5)?,
            },
            other => {
                return Err(c.fail(
                    "reference.profile",
                    format!("must be \"quintic\" or \"s-curve\" (got \"{other}\")"),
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
        let reference = PointToPoint::new(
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
        );
        let loads = loads(&c, &raw)?;
        let ctl = &raw.controller;
        let controller_kind = match ctl.kind.as_str() {
            "pi" => ControllerKind::Pi,
            "roc" => ControllerKind::Roc,
            other => {
                return Err(c.fail(
                    "controller.kind",
                    format!("must be \"pi\" or \"roc\" (got \"{other}\")"),
                ))
            }
        };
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
            sensor,
            reference,
            loads,
            controller_kind,
            command_limit_v,
            sync,
            pi_gains,
            roc: ctl.roc.clone(),
            source: path.to_path_buf(),
        })
    }

    /// The ROC configuration this scenario describes (gains scaled, prediction horizon from the
    /// known latency, the nominal model from the plant with the stated mismatch).
    pub fn roc_config(&self) -> RocConfig {
        let r = &self.roc;
        let mut model = self.plant;
        model.valve_gain_m3_per_s_v_sqrt_pa *= r.model_valve_gain_scale;
        model.valve_time_constant_s = r
            .model_valve_time_constant_s
            .unwrap_or(self.plant.valve_time_constant_s);
        let prediction_horizon_s = if r.delay_compensation {
            (self.computation_delay_samples as f64 + 0.5) * self.control_period_s
                + model.valve_time_constant_s
        } else {
            0.0
        };
        let nnc_inputs = r
            .nnc
            .inputs
            .iter()
            .zip(&r.nnc.input_scales)
            .map(|(name, scale)| (signal(name).unwrap_or(RbfSignal::Velocity), *scale))
            .collect::<Vec<_>>();
        RocConfig {
            k1_per_s: r.k1_per_s * r.gain_scale,
            k2_per_s: r.k2_per_s * r.gain_scale,
            k3_per_s: r.k3_per_s * r.gain_scale,
            robust_gain_m_s3: r.robust_gain_m_s3,
            robust_boundary_m_s2: r.robust_boundary_m_s2,
            prediction_horizon_s,
            hod: HodConfig {
                order: r.hod.order,
                lambdas: r.hod.lambdas.clone(),
                lipschitz: r.hod.lipschitz,
                substeps: r.hod.substeps,
                discretisation: if r.hod.discretisation == "euler" {
                    Discretisation::Euler
                } else {
                    Discretisation::Homogeneous
                },
            },
            nnc_enabled: r.nnc.enabled,
            nnc: RbfConfig {
                inputs: nnc_inputs.len(),
                centres_per_axis: r.nnc.centres_per_axis,
                centre_min: r.nnc.centre_min,
                centre_max: r.nnc.centre_max,
                width: r.nnc.width,
                adaptation_gain: r.nnc.adaptation_gain,
                leakage_per_s: r.nnc.leakage_per_s,
                weight_limit: r.nnc.weight_limit,
            },
            nnc_inputs,
            model: NominalModel { params: model },
            command_limit_v: self.command_limit_v,
            sample_period_s: self.control_period_s,
            sync: self.sync,
        }
    }

    /// The PI configuration this scenario describes.
    pub fn pi_config(&self) -> PiConfig {
        PiConfig {
            kp_v_per_m: self.pi_gains.0,
            ki_v_per_m_s: self.pi_gains.1,
            command_limit_v: self.command_limit_v,
            sample_period_s: self.control_period_s,
            sync: self.sync,
        }
    }

    /// One controller per cylinder, of the scenario's kind.
    pub fn build_controllers(&self) -> Vec<Box<dyn Controller>> {
        (0..self.cylinders)
            .map(|_| self.build_controller(self.controller_kind))
            .collect()
    }

    /// One controller of `kind` with this scenario's settings.
    pub fn build_controller(&self, kind: ControllerKind) -> Box<dyn Controller> {
        match kind {
            ControllerKind::Pi => Box::new(PiController::new(self.pi_config())),
            ControllerKind::Roc => Box::new(RocController::new(self.roc_config())),
        }
    }
}

fn signal(name: &str) -> Option<RbfSignal> {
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
    let h = &r.hod;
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
    let n = &r.nnc;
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

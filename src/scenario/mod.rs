//! Scenarios: everything one run needs — plant, loads, reference, sensor, controller, timing —
//! read from TOML (`assets/scenarios/`), validated, and turned into the run's blocks.
//!
//! Errors name the file and the key (`controller.roc.k1_per_s`); TOML syntax errors and unknown
//! keys carry the parser's line and column.

mod check;
pub mod file;
mod validate;

pub(crate) use check::{name_or_stem, parse_toml, read_file, show, Checker};
use validate::signal;
pub(crate) use validate::{check_recording, plant_params};

use crate::control::rbf::RbfConfig;
use crate::control::roc::{HodConfig, RbfSignal};
use crate::control::{
    Controller, Discretisation, IdealConfig, IdealController, NominalModel, PiConfig, PiController,
    RocConfig, RocController, SyncConfig,
};
use crate::hydraulics::CylinderParams;
use crate::load::FrictionLoad;
use crate::reference::PointToPoint;
use file::{IdealSection, RocSection};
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
    /// The ideal reference ([`crate::control::ideal`]): the ROC's law on the simulated
    /// plant's true state; a measuring stick that only a simulated backend can run.
    Ideal,
}

impl ControllerKind {
    /// "pi" / "roc" / "ideal".
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Pi => "pi",
            Self::Roc => "roc",
            Self::Ideal => "ideal",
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
    /// The realistic rig's imperfections (shared by all cylinders; all off in the paper's
    /// cases).
    pub imperfections: crate::hydraulics::RigImperfections,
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
    /// The ideal reference's gains as written.
    pub ideal: IdealSection,
    /// Where it came from.
    pub source: PathBuf,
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
            model: NominalModel {
                params: model,
                coulomb_load_n: r.model_coulomb_load_n,
            },
            command_limit_v: self.command_limit_v,
            sample_period_s: self.control_period_s,
            sync: self.sync,
            pressure_observer_rad_s: r.pressure_feedback.then_some(r.pressure_observer_rad_s),
            model_observer_rad_s: r.model_observer.then_some(r.model_observer_rad_s),
            integral_gain_per_s2: r.integral_gain_per_s2,
        }
    }

    /// The ideal reference's configuration: the ROC's model, prediction horizon, limit and
    /// coupling, with the gains of `[controller.ideal]`.
    pub fn ideal_config(&self) -> IdealConfig {
        let roc = self.roc_config();
        IdealConfig {
            k1_per_s: self.ideal.k1_per_s,
            k2_per_s: self.ideal.k2_per_s,
            k3_per_s: self.ideal.k3_per_s,
            disturbance_feedforward: self.ideal.disturbance_feedforward,
            disturbance_filter_s: self.ideal.disturbance_filter_s,
            prediction_horizon_s: roc.prediction_horizon_s,
            model: roc.model,
            command_limit_v: roc.command_limit_v,
            sample_period_s: roc.sample_period_s,
            sync: roc.sync,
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
            ControllerKind::Ideal => Box::new(IdealController::new(self.ideal_config())),
        }
    }

    /// One controller of `kind` with this scenario's settings, a ROC's model assuming the
    /// moved mass `mass_kg` [kg] and the Coulomb load `coulomb_load_n` [N] (PI has no model).
    pub fn build_controller_for_load(
        &self,
        kind: ControllerKind,
        mass_kg: f64,
        coulomb_load_n: f64,
    ) -> Box<dyn Controller> {
        match kind {
            ControllerKind::Pi => Box::new(PiController::new(self.pi_config())),
            ControllerKind::Roc => {
                let mut cfg = self.roc_config();
                cfg.model.params.mass_kg = mass_kg;
                cfg.model.coulomb_load_n = coulomb_load_n;
                Box::new(RocController::new(cfg))
            }
            ControllerKind::Ideal => {
                let mut cfg = self.ideal_config();
                cfg.model.params.mass_kg = mass_kg;
                cfg.model.coulomb_load_n = coulomb_load_n;
                Box::new(IdealController::new(cfg))
            }
        }
    }
}

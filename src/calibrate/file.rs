//! `calibration.toml`: what `facetwin calibrate` writes and `--calibration` reads. Its
//! `[plant]` and `[imperfections]` tables use the scenario file's keys and overlay them on any
//! cylinder scenario (the simulated plant, the rig emulator's plant, the controller's model);
//! `[confidence_95]` (half-widths of the 95 % intervals) and `[fit]` are for the reader and
//! ignored by the overlay.

use super::model::{Model, Param};
use super::CalibrateError;
use crate::hydraulics::imperfections::StribeckFriction;
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// `[plant]` of a calibration.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlantOverlay {
    /// k_ext [m³/(s·V·√Pa)].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub valve_gain_m3_per_s_v_sqrt_pa: Option<f64>,
    /// τ [s].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub valve_time_constant_s: Option<f64>,
    /// b [N·s/m].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub viscous_damping_n_s_per_m: Option<f64>,
    /// C_t [m³/(s·Pa)].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leakage_m3_per_s_pa: Option<f64>,
    /// β [Pa].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bulk_modulus_pa: Option<f64>,
}

/// `[imperfections]` of a calibration.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ImperfectionsOverlay {
    /// d [V].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dead_band_v: Option<f64>,
    /// k_ret/k_ext [-].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub retraction_gain_ratio: Option<f64>,
    /// F_0 [N].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seal_preload_n: Option<f64>,
    /// r_brk [-].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub breakaway_ratio: Option<f64>,
}

/// How well the calibrated model fits.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct FitSummary {
    /// The identification log.
    pub log: String,
    /// The held-out log (or "last 25 % of the log").
    pub held_out: String,
    /// Samples fitted.
    pub samples: usize,
    /// Output-error cost, start (equation-error estimate) and end.
    pub initial_cost: f64,
    /// At the end.
    pub cost: f64,
    /// LM iterations.
    pub iterations: usize,
    /// Held out: position NRMSE (of stroke), segment by segment.
    pub position_nrmse: f64,
    /// Held out: cap pressure NRMSE (of supply), where logged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cap_pressure_nrmse: Option<f64>,
    /// Held out: rod pressure NRMSE (of supply), where logged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rod_pressure_nrmse: Option<f64>,
    /// Held-out position NRMSE of the nominal model, for comparison.
    pub nominal_position_nrmse: f64,
    /// Segment length [s].
    pub segment_s: f64,
}

/// A calibration file.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Calibration {
    /// Plant parameters.
    #[serde(default)]
    pub plant: PlantOverlay,
    /// Imperfections.
    #[serde(default)]
    pub imperfections: ImperfectionsOverlay,
    /// Half-widths of the 95 % confidence intervals, by parameter key.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub confidence_95: BTreeMap<String, f64>,
    /// Identified values by parameter key (the gains per direction among them).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub identified: BTreeMap<String, f64>,
    /// The fit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit: Option<FitSummary>,
}

impl Calibration {
    /// The calibration of the parameters `params` in `model`.
    pub fn of(model: &Model, params: &[Param]) -> Self {
        let has = |p: Param| params.contains(&p);
        let get = |p: Param| has(p).then(|| p.get(model));
        let seal = model.imperfections.seal_friction;
        Self {
            plant: PlantOverlay {
                valve_gain_m3_per_s_v_sqrt_pa: get(Param::ExtensionGain),
                valve_time_constant_s: get(Param::ValveLag),
                viscous_damping_n_s_per_m: get(Param::ViscousDamping),
                leakage_m3_per_s_pa: get(Param::Leakage),
                bulk_modulus_pa: get(Param::BulkModulus),
            },
            imperfections: ImperfectionsOverlay {
                dead_band_v: get(Param::DeadBand),
                retraction_gain_ratio: has(Param::RetractionGain)
                    .then_some(model.imperfections.valve.retraction_gain_ratio),
                seal_preload_n: seal.and(get(Param::SealCoulomb)),
                breakaway_ratio: seal.and(get(Param::BreakawayRatio)),
            },
            identified: params
                .iter()
                .map(|p| (p.key().to_string(), p.get(model)))
                .collect(),
            ..Self::default()
        }
    }

    /// Read `path`.
    pub fn load(path: &Path) -> Result<Self, CalibrateError> {
        let text = std::fs::read_to_string(path).map_err(|e| CalibrateError::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        toml::from_str(&text).map_err(|e| CalibrateError::File {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// Write `path`, headed by `comment` (each line prefixed with "# ").
    pub fn save(&self, path: &Path, comment: &str) -> Result<(), CalibrateError> {
        let body = toml::to_string(self).map_err(|e| CalibrateError::File {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let head: String = comment.lines().map(|l| format!("# {l}\n")).collect();
        std::fs::write(path, head + &body).map_err(|e| CalibrateError::Io {
            path: path.to_path_buf(),
            source: e,
        })
    }

    /// Overlay on `s`, every value checked (finite, in its physical range; `path` and the key
    /// named otherwise). A scenario without seal friction gets a Stribeck seal with the
    /// calibrated preload and ratio, no pressure dependence and a 10 mm/s breakaway velocity.
    pub fn apply(&self, s: &mut Scenario, path: &Path) -> Result<(), CalibrateError> {
        let check = |key: &str, v: f64, lo: f64| -> Result<f64, CalibrateError> {
            if v.is_finite() && v >= lo {
                Ok(v)
            } else {
                Err(CalibrateError::File {
                    path: path.to_path_buf(),
                    message: format!("{key} = {v}: must be finite and at least {lo}"),
                })
            }
        };
        let p = &self.plant;
        let plant = &mut s.plant;
        for (key, value, lo, target) in [
            (
                "plant.valve_gain_m3_per_s_v_sqrt_pa",
                p.valve_gain_m3_per_s_v_sqrt_pa,
                1e-300,
                &mut plant.valve_gain_m3_per_s_v_sqrt_pa,
            ),
            (
                "plant.valve_time_constant_s",
                p.valve_time_constant_s,
                0.0,
                &mut plant.valve_time_constant_s,
            ),
            (
                "plant.viscous_damping_n_s_per_m",
                p.viscous_damping_n_s_per_m,
                0.0,
                &mut plant.viscous_damping_n_s_per_m,
            ),
            (
                "plant.leakage_m3_per_s_pa",
                p.leakage_m3_per_s_pa,
                0.0,
                &mut plant.leakage_m3_per_s_pa,
            ),
            (
                "plant.bulk_modulus_pa",
                p.bulk_modulus_pa,
                1e6,
                &mut plant.bulk_modulus_pa,
            ),
        ] {
            if let Some(v) = value {
                *target = check(key, v, lo)?;
            }
        }
        let i = &self.imperfections;
        let imp = &mut s.imperfections;
        if let Some(v) = i.dead_band_v {
            imp.valve.dead_band_v = check("imperfections.dead_band_v", v, 0.0)?;
        }
        if let Some(v) = i.retraction_gain_ratio {
            imp.valve.retraction_gain_ratio =
                check("imperfections.retraction_gain_ratio", v, 1e-3)?;
        }
        if i.seal_preload_n.is_some() || i.breakaway_ratio.is_some() {
            let mut seal = imp.seal_friction.unwrap_or(StribeckFriction {
                preload_n: 0.0,
                pressure_coefficient_n_per_pa: 0.0,
                breakaway_ratio: 1.0,
                breakaway_velocity_m_s: 0.01,
            });
            if let Some(v) = i.seal_preload_n {
                seal.preload_n = check("imperfections.seal_preload_n", v, 0.0)?;
            }
            if let Some(v) = i.breakaway_ratio {
                seal.breakaway_ratio = check("imperfections.breakaway_ratio", v, 1.0)?;
            }
            imp.seal_friction = Some(seal);
        }
        Ok(())
    }
}

/// Load the calibration at `path` and overlay it on `s`.
pub fn overlay(s: &mut Scenario, path: &Path) -> Result<(), CalibrateError> {
    Calibration::load(path)?.apply(s, path)
}

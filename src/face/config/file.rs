//! The face scenario file as written: one serde struct per TOML table, every table rejecting
//! unknown keys, with the defaults of every key (SI units as the key names say: `_m`, `_s`,
//! `_pa`, `_n`, `_v`, `_hz`). [`super::validate`] checks it into a [`super::FaceScenario`].

use crate::scenario::file::{ControllerSection, PlantSection, SensorSection};
use serde::Deserialize;
use std::path::PathBuf;

/// The file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FaceFile {
    pub(super) name: Option<String>,
    #[serde(default)]
    pub(super) description: String,
    #[serde(default = "one_u64")]
    pub(super) seed: u64,
    pub(super) supports: usize,
    #[serde(default = "default_physics_dt")]
    pub(super) physics_dt_s: f64,
    #[serde(default = "default_substep")]
    pub(super) hydraulic_substep_s: f64,
    #[serde(default = "default_settle")]
    pub(super) settle_s: f64,
    #[serde(default = "default_max_duration")]
    pub(super) max_duration_s: f64,
    #[serde(default = "default_log_every")]
    pub(super) log_every_steps: usize,
    #[serde(default = "default_log_pose_rate")]
    pub(super) log_pose_rate_hz: f64,
    #[serde(default)]
    pub(super) urdf: UrdfSection,
    #[serde(default)]
    pub(super) floor: FloorSection,
    #[serde(default)]
    pub(super) roof: RoofSection,
    #[serde(default)]
    pub(super) legs: LegsSection,
    #[serde(default)]
    pub(super) ram: PlantSection,
    #[serde(default)]
    pub(super) ram_relief: RamReliefSection,
    #[serde(default)]
    pub(super) sensor: SensorSection,
    pub(super) controller: ControllerSection,
    #[serde(default)]
    pub(super) advance: AdvanceSection,
    #[serde(default)]
    pub(super) disturbance: DisturbanceSection,
    #[serde(default)]
    pub(super) alignment: AlignmentSection,
}

/// `[alignment]`: face alignment closed on a survey of the absolute base and pan positions
/// (see [`super::AlignmentConfig`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct AlignmentSection {
    pub(super) enabled: bool,
    pub(super) tolerance_m: f64,
    pub(super) max_corrections: usize,
    pub(super) correction_gain: f64,
    pub(super) approach_short_m: f64,
    pub(super) correction_min_duration_s: f64,
    pub(super) survey_noise_m: f64,
}

/// The defaults of every `[alignment]` key, the table absent or not.
impl Default for AlignmentSection {
    fn default() -> Self {
        Self {
            enabled: false,
            tolerance_m: 0.2e-3,
            max_corrections: 6,
            correction_gain: 0.8,
            approach_short_m: 0.01,
            correction_min_duration_s: 1.0,
            survey_noise_m: 0.0,
        }
    }
}

/// `[disturbance]`: a force on each ram's piston, F_d,i = A_i·sin(2π·f·t + φ_i) (the face
/// analogue of the paper's F_d1, F_d2), with A_i = A·(1 + s·U(−1, 1)) and φ_i ~ U(0, 2π)
/// drawn per support from the scenario seed.
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct DisturbanceSection {
    pub(super) ram_amplitude_n: f64,
    pub(super) ram_amplitude_spread: f64,
    pub(super) frequency_hz: f64,
}

/// The defaults of every `[disturbance]` key, the table absent or not (the derived default
/// had left the frequency at 0 without the table and 0.5 Hz with it).
impl Default for DisturbanceSection {
    fn default() -> Self {
        Self {
            ram_amplitude_n: 0.0,
            ram_amplitude_spread: 0.0,
            frequency_hz: 0.5,
        }
    }
}

fn one_u64() -> u64 {
    1
}
fn default_physics_dt() -> f64 {
    0.002
}
fn default_substep() -> f64 {
    1e-4
}
fn default_settle() -> f64 {
    1.0
}
fn default_max_duration() -> f64 {
    600.0
}
fn default_log_every() -> usize {
    10
}

fn default_log_pose_rate() -> f64 {
    super::DEFAULT_LOG_POSE_RATE_HZ
}

/// `[urdf]`: the support and pan URDF files (see [`super::FaceScenario::support_urdf`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct UrdfSection {
    #[serde(default = "default_support_urdf")]
    pub(super) support: PathBuf,
    #[serde(default = "default_pan_urdf")]
    pub(super) pan: PathBuf,
}

fn default_support_urdf() -> PathBuf {
    PathBuf::from("urdf/shield_support.urdf")
}
fn default_pan_urdf() -> PathBuf {
    PathBuf::from("urdf/line_pan.urdf")
}

impl Default for UrdfSection {
    fn default() -> Self {
        Self {
            support: default_support_urdf(),
            pan: default_pan_urdf(),
        }
    }
}

/// `[floor]`: the friction draw under the bases and the friction under the pans.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FloorSection {
    #[serde(default = "default_mu")]
    pub(super) friction_mean: f64,
    #[serde(default)]
    pub(super) friction_spread: f64,
    #[serde(default = "default_distribution")]
    pub(super) distribution: String,
    #[serde(default = "default_mu")]
    pub(super) pan_friction: f64,
    pub(super) profile: Option<ProfileSection>,
    pub(super) soft: Option<SoftSection>,
}

/// `[floor.soft]`: a Winkler floor under the bases (see [`crate::face::soft_floor`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct SoftSection {
    pub(super) enabled: bool,
    pub(super) modulus_pa_per_m: f64,
    pub(super) time_constant_s: f64,
}

impl Default for SoftSection {
    fn default() -> Self {
        Self {
            enabled: false,
            // a mudstone floor: 2.5 MPa of toe pressure sinks it 25 mm
            modulus_pa_per_m: 1e8,
            time_constant_s: 0.1,
        }
    }
}

/// `[floor.profile]`: the floor's shape (see [`crate::face::floor`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ProfileSection {
    /// "flat", "random" or "survey".
    pub(super) kind: String,
    #[serde(default)]
    pub(super) amplitude_m: f64,
    #[serde(default = "default_wavelength")]
    pub(super) wavelength_along_m: f64,
    #[serde(default = "default_wavelength")]
    pub(super) wavelength_across_m: f64,
    /// A CSV of `x_m,y_m,z_m` rows on a regular grid (relative to the face file).
    pub(super) survey: Option<PathBuf>,
}

fn default_wavelength() -> f64 {
    50.0
}

fn default_mu() -> f64 {
    0.3
}
fn default_distribution() -> String {
    "uniform".into()
}

impl Default for FloorSection {
    fn default() -> Self {
        Self {
            friction_mean: default_mu(),
            friction_spread: 0.0,
            distribution: default_distribution(),
            pan_friction: default_mu(),
            profile: None,
            soft: None,
        }
    }
}

/// `[roof]`: roof height above the floor [m] and canopy–roof friction.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RoofSection {
    #[serde(default = "default_roof_height")]
    pub(super) height_m: f64,
    #[serde(default = "default_roof_friction")]
    pub(super) friction: f64,
    #[serde(default)]
    pub(super) convergence_mm_per_h: f64,
    #[serde(default)]
    pub(super) seam_amplitude_m: f64,
    #[serde(default = "default_wavelength")]
    pub(super) seam_wavelength_m: f64,
    pub(super) weighting: Option<WeightingSection>,
}

/// `[roof.weighting]`: periodic weighting events (see [`crate::face::roof`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct WeightingSection {
    pub(super) interval_s: f64,
    pub(super) duration_s: f64,
    pub(super) span_supports: usize,
    pub(super) rate_mm_per_h: f64,
    #[serde(default)]
    pub(super) first_s: f64,
}

fn default_roof_height() -> f64 {
    1.501
}
fn default_roof_friction() -> f64 {
    0.4
}

impl Default for RoofSection {
    fn default() -> Self {
        Self {
            height_m: default_roof_height(),
            friction: default_roof_friction(),
            convergence_mm_per_h: 0.0,
            seam_amplitude_m: 0.0,
            seam_wavelength_m: default_wavelength(),
            weighting: None,
        }
    }
}

/// `[legs]`: setting pressure [Pa], valve commands [V], lowering distance [m], valve gain.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LegsSection {
    #[serde(default = "default_set_pressure")]
    pub(super) set_pressure_pa: f64,
    #[serde(default = "default_set_command")]
    pub(super) set_command_v: f64,
    #[serde(default = "default_lower_command")]
    pub(super) lower_command_v: f64,
    #[serde(default = "default_lower_distance")]
    pub(super) lower_distance_m: f64,
    #[serde(default = "default_leg_gain")]
    pub(super) valve_gain_m3_per_s_v_sqrt_pa: f64,
    #[serde(default = "default_yield_pressure")]
    pub(super) yield_pressure_pa: f64,
    #[serde(default = "default_yield_flow")]
    pub(super) yield_rated_flow_m3_s: f64,
    #[serde(default = "default_yield_band")]
    pub(super) yield_band_pa: f64,
}

fn default_yield_pressure() -> f64 {
    38.5e6
}
fn default_yield_flow() -> f64 {
    5e-4
}
fn default_yield_band() -> f64 {
    2e6
}

fn default_set_pressure() -> f64 {
    20e6
}
fn default_set_command() -> f64 {
    10.0
}
fn default_lower_command() -> f64 {
    -5.0
}
fn default_lower_distance() -> f64 {
    0.05
}
fn default_leg_gain() -> f64 {
    1e-7
}

impl Default for LegsSection {
    fn default() -> Self {
        Self {
            set_pressure_pa: default_set_pressure(),
            set_command_v: default_set_command(),
            lower_command_v: default_lower_command(),
            lower_distance_m: default_lower_distance(),
            valve_gain_m3_per_s_v_sqrt_pa: default_leg_gain(),
            yield_pressure_pa: default_yield_pressure(),
            yield_rated_flow_m3_s: default_yield_flow(),
            yield_band_pa: default_yield_band(),
        }
    }
}

/// `[ram_relief]`: the rams' port relief valves (see [`super::RamRelief`]); off, the rams'
/// chambers stay clamped to [P_r, P_s].
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct RamReliefSection {
    pub(super) enabled: bool,
    pub(super) pressure_pa: f64,
    pub(super) rated_flow_m3_s: f64,
    pub(super) band_pa: f64,
}

/// The defaults of every `[ram_relief]` key: a ZY3200-class circuit's port reliefs crack at
/// about 1.2× the 31.5 MPa supply.
impl Default for RamReliefSection {
    fn default() -> Self {
        Self {
            enabled: false,
            pressure_pa: 38e6,
            rated_flow_m3_s: 2e-4,
            band_pa: 2e6,
        }
    }
}

/// `[advance]`: the advance sequence (see [`super::AdvanceConfig`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct AdvanceSection {
    #[serde(default = "default_step")]
    pub(super) step_m: f64,
    #[serde(default)]
    pub(super) ram_reserve_m: Option<f64>,
    #[serde(default = "default_pull_duration")]
    pub(super) pull_duration_s: f64,
    #[serde(default = "default_push_duration")]
    pub(super) push_duration_s: f64,
    #[serde(default = "default_profile")]
    pub(super) profile: String,
    #[serde(default = "default_group")]
    pub(super) group_size: usize,
    #[serde(default = "default_shearer_speed")]
    pub(super) shearer_speed_m_s: f64,
    #[serde(default = "default_trail")]
    pub(super) trail_supports: usize,
    #[serde(default = "default_snake")]
    pub(super) snake_supports: usize,
    #[serde(default = "one_usize")]
    pub(super) cycles: usize,
    #[serde(default)]
    pub(super) first_support: usize,
    pub(super) last_support: Option<usize>,
    #[serde(default)]
    pub(super) preload_fraction: f64,
    #[serde(default)]
    pub(super) pull_model_load: bool,
    pub(super) pull_model_mass_kg: Option<f64>,
    #[serde(default)]
    pub(super) push_model_pan_mass: bool,
    #[serde(default = "default_preload_command")]
    pub(super) preload_command_v: f64,
}

fn default_preload_command() -> f64 {
    2.0
}

fn default_step() -> f64 {
    0.6
}
fn default_pull_duration() -> f64 {
    4.0
}
fn default_push_duration() -> f64 {
    4.0
}
fn default_profile() -> String {
    "quintic".into()
}
fn default_group() -> usize {
    2
}
fn default_shearer_speed() -> f64 {
    0.5
}
fn default_trail() -> usize {
    2
}
fn default_snake() -> usize {
    16
}
fn one_usize() -> usize {
    1
}

impl Default for AdvanceSection {
    fn default() -> Self {
        Self {
            step_m: default_step(),
            ram_reserve_m: None,
            pull_duration_s: default_pull_duration(),
            push_duration_s: default_push_duration(),
            profile: default_profile(),
            group_size: default_group(),
            shearer_speed_m_s: default_shearer_speed(),
            trail_supports: default_trail(),
            snake_supports: default_snake(),
            cycles: 1,
            first_support: 0,
            last_support: None,
            preload_fraction: 0.0,
            pull_model_load: false,
            pull_model_mass_kg: None,
            push_model_pan_mass: false,
            preload_command_v: default_preload_command(),
        }
    }
}

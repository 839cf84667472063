//! The face scenario file (TOML): how many supports, the floor and roof, the legs, the
//! advancing rams and their controller, and the advance sequence. Unknown keys and out-of-range
//! values are errors that name the file and key (`assets/scenarios/README.md`, "Face scenarios").
//!
//! This module holds the limits and the validated types (lengths in m, times in s, pressures in
//! Pa, forces in N, valve commands in V); `file` holds the file as written and `validate` the
//! checks that turn one into the other.

mod file;
mod validate;

use crate::hydraulics::CylinderParams;
use crate::hydraulics::{ChamberLimits, YieldValve};
use crate::scenario::{parse_toml, read_file, Checker, Scenario, ScenarioError};
use std::path::{Path, PathBuf};

/// Most supports on a face (450 m at the 1.5 m pitch).
pub const MAX_SUPPORTS: usize = 300;
/// Shortest rapier step [s].
pub const MIN_PHYSICS_DT_S: f64 = 1e-5;
/// Longest rapier step [s].
pub const MAX_PHYSICS_DT_S: f64 = 0.005;
/// Most physics steps of one run, max_duration_s / physics_dt_s: a day
/// ([`crate::scenario::MAX_DURATION_S`]) at the default 2 ms step is 4.3·10⁷; a finer step
/// shortens the longest run in proportion.
pub const MAX_PHYSICS_STEPS: f64 = 5e7;
/// Longest logging period [physics steps] (0 logs every step, as 1 does).
pub const MAX_LOG_EVERY_STEPS: usize = 1_000_000;
/// Rate at which the rerun log samples the bodies' poses [Hz of simulated time] by default:
/// above the 25–30 Hz at which a replay looks continuous.
pub const DEFAULT_LOG_POSE_RATE_HZ: f64 = 30.0;
/// Highest pose sampling rate of the rerun log [Hz]; above the physics rate it samples every
/// step.
pub const MAX_LOG_POSE_RATE_HZ: f64 = 1000.0;
/// Shortest pull or push of the advance sequence [s]: a 0.6 m step in 0.1 s would take
/// 6 m/s, about ten times the fastest the shipped ram's valve moves it even unloaded.
pub const MIN_MOVE_DURATION_S: f64 = 0.1;
/// Most supports pulled at once.
pub const MAX_GROUP_SIZE: usize = 10;
/// Most shearer passes of one run.
pub const MAX_CYCLES: usize = 20;
/// Most correction moves after one pull or push.
pub const MAX_CORRECTIONS: usize = 10;

/// Floor friction draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FrictionDistribution {
    /// Uniform in mean ± spread.
    Uniform,
    /// Normal with σ = spread, clipped to [0.05, 1.5].
    Normal,
}

/// Leg cylinders: set to the roof at a pressure, lowered by a distance.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LegConfig {
    /// Cylinder parameters (bore 230 mm, 210 mm column, 1 m stroke).
    pub params: CylinderParams,
    /// Cap pressure at which a setting leg's valve closes [Pa].
    pub set_pressure_pa: f64,
    /// Valve command while setting [V].
    pub set_command_v: f64,
    /// Valve command while lowering [V] (< 0).
    pub lower_command_v: f64,
    /// How far a lowering leg retracts [m].
    pub lower_distance_m: f64,
    /// Each leg's yield valve on its cap side.
    pub yield_valve: YieldValve,
}

impl LegConfig {
    /// How a leg's chambers are bounded: physical, the cap side with its yield valve, the rod
    /// side's line relieving at the supply pressure (without it, a lowered leg's rod side
    /// reached 32 MPa under the hanging canopy while its support was pulled).
    pub fn limits(&self) -> ChamberLimits {
        ChamberLimits::Physical {
            yield_valve: Some(self.yield_valve),
            rod_relief_pa: Some(self.params.supply_pressure_pa),
        }
    }
}

/// The advance sequence.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AdvanceConfig {
    /// Advancing step [m].
    pub step_m: f64,
    /// Stroke the ram keeps in hand at the end of a pull [m]: it starts at (and is pushed back
    /// to) step + reserve and a pull ends at the reserve, clear of the end stop, so that the
    /// alignment's correction moves have room. Defaults to 0.06 m with face alignment on and
    /// to 0 without (the pull ends on the end stop, which makes its length exact).
    pub ram_reserve_m: f64,
    /// Duration of a pull (ram retraction by one step) [s].
    pub pull_duration_s: f64,
    /// Duration of one pan's push [s].
    pub push_duration_s: f64,
    /// Quintic or S-curve shape of each move.
    pub s_curve: bool,
    /// Supports pulled at once (adjacent, synchronised).
    pub group_size: usize,
    /// Shearer speed along the face [m/s].
    pub shearer_speed_m_s: f64,
    /// A group starts when the shearer is this many supports past its far end.
    pub trail_supports: usize,
    /// A pan is pushed once the support this many places ahead of it has been set again.
    pub snake_supports: usize,
    /// Full passes of the shearer.
    pub cycles: usize,
    /// First support that advances.
    pub first_support: usize,
    /// Last support that advances (inclusive).
    pub last_support: usize,
    /// Pre-load of a pull (0 = none, at most 1): while a support's legs are lowered its ram
    /// builds the pull force A2·P2 − A1·P1 up to this fraction of the floor's mean static
    /// friction on the support's weight, μ_mean·m·g, on its measured chamber pressures, so
    /// that the pull's reference starts with the oil column already compressed to (nearly)
    /// the breakaway force (see [`crate::face::run`]'s pre-load).
    pub preload_fraction: f64,
    /// Largest valve command of the pre-load [V] (its force loop's authority).
    pub preload_command_v: f64,
    /// Whether the ROC's model of a pull assumes the floor's mean friction on the support's
    /// weight as its Coulomb load (else `[controller.roc] model_coulomb_load_n`, as a push).
    pub pull_model_load: bool,
    /// The mass the ROC's model of a pull and of the alignment's correction moves assumes
    /// [kg], where set; else the ram's `mass_kg`.
    pub pull_model_mass_kg: Option<f64>,
    /// Whether the ROC's model of a push assumes the pan's URDF mass as the moved mass (else
    /// the ram's `mass_kg`, that of the support it pulls).
    pub push_model_pan_mass: bool,
}

/// Per-support disturbance force on the rams (see `[disturbance]` in the schema).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RamDisturbance {
    /// Mean amplitude A [N].
    pub amplitude_n: f64,
    /// Relative spread s of the amplitude between supports (0 to 1).
    pub amplitude_spread: f64,
    /// Frequency f [Hz].
    pub frequency_hz: f64,
}

/// Face alignment: each support's advance closed on a survey of where its base and pan
/// stand, against the straight line the face was built on, moved on by one step per cycle.
///
/// * A pull aims `approach_short_m` short of the line (from the surveyed base).
/// * After a pull, while the surveyed base is more than `tolerance_m` short of its line, the
///   ram makes a correction move of `correction_gain` × the shortfall (legs still lowered), up
///   to `max_corrections` times, one support at a time among neighbours and none beside a
///   neighbour still being set (a pulled base drags its neighbour). This takes out what the conveyor gave way while it was pulled against.
/// * A push moves the pan by the surveyed distance to its line instead of by one step, and is
///   corrected the same way (both directions: the base is set).
///
/// The survey reads the true positions with uniform noise of ±`survey_noise_m`, seeded.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct AlignmentConfig {
    /// Whether the advance is closed on the survey.
    pub enabled: bool,
    /// Largest shortfall of a pulled base left uncorrected [m].
    pub tolerance_m: f64,
    /// Correction moves after one pull or push, at most.
    pub max_corrections: usize,
    /// Fraction of the surveyed shortfall each correction moves (below 1: a conveyor that
    /// springs back as its base is pulled on can make the base overshoot, and a lowered base
    /// cannot be pushed back).
    pub correction_gain: f64,
    /// How far short of its line the pull aims [m]: a lowered base cannot be pushed back, so
    /// the pull stops short of the line by more than the ram overshoots, and the corrections
    /// close in from behind.
    pub approach_short_m: f64,
    /// Shortest duration of a correction move [s] (longer ones take the pull's speed).
    pub correction_min_duration_s: f64,
    /// Half-width of the survey's uniform noise [m].
    pub survey_noise_m: f64,
}

/// A validated face scenario.
#[derive(Debug, Clone)]
pub struct FaceScenario {
    /// Name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Seed (floor friction, sensor noise).
    pub seed: u64,
    /// Number of supports (1 to [`MAX_SUPPORTS`]).
    pub supports: usize,
    /// Physics step [s].
    pub physics_dt_s: f64,
    /// Hydraulic sub-step inside each physics step [s].
    pub hydraulic_substep_s: f64,
    /// Time with every support set before the sequence starts [s].
    pub settle_s: f64,
    /// The run stops here even if the sequence has not finished [s].
    pub max_duration_s: f64,
    /// Log to rerun / CSV every this many physics steps.
    pub log_every_steps: usize,
    /// The rerun log samples the bodies' poses at this rate of simulated time [Hz] (each body
    /// only when it has moved since its last logged pose).
    pub log_pose_rate_hz: f64,
    /// Support URDF.
    pub support_urdf: PathBuf,
    /// Pan URDF.
    pub pan_urdf: PathBuf,
    /// Mean floor friction coefficient under the bases.
    pub friction_mean: f64,
    /// Spread of the floor friction.
    pub friction_spread: f64,
    /// Distribution of the floor friction.
    pub friction_distribution: FrictionDistribution,
    /// Floor friction under the pans.
    pub pan_friction: f64,
    /// The floor's shape and the seam's variation above it.
    pub floor_profile: crate::face::floor::FloorProfile,
    /// The soft floor under the bases (`[floor.soft]`; none: rigid).
    pub soft_floor: Option<crate::face::soft_floor::SoftFloorConfig>,
    /// Roof height above the floor [m].
    pub roof_height_m: f64,
    /// Canopy–roof friction.
    pub roof_friction: f64,
    /// Steady roof convergence [m/s] (0: a still roof).
    pub roof_convergence_m_s: f64,
    /// Periodic weighting of the roof.
    pub roof_weighting: Option<crate::face::roof::WeightingConfig>,
    /// Legs.
    pub legs: LegConfig,
    /// Advance sequence.
    pub advance: AdvanceConfig,
    /// Disturbance force on the rams.
    pub disturbance: RamDisturbance,
    /// Face alignment.
    pub alignment: AlignmentConfig,
    /// The rams: plant, sensor, controller and timing, as a standalone scenario with one
    /// cylinder per support (its reference is unused: the sequence makes the references).
    pub rams: Scenario,
    /// How the rams' chambers are bounded (`[ram_relief]`): clamped to [P_r, P_s] unless
    /// their port reliefs are on.
    pub ram_limits: ChamberLimits,
    /// The file.
    pub source: PathBuf,
}

/// Leg cylinder of the ZY3200/08/18D class (see `urdf/README.md`).
pub fn leg_params(valve_gain: f64) -> CylinderParams {
    let bore = 0.23f64;
    let column = 0.21f64;
    let a1 = std::f64::consts::PI / 4.0 * bore * bore;
    CylinderParams {
        piston_area_m2: a1,
        annulus_area_m2: a1 - std::f64::consts::PI / 4.0 * column * column,
        mass_kg: 1.0,
        viscous_damping_n_s_per_m: 0.0,
        supply_pressure_pa: 31.5e6,
        return_pressure_pa: 0.0,
        bulk_modulus_pa: 7e8,
        dead_volume_cap_m3: 0.01,
        dead_volume_rod_m3: 0.012,
        leakage_m3_per_s_pa: 0.0,
        valve_gain_m3_per_s_v_sqrt_pa: valve_gain,
        command_limit_v: 10.0,
        valve_time_constant_s: 0.0,
        laminar_pressure_pa: 1e5,
        stroke_min_m: 0.0,
        stroke_max_m: 1.0,
        end_stop_stiffness_n_per_m: 1e9,
        end_stop_damping_n_s_per_m: 1e6,
    }
}

impl FaceScenario {
    /// Read and validate a face scenario; URDF paths are relative to the crate root or the
    /// current directory.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        Self::from_toml(&read_file(path)?, path)
    }

    /// Read `path`, set each dotted key of `overrides` (e.g. `("supports", 150)`), validate.
    pub fn load_with(
        path: &Path,
        overrides: &[(&str, toml::Value)],
    ) -> Result<Self, ScenarioError> {
        let mut table: toml::Table = parse_toml(&read_file(path)?, path)?;
        for (key, value) in overrides {
            set_dotted(&mut table, key, value.clone())
                .map_err(|m| Checker { path }.fail(key, m))?;
        }
        Self::from_toml(&table.to_string(), path)
    }
}

/// Set `a.b.c = value` in `table`, creating the intermediate tables.
pub(crate) fn set_dotted(
    table: &mut toml::Table,
    key: &str,
    value: toml::Value,
) -> Result<(), String> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().ok_or("empty key")?;
    let mut t = table;
    for p in parts {
        if p.is_empty() {
            return Err("empty key segment".into());
        }
        let entry = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = entry
            .as_table_mut()
            .ok_or_else(|| format!("`{p}` is not a table"))?;
    }
    if last.is_empty() {
        return Err("empty key segment".into());
    }
    t.insert(last.to_string(), value);
    Ok(())
}

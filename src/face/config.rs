//! The face scenario file (TOML): how many supports, the floor and roof, the legs, the
//! advancing rams and their controller, and the advance sequence. Unknown keys and out-of-range
//! values are errors that name the file and key (`assets/scenarios/README.md`, "Face scenarios").

use crate::hydraulics::CylinderParams;
use crate::scenario::file::{
    ControllerSection, PlantSection, ReferenceSection, ScenarioFile, SensorSection,
};
use crate::scenario::{
    name_or_stem, parse_toml, plant_params, read_file, Checker, Scenario, ScenarioError,
    MAX_DURATION_S,
};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Most supports on a face (450 m at the 1.5 m pitch).
pub const MAX_SUPPORTS: usize = 300;
/// Shortest rapier step [s].
pub const MIN_PHYSICS_DT_S: f64 = 1e-5;
/// Longest rapier step [s].
pub const MAX_PHYSICS_DT_S: f64 = 0.005;
/// Most physics steps of one run, max_duration_s / physics_dt_s: a day
/// ([`MAX_DURATION_S`]) at the default 2 ms step is 4.3·10⁷; a finer step shortens the longest
/// run in proportion.
pub const MAX_PHYSICS_STEPS: f64 = 5e7;
/// Longest logging period [physics steps] (0 logs every step, as 1 does).
pub const MAX_LOG_EVERY_STEPS: usize = 1_000_000;
/// Shortest pull or push of the advance sequence [s]: a 0.6 m step in 0.1 s would take
/// 6 m/s, about ten times the fastest the shipped ram's valve moves it even unloaded.
pub const MIN_MOVE_DURATION_S: f64 = 0.1;
/// Most supports pulled at once.
pub const MAX_GROUP_SIZE: usize = 10;
/// Most shearer passes of one run.
pub const MAX_CYCLES: usize = 20;
/// Most correction moves after one pull or push.
pub const MAX_CORRECTIONS: usize = 10;

/// The file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct FaceFile {
    name: Option<String>,
    #[serde(default)]
    description: String,
    #[serde(default = "one_u64")]
    seed: u64,
    supports: usize,
    #[serde(default = "default_physics_dt")]
    physics_dt_s: f64,
    #[serde(default = "default_substep")]
    hydraulic_substep_s: f64,
    #[serde(default = "default_settle")]
    settle_s: f64,
    #[serde(default = "default_max_duration")]
    max_duration_s: f64,
    #[serde(default = "default_log_every")]
    log_every_steps: usize,
    #[serde(default)]
    urdf: UrdfSection,
    #[serde(default)]
    floor: FloorSection,
    #[serde(default)]
    roof: RoofSection,
    #[serde(default)]
    legs: LegsSection,
    #[serde(default)]
    ram: PlantSection,
    #[serde(default)]
    sensor: SensorSection,
    controller: ControllerSection,
    #[serde(default)]
    advance: AdvanceSection,
    #[serde(default)]
    disturbance: DisturbanceSection,
    #[serde(default)]
    alignment: AlignmentSection,
}

/// `[alignment]`: face alignment closed on a survey of the absolute base and pan positions
/// (see [`AlignmentConfig`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct AlignmentSection {
    enabled: bool,
    tolerance_m: f64,
    max_corrections: usize,
    correction_gain: f64,
    approach_short_m: f64,
    correction_min_duration_s: f64,
    survey_noise_m: f64,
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
struct DisturbanceSection {
    ram_amplitude_n: f64,
    ram_amplitude_spread: f64,
    frequency_hz: f64,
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

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct UrdfSection {
    #[serde(default = "default_support_urdf")]
    support: PathBuf,
    #[serde(default = "default_pan_urdf")]
    pan: PathBuf,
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

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct FloorSection {
    #[serde(default = "default_mu")]
    friction_mean: f64,
    #[serde(default)]
    friction_spread: f64,
    #[serde(default = "default_distribution")]
    distribution: String,
    #[serde(default = "default_mu")]
    pan_friction: f64,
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
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RoofSection {
    #[serde(default = "default_roof_height")]
    height_m: f64,
    #[serde(default = "default_roof_friction")]
    friction: f64,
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
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct LegsSection {
    #[serde(default = "default_set_pressure")]
    set_pressure_pa: f64,
    #[serde(default = "default_set_command")]
    set_command_v: f64,
    #[serde(default = "default_lower_command")]
    lower_command_v: f64,
    #[serde(default = "default_lower_distance")]
    lower_distance_m: f64,
    #[serde(default = "default_leg_gain")]
    valve_gain_m3_per_s_v_sqrt_pa: f64,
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
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct AdvanceSection {
    #[serde(default = "default_step")]
    step_m: f64,
    #[serde(default)]
    ram_reserve_m: Option<f64>,
    #[serde(default = "default_pull_duration")]
    pull_duration_s: f64,
    #[serde(default = "default_push_duration")]
    push_duration_s: f64,
    #[serde(default = "default_profile")]
    profile: String,
    #[serde(default = "default_group")]
    group_size: usize,
    #[serde(default = "default_shearer_speed")]
    shearer_speed_m_s: f64,
    #[serde(default = "default_trail")]
    trail_supports: usize,
    #[serde(default = "default_snake")]
    snake_supports: usize,
    #[serde(default = "one_usize")]
    cycles: usize,
    #[serde(default)]
    first_support: usize,
    last_support: Option<usize>,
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
/// The ram's reserve with face alignment on (without it a pull ends on the end stop).
const ALIGNED_RAM_RESERVE_M: f64 = 0.06;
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
        }
    }
}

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
    /// Roof height above the floor [m].
    pub roof_height_m: f64,
    /// Canopy–roof friction.
    pub roof_friction: f64,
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

    /// Parse and validate TOML text.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        let raw: FaceFile = parse_toml(text, path)?;
        let c = Checker { path };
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
        let f = &raw.floor;
        let friction_distribution = match f.distribution.as_str() {
            "uniform" => FrictionDistribution::Uniform,
            "normal" => FrictionDistribution::Normal,
            other => {
                return Err(c.fail(
                    "floor.distribution",
                    format!("must be \"uniform\" or \"normal\" (got \"{other}\")"),
                ))
            }
        };
        let friction_mean = c.within("floor.friction_mean", f.friction_mean, 0.0, 1.5)?;
        let friction_spread = c.non_negative("floor.friction_spread", f.friction_spread)?;
        if friction_distribution == FrictionDistribution::Uniform
            && friction_spread >= friction_mean
        {
            return Err(c.fail(
                "floor.friction_spread",
                "must be below floor.friction_mean for a uniform draw",
            ));
        }
        let l = &raw.legs;
        let legs = LegConfig {
            params: leg_params(c.positive(
                "legs.valve_gain_m3_per_s_v_sqrt_pa",
                l.valve_gain_m3_per_s_v_sqrt_pa,
            )?),
            set_pressure_pa: c.within("legs.set_pressure_pa", l.set_pressure_pa, 0.0, 31.5e6)?,
            set_command_v: c.within("legs.set_command_v", l.set_command_v, 0.0, 10.0)?,
            lower_command_v: -c.within("legs.lower_command_v", -l.lower_command_v, 0.0, 10.0)?,
            lower_distance_m: c.within("legs.lower_distance_m", l.lower_distance_m, 0.0, 0.5)?,
        };
        let a = &raw.advance;
        let last_support = a.last_support.unwrap_or(raw.supports - 1);
        if last_support >= raw.supports || a.first_support > last_support {
            return Err(c.fail(
                "advance.last_support",
                format!(
                    "must satisfy first_support ≤ last_support < supports ({})",
                    raw.supports
                ),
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
        // The snake's steepest slope 1.875·step/L must fit the chain's yaw freedom.
        let slope = 1.875 * step_m / (a.snake_supports.max(1) as f64 * super::world::PITCH_M);
        if slope > f64::from(super::world::PAN_YAW_LIMIT_RAD).tan() {
            return Err(c.fail(
                "advance.snake_supports",
                format!(
                    "is too short: the snake's slope {:.1}° exceeds the conveyor's ±3° (use ≥ {})",
                    slope.atan().to_degrees(),
                    (1.875 * step_m
                        / (f64::from(super::world::PAN_YAW_LIMIT_RAD).tan()
                            * super::world::PITCH_M))
                        .ceil()
                ),
            ));
        }
        let advance = AdvanceConfig {
            step_m,
            ram_reserve_m: match a.ram_reserve_m {
                Some(r) => c.non_negative("advance.ram_reserve_m", r)?,
                None if raw.alignment.enabled => ALIGNED_RAM_RESERVE_M,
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
        };
        // The rams as a standalone scenario: same validation and controller construction.
        let ram_plant = plant_params(&c, &raw.ram, "ram")?;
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
            duration_s: max_duration_s,
            control_period_s: physics_dt_s,
            plant_substep_s: hydraulic_substep_s,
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
            },
            load: Vec::new(),
            controller: raw.controller.clone(),
        };
        let rams = Scenario::validate(rams_file, path)?;
        let d = &raw.disturbance;
        let disturbance = RamDisturbance {
            amplitude_n: c.non_negative("disturbance.ram_amplitude_n", d.ram_amplitude_n)?,
            amplitude_spread: {
                let s =
                    c.non_negative("disturbance.ram_amplitude_spread", d.ram_amplitude_spread)?;
                if s > 1.0 {
                    return Err(c.fail(
                        "disturbance.ram_amplitude_spread",
                        format!("must be 0 to 1 (got {s})"),
                    ));
                }
                s
            },
            frequency_hz: c.non_negative("disturbance.frequency_hz", d.frequency_hz)?,
        };
        let a = &raw.alignment;
        let alignment = AlignmentConfig {
            enabled: a.enabled,
            tolerance_m: c.within("alignment.tolerance_m", a.tolerance_m, 1e-6, 0.05)?,
            max_corrections: c.count(
                "alignment.max_corrections",
                a.max_corrections,
                0,
                MAX_CORRECTIONS,
            )?,
            correction_gain: c.within("alignment.correction_gain", a.correction_gain, 0.0, 1.0)?,
            approach_short_m: c.within(
                "alignment.approach_short_m",
                a.approach_short_m,
                0.0,
                0.1,
            )?,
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
        };
        Ok(Self {
            name: name_or_stem(raw.name.as_deref(), path, "face"),
            description: raw.description,
            seed: raw.seed,
            supports: raw.supports,
            physics_dt_s,
            hydraulic_substep_s,
            settle_s,
            max_duration_s,
            log_every_steps: log_every_steps.max(1),
            support_urdf: resolve(&raw.urdf.support),
            pan_urdf: resolve(&raw.urdf.pan),
            friction_mean,
            friction_spread,
            friction_distribution,
            pan_friction: c.within("floor.pan_friction", f.pan_friction, 0.0, 1.5)?,
            roof_height_m: c.within("roof.height_m", raw.roof.height_m, 0.8, 1.8)?,
            roof_friction: c.within("roof.friction", raw.roof.friction, 0.0, 1.5)?,
            legs,
            advance,
            disturbance,
            alignment,
            rams,
            source: path.to_path_buf(),
        })
    }
}

/// A relative path as given if it exists from here, else from the crate root.
fn resolve(p: &Path) -> PathBuf {
    if p.is_absolute() {
        return p.to_path_buf();
    }
    crate::assets::locate(p).unwrap_or_else(|| p.to_path_buf())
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

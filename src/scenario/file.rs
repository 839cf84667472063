//! The scenario file as written on disk (TOML). Every table rejects unknown keys; omitted keys
//! take the defaults documented in `assets/scenarios/README.md`. [`super::Scenario`] is the
//! validated form.

use serde::Deserialize;

/// Top level of a scenario file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Scenario name (defaults to the file stem).
    pub name: Option<String>,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Seed of every random draw (sensor noise).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Simulated time [s], up to [`super::MAX_DURATION_S`].
    pub duration_s: f64,
    /// Control sample period [s], [`super::MIN_CONTROL_PERIOD_S`] to
    /// [`super::MAX_CONTROL_PERIOD_S`].
    #[serde(default = "default_control_period")]
    pub control_period_s: f64,
    /// Plant integration sub-step [s], [`super::MIN_SUBSTEP_S`] to [`super::MAX_SUBSTEP_S`]
    /// and at most [`super::MAX_SUBSTEPS_PER_PERIOD`] per control period.
    #[serde(default = "default_substep")]
    pub plant_substep_s: f64,
    /// Computation delay: a command computed at sample k acts from sample k + d.
    #[serde(default)]
    pub computation_delay_samples: usize,
    /// Number of cylinders.
    #[serde(default = "default_cylinders")]
    pub cylinders: usize,
    /// Plant parameters.
    #[serde(default)]
    pub plant: PlantSection,
    /// Position sensor.
    #[serde(default)]
    pub sensor: SensorSection,
    /// Desired trajectory.
    pub reference: ReferenceSection,
    /// Loads, one table per cylinder (or one for all).
    #[serde(default)]
    pub load: Vec<LoadSection>,
    /// Controller.
    pub controller: ControllerSection,
    /// The realistic rig's imperfections (all off when omitted).
    #[serde(default)]
    pub imperfections: ImperfectionsSection,
}

/// `[imperfections]`: the realistic rig's valve, seal friction and supply (see
/// [`crate::hydraulics::imperfections`]); every key off by default.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImperfectionsSection {
    /// Valve dead band half-width d [V].
    #[serde(default)]
    pub dead_band_v: f64,
    /// Valve hysteresis width H [V].
    #[serde(default)]
    pub hysteresis_v: f64,
    /// Retraction over extension flow gain r [-].
    #[serde(default = "one")]
    pub retraction_gain_ratio: f64,
    /// "tanh" (the loads' friction only) or "stribeck" (plus the seals' Stribeck friction).
    #[serde(default = "default_friction_model")]
    pub friction: String,
    /// Stribeck: preload Coulomb friction F_0 [N].
    #[serde(default)]
    pub seal_preload_n: f64,
    /// Stribeck: Coulomb friction per pressure f [N/Pa], F_C = F_0 + f·(P1 + P2).
    #[serde(default)]
    pub seal_pressure_coefficient_n_per_pa: f64,
    /// Stribeck: breakaway over Coulomb friction [-].
    #[serde(default = "one")]
    pub breakaway_ratio: f64,
    /// Stribeck: breakaway velocity v_brk [m/s].
    #[serde(default = "default_breakaway_velocity")]
    pub breakaway_velocity_m_s: f64,
    /// Supply ripple amplitude A [Pa].
    #[serde(default)]
    pub supply_ripple_amplitude_pa: f64,
    /// Supply ripple frequency f [Hz].
    #[serde(default)]
    pub supply_ripple_frequency_hz: f64,
    /// Supply ripple phase φ [rad].
    #[serde(default)]
    pub supply_ripple_phase_rad: f64,
}

fn default_friction_model() -> String {
    "tanh".into()
}
fn default_breakaway_velocity() -> f64 {
    0.01
}

impl Default for ImperfectionsSection {
    fn default() -> Self {
        Self {
            dead_band_v: 0.0,
            hysteresis_v: 0.0,
            retraction_gain_ratio: 1.0,
            friction: default_friction_model(),
            seal_preload_n: 0.0,
            seal_pressure_coefficient_n_per_pa: 0.0,
            breakaway_ratio: 1.0,
            breakaway_velocity_m_s: default_breakaway_velocity(),
            supply_ripple_amplitude_pa: 0.0,
            supply_ripple_frequency_hz: 0.0,
            supply_ripple_phase_rad: 0.0,
        }
    }
}

fn default_seed() -> u64 {
    1
}
fn default_control_period() -> f64 {
    1e-3
}
fn default_substep() -> f64 {
    1e-4
}
fn default_cylinders() -> usize {
    1
}

/// `[plant]`: a named preset plus overrides of any of its parameters.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSection {
    /// "simulation" (Section 4) or "rig" (Table 1).
    pub preset: Option<String>,
    /// A1 [m²].
    pub piston_area_m2: Option<f64>,
    /// A2 [m²].
    pub annulus_area_m2: Option<f64>,
    /// m [kg].
    pub mass_kg: Option<f64>,
    /// b [N·s/m].
    pub viscous_damping_n_s_per_m: Option<f64>,
    /// P_s [Pa].
    pub supply_pressure_pa: Option<f64>,
    /// P_r [Pa].
    pub return_pressure_pa: Option<f64>,
    /// β_e [Pa].
    pub bulk_modulus_pa: Option<f64>,
    /// V01 [m³].
    pub dead_volume_cap_m3: Option<f64>,
    /// V02 [m³].
    pub dead_volume_rod_m3: Option<f64>,
    /// C_t [m³/(s·Pa)].
    pub leakage_m3_per_s_pa: Option<f64>,
    /// k_t [m³/(s·V·√Pa)].
    pub valve_gain_m3_per_s_v_sqrt_pa: Option<f64>,
    /// Valve saturation [V].
    pub command_limit_v: Option<f64>,
    /// Valve lag τ [s].
    pub valve_time_constant_s: Option<f64>,
    /// Laminar transition Δp [Pa].
    pub laminar_pressure_pa: Option<f64>,
    /// y_min [m].
    pub stroke_min_m: Option<f64>,
    /// y_max [m].
    pub stroke_max_m: Option<f64>,
    /// End-stop stiffness [N/m].
    pub end_stop_stiffness_n_per_m: Option<f64>,
    /// End-stop damping [N·s/m].
    pub end_stop_damping_n_s_per_m: Option<f64>,
}

/// `[sensor]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSection {
    /// "none", "uniform" (±amplitude) or "gaussian" (σ = amplitude).
    #[serde(default = "default_noise")]
    pub noise: String,
    /// Noise amplitude [m].
    #[serde(default)]
    pub noise_amplitude_m: f64,
    /// Quantisation step [m] (0 = none).
    #[serde(default)]
    pub quantisation_m: f64,
}

fn default_noise() -> String {
    "none".into()
}

impl Default for SensorSection {
    fn default() -> Self {
        Self {
            noise: default_noise(),
            noise_amplitude_m: 0.0,
            quantisation_m: 0.0,
        }
    }
}

/// `[reference]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSection {
    /// "quintic" or "s-curve".
    #[serde(default = "default_profile")]
    pub profile: String,
    /// Start position [m].
    #[serde(default)]
    pub initial_m: f64,
    /// Signed travel [m].
    pub stroke_m: f64,
    /// Start time [s].
    #[serde(default)]
    pub start_s: f64,
    /// Duration of the move [s].
    pub duration_s: f64,
    /// S-curve: fraction of the duration spent accelerating.
    #[serde(default = "default_accel_fraction")]
    pub accel_fraction: f64,
    /// S-curve: fraction of each acceleration phase with non-zero jerk.
    #[serde(default = "default_jerk_fraction")]
    pub jerk_fraction: f64,
    /// Excitation: the staircase's levels as fractions of `stroke_m` about `initial_m`.
    #[serde(default)]
    pub step_levels: Vec<f64>,
    /// Excitation: time from one step to the next [s].
    #[serde(default = "default_step_period")]
    pub step_period_s: f64,
    /// Excitation: duration of each step's move [s].
    #[serde(default = "default_step_move")]
    pub step_move_s: f64,
    /// Excitation: amplitude of each multisine tone [m].
    #[serde(default)]
    pub tone_amplitude_m: f64,
    /// Excitation: the multisine's frequencies [Hz].
    #[serde(default)]
    pub tone_frequencies_hz: Vec<f64>,
    /// Excitation: the multisine envelope's ramp [s].
    #[serde(default = "default_ramp")]
    pub ramp_s: f64,
}

impl Default for ReferenceSection {
    /// A quintic move of 0 m over 1 s, the excitation keys at their defaults.
    fn default() -> Self {
        Self {
            profile: default_profile(),
            initial_m: 0.0,
            stroke_m: 0.0,
            start_s: 0.0,
            duration_s: 1.0,
            accel_fraction: default_accel_fraction(),
            jerk_fraction: default_jerk_fraction(),
            step_levels: Vec::new(),
            step_period_s: default_step_period(),
            step_move_s: default_step_move(),
            tone_amplitude_m: 0.0,
            tone_frequencies_hz: Vec::new(),
            ramp_s: default_ramp(),
        }
    }
}

fn default_step_period() -> f64 {
    2.0
}
fn default_step_move() -> f64 {
    0.8
}
fn default_ramp() -> f64 {
    0.5
}

fn default_profile() -> String {
    "quintic".into()
}
fn default_accel_fraction() -> f64 {
    0.3
}
fn default_jerk_fraction() -> f64 {
    0.25
}

/// `[[load]]`: F = −F_c·tanh(ẏ/v_s) + A·sin(ωt + φ) on the rod.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadSection {
    /// F_c [N].
    #[serde(default)]
    pub friction_n: f64,
    /// v_s [m/s].
    #[serde(default = "default_friction_velocity")]
    pub friction_velocity_m_s: f64,
    /// A [N].
    #[serde(default)]
    pub disturbance_amplitude_n: f64,
    /// ω [rad/s].
    #[serde(default)]
    pub disturbance_frequency_rad_s: f64,
    /// φ [rad].
    #[serde(default)]
    pub disturbance_phase_rad: f64,
}

fn default_friction_velocity() -> f64 {
    0.02
}

/// `[controller]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// "pi", "roc" or "ideal".
    pub kind: String,
    /// Output limit [V].
    #[serde(default = "default_command_limit")]
    pub command_limit_v: f64,
    /// Cross-coupling.
    #[serde(default)]
    pub sync: SyncSection,
    /// PI gains.
    #[serde(default)]
    pub pi: PiSection,
    /// ROC settings.
    #[serde(default)]
    pub roc: RocSection,
    /// The ideal reference's gains.
    #[serde(default)]
    pub ideal: IdealSection,
}

/// `[controller.ideal]`: the gains of the ideal reference ([`crate::control::ideal`]), which
/// takes everything else from `[controller.roc]`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdealSection {
    /// k_1 [1/s].
    #[serde(default = "default_ideal_gain")]
    pub k1_per_s: f64,
    /// k_2 [1/s].
    #[serde(default = "default_ideal_gain")]
    pub k2_per_s: f64,
    /// k_3 [1/s].
    #[serde(default = "default_ideal_gain")]
    pub k3_per_s: f64,
    /// Feed the measured load's force rate forward (off: it rings on the twin's contacts).
    #[serde(default)]
    pub disturbance_feedforward: bool,
    /// Time constant of the filter on the measured disturbance [s].
    #[serde(default = "default_ideal_filter")]
    pub disturbance_filter_s: f64,
}

fn default_ideal_filter() -> f64 {
    0.03
}

fn default_ideal_gain() -> f64 {
    60.0
}

impl Default for IdealSection {
    fn default() -> Self {
        Self {
            k1_per_s: default_ideal_gain(),
            k2_per_s: default_ideal_gain(),
            k3_per_s: default_ideal_gain(),
            disturbance_feedforward: false,
            disturbance_filter_s: default_ideal_filter(),
        }
    }
}

fn default_command_limit() -> f64 {
    10.0
}

/// `[controller.sync]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SyncSection {
    /// Switch.
    #[serde(default)]
    pub enabled: bool,
    /// k_sync.
    #[serde(default)]
    pub gain: f64,
}

/// `[controller.pi]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PiSection {
    /// k_p [V/m].
    #[serde(default = "default_kp")]
    pub kp_v_per_m: f64,
    /// k_i [V/(m·s)].
    #[serde(default = "default_ki")]
    pub ki_v_per_m_s: f64,
}

fn default_kp() -> f64 {
    300.0
}
fn default_ki() -> f64 {
    10.0
}

impl Default for PiSection {
    fn default() -> Self {
        Self {
            kp_v_per_m: default_kp(),
            ki_v_per_m_s: default_ki(),
        }
    }
}

/// `[controller.roc]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RocSection {
    /// k_1 [1/s].
    #[serde(default = "default_k1")]
    pub k1_per_s: f64,
    /// k_2 [1/s].
    #[serde(default = "default_k23")]
    pub k2_per_s: f64,
    /// k_3 [1/s].
    #[serde(default = "default_k23")]
    pub k3_per_s: f64,
    /// ε_N [m/s³].
    #[serde(default)]
    pub robust_gain_m_s3: f64,
    /// φ [m/s²].
    #[serde(default = "default_boundary")]
    pub robust_boundary_m_s2: f64,
    /// Gain scale applied to k_1, k_2, k_3 (1 = as written).
    #[serde(default = "one")]
    pub gain_scale: f64,
    /// Predict over the known loop latency (computation delay + valve lag).
    #[serde(default)]
    pub delay_compensation: bool,
    /// The controller's belief of the valve gain relative to the plant's (1 = exact).
    #[serde(default = "one")]
    pub model_valve_gain_scale: f64,
    /// The valve lag the controller assumes [s] (defaults to the plant's).
    pub model_valve_time_constant_s: Option<f64>,
    /// The Coulomb load the controller's model assumes [N] (0 = none).
    #[serde(default)]
    pub model_coulomb_load_n: f64,
    /// Pressure feedback (beyond the paper): act on the measured chamber pressures where the
    /// backend reads them.
    #[serde(default)]
    pub pressure_feedback: bool,
    /// The pressure feedback's observer bandwidth [rad/s].
    #[serde(default = "default_pressure_observer")]
    pub pressure_observer_rad_s: f64,
    /// The model-based state observer in place of the differentiator (beyond the paper).
    #[serde(default)]
    pub model_observer: bool,
    /// The model-based observer's bandwidth [rad/s].
    #[serde(default = "default_model_observer")]
    pub model_observer_rad_s: f64,
    /// Integral action on e_1 [1/s²] (0: none, the paper's law).
    #[serde(default)]
    pub integral_gain_per_s2: f64,
    /// Differentiator.
    #[serde(default)]
    pub hod: HodSection,
    /// Compensator.
    #[serde(default)]
    pub nnc: NncSection,
}

fn default_k1() -> f64 {
    100.0
}
fn default_k23() -> f64 {
    60.0
}
fn default_pressure_observer() -> f64 {
    60.0
}
fn default_model_observer() -> f64 {
    100.0
}
fn default_boundary() -> f64 {
    0.01
}
fn one() -> f64 {
    1.0
}

impl Default for RocSection {
    fn default() -> Self {
        Self {
            k1_per_s: default_k1(),
            k2_per_s: default_k23(),
            k3_per_s: default_k23(),
            robust_gain_m_s3: 0.0,
            robust_boundary_m_s2: default_boundary(),
            gain_scale: 1.0,
            delay_compensation: false,
            model_valve_gain_scale: 1.0,
            model_valve_time_constant_s: None,
            model_coulomb_load_n: 0.0,
            pressure_feedback: false,
            pressure_observer_rad_s: default_pressure_observer(),
            model_observer: false,
            model_observer_rad_s: default_model_observer(),
            integral_gain_per_s2: 0.0,
            hod: HodSection::default(),
            nnc: NncSection::default(),
        }
    }
}

/// `[controller.roc.hod]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HodSection {
    /// Order n.
    #[serde(default = "default_order")]
    pub order: usize,
    /// λ_1 … λ_{n+1}.
    #[serde(default = "default_lambdas")]
    pub lambdas: Vec<f64>,
    /// L [m/s^(n+1)].
    #[serde(default = "default_lipschitz")]
    pub lipschitz: f64,
    /// Internal steps per sample.
    #[serde(default = "default_substeps")]
    pub substeps: usize,
    /// "euler" or "homogeneous".
    #[serde(default = "default_discretisation")]
    pub discretisation: String,
}

fn default_order() -> usize {
    3
}
fn default_lambdas() -> Vec<f64> {
    vec![8.0, 5.0, 2.0, 1.0]
}
fn default_lipschitz() -> f64 {
    50.0
}
fn default_substeps() -> usize {
    1
}
fn default_discretisation() -> String {
    "homogeneous".into()
}

impl Default for HodSection {
    fn default() -> Self {
        Self {
            order: default_order(),
            lambdas: default_lambdas(),
            lipschitz: default_lipschitz(),
            substeps: default_substeps(),
            discretisation: default_discretisation(),
        }
    }
}

/// `[controller.roc.nnc]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NncSection {
    /// Switch.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Input signals: "position", "velocity", "acceleration", "position_error",
    /// "velocity_error", "reference_velocity".
    #[serde(default = "default_inputs")]
    pub inputs: Vec<String>,
    /// Scale of each input (λ_d = signal/scale), in the signal's unit.
    #[serde(default = "default_scales")]
    pub input_scales: Vec<f64>,
    /// Centres per axis.
    #[serde(default = "default_centres")]
    pub centres_per_axis: usize,
    /// Lowest centre.
    #[serde(default = "minus_one")]
    pub centre_min: f64,
    /// Highest centre.
    #[serde(default = "one")]
    pub centre_max: f64,
    /// Width b.
    #[serde(default = "default_width")]
    pub width: f64,
    /// γ.
    #[serde(default = "default_gamma")]
    pub adaptation_gain: f64,
    /// σ [1/s].
    #[serde(default = "default_leakage")]
    pub leakage_per_s: f64,
    /// W_max [m/s³].
    #[serde(default = "default_weight_limit")]
    pub weight_limit: f64,
}

fn yes() -> bool {
    true
}
fn default_inputs() -> Vec<String> {
    vec!["velocity".into(), "acceleration".into()]
}
fn default_scales() -> Vec<f64> {
    vec![0.15, 0.1]
}
fn default_centres() -> usize {
    5
}
fn minus_one() -> f64 {
    -1.0
}
fn default_width() -> f64 {
    0.5
}
fn default_gamma() -> f64 {
    500.0
}
fn default_leakage() -> f64 {
    0.01
}
fn default_weight_limit() -> f64 {
    1000.0
}

impl Default for NncSection {
    fn default() -> Self {
        Self {
            enabled: true,
            inputs: default_inputs(),
            input_scales: default_scales(),
            centres_per_axis: default_centres(),
            centre_min: -1.0,
            centre_max: 1.0,
            width: default_width(),
            adaptation_gain: default_gamma(),
            leakage_per_s: default_leakage(),
            weight_limit: default_weight_limit(),
        }
    }
}

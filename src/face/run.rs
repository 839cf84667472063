//! The face run loop. Each physics step:
//! **sequence** (phase transitions from the measured strokes and pressures, with the face
//! alignment's survey and correction moves when it is on; which supports are simulated) →
//! **measure** (ram strokes through the seeded sensor) → **control** (PI or
//! ROC on each moving ram; open-loop leg valves) → **actuate** (every cylinder's chambers over
//! the step at the hydraulic sub-step; equal and opposite forces along its joint) →
//! **integrate** (one rapier step) → **record** (every `log_every_steps`, to the observer).
//!
//! Supports far from any activity are frozen in place (see [`FaceWorld::set_frozen`]): those
//! in the active group, the next group and their neighbours are fully simulated; a support
//! whose pan is being pushed has its rod, push bar and pan simulated with its set frame fixed.

use super::config::FaceScenario;
use super::cycle::{ram_move, snake_reference, Phase, Sequencer, SupportCycle};
use super::straightness::{lsq_offsets_m, straightness, Straightness};
use super::world::{build, FaceWorld, StrokeState, PITCH_M};
use crate::control::{ControlInput, Controller, TrackingEstimate};
use crate::hydraulics::CylinderForceElement;
use crate::reference::ReferenceSample;
use crate::sim::noise::PositionSensor;
use crate::twin::TwinError;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use rapier3d::prelude::*;
use serde::Serialize;

/// Leg stroke offset: the leg cylinder's y = q_leg + this (q_leg ∈ [−0.7, 0.3] m).
const LEG_STROKE_OFFSET_M: f64 = 0.7;
/// Time a ram is held after its reference ends before the next phase [s].
const MOVE_SETTLE_S: f64 = 0.5;
/// A lowering or setting that takes longer than this is abandoned with an event [s].
const LEG_TIMEOUT_S: f64 = 5.0;

/// Points (y along the face, x towards the coal) [m].
pub type Line = Vec<(f64, f64)>;

/// How much of a support the solver simulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Frozen,
    PushOnly,
    Full,
}

/// Tracking of one ram move.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct MoveMetrics {
    /// Support index.
    pub support: usize,
    /// Max |e| [mm].
    pub max_abs_error_mm: f64,
    /// Mean |e| [mm].
    pub mean_abs_error_mm: f64,
    /// RMS e [mm].
    pub rms_error_mm: f64,
    /// Base travel during the pull [mm].
    pub base_travel_mm: f64,
    /// Alignment correction moves after the pull.
    pub corrections: usize,
}

/// Metrics of one cycle (one pass of the shearer).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CycleMetrics {
    /// Cycle number from 1.
    pub cycle: usize,
    /// When it ended [s].
    pub end_s: f64,
    /// Pull tracking of every support that advanced.
    pub pulls: Vec<MoveMetrics>,
    /// Max |e_i − e_j| between adjacent supports of a group during their pull [mm].
    pub sync_max_abs_mm: f64,
    /// Mean |e_i − e_j| [mm].
    pub sync_mean_abs_mm: f64,
    /// Conveyor line (pan centres).
    pub conveyor: Straightness,
    /// Support line (base centres).
    pub supports: Straightness,
    /// Each base's offset from the least-squares support line [mm].
    pub support_offsets_mm: Vec<f64>,
    /// Each pan's offset from the least-squares conveyor line [mm].
    pub pan_offsets_mm: Vec<f64>,
}

/// Everything `metrics.json` holds for a face run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaceMetrics {
    /// Scenario name.
    pub scenario: String,
    /// "pi" or "roc".
    pub controller: String,
    /// Supports.
    pub supports: usize,
    /// Every position finite and every cycle finished.
    pub stable: bool,
    /// Simulated time [s].
    pub sim_seconds: f64,
    /// Physics steps.
    pub steps: u64,
    /// Per cycle.
    pub cycles: Vec<CycleMetrics>,
    /// Mean base travel of the supports that advanced [mm].
    pub mean_base_travel_mm: f64,
    /// Events (phase timeouts, etc.).
    pub events: Vec<String>,
}

/// One support as the observer sees it.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SupportSample {
    /// Phase.
    pub phase: Phase,
    /// Ram stroke [m].
    pub ram_stroke_m: f64,
    /// Ram cap-side pressure [Pa].
    pub ram_cap_pa: f64,
    /// Ram rod-side pressure [Pa].
    pub ram_rod_pa: f64,
    /// Ram valve command [V].
    pub ram_command_v: f64,
    /// Ram tracking error [m] (0 when idle).
    pub ram_error_m: f64,
    /// Mean leg cap pressure [Pa].
    pub leg_cap_pa: f64,
    /// Base centre x (towards the coal) [m].
    pub base_x_m: f64,
    /// Pan centre x [m].
    pub pan_x_m: f64,
}

/// The running face.
pub struct FaceSim {
    /// Scenario.
    pub cfg: FaceScenario,
    /// Rapier world and handles.
    pub face: FaceWorld,
    /// Per-support cycle state.
    pub cycles: Vec<SupportCycle>,
    /// Sequencer.
    pub sequencer: Sequencer,
    rams: Vec<CylinderForceElement>,
    legs: Vec<[CylinderForceElement; 2]>,
    controllers: Vec<Box<dyn Controller>>,
    sensors: Vec<PositionSensor>,
    ram_command_v: Vec<f64>,
    ram_error_m: Vec<f64>,
    tracking: Vec<TrackingEstimate>,
    /// Last step's estimates, the neighbours' input to this step's sync term.
    previous_tracking: Vec<TrackingEstimate>,
    modes: Vec<Mode>,
    /// Base friction coefficient of each support.
    pub friction: Vec<f64>,
    step: u64,
    pull_stats: Vec<PullAccumulator>,
    cycle_metrics: Vec<CycleMetrics>,
    sync: (f64, f64, u64),
    events: Vec<String>,
    done: bool,
    gripped: Vec<bool>,
    slipping: Vec<bool>,
    controller_kinds: Vec<crate::scenario::ControllerKind>,
    /// Per support (A_i [N], φ_i [rad]) of the ram disturbance.
    disturbance: Vec<(f64, f64)>,
    /// Rams driven from outside (a backend): the valve command [V] instead of the controller's.
    external_v: Vec<Option<f64>>,
    external_lowered: Vec<bool>,
    /// (base x, pan x) of every support as the face was built: the alignment's line [m].
    alignment_home: Vec<(f64, f64)>,
    /// The alignment survey's noise.
    survey_rng: StdRng,
}

#[derive(Debug, Clone, Copy, Default)]
struct PullAccumulator {
    max: f64,
    sum_abs: f64,
    sum_sq: f64,
    n: u64,
    base_x0: f64,
    travel: f64,
    finished: bool,
    corrections: usize,
}

/// Draw the floor friction under each base.
pub fn draw_friction(cfg: &FaceScenario) -> Vec<f64> {
    let mut rng = StdRng::seed_from_u64(cfg.seed ^ 0xF1C7_10A5);
    let normal = Normal::new(0.0, cfg.friction_spread.max(1e-12)).ok();
    (0..cfg.supports)
        .map(|_| match cfg.friction_distribution {
            super::config::FrictionDistribution::Uniform => {
                if cfg.friction_spread > 0.0 {
                    cfg.friction_mean + rng.random_range(-cfg.friction_spread..=cfg.friction_spread)
                } else {
                    cfg.friction_mean
                }
            }
            super::config::FrictionDistribution::Normal => {
                (cfg.friction_mean + normal.map_or(0.0, |n| n.sample(&mut rng))).clamp(0.05, 1.5)
            }
        })
        .collect()
}

/// Draw each support's ram disturbance amplitude A_i [N] and phase φ_i [rad].
pub fn draw_disturbance(cfg: &FaceScenario) -> Vec<(f64, f64)> {
    let d = cfg.disturbance;
    let mut rng = StdRng::seed_from_u64(cfg.seed ^ 0xD157_0A3B);
    (0..cfg.supports)
        .map(|_| {
            let spread = d.amplitude_spread * rng.random_range(-1.0..=1.0);
            let phase = rng.random_range(0.0..std::f64::consts::TAU);
            (d.amplitude_n * (1.0 + spread), phase)
        })
        .collect()
}

/// What the face alignment wants of a support at the end of its pull or push.
enum Correction {
    /// Nothing: on its line, out of corrections, or alignment off.
    None,
    /// A neighbour is making its correction move.
    Wait,
    /// A correction move of `correction_gain` × the surveyed shortfall [m] (the base's or
    /// the pan's, > 0 when short of its line).
    Move(f64),
}

impl FaceSim {
    /// Build the face of `cfg`.
    pub fn new(cfg: FaceScenario) -> Result<Self, TwinError> {
        let friction = draw_friction(&cfg);
        let mut face = build(&cfg, &friction)?;
        let n = cfg.supports;
        let leg_weight_n = 4_000.0 * 9.81 / 2.0;
        let legs = (0..n)
            .map(|_| {
                [
                    CylinderForceElement::new(cfg.legs.params, leg_weight_n),
                    CylinderForceElement::new(cfg.legs.params, leg_weight_n),
                ]
            })
            .collect();
        let rams = (0..n)
            .map(|_| CylinderForceElement::new(cfg.rams.plant, 0.0))
            .collect();
        let controllers = cfg.rams.build_controllers();
        let sensors = (0..n)
            .map(|i| PositionSensor::new(cfg.rams.sensor, cfg.seed, i))
            .collect();
        for i in 0..n {
            face.set_frozen(i, true);
        }
        let alignment_home = face
            .supports
            .iter()
            .map(|s| {
                let b = &face.world.bodies;
                (
                    f64::from(b[s.base].translation().x),
                    f64::from(b[s.pan].translation().x),
                )
            })
            .collect();
        let first_y = face.supports[cfg.advance.first_support].y_m;
        let sequencer = Sequencer::new(&cfg.advance, cfg.settle_s, first_y - 0.5 * PITCH_M);
        Ok(Self {
            cycles: vec![SupportCycle::new(); n],
            sequencer,
            rams,
            legs,
            controllers,
            sensors,
            ram_command_v: vec![0.0; n],
            ram_error_m: vec![0.0; n],
            tracking: vec![TrackingEstimate::default(); n],
            previous_tracking: vec![TrackingEstimate::default(); n],
            modes: vec![Mode::Frozen; n],
            friction,
            step: 0,
            pull_stats: vec![PullAccumulator::default(); n],
            cycle_metrics: Vec::new(),
            sync: (0.0, 0.0, 0),
            events: Vec::new(),
            done: false,
            gripped: vec![false; n],
            slipping: vec![false; n],
            controller_kinds: vec![cfg.rams.controller_kind; n],
            disturbance: draw_disturbance(&cfg),
            external_v: vec![None; n],
            external_lowered: vec![false; n],
            alignment_home,
            survey_rng: StdRng::seed_from_u64(cfg.seed ^ 0xA11C_0FACE),
            face,
            cfg,
        })
    }

    /// The controller driving support `i`'s ram.
    pub fn controller_kind(&self, i: usize) -> crate::scenario::ControllerKind {
        self.controller_kinds[i]
    }

    /// Switch support `i`'s ram to a new controller of `kind` (takes effect at its next move;
    /// a move in progress continues from the measured stroke).
    pub fn set_controller(&mut self, i: usize, kind: crate::scenario::ControllerKind) {
        if i >= self.cfg.supports {
            return;
        }
        let mut c = self.cfg.rams.build_controller(kind);
        let q = self.face.supports[i].ram.state(&self.face.world.bodies).q_m;
        c.reset(q);
        self.controllers[i] = c;
        self.controller_kinds[i] = kind;
        self.events.push(format!(
            "{:.3} s: support {i} switched to {}",
            self.time_s(),
            kind.as_str()
        ));
    }

    /// Start one more shearer pass once the cycles asked for have finished (the viewer's
    /// "start an advance" key); the time limit moves on by `max_duration_s`. Returns false
    /// while a cycle is still running or after 20 cycles.
    pub fn start_another_cycle(&mut self) -> bool {
        if !self.done || self.cfg.advance.cycles >= 20 {
            return false;
        }
        self.cfg.advance.cycles += 1;
        self.cfg.max_duration_s += self.time_s();
        self.done = false;
        let first_y = self.face.supports[self.cfg.advance.first_support].y_m;
        let done = self.sequencer.cycles_done;
        self.sequencer = Sequencer::new(&self.cfg.advance, self.time_s(), first_y - 0.5 * PITCH_M);
        self.sequencer.cycles_done = done;
        self.events.push(format!(
            "{:.3} s: cycle {} started",
            self.time_s(),
            done + 1
        ));
        true
    }

    /// Hand support `i`'s ram to an outside driver ([`crate::backend::TwinBackend`]): from now
    /// on its valve gets [`FaceSim::set_ram_command`]'s value instead of its controller's, and
    /// the support is always simulated. `lowered`: lower its legs once set and keep them down
    /// (base free on the floor, so the ram drags the support), else keep it set.
    pub fn drive_externally(&mut self, i: usize, lowered: bool) {
        if i < self.cfg.supports {
            self.external_v[i] = Some(0.0);
            self.external_lowered[i] = lowered;
        }
    }

    /// The valve command [V] of an externally driven ram.
    pub fn set_ram_command(&mut self, i: usize, command_v: f64) {
        if let Some(u) = self.external_v.get_mut(i).and_then(Option::as_mut) {
            *u = command_v;
        }
    }

    /// Whether every externally driven support has reached its state (set, or lowered).
    pub fn external_ready(&self) -> bool {
        self.external_v
            .iter()
            .zip(&self.cycles)
            .zip(&self.external_lowered)
            .filter(|((u, _), _)| u.is_some())
            .all(|((_, c), low)| {
                if *low {
                    c.phase == Phase::Pulling
                } else {
                    c.phase == Phase::Set
                }
            })
    }

    /// Ram `i`'s stroke [m] and its rate [m/s].
    pub fn ram_stroke(&self, i: usize) -> (f64, f64) {
        let r = self.face.supports[i].ram.state(&self.face.world.bodies);
        (r.q_m, r.v_m_s)
    }

    /// Ram `i`'s chamber pressures.
    pub fn ram_pressures(&self, i: usize) -> crate::hydraulics::ChamberPressures {
        self.rams[i].pressures
    }

    /// Simulated time [s].
    pub fn time_s(&self) -> f64 {
        self.step as f64 * self.cfg.physics_dt_s
    }

    /// Physics steps taken.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// True once every cycle has finished or the time limit is reached.
    pub fn finished(&self) -> bool {
        self.done || self.time_s() >= self.cfg.max_duration_s
    }

    /// Cycle metrics so far.
    pub fn cycle_metrics(&self) -> &[CycleMetrics] {
        &self.cycle_metrics
    }

    /// Events so far.
    pub fn events(&self) -> &[String] {
        &self.events
    }

    /// Number of supports fully simulated right now.
    pub fn simulated_supports(&self) -> usize {
        self.modes.iter().filter(|m| **m != Mode::Frozen).count()
    }

    /// The observer's view of support `i`.
    pub fn sample(&self, i: usize) -> SupportSample {
        let s = &self.face.supports[i];
        let b = &self.face.world.bodies;
        let ram = s.ram.state(b);
        SupportSample {
            phase: self.cycles[i].phase,
            ram_stroke_m: ram.q_m,
            ram_cap_pa: self.rams[i].pressures.cap_pa,
            ram_rod_pa: self.rams[i].pressures.rod_pa,
            ram_command_v: self.ram_command_v[i],
            ram_error_m: self.ram_error_m[i],
            leg_cap_pa: 0.5 * (self.legs[i][0].pressures.cap_pa + self.legs[i][1].pressures.cap_pa),
            base_x_m: f64::from(b[s.base].translation().x),
            pan_x_m: f64::from(b[s.pan].translation().x),
        }
    }

    /// (y, x) of every base and every pan centre.
    pub fn lines(&self) -> (Line, Line) {
        let b = &self.face.world.bodies;
        let bases = self
            .face
            .supports
            .iter()
            .map(|s| (s.y_m, f64::from(b[s.base].translation().x)))
            .collect();
        let pans = self
            .face
            .supports
            .iter()
            .map(|s| (s.y_m, f64::from(b[s.pan].translation().x)))
            .collect();
        (bases, pans)
    }

    fn desired_modes(&self) -> Vec<Mode> {
        let n = self.cfg.supports;
        let mut m = vec![Mode::Frozen; n];
        let seq = &self.sequencer;
        let mut window: Vec<usize> = Vec::new();
        for g in [seq.active_group, Some(seq.next_group)]
            .into_iter()
            .flatten()
        {
            if let Some(group) = seq.groups.get(g) {
                window.extend(group.iter().copied());
            }
        }
        for (i, c) in self.cycles.iter().enumerate() {
            if matches!(c.phase, Phase::Lowering | Phase::Pulling) || self.external_v[i].is_some() {
                window.push(i);
            }
        }
        for &i in &window {
            for j in i.saturating_sub(1)..=(i + 1).min(n - 1) {
                m[j] = Mode::Full;
            }
        }
        // A support still setting stays simulated until it is set, but does not keep its
        // neighbours in: every support starts in `Setting`, so a setting support holding its
        // neighbours would pull the whole face into the solver, one support per step.
        for (i, c) in self.cycles.iter().enumerate() {
            if c.phase == Phase::Setting && self.modes[i] != Mode::Frozen {
                m[i] = Mode::Full;
            }
        }
        for (i, c) in self.cycles.iter().enumerate() {
            if c.phase == Phase::Pushing && m[i] == Mode::Frozen {
                m[i] = Mode::PushOnly;
            }
        }
        m
    }

    fn apply_modes(&mut self, want: &[Mode]) {
        for (i, w) in want.iter().enumerate() {
            if self.modes[i] == *w {
                continue;
            }
            match w {
                Mode::Frozen => self.face.set_frozen(i, true),
                Mode::Full => self.face.set_frozen(i, false),
                Mode::PushOnly => {
                    self.face.set_frozen(i, true);
                    self.face.set_colliders_enabled(i, true);
                    let s = &self.face.supports[i];
                    let moving: Vec<RigidBodyHandle> = s
                        .all
                        .iter()
                        .zip(&s.names)
                        .filter(|(_, n)| {
                            n.starts_with("pan/") || *n == "ram_rod" || *n == "push_bar"
                        })
                        .map(|(h, _)| *h)
                        .collect();
                    for h in moving {
                        let b = &mut self.face.world.bodies[h];
                        b.set_body_type(RigidBodyType::Dynamic, true);
                        b.set_linvel(Vector::ZERO, true);
                        b.set_angvel(Vector::ZERO, true);
                    }
                }
            }
            // A support that comes back into the solver sets itself first.
            if self.modes[i] == Mode::Frozen
                && *w == Mode::Full
                && self.cycles[i].phase == Phase::Setting
            {
                self.cycles[i].since_s = self.time_s();
            }
            self.modes[i] = *w;
        }
    }

    /// Both legs of support `i` at the set pressure.
    fn legs_set(&self, i: usize) -> bool {
        let set = self.cfg.legs.set_pressure_pa * 0.999;
        self.legs[i].iter().all(|l| l.pressures.cap_pa >= set)
    }

    /// Both legs of support `i` down by the lowering distance since its lowering began.
    fn legs_down(&self, i: usize) -> bool {
        let down = self.cfg.legs.lower_distance_m;
        self.leg_states(i)
            .iter()
            .zip(self.cycles[i].legs_at_lowering_m)
            .all(|(s, q0)| q0 - s.q_m >= down)
    }

    fn leg_states(&self, i: usize) -> [StrokeState; 2] {
        let b = &self.face.world.bodies;
        let s = &self.face.supports[i];
        [s.legs[0].state(b), s.legs[1].state(b)]
    }

    /// The survey of support `i`: (base x, pan x) [m] with the alignment's noise.
    fn survey(&mut self, i: usize) -> (f64, f64) {
        let s = self.sample(i);
        let e = self.cfg.alignment.survey_noise_m;
        if e > 0.0 {
            let db = self.survey_rng.random_range(-e..=e);
            let dp = self.survey_rng.random_range(-e..=e);
            (s.base_x_m + db, s.pan_x_m + dp)
        } else {
            (s.base_x_m, s.pan_x_m)
        }
    }

    /// Where support `i`'s base and pan belong at the end of the current cycle: the line the
    /// face was built on, one step on per cycle [m].
    fn alignment_target(&self, i: usize) -> (f64, f64) {
        let on = (self.sequencer.cycles_done + 1) as f64 * self.cfg.advance.step_m;
        let (base, pan) = self.alignment_home[i];
        (base + on, pan + on)
    }

    /// At the end of a pull (`pan` false) or a push (`pan` true): whether the alignment wants a
    /// correction move of support `i` (module doc of [`crate::face::config::AlignmentConfig`]).
    fn alignment_correction(&mut self, i: usize, t_s: f64, pan: bool) -> Correction {
        let a = self.cfg.alignment;
        if !a.enabled || self.cycles[i].corrections >= a.max_corrections {
            return Correction::None;
        }
        // A neighbour's correction drags a lowered base along, and a base still being set
        // along with it: one base moves at a time, and only beside set ones.
        let n = self.cfg.supports;
        let busy = |j: usize| {
            let c = &self.cycles[j];
            let correcting = c.corrections > 0
                && c.phase == Phase::Pulling
                && c.reference
                    .as_ref()
                    .is_some_and(|r| t_s < r.start_s + r.duration_s + MOVE_SETTLE_S);
            correcting || c.phase == Phase::Setting
        };
        if !pan && ((i > 0 && busy(i - 1)) || (i + 1 < n && busy(i + 1))) {
            return Correction::Wait;
        }
        let (base_x, pan_x) = self.survey(i);
        let (base_target, pan_target) = self.alignment_target(i);
        let shortfall = if pan {
            pan_target - pan_x
        } else {
            base_target - base_x
        };
        // A lowered base can only be pulled on: pushing the ram out moves the pan, not it.
        let wanted = if pan {
            shortfall.abs() > a.tolerance_m
        } else {
            shortfall > a.tolerance_m
        };
        if wanted {
            Correction::Move(a.correction_gain * shortfall)
        } else {
            Correction::None
        }
    }

    /// At the end of a pull (`pan` false) or a push (`pan` true): starts the correction move
    /// the alignment wants of support `i`, if any; true while the support is not done (a move
    /// started, or waiting for a neighbour's).
    fn align(&mut self, i: usize, t_s: f64, pan: bool) -> bool {
        match self.alignment_correction(i, t_s, pan) {
            Correction::None => false,
            Correction::Wait => true,
            Correction::Move(stroke_m) => {
                // a pan short of its line: the ram extends that much; a base short of its
                // line: the ram retracts that much
                self.correct(i, if pan { stroke_m } else { -stroke_m }, t_s);
                true
            }
        }
    }

    /// A correction move of the ram by `stroke_m` [m], at the pull's speed or in the shortest
    /// correction time.
    fn correct(&mut self, i: usize, stroke_m: f64, t_s: f64) {
        let adv = &self.cfg.advance;
        let dur = (adv.pull_duration_s * stroke_m.abs() / adv.step_m)
            .max(self.cfg.alignment.correction_min_duration_s);
        self.cycles[i].corrections += 1;
        self.start_pull(i, stroke_m, dur, t_s);
    }

    fn start_pull(&mut self, i: usize, stroke_m: f64, duration_s: f64, t_s: f64) {
        let q = self.face.supports[i].ram.state(&self.face.world.bodies).q_m;
        self.cycles[i].reference = Some(ram_move(&self.cfg.advance, q, stroke_m, duration_s, t_s));
        self.controllers[i].reset(q);
        self.tracking[i] = TrackingEstimate::default();
    }

    /// Phase transitions and the sequencer.
    fn sequence(&mut self, t_s: f64) {
        let n = self.cfg.supports;
        for i in 0..n {
            if self.modes[i] == Mode::Frozen {
                continue;
            }
            let phase = self.cycles[i].phase;
            let since = t_s - self.cycles[i].since_s;
            if self.external_v[i].is_some() {
                self.sequence_external(i, t_s);
                continue;
            }
            match phase {
                Phase::Setting => {
                    if self.modes[i] != Mode::Full {
                        continue;
                    }
                    if self.legs_set(i) {
                        self.cycles[i].enter(Phase::Set, t_s);
                    } else if since > LEG_TIMEOUT_S {
                        self.events.push(format!("{t_s:.3} s: support {i} did not reach set pressure in {LEG_TIMEOUT_S} s"));
                        self.cycles[i].enter(Phase::Set, t_s);
                    }
                }
                Phase::Lowering => {
                    let down = self.legs_down(i);
                    if down || since > LEG_TIMEOUT_S {
                        if !down {
                            self.events
                                .push(format!("{t_s:.3} s: support {i} lowering timed out"));
                        }
                        self.cycles[i].enter(Phase::Pulling, t_s);
                        self.cycles[i].corrections = 0;
                        let step = if self.cfg.alignment.enabled {
                            // from the surveyed base to short of its line
                            let (base_x, _) = self.survey(i);
                            let to_line = self.alignment_target(i).0 - base_x;
                            (to_line - self.cfg.alignment.approach_short_m).max(0.0)
                        } else {
                            self.cfg.advance.step_m
                        };
                        let dur = self.cfg.advance.pull_duration_s;
                        self.start_pull(i, -step, dur, t_s);
                        let base_x = f64::from(
                            self.face.world.bodies[self.face.supports[i].base]
                                .translation()
                                .x,
                        );
                        self.pull_stats[i] = PullAccumulator {
                            base_x0: base_x,
                            ..Default::default()
                        };
                    }
                }
                Phase::Pulling => {
                    let end = self.cycles[i]
                        .reference
                        .as_ref()
                        .map_or(t_s, |r| r.start_s + r.duration_s);
                    if t_s >= end + MOVE_SETTLE_S {
                        if self.align(i, t_s, false) {
                            continue;
                        }
                        self.cycles[i].reference = None;
                        let base_x = f64::from(
                            self.face.world.bodies[self.face.supports[i].base]
                                .translation()
                                .x,
                        );
                        let st = &mut self.pull_stats[i];
                        st.travel = base_x - st.base_x0;
                        st.finished = true;
                        st.corrections = self.cycles[i].corrections;
                        let c = &mut self.cycles[i];
                        c.pulls += 1;
                        c.advanced_this_cycle = true;
                        c.pulled_stroke_m =
                            self.face.supports[i].ram.state(&self.face.world.bodies).q_m;
                        c.enter(Phase::Setting, t_s);
                    }
                }
                Phase::Pushing => {
                    let seq = &self.sequencer;
                    let front = seq.front.sample(t_s).position_m;
                    let home = front >= self.face.supports[i].y_m + self.snake_length_m();
                    let front_end = seq.front.start_s + seq.front.duration_s;
                    let correction_end = self.cycles[i]
                        .reference
                        .as_ref()
                        .map_or(front_end, |r| r.start_s + r.duration_s);
                    if home
                        && seq.front_idle(t_s)
                        && t_s >= front_end.max(correction_end) + MOVE_SETTLE_S
                    {
                        if self.align(i, t_s, true) {
                            continue;
                        }
                        self.cycles[i].reference = None;
                        self.cycles[i].pushed_this_cycle = true;
                        self.cycles[i].enter(Phase::Set, t_s);
                    }
                }
                Phase::Set => {}
            }
        }
        self.sequence_groups(t_s);
    }

    /// An externally driven support: set, then (if asked) lowered and left down, its ram
    /// never under the face's own control.
    fn sequence_external(&mut self, i: usize, t_s: f64) {
        let since = t_s - self.cycles[i].since_s;
        match self.cycles[i].phase {
            Phase::Setting if self.legs_set(i) || since > LEG_TIMEOUT_S => {
                self.cycles[i].enter(Phase::Set, t_s);
            }
            Phase::Set if self.external_lowered[i] => {
                let legs = self.leg_states(i);
                self.cycles[i].legs_at_lowering_m = [legs[0].q_m, legs[1].q_m];
                self.cycles[i].enter(Phase::Lowering, t_s);
            }
            Phase::Lowering if self.legs_down(i) || since > LEG_TIMEOUT_S => {
                // "Pulling" with no reference: down, ungripped, the ram driven from outside.
                self.cycles[i].reference = None;
                self.cycles[i].enter(Phase::Pulling, t_s);
            }
            _ => {}
        }
    }

    fn group_set(&self, g: usize) -> bool {
        self.sequencer.groups[g]
            .iter()
            .all(|&i| self.cycles[i].phase == Phase::Set && self.cycles[i].advanced_this_cycle)
    }

    fn sequence_groups(&mut self, t_s: f64) {
        if t_s < self.cfg.settle_s || self.sequencer.cycles_done >= self.cfg.advance.cycles {
            return;
        }
        let adv = self.cfg.advance.clone();
        let n = self.cfg.supports;
        // the active group finished: the push front may run up to its far edge
        if let Some(g) = self.sequencer.active_group {
            if self.group_set(g) {
                self.sequencer.active_group = None;
                // One support short of the group: the pan beside the next group to pull stays
                // locked by its ram's closed valve instead of under position control.
                let near = self.sequencer.groups[g].iter().copied().min().unwrap_or(0);
                self.sequencer.front_target_m = self.face.supports[near].y_m - 1.5 * PITCH_M;
            }
        }
        if self.sequencer.active_group.is_none()
            && self.sequencer.next_group < self.sequencer.groups.len()
        {
            let g = self.sequencer.next_group;
            let group = self.sequencer.groups[g].clone();
            let far = *group.iter().max().unwrap_or(&0) as f64;
            let shearer = self.sequencer.shearer_support(&adv, t_s, PITCH_M);
            let neighbours_set = group
                .iter()
                .flat_map(|&i| [i.wrapping_sub(1), i + 1])
                .filter(|j| *j < n && !group.contains(j))
                .all(|j| self.cycles[j].phase == Phase::Set && self.modes[j] == Mode::Full);
            let group_ready = group
                .iter()
                .all(|&i| self.cycles[i].phase == Phase::Set && self.modes[i] == Mode::Full);
            if shearer >= far + adv.trail_supports as f64 && neighbours_set && group_ready {
                for &i in &group {
                    let legs = self.leg_states(i);
                    self.cycles[i].legs_at_lowering_m = [legs[0].q_m, legs[1].q_m];
                    self.cycles[i].enter(Phase::Lowering, t_s);
                }
                self.sequencer.active_group = Some(g);
                self.sequencer.next_group += 1;
            }
        }
        // after the last group the front runs on until every pan is home
        let all_advanced = self.sequencer.next_group >= self.sequencer.groups.len()
            && self.sequencer.active_group.is_none();
        if all_advanced {
            let last = self.cfg.advance.last_support;
            self.sequencer.front_target_m =
                self.face.supports[last].y_m + 0.5 * PITCH_M + self.snake_length_m();
        }
        self.sequencer
            .advance_front(t_s, adv.push_duration_s, adv.group_size as f64 * PITCH_M);
        // pans behind the front start their push
        let front = self.sequencer.front.sample(t_s).position_m;
        for i in 0..n {
            let c = &self.cycles[i];
            if c.advanced_this_cycle
                && !c.pushed_this_cycle
                && c.phase == Phase::Set
                && front > self.face.supports[i].y_m
            {
                let q = self.face.supports[i].ram.state(&self.face.world.bodies).q_m;
                self.controllers[i].reset(q);
                self.tracking[i] = TrackingEstimate::default();
                let (from_m, push_m) = if self.cfg.alignment.enabled {
                    // the pan's surveyed distance to its line
                    let (_, pan_x) = self.survey(i);
                    (q, self.alignment_target(i).1 - pan_x)
                } else {
                    (self.cycles[i].pulled_stroke_m, adv.step_m)
                };
                self.cycles[i].corrections = 0;
                self.cycles[i].push_from_m = from_m;
                self.cycles[i].push_m = push_m;
                self.cycles[i].enter(Phase::Pushing, t_s);
            }
        }
        if all_advanced {
            let advanced: Vec<usize> = self.sequencer.groups.iter().flatten().copied().collect();
            if advanced
                .iter()
                .all(|&i| self.cycles[i].pushed_this_cycle && self.cycles[i].phase == Phase::Set)
            {
                self.finish_cycle(t_s);
            }
        }
    }

    /// L = snake supports × pitch [m].
    fn snake_length_m(&self) -> f64 {
        self.cfg.advance.snake_supports as f64 * PITCH_M
    }

    /// The ram's reference of support `i` at `t_s`, if its ram is under position control.
    fn ram_reference(&self, i: usize, t_s: f64) -> Option<ReferenceSample> {
        let c = &self.cycles[i];
        match c.phase {
            Phase::Pulling => c.reference.as_ref().map(|r| r.sample(t_s)),
            Phase::Pushing if c.reference.is_some() => c.reference.as_ref().map(|r| r.sample(t_s)),
            Phase::Pushing => Some(snake_reference(
                &self.sequencer.front.sample(t_s),
                self.face.supports[i].y_m,
                self.snake_length_m(),
                c.push_m,
                c.push_from_m,
            )),
            _ => None,
        }
    }

    fn finish_cycle(&mut self, t_s: f64) {
        let (bases, pans) = self.lines();
        let pulls: Vec<MoveMetrics> = self
            .pull_stats
            .iter()
            .enumerate()
            .filter(|(_, p)| p.finished)
            .map(|(i, p)| MoveMetrics {
                support: i,
                max_abs_error_mm: p.max * 1e3,
                mean_abs_error_mm: p.sum_abs / p.n.max(1) as f64 * 1e3,
                rms_error_mm: (p.sum_sq / p.n.max(1) as f64).sqrt() * 1e3,
                base_travel_mm: p.travel * 1e3,
                corrections: p.corrections,
            })
            .collect();
        let (smax, ssum, sn) = self.sync;
        self.cycle_metrics.push(CycleMetrics {
            cycle: self.sequencer.cycles_done + 1,
            end_s: t_s,
            pulls,
            sync_max_abs_mm: smax * 1e3,
            sync_mean_abs_mm: if sn > 0 { ssum / sn as f64 * 1e3 } else { 0.0 },
            conveyor: straightness(&pans),
            supports: straightness(&bases),
            support_offsets_mm: lsq_offsets_m(&bases).iter().map(|x| x * 1e3).collect(),
            pan_offsets_mm: lsq_offsets_m(&pans).iter().map(|x| x * 1e3).collect(),
        });
        self.sequencer.cycles_done += 1;
        self.sync = (0.0, 0.0, 0);
        for (c, p) in self.cycles.iter_mut().zip(self.pull_stats.iter_mut()) {
            c.advanced_this_cycle = false;
            c.pushed_this_cycle = false;
            *p = PullAccumulator::default();
        }
        if self.sequencer.cycles_done >= self.cfg.advance.cycles {
            self.done = true;
        } else {
            let first_y = self.face.supports[self.cfg.advance.first_support].y_m;
            let done = self.sequencer.cycles_done;
            self.sequencer = Sequencer::new(&self.cfg.advance, t_s, first_y - 0.5 * PITCH_M);
            self.sequencer.cycles_done = done;
        }
    }

    /// Measure, control and apply every cylinder's force for the coming step.
    fn actuate(&mut self, t_s: f64) {
        let dt = self.cfg.physics_dt_s;
        let sub = self.cfg.hydraulic_substep_s;
        let legs_cfg = self.cfg.legs;
        let n = self.cfg.supports;
        self.previous_tracking.clone_from(&self.tracking);
        let mut neighbours = Vec::with_capacity(2);
        for i in 0..n {
            if self.modes[i] == Mode::Frozen {
                continue;
            }
            self.face.reset_forces(i);
            let ram = self.face.supports[i].ram.state(&self.face.world.bodies);
            let mut command = 0.0;
            self.ram_error_m[i] = 0.0;
            if let Some(r_now) = self.ram_reference(i, t_s) {
                neighbours.clear();
                for j in [i.wrapping_sub(1), i + 1] {
                    if j < n && self.cycles[j].phase == self.cycles[i].phase {
                        neighbours.push(self.previous_tracking[j]);
                    }
                }
                let measured = self.sensors[i].measure(ram.q_m);
                let lead = self.controllers[i].reference_lead_s();
                let reference = self.ram_reference(i, t_s + lead).unwrap_or(r_now);
                let out = self.controllers[i].update(&ControlInput {
                    t_s,
                    measured_position_m: measured,
                    reference,
                    neighbours: &neighbours,
                });
                command = out.command_v;
                self.tracking[i] = out.tracking;
                let e = ram.q_m - r_now.position_m;
                self.ram_error_m[i] = e;
                if self.cycles[i].phase == Phase::Pulling {
                    let st = &mut self.pull_stats[i];
                    st.max = st.max.max(e.abs());
                    st.sum_abs += e.abs();
                    st.sum_sq += e * e;
                    st.n += 1;
                }
            }
            if let Some(u) = self.external_v[i] {
                command = u;
            }
            self.ram_command_v[i] = command;
            let (amplitude_n, phase_rad) = self.disturbance[i];
            let omega = std::f64::consts::TAU * self.cfg.disturbance.frequency_hz;
            let f = self.rams[i].advance(ram.q_m, ram.v_m_s, command, dt, sub)
                + amplitude_n * (omega * (t_s + 0.5 * dt) + phase_rad).sin();
            let s = self.face.supports[i].ram;
            s.apply(&mut self.face.world.bodies, &ram, f);
            if self.modes[i] != Mode::Full {
                continue;
            }
            let legs = self.leg_states(i);
            for k in 0..2 {
                let p1 = self.legs[i][k].pressures.cap_pa;
                let u = match self.cycles[i].phase {
                    Phase::Setting if p1 < legs_cfg.set_pressure_pa => legs_cfg.set_command_v,
                    Phase::Lowering
                        if self.cycles[i].legs_at_lowering_m[k] - legs[k].q_m
                            < legs_cfg.lower_distance_m =>
                    {
                        legs_cfg.lower_command_v
                    }
                    _ => 0.0,
                };
                let f = self.legs[i][k].advance(
                    legs[k].q_m + LEG_STROKE_OFFSET_M,
                    legs[k].v_m_s,
                    u,
                    dt,
                    sub,
                );
                let stroke = self.face.supports[i].legs[k];
                stroke.apply(&mut self.face.world.bodies, &legs[k], f);
            }
        }
        // synchronisation of the pulling groups
        for i in 1..n {
            if self.cycles[i].phase == Phase::Pulling && self.cycles[i - 1].phase == Phase::Pulling
            {
                let d = (self.ram_error_m[i] - self.ram_error_m[i - 1]).abs();
                self.sync.0 = self.sync.0.max(d);
                self.sync.1 += d;
                self.sync.2 += 1;
            }
        }
    }

    /// Static friction of the bases (see [`FaceWorld::set_grip`]): a standing support is gripped
    /// unless the horizontal force on its grip exceeded μ·N in the last step, in which case it
    /// slides until its base is (nearly) at rest again.
    fn update_grips(&mut self, t_s: f64) {
        const SUPPORT_WEIGHT_N: f64 = 12_000.0 * 9.81;
        for i in 0..self.cfg.supports {
            if self.modes[i] != Mode::Full {
                self.gripped[i] = false;
                continue;
            }
            if self.gripped[i] {
                let legs: f64 = self.legs[i].iter().map(|l| l.force_n().max(0.0)).sum();
                let limit = self.friction[i] * (SUPPORT_WEIGHT_N + legs);
                if self.face.grip_force_n(i) > limit {
                    self.slipping[i] = true;
                    self.events.push(format!(
                        "{t_s:.3} s: support {i} slipped (static friction exceeded)"
                    ));
                }
            }
            let speed = self.face.world.bodies[self.face.supports[i].base]
                .linvel()
                .length();
            if self.slipping[i] && speed < 1e-3 {
                self.slipping[i] = false;
            }
            let standing = matches!(
                self.cycles[i].phase,
                Phase::Set | Phase::Setting | Phase::Pushing
            );
            let want = standing && !self.slipping[i];
            if want != self.gripped[i] {
                self.face.set_grip(i, want);
                self.gripped[i] = want;
            }
        }
    }

    /// One physics step.
    pub fn step(&mut self) {
        let t_s = self.time_s();
        self.sequence(t_s);
        let want = self.desired_modes();
        self.apply_modes(&want);
        self.update_grips(t_s);
        self.actuate(t_s);
        let front = self.sequencer.front.sample(t_s + self.cfg.physics_dt_s);
        let (l, step) = (self.snake_length_m(), self.cfg.advance.step_m);
        let done = self.sequencer.cycles_done as f64 * step;
        self.face
            .move_drive_frames(|y| done + snake_reference(&front, y, l, step, 0.0).position_m);
        self.face.step();
        self.step += 1;
    }

    /// Whether every body position is finite.
    pub fn all_finite(&self) -> bool {
        self.face
            .world
            .bodies
            .iter()
            .all(|(_, b)| b.translation().is_finite())
    }

    /// Metrics of the run so far.
    pub fn metrics(&self) -> FaceMetrics {
        let travels: Vec<f64> = self
            .cycle_metrics
            .iter()
            .flat_map(|c| c.pulls.iter().map(|p| p.base_travel_mm))
            .collect();
        FaceMetrics {
            scenario: self.cfg.name.clone(),
            controller: self.cfg.rams.controller_kind.as_str().into(),
            supports: self.cfg.supports,
            stable: self.all_finite() && self.cycle_metrics.len() == self.cfg.advance.cycles,
            sim_seconds: self.time_s(),
            steps: self.step,
            cycles: self.cycle_metrics.clone(),
            mean_base_travel_mm: if travels.is_empty() {
                0.0
            } else {
                travels.iter().sum::<f64>() / travels.len() as f64
            },
            events: self.events.clone(),
        }
    }
}

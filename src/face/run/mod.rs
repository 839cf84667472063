//! The running face ([`FaceSim`]), a [`crate::backend::Backend`] that the run loop's phases
//! drive (see `backend`). Each physics step of `physics_dt_s` [s]:
//! **read** — the face's own phases first: sequence (`sequencing`: phase transitions from the
//! strokes and pressures, with the face alignment's survey and correction moves when it is on,
//! `alignment`), simulate (`modes`: which supports the solver simulates), grip (`grip`: the
//! bases' static friction); then the ram strokes through the seeded sensor → **control** (the
//! loop's [`crate::control::ControlGroup`]: the rams' controllers on the sequencer's
//! references, the legs' open-loop set / lower / lock commands) → **actuate** (the commands
//! written) → **integrate** (`actuation`: every cylinder's chambers over the step at the
//! hydraulic sub-step, equal and opposite forces along its joint; one rapier step) →
//! **record** (`metrics`: pull tracking and synchronisation as the steps go, the lines at the
//! end of each cycle; the observer every `log_every_steps`).
//!
//! Supports far from any activity are frozen in place (see [`FaceWorld::set_frozen`]): those
//! in the active group, the next group and their neighbours are fully simulated; a support
//! whose pan is being pushed has its rod, push bar and pan simulated with its set frame fixed.

mod actuation;
mod alignment;
mod backend;
mod grip;
mod metrics;
mod modes;
mod sequencing;
pub mod timing;

use super::config::FaceScenario;
use super::cycle::{Phase, Sequencer, SupportCycle};
use super::statics::GRAVITY_M_S2;
use super::world::{build, FaceWorld, PITCH_M};
use crate::backend::Readings;
use crate::control::{ControlGroup, Controller};
use crate::hydraulics::CylinderForceElement;
use crate::reference::ReferenceSample;
use crate::sim::noise::PositionSensor;
use crate::twin::TwinError;
use rand::rngs::StdRng;
use rand::SeedableRng;

pub use actuation::draw_disturbance;
pub use grip::draw_friction;
pub use metrics::{
    CycleMetrics, FaceMetrics, LegCycleMetrics, MoveMetrics, SupportLegMetrics, SupportSample,
    TrackingMetrics,
};
use metrics::{LegAccumulator, PullAccumulator, SyncStats, TrackingAccumulator};
use modes::Mode;

/// Time a ram is held after its reference ends before the next phase [s].
const MOVE_SETTLE_S: f64 = 0.5;
/// A lowering or setting that takes longer than this is abandoned with an event [s].
const LEG_TIMEOUT_S: f64 = 5.0;

/// Points (y along the face, x towards the coal) [m].
pub type Line = Vec<(f64, f64)>;

/// Who drives a support's ram valve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum RamDriver {
    /// The face's own sequence and its controller.
    Face,
    /// A backend's loop ([`FaceSim::drive_externally`]); `lowered`: its legs are kept down.
    Outside {
        /// Lower the legs once set and keep them down.
        lowered: bool,
    },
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
    /// Each ram's stroke acceleration over the last physics step [m/s²] (the truth that the
    /// ideal reference is given; formed only for the rams it drives, 0 for the others).
    ram_accel_m_s2: Vec<f64>,
    /// The control state of the face's cylinders (the rams' tracking estimates, shared with
    /// the neighbours), held here between steps.
    control: ControlGroup,
    /// The readings of the face's cylinders, held here between steps.
    readings: Readings,
    /// A ram whose move starts this step: its stroke [m] (its new controller is reset to it)
    /// and what that controller's model assumes the move moves.
    restarts: Vec<Option<Restart>>,
    /// Each ram's reference at this step's read, where it is under position control.
    references: Vec<Option<ReferenceSample>>,
    /// Each support's leg valve commands [V].
    leg_command_v: Vec<[f64; 2]>,
    /// The commands of the last write, one per cylinder [V].
    written_v: Vec<f64>,
    modes: Vec<Mode>,
    /// Base friction coefficient of each support.
    pub friction: Vec<f64>,
    step: u64,
    pull_stats: Vec<PullAccumulator>,
    cycle_metrics: Vec<CycleMetrics>,
    sync: SyncStats,
    /// Each support's main push.
    push_stats: Vec<TrackingAccumulator>,
    /// Each support's correction moves.
    correction_stats: Vec<TrackingAccumulator>,
    /// Each leg's stroke as its chambers see it [m] (`None`: not simulated at the last step).
    leg_chamber_q_m: Vec<[Option<f64>; 2]>,
    /// Each support's legs' pressure record over the cycle.
    leg_stats: Vec<[LegAccumulator; 2]>,
    /// Each support's phase at the last leg record.
    leg_phases: Vec<Phase>,
    push_sync: SyncStats,
    events: Vec<String>,
    done: bool,
    gripped: Vec<bool>,
    slipping: Vec<bool>,
    /// When each support's last "slipped" event was logged [s].
    last_slip_event_s: Vec<f64>,
    /// Weight of one support (its URDF links' masses) on the floor, without the legs' set
    /// force [N].
    support_weight_n: f64,
    controller_kinds: Vec<crate::scenario::ControllerKind>,
    /// Per support (A_i [N], φ_i [rad]) of the ram disturbance.
    disturbance: Vec<(f64, f64)>,
    /// Who drives each support's ram valve.
    drivers: Vec<RamDriver>,
    /// (base x, pan x) of every support as the face was built: the alignment's line [m].
    alignment_home: Vec<(f64, f64)>,
    /// An outside alignment system's offsets from that line.
    offsets: alignment::AlignmentOffsets,
    /// The alignment survey's noise.
    survey_rng: StdRng,
    /// How the roof comes down.
    pub roof: crate::face::roof::RoofMotion,
    /// Where the steps' wall time went.
    timing: timing::StepTimes,
    /// A frozen support's leg strokes [m], formed when it was frozen (its bodies are fixed).
    frozen_leg_q_m: Vec<Option<[f64; 2]>>,
}

/// A ram move that starts this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Restart {
    /// The ram's stroke at the start [m].
    pub(super) stroke_m: f64,
    /// What the move's controller's model assumes.
    pub(super) model: MoveModel,
}

/// What the ROC's nominal model of one ram move assumes it moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct MoveModel {
    /// The moved mass m [kg].
    pub(super) mass_kg: f64,
    /// The Coulomb load F_c [N].
    pub(super) coulomb_load_n: f64,
}

impl FaceSim {
    /// Build the face of `cfg`.
    pub fn new(cfg: FaceScenario) -> Result<Self, TwinError> {
        let friction = draw_friction(&cfg);
        let mut face = build(&cfg, &friction)?;
        let n = cfg.supports;
        let legs = (0..n)
            .map(|_| {
                face.leg_static_load_n.map(|load_n| {
                    CylinderForceElement::new(cfg.legs.params, load_n)
                        .with_limits(cfg.legs.limits())
                })
            })
            .collect();
        let rams = (0..n)
            .map(|_| CylinderForceElement::new(cfg.rams.plant, 0.0).with_limits(cfg.ram_limits))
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
            ram_accel_m_s2: vec![0.0; n],
            control: ControlGroup::new(3 * n),
            readings: Readings::new(3 * n),
            restarts: vec![None; n],
            references: vec![None; n],
            leg_command_v: vec![[0.0; 2]; n],
            written_v: vec![0.0; 3 * n],
            modes: vec![Mode::Frozen; n],
            friction,
            step: 0,
            pull_stats: vec![PullAccumulator::default(); n],
            cycle_metrics: Vec::new(),
            sync: SyncStats::default(),
            push_stats: vec![TrackingAccumulator::default(); n],
            correction_stats: vec![TrackingAccumulator::default(); n],
            leg_stats: vec![[LegAccumulator::default(); 2]; n],
            leg_chamber_q_m: vec![[None; 2]; n],
            leg_phases: vec![Phase::Setting; n],
            push_sync: SyncStats::default(),
            events: Vec::new(),
            done: false,
            gripped: vec![false; n],
            slipping: vec![false; n],
            last_slip_event_s: vec![f64::NEG_INFINITY; n],
            support_weight_n: face.support_mass_kg * GRAVITY_M_S2,
            controller_kinds: vec![cfg.rams.controller_kind; n],
            disturbance: draw_disturbance(&cfg),
            drivers: vec![RamDriver::Face; n],
            alignment_home,
            offsets: alignment::AlignmentOffsets::new(n),
            survey_rng: StdRng::seed_from_u64(cfg.seed ^ 0xA11C_0FACE),
            roof: crate::face::roof::RoofMotion::new(
                cfg.roof_convergence_m_s,
                cfg.roof_weighting,
                cfg.supports,
                cfg.max_duration_s,
                cfg.seed,
            ),
            timing: timing::StepTimes::default(),
            frozen_leg_q_m: vec![None; n],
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

    /// Hand support `i`'s ram to an outside driver ([`crate::backend::TwinBackend`], which
    /// runs the loop's controllers): from now on the face's own sequence and control leave it
    /// alone, its valve holds what [`FaceSim::set_ram_command`] writes (0 V until then), and
    /// the support is always simulated. `lowered`: lower its legs once set and keep them down
    /// (base free on the floor, so the ram drags the support), else keep it set.
    pub fn drive_externally(&mut self, i: usize, lowered: bool) {
        if i < self.cfg.supports {
            self.drivers[i] = RamDriver::Outside { lowered };
            self.ram_command_v[i] = 0.0;
        }
    }

    /// Write the valve command [V] of an externally driven ram (ignored for the others).
    pub fn set_ram_command(&mut self, i: usize, command_v: f64) {
        if matches!(self.drivers.get(i), Some(RamDriver::Outside { .. })) {
            self.ram_command_v[i] = command_v;
        }
    }

    /// Whether every externally driven support has reached its state (set, or lowered).
    pub fn external_ready(&self) -> bool {
        self.drivers.iter().zip(&self.cycles).all(|(d, c)| match d {
            RamDriver::Face => true,
            RamDriver::Outside { lowered: true } => c.phase == Phase::Pulling,
            RamDriver::Outside { lowered: false } => c.phase == Phase::Set,
        })
    }

    /// Ram `i`'s stroke [m] and its rate [m/s].
    pub fn ram_stroke(&self, i: usize) -> (f64, f64) {
        let r = self.face.supports[i].ram.state(&self.face.world.bodies);
        (r.q_m, r.v_m_s)
    }

    /// Support `i`'s leg `k`: its cylinder stroke y [m] (0 = closed), its chamber pressures
    /// and its force element (the yield valve's state and the oil it let out).
    pub fn leg(&self, i: usize, k: usize) -> (f64, &CylinderForceElement) {
        let q_m = self.leg_states(i)[k].q_m;
        (q_m + actuation::LEG_STROKE_OFFSET_M, &self.legs[i][k])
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

    /// Where the steps' wall time went, and how many supports they simulated.
    pub fn step_times(&self) -> &timing::StepTimes {
        &self.timing
    }

    /// The same, to add the observers' time (see [`crate::face::run_face`]).
    pub fn step_times_mut(&mut self) -> &mut timing::StepTimes {
        &mut self.timing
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
            leg_caps_pa: [
                self.legs[i][0].pressures.cap_pa,
                self.legs[i][1].pressures.cap_pa,
            ],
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

    /// (y, z) of every pan centre: the conveyor's vertical profile [m].
    pub fn conveyor_profile(&self) -> Line {
        let b = &self.face.world.bodies;
        self.face
            .supports
            .iter()
            .map(|s| (s.y_m, f64::from(b[s.pan].translation().z)))
            .collect()
    }

    /// Whether every body position is finite.
    pub fn all_finite(&self) -> bool {
        self.face
            .world
            .bodies
            .iter()
            .all(|(_, b)| b.translation().is_finite())
    }
}

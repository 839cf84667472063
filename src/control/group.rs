//! The control phase of every loop, for a group of cylinders: the one place where controllers
//! are stepped, whether they drive the standalone plant, a rig, the twin's rams or the face's
//! own supports. The group never knows which; it gets each cylinder's measured position and
//! reference and returns the valve commands [V].
//!
//! **Neighbour rule** (the synchronisation term Σ_j (e − e_j) of [`super::SyncConfig`]):
//! cylinder i is coupled to i − 1 and i + 1 where they take part in the same move as i — the
//! supports moved together. The cylinders of a scenario all follow one reference, so each is
//! coupled to its index neighbours; on the face, the supports pulling together are coupled, and
//! so are those pushing their pans together, but never a pulling support to a pushing one. The
//! neighbours' estimates are those of the previous sample (a cylinder not under control keeps
//! its last estimate, or none after [`ControlGroup::forget`]).

use super::{ControlInput, ControlOutput, Controller, TrackingEstimate, TrueState};
use crate::hydraulics::ChamberPressures;
use crate::reference::{PointToPoint, ReferenceSample};

/// What the loop measured of one cylinder at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Rod position [m] (NaN: no valid reading).
    pub position_m: f64,
    /// Chamber pressures [Pa], where sensors are fitted.
    pub pressures: Option<ChamberPressures>,
    /// The plant's true state, where the controller asked for it and the backend knows it.
    pub true_state: Option<TrueState>,
}

impl Measurement {
    /// A position alone.
    pub fn position(position_m: f64) -> Self {
        Self {
            position_m,
            pressures: None,
            true_state: None,
        }
    }
}

/// What each cylinder of a group is asked to do.
pub trait Demands {
    /// The reference of cylinder `i` at `t_s`; `None` while it is not under position control
    /// (its command is then 0 V).
    fn reference(&self, i: usize, t_s: f64) -> Option<ReferenceSample>;
    /// The move cylinder `i` takes part in: cylinders of the same move are coupled.
    fn move_of(&self, i: usize) -> u32;
    /// Cylinder `i` starts a new move this sample from the stroke `y0` [m]: its controller
    /// is reset to it and its neighbours forget its estimate (`None`: it goes on).
    fn restart_m(&self, _i: usize) -> Option<f64> {
        None
    }
    /// An open-loop valve command for cylinder `i` [V] (a leg's set, lower or lock), which
    /// takes the place of any controller (`None`: position control or 0 V).
    fn valve_v(&self, _i: usize) -> Option<f64> {
        None
    }
}

/// No demand at all: every cylinder at 0 V (the fallback of a backend that brings its own).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoDemands;

impl Demands for NoDemands {
    fn reference(&self, _i: usize, _t_s: f64) -> Option<ReferenceSample> {
        None
    }
    fn move_of(&self, _i: usize) -> u32 {
        0
    }
}

/// Every cylinder follows the one trajectory, all in one move.
impl Demands for PointToPoint {
    fn reference(&self, _i: usize, t_s: f64) -> Option<ReferenceSample> {
        Some(self.sample(t_s))
    }
    fn move_of(&self, _i: usize) -> u32 {
        0
    }
}

/// The control state of a group of cylinders between samples.
#[derive(Debug, Clone, Default)]
pub struct ControlGroup {
    estimates: Vec<TrackingEstimate>,
    previous: Vec<TrackingEstimate>,
    moves: Vec<Option<u32>>,
    neighbours: Vec<TrackingEstimate>,
    /// Each cylinder's reference at the last sample (`None`: not under control).
    pub references: Vec<Option<ReferenceSample>>,
    /// Each cylinder's controller output at the last sample (default where not under control).
    pub outputs: Vec<ControlOutput>,
    /// Each cylinder's command at the last sample, within the envelope [V].
    pub commands_v: Vec<f64>,
}

impl ControlGroup {
    /// A group of `n` cylinders, none under control yet.
    pub fn new(n: usize) -> Self {
        Self {
            estimates: vec![TrackingEstimate::default(); n],
            previous: vec![TrackingEstimate::default(); n],
            moves: vec![None; n],
            neighbours: Vec::with_capacity(2),
            references: vec![None; n],
            outputs: vec![ControlOutput::default(); n],
            commands_v: vec![0.0; n],
        }
    }

    /// Cylinder `i` starts a new move: its neighbours see no estimate of it until it has one.
    pub fn forget(&mut self, i: usize) {
        if let Some(e) = self.estimates.get_mut(i) {
            *e = TrackingEstimate::default();
        }
    }

    /// One sample at `t_s`: a cylinder whose move restarts has its controller reset first;
    /// a cylinder with an open-loop valve command gets it; every other one with a reference
    /// (and a controller) runs its controller on `measure(i, wants_true_state)` (called only
    /// for those, in index order; the flag is [`Controller::needs_true_state`]) with the
    /// reference taken
    /// `reference_lead_s` ahead (the reference now where none lies that far ahead), coupled
    /// to its neighbours by the rule of the module doc; its command is clamped to
    /// ±`envelope_v`. A cylinder with neither gets 0 V.
    pub fn step(
        &mut self,
        controllers: &mut [Box<dyn Controller>],
        demands: &dyn Demands,
        mut measure: impl FnMut(usize, bool) -> Measurement,
        t_s: f64,
        envelope_v: f64,
    ) {
        let n = self.commands_v.len();
        for (i, c) in controllers.iter_mut().enumerate().take(n) {
            if let Some(y0) = demands.restart_m(i) {
                c.reset(y0);
                self.forget(i);
            }
        }
        self.previous.clone_from(&self.estimates);
        for i in 0..n {
            let open_loop = demands.valve_v(i);
            self.references[i] = match open_loop {
                Some(_) => None,
                None if i < controllers.len() => demands.reference(i, t_s),
                None => None,
            };
            self.moves[i] = self.references[i].map(|_| demands.move_of(i));
        }
        for i in 0..n {
            let Some(now) = self.references[i] else {
                self.commands_v[i] = demands.valve_v(i).unwrap_or(0.0);
                self.outputs[i] = ControlOutput::default();
                continue;
            };
            self.neighbours.clear();
            for j in [i.wrapping_sub(1), i + 1] {
                if j < n && self.moves[j] == self.moves[i] {
                    self.neighbours.push(self.previous[j]);
                }
            }
            let ctl = &mut controllers[i];
            let reference = demands
                .reference(i, t_s + ctl.reference_lead_s())
                .unwrap_or(now);
            let m = measure(i, ctl.needs_true_state());
            let out = ctl.update(&ControlInput {
                t_s,
                measured_position_m: m.position_m,
                measured_pressures: m.pressures,
                true_state: m.true_state,
                reference,
                neighbours: &self.neighbours,
            });
            self.estimates[i] = out.tracking;
            self.commands_v[i] = out.command_v.clamp(-envelope_v, envelope_v);
            self.outputs[i] = out;
        }
    }
}

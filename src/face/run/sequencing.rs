//! Sequencing (the **sequence** phase of a step, at its start time t [s]): each support's phase
//! from its legs' pressures [Pa] and strokes [m] and its ram's reference, the groups' advance
//! behind the shearer, the push front, the end of a cycle; the references of the rams under
//! position control (the face's [`Demands`]).

use super::modes::Mode;
use super::{
    FaceSim, MoveModel, PullAccumulator, RamDriver, Restart, LEG_TIMEOUT_S, MOVE_SETTLE_S,
};
use crate::control::Demands;
use crate::face::cycle::{ram_move, snake_reference, Phase};
use crate::face::world::{StrokeState, PITCH_M};
use crate::reference::ReferenceSample;

/// The first move number of the correction moves ([`Demands::move_of`]), above every phase's.
const CORRECTION_MOVES: u32 = 1 << 16;

/// The face's demands on its cylinders (rams 0..n, then the legs: support i's leg k is
/// cylinder n + 2i + k): the sequencer's reference of each ram under position control
/// (pulling its base or pushing its pan) and its move (the supports pulling together, or
/// pushing together), the start of each move from the ram's stroke, and the legs' open-loop
/// valve commands.
impl Demands for FaceSim {
    fn reference(&self, i: usize, t_s: f64) -> Option<ReferenceSample> {
        if i >= self.cfg.supports
            || self.modes[i] == Mode::Frozen
            || self.drivers[i] != RamDriver::Face
        {
            return None;
        }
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

    /// The supports in their main pull move together, and so do the pans in their main push;
    /// a correction move is the support's own.
    fn move_of(&self, i: usize) -> u32 {
        self.cycles.get(i).map_or(0, |c| {
            if c.corrections > 0 {
                CORRECTION_MOVES + i as u32
            } else {
                c.phase as u32
            }
        })
    }

    fn restart_m(&self, i: usize) -> Option<f64> {
        self.restarts.get(i).copied().flatten().map(|r| r.stroke_m)
    }

    fn valve_v(&self, i: usize) -> Option<f64> {
        let n = self.cfg.supports;
        if i < n {
            self.preload_valve_v(i)
        } else {
            Some(self.leg_valve_v((i - n) / 2, (i - n) % 2))
        }
    }
}

impl FaceSim {
    /// The pre-load of support `i`'s ram while its legs are lowered, before its pull (see
    /// [`crate::face::config::AdvanceConfig::preload_fraction`]): a proportional loop on the
    /// pull force F = A2·P2 − A1·P1 [N] from the ram's chamber pressures,
    ///
    ///   u = −u_max·clamp((F* − F)/(0.1·F*), −1, 1),  F* = fraction·μ_mean·m·g,
    ///
    /// u_max = `preload_command_v` [V] (u < 0 retracts, filling the rod side). `None` when
    /// no pre-load is asked for (or the support is not lowering under the face's sequence).
    fn preload_valve_v(&self, i: usize) -> Option<f64> {
        let adv = &self.cfg.advance;
        let lowering = self.cycles[i].phase == Phase::Lowering
            && self.modes[i] == Mode::Full
            && self.drivers[i] == RamDriver::Face;
        if adv.preload_fraction <= 0.0 || !lowering {
            return None;
        }
        let target_n = adv.preload_fraction * self.mean_floor_friction_n();
        let ram = &self.rams[i];
        let pull_n = -ram.pressures.force_n(&ram.params);
        let band_n = 0.1 * target_n;
        Some(-adv.preload_command_v * ((target_n - pull_n) / band_n).clamp(-1.0, 1.0))
    }

    /// What the ROC's model of a pull (or a correction move) assumes:
    /// [`crate::face::config::AdvanceConfig::pull_model_mass_kg`] (else the ram's mass
    /// setting), and with [`crate::face::config::AdvanceConfig::pull_model_load`] the floor's
    /// mean friction on the support's weight μ_mean·m·g as its Coulomb load (the lowered
    /// support's legs carry no roof load), else `[controller.roc] model_coulomb_load_n`.
    pub(super) fn pull_model(&self) -> MoveModel {
        MoveModel {
            mass_kg: self
                .cfg
                .advance
                .pull_model_mass_kg
                .unwrap_or(self.cfg.rams.plant.mass_kg),
            coulomb_load_n: if self.cfg.advance.pull_model_load {
                self.mean_floor_friction_n()
            } else {
                self.cfg.rams.roc.model_coulomb_load_n
            },
        }
    }

    /// The floor's mean friction on a lowered support, μ_mean·m·g [N] (its legs carry no roof
    /// load): what a pull has to break loose.
    fn mean_floor_friction_n(&self) -> f64 {
        self.cfg.friction_mean * self.support_weight_n
    }

    /// What the ROC's model of a push assumes: with
    /// [`crate::face::config::AdvanceConfig::push_model_pan_mass`] the pan's URDF mass (the
    /// set support stands; the ram moves its pan), else the ram's mass setting; the Coulomb
    /// load of `[controller.roc] model_coulomb_load_n`.
    pub(super) fn push_model(&self) -> MoveModel {
        MoveModel {
            mass_kg: if self.cfg.advance.push_model_pan_mass {
                self.face.pan_mass_kg
            } else {
                self.cfg.rams.plant.mass_kg
            },
            coulomb_load_n: self.cfg.rams.roc.model_coulomb_load_n,
        }
    }

    /// Both legs of support `i` at the set pressure.
    pub(super) fn legs_set(&self, i: usize) -> bool {
        let set = self.cfg.legs.set_pressure_pa * 0.999;
        self.legs[i].iter().all(|l| l.pressures.cap_pa >= set)
    }

    /// Both legs of support `i` down by the lowering distance since its lowering began.
    pub(super) fn legs_down(&self, i: usize) -> bool {
        let down = self.cfg.legs.lower_distance_m;
        self.leg_states(i)
            .iter()
            .zip(self.cycles[i].legs_at_lowering_m)
            .all(|(s, q0)| q0 - s.q_m >= down)
    }

    pub(super) fn leg_states(&self, i: usize) -> [StrokeState; 2] {
        let b = &self.face.world.bodies;
        let s = &self.face.supports[i];
        [s.legs[0].state(b), s.legs[1].state(b)]
    }

    pub(super) fn start_pull(&mut self, i: usize, stroke_m: f64, duration_s: f64, t_s: f64) {
        let q = self.face.supports[i].ram.state(&self.face.world.bodies).q_m;
        self.cycles[i].reference = Some(ram_move(&self.cfg.advance, q, stroke_m, duration_s, t_s));
        self.restarts[i] = Some(Restart {
            stroke_m: q,
            model: self.pull_model(),
        });
    }

    /// Phase transitions and the sequencer.
    pub(super) fn sequence(&mut self, t_s: f64) {
        let n = self.cfg.supports;
        for i in 0..n {
            if self.modes[i] == Mode::Frozen {
                continue;
            }
            let phase = self.cycles[i].phase;
            let since = t_s - self.cycles[i].since_s;
            if self.drivers[i] != RamDriver::Face {
                self.sequence_external(i, t_s);
                continue;
            }
            match phase {
                Phase::Setting => self.end_setting(i, t_s, since),
                Phase::Lowering => self.end_lowering(i, t_s, since),
                Phase::Pulling => self.end_pull(i, t_s),
                Phase::Pushing => self.end_push(i, t_s),
                Phase::Set => {}
            }
        }
        self.sequence_groups(t_s);
    }

    /// A setting support is set once both legs reach the set pressure (or after the timeout).
    fn end_setting(&mut self, i: usize, t_s: f64, since: f64) {
        if self.modes[i] != Mode::Full {
            return;
        }
        if self.legs_set(i) {
            self.cycles[i].enter(Phase::Set, t_s);
        } else if since > LEG_TIMEOUT_S {
            self.events.push(format!(
                "{t_s:.3} s: support {i} did not reach set pressure in {LEG_TIMEOUT_S} s"
            ));
            self.cycles[i].enter(Phase::Set, t_s);
        }
    }

    /// A lowered support starts its pull once both legs are down (or after the timeout).
    fn end_lowering(&mut self, i: usize, t_s: f64, since: f64) {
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
                self.cfg.advance.step_m + self.offsets.change_m[i]
            };
            let dur = self.cfg.advance.pull_duration_s;
            self.start_pull(i, -step, dur, t_s);
        }
    }

    /// A pull ends once its reference has and the ram has settled, unless the alignment wants a
    /// correction move.
    fn end_pull(&mut self, i: usize, t_s: f64) {
        let end = self.cycles[i]
            .reference
            .as_ref()
            .map_or(t_s, |r| r.start_s + r.duration_s);
        if t_s >= end + MOVE_SETTLE_S {
            if self.align(i, t_s, false) {
                return;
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
            c.pulled_stroke_m = self.face.supports[i].ram.state(&self.face.world.bodies).q_m;
            c.enter(Phase::Setting, t_s);
        }
    }

    /// A push ends once the front has passed and the ram has settled, unless the alignment wants
    /// a correction move.
    fn end_push(&mut self, i: usize, t_s: f64) {
        let seq = &self.sequencer;
        let front = seq.front.sample(t_s).position_m;
        let home = front >= self.face.supports[i].y_m + self.snake_length_m();
        let front_end = seq.front.start_s + seq.front.duration_s;
        let correction_end = self.cycles[i]
            .reference
            .as_ref()
            .map_or(front_end, |r| r.start_s + r.duration_s);
        if home && seq.front_idle(t_s) && t_s >= front_end.max(correction_end) + MOVE_SETTLE_S {
            if self.align(i, t_s, true) {
                return;
            }
            self.cycles[i].reference = None;
            self.cycles[i].pushed_this_cycle = true;
            self.cycles[i].enter(Phase::Set, t_s);
        }
    }

    /// An externally driven support: set, then (if asked) lowered and left down, its ram
    /// never under the face's own control.
    fn sequence_external(&mut self, i: usize, t_s: f64) {
        let since = t_s - self.cycles[i].since_s;
        match self.cycles[i].phase {
            Phase::Setting if self.legs_set(i) || since > LEG_TIMEOUT_S => {
                self.cycles[i].enter(Phase::Set, t_s);
            }
            Phase::Set if self.drivers[i] == (RamDriver::Outside { lowered: true }) => {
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
                    self.take_offset(i);
                    // the advance starts with the lowering: a pre-loaded ram may already move
                    // the base while the legs come down
                    let base = &self.face.world.bodies[self.face.supports[i].base];
                    self.pull_stats[i] =
                        PullAccumulator::starting_at(f64::from(base.translation().x));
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
                self.restarts[i] = Some(Restart {
                    stroke_m: q,
                    model: self.push_model(),
                });
                let (from_m, push_m) = if self.cfg.alignment.enabled {
                    // the pan's surveyed distance to its line
                    let (_, pan_x) = self.survey(i);
                    (q, self.alignment_target(i).1 - pan_x)
                } else {
                    (
                        self.cycles[i].pulled_stroke_m,
                        adv.step_m + self.offsets.change_m[i],
                    )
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
    pub(super) fn snake_length_m(&self) -> f64 {
        self.cfg.advance.snake_supports as f64 * PITCH_M
    }
}

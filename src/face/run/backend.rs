//! The face as a [`Backend`]: the one run loop's phases drive it, as they drive the standalone
//! plant, the twin's rams and a rig. Its cylinders are the n rams, then the 2n legs (support
//! i's leg k is cylinder n + 2i + k). Each step of Δt = `physics_dt_s` [s] at t = step·Δt:
//!
//! - **read**: first the face's own phases at t — the sequencer and the alignment decide each
//!   support's phase and its ram's reference ([`FaceSim`]'s [`crate::control::Demands`]),
//!   then which supports the solver simulates and the bases' grips — then the strokes: a ram
//!   under position control through its seeded sensor [m] (NaN for the others, whose sensors
//!   draw nothing), a leg's true stroke; every cylinder's chamber pressures [Pa].
//! - **write**: the valve commands [V] — a ram's from its controller (one driven from outside
//!   keeps what [`FaceSim::set_ram_command`] wrote), a leg's set / lower / lock command;
//!   a frozen support takes none.
//! - **advance**: the rams' true errors for the metrics, every simulated cylinder's chambers
//!   and forces over Δt, the synchronisation metric, the conveyor's drive frames, one rapier
//!   step.
//!
//! Arming is a no-op: a simulated valve is live.

use super::modes::Mode;
use super::timing::StepPhase;
use super::{FaceSim, RamDriver, Restart};
use crate::backend::{Backend, BackendError, PlantTruth, Readings};
use crate::control::{Demands, NoDemands};
use crate::face::cycle::snake_reference;
use crate::scenario::ControllerKind;
use std::time::Instant;

impl FaceSim {
    /// One physics step through the run loop's phases: **read** → **control** (the rams'
    /// controllers in one [`crate::control::ControlGroup`]) → **actuate** (write) → **integrate** (advance).
    pub fn step(&mut self) {
        let t_s = self.time_s();
        let dt = self.cfg.physics_dt_s;
        let mut controllers = std::mem::take(&mut self.controllers);
        let mut group = std::mem::take(&mut self.control);
        let mut readings = std::mem::take(&mut self.readings);
        let stepped = self.read(t_s, &mut readings).and_then(|()| {
            let start = Instant::now();
            self.build_move_controllers(&mut controllers);
            crate::sim::control(
                &mut group,
                &mut controllers,
                self,
                &NoDemands,
                &readings,
                t_s,
                f64::INFINITY,
            );
            let actuated = crate::sim::actuate(self, &group, &mut controllers);
            self.timing.add(StepPhase::Control, start.elapsed());
            actuated?;
            self.advance(t_s, dt)
        });
        let (simulated, push_only) = self.modes.iter().fold((0, 0), |(s, p), m| match m {
            Mode::Frozen => (s, p),
            Mode::PushOnly => (s + 1, p + 1),
            Mode::Full => (s + 1, p),
        });
        self.timing.count_step(simulated, push_only);
        if self.step % super::timing::WORLD_SAMPLE_STEPS == 0 {
            let w = &self.face.world;
            let active = w.islands.active_bodies().count();
            self.timing
                .sample_world(active, w.narrow_phase.contact_pairs().count());
        }
        if let Err(e) = stepped {
            self.events.push(format!("{t_s:.3} s: step failed: {e}"));
        }
        self.controllers = controllers;
        self.control = group;
        self.readings = readings;
    }

    /// A ram that starts a move gets a new controller of its kind whose model assumes what
    /// the move moves (see [`FaceSim::pull_model`], [`FaceSim::push_model`]); the loop then
    /// resets it to the ram's stroke, as it would any restarted controller.
    fn build_move_controllers(&mut self, controllers: &mut [Box<dyn crate::control::Controller>]) {
        for (i, c) in controllers.iter_mut().enumerate() {
            if let Some(Some(Restart { model, .. })) = self.restarts.get(i) {
                *c = self.cfg.rams.build_controller_for_load(
                    self.controller_kinds[i],
                    model.mass_kg,
                    model.coulomb_load_n,
                );
            }
        }
    }

    /// The number of the face's cylinders: rams and legs.
    fn cylinder_count(&self) -> usize {
        3 * self.cfg.supports
    }
}

impl Backend for FaceSim {
    fn describe(&self) -> String {
        format!("face twin ({} supports)", self.cfg.supports)
    }

    fn cylinders(&self) -> usize {
        self.cylinder_count()
    }

    fn arm(&mut self) -> Result<(), BackendError> {
        Ok(())
    }

    fn disarm(&mut self) -> Result<(), BackendError> {
        Ok(())
    }

    fn read(&mut self, t_s: f64, readings: &mut Readings) -> Result<(), BackendError> {
        let start = Instant::now();
        self.sequence(t_s);
        let sequenced = Instant::now();
        self.timing.add(StepPhase::Sequencing, sequenced - start);
        let want = self.desired_modes();
        self.apply_modes(&want);
        self.update_grips(t_s);
        let moded = Instant::now();
        self.timing.add(StepPhase::Modes, moded - sequenced);
        let n = self.cfg.supports;
        if readings.positions_m.len() != self.cylinder_count() {
            *readings = Readings::new(self.cylinder_count());
        }
        readings.t_s = t_s;
        for i in 0..n {
            self.references[i] = self.reference(i, t_s);
            // a ram's stroke is read only where it is under position control
            readings.positions_m[i] = if self.references[i].is_some() {
                let q_m = self.face.supports[i].ram.state(&self.face.world.bodies).q_m;
                self.sensors[i].measure(q_m)
            } else {
                f64::NAN
            };
            readings.pressures[i] = Some(self.rams[i].pressures);
            // a frozen support's legs stand still: their strokes are formed once per freeze
            let legs_q_m = match (self.modes[i], self.frozen_leg_q_m[i]) {
                (Mode::Frozen, Some(q_m)) => q_m,
                (mode, _) => {
                    let legs = self.leg_states(i);
                    let q_m = [legs[0].q_m, legs[1].q_m];
                    self.frozen_leg_q_m[i] = (mode == Mode::Frozen).then_some(q_m);
                    q_m
                }
            };
            for k in 0..2 {
                readings.positions_m[n + 2 * i + k] = legs_q_m[k];
                readings.pressures[n + 2 * i + k] = Some(self.legs[i][k].pressures);
            }
        }
        self.timing.add(StepPhase::Control, moded.elapsed());
        Ok(())
    }

    fn write(&mut self, commands_v: &[f64]) -> Result<(), BackendError> {
        let n = self.cfg.supports;
        if commands_v.len() != self.cylinder_count() {
            return Err(BackendError::Usage(format!(
                "{} commands for {} cylinders",
                commands_v.len(),
                self.cylinder_count()
            )));
        }
        self.written_v.clone_from_slice(commands_v);
        for i in 0..n {
            if self.modes[i] == Mode::Frozen {
                continue;
            }
            if self.drivers[i] == RamDriver::Face {
                self.ram_command_v[i] = commands_v[i];
            }
            self.leg_command_v[i] = [commands_v[n + 2 * i], commands_v[n + 2 * i + 1]];
        }
        Ok(())
    }

    fn applied_v(&self, i: usize) -> f64 {
        let n = self.cfg.supports;
        if i < n {
            self.ram_command_v[i]
        } else {
            self.leg_command_v
                .get((i - n) / 2)
                .map_or(0.0, |l| l[(i - n) % 2])
        }
    }

    fn accepted_v(&self, i: usize) -> f64 {
        self.written_v.get(i).copied().unwrap_or(0.0)
    }

    fn demands(&self) -> Option<&dyn Demands> {
        Some(self)
    }

    /// A ram's true stroke, its rate, its acceleration over the last step and its chamber
    /// pressures (the legs': none, they run open loop).
    fn truth(&self, i: usize, _t_s: f64) -> Option<PlantTruth> {
        if i >= self.cfg.supports {
            return None;
        }
        let (q_m, v_m_s) = self.ram_stroke(i);
        Some(PlantTruth {
            position_m: q_m,
            velocity_m_s: v_m_s,
            accel_m_s2: self.ram_accel_m_s2[i],
            pressures: self.rams[i].pressures,
            jerk_m_s3: f64::NAN,
        })
    }

    fn advance(&mut self, t_s: f64, period_s: f64) -> Result<(), BackendError> {
        let start = Instant::now();
        self.restarts.fill(None);
        self.record_ram_errors();
        self.record_legs(period_s);
        let recorded = Instant::now();
        self.apply_cylinder_forces(t_s);
        let forced = Instant::now();
        self.record_sync();
        let synced = Instant::now();
        self.timing
            .add(StepPhase::Metrics, (recorded - start) + (synced - forced));
        self.timing.add(StepPhase::Hydraulics, forced - recorded);
        let front = self.sequencer.front.sample(t_s + period_s);
        let (l, step) = (self.snake_length_m(), self.cfg.advance.step_m);
        let done = self.sequencer.cycles_done as f64 * step;
        self.face
            .move_drive_frames(|y| done + snake_reference(&front, y, l, step, 0.0).position_m);
        let roof = &self.roof;
        self.face.lower_roof(|i| roof.lowering_m(i, t_s + period_s));
        // the stroke rates before the step, then their change over it, for the rams whose
        // controller is given the truth (the ideal reference) and for no other
        let truth = |sim: &Self, i: usize| sim.controller_kinds[i] == ControllerKind::Ideal;
        for i in 0..self.cfg.supports {
            if truth(self, i) {
                self.ram_accel_m_s2[i] = self.ram_stroke(i).1;
            }
        }
        self.face.step();
        for i in 0..self.cfg.supports {
            if truth(self, i) {
                self.ram_accel_m_s2[i] = (self.ram_stroke(i).1 - self.ram_accel_m_s2[i]) / period_s;
            }
        }
        self.step += 1;
        self.timing.add(StepPhase::Physics, synced.elapsed());
        Ok(())
    }
}

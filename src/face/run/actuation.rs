//! Actuation (the **measure and control** and **actuate** phases of a step of Δt =
//! `physics_dt_s` [s]): the stroke q [m] of each ram under position control through its seeded
//! sensor, its controller in the face's [`ControlGroup`] (the one control phase every loop
//! uses) with the sequencer's reference ([`RamDemands`]); a ram driven from outside takes that
//! command (it writes it with [`FaceSim::set_ram_command`]). Then every simulated cylinder's valve and chambers over Δt at the hydraulic
//! sub-step (eqs 2–3), and its force F = A1·P1 − A2·P2 [N] (plus the ram's disturbance
//! A_i·sin(ωt + φ_i)) equal and opposite along its joint; the legs' valves open loop: the set
//! command until the set pressure, the lower command until the lowering distance, else closed.

use super::modes::Mode;
use super::sequencing::RamDemands;
use super::{FaceSim, RamDriver};
use crate::control::ControlGroup;
use crate::face::config::FaceScenario;
use crate::face::cycle::Phase;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Leg stroke offset: the leg cylinder's y = q_leg + this (q_leg ∈ [−0.7, 0.3] m).
const LEG_STROKE_OFFSET_M: f64 = 0.7;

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

impl FaceSim {
    /// Measure, control and apply every cylinder's force for the coming step.
    pub(super) fn actuate(&mut self, t_s: f64) {
        self.control_rams(t_s);
        self.record_ram_errors();
        self.apply_cylinder_forces(t_s);
        self.record_sync();
    }

    /// The **measure and control** phase: the rams under position control in one
    /// [`ControlGroup`] step; a ram driven from outside keeps the command it was given.
    fn control_rams(&mut self, t_s: f64) {
        let demands = RamDemands {
            cycles: &self.cycles,
            sequencer: &self.sequencer,
            face: &self.face,
            modes: &self.modes,
            drivers: &self.drivers,
            snake_length_m: self.cfg.advance.snake_supports as f64 * crate::face::world::PITCH_M,
        };
        let (sensors, face) = (&mut self.sensors, &self.face);
        self.control.step(
            &mut self.controllers,
            &demands,
            |i| sensors[i].measure(face.supports[i].ram.state(&face.world.bodies).q_m),
            t_s,
            f64::INFINITY,
        );
        for i in 0..self.cfg.supports {
            if self.modes[i] != Mode::Frozen && self.drivers[i] == RamDriver::Face {
                self.ram_command_v[i] = self.control.commands_v[i];
            }
        }
    }

    /// Each controlled ram's true error e = q − r [m], and the pulls' accumulated tracking.
    fn record_ram_errors(&mut self) {
        let ControlGroup { references, .. } = &self.control;
        for i in 0..self.cfg.supports {
            if self.modes[i] == Mode::Frozen {
                continue;
            }
            self.ram_error_m[i] = 0.0;
            let Some(r_now) = references[i] else {
                continue;
            };
            let q_m = self.face.supports[i].ram.state(&self.face.world.bodies).q_m;
            let e = q_m - r_now.position_m;
            self.ram_error_m[i] = e;
            if self.cycles[i].phase == Phase::Pulling {
                self.pull_stats[i].add(e);
            }
        }
    }

    /// The **actuate** phase: every simulated cylinder's chambers over the step and its force.
    fn apply_cylinder_forces(&mut self, t_s: f64) {
        let dt = self.cfg.physics_dt_s;
        let sub = self.cfg.hydraulic_substep_s;
        let legs_cfg = self.cfg.legs;
        for i in 0..self.cfg.supports {
            if self.modes[i] == Mode::Frozen {
                continue;
            }
            self.face.reset_forces(i);
            let ram = self.face.supports[i].ram.state(&self.face.world.bodies);
            let command = self.ram_command_v[i];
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
    }

    /// The synchronisation of the pulling groups: |e_i − e_(i−1)| of adjacent pulling supports.
    fn record_sync(&mut self) {
        for i in 1..self.cfg.supports {
            if self.cycles[i].phase == Phase::Pulling && self.cycles[i - 1].phase == Phase::Pulling
            {
                self.sync
                    .add((self.ram_error_m[i] - self.ram_error_m[i - 1]).abs());
            }
        }
    }
}

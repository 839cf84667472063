//! Actuation (the **actuate** phase of a step of Δt = `physics_dt_s` [s], after the loop's
//! control phase has written the valve commands; see [`super::backend`]): every simulated
//! cylinder's valve and chambers over Δt at the hydraulic sub-step (eqs 2–3), and its force
//! F = A1·P1 − A2·P2 [N] (plus the ram's disturbance A_i·sin(ωt + φ_i)) equal and opposite
//! along its joint; the legs' open-loop valve commands (set, lower, lock) that the face asks
//! of the loop; the rams' true tracking errors [m] for the metrics.

use super::modes::Mode;
use super::FaceSim;
use crate::face::config::FaceScenario;
use crate::face::cycle::Phase;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Leg stroke offset: the leg cylinder's y = q_leg + this (q_leg ∈ [−0.7, 0.3] m).
pub(super) const LEG_STROKE_OFFSET_M: f64 = 0.7;

/// How fast a leg's chambers' stroke is drawn to the joint's [s].
const LEG_STROKE_FOLLOW_S: f64 = 0.05;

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
    /// Leg `k` of support `i`'s valve command [V], open loop: the set command until the set
    /// pressure while setting, the lower command until the lowering distance while lowering,
    /// else closed (locked). Only a fully simulated support's legs move.
    pub(super) fn leg_valve_v(&self, i: usize, k: usize) -> f64 {
        if self.modes[i] != Mode::Full {
            return 0.0;
        }
        let legs_cfg = &self.cfg.legs;
        let p1 = self.legs[i][k].pressures.cap_pa;
        match self.cycles[i].phase {
            Phase::Setting if p1 < legs_cfg.set_pressure_pa => legs_cfg.set_command_v,
            Phase::Lowering
                if self.cycles[i].legs_at_lowering_m[k] - self.leg_states(i)[k].q_m
                    < legs_cfg.lower_distance_m =>
            {
                legs_cfg.lower_command_v
            }
            _ => 0.0,
        }
    }

    /// Each controlled ram's true error e = q − r [m] against the reference of this step's
    /// read, and the moves' accumulated tracking.
    pub(super) fn record_ram_errors(&mut self) {
        for i in 0..self.cfg.supports {
            if self.modes[i] == Mode::Frozen {
                continue;
            }
            self.ram_error_m[i] = 0.0;
            let Some(r_now) = self.references[i] else {
                continue;
            };
            let q_m = self.face.supports[i].ram.state(&self.face.world.bodies).q_m;
            let e = q_m - r_now.position_m;
            self.ram_error_m[i] = e;
            let c = &self.cycles[i];
            match c.phase {
                _ if c.corrections > 0 => self.correction_stats[i].add(e),
                Phase::Pulling => self.pull_stats[i].tracking.add(e),
                Phase::Pushing => self.push_stats[i].add(e),
                _ => {}
            }
        }
    }

    /// The **actuate** phase: every simulated cylinder's chambers over the step and its force.
    pub(super) fn apply_cylinder_forces(&mut self, t_s: f64) {
        let dt = self.cfg.physics_dt_s;
        let sub = self.cfg.hydraulic_substep_s;
        let follow = self.roof.moves();
        for i in 0..self.cfg.supports {
            if self.modes[i] == Mode::Frozen {
                self.leg_chamber_q_m[i] = [None; 2];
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
                self.leg_chamber_q_m[i] = [None; 2];
                continue;
            }
            let legs = self.leg_states(i);
            for k in 0..2 {
                let u = self.leg_command_v[i][k];
                // Under a converging roof the chambers follow the stroke the leg really
                // makes: the solver's joint stabilisation moves the bodies by more than ∫ẏ dt
                // (3 % of a locked leg's closure), and a locked leg's pressure is its oil's
                // compression, β·ΔV/V of that closure. The chambers' own stroke y_c is drawn
                // towards the joint's q over LEG_STROKE_FOLLOW_S, ẏ_c = ẏ + (q − y_c)/τ: a
                // correction of the drift that, unlike the last step's (q − q_prev)/Δt, adds no
                // delay to the oil spring's force. Under a still roof the chambers take q and
                // ẏ as they always did: the correction moved the default face's outcome (its
                // conveyor ended 36.8 mm off straight instead of 3.1 mm) for reasons not yet
                // understood.
                let q = legs[k].q_m;
                let (y, rate) = if follow {
                    let y_c = self.leg_chamber_q_m[i][k].unwrap_or(q);
                    let rate = legs[k].v_m_s + (q - y_c) / LEG_STROKE_FOLLOW_S;
                    self.leg_chamber_q_m[i][k] = Some(y_c + rate * dt);
                    (y_c, rate)
                } else {
                    self.leg_chamber_q_m[i][k] = None;
                    (q, legs[k].v_m_s)
                };
                let f = self.legs[i][k].advance(y + LEG_STROKE_OFFSET_M, rate, u, dt, sub);
                let stroke = self.face.supports[i].legs[k];
                stroke.apply(&mut self.face.world.bodies, &legs[k], f);
            }
        }
    }

    /// The synchronisation of the supports moved together: |e_i − e_(i−1)| of adjacent
    /// supports both in their main pull, or both in their main push (a correction move is
    /// one support's own).
    pub(super) fn record_sync(&mut self) {
        for i in 1..self.cfg.supports {
            let (a, b) = (&self.cycles[i], &self.cycles[i - 1]);
            if a.phase != b.phase || a.corrections > 0 || b.corrections > 0 {
                continue;
            }
            let d = (self.ram_error_m[i] - self.ram_error_m[i - 1]).abs();
            match a.phase {
                Phase::Pulling => self.sync.add(d),
                Phase::Pushing => self.push_sync.add(d),
                _ => {}
            }
        }
    }
}

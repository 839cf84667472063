//! Which supports the solver simulates (the **simulate** phase of a step, before the grips):
//! frozen far from any activity, fully simulated around it, or only the pushed pan and its
//! rod and push bar.

use super::{FaceSim, RamDriver};
use crate::face::cycle::Phase;
use rapier3d::prelude::*;

/// How much of a support the solver simulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Mode {
    Frozen,
    PushOnly,
    Full,
}

impl FaceSim {
    pub(super) fn desired_modes(&self) -> Vec<Mode> {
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
            if matches!(c.phase, Phase::Lowering | Phase::Pulling)
                || self.drivers[i] != RamDriver::Face
            {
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

    pub(super) fn apply_modes(&mut self, want: &[Mode]) {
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
}

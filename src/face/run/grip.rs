//! Base grip (the **grip** phase of a step, after the modes and before the actuation): the
//! floor's static friction under each base, drawn per support, and the grip that holds a
//! standing base until the horizontal force on it exceeds μ·N [N] (N = the support's weight
//! plus its legs' set force).

use super::modes::Mode;
use super::FaceSim;
use crate::face::config::{FaceScenario, FrictionDistribution};
use crate::face::cycle::Phase;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

/// Shortest time between two "slipped" events of one support [s].
const SLIP_EVENT_INTERVAL_S: f64 = 1.0;

/// Draw the floor friction under each base.
pub fn draw_friction(cfg: &FaceScenario) -> Vec<f64> {
    let mut rng = StdRng::seed_from_u64(cfg.seed ^ 0xF1C7_10A5);
    let normal = Normal::new(0.0, cfg.friction_spread.max(1e-12)).ok();
    (0..cfg.supports)
        .map(|_| match cfg.friction_distribution {
            FrictionDistribution::Uniform => {
                if cfg.friction_spread > 0.0 {
                    cfg.friction_mean + rng.random_range(-cfg.friction_spread..=cfg.friction_spread)
                } else {
                    cfg.friction_mean
                }
            }
            FrictionDistribution::Normal => {
                (cfg.friction_mean + normal.map_or(0.0, |n| n.sample(&mut rng))).clamp(0.05, 1.5)
            }
        })
        .collect()
}

impl FaceSim {
    /// Static friction of the bases (see [`FaceWorld::set_grip`]): a standing support — set,
    /// setting, pushing its pan, or with its legs coming down (its ram may pre-load the pull;
    /// on rapier's soft contacts alone the base crept up to 6 mm under that) — is gripped
    /// unless the horizontal force on its grip exceeded μ·N in the last step, in which case it
    /// slides until its base is (nearly) at rest again.
    pub(super) fn update_grips(&mut self, t_s: f64) {
        for i in 0..self.cfg.supports {
            if self.modes[i] != Mode::Full {
                self.gripped[i] = false;
                continue;
            }
            if self.gripped[i] {
                let legs: f64 = self.legs[i].iter().map(|l| l.force_n().max(0.0)).sum();
                let limit = self.friction[i] * (self.support_weight_n + legs);
                if self.face.grip_force_n(i) > limit {
                    self.slipping[i] = true;
                    // a base creeping at its limit slips and re-grips step after step: one
                    // event per second of it
                    if t_s - self.last_slip_event_s[i] >= SLIP_EVENT_INTERVAL_S {
                        self.last_slip_event_s[i] = t_s;
                        self.events.push(format!(
                            "{t_s:.3} s: support {i} slipped (static friction exceeded)"
                        ));
                    }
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
                Phase::Set | Phase::Setting | Phase::Lowering | Phase::Pushing
            );
            let want = standing && !self.slipping[i];
            if want != self.gripped[i] {
                self.face.set_grip(i, want);
                self.gripped[i] = want;
            }
        }
    }
}

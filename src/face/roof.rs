//! Roof convergence: how far the roof above each support has come down at time t [m].
//!
//! s_i(t) = c·t + Σ_events r_e·|[t_e, t_e + d_e] ∩ [0, t]|   for the supports i the event spans
//!
//! with c the steady convergence [m/s] and each periodic-weighting event e adding its own rate
//! r_e [m/s] over its length d_e [s] above a span of supports. The events are a seeded sequence:
//! the gaps between their starts are drawn uniformly in [½, 3⁄2]·interval, their centres
//! uniformly along the face. The roof above a support is a kinematic slab
//! ([`super::world::FaceWorld::lower_roof`]) that the set legs carry until they yield.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// `[roof.weighting]`: periodic weighting.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct WeightingConfig {
    /// Mean time between the starts of two events [s].
    pub interval_s: f64,
    /// How long each event lasts [s].
    pub duration_s: f64,
    /// How many supports each event spans.
    pub span_supports: usize,
    /// The extra convergence during an event [m/s].
    pub rate_m_s: f64,
    /// The first event's start [s].
    pub first_s: f64,
}

/// One weighting event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightingEvent {
    /// Start [s].
    pub start_s: f64,
    /// Supports spanned, first and last (inclusive).
    pub supports: (usize, usize),
}

/// The roof's motion over a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RoofMotion {
    /// Steady convergence c [m/s].
    pub convergence_m_s: f64,
    /// Weighting, if any.
    pub weighting: Option<WeightingConfig>,
    /// The events, in order of start, up to the run's longest duration.
    pub events: Vec<WeightingEvent>,
}

impl RoofMotion {
    /// The motion of a face of `supports` supports over at most `horizon_s` [s], events drawn
    /// from `seed`.
    pub fn new(
        convergence_m_s: f64,
        weighting: Option<WeightingConfig>,
        supports: usize,
        horizon_s: f64,
        seed: u64,
    ) -> Self {
        let mut events = Vec::new();
        if let Some(w) = weighting {
            let mut rng = StdRng::seed_from_u64(seed ^ 0x5EA1_0F00_u64);
            let half = w.span_supports.saturating_sub(1) / 2;
            let mut t = w.first_s;
            while t < horizon_s && events.len() < MAX_EVENTS {
                let centre = rng.random_range(0..supports.max(1));
                let first = centre.saturating_sub(half);
                let last = (first + w.span_supports.max(1) - 1).min(supports.saturating_sub(1));
                events.push(WeightingEvent {
                    start_s: t,
                    supports: (first, last),
                });
                t += w.interval_s * rng.random_range(0.5..=1.5);
            }
        }
        Self {
            convergence_m_s,
            weighting,
            events,
        }
    }

    /// Whether the roof moves at all.
    pub fn moves(&self) -> bool {
        self.convergence_m_s > 0.0 || !self.events.is_empty()
    }

    /// How far the roof above support `i` has come down at `t_s` [m].
    pub fn lowering_m(&self, i: usize, t_s: f64) -> f64 {
        let mut s = self.convergence_m_s * t_s.max(0.0);
        if let Some(w) = self.weighting {
            for e in &self.events {
                if e.start_s >= t_s {
                    break;
                }
                if (e.supports.0..=e.supports.1).contains(&i) {
                    s += w.rate_m_s * (t_s - e.start_s).min(w.duration_s);
                }
            }
        }
        s
    }
}

/// At most this many weighting events are drawn (a run of a day at one event a minute).
pub const MAX_EVENTS: usize = 10_000;

#[cfg(test)]
mod tests {
    use super::*;

    /// Steady convergence alone: c·t everywhere; an event adds r·d over its span only, and the
    /// same seed draws the same events.
    #[test]
    fn lowering_adds_the_events_over_their_span() {
        let c = 1e-5;
        let w = WeightingConfig {
            interval_s: 100.0,
            duration_s: 10.0,
            span_supports: 3,
            rate_m_s: 1e-4,
            first_s: 5.0,
        };
        let m = RoofMotion::new(c, Some(w), 20, 50.0, 7);
        assert_eq!(m.events.len(), 1);
        let e = m.events[0];
        assert_eq!(e.supports.1 - e.supports.0 + 1, 3.min(20 - e.supports.0));
        let inside = e.supports.0;
        let outside = (e.supports.1 + 2) % 20;
        assert!((m.lowering_m(outside, 40.0) - c * 40.0).abs() < 1e-15);
        assert!((m.lowering_m(inside, 40.0) - (c * 40.0 + 1e-4 * 10.0)).abs() < 1e-15);
        assert!((m.lowering_m(inside, 10.0) - (c * 10.0 + 1e-4 * 5.0)).abs() < 1e-15);
        assert_eq!(m, RoofMotion::new(c, Some(w), 20, 50.0, 7));
    }
}

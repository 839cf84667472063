//! The advance cycle of each support and the group sequencer that follows the shearer.
//!
//! Per support: **lower** the legs (valves open to retract until the canopy has come down by
//! the lowering distance) → **pull** the frame (the ram retracts by one step under PI or ROC
//! position control along a quintic or S-curve reference; the pan is held by the conveyor) →
//! **set** the legs (extend until both cap pressures reach the set pressure, then lock) →
//! later, **push** the conveyor (the ram extends back to one step in increments). With face
//! alignment on (`[alignment]`), a pull is followed by correction moves until the surveyed
//! base is on its line, and a push moves the pan by its surveyed distance to its line.
//!
//! Sequencer: groups of k adjacent supports start when the shearer is `trail` supports past the
//! group's far end and the previous group is set again, so a group's neighbours are always set.
//!
//! The conveyor is pushed in a snake behind the advanced supports. A push front F(t) moves
//! along the face (a quintic move of `push_duration` each time a group is set, up to that
//! group's far edge); every pan behind it is pushed to X_i = s·S((F − y_i)/L), with s the step,
//! L = `snake`·pitch and S(u) = 10u³ − 15u⁴ + 6u⁵ on [0, 1] — a smooth S-bend whose steepest
//! slope 1.875·s/L (0.6 m over 16 pans: 2.7°) stays inside the chain's ±3°. The front never
//! passes a support that has not been pulled, so no pan is pushed ahead of its support. After
//! the last group the front runs on by L so every pan completes its step.

use super::config::AdvanceConfig;
use crate::reference::{PointToPoint, ProfileShape};
use serde::Serialize;

/// Where a support is in its cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Legs extending to the roof.
    Setting,
    /// Legs locked at set pressure; ram idle.
    Set,
    /// Legs retracting.
    Lowering,
    /// Ram retracting: the support is pulled forward.
    Pulling,
    /// Ram extending: the pan is pushed forward (support set).
    Pushing,
}

impl Phase {
    /// Label for logs.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Setting => "setting",
            Self::Set => "set",
            Self::Lowering => "lowering",
            Self::Pulling => "pulling",
            Self::Pushing => "pushing",
        }
    }
}

/// One support's cycle state.
#[derive(Debug, Clone)]
pub struct SupportCycle {
    /// Current phase.
    pub phase: Phase,
    /// When it began [s].
    pub since_s: f64,
    /// Leg strokes when the lowering began [m].
    pub legs_at_lowering_m: [f64; 2],
    /// The ram's reference during a pull or push.
    pub reference: Option<PointToPoint>,
    /// Pulls done.
    pub pulls: usize,
    /// Ram stroke when its pull ended: the push starts from here [m].
    pub pulled_stroke_m: f64,
    /// Whether the pan has been pushed home in the current cycle.
    pub pushed_this_cycle: bool,
    /// Whether the support has been pulled in the current cycle.
    pub advanced_this_cycle: bool,
    /// Alignment correction moves after the current cycle's pull.
    pub corrections: usize,
    /// Ram stroke the push starts from [m].
    pub push_from_m: f64,
    /// Ram extension of the push [m] (one step, or the surveyed distance to the line).
    pub push_m: f64,
}

impl SupportCycle {
    /// A support about to be set against the roof.
    pub fn new() -> Self {
        Self {
            phase: Phase::Setting,
            since_s: 0.0,
            legs_at_lowering_m: [0.0; 2],
            reference: None,
            pulls: 0,
            pulled_stroke_m: 0.0,
            pushed_this_cycle: false,
            advanced_this_cycle: false,
            corrections: 0,
            push_from_m: 0.0,
            push_m: 0.0,
        }
    }

    /// Enter `phase` at `t_s`.
    pub fn enter(&mut self, phase: Phase, t_s: f64) {
        self.phase = phase;
        self.since_s = t_s;
    }

    /// True when the support is moving or about to: its bodies must be simulated.
    pub fn is_busy(&self) -> bool {
        self.phase != Phase::Set
    }
}

impl Default for SupportCycle {
    fn default() -> Self {
        Self::new()
    }
}

/// A ram move of `stroke_m` from `from_m`, starting at `t_s`, shaped as configured.
pub fn ram_move(
    cfg: &AdvanceConfig,
    from_m: f64,
    stroke_m: f64,
    duration_s: f64,
    t_s: f64,
) -> PointToPoint {
    let shape = if cfg.s_curve {
        ProfileShape::SCurve {
            accel_fraction: 0.3,
            jerk_fraction: 0.25,
        }
    } else {
        ProfileShape::Quintic
    };
    PointToPoint::new(from_m, stroke_m, t_s, duration_s, shape)
}

/// The sequencer's state for the current cycle.
#[derive(Debug, Clone)]
pub struct Sequencer {
    /// Groups of support indices, in advance order.
    pub groups: Vec<Vec<usize>>,
    /// Next group to start.
    pub next_group: usize,
    /// The group now advancing.
    pub active_group: Option<usize>,
    /// The push front's current move along the face (y [m] against time).
    pub front: PointToPoint,
    /// Where the front is to go next [m].
    pub front_target_m: f64,
    /// When the cycle (the shearer's pass) began [s].
    pub cycle_start_s: f64,
    /// Cycles finished.
    pub cycles_done: usize,
}

impl Sequencer {
    /// Groups of `group_size` adjacent supports between `first` and `last`.
    pub fn new(cfg: &AdvanceConfig, start_s: f64, front_start_m: f64) -> Self {
        let ids: Vec<usize> = (cfg.first_support..=cfg.last_support).collect();
        Self {
            groups: ids.chunks(cfg.group_size).map(|c| c.to_vec()).collect(),
            next_group: 0,
            active_group: None,
            front: PointToPoint::new(front_start_m, 0.0, 0.0, 1.0, ProfileShape::Quintic),
            front_target_m: front_start_m,
            cycle_start_s: start_s,
            cycles_done: 0,
        }
    }

    /// Whether the front has stopped at its target.
    pub fn front_idle(&self, t_s: f64) -> bool {
        t_s >= self.front.start_s + self.front.duration_s
    }

    /// Start the next front move if one is due: `duration_s` per `unit_m` of travel (a group's
    /// width), so the front never runs faster than it does behind a group.
    pub fn advance_front(&mut self, t_s: f64, duration_s: f64, unit_m: f64) {
        let at = self.front.sample(t_s).position_m;
        let travel = self.front_target_m - at;
        if self.front_idle(t_s) && travel > 1e-9 {
            let d = duration_s * (travel / unit_m).max(1.0);
            self.front = PointToPoint::new(at, travel, t_s, d, ProfileShape::Quintic);
        }
    }

    /// Shearer position along the face at `t_s`, as a support index (fractional).
    pub fn shearer_support(&self, cfg: &AdvanceConfig, t_s: f64, pitch_m: f64) -> f64 {
        cfg.first_support as f64
            + cfg.shearer_speed_m_s * (t_s - self.cycle_start_s).max(0.0) / pitch_m
    }
}

/// The snake's push reference for a pan at `y_m`: the ram stroke and its derivatives, from the
/// front's position and derivatives (chain rule through S).
pub fn snake_reference(
    front: &crate::reference::ReferenceSample,
    y_m: f64,
    snake_length_m: f64,
    step_m: f64,
    from_m: f64,
) -> crate::reference::ReferenceSample {
    let l = snake_length_m;
    let u = (front.position_m - y_m) / l;
    let mut r = crate::reference::ReferenceSample {
        position_m: from_m,
        ..Default::default()
    };
    if u <= 0.0 {
        return r;
    }
    if u >= 1.0 {
        r.position_m = from_m + step_m;
        return r;
    }
    let (u2, u3) = (u * u, u * u * u);
    let s0 = 10.0 * u3 - 15.0 * u2 * u2 + 6.0 * u3 * u2;
    let s1 = 30.0 * u2 - 60.0 * u3 + 30.0 * u2 * u2;
    let s2 = 60.0 * u - 180.0 * u2 + 120.0 * u3;
    let s3 = 60.0 - 360.0 * u + 360.0 * u2;
    let (v, a, j) = (
        front.velocity_m_s / l,
        front.acceleration_m_s2 / l,
        front.jerk_m_s3 / l,
    );
    r.position_m = from_m + step_m * s0;
    r.velocity_m_s = step_m * s1 * v;
    r.acceleration_m_s2 = step_m * (s2 * v * v + s1 * a);
    r.jerk_m_s3 = step_m * (s3 * v * v * v + 3.0 * s2 * v * a + s1 * j);
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snake_reference_derivatives_are_consistent() {
        let front = PointToPoint::new(-3.0, 12.0, 0.0, 4.0, ProfileShape::Quintic);
        let h = 1e-5;
        for k in 1..400 {
            let t = 4.0 * k as f64 / 400.0;
            let at = |t: f64| snake_reference(&front.sample(t), 1.5, 24.0, 0.6, 0.01);
            let (a, b, c) = (at(t - h), at(t), at(t + h));
            assert!(((c.position_m - a.position_m) / (2.0 * h) - b.velocity_m_s).abs() < 1e-7);
            assert!(
                ((c.velocity_m_s - a.velocity_m_s) / (2.0 * h) - b.acceleration_m_s2).abs() < 1e-6
            );
        }
    }
}

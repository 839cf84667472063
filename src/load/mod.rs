//! External loads on a cylinder rod: floor friction and a time-varying disturbance force (the
//! paper's F_d1, F_d2 of Section 4).
//!
//! Sign convention: the paper writes m·ÿ = A1P1 − A2P2 − b·ẏ + F_d but means the friction to
//! oppose motion (d1 = −F_d/m). We apply the force that *acts on the rod*:
//!
//! F_load(t, ẏ) = −F_c·tanh(ẏ/v_s) + A·sin(ω·t + φ)
//!
//! so the paper's F_d1 = 10 000·tanh(ẏ/0.02) − 3000·sin(πt) is `F_c = 10 000, v_s = 0.02,
//! A = 3000, ω = π, φ = 0` here (F_load = −F_d).

use crate::math::sin_cos;
use serde::Serialize;

/// Coulomb-like friction smoothed by tanh plus a sinusoidal disturbance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrictionLoad {
    /// Friction level F_c [N] (> 0 opposes motion).
    pub friction_n: f64,
    /// Velocity scale v_s of the tanh smoothing [m/s].
    pub friction_velocity_m_s: f64,
    /// Disturbance amplitude A [N].
    pub disturbance_amplitude_n: f64,
    /// Disturbance angular frequency ω [rad/s].
    pub disturbance_frequency_rad_s: f64,
    /// Disturbance phase φ [rad].
    pub disturbance_phase_rad: f64,
}

/// tanh(x) through one exponential: sign(x)·(1 − e^{−2|x|})/(1 + e^{−2|x|}) (exact to rounding,
/// about twice as fast as the library tanh).
#[inline]
pub fn fast_tanh(x: f64) -> f64 {
    let e = crate::math::exp(-2.0 * x.abs());
    ((1.0 - e) / (1.0 + e)).copysign(x)
}

/// The load at one instant (velocity ẏ, time t) with the parts of its rate of change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadSample {
    /// −F_c·tanh(ẏ/v_s) [N].
    pub friction_n: f64,
    /// A·sin(ωt + φ) [N].
    pub disturbance_n: f64,
    /// ∂F/∂ẏ = −F_c·(1 − tanh²(ẏ/v_s))/v_s [N·s/m].
    pub velocity_slope_n_s_per_m: f64,
    /// ∂F/∂t = A·ω·cos(ωt + φ) [N/s].
    pub time_rate_n_s: f64,
}

impl LoadSample {
    /// dF/dt along a trajectory with acceleration `a_m_s2` [N/s].
    #[inline]
    pub fn rate_n_s(&self, a_m_s2: f64) -> f64 {
        self.velocity_slope_n_s_per_m * a_m_s2 + self.time_rate_n_s
    }
}

/// The disturbance A·sin(ωt + φ) sampled at t_0 + (i + ½)·h, i = 0, 1, …, by rotating a phasor:
/// one sin/cos per control period instead of one per sub-step.
#[derive(Debug, Clone, Copy)]
pub struct DisturbanceSampler {
    sin: f64,
    cos: f64,
    step_sin: f64,
    step_cos: f64,
    amplitude_n: f64,
}

impl DisturbanceSampler {
    /// Next sample [N].
    #[inline]
    pub fn next_n(&mut self) -> f64 {
        let value = self.amplitude_n * self.sin;
        let s = self.sin * self.step_cos + self.cos * self.step_sin;
        self.cos = self.cos * self.step_cos - self.sin * self.step_sin;
        self.sin = s;
        value
    }
}

impl FrictionLoad {
    /// No load at all.
    pub fn none() -> Self {
        Self {
            friction_n: 0.0,
            friction_velocity_m_s: 0.02,
            disturbance_amplitude_n: 0.0,
            disturbance_frequency_rad_s: 0.0,
            disturbance_phase_rad: 0.0,
        }
    }

    /// Friction force −F_c·tanh(ẏ/v_s) [N].
    #[inline]
    pub fn friction_force_n(&self, v_m_s: f64) -> f64 {
        -self.friction_n * fast_tanh(v_m_s / self.friction_velocity_m_s)
    }

    /// Disturbance force A·sin(ωt + φ) [N].
    #[inline]
    pub fn disturbance_force_n(&self, t_s: f64) -> f64 {
        self.disturbance_amplitude_n
            * sin_cos(self.disturbance_frequency_rad_s * t_s + self.disturbance_phase_rad).0
    }

    /// Total force on the rod [N].
    pub fn force_n(&self, t_s: f64, v_m_s: f64) -> f64 {
        self.friction_force_n(v_m_s) + self.disturbance_force_n(t_s)
    }

    /// The friction and disturbance at time `t_s` and velocity `v_m_s`, with the slopes of
    /// [`Self::force_rate_n_s`], from one tanh and one sin/cos.
    pub fn sample(&self, t_s: f64, v_m_s: f64) -> LoadSample {
        let th = fast_tanh(v_m_s / self.friction_velocity_m_s);
        let w = self.disturbance_frequency_rad_s;
        let (sin, cos) = sin_cos(w * t_s + self.disturbance_phase_rad);
        LoadSample {
            friction_n: -self.friction_n * th,
            disturbance_n: self.disturbance_amplitude_n * sin,
            velocity_slope_n_s_per_m: -self.friction_n * (1.0 - th * th)
                / self.friction_velocity_m_s,
            time_rate_n_s: self.disturbance_amplitude_n * w * cos,
        }
    }

    /// dF/dt along a trajectory with acceleration `a_m_s2` [N/s].
    pub fn force_rate_n_s(&self, t_s: f64, v_m_s: f64, a_m_s2: f64) -> f64 {
        let th = fast_tanh(v_m_s / self.friction_velocity_m_s);
        let friction_rate =
            -self.friction_n * (1.0 - th * th) * a_m_s2 / self.friction_velocity_m_s;
        let w = self.disturbance_frequency_rad_s;
        friction_rate
            + self.disturbance_amplitude_n * w * sin_cos(w * t_s + self.disturbance_phase_rad).1
    }

    /// Disturbance samples at the midpoints of sub-steps of `h_s` starting at `t0_s`.
    pub fn disturbance_sampler(&self, t0_s: f64, h_s: f64) -> DisturbanceSampler {
        self.disturbance_sampler_with(t0_s, h_s, self.disturbance_rotation(h_s))
    }

    /// (sin ω·h, cos ω·h): the phasor's rotation per sub-step of `h_s`, fixed for a run, so a
    /// caller may keep it for [`Self::disturbance_sampler_with`].
    pub fn disturbance_rotation(&self, h_s: f64) -> (f64, f64) {
        sin_cos(self.disturbance_frequency_rad_s * h_s)
    }

    /// [`Self::disturbance_sampler`] with the rotation per sub-step given.
    pub fn disturbance_sampler_with(
        &self,
        t0_s: f64,
        h_s: f64,
        (step_sin, step_cos): (f64, f64),
    ) -> DisturbanceSampler {
        let w = self.disturbance_frequency_rad_s;
        let (sin, cos) = sin_cos(w * (t0_s + 0.5 * h_s) + self.disturbance_phase_rad);
        DisturbanceSampler {
            sin,
            cos,
            step_sin,
            step_cos,
            amplitude_n: self.disturbance_amplitude_n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_tanh_matches_the_library() {
        for i in -400..=400 {
            let x = i as f64 * 0.05;
            assert!((fast_tanh(x) - x.tanh()).abs() < 2e-16 * 4.0, "x = {x}");
        }
    }

    #[test]
    fn sampler_matches_direct_evaluation() {
        let l = FrictionLoad {
            disturbance_amplitude_n: 3000.0,
            disturbance_frequency_rad_s: std::f64::consts::PI,
            disturbance_phase_rad: 0.3,
            ..FrictionLoad::none()
        };
        let mut s = l.disturbance_sampler(1.234, 1e-4);
        for i in 0..10_000 {
            let t = 1.234 + (i as f64 + 0.5) * 1e-4;
            assert!((s.next_n() - l.disturbance_force_n(t)).abs() < 1e-6);
        }
    }
}

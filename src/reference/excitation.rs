//! An identification run's reference: a staircase of smooth steps in both directions with a
//! multisine on top, for `facetwin calibrate` (the scenario `paper-rig-excitation.toml`). The
//! steps make the valve pass through its dead band in both directions and hold the rod still
//! (breakaway), the multisine shakes it over a band of frequencies (lag, damping, gains).
//!
//! With τ = t − t_0 in [0, T]:
//!
//! y_d(τ) = y_c + S(τ) + e(τ)·Σ_i a·sin(2π·f_i·τ + φ_i)
//!
//! - S: the staircase, 0 → s_1 → s_2 → … every `step_period_s`, each move a quintic of
//!   `step_move_s` (zero velocity and acceleration at both ends);
//! - e: the multisine's envelope, a quintic ramp from 0 to 1 over `ramp_s`, held, and back to
//!   0 over the last `ramp_s`, so y_d and its first two derivatives are continuous;
//! - φ_i: Schroeder phases −π·i·(i − 1)/N for a low crest factor.
//!
//! Before t_0 and after t_0 + T the reference rests at y_c + S(T).

use super::ReferenceSample;
use serde::Serialize;
use std::f64::consts::{PI, TAU};

/// The excitation signal's settings (see the module doc).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Excitation {
    /// Start t_0 [s].
    pub start_s: f64,
    /// Duration T [s].
    pub duration_s: f64,
    /// Centre y_c [m].
    pub centre_m: f64,
    /// The staircase's levels s_i, offsets from the centre [m].
    pub step_levels_m: Vec<f64>,
    /// Time from one step's start to the next [s].
    pub step_period_s: f64,
    /// Duration of each step's quintic move [s].
    pub step_move_s: f64,
    /// Amplitude a of each tone [m].
    pub tone_amplitude_m: f64,
    /// The tones' frequencies f_i [Hz].
    pub tone_frequencies_hz: Vec<f64>,
    /// The envelope's ramp [s].
    pub ramp_s: f64,
}

/// A quintic smooth step s(x) = 10x³ − 15x⁴ + 6x⁵ on [0, 1] and its first three derivatives
/// in x.
fn smooth_step(x: f64) -> [f64; 4] {
    if x <= 0.0 {
        return [0.0; 4];
    }
    if x >= 1.0 {
        return [1.0, 0.0, 0.0, 0.0];
    }
    let (x2, x3) = (x * x, x * x * x);
    [
        10.0 * x3 - 15.0 * x2 * x2 + 6.0 * x3 * x2,
        30.0 * x2 - 60.0 * x3 + 30.0 * x2 * x2,
        60.0 * x - 180.0 * x2 + 120.0 * x3,
        60.0 - 360.0 * x + 360.0 * x2,
    ]
}

impl Excitation {
    /// The largest excursion of y_d from the centre, below and above [m] (a bound: the
    /// tones' amplitudes summed).
    pub fn excursion_m(&self) -> (f64, f64) {
        let tones = self.tone_amplitude_m.abs() * self.tone_frequencies_hz.len() as f64;
        let lo = self.step_levels_m.iter().copied().fold(0.0, f64::min);
        let hi = self.step_levels_m.iter().copied().fold(0.0, f64::max);
        (lo - tones, hi + tones)
    }

    /// The staircase's level after its last step [m].
    pub fn final_offset_m(&self) -> f64 {
        self.step_levels_m.last().copied().unwrap_or(0.0)
    }

    /// S(τ) and its derivatives.
    fn staircase(&self, tau_s: f64) -> [f64; 4] {
        let mut out = [0.0; 4];
        let mut from = 0.0;
        for (i, &to) in self.step_levels_m.iter().enumerate() {
            let t0 = i as f64 * self.step_period_s;
            let m = self.step_move_s;
            let s = smooth_step((tau_s - t0) / m);
            let h = to - from;
            out[0] += h * s[0];
            out[1] += h * s[1] / m;
            out[2] += h * s[2] / (m * m);
            out[3] += h * s[3] / (m * m * m);
            from = to;
        }
        out
    }

    /// e(τ) and its derivatives.
    fn envelope(&self, tau_s: f64) -> [f64; 4] {
        let r = self.ramp_s;
        let up = smooth_step(tau_s / r);
        let down = smooth_step((self.duration_s - tau_s) / r);
        // e = up·down; the two ramps never overlap when T ≥ 2r (validated), so one is 1
        if tau_s < 0.5 * self.duration_s {
            [up[0], up[1] / r, up[2] / (r * r), up[3] / (r * r * r)]
        } else {
            [
                down[0],
                -down[1] / r,
                down[2] / (r * r),
                -down[3] / (r * r * r),
            ]
        }
    }

    /// The multisine M(τ) and its derivatives.
    fn multisine(&self, tau_s: f64) -> [f64; 4] {
        let n = self.tone_frequencies_hz.len() as f64;
        let mut out = [0.0; 4];
        for (i, &f) in self.tone_frequencies_hz.iter().enumerate() {
            let k = (i + 1) as f64;
            let phase = -PI * k * (k - 1.0) / n;
            let w = TAU * f;
            let (s, c) = (w * tau_s + phase).sin_cos();
            let a = self.tone_amplitude_m;
            out[0] += a * s;
            out[1] += a * w * c;
            out[2] -= a * w * w * s;
            out[3] -= a * w * w * w * c;
        }
        out
    }

    /// y_d and its derivatives at `t_s`.
    pub fn sample(&self, t_s: f64) -> ReferenceSample {
        let tau = (t_s - self.start_s).clamp(0.0, self.duration_s);
        let s = self.staircase(tau);
        let inside = t_s > self.start_s && t_s < self.start_s + self.duration_s;
        let (e, m) = if inside {
            (self.envelope(tau), self.multisine(tau))
        } else {
            ([0.0; 4], [0.0; 4])
        };
        let ds = |k: usize| if inside { s[k] } else { 0.0 };
        ReferenceSample {
            position_m: self.centre_m + s[0] + e[0] * m[0],
            velocity_m_s: ds(1) + e[1] * m[0] + e[0] * m[1],
            acceleration_m_s2: ds(2) + e[2] * m[0] + 2.0 * e[1] * m[1] + e[0] * m[2],
            jerk_m_s3: ds(3) + e[3] * m[0] + 3.0 * e[2] * m[1] + 3.0 * e[1] * m[2] + e[0] * m[3],
        }
    }

    /// A bound on |ẏ_d| [m/s]: the steepest step plus the tones at full envelope.
    pub fn peak_velocity_m_s(&self) -> f64 {
        let mut from: f64 = 0.0;
        let mut steepest: f64 = 0.0;
        for &to in &self.step_levels_m {
            steepest = steepest.max((to - from).abs());
            from = to;
        }
        1.875 * steepest / self.step_move_s
            + self
                .tone_frequencies_hz
                .iter()
                .map(|f| TAU * f * self.tone_amplitude_m.abs())
                .sum::<f64>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn excitation() -> Excitation {
        Excitation {
            start_s: 0.5,
            duration_s: 12.0,
            centre_m: 0.15,
            step_levels_m: vec![0.06, -0.06, 0.03, -0.03, 0.0],
            step_period_s: 2.4,
            step_move_s: 0.8,
            tone_amplitude_m: 0.002,
            tone_frequencies_hz: vec![0.3, 0.7, 1.3, 2.9],
            ramp_s: 0.5,
        }
    }

    #[test]
    fn derivatives_are_consistent_and_the_signal_stays_in_its_excursion() {
        let e = excitation();
        let (lo, hi) = e.excursion_m();
        let h = 1e-6;
        for k in 1..4000 {
            // off the grid of step and ramp boundaries (multiples of 0.1 s), where the
            // quintic's jerk jumps
            let t = e.start_s + e.duration_s * (k as f64 + 0.37) / 4000.0;
            let (a, b, c) = (e.sample(t - h), e.sample(t), e.sample(t + h));
            assert!((b.position_m - e.centre_m) >= lo - 1e-12);
            assert!((b.position_m - e.centre_m) <= hi + 1e-12);
            let dv = (c.position_m - a.position_m) / (2.0 * h);
            let da = (c.velocity_m_s - a.velocity_m_s) / (2.0 * h);
            let dj = (c.acceleration_m_s2 - a.acceleration_m_s2) / (2.0 * h);
            assert!((dv - b.velocity_m_s).abs() < 1e-6, "velocity at {t}");
            assert!(
                (da - b.acceleration_m_s2).abs() < 1e-4,
                "acceleration at {t}"
            );
            assert!((dj - b.jerk_m_s3).abs() < 2e-2, "jerk at {t}");
            assert!(b.velocity_m_s.abs() <= e.peak_velocity_m_s());
        }
        let end = e.sample(e.start_s + e.duration_s + 1.0);
        assert_eq!(end.position_m, e.centre_m);
        assert_eq!(end.velocity_m_s, 0.0);
        let before = e.sample(0.0);
        assert_eq!(before.position_m, e.centre_m);
    }
}

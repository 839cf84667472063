//! The servo valve as a real one behaves, between the D/A output and the metering edges: a
//! hysteresis (play) in the spool's positioning, an overlapped spool's dead band, and metering
//! edges whose flow gain differs between extension and retraction. Used by the plant's
//! realistic sub-step ([`super::imperfections`]); all off (zero, ratio 1) in the paper's cases.
//!
//! The chain, per sub-step, from the saturated command u [V]:
//! 1. **hysteresis** (a play operator of width H [V]): w ← clamp(w, u − H/2, u + H/2); w
//!    stays put while u moves inside the band and follows u at H/2 behind it otherwise;
//! 2. **lag** (the existing first-order τ of `plant.valve_time_constant_s`): x ← x + h/(τ + h)·(w − x);
//! 3. **dead band** (half-width d [V], an overlapped spool): u_e = sign(x)·max(|x| − d, 0);
//! 4. **flow gain**: Q = k·u_e·√Δp with k = k_t for u_e ≥ 0 (extension) and k = r·k_t for
//!    u_e < 0 (retraction), r = `retraction_gain_ratio`.
//!
//! So from rest (w = 0) a rising command opens the valve at u = d + H/2; falling back from a
//! large opening it closes at u = d − H/2 (below zero when H/2 > d).

use serde::Serialize;

/// Dead band, hysteresis and per-direction flow gain of the valve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ValveImperfections {
    /// Dead band half-width d [V] (0 = a critically lapped spool).
    pub dead_band_v: f64,
    /// Hysteresis width H [V] (0 = none).
    pub hysteresis_v: f64,
    /// Retraction flow gain over extension flow gain, r = k_ret/k_ext [-] (1 = symmetric).
    pub retraction_gain_ratio: f64,
}

impl Default for ValveImperfections {
    fn default() -> Self {
        Self::none()
    }
}

impl ValveImperfections {
    /// An ideal valve: no dead band, no hysteresis, the same gain both ways.
    pub const fn none() -> Self {
        Self {
            dead_band_v: 0.0,
            hysteresis_v: 0.0,
            retraction_gain_ratio: 1.0,
        }
    }

    /// Whether every setting is the ideal one.
    pub fn is_none(&self) -> bool {
        *self == Self::none()
    }

    /// The play operator's new output from its last output `w_v` and the command `u_v` [V].
    #[inline]
    pub fn hysteresis_output_v(&self, w_v: f64, u_v: f64) -> f64 {
        let half = 0.5 * self.hysteresis_v;
        w_v.clamp(u_v - half, u_v + half)
    }

    /// The effective opening after the dead band, u_e = sign(x)·max(|x| − d, 0) [V].
    #[inline]
    pub fn effective_opening_v(&self, opening_v: f64) -> f64 {
        (opening_v.abs() - self.dead_band_v)
            .max(0.0)
            .copysign(opening_v)
    }

    /// The flow gain for an effective opening `u_e_v` [V]: k_t·(1 or r) [m³/(s·V·√Pa)].
    #[inline]
    pub fn gain_m3_per_s_v_sqrt_pa(&self, extension_gain: f64, u_e_v: f64) -> f64 {
        if u_e_v >= 0.0 {
            extension_gain
        } else {
            extension_gain * self.retraction_gain_ratio
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_play_operator_holds_inside_its_band() {
        let v = ValveImperfections {
            hysteresis_v: 0.4,
            ..ValveImperfections::none()
        };
        assert_eq!(v.hysteresis_output_v(0.0, 0.1), 0.0);
        assert!((v.hysteresis_output_v(0.0, 1.0) - 0.8).abs() < 1e-15);
        assert!((v.hysteresis_output_v(0.8, 0.7) - 0.8).abs() < 1e-15);
        assert!((v.hysteresis_output_v(0.8, 0.5) - 0.7).abs() < 1e-15);
    }
}

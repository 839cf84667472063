//! The supply pressure as a pump delivers it: the nominal P_s with a ripple at the pump's
//! piston or tooth frequency, P_s(t) = P_s + A·sin(2π·f·t + φ) [Pa]. A = 0 is the paper's
//! constant supply.

use serde::Serialize;

/// Supply-pressure ripple.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SupplyRipple {
    /// Amplitude A [Pa] (0 = constant supply).
    pub amplitude_pa: f64,
    /// Frequency f [Hz].
    pub frequency_hz: f64,
    /// Phase φ at t = 0 [rad].
    pub phase_rad: f64,
}

impl Default for SupplyRipple {
    fn default() -> Self {
        Self::none()
    }
}

impl SupplyRipple {
    /// A constant supply.
    pub const fn none() -> Self {
        Self {
            amplitude_pa: 0.0,
            frequency_hz: 0.0,
            phase_rad: 0.0,
        }
    }

    /// P_s(t) − P_s, the ripple at time `t_s` [Pa].
    #[inline]
    pub fn offset_pa(&self, t_s: f64) -> f64 {
        if self.amplitude_pa == 0.0 {
            return 0.0;
        }
        self.amplitude_pa
            * crate::math::sin_cos(std::f64::consts::TAU * self.frequency_hz * t_s + self.phase_rad)
                .0
    }
}

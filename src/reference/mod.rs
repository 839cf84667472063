//! Desired trajectories y_d(t) for a cylinder: point-to-point profiles with analytic
//! derivatives up to third order (the backstepping law, eqs 18–26, needs ẏ_d, ÿ_d and y⃛_d).

pub mod excitation;

pub use excitation::Excitation;
use serde::Serialize;

/// The desired position and its first three derivatives at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ReferenceSample {
    /// y_d [m].
    pub position_m: f64,
    /// ẏ_d [m/s].
    pub velocity_m_s: f64,
    /// ÿ_d [m/s²].
    pub acceleration_m_s2: f64,
    /// y⃛_d [m/s³].
    pub jerk_m_s3: f64,
}

/// Shape of a point-to-point move.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum ProfileShape {
    /// s(τ) = 10τ³ − 15τ⁴ + 6τ⁵: zero velocity and acceleration at both ends.
    Quintic,
    /// Jerk-limited seven-segment profile. `accel_fraction` of the duration is spent
    /// accelerating (and as much decelerating), and `jerk_fraction` of each acceleration
    /// phase ramps the acceleration.
    SCurve {
        /// Fraction of the duration spent accelerating, in (0, 0.5].
        accel_fraction: f64,
        /// Fraction of the acceleration phase with non-zero jerk, in (0, 0.5].
        jerk_fraction: f64,
    },
}

/// A point-to-point move from `initial_m` by `stroke_m` over `duration_s`, starting at `start_s`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointToPoint {
    /// Position before the move [m].
    pub initial_m: f64,
    /// Signed travel [m].
    pub stroke_m: f64,
    /// Start time [s].
    pub start_s: f64,
    /// Duration [s] (> 0).
    pub duration_s: f64,
    /// The profile shape.
    pub shape: ProfileShape,
    /// Seven constant-jerk segments (duration [s], jerk [m/s³]) for the S-curve.
    #[serde(skip)]
    segments: Vec<(f64, f64)>,
    /// An identification run's excitation in place of the move, where set
    /// ([`PointToPoint::excitation`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    excitation: Option<Box<Excitation>>,
}

impl PointToPoint {
    /// Build a move; the caller validates that `duration_s > 0` and the fractions are in range.
    pub fn new(
        initial_m: f64,
        stroke_m: f64,
        start_s: f64,
        duration_s: f64,
        shape: ProfileShape,
    ) -> Self {
        let segments = match shape {
            ProfileShape::Quintic => Vec::new(),
            ProfileShape::SCurve {
                accel_fraction,
                jerk_fraction,
            } => {
                let t = duration_s;
                let ta = accel_fraction * t;
                let tj = jerk_fraction * ta;
                let v = stroke_m / (t - ta);
                let a = v / (ta - tj);
                let j = a / tj;
                vec![
                    (tj, j),
                    (ta - 2.0 * tj, 0.0),
                    (tj, -j),
                    (t - 2.0 * ta, 0.0),
                    (tj, -j),
                    (ta - 2.0 * tj, 0.0),
                    (tj, j),
                ]
            }
        };
        Self {
            initial_m,
            stroke_m,
            start_s,
            duration_s,
            shape,
            segments,
            excitation: None,
        }
    }

    /// The excitation `e` as the reference: the rod starts and ends at its centre plus its
    /// staircase's last level (`initial_m`, `stroke_m`), and [`Self::sample`] is `e`'s.
    pub fn excitation(e: Excitation) -> Self {
        let mut r = Self::new(
            e.centre_m,
            e.final_offset_m(),
            e.start_s,
            e.duration_s,
            ProfileShape::Quintic,
        );
        r.excitation = Some(Box::new(e));
        r
    }

    /// The excitation in place of the move, if any.
    pub fn excitation_signal(&self) -> Option<&Excitation> {
        self.excitation.as_deref()
    }

    /// Peak velocity of the move [m/s].
    pub fn peak_velocity_m_s(&self) -> f64 {
        if let Some(e) = &self.excitation {
            return e.peak_velocity_m_s();
        }
        match self.shape {
            ProfileShape::Quintic => 1.875 * self.stroke_m.abs() / self.duration_s,
            ProfileShape::SCurve { accel_fraction, .. } => {
                self.stroke_m.abs() / (self.duration_s * (1.0 - accel_fraction))
            }
        }
    }

    /// y_d and its derivatives at time `t_s`.
    pub fn sample(&self, t_s: f64) -> ReferenceSample {
        if let Some(e) = &self.excitation {
            return e.sample(t_s);
        }
        let tau_s = t_s - self.start_s;
        if tau_s <= 0.0 {
            return ReferenceSample {
                position_m: self.initial_m,
                ..Default::default()
            };
        }
        if tau_s >= self.duration_s {
            return ReferenceSample {
                position_m: self.initial_m + self.stroke_m,
                ..Default::default()
            };
        }
        match self.shape {
            ProfileShape::Quintic => self.quintic(tau_s),
            ProfileShape::SCurve { .. } => self.s_curve(tau_s),
        }
    }

    fn quintic(&self, tau_s: f64) -> ReferenceSample {
        let big_t = self.duration_s;
        let x = tau_s / big_t;
        let (x2, x3) = (x * x, x * x * x);
        let s = 10.0 * x3 - 15.0 * x2 * x2 + 6.0 * x3 * x2;
        let ds = 30.0 * x2 - 60.0 * x3 + 30.0 * x2 * x2;
        let dds = 60.0 * x - 180.0 * x2 + 120.0 * x3;
        let ddds = 60.0 - 360.0 * x + 360.0 * x2;
        let h = self.stroke_m;
        ReferenceSample {
            position_m: self.initial_m + h * s,
            velocity_m_s: h * ds / big_t,
            acceleration_m_s2: h * dds / (big_t * big_t),
            jerk_m_s3: h * ddds / (big_t * big_t * big_t),
        }
    }

    fn s_curve(&self, tau_s: f64) -> ReferenceSample {
        let (mut p, mut v, mut a) = (self.initial_m, 0.0, 0.0);
        let mut rest = tau_s;
        for &(dur, j) in &self.segments {
            if rest <= dur {
                return ReferenceSample {
                    position_m: p + v * rest + a * rest * rest / 2.0 + j * rest.powi(3) / 6.0,
                    velocity_m_s: v + a * rest + j * rest * rest / 2.0,
                    acceleration_m_s2: a + j * rest,
                    jerk_m_s3: j,
                };
            }
            p += v * dur + a * dur * dur / 2.0 + j * dur.powi(3) / 6.0;
            v += a * dur + j * dur * dur / 2.0;
            a += j * dur;
            rest -= dur;
        }
        ReferenceSample {
            position_m: self.initial_m + self.stroke_m,
            ..Default::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_derivatives(r: &PointToPoint) {
        let h = 1e-5;
        for k in 1..200 {
            let t = r.start_s + r.duration_s * k as f64 / 200.0;
            let (a, b, c) = (r.sample(t - h), r.sample(t), r.sample(t + h));
            let dv = (c.position_m - a.position_m) / (2.0 * h);
            let da = (c.velocity_m_s - a.velocity_m_s) / (2.0 * h);
            assert!((dv - b.velocity_m_s).abs() < 1e-6, "velocity at {t}");
            assert!(
                (da - b.acceleration_m_s2).abs() < 1e-5,
                "acceleration at {t}"
            );
        }
        let end = r.sample(r.start_s + r.duration_s * (1.0 - 1e-9));
        assert!((end.position_m - r.initial_m - r.stroke_m).abs() < 1e-6);
    }

    #[test]
    fn quintic_derivatives_are_consistent() {
        check_derivatives(&PointToPoint::new(
            0.05,
            0.6,
            1.0,
            9.0,
            ProfileShape::Quintic,
        ));
    }

    #[test]
    fn s_curve_reaches_the_stroke_with_consistent_derivatives() {
        let r = PointToPoint::new(
            0.1,
            -0.4,
            0.5,
            6.0,
            ProfileShape::SCurve {
                accel_fraction: 0.3,
                jerk_fraction: 0.25,
            },
        );
        check_derivatives(&r);
        assert!((r.peak_velocity_m_s() - 0.4 / (6.0 * 0.7)).abs() < 1e-12);
    }
}

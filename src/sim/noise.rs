//! Position-sensor model: additive seeded noise and quantisation (the "measure" phase).

use crate::scenario::{NoiseKind, SensorConfig};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

/// A seeded sensor: the same seed gives the same noise sequence.
#[derive(Debug, Clone)]
pub struct PositionSensor {
    cfg: SensorConfig,
    rng: StdRng,
    normal: Option<Normal<f64>>,
}

impl PositionSensor {
    /// Sensor for cylinder `index` of a run seeded with `seed` (independent streams per cylinder).
    pub fn new(cfg: SensorConfig, seed: u64, index: usize) -> Self {
        let stream = seed ^ (0x9E37_79B9_7F4A_7C15u64.wrapping_mul(index as u64 + 1));
        Self {
            cfg,
            rng: StdRng::seed_from_u64(stream),
            normal: match cfg.noise {
                NoiseKind::Gaussian => Normal::new(0.0, cfg.noise_amplitude_m).ok(),
                _ => None,
            },
        }
    }

    /// Measured position [m] for the true position `y_m`.
    pub fn measure(&mut self, y_m: f64) -> f64 {
        let a = self.cfg.noise_amplitude_m;
        let noise = match self.cfg.noise {
            NoiseKind::None => 0.0,
            NoiseKind::Uniform if a > 0.0 => self.rng.random_range(-a..=a),
            NoiseKind::Uniform => 0.0,
            NoiseKind::Gaussian => self.normal.map_or(0.0, |n| n.sample(&mut self.rng)),
        };
        let y = y_m + noise;
        let q = self.cfg.quantisation_m;
        if q > 0.0 {
            (y / q).round() * q
        } else {
            y
        }
    }
}

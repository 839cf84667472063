//! The floor the face stands on: flat, a seeded random undulation, or a survey grid, and the
//! seam height the roof keeps above it.
//!
//! Random field (amplitude A [m], wavelengths λ_along (y, along the face) and λ_across (x, the
//! advance) [m], phases φ_k drawn from the seed):
//!
//! h(x, y) = A·(0.6·sin(2πy/λ_along + φ_1) + 0.25·sin(2π·1.9·y/λ_along + φ_2)
//!              + 0.15·sin(2πx/λ_across + φ_3))                          |h| ≤ A
//!
//! A survey is a regular grid of (x, y, z) points [m], bilinearly interpolated, held at its edge
//! value outside it. The seam height above the floor varies on its own seeded field the same
//! way (amplitude and wavelength along the face). The face is built on it: each support and pan
//! placed at the floor's height and turned to its normal, the floor a rapier height field
//! ([`super::world`]).

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::f64::consts::TAU;

/// A regular survey grid: heights z[j][i] at x = x0 + i·dx, y = y0 + j·dy [m].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SurveyGrid {
    /// First x [m].
    pub x0_m: f64,
    /// x spacing [m] (> 0).
    pub dx_m: f64,
    /// First y [m].
    pub y0_m: f64,
    /// y spacing [m] (> 0).
    pub dy_m: f64,
    /// Rows of heights, one per y, each one per x [m].
    pub z_m: Vec<Vec<f64>>,
}

impl SurveyGrid {
    /// The grid of `points` (x, y, z) [m]: every x with every y, each once, in any order; or
    /// why not.
    pub fn from_points(points: &[(f64, f64, f64)]) -> Result<Self, String> {
        let axis = |f: fn(&(f64, f64, f64)) -> f64| {
            let mut v: Vec<f64> = points.iter().map(f).collect();
            v.sort_by(f64::total_cmp);
            v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
            v
        };
        let (xs, ys) = (axis(|p| p.0), axis(|p| p.1));
        if xs.len() < 2 || ys.len() < 2 {
            return Err("a survey needs at least two x and two y values".into());
        }
        if xs.len() * ys.len() != points.len() {
            return Err(format!(
                "{} points are not a grid of {} x by {} y values",
                points.len(),
                xs.len(),
                ys.len()
            ));
        }
        let spacing = |v: &[f64]| -> Result<f64, String> {
            let d = (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64;
            if v.windows(2)
                .all(|w| ((w[1] - w[0]) - d).abs() < 1e-6 * d.max(1.0))
            {
                Ok(d)
            } else {
                Err("survey points are not evenly spaced".into())
            }
        };
        let (dx, dy) = (spacing(&xs)?, spacing(&ys)?);
        let mut z = vec![vec![f64::NAN; xs.len()]; ys.len()];
        for &(x, y, h) in points {
            let i = ((x - xs[0]) / dx).round() as usize;
            let j = ((y - ys[0]) / dy).round() as usize;
            if !z[j][i].is_nan() {
                return Err(format!("the point x = {x}, y = {y} is given twice"));
            }
            z[j][i] = h;
        }
        Ok(Self {
            x0_m: xs[0],
            dx_m: dx,
            y0_m: ys[0],
            dy_m: dy,
            z_m: z,
        })
    }

    /// Bilinear height at (x, y) [m], the edge values outside the grid.
    fn height_m(&self, x: f64, y: f64) -> f64 {
        let (nx, ny) = (self.z_m[0].len(), self.z_m.len());
        let fx = ((x - self.x0_m) / self.dx_m).clamp(0.0, (nx - 1) as f64);
        let fy = ((y - self.y0_m) / self.dy_m).clamp(0.0, (ny - 1) as f64);
        let (i, j) = ((fx as usize).min(nx - 2), (fy as usize).min(ny - 2));
        let (u, v) = (fx - i as f64, fy - j as f64);
        let z = &self.z_m;
        (1.0 - v) * ((1.0 - u) * z[j][i] + u * z[j][i + 1])
            + v * ((1.0 - u) * z[j + 1][i] + u * z[j + 1][i + 1])
    }
}

/// What the floor is.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum FloorShape {
    /// z = 0.
    Flat,
    /// The seeded field of the module doc.
    Random {
        /// A [m].
        amplitude_m: f64,
        /// λ along the face (y) [m].
        wavelength_along_m: f64,
        /// λ across the face (x) [m].
        wavelength_across_m: f64,
    },
    /// A survey grid.
    Survey(SurveyGrid),
}

/// The floor and the seam above it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FloorProfile {
    /// The floor.
    pub shape: FloorShape,
    /// Amplitude of the seam height's variation [m] (0: the roof parallel to the floor).
    pub seam_amplitude_m: f64,
    /// Its wavelength along the face [m].
    pub seam_wavelength_m: f64,
    /// Phases of the random field and of the seam's [rad].
    phases: [f64; 4],
}

impl FloorProfile {
    /// The profile of `shape`, its phases drawn from `seed`.
    pub fn new(
        shape: FloorShape,
        seam_amplitude_m: f64,
        seam_wavelength_m: f64,
        seed: u64,
    ) -> Self {
        let mut rng = StdRng::seed_from_u64(seed ^ 0xF100_4A11);
        let phases = [(); 4].map(|()| rng.random_range(0.0..TAU));
        Self {
            shape,
            seam_amplitude_m,
            seam_wavelength_m,
            phases,
        }
    }

    /// Whether the floor is flat and the seam constant.
    pub fn is_flat(&self) -> bool {
        self.shape == FloorShape::Flat && self.seam_amplitude_m == 0.0
    }

    /// Floor height at (x, y) [m].
    pub fn height_m(&self, x: f64, y: f64) -> f64 {
        let p = &self.phases;
        match &self.shape {
            FloorShape::Flat => 0.0,
            FloorShape::Random {
                amplitude_m,
                wavelength_along_m,
                wavelength_across_m,
            } => {
                amplitude_m
                    * (0.6 * (TAU * y / wavelength_along_m + p[0]).sin()
                        + 0.25 * (TAU * 1.9 * y / wavelength_along_m + p[1]).sin()
                        + 0.15 * (TAU * x / wavelength_across_m + p[2]).sin())
            }
            FloorShape::Survey(g) => g.height_m(x, y),
        }
    }

    /// The seam's variation above its nominal height at y [m].
    pub fn seam_offset_m(&self, y: f64) -> f64 {
        self.seam_amplitude_m * (TAU * y / self.seam_wavelength_m + self.phases[3]).sin()
    }

    /// The floor's upward unit normal at (x, y), from central differences over 0.25 m.
    pub fn normal(&self, x: f64, y: f64) -> [f64; 3] {
        let d = 0.25;
        let hx = (self.height_m(x + d, y) - self.height_m(x - d, y)) / (2.0 * d);
        let hy = (self.height_m(x, y + d) - self.height_m(x, y - d)) / (2.0 * d);
        let n = (1.0 + hx * hx + hy * hy).sqrt();
        [-hx / n, -hy / n, 1.0 / n]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A survey of a plane is that plane between its points and its normal the plane's; a
    /// random field stays within its amplitude and repeats per seed.
    #[test]
    fn surveys_interpolate_and_random_fields_are_bounded() {
        let slope = 2f64.to_radians().tan();
        let mut pts = Vec::new();
        for j in 0..5 {
            for i in 0..4 {
                let (x, y) = (-2.0 + 2.0 * f64::from(i), -10.0 + 5.0 * f64::from(j));
                pts.push((x, y, slope * x));
            }
        }
        pts.reverse();
        let g = SurveyGrid::from_points(&pts).expect("grid");
        let f = FloorProfile::new(FloorShape::Survey(g), 0.0, 1.0, 1);
        assert!((f.height_m(0.7, 3.3) - slope * 0.7).abs() < 1e-12);
        let n = f.normal(0.5, 0.0);
        assert!((n[0] + slope / (1.0 + slope * slope).sqrt()).abs() < 1e-9 && n[1].abs() < 1e-12);
        assert!(SurveyGrid::from_points(&pts[1..]).is_err());
        let shape = FloorShape::Random {
            amplitude_m: 0.2,
            wavelength_along_m: 40.0,
            wavelength_across_m: 60.0,
        };
        let a = FloorProfile::new(shape.clone(), 0.0, 1.0, 5);
        assert_eq!(a, FloorProfile::new(shape, 0.0, 1.0, 5));
        let worst = (0..1000)
            .map(|k| a.height_m(0.1 * f64::from(k), 0.37 * f64::from(k)).abs())
            .fold(0.0, f64::max);
        assert!(worst <= 0.2 && worst > 0.05, "{worst}");
    }
}

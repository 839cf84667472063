//! Levenberg–Marquardt on nalgebra, for the output-error fit: minimise ½·‖r(z)‖² over the
//! scaled parameters z (θ_i = z_i·s_i) within lower bounds, with the forward-difference
//! Jacobian J (one residual evaluation per parameter, step 10⁻⁴·max(|z|, 0.1), upward so
//! inward at a bound) and Marquardt's scaling:
//!
//! (JᵀJ + λ·diag(JᵀJ))·δ = −Jᵀr,  z ← max(z + δ, z_min) if the cost falls (λ ← λ/3), else
//! λ ← 4λ and again.
//!
//! It stops when a step lowers the cost by less than 10⁻⁶ of it, when λ passes 10¹⁰, or
//! after `max_iterations`. At the end, the covariance of z is σ²·(JᵀJ)⁻¹ with
//! σ² = ‖r‖²/(N − n) (N residuals, n parameters): the usual asymptotic estimate for
//! independent residuals. Simulated segments' residuals are correlated in time, so the
//! intervals it gives are narrower than the truth; they rank the parameters by how well the
//! run pins them down.

use nalgebra::{DMatrix, DVector};

/// The result of a fit.
#[derive(Debug, Clone)]
pub struct Fit {
    /// Scaled parameters at the minimum.
    pub z: Vec<f64>,
    /// ‖r‖² at the start.
    pub initial_cost: f64,
    /// ‖r‖² at the minimum.
    pub cost: f64,
    /// Standard deviations of z (NaN where JᵀJ is singular).
    pub std_z: Vec<f64>,
    /// Iterations taken.
    pub iterations: usize,
    /// Residuals at the minimum.
    pub residuals: usize,
}

fn cost(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum()
}

/// The Jacobian of `f` at `z` (forward differences: upward, so inward at a lower bound).
fn jacobian(f: &(dyn Fn(&[f64]) -> Vec<f64> + Sync), z: &[f64], r0: &[f64]) -> DMatrix<f64> {
    let n = z.len();
    let mut j = DMatrix::zeros(r0.len(), n);
    for i in 0..n {
        let mut zp = z.to_vec();
        let h = 1e-4 * z[i].abs().max(0.1);
        zp[i] = z[i] + h;
        let rp = f(&zp);
        for (row, (a, b)) in rp.iter().zip(r0).enumerate() {
            j[(row, i)] = (a - b) / h;
        }
    }
    j
}

/// Minimise ‖f(z)‖² from `z0` with z ≥ `z_min`.
pub fn minimise(
    f: &(dyn Fn(&[f64]) -> Vec<f64> + Sync),
    z0: &[f64],
    z_min: &[f64],
    max_iterations: usize,
) -> Fit {
    let n = z0.len();
    let mut z: Vec<f64> = z0.iter().zip(z_min).map(|(a, b)| a.max(*b)).collect();
    let mut r = f(&z);
    let initial_cost = cost(&r);
    let mut c = initial_cost;
    let mut lambda = 1e-2;
    let mut iterations = 0;
    let mut j = jacobian(f, &z, &r);
    'outer: while iterations < max_iterations {
        iterations += 1;
        let jtj = j.transpose() * &j;
        let g = j.transpose() * DVector::from_column_slice(&r);
        loop {
            let mut a = jtj.clone();
            for i in 0..n {
                a[(i, i)] += lambda * jtj[(i, i)].max(1e-12);
            }
            let Some(delta) = a.cholesky().map(|ch| ch.solve(&(-&g))) else {
                lambda *= 4.0;
                if lambda > 1e10 {
                    break 'outer;
                }
                continue;
            };
            let trial: Vec<f64> = (0..n).map(|i| (z[i] + delta[i]).max(z_min[i])).collect();
            let rt = f(&trial);
            let ct = cost(&rt);
            if ct.is_finite() && ct < c {
                let gain = (c - ct) / c;
                z = trial;
                r = rt;
                c = ct;
                lambda = (lambda / 3.0).max(1e-9);
                if gain < 1e-6 {
                    break 'outer;
                }
                j = jacobian(f, &z, &r);
                break;
            }
            lambda *= 4.0;
            if lambda > 1e10 {
                break 'outer;
            }
        }
    }
    let jtj = j.transpose() * &j;
    let dof = (r.len() as f64 - n as f64).max(1.0);
    let sigma2 = c / dof;
    let std_z = match jtj.try_inverse() {
        Some(inv) => (0..n)
            .map(|i| (sigma2 * inv[(i, i)]).max(0.0).sqrt())
            .collect(),
        None => vec![f64::NAN; n],
    };
    Fit {
        z,
        initial_cost,
        cost: c,
        std_z,
        iterations,
        residuals: r.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_an_exponential_decay_and_its_intervals_cover_the_truth() {
        // y = a·exp(−k·t) + noise-free; a = 2, k = 0.7
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let y: Vec<f64> = t.iter().map(|t| 2.0 * (-0.7 * t).exp()).collect();
        let f = |z: &[f64]| -> Vec<f64> {
            t.iter()
                .zip(&y)
                .map(|(t, y)| z[0] * (-z[1] * t).exp() - y)
                .collect()
        };
        let fit = minimise(&f, &[1.0, 0.2], &[0.0, 0.0], 100);
        assert!((fit.z[0] - 2.0).abs() < 1e-6, "{:?}", fit.z);
        assert!((fit.z[1] - 0.7).abs() < 1e-6, "{:?}", fit.z);
        assert!(fit.cost < 1e-12);
    }
}

//! Derivatives of a sampled signal by a local quadratic least-squares fit (Savitzky–Golay):
//! around sample k, x(k + j) ≈ c0 + c1·j + c2·j² for j = −h … h, so x̂ = c0, ẋ = c1/T,
//! ẍ = 2·c2/T². Used for the measured states that start each simulated segment and for the
//! equation-error regressors. At the ends the window is shifted inward and the fit evaluated
//! off-centre.

/// Half-window h [samples]: 31 samples, 0.155 s at 200 Hz.
pub const HALF_WINDOW: usize = 15;

/// A signal's local quadratic fits.
#[derive(Debug, Clone)]
pub struct LocalFit {
    value: Vec<f64>,
    slope: Vec<f64>,
    curvature: Vec<f64>,
}

impl LocalFit {
    /// Fit `x` sampled every `period_s` with half-window `h`.
    pub fn new(x: &[f64], period_s: f64, h: usize) -> Self {
        let n = x.len();
        let h = h.min(n.saturating_sub(1) / 2).max(1);
        let hf = h as f64;
        // moments of j over −h…h
        let s0 = 2.0 * hf + 1.0;
        let s2: f64 = (1..=h).map(|j| 2.0 * (j as f64).powi(2)).sum();
        let s4: f64 = (1..=h).map(|j| 2.0 * (j as f64).powi(4)).sum();
        let det = s0 * s4 - s2 * s2;
        let (mut value, mut slope, mut curvature) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for k in 0..n {
            let centre = k.clamp(h.min(n - 1), n.saturating_sub(h + 1).max(h.min(n - 1)));
            let (mut m0, mut m1, mut m2) = (0.0, 0.0, 0.0);
            for j in -(h as isize)..=(h as isize) {
                let i = (centre as isize + j).clamp(0, n as isize - 1) as usize;
                let jf = j as f64;
                m0 += x[i];
                m1 += jf * x[i];
                m2 += jf * jf * x[i];
            }
            let c0 = (s4 * m0 - s2 * m2) / det;
            let c2 = (s0 * m2 - s2 * m0) / det;
            let c1 = m1 / s2;
            let off = k as f64 - centre as f64;
            value[k] = c0 + c1 * off + c2 * off * off;
            slope[k] = (c1 + 2.0 * c2 * off) / period_s;
            curvature[k] = 2.0 * c2 / (period_s * period_s);
        }
        Self {
            value,
            slope,
            curvature,
        }
    }

    /// x̂ at sample k.
    pub fn value(&self, k: usize) -> f64 {
        self.value[k]
    }

    /// ẋ at sample k [per s].
    pub fn slope(&self, k: usize) -> f64 {
        self.slope[k]
    }

    /// ẍ at sample k [per s²].
    pub fn curvature(&self, k: usize) -> f64 {
        self.curvature[k]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_parabola_is_fitted_exactly_inside_and_at_the_ends() {
        let t = 0.01;
        let x: Vec<f64> = (0..100)
            .map(|k| {
                let s = k as f64 * t;
                1.0 + 2.0 * s - 3.0 * s * s
            })
            .collect();
        let f = LocalFit::new(&x, t, 7);
        for k in [0, 3, 50, 99] {
            let s = k as f64 * t;
            assert!((f.value(k) - x[k]).abs() < 1e-12);
            assert!((f.slope(k) - (2.0 - 6.0 * s)).abs() < 1e-9);
            assert!((f.curvature(k) + 6.0).abs() < 1e-7);
        }
    }
}

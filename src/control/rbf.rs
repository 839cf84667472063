//! Radial-basis-function compensator (the paper's NNC, eqs 14, 15, 29).
//!
//! h_j(λ) = exp(−‖λ − c_j‖² / b²),  D̂ = Ŵᵀ·h(λ),
//! dŴ/dt = γ·(e_3·h(λ) − σ·Ŵ),  then each Ŵ_j is projected onto [−W_max, W_max].
//!
//! Eq 29 is dŴ/dt = γ·e_3·H(λ); the σ-modification (leakage σ) and the box projection keep the
//! weights bounded under noise and unmodelled dynamics (plain eq 29 lets them drift).
//!
//! The centres form a grid over [c_min, c_max]^d in the *normalised* input space: each input
//! signal is divided by its scale before it enters the network. With the printed width b = 100
//! and centres in [−1, 1] every node outputs ≈ 1 whatever λ is, so D̂ degenerates into
//! γ·∫e_3 — an integrator, not an estimator. We use b of the order of the centre spacing
//! (default 0.5 for spacing 0.5), so each node is local and the network can represent how D
//! depends on the state.
//!
//! Evaluating m^d Gaussians costs only 2·d exponentials: along an axis with equally spaced
//! centres c_k = c_0 + k·Δ, g_{k+1} = g_k·exp(2(x − c_0)Δ/b²)·exp(−(2k+1)Δ²/b²), and the grid
//! node is the product of its axes' factors.

use crate::math::exp_lanes;
use serde::Serialize;

/// Largest input dimension.
pub const MAX_INPUTS: usize = 3;
/// Largest number of centres per axis.
pub const MAX_CENTRES_PER_AXIS: usize = 7;
/// Largest number of grid rows (nodes that share all coordinates but the last).
const MAX_ROWS: usize = MAX_CENTRES_PER_AXIS * MAX_CENTRES_PER_AXIS;
/// Longest stored row: [`MAX_CENTRES_PER_AXIS`] rounded up to an even length.
const MAX_STRIDE: usize = 8;

/// Network shape and adaptation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RbfConfig {
    /// Input dimension d (1 ≤ d ≤ 3).
    pub inputs: usize,
    /// Centres per axis m (2 ≤ m ≤ 7): the network has m^d nodes.
    pub centres_per_axis: usize,
    /// Lowest centre coordinate (paper: −1).
    pub centre_min: f64,
    /// Highest centre coordinate (paper: 1).
    pub centre_max: f64,
    /// Gaussian width b (paper: 100 in simulation, 5 on the rig).
    pub width: f64,
    /// Adaptation gain γ [1/s per (m/s²)] (paper: 500 in simulation, 20 on the rig).
    pub adaptation_gain: f64,
    /// σ-modification leakage [1/s].
    pub leakage_per_s: f64,
    /// Weight bound W_max [m/s³].
    pub weight_limit: f64,
}

/// The network and its weights.
///
/// The weights are stored row by row: a row holds the m nodes that share every coordinate but
/// the last, so node (row r, centre k) has activation h = p_r·q_k with p_r the product of the
/// row's factors on the other axes and q_k the last axis' factor. D̂ = Σ_k q_k·(Σ_r p_r·Ŵ_rk).
/// Instead of the m^d activations the network keeps the last input's two exponentials per
/// axis, and the adaptation forms p and q from them again (a few products; the factors
/// reloaded from memory in pairs right after they were stored one by one would stall store
/// forwarding), and each h = p_r·q_k as it goes.
///
/// A row is stored padded to an even length s (m rounded up) with q_k = 0 and Ŵ_rk = 0 in the
/// padding, so that both loops run over whole pairs of nodes (two to a vector register) with
/// no odd node left over; a padded weight stays 0, since its drive q_k is 0.
#[derive(Debug, Clone)]
pub struct RbfNetwork {
    cfg: RbfConfig,
    rows: usize,
    weights: [f64; MAX_ROWS * MAX_STRIDE],
    /// [g_0, r] of each axis at the last input (see [`AxisGrid::factors`]); [1, 1] on axes
    /// the network does not have.
    axis_exps: [[f64; 2]; MAX_INPUTS],
    grid: AxisGrid,
}

/// What the Gaussians along one axis need: centres c_k = c_0 + k·Δ, k < m, inputs held in
/// [lo, hi], and the constant ratios exp(−(2k + 1)Δ²/b²) of the recurrence (module doc).
#[derive(Debug, Clone, Copy)]
struct AxisGrid {
    lo: f64,
    hi: f64,
    centre_min: f64,
    spacing: f64,
    inv_b2: f64,
    ratio_const: [f64; MAX_CENTRES_PER_AXIS],
}

impl AxisGrid {
    /// The exponents −(x − c_0)²/b² and 2(x − c_0)Δ/b² of the first factor and of the
    /// recurrence's ratio (module doc) at the normalised input `raw` (non-finite inputs count
    /// as 0).
    #[inline(always)]
    fn exponents(&self, raw: f64) -> [f64; 2] {
        let x = if raw.is_finite() {
            raw.max(self.lo).min(self.hi)
        } else {
            0.0
        };
        let off = x - self.centre_min;
        [
            -off * off * self.inv_b2,
            2.0 * off * self.spacing * self.inv_b2,
        ]
    }

    /// exp(−(x − c_k)²/b²) for k < `M`, then zeros up to `S`, from the exponentials
    /// `[g_0, r]` of [`Self::exponents`].
    #[inline(always)]
    fn factors<const M: usize, const S: usize>(&self, [g0, r]: [f64; 2]) -> [f64; S] {
        let mut gk = g0;
        let mut out = [0.0; S];
        for (g, ratio) in out.iter_mut().zip(&self.ratio_const).take(M) {
            *g = gk;
            gk *= r * ratio;
        }
        out
    }
}

/// Calls `$self.$f::<M, S, D, R>($args)` for the network's m = M centres per axis, S its
/// padded row length, d = D inputs and R = m^{d−1} rows, so that every loop has a length
/// known at compile time (and is unrolled into whole pairs of nodes).
macro_rules! by_shape {
    ($self:ident . $f:ident ( $($arg:expr),* )) => {
        match ($self.cfg.centres_per_axis, $self.cfg.inputs) {
            (2, 1) => $self.$f::<2, 2, 1, 1>($($arg),*),
            (2, 2) => $self.$f::<2, 2, 2, 2>($($arg),*),
            (2, _) => $self.$f::<2, 2, 3, 4>($($arg),*),
            (3, 1) => $self.$f::<3, 4, 1, 1>($($arg),*),
            (3, 2) => $self.$f::<3, 4, 2, 3>($($arg),*),
            (3, _) => $self.$f::<3, 4, 3, 9>($($arg),*),
            (4, 1) => $self.$f::<4, 4, 1, 1>($($arg),*),
            (4, 2) => $self.$f::<4, 4, 2, 4>($($arg),*),
            (4, _) => $self.$f::<4, 4, 3, 16>($($arg),*),
            (5, 1) => $self.$f::<5, 6, 1, 1>($($arg),*),
            (5, 2) => $self.$f::<5, 6, 2, 5>($($arg),*),
            (5, _) => $self.$f::<5, 6, 3, 25>($($arg),*),
            (6, 1) => $self.$f::<6, 6, 1, 1>($($arg),*),
            (6, 2) => $self.$f::<6, 6, 2, 6>($($arg),*),
            (6, _) => $self.$f::<6, 6, 3, 36>($($arg),*),
            (_, 1) => $self.$f::<7, 8, 1, 1>($($arg),*),
            (_, 2) => $self.$f::<7, 8, 2, 7>($($arg),*),
            (_, _) => $self.$f::<7, 8, 3, 49>($($arg),*),
        }
    };
}

/// D̂ = Σ_k q_k·(Σ_r p_r·Ŵ_rk) for the weights stored in rows of `S` (type doc): the column sums
/// first, element by element over whole rows, then one dot product.
#[inline(always)]
fn output_of<const S: usize>(weights: &[f64], rows: &[f64], q: &[f64; S]) -> f64 {
    let mut columns = [0.0; S];
    for (w_row, &p) in weights.chunks_exact(S).zip(rows) {
        for (c, &w) in columns.iter_mut().zip(w_row) {
            *c += p * w;
        }
    }
    let (mut even, mut odd) = (0.0, 0.0);
    for (c, qk) in columns.chunks_exact(2).zip(q.chunks_exact(2)) {
        even += c[0] * qk[0];
        odd += c[1] * qk[1];
    }
    even + odd
}

impl RbfNetwork {
    /// A network with zero weights. The caller validates the ranges of `cfg`.
    pub fn new(cfg: RbfConfig) -> Self {
        let m = cfg.centres_per_axis;
        let spacing = (cfg.centre_max - cfg.centre_min) / (m - 1) as f64;
        let inv_b2 = 1.0 / (cfg.width * cfg.width);
        let mut ratio_const = [0.0; MAX_CENTRES_PER_AXIS];
        for (k, r) in ratio_const.iter_mut().enumerate().take(m) {
            *r = (-((2 * k + 1) as f64) * spacing * spacing * inv_b2).exp();
        }
        Self {
            cfg,
            rows: m.pow(cfg.inputs as u32 - 1),
            weights: [0.0; MAX_ROWS * MAX_STRIDE],
            axis_exps: [[1.0, 1.0]; MAX_INPUTS],
            grid: AxisGrid {
                lo: cfg.centre_min - 2.0 * cfg.width,
                hi: cfg.centre_max + 2.0 * cfg.width,
                centre_min: cfg.centre_min,
                spacing,
                inv_b2,
                ratio_const,
            },
        }
    }

    /// Number of nodes m^d.
    pub fn nodes(&self) -> usize {
        self.rows * self.cfg.centres_per_axis
    }

    /// Stored row length s: m rounded up to an even number.
    fn stride(&self) -> usize {
        self.cfg.centres_per_axis.next_multiple_of(2)
    }

    /// Current weights Ŵ, node by node (row by row, the last coordinate fastest).
    pub fn weights(&self) -> Vec<f64> {
        let (m, s) = (self.cfg.centres_per_axis, self.stride());
        self.weights[..self.rows * s]
            .chunks_exact(s)
            .flat_map(|row| row[..m].iter().copied())
            .collect()
    }

    /// Zero the weights.
    pub fn reset(&mut self) {
        self.weights = [0.0; MAX_ROWS * MAX_STRIDE];
    }

    /// The row factors p (`R` = m^{d−1}, row by row) and the last axis' factors q (padded to
    /// `S`) of a network of m = `M` centres per axis and d = `D` inputs, from each axis'
    /// exponentials `exps`.
    #[inline(always)]
    fn factors_of<const M: usize, const S: usize, const D: usize, const R: usize>(
        &self,
        exps: &[[f64; 2]; MAX_INPUTS],
    ) -> ([f64; R], [f64; S]) {
        let grid = &self.grid;
        let mut rows = [0.0; R];
        match D {
            1 => rows[0] = 1.0,
            2 => rows[..M].copy_from_slice(&grid.factors::<M, M>(exps[0])),
            _ => {
                let first = grid.factors::<M, M>(exps[0]);
                let second = grid.factors::<M, M>(exps[1]);
                for (row, &gi) in rows.chunks_exact_mut(M).zip(&first) {
                    for (p, &gj) in row.iter_mut().zip(&second) {
                        *p = gi * gj;
                    }
                }
            }
        }
        (rows, grid.factors::<M, S>(exps[D - 1]))
    }

    /// D̂ for the normalised input `lambda` with m = `M` centres per axis stored in rows of
    /// `S` and d = `D` inputs; each axis' exponentials are kept for `adapt`, two to a vector
    /// register.
    #[inline(always)]
    fn factorise_and_output<const M: usize, const S: usize, const D: usize, const R: usize>(
        &mut self,
        lambda: &[f64],
    ) -> f64 {
        // every axis' exponentials in one call, so they share one range check
        let g = &self.grid;
        let exps = match (D, lambda) {
            (1, &[x0, ..]) => {
                let [a, b] = g.exponents(x0);
                let [e0, e1] = exp_lanes([a, b]);
                [[e0, e1], [1.0, 1.0], [1.0, 1.0]]
            }
            (2, &[x0, x1, ..]) => {
                let ([a, b], [c, d]) = (g.exponents(x0), g.exponents(x1));
                let [e0, e1, e2, e3] = exp_lanes([a, b, c, d]);
                [[e0, e1], [e2, e3], [1.0, 1.0]]
            }
            (_, &[x0, x1, x2, ..]) => {
                let ([a, b], [c, d], [e, f]) = (g.exponents(x0), g.exponents(x1), g.exponents(x2));
                let [e0, e1, e2, e3, e4, e5] = exp_lanes([a, b, c, d, e, f]);
                [[e0, e1], [e2, e3], [e4, e5]]
            }
            // fewer inputs than the network has
            _ => return 0.0,
        };
        self.axis_exps = exps;
        let (rows, q) = self.factors_of::<M, S, D, R>(&exps);
        output_of::<S>(&self.weights[..R * S], &rows, &q)
    }

    /// Hidden-layer outputs h(λ) for the normalised input `lambda` (eq 14), node by node as in
    /// [`Self::weights`]; the input is kept for `adapt`.
    pub fn activate(&mut self, lambda: &[f64]) -> Vec<f64> {
        self.evaluate(lambda);
        by_shape!(self.activations())
    }

    /// h at the last input for m = `M`, stored rows of `S`, d = `D` inputs.
    fn activations<const M: usize, const S: usize, const D: usize, const R: usize>(
        &self,
    ) -> Vec<f64> {
        let (rows, q) = self.factors_of::<M, S, D, R>(&self.axis_exps);
        rows.iter()
            .flat_map(|&p| q[..M].iter().map(move |&qk| p * qk))
            .collect()
    }

    /// D̂ = Ŵᵀ·h(λ) for the normalised input `lambda` (eqs 14, 15); the input's exponentials
    /// are kept for `adapt`.
    pub fn evaluate(&mut self, lambda: &[f64]) -> f64 {
        by_shape!(self.factorise_and_output(lambda))
    }

    /// One Euler step of eq 29 with leakage and projection, over `dt_s`, driven by `e3`, at the
    /// last input (h = p_r·q_k).
    pub fn adapt(&mut self, e3: f64, dt_s: f64) {
        by_shape!(self.adapt_rows(e3, dt_s))
    }

    /// [`Self::adapt`] for m = `M` centres per axis stored in rows of `S`, d = `D` inputs.
    #[inline]
    fn adapt_rows<const M: usize, const S: usize, const D: usize, const R: usize>(
        &mut self,
        e3: f64,
        dt_s: f64,
    ) {
        if !e3.is_finite() {
            return;
        }
        // Ŵ ← Ŵ + γ·dt·(e_3·h − σ·Ŵ) = (1 − γ·dt·σ)·Ŵ + γ·dt·e_3·p_r·q_k
        let g = self.cfg.adaptation_gain * dt_s;
        let decay = 1.0 - g * self.cfg.leakage_per_s;
        let drive = g * e3;
        let lim = self.cfg.weight_limit;
        let (row_factors, q) = self.factors_of::<M, S, D, R>(&self.axis_exps);
        for (w_row, &p) in self.weights[..R * S].chunks_exact_mut(S).zip(&row_factors) {
            let dp = drive * p;
            for (w, &qk) in w_row.iter_mut().zip(&q) {
                let v = decay * *w + dp * qk;
                // (comparisons rather than max/min, which would also sort out NaN: e_3 is
                // finite here, so the weights are)
                let v = if v > lim { lim } else { v };
                *w = if v < -lim { -lim } else { v };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(inputs: usize) -> RbfConfig {
        RbfConfig {
            inputs,
            centres_per_axis: 5,
            centre_min: -1.0,
            centre_max: 1.0,
            width: 0.5,
            adaptation_gain: 1.0,
            leakage_per_s: 0.0,
            weight_limit: 1e9,
        }
    }

    #[test]
    fn recurrence_matches_direct_gaussians() {
        let mut net = RbfNetwork::new(cfg(2));
        let lambda = [0.37, -0.81];
        let h = net.activate(&lambda);
        let c = [-1.0, -0.5, 0.0, 0.5, 1.0];
        for i in 0..5 {
            for j in 0..5 {
                let d2 = (lambda[0] - c[i]).powi(2) + (lambda[1] - c[j]).powi(2);
                let want = (-d2 / 0.25).exp();
                assert!((h[i * 5 + j] - want).abs() < 1e-12, "node {i},{j}");
            }
        }
    }

    #[test]
    fn printed_width_makes_every_node_one() {
        let mut c = cfg(1);
        c.width = 100.0;
        let mut net = RbfNetwork::new(c);
        for &x in &[-1.0, 0.0, 1.0] {
            assert!(net.activate(&[x]).iter().all(|h| (h - 1.0).abs() < 1e-3));
        }
    }

    /// Every shape (d = 1…3, m = 2…7, rows padded or not) against the textbook network: node
    /// activations from direct Gaussians, D̂ = Σ_j Ŵ_j·h_j, and the Euler step of eq 29 with
    /// leakage and projection applied to a flat weight vector, over a run of adaptation steps.
    #[test]
    fn every_shape_matches_the_direct_network() {
        for inputs in 1..=MAX_INPUTS {
            for m in 2..=MAX_CENTRES_PER_AXIS {
                let c = RbfConfig {
                    inputs,
                    centres_per_axis: m,
                    centre_min: -1.0,
                    centre_max: 1.0,
                    width: 0.6,
                    adaptation_gain: 50.0,
                    leakage_per_s: 0.05,
                    weight_limit: 0.2,
                };
                let centres: Vec<f64> = (0..m)
                    .map(|k| -1.0 + 2.0 * k as f64 / (m - 1) as f64)
                    .collect();
                let nodes = m.pow(inputs as u32);
                let mut net = RbfNetwork::new(c);
                assert_eq!(net.nodes(), nodes);
                let mut flat = vec![0.0; nodes];
                for step in 0..40 {
                    let t = step as f64;
                    let lambda: Vec<f64> = (0..inputs)
                        .map(|d| 1.1 * (0.37 * t + 1.3 * d as f64).sin())
                        .collect();
                    let h: Vec<f64> = (0..nodes)
                        .map(|j| {
                            let mut d2 = 0.0;
                            let mut rest = j;
                            for axis in (0..inputs).rev() {
                                d2 += (lambda[axis] - centres[rest % m]).powi(2);
                                rest /= m;
                            }
                            (-d2 / (c.width * c.width)).exp()
                        })
                        .collect();
                    let want: f64 = flat.iter().zip(&h).map(|(w, h)| w * h).sum();
                    let got = net.evaluate(&lambda);
                    assert!(
                        (got - want).abs() < 1e-12 * (1.0 + want.abs()),
                        "d = {inputs}, m = {m}, step {step}: D̂ {got} against {want}"
                    );
                    let e3 = 0.9 * (0.23 * t).cos();
                    net.adapt(e3, 1e-2);
                    let g = c.adaptation_gain * 1e-2;
                    for (w, h) in flat.iter_mut().zip(&h) {
                        *w = (*w + g * (e3 * h - c.leakage_per_s * *w))
                            .clamp(-c.weight_limit, c.weight_limit);
                    }
                    let weights = net.weights();
                    assert_eq!(weights.len(), nodes);
                    for (j, (a, b)) in weights.iter().zip(&flat).enumerate() {
                        assert!((a - b).abs() < 1e-12, "d = {inputs}, m = {m}, node {j}");
                    }
                }
                // the projection was reached, so it was exercised
                assert!(
                    flat.iter().any(|w| w.abs() == c.weight_limit),
                    "d = {inputs}, m = {m}: no weight at the bound"
                );
            }
        }
    }
}

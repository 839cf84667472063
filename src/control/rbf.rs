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

use crate::math::exp;
use serde::Serialize;

/// Largest input dimension.
pub const MAX_INPUTS: usize = 3;
/// Largest number of centres per axis.
pub const MAX_CENTRES_PER_AXIS: usize = 7;
const MAX_NODES: usize = 343;
/// Largest number of grid rows (nodes that share all coordinates but the last).
const MAX_ROWS: usize = MAX_NODES / MAX_CENTRES_PER_AXIS;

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
/// row's factors on the other axes and q_k the last axis' factor. The network keeps p and q of
/// the last input instead of the m^d activations: D̂ = Σ_r p_r·(Σ_k Ŵ_rk·q_k), and the
/// adaptation forms each h = p_r·q_k as it goes.
#[derive(Debug, Clone)]
pub struct RbfNetwork {
    cfg: RbfConfig,
    nodes: usize,
    rows: usize,
    weights: [f64; MAX_NODES],
    row_factors: [f64; MAX_ROWS],
    last_factors: [f64; MAX_CENTRES_PER_AXIS],
    activations: [f64; MAX_NODES],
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
    /// exp(−(x − c_k)²/b²) for k < `M` at the normalised input `raw` (non-finite inputs count
    /// as 0).
    #[inline(always)]
    fn factors<const M: usize>(&self, raw: f64) -> [f64; M] {
        let x = if raw.is_finite() {
            raw.max(self.lo).min(self.hi)
        } else {
            0.0
        };
        let off = x - self.centre_min;
        let mut gk = exp(-off * off * self.inv_b2);
        let r = exp(2.0 * off * self.spacing * self.inv_b2);
        let mut out = [0.0; M];
        for (g, ratio) in out.iter_mut().zip(&self.ratio_const) {
            *g = gk;
            gk *= r * ratio;
        }
        out
    }
}

/// Σ_k a_k·b_k in two interleaved partial sums (a shorter chain of dependent additions).
#[inline(always)]
fn dot<const M: usize>(a: &[f64; M], b: &[f64; M]) -> f64 {
    let (mut even, mut odd) = (0.0, 0.0);
    for k in (0..M).step_by(2) {
        even += a[k] * b[k];
        if k + 1 < M {
            odd += a[k + 1] * b[k + 1];
        }
    }
    even + odd
}

/// Σ_r p_r·(Σ_k Ŵ_rk·q_k) for the weights stored row by row.
#[inline(always)]
fn output_of<const M: usize>(weights: &[f64], rows: &[f64], q: &[f64; M]) -> f64 {
    let (mut even, mut odd) = (0.0, 0.0);
    for (r, (w_row, &p)) in weights.chunks_exact(M).zip(rows).enumerate() {
        let Some(w) = w_row.first_chunk::<M>() else {
            continue;
        };
        if r % 2 == 0 {
            even += p * dot(w, q);
        } else {
            odd += p * dot(w, q);
        }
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
            nodes: m.pow(cfg.inputs as u32),
            rows: m.pow(cfg.inputs as u32 - 1),
            weights: [0.0; MAX_NODES],
            row_factors: [0.0; MAX_ROWS],
            last_factors: [0.0; MAX_CENTRES_PER_AXIS],
            activations: [0.0; MAX_NODES],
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
        self.nodes
    }

    /// Current weights Ŵ.
    pub fn weights(&self) -> &[f64] {
        &self.weights[..self.nodes]
    }

    /// Zero the weights.
    pub fn reset(&mut self) {
        self.weights = [0.0; MAX_NODES];
    }

    /// D̂ for the normalised input `lambda` with m = `M` centres per axis: the row factors p
    /// and last-axis factors q (type doc) are kept for `adapt`, and the output is formed from
    /// the copies still in registers (reading back what was just stored would stall).
    #[inline(always)]
    fn factorise_and_output<const M: usize>(&mut self, lambda: &[f64]) -> f64 {
        let grid = self.grid;
        let nodes = self.nodes;
        match (self.cfg.inputs, lambda) {
            (1, &[x, ..]) => {
                let q = grid.factors::<M>(x);
                self.row_factors[0] = 1.0;
                self.last_factors[..M].copy_from_slice(&q);
                output_of::<M>(&self.weights[..nodes], &[1.0], &q)
            }
            (2, &[x0, x1, ..]) => {
                let p = grid.factors::<M>(x0);
                let q = grid.factors::<M>(x1);
                self.row_factors[..M].copy_from_slice(&p);
                self.last_factors[..M].copy_from_slice(&q);
                output_of::<M>(&self.weights[..nodes], &p, &q)
            }
            (_, &[x0, x1, x2, ..]) => {
                let first = grid.factors::<M>(x0);
                let second = grid.factors::<M>(x1);
                let mut rows = [0.0; MAX_ROWS];
                for (row, &gi) in rows[..M * M].chunks_exact_mut(M).zip(&first) {
                    for (p, &gj) in row.iter_mut().zip(&second) {
                        *p = gi * gj;
                    }
                }
                let q = grid.factors::<M>(x2);
                self.row_factors[..M * M].copy_from_slice(&rows[..M * M]);
                self.last_factors[..M].copy_from_slice(&q);
                output_of::<M>(&self.weights[..nodes], &rows[..M * M], &q)
            }
            _ => 0.0,
        }
    }

    /// Hidden-layer outputs h(λ) for the normalised input `lambda` (eq 14), kept for `adapt`.
    pub fn activate(&mut self, lambda: &[f64]) -> &[f64] {
        self.evaluate(lambda);
        let m = self.cfg.centres_per_axis;
        let last = &self.last_factors[..m];
        for (h_row, &p) in self.activations[..self.nodes]
            .chunks_exact_mut(m)
            .zip(&self.row_factors[..self.rows])
        {
            for (h, &q) in h_row.iter_mut().zip(last) {
                *h = p * q;
            }
        }
        &self.activations[..self.nodes]
    }

    /// D̂ = Ŵᵀ·h(λ) for the normalised input `lambda` (eqs 14, 15); the input is kept for
    /// `adapt`.
    pub fn evaluate(&mut self, lambda: &[f64]) -> f64 {
        match self.cfg.centres_per_axis {
            2 => self.evaluate_rows::<2>(lambda),
            3 => self.evaluate_rows::<3>(lambda),
            4 => self.evaluate_rows::<4>(lambda),
            5 => self.evaluate_rows::<5>(lambda),
            6 => self.evaluate_rows::<6>(lambda),
            _ => self.evaluate_rows::<7>(lambda),
        }
    }

    /// [`Self::evaluate`] for m = `M` centres per axis (loops of known length).
    fn evaluate_rows<const M: usize>(&mut self, lambda: &[f64]) -> f64 {
        self.factorise_and_output::<M>(lambda)
    }

    /// D̂ = Ŵᵀ·h = Σ_r p_r·(Σ_k Ŵ_rk·q_k) at the last input.
    pub fn output(&self) -> f64 {
        match self.cfg.centres_per_axis {
            2 => self.output_rows::<2>(),
            3 => self.output_rows::<3>(),
            4 => self.output_rows::<4>(),
            5 => self.output_rows::<5>(),
            6 => self.output_rows::<6>(),
            _ => self.output_rows::<7>(),
        }
    }

    /// [`Self::output`] for m = `M` centres per axis.
    #[inline(always)]
    fn output_rows<const M: usize>(&self) -> f64 {
        let Some(q) = self.last_factors.first_chunk::<M>() else {
            return 0.0;
        };
        output_of::<M>(
            &self.weights[..self.nodes],
            &self.row_factors[..self.rows],
            q,
        )
    }

    /// One Euler step of eq 29 with leakage and projection, over `dt_s`, driven by `e3`, at the
    /// last input (h = p_r·q_k).
    pub fn adapt(&mut self, e3: f64, dt_s: f64) {
        match self.cfg.centres_per_axis {
            2 => self.adapt_rows::<2>(e3, dt_s),
            3 => self.adapt_rows::<3>(e3, dt_s),
            4 => self.adapt_rows::<4>(e3, dt_s),
            5 => self.adapt_rows::<5>(e3, dt_s),
            6 => self.adapt_rows::<6>(e3, dt_s),
            _ => self.adapt_rows::<7>(e3, dt_s),
        }
    }

    /// [`Self::adapt`] for m = `M` centres per axis.
    #[inline]
    fn adapt_rows<const M: usize>(&mut self, e3: f64, dt_s: f64) {
        if !e3.is_finite() {
            return;
        }
        // Ŵ ← Ŵ + γ·dt·(e_3·h − σ·Ŵ) = (1 − γ·dt·σ)·Ŵ + γ·dt·e_3·p_r·q_k
        let g = self.cfg.adaptation_gain * dt_s;
        let decay = 1.0 - g * self.cfg.leakage_per_s;
        let drive = g * e3;
        let lim = self.cfg.weight_limit;
        let Some(&q) = self.last_factors.first_chunk::<M>() else {
            return;
        };
        for (w_row, &p) in self.weights[..self.nodes]
            .chunks_exact_mut(M)
            .zip(&self.row_factors[..self.rows])
        {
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
        let h = net.activate(&lambda).to_vec();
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
}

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

use serde::Serialize;

/// Largest input dimension.
pub const MAX_INPUTS: usize = 3;
/// Largest number of centres per axis.
pub const MAX_CENTRES_PER_AXIS: usize = 7;
const MAX_NODES: usize = 343;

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
#[derive(Debug, Clone)]
pub struct RbfNetwork {
    cfg: RbfConfig,
    nodes: usize,
    weights: [f64; MAX_NODES],
    activations: [f64; MAX_NODES],
    ratio_const: [f64; MAX_CENTRES_PER_AXIS],
    spacing: f64,
    inv_b2: f64,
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
            weights: [0.0; MAX_NODES],
            activations: [0.0; MAX_NODES],
            ratio_const,
            spacing,
            inv_b2,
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

    /// Hidden-layer outputs h(λ) for the normalised input `lambda` (eq 14), kept for `adapt`.
    pub fn activate(&mut self, lambda: &[f64]) -> &[f64] {
        let m = self.cfg.centres_per_axis;
        let mut axis = [[0.0; MAX_CENTRES_PER_AXIS]; MAX_INPUTS];
        let lo = self.cfg.centre_min - 2.0 * self.cfg.width;
        let hi = self.cfg.centre_max + 2.0 * self.cfg.width;
        for (d, g) in axis.iter_mut().enumerate().take(self.cfg.inputs) {
            let x = if lambda[d].is_finite() {
                lambda[d].clamp(lo, hi)
            } else {
                0.0
            };
            let off = x - self.cfg.centre_min;
            let mut gk = (-off * off * self.inv_b2).exp();
            let r = (2.0 * off * self.spacing * self.inv_b2).exp();
            for k in 0..m {
                g[k] = gk;
                gk *= r * self.ratio_const[k];
            }
        }
        match self.cfg.inputs {
            1 => self.activations[..m].copy_from_slice(&axis[0][..m]),
            2 => {
                for i in 0..m {
                    for j in 0..m {
                        self.activations[i * m + j] = axis[0][i] * axis[1][j];
                    }
                }
            }
            _ => {
                for i in 0..m {
                    for j in 0..m {
                        let ij = axis[0][i] * axis[1][j];
                        for k in 0..m {
                            self.activations[(i * m + j) * m + k] = ij * axis[2][k];
                        }
                    }
                }
            }
        }
        &self.activations[..self.nodes]
    }

    /// D̂ = Ŵᵀ·h for the last activation.
    pub fn output(&self) -> f64 {
        self.weights[..self.nodes]
            .iter()
            .zip(&self.activations[..self.nodes])
            .map(|(w, h)| w * h)
            .sum()
    }

    /// One Euler step of eq 29 with leakage and projection, over `dt_s`, driven by `e3`.
    pub fn adapt(&mut self, e3: f64, dt_s: f64) {
        let g = self.cfg.adaptation_gain * dt_s;
        let sigma = self.cfg.leakage_per_s;
        let lim = self.cfg.weight_limit;
        for (w, h) in self.weights[..self.nodes]
            .iter_mut()
            .zip(&self.activations[..self.nodes])
        {
            *w = (*w + g * (e3 * h - sigma * *w)).clamp(-lim, lim);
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

//! Levant's arbitrary-order robust exact differentiator (paper eq 12, the "HOD").
//!
//! Recursive form of order n (n + 1 states z_0 … z_n estimate y, ẏ, …, y⁽ⁿ⁾):
//!
//! v_0 = −λ_1·L^{1/(n+1)}·|z_0 − y|^{n/(n+1)}·sign(z_0 − y) + z_1
//! v_i = −λ_{i+1}·L^{1/(n+1−i)}·|z_i − v_{i−1}|^{(n−i)/(n+1−i)}·sign(z_i − v_{i−1}) + z_{i+1}
//! v_n = −λ_{n+1}·L·sign(z_n − v_{n−1}),          ż_i = v_i
//!
//! (the paper's eq 12 with its exponents (n−i+1)/(n−i+2) in 1-based indexing and v_{n−1} on its
//! n-th line). L bounds |y⁽ⁿ⁺¹⁾|; the λ are the paper's λ_1…λ_4 = 8, 5, 2, 1 by default.
//! Without noise the estimates converge in finite time; with noise |ε| the error of z_i is
//! O(L^{i/(n+1)}·ε^{(n+1−i)/(n+1)}) (eq 13).
//!
//! Discretisation (settable): plain explicit Euler, or the homogeneous discretisation of
//! Livne & Levant (2014), which adds the Taylor terms of the higher states,
//! z_i ← z_i + τ·v_i + Σ_{s=2}^{n−i} τ^s/s!·z_{i+s}, and keeps the accuracy of the continuous
//! differentiator (τ^{n+1−i} scaling) where Euler loses one order per state. Each sample can be
//! split into `substeps` internal steps with the measurement held.

use super::signed_power::signed_power;
use serde::Serialize;

/// Highest supported order.
pub const MAX_ORDER: usize = 5;

/// How the continuous differentiator is stepped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Discretisation {
    /// z_i ← z_i + τ·v_i.
    Euler,
    /// Livne–Levant homogeneous discretisation (Euler plus Taylor terms).
    Homogeneous,
}

/// The differentiator's state and gains.
#[derive(Debug, Clone)]
pub struct LevantDifferentiator {
    order: usize,
    z: [f64; MAX_ORDER + 1],
    scaled_gain: [f64; MAX_ORDER + 1],
    /// τ^s/s! for s = 0 … n (the Taylor coefficients of the homogeneous discretisation).
    taylor: [f64; MAX_ORDER + 1],
    step_s: f64,
    substeps: usize,
    discretisation: Discretisation,
    initialised: bool,
}

impl LevantDifferentiator {
    /// A differentiator of `order` n (1 ≤ n ≤ 5) with base gains `lambdas` (n + 1 of them, first
    /// line first), Lipschitz constant `lipschitz` = L ≥ |y⁽ⁿ⁺¹⁾|, sample period
    /// `sample_period_s` split into `substeps` internal steps. The caller validates ranges.
    pub fn new(
        order: usize,
        lambdas: &[f64],
        lipschitz: f64,
        sample_period_s: f64,
        substeps: usize,
        discretisation: Discretisation,
    ) -> Self {
        let mut scaled_gain = [0.0; MAX_ORDER + 1];
        for i in 0..=order {
            // line i carries L^{1/(n+1−i)}
            scaled_gain[i] = lambdas[i] * lipschitz.powf(1.0 / (order + 1 - i) as f64);
        }
        let step_s = sample_period_s / substeps as f64;
        let mut taylor = [0.0; MAX_ORDER + 1];
        let mut coef = 1.0;
        for (s, t) in taylor.iter_mut().enumerate() {
            if s > 0 {
                coef *= step_s / s as f64;
            }
            *t = coef;
        }
        Self {
            order,
            z: [0.0; MAX_ORDER + 1],
            scaled_gain,
            taylor,
            step_s,
            substeps,
            discretisation,
            initialised: false,
        }
    }

    /// Forget the state; the next sample initialises z_0 to the measurement and the rest to 0.
    pub fn reset(&mut self) {
        self.z = [0.0; MAX_ORDER + 1];
        self.initialised = false;
    }

    /// Start from a known state (z_0 … z_n; values beyond z_n are ignored).
    pub fn set_state(&mut self, z: &[f64]) {
        for (dst, src) in self.z[..=self.order].iter_mut().zip(z) {
            *dst = *src;
        }
        self.initialised = true;
    }

    /// The estimates z_0 … z_n.
    pub fn estimates(&self) -> &[f64] {
        &self.z[..=self.order]
    }

    /// All MAX_ORDER + 1 state slots; those above the order hold zero.
    pub fn state(&self) -> &[f64; MAX_ORDER + 1] {
        &self.z
    }

    /// Feed one measurement `y` and advance by one sample period.
    pub fn update(&mut self, y: f64) -> &[f64] {
        if !self.initialised {
            self.z = [0.0; MAX_ORDER + 1];
            self.z[0] = y;
            self.initialised = true;
        }
        for _ in 0..self.substeps {
            self.step(y);
        }
        self.estimates()
    }

    /// One internal step with the measurement `y` held; the order is made a constant so that
    /// the lines unroll and each picks its power at compile time.
    #[inline]
    fn step(&mut self, y: f64) {
        match self.order {
            1 => self.step_order::<1>(y),
            2 => self.step_order::<2>(y),
            3 => self.step_order::<3>(y),
            4 => self.step_order::<4>(y),
            _ => self.step_order::<5>(y),
        }
    }

    #[inline(always)]
    fn step_order<const N: usize>(&mut self, y: f64) {
        let tau = self.step_s;
        let mut v = [0.0; MAX_ORDER + 1];
        let mut target = y;
        for i in 0..N {
            let err = self.z[i] - target;
            v[i] = -self.scaled_gain[i] * signed_power(err, N - i, N + 1 - i) + self.z[i + 1];
            target = v[i];
        }
        let err = self.z[N] - target;
        v[N] = -self.scaled_gain[N] * signed_power(err, 0, 1);
        let old = self.z;
        let homogeneous = self.discretisation == Discretisation::Homogeneous;
        for i in 0..=N {
            let mut next = old[i] + tau * v[i];
            if homogeneous {
                for s in 2..=(N - i) {
                    next += self.taylor[s] * old[i + s];
                }
            }
            self.z[i] = next;
        }
    }
}

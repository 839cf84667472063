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
//!
//! Evaluation. Every line's argument is fixed by the first line's error e = z_0 − y alone:
//! z_i − v_{i−1} = λ_i·L^{…}·|z_{i−1} − v_{i−2}|^{…}·sign(…), so by induction
//!
//! z_i − v_{i−1} = c_{i−1}·|e|^{(n+1−i)/(n+1)}·sign(e),  v_i = −c_i·|e|^{(n−i)/(n+1)}·sign(e) + z_{i+1}
//!
//! with c_0 = λ_1·L^{1/(n+1)} and c_i = λ_{i+1}·L^{1/(n+1−i)}·c_{i−1}^{(n−i)/(n+1−i)}: the
//! recursive form and Levant's non-recursive form are the same differentiator. The lines are
//! evaluated that way, from one root r = |e|^{1/(n+1)} and its powers r^k (for n = 3 two square
//! roots), instead of a chain of n dependent fractional powers; it is also free of the
//! cancellation in z_i − v_{i−1} when z_i is large against the correction.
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
    /// c_0 … c_n of the module doc: line i is −c_i·|e|^{(n−i)/(n+1)}·sign(e) + z_{i+1}.
    line_gain: [f64; MAX_ORDER + 1],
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
        let mut line_gain = [0.0; MAX_ORDER + 1];
        for i in 0..=order {
            // line i carries λ_{i+1}·L^{1/(n+1−i)} times the previous line's gain raised to the
            // power (n−i)/(n+1−i) (module doc)
            let own = lambdas[i] * lipschitz.powf(1.0 / (order + 1 - i) as f64);
            line_gain[i] = if i == 0 {
                own
            } else {
                let p = (order - i) as f64 / (order + 1 - i) as f64;
                own * line_gain[i - 1].powf(p)
            };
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
            line_gain,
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
        let e = self.z[0] - y;
        // a NaN error (NaN measurement) corrects nothing, as sign(NaN) = 0 would
        let a = if e.is_nan() { 0.0 } else { e.abs() };
        let sign = if a > 0.0 { 1.0f64.copysign(e) } else { 0.0 };
        let r = nth_root::<N>(a);
        // powers[k] = r^k·sign(e), k = 0 … n
        let mut powers = [0.0; MAX_ORDER + 1];
        powers[0] = sign;
        for k in 1..=N {
            powers[k] = powers[k - 1] * r;
        }
        let mut v = [0.0; MAX_ORDER + 1];
        for i in 0..N {
            v[i] = -self.line_gain[i] * powers[N - i] + self.z[i + 1];
        }
        v[N] = -self.line_gain[N] * powers[0];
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

/// a^{1/(N+1)} for a ≥ 0: square roots and the cube root where the exponent allows.
#[inline(always)]
fn nth_root<const N: usize>(a: f64) -> f64 {
    match N + 1 {
        2 => a.sqrt(),
        3 => a.cbrt(),
        4 => a.sqrt().sqrt(),
        6 => a.cbrt().sqrt(),
        k => a.powf(1.0 / k as f64),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One Euler step of the printed recursive form, line by line with `powf`.
    fn recursive_step(z: &mut [f64], lambdas: &[f64], l: f64, tau: f64, y: f64) {
        let n = z.len() - 1;
        let sgn = |x: f64| if x == 0.0 { 0.0 } else { x.signum() };
        let mut v = vec![0.0; n + 1];
        let mut target = y;
        for i in 0..n {
            let err = z[i] - target;
            let p = (n - i) as f64 / (n + 1 - i) as f64;
            let g = lambdas[i] * l.powf(1.0 / (n + 1 - i) as f64);
            v[i] = -g * err.abs().powf(p) * sgn(err) + z[i + 1];
            target = v[i];
        }
        v[n] = -lambdas[n] * l * sgn(z[n] - target);
        for i in 0..=n {
            z[i] += tau * v[i];
        }
    }

    #[test]
    fn the_evaluation_from_the_first_error_is_the_recursive_form() {
        let lambdas = [8.0, 5.0, 2.0, 1.0, 1.5, 1.1];
        for order in 1..=MAX_ORDER {
            let l = 3.7;
            let mut hod = LevantDifferentiator::new(
                order,
                &lambdas[..=order],
                l,
                1e-3,
                1,
                Discretisation::Euler,
            );
            // one step from many states: the two evaluations agree to rounding (trajectories
            // of a sliding-mode differentiator would part where rounding flips a sign)
            for k in 0..2000 {
                let x = k as f64 * 0.37;
                let start: Vec<f64> = (0..=order)
                    .map(|i| (x * (i + 1) as f64).sin() * 10f64.powi(-(k % 7) - i as i32))
                    .collect();
                let y = start[0] + 1e-3 * (x * 1.3).cos() * 10f64.powi(-(k % 5));
                hod.set_state(&start);
                hod.update(y);
                let mut reference = start.clone();
                recursive_step(&mut reference, &lambdas[..=order], l, 1e-3, y);
                for (i, (a, b)) in hod.estimates().iter().zip(&reference).enumerate() {
                    let scale = b.abs().max(start[i].abs()).max(1e-12);
                    assert!(
                        (a - b).abs() <= 1e-10 * scale,
                        "order {order} state {k} z_{i}: {a} vs {b}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_nan_measurement_corrects_nothing() {
        let mut hod = LevantDifferentiator::new(
            3,
            &[8.0, 5.0, 2.0, 1.0],
            5.0,
            1e-3,
            1,
            Discretisation::Euler,
        );
        hod.set_state(&[0.1, 0.0, 0.0, 0.0]);
        hod.update(f64::NAN);
        assert_eq!(hod.estimates(), &[0.1, 0.0, 0.0, 0.0]);
    }
}

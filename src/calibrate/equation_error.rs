//! The start of the fit: equation-error least squares on the logged pressures, positions and
//! commands, the derivatives from local quadratic fits ([`super::smooth`]). Two linear
//! problems, solved by SVD on unit-scaled columns:
//!
//! **Force balance** (eq 1 with the seal of [`crate::hydraulics::friction`]), over samples
//! with |ẏ| ≥ 2 mm/s (a stuck rod's friction is whatever holds it):
//!
//! m·ÿ − (A1P1 − A2P2) − F_load(ẏ, t) + f·(P1 + P2)·T(ẏ) = −b·ẏ − F_0·T(ẏ) − (r_brk − 1)·F_C·G(ẏ)
//!
//! with T = tanh(10ẏ/v_brk), G = √(2e)·x·e^(−x²), x = ẏ/(√2·v_brk) and F_C = F_0 + f·(P1 + P2)
//! taken at the nominal F_0: unknowns b, F_0 and (r_brk − 1).
//!
//! **Flow** (eq 3 per chamber, the command passed through the nominal lag, samples where it
//! is beyond the nominal dead band + 0.1 V):
//!
//! A1·ẏ = k·u·r_1 − k·d·sgn(u)·r_1 − (V1/β)·Ṗ1 − C_t·(P1 − P2)
//! A2·ẏ = k·u·r_2 − k·d·sgn(u)·r_2 + (V2/β)·Ṗ2 − C_t·(P1 − P2)
//!
//! with k = k_ext for u > 0 and k_ret for u < 0: unknowns k_ext, k_ext·d, k_ret, k_ret·d, 1/β,
//! C_t, linear. d is their gains-weighted mean.
//!
//! Unknowns the data cannot carry (an estimate non-finite or out of bounds) keep the nominal.

use super::log::RunLog;
use super::model::{Model, Param};
use super::smooth::{LocalFit, HALF_WINDOW};
use crate::hydraulics::orifice::port_roots;
use crate::hydraulics::Valve;
use crate::load::FrictionLoad;
use nalgebra::{DMatrix, DVector};

/// √(2e).
const SQRT_2E: f64 = 2.331_643_981_597_124;

/// Least squares of `rows` (regressors, target) by SVD with unit-norm columns; `None` when the
/// problem is degenerate.
fn solve(rows: &[(Vec<f64>, f64)]) -> Option<Vec<f64>> {
    let n = rows.first()?.0.len();
    if rows.len() < 4 * n {
        return None;
    }
    let a = DMatrix::from_fn(rows.len(), n, |i, j| rows[i].0[j]);
    let b = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
    let norms: Vec<f64> = (0..n).map(|j| a.column(j).norm()).collect();
    if norms.iter().any(|v| v.is_nan() || *v <= 0.0) {
        return None;
    }
    let scaled = DMatrix::from_fn(rows.len(), n, |i, j| a[(i, j)] / norms[j]);
    let x = scaled.svd(true, true).solve(&b, 1e-10).ok()?;
    Some((0..n).map(|j| x[j] / norms[j]).collect())
}

/// The equation-error estimate from `log`, starting from and falling back on `nominal`.
pub fn estimate(log: &RunLog, loads: &[FrictionLoad], nominal: &Model) -> Model {
    let mut m = *nominal;
    if !log.has_pressures() {
        return m;
    }
    if let Some(force) = force_balance(log, loads, nominal) {
        for (p, v) in [
            (Param::ViscousDamping, force[0]),
            (Param::SealCoulomb, force[1]),
            (Param::BreakawayRatio, 1.0 + force[2]),
        ] {
            m = keep_if_plausible(m, p, v);
        }
    }
    if let Some(flow) = flow(log, nominal) {
        let (ke, kd_e, kr, kd_r, inv_beta, ct) =
            (flow[0], flow[1], flow[2], flow[3], flow[4], flow[5]);
        let d = (kd_e + kd_r) / (ke + kr);
        m = keep_if_plausible(m, Param::ExtensionGain, ke);
        m = keep_if_plausible(m, Param::RetractionGain, kr);
        m = keep_if_plausible(m, Param::DeadBand, d);
        m = keep_if_plausible(m, Param::BulkModulus, 1.0 / inv_beta);
        m = keep_if_plausible(m, Param::Leakage, ct);
    }
    m
}

/// `m` with `p` = `v` if `v` is finite, within its bound and within a factor 5 of the nominal.
fn keep_if_plausible(m: Model, p: Param, v: f64) -> Model {
    let nominal = p.get(&m);
    let scale = p.scale(nominal);
    let near = (v - nominal).abs() <= 5.0 * scale;
    if v.is_finite() && v >= p.lower_bound() && near {
        m.with(&[p], &[v])
    } else {
        m
    }
}

fn force_balance(log: &RunLog, loads: &[FrictionLoad], nominal: &Model) -> Option<Vec<f64>> {
    let p = &nominal.params;
    let seal = nominal.imperfections.seal_friction?;
    let v_brk = seal.breakaway_velocity_m_s;
    let mut rows = Vec::new();
    for (i, c) in log.cylinders.iter().enumerate() {
        let (p1, p2) = c.pressures_pa.as_ref()?;
        let load = loads
            .get(i)
            .or(loads.last())
            .copied()
            .unwrap_or(FrictionLoad::none());
        let y = LocalFit::new(&c.measured_m, log.period_s, HALF_WINDOW);
        let fp1 = LocalFit::new(p1, log.period_s, HALF_WINDOW);
        let fp2 = LocalFit::new(p2, log.period_s, HALF_WINDOW);
        for k in HALF_WINDOW..log.len().saturating_sub(HALF_WINDOW) {
            let (v, a) = (y.slope(k), y.curvature(k));
            if v.abs() < 2e-3 {
                continue;
            }
            let (q1, q2) = (fp1.value(k), fp2.value(k));
            let sum = q1 + q2;
            let t = (10.0 * v / v_brk).tanh();
            let x = v / (std::f64::consts::SQRT_2 * v_brk);
            let g = SQRT_2E * x * (-x * x).exp();
            let f_c = seal.coulomb_n(sum);
            let lhs = p.mass_kg * a
                - (p.piston_area_m2 * q1 - p.annulus_area_m2 * q2)
                - load.force_n(log.time_s[k], v)
                + seal.pressure_coefficient_n_per_pa * sum * t;
            rows.push((vec![-v, -t, -f_c * g], lhs));
        }
    }
    solve(&rows)
}

fn flow(log: &RunLog, nominal: &Model) -> Option<Vec<f64>> {
    let p = &nominal.params;
    let d_nom = nominal.imperfections.valve.dead_band_v;
    let lag = Valve::lag_weight(p, log.period_s);
    let laminar = p.laminar_region();
    let mut rows = Vec::new();
    for c in &log.cylinders {
        let (p1, p2) = c.pressures_pa.as_ref()?;
        let y = LocalFit::new(&c.measured_m, log.period_s, HALF_WINDOW);
        let fp1 = LocalFit::new(p1, log.period_s, HALF_WINDOW);
        let fp2 = LocalFit::new(p2, log.period_s, HALF_WINDOW);
        let mut x = 0.0;
        let mut lagged = Vec::with_capacity(c.command_v.len());
        for &u in &c.command_v {
            // the opening at the middle of the sample's hold
            let x_next = x + lag * (Valve::saturate(p, u) - x);
            lagged.push(0.5 * (x + x_next));
            x = x_next;
        }
        for k in HALF_WINDOW..log.len().saturating_sub(HALF_WINDOW) {
            let u = lagged[k];
            if u.abs() < d_nom + 0.1 {
                continue;
            }
            let (q1, q2) = (fp1.value(k), fp2.value(k));
            let (r1, r2) = port_roots(
                u,
                q1,
                q2,
                p.supply_pressure_pa,
                p.return_pressure_pa,
                laminar,
            );
            let yk = y.value(k);
            let (v1, v2) = (p.cap_volume_m3(yk), p.rod_volume_m3(yk));
            let dp = q1 - q2;
            let s = u.signum();
            let ext = u > 0.0;
            let gains = |r: f64| -> [f64; 4] {
                if ext {
                    [u * r, -s * r, 0.0, 0.0]
                } else {
                    [0.0, 0.0, u * r, -s * r]
                }
            };
            let v = y.slope(k);
            let g1 = gains(r1);
            rows.push((
                vec![g1[0], g1[1], g1[2], g1[3], -v1 * fp1.slope(k), -dp],
                p.piston_area_m2 * v,
            ));
            let g2 = gains(r2);
            rows.push((
                vec![g2[0], g2[1], g2[2], g2[3], v2 * fp2.slope(k), -dp],
                p.annulus_area_m2 * v,
            ));
        }
    }
    solve(&rows)
}

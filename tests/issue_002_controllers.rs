//! The control blocks do what their equations promise: the differentiator is exact on
//! polynomials after its convergence time and within the eq 13 bound under noise, the PI does
//! not wind up, and the ROC survives a NaN measurement.

use facetwin::control::{
    ControlInput, Controller, Discretisation, LevantDifferentiator, PiConfig, PiController,
    RocController, SyncConfig,
};
use facetwin::reference::ReferenceSample;
use facetwin::scenario::Scenario;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::path::Path;

const LAMBDAS: [f64; 4] = [8.0, 5.0, 2.0, 1.0];

/// y(t) = 0.1 + 0.2t − 0.05t² + 0.01t³ and its derivatives.
fn cubic(t: f64) -> [f64; 4] {
    [
        0.1 + 0.2 * t - 0.05 * t * t + 0.01 * t.powi(3),
        0.2 - 0.1 * t + 0.03 * t * t,
        -0.1 + 0.06 * t,
        0.06,
    ]
}

/// Worst error of each estimate z_0…z_3 against the cubic after t = 10 s.
fn cubic_errors(disc: Discretisation, dt: f64, lipschitz: f64) -> [f64; 4] {
    let mut hod = LevantDifferentiator::new(3, &LAMBDAS, lipschitz, dt, 1, disc);
    let mut worst = [0.0f64; 4];
    for k in 0..(20.0 / dt) as usize {
        let t = k as f64 * dt;
        let z = hod.update(cubic(t)[0]).to_vec();
        if t > 10.0 {
            // after an update the estimates refer to the next sample instant
            let truth = cubic(t + dt);
            for i in 0..4 {
                worst[i] = worst[i].max((z[i] - truth[i]).abs());
            }
        }
    }
    worst
}

#[test]
fn differentiator_recovers_a_cubic_after_its_convergence_time() {
    // A cubic has y⁽⁴⁾ = 0 ≤ L: the continuous differentiator is exact after finite time, and the
    // homogeneous discretisation keeps |z_i − y⁽ⁱ⁾| ≤ μ·L·τ^{4−i} (Livne & Levant 2014).
    let (dt, lipschitz) = (1e-3, 1.0);
    let hom = cubic_errors(Discretisation::Homogeneous, dt, lipschitz);
    for (i, e) in hom.iter().enumerate() {
        let bound = 200.0 * lipschitz * dt.powi(4 - i as i32);
        assert!(*e < bound, "z{i}: error {e} ≥ {bound}");
    }
    // Euler loses orders: its velocity error is orders of magnitude larger
    let euler = cubic_errors(Discretisation::Euler, dt, lipschitz);
    assert!(
        euler[1] > 100.0 * hom[1],
        "Euler {} vs homogeneous {}",
        euler[1],
        hom[1]
    );
}

/// Max velocity error after convergence for uniform noise ±eps on a smooth signal.
fn velocity_error_under_noise(eps: f64, lipschitz: f64) -> f64 {
    let dt = 1e-3;
    let mut hod =
        LevantDifferentiator::new(3, &LAMBDAS, lipschitz, dt, 1, Discretisation::Homogeneous);
    let mut rng = StdRng::seed_from_u64(42);
    let mut worst: f64 = 0.0;
    for k in 0..40_000 {
        let t = k as f64 * dt;
        let y = 0.05 * (0.5 * t).sin();
        let z = hod.update(y + rng.random_range(-eps..=eps)).to_vec();
        if t > 10.0 {
            worst = worst.max((z[1] - 0.025 * (0.5 * (t + dt)).cos()).abs());
        }
    }
    worst
}

#[test]
fn differentiator_velocity_error_under_noise_obeys_eq_13() {
    // eq 13 with Levant's L-scaling: |ż − v̂| ≤ μ·L^{1/4}·ε^{3/4} for n = 3. We take μ = 6.
    let lipschitz = 1.0;
    for eps in [50e-6, 5e-6] {
        let err = velocity_error_under_noise(eps, lipschitz);
        let bound = 6.0 * lipschitz.powf(0.25) * eps.powf(0.75);
        assert!(err < bound, "ε = {eps}: error {err} ≥ bound {bound}");
    }
    // and the error scales like ε^{3/4}: a tenth of the noise gives ≈ 10^{−3/4} = 0.18 of it
    let ratio =
        velocity_error_under_noise(5e-6, lipschitz) / velocity_error_under_noise(50e-6, lipschitz);
    assert!((0.08..0.4).contains(&ratio), "ratio {ratio}");
}

fn pi_step(pi: &mut PiController, y: f64, r: f64) -> f64 {
    pi.update(&ControlInput {
        t_s: 0.0,
        measured_position_m: y,
        reference: ReferenceSample {
            position_m: r,
            ..Default::default()
        },
        neighbours: &[],
        measured_pressures: None,
        true_state: None,
    })
    .command_v
}

#[test]
fn pi_has_no_windup_after_saturation() {
    let mut pi = PiController::new(PiConfig {
        kp_v_per_m: 300.0,
        ki_v_per_m_s: 10.0,
        command_limit_v: 10.0,
        sample_period_s: 1e-3,
        sync: SyncConfig {
            enabled: false,
            gain: 0.0,
        },
    });
    // 10 s far behind the reference: saturated all the time
    for _ in 0..10_000 {
        assert_eq!(pi_step(&mut pi, 0.0, 0.5), 10.0);
    }
    // the integrator held what it had when saturation began (k_p·e alone saturates here)
    assert!(
        pi.integral_m_s().abs() < 1e-12,
        "integral grew to {}",
        pi.integral_m_s()
    );
    // the moment the error reverses, the command reverses: no unwinding time
    let u = pi_step(&mut pi, 0.51, 0.5);
    assert!(u < 0.0, "command {u} V after the error reversed");
}

#[test]
fn roc_survives_a_nan_measurement() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/paper-sim.toml");
    let s = Scenario::load(&path).expect("shipped scenario");
    let mut roc = RocController::new(s.roc_config());
    roc.reset(0.05);
    for k in 0..100 {
        let y = if k == 50 { f64::NAN } else { 0.05 };
        let out = roc.update(&ControlInput {
            t_s: k as f64 * 1e-3,
            measured_position_m: y,
            reference: ReferenceSample {
                position_m: 0.05,
                ..Default::default()
            },
            neighbours: &[],
            measured_pressures: None,
            true_state: None,
        });
        assert!(out.command_v.is_finite() && out.command_v.abs() <= 10.0);
        assert!(out
            .state_estimate
            .is_some_and(|z| z.iter().all(|v| v.is_finite())));
    }
}

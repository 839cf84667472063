//! Speed of the core blocks: one plant sub-step (inside a control interval, and on its own),
//! one ROC step, and the whole paper-sim scenario (2 cylinders, 13 s simulated) without file
//! output.

use criterion::{criterion_group, criterion_main, Criterion};
use facetwin::control::{ControlInput, Controller, RocController};
use facetwin::hydraulics::{CylinderParams, CylinderPlant};
use facetwin::load::FrictionLoad;
use facetwin::reference::ReferenceSample;
use facetwin::scenario::Scenario;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

fn paper_sim() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/paper-sim.toml");
    Scenario::load(&path).expect("shipped scenario loads")
}

fn plant_load() -> FrictionLoad {
    FrictionLoad {
        friction_n: 10_000.0,
        friction_velocity_m_s: 0.02,
        disturbance_amplitude_n: 3000.0,
        disturbance_frequency_rad_s: std::f64::consts::PI,
        disturbance_phase_rad: 0.0,
    }
}

/// One sub-step as the simulations take it: inside a control interval (here paper-sim's 1 ms
/// in 5 sub-steps of 0.2 ms), whose constants and disturbance phasor are set up once per
/// interval; the figure is the interval's time over its 5 sub-steps.
fn plant_substep(c: &mut Criterion) {
    const SUBSTEPS: u32 = 5;
    let mut plant = CylinderPlant::at_rest(CylinderParams::simulation(), 0.2, 0.0);
    let load = plant_load();
    let mut t = 0.0;
    c.bench_function("plant_substep", |b| {
        b.iter_custom(|intervals| {
            let start = Instant::now();
            for _ in 0..intervals {
                plant.advance_by(black_box(t), 1e-3, 2e-4, black_box(2.0), &load);
                t += 1e-3;
                if plant.state.position_m > 0.6 {
                    plant.state.position_m = 0.2;
                }
            }
            start.elapsed() / SUBSTEPS
        })
    });
}

/// One sub-step on its own ([`CylinderPlant::step`]): its interval constants and a `sin` for
/// the disturbance every call.
fn plant_step_alone(c: &mut Criterion) {
    let mut plant = CylinderPlant::at_rest(CylinderParams::simulation(), 0.2, 0.0);
    let load = plant_load();
    let mut t = 0.0;
    c.bench_function("plant_step_alone", |b| {
        b.iter(|| {
            plant.step(black_box(t), 1e-4, black_box(2.0), &load);
            t += 1e-4;
            if plant.state.position_m > 0.6 {
                plant.state.position_m = 0.2;
            }
        })
    });
}

fn roc_step(c: &mut Criterion) {
    let s = paper_sim();
    let mut roc = RocController::new(s.roc_config());
    roc.reset(0.05);
    // Tracking one period of a slow sine (0.24 Hz at 1 kHz) with the measurement 2 ms behind:
    // the controller works unsaturated and adapts every step. Tabulated, so that the timing
    // holds the controller alone.
    let w = std::f64::consts::TAU / 4.096;
    let sample = |t: f64| ReferenceSample {
        position_m: 0.05 + 0.01 * (w * t).sin(),
        velocity_m_s: 0.01 * w * (w * t).cos(),
        acceleration_m_s2: -0.01 * w * w * (w * t).sin(),
        jerk_m_s3: -0.01 * w * w * w * (w * t).cos(),
    };
    let table: Vec<(f64, ReferenceSample)> = (0..4096)
        .map(|k| {
            let t = k as f64 * 1e-3;
            (sample(t - 2e-3).position_m, sample(t))
        })
        .collect();
    let mut k = 0usize;
    let mut saturated = 0usize;
    c.bench_function("roc_step", |b| {
        b.iter(|| {
            k = (k + 1) & 4095;
            let (y, reference) = table[k];
            let out = roc.update(&ControlInput {
                t_s: k as f64 * 1e-3,
                measured_position_m: black_box(y),
                reference,
                neighbours: &[],
                measured_pressures: None,
                true_state: None,
            });
            saturated += usize::from(out.command_v.abs() >= 10.0);
            black_box(out)
        })
    });
    assert!(
        saturated == 0,
        "the benchmark's ROC saturated {saturated} times"
    );
}

fn paper_sim_run(c: &mut Criterion) {
    let s = paper_sim();
    let mut g = c.benchmark_group("paper_sim");
    g.sample_size(10);
    g.bench_function("paper_sim_roc_run", |b| {
        b.iter(|| black_box(facetwin::sim::simulate(&s)))
    });
    g.finish();
}

criterion_group!(
    benches,
    plant_substep,
    plant_step_alone,
    roc_step,
    paper_sim_run
);
criterion_main!(benches);

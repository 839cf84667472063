//! Speed of the core blocks: one plant sub-step, one ROC step, one PI step, and the whole
//! paper-sim scenario (2 cylinders, 13 s simulated) without file output.

use criterion::{criterion_group, criterion_main, Criterion};
use facetwin::control::{ControlInput, Controller, RocController};
use facetwin::hydraulics::{CylinderParams, CylinderPlant};
use facetwin::load::FrictionLoad;
use facetwin::reference::ReferenceSample;
use facetwin::scenario::Scenario;
use std::hint::black_box;
use std::path::Path;

fn paper_sim() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/paper-sim.toml");
    Scenario::load(&path).expect("shipped scenario loads")
}

fn plant_substep(c: &mut Criterion) {
    let mut plant = CylinderPlant::at_rest(CylinderParams::simulation(), 0.2, 0.0);
    let load = FrictionLoad {
        friction_n: 10_000.0,
        friction_velocity_m_s: 0.02,
        disturbance_amplitude_n: 3000.0,
        disturbance_frequency_rad_s: std::f64::consts::PI,
        disturbance_phase_rad: 0.0,
    };
    let mut t = 0.0;
    c.bench_function("plant_substep", |b| {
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
    let mut k = 0u64;
    c.bench_function("roc_step", |b| {
        b.iter(|| {
            k += 1;
            let t = k as f64 * 1e-3;
            let y = 0.05 + 0.01 * (t * 0.7).sin();
            black_box(roc.update(&ControlInput {
                t_s: t,
                measured_position_m: black_box(y),
                reference: ReferenceSample {
                    position_m: 0.05,
                    ..Default::default()
                },
                neighbours: &[],
            }))
        })
    });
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

criterion_group!(benches, plant_substep, roc_step, paper_sim_run);
criterion_main!(benches);

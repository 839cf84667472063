//! A 12 t base resting on flat ground, with nothing commanded, stays within 0.1 mm of where it
//! was put over 60 s simulated with the face's rapier settings (rapier's defaults let it creep).

use facetwin::bench::{
    face_integration_parameters, run_face_bench, FaceBenchConfig, FaceVariant, RamMode, FACE_DT_S,
};
use rapier3d::prelude::*;

const SIM_SECONDS: f64 = 60.0;
const LIMIT_MM: f32 = 0.1;
/// The description's base friction for N = 10, rounded to three digits as it lists them.
const FRICTION_N10: [f32; 10] = [
    0.355, 0.288, 0.372, 0.339, 0.219, 0.395, 0.352, 0.357, 0.226, 0.290,
];

/// Ten bare 12 t bases (1.4 × 2.5 × 0.3 m) at x = 1.5·i on a half-space floor, no forces but
/// gravity; returns the largest horizontal displacement of any base seen during the run, mm.
fn max_resting_drift_mm(params: IntegrationParameters) -> f32 {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -9.81);
    world.integration_parameters = params;
    let floor = world.insert_body(RigidBodyBuilder::fixed());
    world.colliders.insert_with_parent(
        ColliderBuilder::new(SharedShape::halfspace(Vector::Z))
            .friction(1.0)
            .friction_combine_rule(CoefficientCombineRule::Multiply),
        floor,
        &mut world.bodies,
    );
    let bases: Vec<(RigidBodyHandle, Vector)> = FRICTION_N10
        .iter()
        .enumerate()
        .map(|(i, &mu)| {
            // Base 0 sits at the origin, where f32 resolves the smallest creep.
            let start = Vector::new(1.5 * i as f32, 0.0, 0.15);
            let (handle, _) = world.insert(
                // Sleeping would hide the creep; keep every base awake.
                RigidBodyBuilder::dynamic()
                    .translation(start)
                    .can_sleep(false),
                ColliderBuilder::cuboid(0.7, 1.25, 0.15)
                    .mass(12_000.0)
                    .friction(mu)
                    .restitution(0.0),
            );
            (handle, start)
        })
        .collect();
    let steps = (SIM_SECONDS / f64::from(params.dt)).round() as usize;
    let mut max_mm: f32 = 0.0;
    for step in 0..steps {
        world.step();
        if step % 100 == 0 || step + 1 == steps {
            for (handle, start) in &bases {
                let d = world.bodies[*handle].translation() - *start;
                max_mm = max_mm.max(d.truncate().length() * 1000.0);
            }
        }
    }
    max_mm
}

#[test]
fn resting_bases_stay_put_with_face_settings() {
    let drift_mm = max_resting_drift_mm(face_integration_parameters(FACE_DT_S));
    assert!(
        drift_mm < LIMIT_MM,
        "resting base drifted {drift_mm:.4} mm in {SIM_SECONDS} s"
    );
}

#[test]
fn default_settings_do_creep() {
    // Guards the test's sensitivity: with friction left out of rapier's biased pass the same
    // bases creep past the limit (≈0.16 mm/min at 4 substeps).
    let defaults = IntegrationParameters {
        dt: FACE_DT_S as f32,
        ..IntegrationParameters::default()
    };
    let drift_mm = max_resting_drift_mm(defaults);
    assert!(
        drift_mm > LIMIT_MM,
        "default settings drifted only {drift_mm:.4} mm"
    );
}

#[test]
fn full_face_under_sub_breakaway_force_stays_put_for_a_minute() {
    let dir = tempfile::tempdir().expect("temp dir");
    // No friction file: a seeded draw in [0.2, 0.4].
    let mut cfg = FaceBenchConfig::new(10, FaceVariant::Held, RamMode::Const, dir.path());
    cfg.sim_seconds = SIM_SECONDS;
    let r = run_face_bench(&cfg).expect("face bench runs");
    let worst_mm = r.min_base_travel_mm.abs().max(r.max_base_travel_mm.abs());
    assert!(
        worst_mm < f64::from(LIMIT_MM) && r.max_base_x_drift_mm < f64::from(LIMIT_MM),
        "bases moved up to {worst_mm:.4} mm in y, {:.4} mm in x",
        r.max_base_x_drift_mm
    );
}

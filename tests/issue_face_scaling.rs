//! Frozen supports cost nothing per step: rapier's active set holds only the bodies of the
//! simulated supports (and the two drive frames), on a short face and on a long one alike.

use facetwin::face::scaling::{run_face_scaling, FaceScalingConfig, FaceScalingError};
use facetwin::face::{FaceScenario, FaceSim};
use std::path::{Path, PathBuf};

/// Bodies of one support and its pan.
const BODIES_PER_SUPPORT: usize = 16;

fn face_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/face-30.toml")
}

fn face(supports: usize) -> FaceScenario {
    let t = std::fs::read_to_string(face_path())
        .expect("default face scenario")
        .replace("supports = 30", &format!("supports = {supports}"));
    FaceScenario::from_toml(&t, Path::new("test-face.toml")).unwrap_or_else(|e| panic!("{e}"))
}

/// Step `supports` supports for `seconds`, checking the active set after every step; returns
/// the most supports simulated at once and how many bases were simulated and then fixed again.
fn check_active_set(supports: usize, seconds: f64) -> (usize, usize) {
    let mut sim = FaceSim::new(face(supports)).expect("face builds");
    let mut most = 0;
    let mut was_dynamic = vec![false; supports];
    while sim.time_s() < seconds {
        sim.step();
        let k = sim.simulated_supports();
        most = most.max(k);
        let w = &sim.face.world;
        for (seen, s) in was_dynamic.iter_mut().zip(&sim.face.supports) {
            *seen |= w.bodies[s.base].is_dynamic();
        }
        let active = w.islands.active_bodies().count();
        let fixed = w
            .islands
            .active_bodies()
            .filter(|h| w.bodies[*h].is_fixed())
            .count();
        assert_eq!(
            fixed,
            0,
            "t = {:.3} s: fixed bodies in the active set",
            sim.time_s()
        );
        assert!(
            active <= BODIES_PER_SUPPORT * k + 2,
            "t = {:.3} s: {active} active bodies for {k} simulated supports",
            sim.time_s()
        );
    }
    let w = &sim.face.world;
    let refrozen = was_dynamic
        .iter()
        .zip(&sim.face.supports)
        .filter(|(seen, s)| **seen && w.bodies[s.base].is_fixed())
        .count();
    (most, refrozen)
}

#[test]
fn only_the_simulated_supports_are_active_while_groups_come_and_go() {
    // 32 s: the first group has pulled (and made its alignment corrections) and set, and its
    // pans are being pushed (their set frames fixed again), the second group has started.
    let short = check_active_set(30, 32.0);
    let long = check_active_set(120, 32.0);
    assert!(short.0 >= 5, "only {} supports simulated at once", short.0);
    assert!(
        short.1 > 0,
        "no base was fixed again after it had been simulated"
    );
    assert_eq!(
        short, long,
        "the simulated window depends on the face length"
    );
}

#[test]
fn the_scaling_bench_steps_each_face_for_the_asked_time() {
    let r = run_face_scaling(&FaceScalingConfig {
        scenario: face_path(),
        supports: vec![3, 12],
        sim_seconds: 0.2,
    })
    .expect("bench runs");
    assert_eq!(r.runs.len(), 2);
    for (run, n) in r.runs.iter().zip([3, 12]) {
        assert_eq!(run.supports, n);
        assert!((run.sim_seconds - 0.2).abs() < 0.003, "{}", run.sim_seconds);
        assert_eq!(run.steps, 100);
        assert!(run.max_simulated_supports <= n);
    }
    assert!(r.ratio.is_finite() && r.ratio > 0.0);
}

#[test]
fn the_scaling_bench_rejects_a_non_face_scenario_by_name() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/paper-sim.toml");
    let e = run_face_scaling(&FaceScalingConfig {
        scenario: path,
        supports: vec![3],
        sim_seconds: 0.1,
    })
    .expect_err("paper-sim is no face");
    assert!(matches!(e, FaceScalingError::NotAFace { .. }), "{e}");
    assert!(e.to_string().contains("paper-sim.toml"), "{e}");
}

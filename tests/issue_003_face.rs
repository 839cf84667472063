//! The face twin behaves physically: resting supports stay put, a set support does not move
//! when its neighbour pulls, a lowered support advances by the commanded step, the conveyor
//! stays connected, a uniform face stays straight, the same seed gives the same numbers, and a
//! bad scenario or URDF is a clear error.

use facetwin::face::{FaceScenario, FaceSim};
use std::path::Path;

fn face_text() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/face-30.toml"),
    )
    .expect("shipped face scenario")
}

/// The shipped face with `supports` supports and extra replacements.
fn face(supports: usize, edits: &[(&str, &str)]) -> FaceScenario {
    let mut t = face_text().replace("supports = 30", &format!("supports = {supports}"));
    for (a, b) in edits {
        assert!(t.contains(a), "scenario lacks {a}");
        t = t.replace(a, b);
    }
    FaceScenario::from_toml(&t, Path::new("test-face.toml")).unwrap_or_else(|e| panic!("{e}"))
}

/// The edit that leaves the shipped face's alignment on (as shipped) or turns it off.
fn alignment(on: bool) -> (&'static str, &'static str) {
    const SHIPPED: &str = "enabled = true                # bases";
    (
        SHIPPED,
        if on {
            SHIPPED
        } else {
            "enabled = false # bases"
        },
    )
}

fn base_x(sim: &FaceSim, i: usize) -> f64 {
    sim.sample(i).base_x_m
}

fn pan_x(sim: &FaceSim, i: usize) -> f64 {
    sim.sample(i).pan_x_m
}

#[test]
fn resting_supports_do_not_drift() {
    // Three supports, all simulated (the next group and its neighbour), nothing ever starts.
    let cfg = face(
        3,
        &[
            ("settle_s = 1.0", "settle_s = 100.0"),
            ("max_duration_s = 1000.0", "max_duration_s = 63.0"),
        ],
    );
    let mut sim = FaceSim::new(cfg).expect("face builds");
    while sim.time_s() < 3.0 {
        sim.step();
    }
    assert_eq!(sim.simulated_supports(), 3);
    let x0: Vec<f64> = (0..3).map(|i| base_x(&sim, i)).collect();
    while !sim.finished() {
        sim.step();
    }
    for (i, x) in x0.iter().enumerate() {
        let d = (base_x(&sim, i) - x).abs();
        assert!(d < 1e-4, "base {i} moved {:.4} mm in 60 s", d * 1e3);
    }
}

/// Support 2 of 5 pulled alone (alignment on or off): its set neighbours' bases before its
/// pull, then everything (bases, pans, its ram) when it is set again.
/// Support 2 of a 5-support face advanced alone, aligned or bare; bare without the pull's
/// pre-load, whose pull then shows the conveyor's give in full.
fn single_pull(aligned: bool) -> (f64, FaceSim, Vec<(f64, f64)>, f64) {
    let preload = if aligned {
        "preload_fraction = 0.65"
    } else {
        "preload_fraction = 0.0"
    };
    let cfg = face(
        5,
        &[
            ("preload_fraction = 0.65", preload),
            ("group_size = 2", "group_size = 1"),
            (
                "cycles = 1",
                "cycles = 1\nfirst_support = 2\nlast_support = 2",
            ),
            alignment(aligned),
        ],
    );
    let step = cfg.advance.step_m;
    let mut sim = FaceSim::new(cfg).expect("face builds");
    use facetwin::face::cycle::Phase;
    // run until support 2 starts its advance (its legs come down; the pre-load pulls)
    while sim.cycles[2].phase != Phase::Lowering {
        sim.step();
        assert!(sim.time_s() < 60.0, "support 2 never started");
    }
    let before: Vec<(f64, f64)> = (0..5).map(|i| (base_x(&sim, i), pan_x(&sim, i))).collect();
    let ram0 = sim.sample(2).ram_stroke_m;
    while !(sim.cycles[2].phase == Phase::Set && sim.cycles[2].pulls == 1) {
        sim.step();
        assert!(sim.time_s() < 120.0, "pull never finished");
    }
    for i in [1, 3] {
        let d = (base_x(&sim, i) - before[i].0).abs();
        assert!(d < 5e-4, "set neighbour {i} moved {:.3} mm", d * 1e3);
    }
    (step, sim, before, ram0)
}

#[test]
fn a_set_support_holds_while_its_neighbour_pulls_and_the_puller_advances_one_step() {
    // With the face's alignment (the shipped setting) the base advances by the step, within
    // what a lowered base may overshoot its line and cannot be pushed back from (1.04 mm
    // measured on the shipped face).
    let (step, sim, before, _) = single_pull(true);
    let travel = base_x(&sim, 2) - before[2].0;
    assert!(
        (travel - step).abs() < 1.5e-3,
        "aligned: base travelled {:.2} mm for a {:.0} mm step",
        travel * 1e3,
        step * 1e3
    );
    // Bare, the ram retracts by the step towards its end stop (the ROC leaves up to 2 mm of
    // lag against the floor's friction when the move ends), and what the base falls short of that retraction is exactly what the
    // conveyor gave way.
    let (step, sim, before, ram0) = single_pull(false);
    let stroke = ram0 - sim.sample(2).ram_stroke_m;
    assert!(
        (stroke - step).abs() < 2.5e-3,
        "ram retracted {:.2} mm for a {:.0} mm step",
        stroke * 1e3,
        step * 1e3
    );
    let travel = base_x(&sim, 2) - before[2].0;
    let pan_yield = before[2].1 - pan_x(&sim, 2);
    assert!(
        (travel + pan_yield - stroke).abs() < 1e-3,
        "base travelled {:.2} mm, pan yielded {:.2} mm",
        travel * 1e3,
        pan_yield * 1e3
    );
    assert!(
        pan_yield.abs() < 0.02,
        "pan yielded {:.1} mm",
        pan_yield * 1e3
    );
}

/// One full cycle of a 6-support face with uniform friction and no sensor noise, face
/// alignment on or off.
fn uniform_cycle(aligned: bool) -> (FaceSim, facetwin::face::CycleMetrics) {
    uniform_cycle_with(aligned, 0.65)
}

/// The uniform 6-support face with `preload_fraction` (the shipped face's is 0.65).
fn uniform_cycle_with(aligned: bool, preload: f64) -> (FaceSim, facetwin::face::CycleMetrics) {
    let preload = format!("preload_fraction = {preload:?}");
    let cfg = face(
        6,
        &[
            ("friction_spread = 0.05", "friction_spread = 0.0"),
            ("noise = \"uniform\"", "noise = \"none\""),
            alignment(aligned),
            ("survey_noise_m = 0.2e-3", "survey_noise_m = 0.0"),
            ("preload_fraction = 0.65", &preload),
        ],
    );
    let mut sim = FaceSim::new(cfg).expect("face builds");
    while !sim.finished() {
        sim.step();
    }
    let m = sim.metrics();
    assert!(m.stable, "cycle did not finish: {:?}", m.events);
    let c = m.cycles[0].clone();
    assert_eq!(c.pulls.len(), 6);
    (sim, c)
}

#[test]
fn a_full_cycle_keeps_the_conveyor_connected_and_a_uniform_aligned_face_straight() {
    let (sim, c) = uniform_cycle(true);
    for p in &c.pulls {
        assert!(
            (p.base_travel_mm - 600.0).abs() < 3.0,
            "support {} travelled {} mm",
            p.support,
            p.base_travel_mm
        );
    }
    // every pan-to-pan connector still closed
    let b = &sim.face.world.bodies;
    for w in sim.face.supports.windows(2) {
        let a = b[w[0].pan]
            .position()
            .transform_point(rapier3d::math::Vector::new(0.0, 0.75, 0.15));
        let z = b[w[1].pan]
            .position()
            .transform_point(rapier3d::math::Vector::new(0.0, -0.75, 0.15));
        assert!(
            (a - z).length() < 2e-3,
            "connector open by {:.2} mm",
            (a - z).length() * 1e3
        );
    }
    eprintln!(
        "aligned uniform face: supports {:?} conveyor {:?}",
        c.supports, c.conveyor
    );
    assert!(
        c.supports.lsq_max_mm < 0.5,
        "support line {:.3} mm off straight",
        c.supports.lsq_max_mm
    );
    assert!(
        c.conveyor.lsq_max_mm < 0.5,
        "conveyor line {:.3} mm off straight",
        c.conveyor.lsq_max_mm
    );
    // every base ended on its line, one step on (the face was built straight at x = 0)
    for (i, off) in c.support_offsets_mm.iter().enumerate() {
        assert!(off.abs() < 0.5, "support {i} {off:.3} mm off the line");
    }
}

#[test]
fn without_alignment_the_conveyor_gives_way_under_each_pull_and_the_face_bends() {
    // The bare twin: each pull drags the pulled pan back (the conveyor is held only by the
    // neighbours' rams through the chain), so a base falls short of its step by what its pan
    // gave way, differently along the face. That is the physics the alignment corrects.
    // Without the pull's pre-load: it takes up the pan's give before the pull starts.
    let (_, bare) = uniform_cycle_with(false, 0.0);
    let (_, aligned) = uniform_cycle_with(true, 0.0);
    eprintln!(
        "bare: supports {:?} conveyor {:?}; travel {:?}",
        bare.supports,
        bare.conveyor,
        bare.pulls
            .iter()
            .map(|p| p.base_travel_mm)
            .collect::<Vec<_>>()
    );
    assert!(bare.pulls.iter().all(|p| p.corrections == 0));
    let mean_travel =
        bare.pulls.iter().map(|p| p.base_travel_mm).sum::<f64>() / bare.pulls.len() as f64;
    assert!(mean_travel < 595.0, "bare mean travel {mean_travel:.1} mm");
    assert!(aligned.pulls.iter().any(|p| p.corrections > 0));
    assert!(bare.supports.lsq_max_mm > 4.0 * aligned.supports.lsq_max_mm);
    assert!(bare.conveyor.lsq_max_mm > 4.0 * aligned.conveyor.lsq_max_mm);
}

#[test]
fn the_same_seed_gives_bit_identical_metrics() {
    let run = || {
        let mut sim = FaceSim::new(face(
            4,
            &[("max_duration_s = 1000.0", "max_duration_s = 16.0")],
        ))
        .expect("builds");
        while !sim.finished() {
            sim.step();
        }
        serde_json::to_string(&sim.metrics()).expect("serialises")
            + &format!(
                "{:?}",
                (0..4)
                    .map(|i| sim.sample(i).base_x_m.to_bits())
                    .collect::<Vec<_>>()
            )
    };
    assert_eq!(run(), run());
}

#[test]
fn a_bad_face_scenario_names_file_and_key() {
    let t = face_text().replace("group_size = 2", "group_size = 2\ngroup_sise = 3");
    let e = FaceScenario::from_toml(&t, Path::new("bad-face.toml"))
        .expect_err("unknown key")
        .to_string();
    assert!(
        e.contains("bad-face.toml") && e.contains("group_sise") && e.contains("line"),
        "{e}"
    );
    let t = face_text().replace("snake_supports = 16", "snake_supports = 4");
    let e = FaceScenario::from_toml(&t, Path::new("bad-face.toml"))
        .expect_err("short snake")
        .to_string();
    assert!(e.contains("advance.snake_supports"), "{e}");
    let t = face_text().replace(
        "valve_gain_m3_per_s_v_sqrt_pa = 1e-7",
        "valve_gain_m3_per_s_v_sqrt_pa = -1e-7",
    );
    let e = FaceScenario::from_toml(&t, Path::new("bad-face.toml"))
        .expect_err("negative gain")
        .to_string();
    assert!(e.contains("ram.valve_gain_m3_per_s_v_sqrt_pa"), "{e}");
}

#[test]
fn a_malformed_urdf_names_file_and_element() {
    let dir = tempfile::tempdir().expect("temp dir");
    let good = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/shield_support.urdf"),
    )
    .expect("urdf");
    let bad = dir.path().join("broken_support.urdf");
    std::fs::write(
        &bad,
        good.replace("<child link=\"ram_rod\"/>", "<child link=\"ram_rodd\"/>"),
    )
    .expect("write");
    let t = face_text().replace(
        "[floor]",
        &format!("[urdf]\nsupport = \"{}\"\n\n[floor]", bad.display()),
    );
    let cfg = FaceScenario::from_toml(&t, Path::new("face.toml")).expect("scenario itself is fine");
    let e = FaceSim::new(cfg).err().expect("broken URDF").to_string();
    assert!(
        e.contains("broken_support.urdf") && e.contains("ram_rodd"),
        "{e}"
    );
}

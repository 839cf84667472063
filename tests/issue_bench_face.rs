//! The rapier face scene reproduces the reference engines: held pans let every base advance
//! 614.7–615.0 mm (±1 mm) with ~0.3–0.4 mm straightness; free pans are dragged back ~613 mm while
//! the bases stay put; a sub-breakaway ram force moves nothing; bad friction files are errors
//! that name the file and line.

use std::path::Path;

use facetwin::bench::{
    run_face_bench, BenchError, FaceBenchConfig, FaceBenchReport, FaceVariant, PanHold, RamMode,
};

/// The description's friction coefficients for N = 10 (`friction_N10.txt`).
const FRICTION_N10: [f64; 10] = [
    0.3547912097111927,
    0.2877756879504105,
    0.3717195839822765,
    0.3394736058118728,
    0.21883546957752992,
    0.3951244703273512,
    0.3522279403980706,
    0.3572128610553908,
    0.22562272653510917,
    0.29007718757911344,
];

fn friction_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    let text: String = FRICTION_N10.iter().map(|mu| format!("{mu}\n")).collect();
    std::fs::write(dir.path().join("friction_N10.txt"), text).expect("write friction file");
    dir
}

fn run(dir: &Path, variant: FaceVariant, mode: RamMode) -> FaceBenchReport {
    let cfg = FaceBenchConfig::new(10, variant, mode, dir);
    run_face_bench(&cfg).expect("face bench runs")
}

#[test]
fn held_face_advances_every_base_like_the_reference() {
    let dir = friction_dir();
    let r = run(dir.path(), FaceVariant::Held, RamMode::Hyd);
    // Reference band 614.7–615.0 mm, widened by the 1 mm agreement tolerance.
    assert!(
        r.min_base_travel_mm > 613.7 && r.max_base_travel_mm < 616.0,
        "base travel {:.3}..{:.3} mm",
        r.min_base_travel_mm,
        r.max_base_travel_mm
    );
    assert!(
        r.straightness_mm < 1.4,
        "straightness {:.3} mm",
        r.straightness_mm
    );
    assert!(r.mean_pan_travel_mm.abs() < 0.01, "held pans moved");
}

#[test]
fn weld_joint_and_fixed_pan_agree() {
    let dir = friction_dir();
    let fixed = run(dir.path(), FaceVariant::Held, RamMode::Hyd);
    let mut cfg = FaceBenchConfig::new(10, FaceVariant::Held, RamMode::Hyd, dir.path());
    cfg.pan_hold = PanHold::WeldJoint;
    let welded = run_face_bench(&cfg).expect("face bench runs");
    assert!(
        (fixed.mean_base_travel_mm - welded.mean_base_travel_mm).abs() < 0.2,
        "fixed {:.3} mm vs welded {:.3} mm",
        fixed.mean_base_travel_mm,
        welded.mean_base_travel_mm
    );
    assert!(welded.mean_pan_travel_mm.abs() < 0.05);
}

#[test]
fn free_face_drags_pans_back_and_bases_stay() {
    let dir = friction_dir();
    let r = run(dir.path(), FaceVariant::Free, RamMode::Hyd);
    // Reference "~613 mm" (rounded) ± 1 mm, plus half a millimetre for the rounding.
    assert!(
        r.mean_pan_travel_mm > -614.5 && r.mean_pan_travel_mm < -611.5,
        "pan travel {:.3} mm",
        r.mean_pan_travel_mm
    );
    // Reference ~0.5 mm ± 1 mm.
    assert!(
        r.min_base_travel_mm > -1.0 && r.max_base_travel_mm < 1.5,
        "base travel {:.3}..{:.3} mm",
        r.min_base_travel_mm,
        r.max_base_travel_mm
    );
}

#[test]
fn sub_breakaway_ram_force_moves_nothing() {
    let dir = friction_dir();
    for variant in [FaceVariant::Free, FaceVariant::Held] {
        let r = run(dir.path(), variant, RamMode::Const);
        assert!(
            r.min_base_travel_mm.abs() < 0.01 && r.max_base_travel_mm.abs() < 0.01,
            "{variant:?}: bases moved {:.4}..{:.4} mm",
            r.min_base_travel_mm,
            r.max_base_travel_mm
        );
        assert!(
            r.mean_pan_travel_mm.abs() < 0.05,
            "{variant:?}: pans moved {:.4} mm under 3 kN < 4.4 kN breakaway",
            r.mean_pan_travel_mm
        );
    }
}

#[test]
fn malformed_friction_file_names_file_and_line() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("friction_N3.txt");
    std::fs::write(&path, "0.30\n0.2x5\n0.31\n").expect("write");
    let mut cfg = FaceBenchConfig::new(3, FaceVariant::Held, RamMode::Const, dir.path());
    cfg.sim_seconds = 0.01;
    let err = run_face_bench(&cfg).expect_err("malformed file must fail");
    assert!(
        matches!(err, BenchError::FrictionMalformed { line: 2, .. }),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains("friction_N3.txt:2:") && msg.contains("0.2x5"),
        "{msg}"
    );
}

#[test]
fn short_or_missing_friction_inputs_are_errors() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("friction_N3.txt"), "0.3\n0.3\n").expect("write");
    let mut cfg = FaceBenchConfig::new(3, FaceVariant::Held, RamMode::Const, dir.path());
    cfg.sim_seconds = 0.01;
    let err = run_face_bench(&cfg).expect_err("two values for three supports");
    assert!(
        matches!(
            err,
            BenchError::FrictionCount {
                found: 2,
                expected: 3,
                ..
            }
        ),
        "{err:?}"
    );

    cfg.friction_dir = dir.path().join("no-such-dir");
    let err = run_face_bench(&cfg).expect_err("missing directory");
    assert!(
        matches!(err, BenchError::FrictionDirMissing { .. }),
        "{err:?}"
    );
}

#[test]
fn missing_file_for_n_draws_seeded_friction() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut cfg = FaceBenchConfig::new(4, FaceVariant::Held, RamMode::Const, dir.path());
    cfg.sim_seconds = 0.05;
    let a = run_face_bench(&cfg).expect("seeded draw");
    let b = run_face_bench(&cfg).expect("seeded draw");
    assert_eq!(
        a.friction_source,
        facetwin::bench::FrictionSource::Seeded(0)
    );
    assert_eq!(a.mean_base_travel_mm, b.mean_base_travel_mm);
}

#[test]
fn report_json_has_the_agreed_keys() {
    let dir = friction_dir();
    let mut cfg = FaceBenchConfig::new(10, FaceVariant::Free, RamMode::Hyd, dir.path());
    cfg.sim_seconds = 0.1;
    let r = run_face_bench(&cfg).expect("runs");
    let json = serde_json::to_value(&r).expect("serialises");
    for key in [
        "supports",
        "variant",
        "mode",
        "sim_seconds",
        "wall_seconds",
        "physics_seconds",
        "mean_base_travel_mm",
        "mean_pan_travel_mm",
        "straightness_mm",
    ] {
        assert!(json.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(json["variant"], "free");
    assert_eq!(json["mode"], "hyd");
}

//! The ROC's advantage on the twin: on a small face (4 supports in two groups of two, the
//! shipped face's settings, sensor noise ±50 µm, seeded) `facetwin compare` runs PI and ROC
//! on the same face and seed; the ROC tracks the main pulls several times better than PI,
//! and the pull's pre-load has the oil column compressed before the reference moves.
//!
//! The figures asserted are those this face reaches (README, "Face control"), with a margin
//! of about 30 %: this face's figures are pull max 5.7 mm, mean RMS 1.08 mm and sync
//! max 6.7 mm under ROC against PI's 30 / 15 / 7.2 mm. They fall short of the 3 / 0.5 / 2 mm
//! the face is aiming at; the README says what limits them.

use facetwin::face::cycle::Phase;
use facetwin::face::{FaceScenario, FaceSim};
use std::path::{Path, PathBuf};
use std::process::Command;

fn asset(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// The shipped face cut down to `supports` supports (the snake as short as the conveyor's
/// yaw freedom allows).
fn small_face_text(supports: usize) -> String {
    std::fs::read_to_string(asset("assets/scenarios/face-30.toml"))
        .expect("face-30.toml")
        .replace("supports = 30", &format!("supports = {supports}"))
        .replace("snake_supports = 16", "snake_supports = 15")
        .replace(
            "name = \"face-30-pull-tuned\"",
            &format!("name = \"face-{supports}\""),
        )
}

/// A run's figures read back from its `metrics.json` with a plain JSON reader: per phase
/// (moves, worst max |e|, mean of the RMS) and the pull's sync (max, mean) [mm].
struct Figures {
    stable: bool,
    controller: String,
    pull: (usize, f64, f64),
    push: (usize, f64, f64),
    pull_sync_mm: (f64, f64),
}

fn read_metrics(path: &Path) -> Figures {
    let text = std::fs::read_to_string(path).expect("metrics.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("metrics.json is JSON");
    let cycles = v["cycles"].as_array().expect("cycles");
    assert_eq!(cycles.len(), 1, "{}", path.display());
    let c = &cycles[0];
    let phase = |key: &str| {
        let moves = c[key].as_array().expect(key);
        let max = moves
            .iter()
            .map(|m| m["max_abs_error_mm"].as_f64().expect("max"))
            .fold(0.0, f64::max);
        let rms = moves
            .iter()
            .map(|m| m["rms_error_mm"].as_f64().expect("rms"))
            .sum::<f64>()
            / moves.len().max(1) as f64;
        (moves.len(), max, rms)
    };
    Figures {
        stable: v["stable"].as_bool().expect("stable"),
        controller: v["controller"].as_str().expect("controller").to_string(),
        pull: phase("pulls"),
        push: phase("pushes"),
        pull_sync_mm: (
            c["sync_max_abs_mm"].as_f64().expect("sync max"),
            c["sync_mean_abs_mm"].as_f64().expect("sync mean"),
        ),
    }
}

#[test]
fn compare_shows_the_roc_several_times_better_than_pi_on_the_pulls() {
    let dir = tempfile::tempdir().expect("tempdir");
    let face = dir.path().join("face-4.toml");
    std::fs::write(&face, small_face_text(4)).expect("write face");
    let out = dir.path().join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .args(["compare"])
        .arg(&face)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("facetwin compare");
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(stdout.contains("| pull tracking max |"), "{stdout}");
    assert!(stdout.contains("PI / ROC"), "{stdout}");
    let p = read_metrics(&out.join("pi/metrics.json"));
    let r = read_metrics(&out.join("roc/metrics.json"));
    assert!(p.stable && r.stable);
    assert_eq!(
        (p.controller.as_str(), r.controller.as_str()),
        ("pi", "roc")
    );
    assert_eq!(r.pull.0, 4, "every support made its main pull");
    assert!(r.pull.1 <= 6.0, "ROC pull max {} mm", r.pull.1);
    assert!(r.pull.2 <= 1.3, "ROC pull mean RMS {} mm", r.pull.2);
    assert!(
        p.pull.1 >= 5.0 * r.pull.1,
        "pull max: PI {} mm, ROC {} mm",
        p.pull.1,
        r.pull.1
    );
    assert!(
        p.pull.2 >= 10.0 * r.pull.2,
        "pull RMS: PI {} mm, ROC {} mm",
        p.pull.2,
        r.pull.2
    );
    assert!(
        r.pull_sync_mm.1 < p.pull_sync_mm.1,
        "pull sync mean: PI {} mm, ROC {} mm",
        p.pull_sync_mm.1,
        r.pull_sync_mm.1
    );
    // the pushes are reported too, apart from the pulls
    assert_eq!(r.push.0, 4);
    assert!(r.push.1 > 0.0 && p.push.1 > 0.0);
}

/// While a support's legs come down its ram pulls to `preload_fraction`·μ_mean·m·g on its
/// chamber pressures (without the pre-load its chambers hold what the legs' lowering left,
/// a few kN, under a fifth of it): the pull's reference starts on a compressed oil column.
/// The lowering base stands on its grip meanwhile (at most 0.004 mm measured): the pre-load
/// does not make the pull.
#[test]
fn the_pull_starts_preloaded_and_without_it_unloaded() {
    let (force_n, target_n, moved_m) = pull_start(&small_face_text(4));
    assert!(target_n > 0.0, "the shipped face pre-loads its pulls");
    assert!(
        (force_n - target_n).abs() < 0.1 * target_n,
        "pull force {force_n} N at the pull's start, pre-load {target_n} N"
    );
    assert!(
        moved_m < 1e-4,
        "the base moved {moved_m} m while pre-loaded"
    );
    let bare = small_face_text(4).replace("preload_fraction = 0.8", "preload_fraction = 0.0");
    let preloaded_n = target_n;
    let (force_n, target_n, moved_m) = pull_start(&bare);
    assert_eq!(target_n, 0.0);
    assert!(
        force_n.abs() < 0.2 * preloaded_n,
        "pull force {force_n} N without pre-load ({preloaded_n} N with it)"
    );
    assert!(moved_m < 1e-4, "the base moved {moved_m} m while lowered");
}

/// Support 0's pull force A2·P2 − A1·P1 [N] when its pull starts, the pre-load's target [N]
/// and how far its base moved while its legs came down [m].
fn pull_start(text: &str) -> (f64, f64, f64) {
    let cfg = FaceScenario::from_toml(text, &asset("face-4.toml")).expect("face");
    let fraction = cfg.advance.preload_fraction;
    let friction = cfg.friction_mean;
    let ram = cfg.rams.plant;
    let mut sim = FaceSim::new(cfg).expect("face");
    let weight_n = sim.face.support_mass_kg * 9.81;
    let target_n = fraction * friction * weight_n;
    let mut lowering_base_x: Option<f64> = None;
    while sim.time_s() < 60.0 {
        sim.step();
        let s = sim.sample(0);
        match s.phase {
            Phase::Lowering if lowering_base_x.is_none() => lowering_base_x = Some(s.base_x_m),
            Phase::Pulling => {
                let pull_n = ram.annulus_area_m2 * s.ram_rod_pa - ram.piston_area_m2 * s.ram_cap_pa;
                let moved = (s.base_x_m - lowering_base_x.expect("lowered first")).abs();
                return (pull_n, target_n, moved);
            }
            _ => {}
        }
    }
    panic!("support 0 never started its pull");
}

//! `facetwin bench face-cycle`: one full cycle of a face, timed by phase. Its figures of the
//! face itself (stability, travel, straightness) are those of `facetwin run` on the same
//! scenario: timing a run does not change it. Wall times are not asserted.

use std::path::{Path, PathBuf};
use std::process::Command;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn json_of(stdout: &[u8]) -> serde_json::Value {
    let text = String::from_utf8_lossy(stdout);
    let line = text.lines().last().expect("a JSON line");
    serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}"))
}

#[test]
fn the_cycle_bench_times_the_same_run_as_facetwin_run() {
    let dir = tempfile::tempdir().expect("temp dir");
    let face = fixture("face-small.toml");
    let bench = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .args(["bench", "face-cycle", "--json", "--scenario"])
        .arg(&face)
        .arg("--out")
        .arg(dir.path().join("bench"))
        .output()
        .expect("facetwin bench face-cycle");
    assert!(
        bench.status.success(),
        "{}",
        String::from_utf8_lossy(&bench.stderr)
    );
    let b = json_of(&bench.stdout);
    assert_eq!(b["supports"], 4);
    assert_eq!(b["stable"], true);
    assert!(b["rrd_mb"].is_null(), "no rerun log without --log");
    // every phase is accounted for, and the shares add up
    let phases = b["times"]["phases"].as_array().expect("phases");
    assert_eq!(phases.len(), 7);
    let share: f64 = phases.iter().map(|p| p["share"].as_f64().unwrap()).sum();
    assert!((share - 1.0).abs() < 1e-9, "{share}");
    let mean = b["times"]["mean_simulated_supports"].as_f64().unwrap();
    let max = b["times"]["max_simulated_supports"].as_u64().unwrap();
    let push_only = b["times"]["mean_push_only_supports"].as_f64().unwrap();
    assert!(mean > 0.0 && mean <= max as f64 && max <= 4, "{mean} {max}");
    assert!((0.0..=mean).contains(&push_only), "{push_only}");
    if cfg!(target_os = "linux") {
        assert!(b["peak_rss_mb"].as_f64().unwrap() > 0.0);
    }
    assert!(b["csv_mb"].as_f64().unwrap() > 0.0);

    // the same face through `facetwin run`: the same steps, travel and straightness
    let out = dir.path().join("run");
    let run = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .args(["run", "--headless"])
        .arg(&face)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("facetwin run");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let m: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("metrics.json")).expect("metrics.json"),
    )
    .expect("metrics JSON");
    assert_eq!(m["steps"], b["steps"]);
    assert_eq!(m["mean_base_travel_mm"], b["mean_base_travel_mm"]);
    let last = m["cycles"]
        .as_array()
        .and_then(|c| c.last())
        .expect("a cycle");
    assert_eq!(last["conveyor"]["lsq_max_mm"], b["conveyor_lsq_max_mm"]);
    assert_eq!(last["supports"]["lsq_max_mm"], b["supports_lsq_max_mm"]);
}

#[test]
fn the_cycle_bench_names_a_scenario_that_is_no_face() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/paper-sim.toml");
    let bench = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .args(["bench", "face-cycle", "--supports", "4", "--scenario"])
        .arg(&paper)
        .arg("--out")
        .arg(dir.path())
        .output()
        .expect("facetwin bench face-cycle");
    assert!(!bench.status.success());
    let err = String::from_utf8_lossy(&bench.stderr);
    assert!(err.contains("paper-sim.toml"), "{err}");
}

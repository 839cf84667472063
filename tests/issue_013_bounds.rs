//! Every duration, period, count, size, latency and timeout a user types is checked against its
//! documented range before any work starts: out of range is a clean error naming the file and
//! key (or the command-line flag), not an allocation abort, a hang or a panic.

use facetwin::backend::modbus::map::ChannelMap;
use facetwin::backend::modbus::Fault;
use facetwin::face::FaceScenario;
use facetwin::scenario::Scenario;
use facetwin::study::Study;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn asset(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn text(path: &str) -> String {
    std::fs::read_to_string(asset(path)).expect("shipped file")
}

/// `text` with `from` (which must be there) replaced by `to`.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "no `{from}` to replace");
    text.replacen(from, to, 1)
}

fn scenario_error(from: &str, to: &str) -> String {
    let t = edit(&text("assets/scenarios/paper-sim.toml"), from, to);
    Scenario::from_toml(&t, Path::new("bad.toml"))
        .expect_err("scenario must be rejected")
        .to_string()
}

fn face_error(from: &str, to: &str) -> String {
    let t = edit(&text("assets/scenarios/face-30.toml"), from, to);
    FaceScenario::from_toml(&t, Path::new("bad-face.toml"))
        .expect_err("face scenario must be rejected")
        .to_string()
}

fn map_error(from: &str, to: &str) -> String {
    let t = edit(&text("assets/rig/paper-rig.toml"), from, to);
    ChannelMap::from_toml(&t, Path::new("bad-rig.toml"))
        .expect_err("map must be rejected")
        .to_string()
}

fn study_error(axes: &str) -> String {
    let t = format!(
        "name = \"bad\"\nbase = \"{}\"\nreplicates = 1000\n{axes}",
        asset("tests/fixtures/face-small.toml").display()
    );
    Study::from_toml(&t, Path::new("bad-study.toml"))
        .expect_err("study must be rejected")
        .to_string()
}

/// The binary with `args`, which must fail: its stderr.
fn cli_error(args: &[&str]) -> String {
    let out: Output = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .args(args)
        .output()
        .expect("run facetwin");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success() && out.status.code().is_some(),
        "facetwin {args:?} must exit with an error code (not succeed, not be killed): {}\n{err}",
        out.status
    );
    assert!(!err.contains("panicked"), "{err}");
    err
}

#[test]
fn a_day_long_simulated_duration_is_the_limit_and_1e12_s_is_refused() {
    let e = scenario_error("duration_s = 13.0", "duration_s = 1e12");
    assert!(e.contains("bad.toml") && e.contains("`duration_s`"), "{e}");
    assert!(e.contains("86400") && e.contains("1e12"), "{e}");
    // Within the day, but 2 cylinders at 1 kHz for 24 h would record 1.7·10⁸ cylinder-samples.
    let e = scenario_error("duration_s = 13.0", "duration_s = 86400.0");
    assert!(
        e.contains("`duration_s`") && e.contains("cylinder-samples"),
        "{e}"
    );
    let e = scenario_error("duration_s = 9.0", "duration_s = 1e12");
    assert!(e.contains("`reference.duration_s`"), "{e}");
    let e = face_error("max_duration_s = 1000.0", "max_duration_s = 1e12");
    assert!(
        e.contains("bad-face.toml") && e.contains("`max_duration_s`"),
        "{e}"
    );
    let e = face_error("settle_s = 1.0", "settle_s = inf");
    assert!(e.contains("`settle_s`"), "{e}");
}

#[test]
fn a_1e_15_s_plant_substep_is_refused_by_name_and_so_is_a_huge_substep_ratio() {
    let e = scenario_error("plant_substep_s = 0.0002", "plant_substep_s = 1e-15");
    assert!(
        e.contains("bad.toml") && e.contains("`plant_substep_s`"),
        "{e}"
    );
    assert!(e.contains("1e-15"), "short numbers in the message: {e}");
    // Each end within range, but 10⁵ sub-steps in every 0.1 s sample.
    let t = edit(
        &edit(
            &text("assets/scenarios/paper-sim.toml"),
            "control_period_s = 0.001",
            "control_period_s = 0.1",
        ),
        "plant_substep_s = 0.0002",
        "plant_substep_s = 1e-6",
    );
    let e = Scenario::from_toml(&t, Path::new("bad.toml"))
        .expect_err("ratio")
        .to_string();
    assert!(
        e.contains("`plant_substep_s`") && e.contains("sub-steps per control_period_s"),
        "{e}"
    );
    let e = face_error(
        "hydraulic_substep_s = 0.0001",
        "hydraulic_substep_s = 1e-15",
    );
    assert!(e.contains("`hydraulic_substep_s`"), "{e}");
    let e = face_error("physics_dt_s = 0.002", "physics_dt_s = nan");
    assert!(e.contains("`physics_dt_s`"), "{e}");
    let e = face_error("pull_duration_s = 6.0", "pull_duration_s = 1e-300");
    assert!(e.contains("`advance.pull_duration_s`"), "{e}");
    let e = face_error("snake_supports = 16", "snake_supports = 1000000");
    assert!(e.contains("`advance.snake_supports`"), "{e}");
}

#[test]
fn rig_map_periods_timeouts_cycles_and_addresses_are_bounded() {
    let e = map_error("read_timeout_s = 0.01", "read_timeout_s = 1e30");
    assert!(
        e.contains("bad-rig.toml") && e.contains("`read_timeout_s`"),
        "{e}"
    );
    let e = map_error("period_s = 0.005", "period_s = 1e-9");
    assert!(e.contains("`period_s`"), "{e}");
    let e = map_error("device_timeout_s = 0.05", "device_timeout_s = 0.001");
    assert!(
        e.contains("`watchdog.device_timeout_s`") && e.contains("period_s"),
        "{e}"
    );
    let e = map_error("stale_cycles = 5", "stale_cycles = 1000000000");
    assert!(e.contains("`watchdog.stale_cycles`"), "{e}");
    // An address near u32::MAX must not wrap round to a small one.
    let e = map_error(
        "address = 1\ntype = \"u16\"",
        "address = 4294967295\ntype = \"u32\"",
    );
    assert!(e.contains("`position[2].address`"), "{e}");
}

#[test]
fn a_study_is_counted_before_its_cases_are_made() {
    let e = study_error(
        "[[axis]]\nkey = \"floor.friction_spread\"\nmin = 0.0\nmax = 0.1\nsteps = 9000000000000000000\n",
    );
    assert!(
        e.contains("bad-study.toml") && e.contains("`axis[0].steps`"),
        "{e}"
    );
    // 1000 × 1000 points × 1000 replicates: refused by count, without making 10⁹ cases.
    let axis =
        |key: &str| format!("[[axis]]\nkey = \"{key}\"\nmin = 0.1\nmax = 0.2\nsteps = 1000\n");
    let e = study_error(&format!(
        "{}{}",
        axis("floor.friction_mean"),
        axis("floor.friction_spread")
    ));
    assert!(
        e.contains("`axis`") && e.contains("1000000000 cases"),
        "{e}"
    );
    let e = study_error(
        "[[axis]]\nkey = \"supports\"\nmin = 1\nmax = 9223372036854775807\n[design]\nmethod = \"random\"\nsamples = 2\n",
    );
    assert!(e.contains("`axis[0].max`") && e.contains("2^53"), "{e}");
}

#[test]
fn fault_specs_are_bounded() {
    assert!("delay@1:0.05".parse::<Fault>().is_ok());
    let e = "delay@1:1e30".parse::<Fault>().expect_err("huge delay");
    assert!(e.to_string().contains("delay `1e30`"), "{e}");
    assert!("drop@1e30".parse::<Fault>().is_err());
    assert!("freeze@1:100000".parse::<Fault>().is_err());
}

#[test]
fn a_100000_px_snapshot_is_refused_by_flag() {
    let dir = tempfile::tempdir().expect("temp dir");
    let png = dir.path().join("frame.png");
    let png = png.to_str().expect("utf-8 path");
    let e = cli_error(&["snapshot", "--out", png, "--size", "100000x100000"]);
    assert!(e.contains("--size") && e.contains("8192"), "{e}");
    let e = cli_error(&["snapshot", "--out", png, "--size", "0x720"]);
    assert!(e.contains("--size"), "{e}");
    let e = cli_error(&["snapshot", "--out", png, "--demo-supports", "100000000"]);
    assert!(e.contains("--demo-supports"), "{e}");
    let e = cli_error(&["snapshot", "--out", png, "--at", "inf"]);
    assert!(e.contains("--at"), "{e}");
    assert!(!Path::new(png).exists(), "nothing rendered");
}

#[test]
fn a_1e30_ms_emulator_latency_is_refused_by_flag() {
    let map = asset("assets/rig/paper-rig.toml");
    let map = map.to_str().expect("utf-8 path");
    let e = cli_error(&["rig-emulator", "--map", map, "--latency-ms", "1e30"]);
    assert!(e.contains("--latency-ms") && e.contains("5000"), "{e}");
    let e = cli_error(&["rig-emulator", "--map", map, "--latency-ms", "nan"]);
    assert!(e.contains("--latency-ms"), "{e}");
    let e = cli_error(&["rig-emulator", "--map", map, "--duration-s", "0"]);
    assert!(e.contains("--duration-s"), "{e}");
    let e = cli_error(&["rig-emulator", "--map", map, "--fault", "delay@1:1e30"]);
    assert!(e.contains("--fault"), "{e}");
    let e = cli_error(&[
        "study", "run", "x.toml", "--db", "x.sqlite", "--jobs", "1000000",
    ]);
    assert!(e.contains("--jobs"), "{e}");
    let e = cli_error(&["bench", "render", "--frames", "18446744073709551615"]);
    assert!(e.contains("--frames"), "{e}");
}

#[test]
fn a_scenario_of_1e12_s_run_from_the_command_line_fails_at_once_naming_the_key() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("long.toml");
    std::fs::write(
        &file,
        edit(
            &text("assets/scenarios/paper-sim.toml"),
            "duration_s = 13.0",
            "duration_s = 1e12",
        ),
    )
    .expect("write scenario");
    let out = dir.path().join("out");
    let e = cli_error(&[
        "run",
        file.to_str().expect("utf-8 path"),
        "--headless",
        "--out",
        out.to_str().expect("utf-8 path"),
    ]);
    assert!(e.contains("long.toml") && e.contains("`duration_s`"), "{e}");
}

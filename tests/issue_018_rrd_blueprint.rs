//! A face run's `.rrd` carries a blueprint, read back by rerun's own SDK: a 3D view of the face
//! and time-series views of the first group's ram strokes against their references, their
//! errors, their leg pressures, and the straightness per cycle; a recording without one fails
//! that check.
//!
//! The read-back is `tests/rrd_check.py` (rerun-sdk 0.36.3); without it the check is skipped
//! with a message, except under CI (`CI` set), where a missing rerun-sdk fails the test.

use facetwin::app::run::{run_face_scenario, run_scenario};
use facetwin::face::{FaceScenario, FaceSim};
use facetwin::recording_log::LogTarget;
use std::path::Path;
use std::process::{Command, Stdio};

const CHECK: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/rrd_check.py");

fn rerun_sdk_available() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import rerun"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI: python3 cannot import rerun (pip install \"rerun-sdk[datafusion]==0.36.3\")"
        );
        eprintln!("skipped: python3 cannot import rerun; the blueprint was not read back");
    }
    ok
}

fn rrd_check(rrd: &Path, args: &[String]) -> (bool, String) {
    let out = Command::new("python3")
        .arg(CHECK)
        .arg(rrd)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("run python3");
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    println!("{text}");
    (out.status.success(), text)
}

/// The checks of the face blueprint for a face whose first group is `group`.
fn blueprint_args(group: &[usize]) -> Vec<String> {
    let mut args = Vec::new();
    for view in [
        "3D:face",
        "TimeSeries:ram stroke and reference",
        "TimeSeries:ram error",
        "TimeSeries:leg pressures",
        "TimeSeries:straightness per cycle",
    ] {
        args.extend(["--blueprint-view".to_owned(), view.to_owned()]);
    }
    for i in group {
        for channel in [
            "ram/stroke_m",
            "ram/reference_m",
            "ram/error_m",
            "legs/0/cap_pressure_pa",
            "legs/1/cap_pressure_pa",
        ] {
            args.extend([
                "--blueprint-query".to_owned(),
                format!("/face/support/{i:03}/{channel}"),
            ]);
        }
    }
    args.extend([
        "--blueprint-query".to_owned(),
        "/face/straightness".to_owned(),
    ]);
    args
}

#[test]
fn a_face_recording_opens_with_its_blueprint() {
    let dir = tempfile::tempdir().expect("temp dir");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/face-30.toml"),
    )
    .expect("shipped face")
    .replace("supports = 30", "supports = 6")
    .replace("max_duration_s = 1000.0", "max_duration_s = 3.0");
    let scenario = dir.path().join("face6.toml");
    std::fs::write(&scenario, &text).expect("write");
    let cfg = FaceScenario::from_toml(&text, &scenario).expect("face scenario");
    let group = FaceSim::new(cfg).expect("face builds").sequencer.groups[0].clone();
    assert_eq!(
        group.len(),
        2,
        "the shipped face pulls two supports at once"
    );
    let out = dir.path().join("out");
    let rrd = out.join("run.rrd");
    run_face_scenario(&scenario, &out, None, Some(&LogTarget::File(rrd.clone())))
        .expect("face run");
    if !rerun_sdk_available() {
        return;
    }
    let mut args = blueprint_args(&group);
    // the group's channels the blueprint shows are logged
    for i in &group {
        args.extend([
            "--entity".to_owned(),
            format!("/face/support/{i:03}/ram/reference_m"),
        ]);
    }
    args.extend(["--entity".to_owned(), "/face/shearer".to_owned()]);
    args.extend(["--entity".to_owned(), "/face/lines/coal_face".to_owned()]);
    let (ok, text) = rrd_check(&rrd, &args);
    assert!(ok && text.contains(" passed, 0 failed"), "{text}");

    // a view of a support outside the first group is not what the blueprint shows
    let (ok, text) = rrd_check(
        &rrd,
        &[
            "--blueprint-query".to_owned(),
            "/face/support/005/ram/stroke_m".to_owned(),
        ],
    );
    assert!(!ok && text.contains("1 failed"), "{text}");
}

#[test]
fn a_recording_without_a_blueprint_fails_the_check() {
    let dir = tempfile::tempdir().expect("temp dir");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/paper-sim.toml"),
    )
    .expect("shipped scenario")
    .replacen("\nduration_s = 13.0", "\nduration_s = 0.2", 1);
    let scenario = dir.path().join("short.toml");
    std::fs::write(&scenario, text).expect("write");
    let rrd = dir.path().join("plant.rrd");
    run_scenario(
        &scenario,
        &dir.path().join("out"),
        None,
        Some(&LogTarget::File(rrd.clone())),
    )
    .expect("standalone run");
    if !rerun_sdk_available() {
        return;
    }
    let (ok, text) = rrd_check(&rrd, &blueprint_args(&[0]));
    assert!(!ok && text.contains("FAIL a blueprint is stored"), "{text}");
}

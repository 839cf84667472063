//! A run logged to a `.rrd` reads back complete — entities, static geometry, one `sim_time` row
//! per sample, scalars equal to the run's CSV — and stays complete when the run ends in an error.
//!
//! The read-back is independent of the writer: `tests/rrd_check.py` uses rerun's Python SDK and
//! `rerun rrd verify`. Without them these checks are skipped with a message, except under CI
//! (`CI` set), where a missing rerun-sdk fails the test.

use facetwin::app::run::{run_face_scenario, run_scenario};
use facetwin::app::AppError;
use facetwin::recording_log::{
    entity_path, log_recording, Axis, LogError, LogTarget, Pose, RunLogger, Shape,
};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const CHECK: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/rrd_check.py");

/// The shipped two-cylinder scenario, cut to 0.5 s (501 samples at 1 kHz).
fn short_scenario(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/paper-sim.toml"),
    )
    .expect("shipped scenario");
    assert!(
        text.contains("\nduration_s = 13.0"),
        "scenario layout changed"
    );
    let path = dir.join("short.toml");
    std::fs::write(
        &path,
        text.replacen("\nduration_s = 13.0", "\nduration_s = 0.5", 1),
    )
    .expect("write scenario");
    path
}

fn command_succeeds(program: &str, args: &[&str]) -> bool {
    Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// True when python3 can import rerun and the `rerun` CLI runs; under CI, panics otherwise.
fn rerun_sdk_available() -> bool {
    let available = command_succeeds("python3", &["-c", "import rerun"])
        && command_succeeds("timeout", &["60", "rerun", "--version"]);
    if !available {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI: python3 cannot import rerun (pip install \"rerun-sdk[datafusion]==0.36.3\")"
        );
        eprintln!("skipped: python3 cannot import rerun; the .rrd read-back was not checked");
    }
    available
}

/// Run `tests/rrd_check.py` on `rrd` with `args`; returns (success, its output).
fn rrd_check(rrd: &Path, args: &[&str]) -> (bool, String) {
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

fn assert_all_passed(ok: bool, text: &str) {
    let last = text
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("");
    assert!(
        ok && last.ends_with(" passed, 0 failed"),
        "rrd check failed:\n{text}"
    );
}

/// Entities and comparisons every standalone run of the two-cylinder scenario must pass.
fn standalone_expectations(csv: &Path) -> Vec<String> {
    let mut args = vec!["--csv".to_owned(), csv.display().to_string()];
    for e in [
        "/reference_m",
        "/cylinder/1/position_m",
        "/cylinder/2/position_m",
        "/cylinder/1/cap_pressure_pa",
        "/cylinder/1/rod",
        "/events",
    ] {
        args.extend(["--entity".to_owned(), e.to_owned()]);
    }
    for e in [
        "/cylinder/1/barrel",
        "/cylinder/1/rod",
        "/cylinder/2/barrel",
        "/cylinder/2/rod",
    ] {
        args.extend(["--static".to_owned(), e.to_owned()]);
    }
    for (entity, column) in [
        ("/reference_m", "reference_m"),
        ("/cylinder/1/position_m", "c1_position_m"),
        ("/cylinder/2/position_m", "c2_position_m"),
        ("/cylinder/1/command_v", "c1_command_v"),
        ("/cylinder/2/cap_pressure_pa", "c2_cap_pressure_pa"),
        ("/cylinder/1/velocity_est_m_s", "c1_velocity_est_m_s"),
        (
            "/cylinder/2/disturbance_est_m_s3",
            "c2_disturbance_est_m_s3",
        ),
    ] {
        args.extend(["--compare".to_owned(), format!("{entity}={column}")]);
    }
    args
}

#[test]
fn standalone_run_reads_back_equal_to_its_csv() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = short_scenario(dir.path());
    let out = dir.path().join("out");
    let rrd = dir.path().join("run.rrd");
    run_scenario(&scenario, &out, None, Some(&LogTarget::File(rrd.clone())))
        .expect("run the short scenario");
    let size = std::fs::metadata(&rrd).expect("rrd written").len();
    assert!(size > 1000, "rrd is only {size} bytes");
    if !rerun_sdk_available() {
        return;
    }
    let mut args = standalone_expectations(&out.join("timeseries.csv"));
    args.extend(["--text", "/events", "--text-contains", "run finished"].map(String::from));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (ok, text) = rrd_check(&rrd, &args);
    assert_all_passed(ok, &text);
    assert!(text.contains("501 rows on the sim_time timeline"), "{text}");
}

#[test]
fn run_failing_after_logging_leaves_a_complete_rrd() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = short_scenario(dir.path());
    // `metrics.json` is a folder: writing it fails after the whole run was logged (and its
    // `timeseries.csv` written).
    let blocked = dir.path().join("blocked");
    std::fs::create_dir_all(blocked.join("metrics.json")).expect("create folder");
    let rrd = dir.path().join("failed.rrd");
    let err = run_scenario(
        &scenario,
        &blocked,
        None,
        Some(&LogTarget::File(rrd.clone())),
    )
    .expect_err("writing metrics.json onto a folder must fail");
    assert!(matches!(err, AppError::Output(_)), "{err}");
    assert!(err.to_string().contains("metrics.json"), "{err}");
    if !rerun_sdk_available() {
        return;
    }
    // The same run's CSV, written elsewhere, is the reference for the failed run's log.
    let good = dir.path().join("good");
    run_scenario(&scenario, &good, None, None).expect("run without a log");
    let mut args = standalone_expectations(&good.join("timeseries.csv"));
    args.extend(["--text", "/events", "--text-contains", "cannot write"].map(String::from));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (ok, text) = rrd_check(&rrd, &args);
    assert_all_passed(ok, &text);
}

/// An output folder that cannot be made fails the run before it starts (`timeseries.csv` is
/// written as the run goes), naming the folder; the log still closes complete (its footer
/// written).
#[test]
fn an_output_folder_that_is_a_file_fails_before_the_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = short_scenario(dir.path());
    let blocked = dir.path().join("not_a_folder");
    std::fs::write(&blocked, "").expect("write file");
    let rrd = dir.path().join("early.rrd");
    let err = run_scenario(
        &scenario,
        &blocked,
        None,
        Some(&LogTarget::File(rrd.clone())),
    )
    .expect_err("writing into a file must fail");
    assert!(matches!(err, AppError::Output(_)), "{err}");
    assert!(err.to_string().contains("not_a_folder"), "{err}");
    if !rerun_sdk_available() {
        return;
    }
    let (ok, text) = rrd_check(&rrd, &["--verify-only"]);
    assert_all_passed(ok, &text);
}

#[derive(Debug, thiserror::Error)]
enum TwinFault {
    #[error("support 2 canopy left the roof at step {0}")]
    LostContact(i64),
    #[error(transparent)]
    Log(#[from] LogError),
}

/// A stand-in for the twin's run loop: logs geometry, then per step poses, scalars and a line,
/// and fails at `fault_step` by returning the error past the logger it owns.
fn twin_like_run(rrd: &Path, fault_step: i64) -> Result<(), TwinFault> {
    let logger = RunLogger::new("facetwin-test", &LogTarget::File(rrd.to_path_buf()))?;
    for support in 1..=3 {
        logger.log_static_shape(
            &entity_path::support_link(support, "canopy"),
            &Shape::Box {
                half_extents_m: [2.0, 0.74, 0.1],
            },
            Pose::from_translation_m([0.5, 0.0, 0.0]),
            [90, 120, 200, 255],
        )?;
        logger.log_static_shape(
            &entity_path::support_link(support, "ram_barrel"),
            &Shape::Cylinder {
                radius_m: 0.08,
                half_length_m: 0.5,
                axis: Axis::Y,
            },
            Pose::IDENTITY,
            [150, 150, 160, 255],
        )?;
    }
    logger.log_static_shape(
        &entity_path::pan(1),
        &Shape::Mesh {
            vertices_m: vec![[0.0, 0.0, 0.0], [1.5, 0.0, 0.0], [0.0, 0.8, 0.0]],
            triangles: vec![[0, 1, 2]],
        },
        Pose::IDENTITY,
        [200, 160, 60, 255],
    )?;
    for step in 0..100 {
        let t_s = step as f64 * 0.01;
        logger.set_time(t_s, step);
        let mut tips = Vec::new();
        for support in 1..=3 {
            let y_m = (support - 1) as f32 * 1.75;
            let z_m = 2.0 + 0.01 * t_s as f32;
            logger.log_transform(
                &entity_path::support_link(support, "canopy"),
                Pose::from_translation_m([0.0, y_m, z_m]),
            )?;
            logger.log_scalars(&[
                (
                    &entity_path::support_cylinder(support, "ram", entity_path::STROKE_M),
                    0.1 * t_s,
                ),
                (
                    &entity_path::support_cylinder(support, "ram", entity_path::CAP_PRESSURE_PA),
                    2.0e7,
                ),
            ])?;
            tips.push([2.5, y_m, z_m]);
        }
        logger.log_line_strip(entity_path::SUPPORT_LINE, &tips, [255, 255, 0, 255])?;
        logger.log_scalar(entity_path::SUPPORT_STRAIGHTNESS_RMS_MM, 0.0)?;
        if step == fault_step {
            let fault = TwinFault::LostContact(step);
            logger.log_text_at_level(entity_path::EVENTS, &fault.to_string(), "ERROR")?;
            return Err(fault);
        }
    }
    logger.flush_and_close()?;
    Ok(())
}

#[test]
fn twin_run_failing_mid_run_leaves_a_complete_rrd() {
    let dir = tempfile::tempdir().expect("tempdir");
    let rrd = dir.path().join("fault.rrd");
    let err = twin_like_run(&rrd, 6).expect_err("the run faults at step 6");
    assert!(matches!(err, TwinFault::LostContact(6)), "{err}");
    if !rerun_sdk_available() {
        return;
    }
    let canopy = entity_path::support_link(2, "canopy");
    let stroke = entity_path::support_cylinder(3, "ram", entity_path::STROKE_M);
    let pan = entity_path::pan(1);
    let barrel = entity_path::support_link(1, "ram_barrel");
    let args = [
        "--rows",
        "7",
        "--entity",
        &canopy,
        "--entity",
        &stroke,
        "--entity",
        entity_path::SUPPORT_LINE,
        "--static",
        &canopy,
        "--static",
        &barrel,
        "--static",
        &pan,
        "--text",
        entity_path::EVENTS,
        "--text-contains",
        "left the roof at step 6",
    ];
    let (ok, text) = rrd_check(&rrd, &args);
    assert_all_passed(ok, &text);
}

#[test]
fn truncated_rrd_fails_the_check() {
    let dir = tempfile::tempdir().expect("tempdir");
    let rrd = dir.path().join("full.rrd");
    twin_like_run(&rrd, i64::MAX).expect("a run without fault");
    if !rerun_sdk_available() {
        return;
    }
    let (ok, text) = rrd_check(&rrd, &["--verify-only"]);
    assert_all_passed(ok, &text);
    // Cutting the end off (as an exit before the logger drops would) must be caught.
    let bytes = std::fs::read(&rrd).expect("read rrd");
    let cut = dir.path().join("cut.rrd");
    std::fs::write(&cut, &bytes[..bytes.len() * 3 / 4]).expect("write cut rrd");
    let (ok, text) = rrd_check(&cut, &["--verify-only"]);
    assert!(!ok && text.contains("0 passed, 1 failed"), "{text}");
}

#[test]
fn connecting_without_a_viewer_is_a_clear_error() {
    // A loopback port that nothing listens on.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("free port")
        .port();
    let target = LogTarget::Connect(Some(format!("127.0.0.1:{port}")));
    match RunLogger::new("facetwin-test", &target) {
        Err(LogError::Connect { url, .. }) => {
            assert_eq!(url, format!("rerun+http://127.0.0.1:{port}/proxy"));
        }
        Err(e) => panic!("unexpected error: {e}"),
        Ok(_) => panic!("connected to port {port}, where nothing listens"),
    }
}

#[test]
fn bad_geometry_and_poses_are_errors_naming_the_entity() {
    let dir = tempfile::tempdir().expect("tempdir");
    let logger = RunLogger::new(
        "facetwin-test",
        &LogTarget::File(dir.path().join("bad.rrd")),
    )
    .expect("open");
    let cases: [(&str, Result<(), LogError>); 4] = [
        (
            "/face/support/001/ram_barrel",
            logger.log_static_shape(
                "/face/support/001/ram_barrel",
                &Shape::Cylinder {
                    radius_m: -0.1,
                    half_length_m: 0.5,
                    axis: Axis::Z,
                },
                Pose::IDENTITY,
                [0; 4],
            ),
        ),
        (
            "/face/pan/001",
            logger.log_static_shape(
                "/face/pan/001",
                &Shape::Mesh {
                    vertices_m: vec![[0.0; 3]; 2],
                    triangles: vec![[0, 1, 2]],
                },
                Pose::IDENTITY,
                [0; 4],
            ),
        ),
        (
            "/face/support/001/canopy",
            logger.log_transform(
                "/face/support/001/canopy",
                Pose::from_translation_m([f32::NAN, 0.0, 0.0]),
            ),
        ),
        (
            "/cylinder/1/position_m",
            logger.log_scalar_series("/cylinder/1/position_m", &[0.0, 1.0], &[0], &[1.0, 2.0]),
        ),
    ];
    for (entity, result) in cases {
        match result {
            Err(e @ LogError::Invalid { .. }) => {
                assert!(e.to_string().starts_with(entity), "{e}")
            }
            other => panic!("{entity}: expected Invalid, got {other:?}"),
        }
    }
    logger.flush_and_close().expect("close");
}

#[test]
fn entity_paths_follow_the_convention() {
    assert_eq!(
        entity_path::support_link(17, "canopy"),
        "/face/support/017/canopy"
    );
    assert_eq!(
        entity_path::support_cylinder(17, "ram", entity_path::ROD_PRESSURE_PA),
        "/face/support/017/ram/rod_pressure_pa"
    );
    assert_eq!(entity_path::pan(17), "/face/pan/017");
    assert_eq!(
        entity_path::support_link(1234, "base"),
        "/face/support/1234/base"
    );
    assert_eq!(
        entity_path::standalone_cylinder(1, "position_m"),
        "/cylinder/1/position_m"
    );
    assert_eq!(
        LogTarget::Connect(None).connect_url().as_deref(),
        Some("rerun+http://127.0.0.1:9876/proxy")
    );
    assert_eq!(
        LogTarget::Connect(Some("rerun+http://127.0.0.1:9000/proxy".into()))
            .connect_url()
            .as_deref(),
        Some("rerun+http://127.0.0.1:9000/proxy")
    );
}

#[test]
fn log_recording_of_an_empty_recording_is_fine() {
    let dir = tempfile::tempdir().expect("tempdir");
    let logger =
        RunLogger::new("facetwin-test", &LogTarget::File(dir.path().join("e.rrd"))).expect("open");
    let rec = facetwin::sim::Recording::with_capacity(1, 0, 10.0);
    log_recording(&logger, &rec, "empty").expect("log");
    logger.flush_and_close().expect("close");
}

#[test]
fn a_face_run_logs_geometry_transforms_and_cylinder_scalars() {
    let dir = tempfile::tempdir().expect("temp dir");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/face-30.toml"),
    )
    .expect("shipped face")
    .replace("supports = 30", "supports = 3")
    .replace("max_duration_s = 1000.0", "max_duration_s = 4.0");
    let scenario = dir.path().join("face3.toml");
    std::fs::write(&scenario, text).expect("write");
    // the recording goes into the output folder, which does not exist yet
    let out = dir.path().join("out");
    let rrd = out.join("run.rrd");
    run_face_scenario(&scenario, &out, None, Some(&LogTarget::File(rrd.clone())))
        .expect("face run");
    if !rerun_sdk_available() {
        return;
    }
    let csv = out.join("face_timeseries.csv");
    let (ok, text) = rrd_check(
        &rrd,
        &[
            "--csv",
            csv.to_str().expect("utf-8 path"),
            "--entity",
            "/face/support/000/base",
            "--entity",
            "/face/pan/002/line_pan",
            "--static",
            "/face/support/001/canopy/shape0",
            "--csv-rows-at-least",
            // scalars are logged when they changed by more than 1 µm / 1 kPa: what the viewer
            // shows is within that of the CSV (which prints 10 digits)
            "--compare-latest",
            "/face/support/000/ram/stroke_m=s0_ram_stroke_m@1.01e-6",
            "--compare-latest",
            "/face/support/002/legs/cap_pressure_pa=s2_leg_cap_pa@1.01e3",
            "--compare-latest",
            "/face/support/001/ram/error_m=s1_ram_error_m@1.01e-6",
            "--text",
            "/events",
        ],
    );
    assert_all_passed(ok, &text);
}

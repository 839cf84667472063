//! The viewer opens a real window (Xvfb in CI), renders frames, applies scripted
//! camera moves, pause, selection and a controller switch, and exits 0 on `quit`.

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const SCRIPT: &str = "\
wait 5
orbit 80 -20
zoom 1
pan 20 0
select 5
key C
key V
pause
step
play
key A
wait 30
key H
quit
";

/// Whether a display is there; without one the test is skipped, except in CI (Xvfb).
fn display_or_skip() -> bool {
    let has_display = ["DISPLAY", "WAYLAND_DISPLAY"]
        .iter()
        .any(|v| std::env::var_os(v).is_some_and(|s| !s.is_empty()));
    if !has_display {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must provide a display (Xvfb) for the window test"
        );
        eprintln!("skipped: no DISPLAY");
    }
    has_display
}

/// `facetwin view ARGS --size 320x200 --headless-out PNG` with no display: its stderr, after
/// asserting it succeeded; `None` (skipped) where no graphics adapter exists outside CI.
fn view_without_display(args: &[&str], png: &std::path::Path) -> Option<String> {
    let out = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .arg("view")
        .args(args)
        .args(["--size", "320x200", "--headless-out"])
        .arg(png)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("run facetwin view");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    if err.contains("no graphics adapter") && std::env::var_os("CI").is_none() {
        eprintln!("skipped: no graphics adapter");
        return None;
    }
    assert!(out.status.success(), "exit {}\nstderr:\n{err}", out.status);
    Some(err)
}

#[test]
fn scripted_window_session_applies_actions_and_quits_cleanly() {
    if !display_or_skip() {
        return;
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let script = dir.path().join("session.txt");
    std::fs::write(&script, SCRIPT).expect("write script");
    let mut child = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .args([
            "view",
            "--demo-supports",
            "12",
            "--size",
            "800x500",
            "--script",
        ])
        .arg(&script)
        .arg("--headless-out")
        .arg(dir.path().join("fallback.png"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start facetwin view");
    let deadline = Instant::now() + Duration::from_secs(180);
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("viewer did not quit within 180 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let mut out = String::new();
    let mut err = String::new();
    child
        .stdout
        .take()
        .expect("stdout")
        .read_to_string(&mut out)
        .expect("read stdout");
    child
        .stderr
        .take()
        .expect("stderr")
        .read_to_string(&mut err)
        .expect("read stderr");
    assert!(
        status.success(),
        "exit {status}\nstdout:\n{out}\nstderr:\n{err}"
    );
    assert!(
        !err.contains("rendering headless"),
        "fell back to headless:\n{err}"
    );
    for expected in [
        "orbit 80 -20 -> orbit:",
        "select 5 -> selected support 5",
        "key C -> support 5 controller pi -> roc",
        "key V -> colour by tracking error",
        "pause -> paused",
        "key A -> advance started",
        "quit -> quit",
    ] {
        assert!(out.contains(expected), "missing '{expected}' in:\n{out}");
    }
    let frames: u64 = out
        .lines()
        .find_map(|l| l.strip_prefix("frames: "))
        .and_then(|n| n.trim().parse().ok())
        .unwrap_or_else(|| panic!("no frame count in:\n{out}"));
    assert!(frames > 40, "only {frames} frames");
    assert!(out.contains("selected Some(5)"), "selection lost:\n{out}");
}

#[test]
fn without_a_display_the_viewer_falls_back_to_a_headless_picture() {
    let dir = tempfile::tempdir().expect("temp dir");
    let png = dir.path().join("fallback.png");
    let Some(err) = view_without_display(&["--demo-supports", "4"], &png) else {
        return;
    };
    assert!(err.contains("no display"), "no fallback notice in:\n{err}");
    assert!(png.exists(), "fallback picture not written");
}

#[test]
fn run_opens_the_window_on_a_face_scenario_when_a_display_is_present() {
    if !display_or_skip() {
        return;
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let script = dir.path().join("session.txt");
    std::fs::write(&script, "wait 40\nselect 2\nkey C\nwait 5\nquit\n").expect("write script");
    let face = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/face-small.toml"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .args(["run", face, "--script"])
        .arg(&script)
        .arg("--out")
        .arg(dir.path().join("out"))
        .output()
        .expect("run facetwin run");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "exit {}\n{stdout}\n{stderr}",
        out.status
    );
    assert!(
        stdout.contains("window closed after "),
        "no window session in:\n{stdout}\n{stderr}"
    );
    assert!(
        stdout.contains("select 2 -> selected support 2"),
        "{stdout}"
    );
    assert!(
        stdout.contains("support 2 controller roc -> pi"),
        "{stdout}"
    );
    // the twin ran in the window: the metrics of what was simulated are written
    let metrics = std::fs::read_to_string(dir.path().join("out/metrics.json")).expect("metrics");
    assert!(metrics.contains("\"supports\": 4"), "{metrics}");
    assert!(metrics.contains("support 2 switched to pi"), "{metrics}");
    // --headless runs without the window
    let out = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .args(["run", face, "--headless", "--out"])
        .arg(dir.path().join("headless"))
        .output()
        .expect("run facetwin run --headless");
    assert!(out.status.success());
    assert!(!String::from_utf8_lossy(&out.stdout).contains("window closed"));
    assert!(dir.path().join("headless/run.rrd").is_file());
}

#[test]
fn view_of_a_face_scenario_without_a_display_writes_its_picture() {
    let dir = tempfile::tempdir().expect("temp dir");
    let png = dir.path().join("face.png");
    let face = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/face-small.toml"
    );
    let Some(err) = view_without_display(&[face], &png) else {
        return;
    };
    assert!(err.contains("no display"), "no fallback notice in:\n{err}");
    assert!(png.is_file() && std::fs::metadata(&png).unwrap().len() > 1000);
}

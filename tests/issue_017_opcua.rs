//! The twin over OPC UA, checked by an independent client (Python asyncua,
//! tests/opcua_check.py): what the server publishes at a simulated instant is what the run's
//! `face_timeseries.csv` holds at that instant (within the change between the rows around
//! it, and exactly where the instant is a row's); offsets written into the
//! FaceAlignmentSystemType's `Offsets` with a new `CurrentSequenceNumber` (OPC 40569-1) move
//! those shields' next advance by the written amounts, within 2 mm or the alignment's own
//! accuracy on the face, whichever is larger; every other node refuses writes; a server that
//! requires security refuses a client without security, an untrusted certificate, no user and
//! a wrong password, and serves the right user.
//!
//! The client needs Python's asyncua; without it the tests are skipped with a message, unless
//! FACETWIN_REQUIRE_OPCUA is set (CI sets it), and then they fail.
#![cfg(feature = "opcua")]

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

fn asset(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Whether the client can run; panics when it cannot and FACETWIN_REQUIRE_OPCUA is set.
fn client_available() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import asyncua"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var_os("FACETWIN_REQUIRE_OPCUA").is_none(),
            "FACETWIN_REQUIRE_OPCUA is set but python3 cannot import asyncua \
             (pip install asyncua==2.1.0)"
        );
        eprintln!("skipped: python3 cannot import asyncua (set FACETWIN_REQUIRE_OPCUA to fail)");
    }
    ok
}

/// A free TCP port on loopback (bound and released).
fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    l.local_addr().expect("addr").port()
}

/// The shipped face cut to 6 supports (the snake as short as the conveyor allows). Its first
/// group lowers once the shearer has passed it and two more supports, 13 s in.
fn six_support_face(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(asset("assets/scenarios/face-30.toml"))
        .expect("face-30.toml")
        .replace("supports = 30", "supports = 6")
        .replace("snake_supports = 16", "snake_supports = 15");
    let path = dir.join("face-6.toml");
    std::fs::write(&path, text).expect("write face");
    path
}

/// `facetwin ARGS`, its stderr into `stderr` (a file: a pipe nobody reads could fill).
fn facetwin(args: &[&str], stderr: &Path) -> Child {
    let err = std::fs::File::create(stderr).expect("stderr file");
    Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(err)
        .spawn()
        .expect("facetwin starts")
}

fn client(args: &[&str]) -> serde_json::Value {
    let out = Command::new("python3")
        .arg(asset("tests/opcua_check.py"))
        .args(args)
        .output()
        .expect("python3 runs");
    assert!(
        out.status.success(),
        "opcua_check.py {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("the client prints JSON")
}

/// `face_timeseries.csv`: its columns by name, its rows.
struct Series {
    columns: HashMap<String, usize>,
    rows: Vec<Vec<f64>>,
}

impl Series {
    fn read(path: &Path) -> Self {
        let text = std::fs::read_to_string(path).expect("face_timeseries.csv");
        let mut lines = text.lines();
        let header = lines.next().expect("header");
        let columns = header
            .split(',')
            .enumerate()
            .map(|(i, c)| (c.to_string(), i))
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
            .collect();
        Self { columns, rows }
    }

    fn col(&self, name: &str) -> usize {
        self.columns[name]
    }

    /// The rows at or around `t_s`: (before, after), the same row where `t_s` is one's.
    fn around(&self, t_s: f64) -> (&[f64], &[f64]) {
        let k = self
            .rows
            .iter()
            .position(|r| r[0] >= t_s - 1e-9)
            .expect("a row at or after the instant");
        if (self.rows[k][0] - t_s).abs() <= 1e-9 || k == 0 {
            (&self.rows[k], &self.rows[k])
        } else {
            (&self.rows[k - 1], &self.rows[k])
        }
    }

    /// The first time support `i` is in phase `code`.
    fn first_in_phase(&self, i: usize, code: f64) -> Option<f64> {
        let c = self.col(&format!("s{i}_phase"));
        self.rows.iter().find(|r| r[c] == code).map(|r| r[0])
    }
}

#[test]
fn a_client_reads_the_shields_at_the_simulated_time_and_moves_three_by_their_offsets() {
    if !client_available() {
        return;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let face = six_support_face(dir.path());
    let out = dir.path().join("out");
    let err = dir.path().join("stderr.txt");
    let url = format!("opc.tcp://127.0.0.1:{}", free_port());
    // shields 2, 4, 5 (supports 1, 3, 4): 40 mm towards the coal, 30 mm back, 35 mm on
    let written = [(2usize, 0.040), (4, -0.030), (5, 0.035)];
    let offsets = written
        .iter()
        .map(|(s, m)| format!("{s}:{m}"))
        .collect::<Vec<_>>()
        .join(",");
    let mut run = facetwin(
        &[
            "run",
            face.to_str().expect("utf-8"),
            "--headless",
            "--out",
            out.to_str().expect("utf-8"),
            "--opcua",
            &url,
            "--opcua-pki",
            dir.path().join("pki").to_str().expect("utf-8"),
            "--pace",
            "2",
        ],
        &err,
    );
    let report = client(&[
        "read",
        &url,
        "--offsets",
        &offsets,
        "--sequence",
        "7",
        "--samples",
        "6",
        "--every-s",
        "0.4",
    ]);
    let status = run.wait().expect("facetwin ends");
    let stderr = std::fs::read_to_string(&err).unwrap_or_default();
    assert!(status.success(), "facetwin failed: {stderr}");
    let series = Series::read(&out.join("face_timeseries.csv"));
    assert_eq!(report["shields"], 6);
    for node in ["SimulatedTime_s", "Leg0Pressure_Pa"] {
        assert_eq!(
            report["read_only"][node], "BadUserAccessDenied",
            "{node} is read-only"
        );
    }

    check_reads(&report, &series);
    check_offsets(&report, &series, &face, dir.path(), &written);
}

/// Every value the client read at its simulated time is the CSV's there.
fn check_reads(report: &serde_json::Value, series: &Series) {
    // Reads: every value at its simulated time, as the CSV has it.
    let samples = report["samples"].as_array().expect("samples");
    assert_eq!(samples.len(), 6);
    let mut exact = 0;
    for s in samples {
        let t = s["t_s"].as_f64().expect("t");
        let (a, b) = series.around(t);
        let w = if b[0] > a[0] {
            (t - a[0]) / (b[0] - a[0])
        } else {
            0.0
        };
        exact += usize::from(a[0] == b[0]);
        for (i, sh) in s["shields"].as_array().expect("shields").iter().enumerate() {
            let code = sh["code"].as_f64().expect("code");
            let c = series.col(&format!("s{i}_phase"));
            assert!(
                code == a[c] || code == b[c],
                "t = {t} s, support {i}: phase {code}, CSV {} / {}",
                a[c],
                b[c]
            );
            for (key, column) in [("leg0_pa", "leg0_cap_pa"), ("leg1_pa", "leg1_cap_pa")] {
                let c = series.col(&format!("s{i}_{column}"));
                let v = sh[key].as_f64().expect("pressure");
                let interp = a[c] + w * (b[c] - a[c]);
                let tol = (b[c] - a[c]).abs() + 1e-6 * a[c].abs().max(1.0);
                assert!(
                    (v - interp).abs() <= tol,
                    "t = {t} s, support {i} {key}: {v} Pa, CSV {} / {} Pa",
                    a[c],
                    b[c]
                );
            }
        }
    }
    // 10 Hz of simulated time falls on the CSV's rows (every 25 steps of 2 ms)
    assert_eq!(exact, samples.len(), "every read falls on a row");
    let times: Vec<f64> = samples.iter().filter_map(|s| s["t_s"].as_f64()).collect();
    eprintln!("reads at t = {times:?} s, each on a row of face_timeseries.csv");
}

/// The written shields stand offset by their offsets after the advance, within 2 mm or the
/// alignment's own accuracy on the face (measured on a run without offsets in `dir`).
fn check_offsets(
    report: &serde_json::Value,
    series: &Series,
    face: &Path,
    dir: &Path,
    written: &[(usize, f64)],
) {
    let write_t = report["write"]["t_s"].as_f64().expect("write time");
    eprintln!("offsets written by t = {write_t} s");
    for &(shield, _) in written {
        let lowered = series.first_in_phase(shield - 1, 2.0).expect("lowered");
        assert!(
            write_t < lowered,
            "written at {write_t} s, shield {shield} lowered at {lowered} s"
        );
    }
    // The alignment's own accuracy on this face: the same face without outside offsets, its
    // bases' largest distance from their line after the advance.
    let plain = dir.join("plain");
    let status = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .args(["run", face.to_str().expect("utf-8"), "--headless", "--out"])
        .arg(&plain)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .expect("facetwin runs");
    assert!(status.success());
    let plain = Series::read(&plain.join("face_timeseries.csv"));
    let accuracy_m = (0..6)
        .map(|i| base_line_offset_m(&plain, i).abs())
        .fold(0.0, f64::max);
    let tol_m = accuracy_m.max(2e-3);
    eprintln!(
        "the alignment alone: bases within {:.2} mm of their line",
        accuracy_m * 1e3
    );
    for &(shield, want_m) in written {
        let got = base_line_offset_m(series, shield - 1);
        let c = series.col(&format!("s{}_pan_x_m", shield - 1));
        let last = series.rows.last().expect("rows");
        let pan_mm = (last[c] - series.rows[0][c] - 0.6) * 1e3;
        eprintln!(
            "shield {shield}: written {:.1} mm, base stands {:.2} mm, pan {pan_mm:.2} mm",
            want_m * 1e3,
            got * 1e3
        );
        assert!(
            (got - want_m).abs() <= tol_m,
            "shield {shield}: stands {:.2} mm off its line, written {:.1} mm (± {:.2} mm)",
            got * 1e3,
            want_m * 1e3,
            tol_m * 1e3
        );
        // tighter than asked: on this face and seed the written shields land within 2 mm
        assert!(
            (got - want_m).abs() <= 2e-3,
            "shield {shield}: {:.2} mm",
            got * 1e3
        );
    }
}

/// Support `i`'s base after the run against its line: where it was built, one step (0.6 m,
/// one cycle) on [m].
fn base_line_offset_m(series: &Series, i: usize) -> f64 {
    let c = series.col(&format!("s{i}_base_x_m"));
    let last = series.rows.last().expect("rows");
    last[c] - series.rows[0][c] - 0.6
}

#[test]
fn a_secured_server_refuses_without_credentials_or_a_wrong_password_and_serves_the_user() {
    if !client_available() {
        return;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let users = dir.path().join("users.txt");
    std::fs::write(&users, "# operators\noperator:longwall-42\n").expect("users");
    let pki = dir.path().join("pki");
    let url = format!("opc.tcp://127.0.0.1:{}", free_port());
    let out = dir.path().join("out");
    let mut run = facetwin(
        &[
            "run",
            asset("tests/fixtures/face-small.toml")
                .to_str()
                .expect("utf-8"),
            "--headless",
            "--out",
            out.to_str().expect("utf-8"),
            "--opcua",
            &url,
            "--opcua-secure",
            "--opcua-users",
            users.to_str().expect("utf-8"),
            "--opcua-pki",
            pki.to_str().expect("utf-8"),
            "--pace",
            "1",
        ],
        &dir.path().join("stderr.txt"),
    );
    let report = client(&[
        "secure",
        &url,
        pki.to_str().expect("utf-8"),
        "operator",
        "longwall-42",
        dir.path().to_str().expect("utf-8"),
    ]);
    let _ = run.kill();
    let _ = run.wait();
    eprintln!("{report:#}");
    assert!(
        pki.join("own/cert.der").exists(),
        "the server made its certificate"
    );
    for refused in [
        "none",
        "untrusted",
        "anonymous",
        "wrong_password",
        "unknown_user",
    ] {
        assert_eq!(
            report[refused]["served"], false,
            "{refused}: {}",
            report[refused]
        );
    }
    assert_eq!(report["trusted"].as_array().map(Vec::len), Some(1));
    assert_eq!(report["right"]["served"], true, "{}", report["right"]);
    assert!(report["right"]["t_s"].as_f64().is_some_and(|t| t >= 0.0));
}

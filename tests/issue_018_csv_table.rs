//! The one CSV writer: every float reads back to the same `f64`, NaN and `None` are empty
//! cells, text is quoted where CSV needs it, a row of the wrong width is an error naming the
//! file, and the result files keep their columns and header names.

use facetwin::output::CsvTable;
use std::path::Path;
use std::process::Command;

fn read_back(bytes: &[u8]) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_reader(bytes);
    let header = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(str::to_string).collect())
        .collect();
    (header, rows)
}

#[test]
fn floats_read_back_bit_for_bit_and_text_round_trips() {
    let values = [
        0.0,
        -0.0,
        1.0,
        0.1 + 0.2,
        -1.050044336e-1,
        4.263985094e6,
        5e-324,
        1e-7,
        123_456_789.123_456_78,
        f64::MAX,
        -f64::MIN_POSITIVE,
        std::f64::consts::PI,
    ];
    let mut t = CsvTable::new(Vec::new(), Path::new("mem.csv"), ["x", "n", "label"]).unwrap();
    for (k, v) in values.iter().enumerate() {
        t.f64(*v).unwrap();
        t.int(k as u64).unwrap();
        t.text(&format!("case {k}, \"quoted\"\nline")).unwrap();
        t.end_row().unwrap();
    }
    t.f64(f64::NAN).unwrap();
    t.opt_int(None::<u32>).unwrap();
    t.text("").unwrap();
    t.end_row().unwrap();
    t.opt_f64(Some(f64::INFINITY)).unwrap();
    t.int(-3i64).unwrap();
    t.opt_f64(None).unwrap();
    t.end_row().unwrap();
    let bytes = t.into_inner().unwrap();
    let (header, rows) = read_back(&bytes);
    assert_eq!(header, ["x", "n", "label"]);
    assert_eq!(rows.len(), values.len() + 2);
    for (k, v) in values.iter().enumerate() {
        let back: f64 = rows[k][0].parse().unwrap();
        assert_eq!(back.to_bits(), v.to_bits(), "{v} written as {}", rows[k][0]);
        assert_eq!(rows[k][1], k.to_string());
        assert_eq!(rows[k][2], format!("case {k}, \"quoted\"\nline"));
    }
    assert_eq!(rows[values.len()], ["", "", ""]);
    let last = &rows[values.len() + 1];
    assert_eq!(last[0].parse::<f64>().unwrap(), f64::INFINITY);
    assert_eq!((last[1].as_str(), last[2].as_str()), ("-3", ""));
}

#[test]
fn a_row_of_the_wrong_width_is_an_error_naming_the_file() {
    let mut t = CsvTable::new(Vec::new(), Path::new("out/narrow.csv"), ["a", "b"]).unwrap();
    t.f64(1.0).unwrap();
    let e = t.end_row().expect_err("one cell of two").to_string();
    assert!(e.contains("out/narrow.csv"), "{e}");
    let mut t = CsvTable::new(Vec::new(), Path::new("out/narrow.csv"), ["a", "b"]).unwrap();
    for v in [1.0, 2.0, 3.0] {
        t.f64(v).unwrap();
    }
    let e = t.end_row().expect_err("three cells of two").to_string();
    assert!(e.contains("out/narrow.csv"), "{e}");
}

/// `facetwin run SCENARIO --out DIR --headless`, returning DIR.
fn run(scenario: &str, dir: &Path) -> std::path::PathBuf {
    let out = dir.join("out");
    let status = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .arg("run")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join(scenario))
        .arg("--out")
        .arg(&out)
        .arg("--headless")
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    out
}

fn table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    read_back(&std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

#[test]
fn the_plant_run_keeps_the_columns_of_timeseries_csv() {
    let dir = tempfile::tempdir().unwrap();
    let out = run("assets/scenarios/paper-sim.toml", dir.path());
    let (header, rows) = table(&out.join("timeseries.csv"));
    let mut want = vec!["time_s".to_string(), "reference_m".to_string()];
    for i in 1..=2 {
        for c in [
            "measured_m",
            "position_m",
            "velocity_m_s",
            "velocity_est_m_s",
            "accel_m_s2",
            "accel_est_m_s2",
            "command_v",
            "cap_pressure_pa",
            "rod_pressure_pa",
            "disturbance_m_s3",
            "disturbance_est_m_s3",
        ] {
            want.push(format!("c{i}_{c}"));
        }
    }
    assert_eq!(header, want);
    // 13 s at 1 kHz and the start; every cell a number or empty, times on the 1 ms grid
    assert_eq!(rows.len(), 13_001);
    for (k, row) in rows.iter().enumerate() {
        let t: f64 = row[0].parse().unwrap();
        assert!((t - k as f64 * 1e-3).abs() < 1e-9, "row {k}: t = {t}");
        for cell in row.iter().filter(|c| !c.is_empty()) {
            assert!(cell.parse::<f64>().is_ok_and(f64::is_finite), "{cell}");
        }
    }
}

#[test]
fn the_face_run_keeps_the_columns_of_its_two_tables() {
    let dir = tempfile::tempdir().unwrap();
    let out = run("tests/fixtures/face-small.toml", dir.path());
    let (header, rows) = table(&out.join("face_timeseries.csv"));
    let mut want = vec!["time_s".to_string(), "shearer_support".to_string()];
    for i in 0..4 {
        for c in [
            "phase",
            "ram_stroke_m",
            "ram_error_m",
            "ram_command_v",
            "ram_cap_pa",
            "ram_rod_pa",
            "leg_cap_pa",
            "leg0_cap_pa",
            "leg1_cap_pa",
            "base_x_m",
            "pan_x_m",
        ] {
            want.push(format!("s{i}_{c}"));
        }
    }
    assert_eq!(header, want);
    assert!(rows.len() > 10);
    assert!(rows
        .iter()
        .all(|r| r[2].parse::<u8>().is_ok_and(|p| p <= 4)));
    let (header, rows) = table(&out.join("cycles.csv"));
    assert_eq!(
        header.join(","),
        "cycle,support,friction,support_offset_mm,pan_offset_mm,base_travel_mm,\
         pull_max_abs_error_mm,pull_rms_error_mm,leg0_set_mpa,leg0_final_mpa,leg0_mean_mpa,\
         leg0_max_mpa,leg0_yields,leg0_yield_s,leg1_set_mpa,leg1_final_mpa,leg1_mean_mpa,\
         leg1_max_mpa,leg1_yields,leg1_yield_s"
    );
    assert_eq!(rows.len() % 4, 0, "one row per cycle and support");
    assert!(!rows.is_empty());
    // the cycle's offsets are the ones metrics.json reports, to the last bit
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    let first = &metrics["cycles"][0]["support_offsets_mm"];
    for s in 0..4 {
        let csv: f64 = rows[s][3].parse().unwrap();
        assert_eq!(Some(csv), first[s].as_f64(), "support {s}");
    }
}

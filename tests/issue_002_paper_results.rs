//! The reproduction meets the figures: ROC tracks within 0.2 mm and syncs within
//! 0.05 mm where PI lags ≥ 10 mm; the stressed ROC stays stable at ≤ 1/5 of PI's error; the NNC
//! really estimates D; on the rig ROC halves PI's mean error; same seed, same numbers.

use facetwin::metrics::RunMetrics;
use facetwin::paper::{run_case, CASES};
use std::path::{Path, PathBuf};

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios")
}

fn metrics(name: &str) -> RunMetrics {
    let case = CASES.iter().find(|c| c.name == name).expect("known case");
    run_case(&scenarios(), case).expect("case runs").metrics
}

fn worst(m: &RunMetrics) -> f64 {
    m.cylinders
        .iter()
        .fold(0.0, |a, c| a.max(c.max_abs_error_mm))
}

#[test]
fn sim_roc_tracks_within_a_fifth_of_a_millimetre_where_pi_lags() {
    let roc = metrics("sim-roc");
    let pi = metrics("sim-pi");
    assert!(roc.stable && pi.stable);
    for c in &roc.cylinders {
        assert!(
            c.max_abs_error_mm <= 0.2,
            "ROC max error {} mm",
            c.max_abs_error_mm
        );
        let nnc = c.nnc_rms_error.expect("ROC has a compensator");
        assert!(
            nnc <= 0.3 * c.disturbance_rms,
            "NNC error {nnc} vs D rms {}",
            c.disturbance_rms
        );
        assert!(c.velocity_estimate_rms_error_mm_s.is_some());
    }
    assert!(
        roc.sync.max_abs_mm <= 0.05,
        "ROC sync {} mm",
        roc.sync.max_abs_mm
    );
    for c in &pi.cylinders {
        assert!(
            c.max_abs_error_mm >= 10.0,
            "PI lag {} mm",
            c.max_abs_error_mm
        );
        assert!(c.nnc_rms_error.is_none() && c.velocity_estimate_rms_error_mm_s.is_none());
    }
}

#[test]
fn stressed_roc_is_stable_and_five_times_better_than_pi() {
    let roc = metrics("sim-stress-roc");
    let pi = metrics("sim-stress-pi");
    assert!(roc.stable, "stressed ROC unstable");
    for c in &roc.cylinders {
        assert!(
            c.saturation_fraction < 0.01,
            "saturated {} of the time",
            c.saturation_fraction
        );
        assert!(
            c.command_step_rms_v < 0.5,
            "command chatter {} V",
            c.command_step_rms_v
        );
    }
    assert!(
        worst(&roc) <= worst(&pi) / 5.0,
        "ROC {} mm vs PI {} mm",
        worst(&roc),
        worst(&pi)
    );
}

#[test]
fn rig_roc_halves_the_mean_error_of_pi() {
    let roc = metrics("rig-roc");
    let pi = metrics("rig-pi");
    for (r, p) in roc.cylinders.iter().zip(&pi.cylinders) {
        assert!(
            r.mean_abs_error_mm <= 0.5 * p.mean_abs_error_mm,
            "ROC {} mm vs PI {} mm",
            r.mean_abs_error_mm,
            p.mean_abs_error_mm
        );
    }
}

#[test]
fn the_same_seed_gives_bit_identical_metrics() {
    let a = metrics("sim-stress-roc");
    let b = metrics("sim-stress-roc");
    assert_eq!(
        serde_json::to_string(&a).expect("serialises"),
        serde_json::to_string(&b).expect("serialises")
    );
}

#[test]
fn paper_command_writes_every_case_plot_and_summary() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (results, summary) =
        facetwin::paper::run_all(&scenarios(), dir.path()).expect("paper runs");
    assert_eq!(results.len(), 6);
    for case in &CASES {
        let d = dir.path().join(case.name);
        let csv = std::fs::read_to_string(d.join("timeseries.csv")).expect("csv");
        let header = csv.lines().next().expect("header");
        for col in [
            "time_s",
            "reference_m",
            "c1_measured_m",
            "c2_disturbance_est_m_s3",
            "c1_cap_pressure_pa",
        ] {
            assert!(
                header.split(',').any(|h| h == col),
                "{} lacks {col}",
                case.name
            );
        }
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("metrics.json")).expect("json"))
                .expect("valid json");
        for key in ["scenario", "controller", "stable", "cylinders", "sync"] {
            assert!(json.get(key).is_some(), "{} metrics lack {key}", case.name);
        }
        assert!(d.join("tracking.png").metadata().expect("plot").len() > 10_000);
    }
    for f in [
        "fig2-sim.png",
        "fig7-rig.png",
        "summary.md",
        "sim-roc/nnc.png",
        "sim-roc/hod-cylinder1.png",
    ] {
        assert!(dir.path().join(f).exists(), "{f} missing");
    }
    assert!(summary.contains("sim-stress-roc"));
}

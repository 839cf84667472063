//! On loopback, `calibrate` identifies the realistic rig from one logged excitation run: the
//! emulator (lockstep) serves paper-rig-real's plant with parameters the calibration does not
//! know — valve gains +30 % extending and −30 % retracting, a 0.3 V dead band (nominal
//! 0.2 V), a 10 ms lag (5 ms), a breakaway 1.5 × Coulomb (1.3 ×) and b +50 % — and from
//! paper-rig-excitation's run the fit recovers the gains within 5 %, dead band, lag, b and
//! friction within 15 %; the calibrated model predicts a held-out run (paper-rig-real's move
//! under the ROC) within 1 % of the stroke (NRMSE, 1 s segments from the measured state), and
//! the ROC given the calibrated model tracks the perturbed rig better than with the nominal one.

use facetwin::app::rig::drive_rig_with;
use facetwin::app::rig_dir;
use facetwin::backend::modbus::{ChannelMap, Clocking, Emulator, EmulatorConfig};
use facetwin::backend::SimulatedClock;
use facetwin::calibrate::{self, Param, RunLog};
use facetwin::scenario::Scenario;
use facetwin::sim::Recording;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

fn scenario(name: &str) -> Scenario {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios");
    Scenario::load(&dir.join(name)).expect("shipped scenario")
}

fn map() -> ChannelMap {
    let mut m = ChannelMap::load(&rig_dir().join("paper-rig.toml")).expect("shipped map");
    m.read_timeout_s = 0.5;
    m.stale_cycles = 0;
    m.frozen_cycles = 0;
    m
}

/// The rig as it is: `s`'s plant with the perturbations of the module doc.
fn perturbed(mut s: Scenario) -> Scenario {
    let k = s.plant.valve_gain_m3_per_s_v_sqrt_pa;
    let r = s.imperfections.valve.retraction_gain_ratio;
    s.plant.valve_gain_m3_per_s_v_sqrt_pa = 1.3 * k;
    s.imperfections.valve.retraction_gain_ratio = r * 0.7 / 1.3;
    s.imperfections.valve.dead_band_v = 0.3;
    s.plant.valve_time_constant_s = 0.010;
    s.plant.viscous_damping_n_s_per_m *= 1.5;
    if let Some(f) = s.imperfections.seal_friction.as_mut() {
        f.breakaway_ratio = 1.5;
    }
    s
}

/// Run `client` (controller, reference) against the emulator serving `rig`'s plant in
/// lockstep; the recording, also written to `dir/timeseries.csv`.
fn run_on_rig(rig: &Scenario, client: &Scenario, dir: &Path) -> Recording {
    let m = map();
    let emu = Emulator::start(EmulatorConfig {
        map: m.clone(),
        scenario: rig.clone(),
        listen: SocketAddr::from(([127, 0, 0, 1], 0)),
        clocking: Clocking::Lockstep,
        latency_s: 0.0,
        faults: Vec::new(),
    })
    .expect("emulator starts on loopback");
    let mut clock = SimulatedClock {
        period_s: m.period_s,
    };
    let out = drive_rig_with(&m, client, emu.addr(), true, None, &mut clock).expect("connects");
    emu.stop();
    assert!(out.trip.is_none(), "unexpected trip: {:?}", out.trip);
    std::fs::create_dir_all(dir).expect("dir");
    out.recording
        .write_csv(&dir.join("timeseries.csv"))
        .expect("log written");
    out.recording
}

fn mean_error_mm(rec: &Recording) -> f64 {
    let m = facetwin::metrics::compute(rec, "", "roc");
    m.cylinders.iter().map(|c| c.mean_abs_error_mm).sum::<f64>() / m.cylinders.len() as f64
}

#[test]
fn calibrate_recovers_the_perturbed_rig_and_the_calibrated_roc_tracks_it_better() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let excitation = scenario("paper-rig-excitation.toml");
    let rig = perturbed(excitation.clone());
    run_on_rig(&rig, &excitation, &tmp.path().join("excitation"));
    let move_nominal = scenario("paper-rig-real.toml");
    let rig_move = perturbed(move_nominal.clone());
    let nominal_run = run_on_rig(&rig_move, &move_nominal, &tmp.path().join("held-out"));

    let log = RunLog::load(&tmp.path().join("excitation/timeseries.csv")).expect("log");
    let held = RunLog::load(&tmp.path().join("held-out/timeseries.csv")).expect("held-out log");
    assert!(log.has_pressures());
    let id = calibrate::identify(&log, Some(&held), &excitation, 0.3, 1.0).expect("identifies");
    println!("{}", id.to_text());

    let truth = calibrate::nominal_model(&rig);
    let nominal = calibrate::nominal_model(&excitation);
    for (p, tolerance) in [
        (Param::ExtensionGain, 0.05),
        (Param::RetractionGain, 0.05),
        (Param::DeadBand, 0.15),
        (Param::ValveLag, 0.15),
        (Param::ViscousDamping, 0.15),
        (Param::SealCoulomb, 0.15),
        (Param::BreakawayRatio, 0.15),
    ] {
        let (want, got, start) = (p.get(&truth), p.get(&id.model), p.get(&nominal));
        let rel = (got - want) / want;
        println!(
            "{:<42} nominal {start:.4e} true {want:.4e} identified {got:.4e} ({:+.2} %)",
            p.key(),
            100.0 * rel
        );
        assert!(rel.abs() < tolerance, "{}: {got} vs {want}", p.key());
    }

    let fit = id.calibration.fit.as_ref().expect("fit summary");
    assert!(
        fit.position_nrmse < 0.01,
        "held-out NRMSE {}",
        fit.position_nrmse
    );
    assert!(fit.position_nrmse < fit.nominal_position_nrmse);

    let mut calibrated = move_nominal.clone();
    id.calibration
        .apply(&mut calibrated, Path::new("calibration.toml"))
        .expect("overlay");
    let calibrated_run = run_on_rig(&rig_move, &calibrated, &tmp.path().join("calibrated"));
    let (e_nominal, e_calibrated) = (mean_error_mm(&nominal_run), mean_error_mm(&calibrated_run));
    println!(
        "ROC on the perturbed rig: mean |e| {e_nominal:.3} mm with the nominal model, \
         {e_calibrated:.3} mm with the calibrated one"
    );
    assert!(e_calibrated < e_nominal);
}

#[test]
fn a_calibration_file_round_trips_and_overlays_a_scenario() {
    let s = scenario("paper-rig-real.toml");
    let mut m = calibrate::nominal_model(&s);
    m.params.valve_gain_m3_per_s_v_sqrt_pa *= 1.2;
    m.imperfections.valve.dead_band_v = 0.33;
    let cal = calibrate::Calibration::of(&m, &Param::WITH_PRESSURES);
    let tmp = tempfile::tempdir().expect("tempdir");
    let path = tmp.path().join("calibration.toml");
    cal.save(&path, "test").expect("written");
    let mut ideal = scenario("paper-rig.toml");
    calibrate::overlay(&mut ideal, &path).expect("overlaid");
    assert_eq!(
        ideal.plant.valve_gain_m3_per_s_v_sqrt_pa,
        m.params.valve_gain_m3_per_s_v_sqrt_pa
    );
    assert_eq!(ideal.imperfections.valve.dead_band_v, 0.33);
    assert!(ideal.imperfections.seal_friction.is_some());
    std::fs::write(&path, "[plant]\nviscous_damping_n_s_per_m = -1.0\n").expect("written");
    let e = calibrate::overlay(&mut ideal, &path).expect_err("negative b refused");
    assert!(
        e.to_string().contains("calibration.toml") && e.to_string().contains("viscous_damping")
    );
}

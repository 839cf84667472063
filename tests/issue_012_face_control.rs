//! The ROC's advantage on the twin: on a small face (3 supports, the first two pulled as a
//! group, the shipped face's settings, sensor noise ±50 µm, seeded) `facetwin compare` runs
//! PI, ROC and the ideal reference on the same face and seed; the ROC meets the face's
//! targets on the main pulls (max ≤ 3 mm, mean RMS ≤ 0.5 mm, sync max ≤ 1.5× the ideal
//! reference's own), at least 5× better than PI on max and RMS and better on sync, and the
//! pull's pre-load has the oil column compressed before the reference moves.
//!
//! The figures this face reaches (README, "Face control"): ROC 2.42 / 0.36 / 1.55 mm (pull
//! max / mean RMS / sync max), the ideal reference (the ROC's law on the twin's true state,
//! the measured load fed in) 2.81 / 0.23 / 1.32 mm, so the sync target is 1.98 mm.
//!
//! Beside the face: the pressure feedback's observer finds a moving rod's velocity and the
//! load its pressures push against, the ideal reference the load it is fed, and a rig refuses
//! the ideal reference.

use facetwin::control::{
    ControlInput, Controller, IdealController, RocConfig, RocController, TrueState,
};
use facetwin::face::cycle::Phase;
use facetwin::face::{FaceScenario, FaceSim};
use facetwin::hydraulics::{ChamberPressures, CylinderPlant};
use facetwin::reference::ReferenceSample;
use facetwin::scenario::Scenario;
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
    let face = dir.path().join("face-3.toml");
    std::fs::write(&face, small_face_text(3)).expect("write face");
    let out = dir.path().join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .args(["compare", "--ideal"])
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
    assert!(stdout.contains("ROC / ideal"), "{stdout}");
    let p = read_metrics(&out.join("pi/metrics.json"));
    let r = read_metrics(&out.join("roc/metrics.json"));
    let i = read_metrics(&out.join("ideal/metrics.json"));
    assert!(i.stable && i.controller == "ideal");
    assert_eq!(i.pull.0, 3);
    // the measuring stick: with the true state the targets are within reach of this loop
    assert!(i.pull.1 <= 3.0, "ideal pull max {} mm", i.pull.1);
    assert!(i.pull.2 <= 0.5, "ideal pull mean RMS {} mm", i.pull.2);
    assert!(p.stable && r.stable);
    assert_eq!(
        (p.controller.as_str(), r.controller.as_str()),
        ("pi", "roc")
    );
    assert_eq!(r.pull.0, 3, "every support made its main pull");
    // the face's targets: 3 mm, 0.5 mm, and the sync's 2 mm where the ideal reaches it, else
    // 1.5× the ideal's own figure
    assert!(r.pull.1 <= 3.0, "ROC pull max {} mm", r.pull.1);
    assert!(r.pull.2 <= 0.5, "ROC pull mean RMS {} mm", r.pull.2);
    let sync_target_mm = 2.0_f64.max(1.5 * i.pull_sync_mm.0);
    assert!(
        r.pull_sync_mm.0 <= sync_target_mm,
        "ROC pull sync max {} mm (target {sync_target_mm} mm)",
        r.pull_sync_mm.0
    );
    assert!(
        p.pull.1 >= 5.0 * r.pull.1,
        "pull max: PI {} mm, ROC {} mm",
        p.pull.1,
        r.pull.1
    );
    assert!(
        p.pull.2 >= 5.0 * r.pull.2,
        "pull RMS: PI {} mm, ROC {} mm",
        p.pull.2,
        r.pull.2
    );
    assert!(
        r.pull_sync_mm.0 < p.pull_sync_mm.0,
        "pull sync max: PI {} mm, ROC {} mm",
        p.pull_sync_mm.0,
        r.pull_sync_mm.0
    );
    // the pushes are reported too, apart from the pulls
    assert_eq!(r.push.0, 3);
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
    let bare = small_face_text(4).replace("preload_fraction = 0.65", "preload_fraction = 0.0");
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

/// The paper's simulated cylinder scenario with `extra` lines added to `[controller.roc]`.
fn paper_scenario(extra: &str) -> Scenario {
    let path = asset("assets/scenarios/paper-sim.toml");
    let text = std::fs::read_to_string(&path).expect("paper-sim.toml");
    let text = text.replacen("[controller.roc]", &format!("[controller.roc]\n{extra}"), 1);
    Scenario::from_toml(&text, &path).expect("scenario")
}

/// Chamber pressures whose force A1·P1 − A2·P2 is `force_n` [N], with P2 = 5 MPa.
fn pressures_for(s: &Scenario, force_n: f64) -> ChamberPressures {
    let p = &s.plant;
    let rod_pa = 5e6;
    ChamberPressures {
        cap_pa: (force_n + p.annulus_area_m2 * rod_pa) / p.piston_area_m2,
        rod_pa,
    }
}

/// 10 kN of Coulomb friction (v_s = 20 mm/s), no disturbance: a load the controller's model
/// does not know.
fn unmodelled_friction() -> facetwin::load::FrictionLoad {
    facetwin::load::FrictionLoad {
        friction_n: 10_000.0,
        friction_velocity_m_s: 0.02,
        disturbance_amplitude_n: 0.0,
        disturbance_frequency_rad_s: 0.0,
        disturbance_phase_rad: 0.0,
    }
}

fn sample(
    t_s: f64,
    y_m: f64,
    pressures: Option<ChamberPressures>,
    truth: Option<TrueState>,
) -> ControlInput<'static> {
    ControlInput {
        t_s,
        measured_position_m: y_m,
        measured_pressures: pressures,
        true_state: truth,
        reference: ReferenceSample {
            position_m: y_m,
            ..Default::default()
        },
        neighbours: &[],
    }
}

/// A rod moving at 0.1 m/s against a 30 kN load, its pressures carrying exactly that and the
/// damping: the pressure feedback's observer settles on the velocity (within 0.1 mm/s) and
/// on zero acceleration (within 0.01 m/s²), whereas the force alone, read as an acceleration,
/// would say (F_h − b·v)/m = 2.5 m/s².
#[test]
fn the_pressure_observer_finds_the_velocity_and_the_load() {
    let s = paper_scenario("pressure_feedback = true\npressure_observer_rad_s = 60.0");
    let (v, load_n) = (0.1, 30_000.0);
    let b = s.plant.viscous_damping_n_s_per_m;
    let p = pressures_for(&s, load_n + b * v);
    let mut roc = RocController::new(s.roc_config());
    roc.reset(0.2);
    let t = s.control_period_s;
    let mut last = [0.0; 3];
    for k in 0..(1.0 / t) as usize {
        let ts = k as f64 * t;
        let out = roc.update(&sample(ts, 0.2 + v * ts, Some(p), None));
        last = out.state_estimate.expect("estimate");
    }
    assert!((last[1] - v).abs() < 1e-4, "v̂ = {} m/s", last[1]);
    assert!(last[2].abs() < 0.01, "x_3 = {} m/s²", last[2]);
}

/// The ideal reference measures the load from the true state and the pressures: fed a rod
/// accelerating at 0.5 m/s² against 20 kN, its acceleration is the true one after the
/// filter has settled, within b·a·T/(2m) = 2.1e-5 m/s² (the period's mean force lags the
/// rising damping force by half a period), and without a true state it commands nothing.
#[test]
fn the_ideal_reference_takes_the_load_it_is_fed() {
    let s = paper_scenario("");
    let (a, load_n) = (0.5, 20_000.0);
    let params = s.plant;
    let mut ideal = IdealController::new(s.ideal_config());
    assert!(ideal.needs_true_state());
    ideal.reset(0.2);
    let t = s.control_period_s;
    let mut x3 = f64::NAN;
    for k in 0..2000 {
        let ts = k as f64 * t;
        let v = a * ts;
        let force_n = load_n + params.mass_kg * a + params.viscous_damping_n_s_per_m * v;
        let truth = TrueState {
            position_m: 0.2 + 0.5 * a * ts * ts,
            velocity_m_s: v,
            accel_m_s2: a,
            pressures: pressures_for(&s, force_n),
        };
        let out = ideal.update(&sample(ts, truth.position_m, None, Some(truth)));
        assert!(out.command_v.is_finite());
        x3 = out.state_estimate.expect("state")[2];
    }
    let lag = params.viscous_damping_n_s_per_m * a * t / (2.0 * params.mass_kg);
    assert!(
        (x3 - a - lag).abs() < 1e-9,
        "x_3 = {x3} m/s², expected {a} + {lag}"
    );
    let out = ideal.update(&sample(2.0, 0.2, None, None));
    assert_eq!(out.command_v, 0.0);
}

/// A rig cannot give the ideal reference its input: `facetwin rig --controller ideal` is
/// refused with the reason before anything is connected.
#[test]
fn a_rig_refuses_the_ideal_reference() {
    let dir = tempfile::tempdir().expect("tempdir");
    let run = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .current_dir(asset(""))
        .args([
            "rig",
            "--map",
            "assets/rig/paper-rig.toml",
            "--scenario",
            "assets/scenarios/paper-rig.toml",
            "--controller",
            "ideal",
            "--connect",
            "127.0.0.1:9",
            "--out",
        ])
        .arg(dir.path().join("out"))
        .output()
        .expect("facetwin rig");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success(), "{stderr}");
    assert!(
        stderr.contains("\"ideal\" needs the plant's true state"),
        "{stderr}"
    );
}

/// The model-based observer (`model_observer`), fed only the measured position and the command
/// the valve got, finds a driven rod's velocity and acceleration: the paper's cylinder (12 t,
/// the controller's model its own), retracting on a held −3 V then extending on +2 V against
/// 10 kN of Coulomb friction the model does not know, settles on the true velocity within
/// 0.1 mm/s and the true acceleration within 2 % of the run's peak, 0.3 s after each change of
/// command (measured: 0.03 mm/s and 1.3 %).
#[test]
fn the_model_observer_finds_the_velocity_and_the_acceleration() {
    let s = paper_scenario("model_observer = true\nmodel_observer_rad_s = 100.0");
    let load = unmodelled_friction();
    let mut plant = CylinderPlant::at_rest(s.plant, 0.4, 0.0);
    let mut roc = RocController::new(s.roc_config());
    roc.reset(0.4);
    let t = s.control_period_s;
    let steps = (2.0 / t) as usize;
    let mut worst_v = 0.0_f64;
    let mut worst_a = 0.0_f64;
    let mut peak_a = 0.0_f64;
    for k in 0..steps {
        let ts = k as f64 * t;
        let u = if ts < 1.0 { -3.0 } else { 2.0 };
        let since_change = if ts < 1.0 { ts } else { ts - 1.0 };
        let out = roc.update(&sample(ts, plant.state.position_m, None, None));
        roc.observe_applied(u);
        let est = out.state_estimate.expect("estimate");
        let a = plant.acceleration_m_s2(ts, &load);
        peak_a = peak_a.max(a.abs());
        if since_change > 0.3 {
            worst_v = worst_v.max((est[1] - plant.state.velocity_m_s).abs());
            worst_a = worst_a.max((est[2] - a).abs());
        }
        plant.advance_by(ts, t, s.plant_substep_s, u, &load);
    }
    assert!(worst_v < 1e-4, "v̂ off by {worst_v} m/s");
    assert!(
        worst_a < 0.02 * peak_a,
        "â off by {worst_a} m/s² (peak {peak_a})"
    );
}

/// The integral action (`integral_gain_per_s2`) removes the steady error backstepping leaves
/// under a constant model error: the paper's cylinder (k = 20 /s, compensator off, the
/// model's valve gain 10 % high, 10 kN of friction it does not know) following a 10 mm/s
/// ramp lags it by a steady e_1 without the action (measured 0.114 mm) and, with λ = 100 /s²,
/// by no more than the one sample of travel the loop's hold leaves (10 µm; measured 9.95 µm),
/// over the last second of a 3 s ramp.
#[test]
fn the_integral_action_removes_the_steady_error_of_a_model_mismatch() {
    let steady_error = |lambda: f64| -> f64 {
        let s = paper_scenario(&format!(
            "integral_gain_per_s2 = {lambda:?}\nmodel_valve_gain_scale = 1.1"
        ));
        let load = unmodelled_friction();
        let (y0, v) = (0.3, 0.01);
        let mut plant = CylinderPlant::at_rest(s.plant, y0, 0.0);
        let mut roc = RocController::new(RocConfig {
            nnc_enabled: false,
            ..s.roc_config()
        });
        roc.reset(y0);
        let t = s.control_period_s;
        let mut worst = 0.0_f64;
        for k in 0..(3.0 / t) as usize {
            let ts = k as f64 * t;
            let lead = ts + roc.reference_lead_s();
            let input = ControlInput {
                t_s: ts,
                measured_position_m: plant.state.position_m,
                measured_pressures: None,
                true_state: None,
                reference: ReferenceSample {
                    position_m: y0 + v * lead,
                    velocity_m_s: v,
                    ..Default::default()
                },
                neighbours: &[],
            };
            let u = roc.update(&input).command_v;
            roc.observe_applied(u);
            plant.advance_by(ts, t, s.plant_substep_s, u, &load);
            if ts > 2.0 {
                worst = worst.max((plant.state.position_m - (y0 + v * (ts + t))).abs());
            }
        }
        worst
    };
    let (without, with) = (steady_error(0.0), steady_error(100.0));
    let one_sample_m = 0.01 * 0.001;
    assert!(
        without > 8.0 * one_sample_m,
        "no steady error to remove: {without} m"
    );
    assert!(
        with < 1.5 * one_sample_m,
        "{with} m with, {without} m without"
    );
}

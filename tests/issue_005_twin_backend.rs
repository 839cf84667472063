//! The rapier twin behind the backend trait: the same run loop and controllers drive two rams
//! of the face, in process and over loopback Modbus TCP against an emulator serving the twin.
//!
//! Tolerance of the lockstep Modbus run against the in-process run through the same map
//! conversions (16-bit positions over 1 m: 15.3 µm per count) and command limits: both see the
//! same counts, so the bound is 3 counts at every sample, as for the standalone plant.

use facetwin::app::rig::{drive_rig_with, in_process_twin_reference, twin_plant};
use facetwin::backend::modbus::{ChannelMap, Clocking, Emulator, EmulatorConfig};
use facetwin::backend::{Backend, SimulatedClock, TwinBackend};
use facetwin::face::FaceScenario;
use facetwin::scenario::{ControllerKind, NoiseKind, Scenario};
use facetwin::sim::{self, LoopSettings, NoSink, Recording};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn face_path() -> PathBuf {
    root().join("tests/fixtures/face-small.toml")
}

/// The twin rig scenario against the 4-support test face, whose rams stand at 0.2 m: the
/// reference pulls them from there by 0.15 m.
fn scenario(kind: ControllerKind) -> Scenario {
    let text = std::fs::read_to_string(root().join("assets/scenarios/twin-rig.toml"))
        .expect("shipped scenario")
        .replace("initial_m = 0.6", "initial_m = 0.2")
        .replace("stroke_m = -0.3", "stroke_m = -0.15")
        .replace("duration_s = 6.0", "duration_s = 3.0")
        .replace("duration_s = 8.0", "duration_s = 4.5");
    let mut s = Scenario::from_toml(&text, Path::new("twin-rig.toml")).expect("valid");
    s.controller_kind = kind;
    s
}

fn run_in_process(s: &Scenario) -> (Recording, Vec<f64>) {
    let face = FaceScenario::load(&face_path()).expect("face");
    let mut twin = TwinBackend::new(face, s, &[1, 2]).expect("twin builds");
    let x0: Vec<f64> = twin
        .supports()
        .iter()
        .map(|&i| twin.sim().sample(i).base_x_m)
        .collect();
    let mut controllers = s.build_controllers();
    let mut clock = SimulatedClock {
        period_s: s.control_period_s,
    };
    let out = sim::run_loop(
        &LoopSettings::from_scenario(s),
        &mut twin,
        &mut controllers,
        &mut clock,
        None,
        &mut NoSink,
    );
    assert!(out.trip.is_none(), "{:?}", out.trip);
    let travel = twin
        .supports()
        .iter()
        .zip(&x0)
        .map(|(&i, x)| twin.sim().sample(i).base_x_m - x)
        .collect();
    (out.recording, travel)
}

#[test]
fn the_run_loop_drives_the_twin_and_the_rams_drag_their_supports() {
    let s = scenario(ControllerKind::Roc);
    let (rec, travel) = run_in_process(&s);
    let end = s.reference.initial_m + s.reference.stroke_m;
    for (i, c) in rec.cylinders.iter().enumerate() {
        let y = *c.position_m.last().unwrap();
        assert!(
            (y - end).abs() < 3e-3,
            "ram {i} ends at {y:.4} m, not {end} m"
        );
        // a retracting ram pulls its lowered support forward by its stroke, less the
        // conveyor's yield
        assert!(
            travel[i] > 0.12 && travel[i] < 0.155,
            "support {i} moved {:.1} mm",
            travel[i] * 1e3
        );
        // the pressures are the ram's, the truth is recorded
        assert!(c.rod_pressure_pa.iter().all(|p| p.is_finite() && *p >= 0.0));
        assert!(c.velocity_m_s.iter().all(|v| v.is_finite()));
    }
    // same scenario, same numbers
    let (again, _) = run_in_process(&s);
    assert_eq!(rec.cylinders[0].position_m, again.cylinders[0].position_m);
    assert_eq!(rec.cylinders[1].command_v, again.cylinders[1].command_v);
}

#[test]
fn a_mismatched_scenario_is_a_clear_error() {
    let s = scenario(ControllerKind::Pi);
    let face = FaceScenario::load(&face_path()).expect("face");
    let e = TwinBackend::new(face.clone(), &s, &[1])
        .err()
        .expect("one ram for two");
    assert!(e.to_string().contains("`cylinders` = 2"), "{e}");
    let e = TwinBackend::new(face, &s, &[3, 9])
        .err()
        .expect("no support 9");
    assert!(e.to_string().contains("support 9"), "{e}");
}

#[test]
fn lockstep_modbus_against_the_twin_matches_the_in_process_twin_within_three_counts() {
    let mut map = ChannelMap::load(&root().join("assets/rig/twin-rig.toml")).expect("map");
    map.read_timeout_s = 0.5;
    map.stale_cycles = 0;
    map.frozen_cycles = 0;
    let mut s = scenario(ControllerKind::Roc);
    s.sensor.noise = NoiseKind::None;
    s.sensor.noise_amplitude_m = 0.0;
    let face = face_path();
    let reference = in_process_twin_reference(&map, &s, &face, &[1, 2]).expect("twin");
    let plant = twin_plant(&face, &s, &[1, 2]).expect("twin");
    assert_eq!(plant.cylinders(), 2);
    let emu = Emulator::start_with_plant(
        EmulatorConfig {
            map: map.clone(),
            scenario: s.clone(),
            listen: SocketAddr::from(([127, 0, 0, 1], 0)),
            clocking: Clocking::Lockstep,
            latency_s: 0.0,
            faults: Vec::new(),
        },
        Box::new(plant),
    )
    .expect("emulator starts");
    let mut clock = SimulatedClock {
        period_s: map.period_s,
    };
    let out = drive_rig_with(&map, &s, emu.addr(), true, None, &mut clock).expect("connects");
    emu.stop();
    assert!(out.trip.is_none(), "unexpected trip: {:?}", out.trip);
    assert_eq!(out.recording.len(), reference.len());
    let q = map.position_step_m(0);
    let mut d_max: f64 = 0.0;
    for (a, b) in out.recording.cylinders.iter().zip(&reference.cylinders) {
        for (x, y) in a.measured_m.iter().zip(&b.measured_m) {
            d_max = d_max.max((x - y).abs());
        }
    }
    println!(
        "twin lockstep: max |Δy| = {:.1} µm = {:.2} counts",
        d_max * 1e6,
        d_max / q
    );
    assert!(d_max <= 3.0 * q, "max |Δy| = {d_max} m > 3 counts");
    let end = s.reference.initial_m + s.reference.stroke_m;
    for c in &out.recording.cylinders {
        assert!((c.measured_m.last().unwrap() - end).abs() < 3e-3);
    }
}

//! The ground the face stands on: the legs' locked chambers compress with their oil and their
//! yield valves relieve them, under a roof that comes down.
//!
//! - A force element closing at a constant rate with its valve shut: its cap pressure follows
//!   β·ln(V0/V) (the closed chamber's oil spring) past the supply pressure, then holds at the
//!   yield valve's P_y + Q/g; the rod side stays at or above tank pressure.
//! - On the twin: a set support under a roof converging at 10 mm/s (a rock burst's pace, so that
//!   the test takes seconds): each locked leg's pressure rises as β·ΔV/V of its own closure
//!   predicts (within 2 %), its yield valve opens at the setting and holds the pressure within
//!   its band, no chamber falls below P_r, and the cycle's leg record counts the yield.

use facetwin::face::{FaceScenario, FaceSim};
use facetwin::hydraulics::{
    ChamberLimits, ChamberPressures, CylinderForceElement, CylinderParams, YieldValve,
};
use std::path::{Path, PathBuf};

fn asset(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

#[test]
fn a_closing_locked_chamber_is_an_oil_spring_until_its_yield_valve_opens() {
    let mut p = CylinderParams::simulation();
    p.leakage_m3_per_s_pa = 0.0;
    let valve = YieldValve {
        cracking_pa: 38.5e6,
        flow_gradient_m3_s_pa: 5e-4 / 2e6,
    };
    let mut e = CylinderForceElement::new(p, 0.0).with_limits(ChamberLimits::Physical {
        yield_valve: Some(valve),
        rod_relief_pa: None,
    });
    e.pressures = ChamberPressures {
        cap_pa: 20e6,
        rod_pa: p.return_pressure_pa,
    };
    let (y0, v) = (0.5, -0.004);
    let dt = 1e-3;
    let mut y = y0;
    let mut worst_spring = 0.0f64;
    let mut above_supply = false;
    let mut open_s = 0.0;
    for _ in 0..20_000 {
        e.advance(y, v, 0.0, dt, 1e-5);
        y += v * dt;
        let p1 = e.pressures.cap_pa;
        if p1 > valve.cracking_pa {
            open_s += dt;
        }
        assert!(
            e.pressures.rod_pa >= p.return_pressure_pa,
            "rod side {}",
            e.pressures.rod_pa
        );
        if p1 < valve.cracking_pa - 0.5e6 {
            // closed: dP1 = −β·A1·dy/V1  ⇒  P1 − P0 = β·ln(V1(y0)/V1(y))
            let want = 20e6 + p.bulk_modulus_pa * (p.cap_volume_m3(y0) / p.cap_volume_m3(y)).ln();
            worst_spring = worst_spring.max(((p1 - want) / (want - 20e6)).abs());
            above_supply |= p1 > p.supply_pressure_pa;
        }
    }
    assert!(
        above_supply,
        "the locked chamber never passed the supply pressure"
    );
    assert!(worst_spring < 1e-3, "oil spring off by {worst_spring}");
    // relieving the closure's flow A1·|v|: P1 = P_y + A1·|v|/g, within the 2 MPa band
    let q = p.piston_area_m2 * v.abs();
    let want = valve.cracking_pa + q / valve.flow_gradient_m3_s_pa;
    let p1 = e.pressures.cap_pa;
    assert!(
        (p1 - want).abs() < 1e-3 * want,
        "yielding at {p1} Pa, want {want}"
    );
    assert!(p1 <= valve.cracking_pa + 2e6);
    assert!(e.yielding);
    // what the valve let out is what the rod displaced while it was open, less the little the
    // rise through the band compressed (within 3 %)
    let displaced = q * open_s;
    assert!(
        (e.relieved_m3 - displaced).abs() < 0.03 * displaced,
        "relieved {} m³, displaced {displaced} m³",
        e.relieved_m3
    );
}

/// The small face of the study tests, its roof converging at `mm_per_h`, the sequence held off
/// for `settle_s` so that every support stands set.
fn standing_face(mm_per_h: f64, settle_s: f64) -> FaceSim {
    let text = std::fs::read_to_string(asset("tests/fixtures/face-small.toml"))
        .expect("face-small.toml")
        .replace("settle_s = 0.5", &format!("settle_s = {settle_s}"))
        .replace(
            "[floor]",
            &format!("[roof]\nconvergence_mm_per_h = {mm_per_h}\n\n[floor]"),
        );
    let cfg =
        FaceScenario::from_toml(&text, &asset("tests/fixtures/face-small.toml")).expect("face");
    FaceSim::new(cfg).expect("face builds")
}

#[test]
fn a_set_leg_under_a_lowering_roof_compresses_then_yields() {
    let mut sim = standing_face(36_000.0, 30.0);
    // support 1 driven from outside with its ram idle: always simulated, legs set and locked
    sim.drive_externally(1, false);
    let p_r = sim.cfg.legs.params.return_pressure_pa;
    let beta = sim.cfg.legs.params.bulk_modulus_pa;
    let p_y = sim.cfg.legs.yield_valve.cracking_pa;
    let mut locked: [Option<(f64, f64)>; 2] = [None; 2];
    let mut worst_spring = 0.0f64;
    let mut peak = [0.0f64; 2];
    while sim.time_s() < 12.0 {
        sim.step();
        for k in 0..2 {
            let (y, e) = sim.leg(1, k);
            let params = e.params;
            assert!(e.pressures.cap_pa >= p_r && e.pressures.rod_pa >= p_r);
            let p1 = e.pressures.cap_pa;
            peak[k] = peak[k].max(p1);
            let set = sim.cycles[1].phase != facetwin::face::cycle::Phase::Setting;
            match locked[k] {
                None if set && sim.time_s() > 1.0 => locked[k] = Some((y, p1)),
                Some((y0, p0)) if p1 < p_y - 1e6 && p1 - p0 > 2e6 => {
                    // ΔP = β·ΔV/V of the leg's own closure (the mean volume over it)
                    let (v0, v1) = (params.cap_volume_m3(y0), params.cap_volume_m3(y));
                    let want = beta * (v0 - v1) / (0.5 * (v0 + v1));
                    worst_spring = worst_spring.max(((p1 - p0) - want).abs() / want);
                }
                _ => {}
            }
        }
    }
    assert!(locked.iter().all(Option::is_some), "the legs never locked");
    assert!(
        worst_spring < 0.02,
        "pressure rise off β·ΔV/V by {worst_spring}"
    );
    let record = sim.leg_record(1);
    for (k, (r, peak)) in record.legs.iter().zip(peak).enumerate() {
        let (_, e) = sim.leg(1, k);
        assert!(
            e.yielding,
            "leg {k} at {} Pa is not yielding",
            e.pressures.cap_pa
        );
        let set = r.set_pressure_mpa.expect("set");
        assert!((set - 20.0).abs() < 1.0, "set at {set} MPa");
        assert_eq!(r.final_pressure_mpa, None, "never lowered");
        assert_eq!(r.yield_count, 1, "leg {k}: {r:?}");
        assert!(
            r.yield_time_s > 0.5 && r.max_pressure_mpa * 1e6 <= p_y + 2e6,
            "{r:?}"
        );
        assert!(r.mean_pressure_mpa > set && r.mean_pressure_mpa < r.max_pressure_mpa);
        assert!(
            peak >= p_y && peak <= p_y + 2e6,
            "leg {k} peaked at {peak} Pa (yield {p_y})"
        );
    }
}

/// The small face with `floor` (a `[floor.profile]` table) and `settle_s`, its files in `dir`.
fn face_on(dir: &Path, floor: &str, settle_s: f64) -> FaceScenario {
    let text = std::fs::read_to_string(asset("tests/fixtures/face-small.toml"))
        .expect("face-small.toml")
        .replace("settle_s = 0.5", &format!("settle_s = {settle_s}"))
        .replace("[floor]", &format!("{floor}\n\n[floor]"));
    let path = dir.join("face.toml");
    std::fs::write(&path, &text).expect("write face");
    FaceScenario::load(&path).expect("face")
}

/// A support on a surveyed plane dipping 2° towards the coal, set and idle for a minute:
/// its base does not move (at most 0.1 mm), held by its grip in the floor's plane.
#[test]
fn a_support_on_a_two_degree_slope_stands_still() {
    let dir = tempfile::tempdir().expect("tempdir");
    let slope = 2f64.to_radians().tan();
    let mut csv = String::from("x_m,y_m,z_m\n");
    for j in -6..=6 {
        for i in -10..=20 {
            let (x, y) = (f64::from(i), 2.0 * f64::from(j));
            csv.push_str(&format!("{x},{y},{}\n", -slope * x));
        }
    }
    std::fs::write(dir.path().join("plane.csv"), csv).expect("survey");
    let cfg = face_on(
        dir.path(),
        "[floor.profile]\nkind = \"survey\"\nsurvey = \"plane.csv\"",
        90.0,
    );
    let mut sim = FaceSim::new(cfg).expect("face");
    sim.drive_externally(1, false);
    let base = sim.face.supports[1].base;
    let at = |sim: &FaceSim| {
        let p = sim.face.world.bodies[base].translation();
        [f64::from(p.x), f64::from(p.y), f64::from(p.z)]
    };
    while sim.time_s() < 5.0 {
        sim.step();
    }
    let start = at(&sim);
    // the base lies on the slope
    let tilt = sim.face.world.bodies[base].rotation() * glam::Vec3::Z;
    assert!(
        (f64::from(tilt.x) - slope).abs() < 0.005,
        "base normal {tilt:?}"
    );
    while sim.time_s() < 65.0 {
        sim.step();
    }
    let end = at(&sim);
    let drift = (0..3)
        .map(|k| (end[k] - start[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(drift <= 1e-4, "the base moved {} mm in 60 s", drift * 1e3);
}

/// A face on a seeded undulating floor (rolls of ±0.15 m over 30 m along and 60 m across)
/// advances a full cycle, stable: every base pulled its step, the pans follow the floor (each
/// within 10 mm of the height above the floor a pan has on a flat one) and the conveyor's
/// vertical profile is reported.
#[test]
fn a_face_on_an_undulating_floor_runs_a_full_cycle() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cfg = face_on(
        dir.path(),
        "[floor.profile]\nkind = \"random\"\namplitude_m = 0.15\nwavelength_along_m = 30.0\nwavelength_across_m = 60.0",
        0.5,
    );
    let floor = cfg.floor_profile.clone();
    let flat_pan_z = {
        let flat = FaceSim::new(face_on(dir.path(), "", 0.5)).expect("flat face");
        f64::from(
            flat.face.world.bodies[flat.face.supports[0].pan]
                .translation()
                .z,
        )
    };
    let mut sim = FaceSim::new(cfg).expect("face");
    while !sim.finished() && sim.time_s() < 120.0 {
        sim.step();
    }
    let m = sim.metrics();
    assert!(m.stable, "{:?}", m.events);
    let c = &m.cycles[0];
    assert_eq!(c.pulls.len(), 4);
    for p in &c.pulls {
        assert!((p.base_travel_mm - 200.0).abs() < 15.0, "{p:?}");
    }
    for s in &sim.face.supports {
        let p = sim.face.world.bodies[s.pan].translation();
        let above = f64::from(p.z) - floor.height_m(f64::from(p.x), s.y_m);
        assert!(
            (above - flat_pan_z).abs() < 0.01,
            "pan {above} m above the floor, flat {flat_pan_z}"
        );
    }
    assert!(
        c.conveyor_vertical.head_tail_max_mm > 1.0,
        "{:?}",
        c.conveyor_vertical
    );
}

/// A bad floor profile is an error naming the file and the key, and for a survey its line.
#[test]
fn a_bad_floor_profile_names_the_key_and_the_survey_line() {
    let dir = tempfile::tempdir().expect("tempdir");
    let try_floor = |floor: &str| -> String {
        let text = std::fs::read_to_string(asset("tests/fixtures/face-small.toml"))
            .expect("face-small.toml")
            .replace("[floor]", &format!("{floor}\n\n[floor]"));
        let path = dir.path().join("face.toml");
        std::fs::write(&path, &text).expect("write face");
        match FaceScenario::load(&path) {
            Ok(_) => panic!("accepted: {floor}"),
            Err(e) => e.to_string(),
        }
    };
    let e = try_floor("[floor.profile]\nkind = \"wavy\"");
    assert!(
        e.contains("face.toml") && e.contains("floor.profile.kind"),
        "{e}"
    );
    let e = try_floor("[floor.profile]\nkind = \"random\"\namplitude_m = 2.0");
    assert!(e.contains("floor.profile.amplitude_m"), "{e}");
    let e = try_floor("[floor.profile]\nkind = \"survey\"");
    assert!(
        e.contains("floor.profile.survey") && e.contains("required"),
        "{e}"
    );
    std::fs::write(dir.path().join("bad.csv"), "x_m,y_m,z_m\n0,0,0\n1,0,zero\n").expect("csv");
    let e = try_floor("[floor.profile]\nkind = \"survey\"\nsurvey = \"bad.csv\"");
    assert!(e.contains("bad.csv") && e.contains("line 3"), "{e}");
    std::fs::write(
        dir.path().join("gappy.csv"),
        "x_m,y_m,z_m\n0,0,0\n1,0,0\n0,1,0\n",
    )
    .expect("csv");
    let e = try_floor("[floor.profile]\nkind = \"survey\"\nsurvey = \"gappy.csv\"");
    assert!(e.contains("gappy.csv") && e.contains("not a grid"), "{e}");
    let e = try_floor("[roof]\nconvergence_mm_per_h = -1.0");
    assert!(e.contains("roof.convergence_mm_per_h"), "{e}");
}

/// The rams' port reliefs (`[ram_relief]`): with them on, the small face runs its cycle stable
/// with every ram chamber at or above tank pressure, some above the supply (the clamp is gone)
/// and none above the relief's cracking pressure plus its band (the rod side is held at the
/// cracking pressure, the cap side relieves along its characteristic); a cracking pressure at or below the supply is refused,
/// naming the key.
#[test]
fn the_rams_port_reliefs_bound_their_chambers() {
    let dir = tempfile::tempdir().expect("tempdir");
    let relief = "[ram_relief]\nenabled = true\npressure_pa = 38e6\nband_pa = 2e6";
    let cfg = face_on(dir.path(), relief, 0.5);
    assert!(matches!(cfg.ram_limits, ChamberLimits::Physical { .. }));
    let p_r = cfg.rams.plant.return_pressure_pa;
    let p_s = cfg.rams.plant.supply_pressure_pa;
    let mut sim = FaceSim::new(cfg).expect("face");
    let (mut lowest, mut highest) = (f64::INFINITY, f64::NEG_INFINITY);
    while !sim.finished() && sim.time_s() < 120.0 {
        sim.step();
        for i in 0..sim.cfg.supports {
            let p = sim.ram_pressures(i);
            lowest = lowest.min(p.cap_pa.min(p.rod_pa));
            highest = highest.max(p.cap_pa.max(p.rod_pa));
        }
    }
    let m = sim.metrics();
    assert!(m.stable, "{:?}", m.events);
    assert_eq!(m.cycles[0].pulls.len(), 4);
    assert!(lowest >= p_r, "a ram chamber at {lowest} Pa");
    assert!(highest <= 40e6, "a ram chamber at {highest} Pa");
    assert!(
        highest > p_s,
        "no ram chamber rose above the supply: {highest} Pa"
    );

    let text = std::fs::read_to_string(asset("tests/fixtures/face-small.toml"))
        .expect("face-small.toml")
        .replace(
            "[floor]",
            "[ram_relief]\nenabled = true\npressure_pa = 30e6\n\n[floor]",
        );
    let path = dir.path().join("low.toml");
    std::fs::write(&path, text).expect("write face");
    let e = FaceScenario::load(&path).expect_err("accepted").to_string();
    assert!(
        e.contains("low.toml") && e.contains("ram_relief.pressure_pa"),
        "{e}"
    );
}

//! A soft (Winkler) floor: a base sinks by its contact pressure over the floor's modulus,
//! s = p/k, so a rigid base under a load N sinks N/(A·k) at its footprint's centroid and a
//! load off the centroid by e pitches it by N·e/(k·I).
//!
//! - A two-pontoon base (the shield's footprint) pressed by a known force: centred, it sinks
//!   by N/(A·k) (within 2 %) and stays level; off centre, it pitches by F·e/(k·I_y) (within
//!   5 %), its centroid sinking as before.
//! - A support of the twin standing set: its base sinks by N/(A·k) within 3 % (N its weight
//!   plus the roof's load), and pitches as its centre of pressure predicts (within 10 %).
//! - A small face on a soft floor runs a full cycle stable, every base advancing its step.
//! - A bad `[floor.soft]` key is an error naming the file and the key.

use facetwin::face::soft_floor::{SoftFloor, SoftFloorConfig};
use facetwin::face::world::integration_parameters;
use facetwin::face::{FaceScenario, FaceSim};
use rapier3d::prelude::*;
use std::path::{Path, PathBuf};

fn asset(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// The floor's modulus of these tests [Pa/m] (a soft mudstone).
const K_PA_PER_M: f64 = 1e8;

/// Pontoons of the base's URDF: 2.4 m long, 0.45 m wide, at y = ±0.425 m.
const PONTOON_HALF_M: [f32; 3] = [1.2, 0.225, 0.15];
const PONTOON_Y_M: f32 = 0.425;

/// A 12 t two-pontoon base on a flat floor, pressed down by `force_n` at x = `e_m` on its
/// centre line for 3 s, on a soft floor or a rigid one: its centroid's height [m] and pitch
/// (toe down positive) [rad] at the end, and the soft floor's record of it.
fn pressed_base(force_n: f32, e_m: f32, soft: bool) -> (f64, f64, Option<SoftFloor>) {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -9.81);
    world.integration_parameters = integration_parameters(0.002, 4);
    let ground = world.insert_body(RigidBodyBuilder::fixed());
    let floor = world.colliders.insert_with_parent(
        ColliderBuilder::new(SharedShape::halfspace(Vector::Z)).friction(0.3),
        ground,
        &mut world.bodies,
    );
    let body = world.insert_body(RigidBodyBuilder::dynamic().translation(Vector::new(
        0.0,
        0.0,
        PONTOON_HALF_M[2],
    )));
    let volume_m3 = 2.0 * 8.0 * PONTOON_HALF_M.iter().product::<f32>();
    let handles: Vec<ColliderHandle> = [-PONTOON_Y_M, PONTOON_Y_M]
        .iter()
        .map(|y| {
            world.colliders.insert_with_parent(
                ColliderBuilder::cuboid(PONTOON_HALF_M[0], PONTOON_HALF_M[1], PONTOON_HALF_M[2])
                    .translation(Vector::new(0.0, *y, 0.0))
                    .density(12_000.0 / volume_m3)
                    .friction(0.3),
                body,
                &mut world.bodies,
            )
        })
        .collect();
    let mut floor_model = soft.then(|| {
        let mut s = SoftFloor::new(
            SoftFloorConfig {
                modulus_pa_per_m: K_PA_PER_M,
                time_constant_s: 0.1,
            },
            vec![floor],
        );
        s.add_base(&mut world.colliders, body, &handles);
        s
    });
    for _ in 0..1500 {
        let b = &mut world.bodies[body];
        b.reset_forces(false);
        b.reset_torques(false);
        let at = b
            .position()
            .transform_point(Vector::new(e_m, 0.0, PONTOON_HALF_M[2]));
        b.add_force_at_point(Vector::new(0.0, 0.0, -force_n), at, true);
        match &mut floor_model {
            Some(s) => {
                s.measure(&world, 0.002);
                world.step_with_events(&*s, &());
            }
            None => world.step(),
        }
    }
    let b = &world.bodies[body];
    let centroid = b
        .position()
        .transform_point(Vector::new(0.0, 0.0, -PONTOON_HALF_M[2]));
    let pitch = -f64::from((b.rotation() * Vector::X).z);
    (f64::from(centroid.z), pitch, floor_model)
}

#[test]
fn a_pressed_base_sinks_by_the_winkler_figure_and_pitches_by_its_eccentricity() {
    let (force_n, weight_n) = (2.0e6, 12_000.0 * 9.81);
    let load_n = force_n + weight_n;
    let (z_rigid, pitch_rigid, _) = pressed_base(force_n as f32, 0.0, false);
    let (z_soft, pitch_soft, soft) = pressed_base(force_n as f32, 0.0, true);
    let soft = soft.expect("soft floor");
    let fp = soft.footprint(0);
    // the footprint is the pontoons': A = 2 · 2.4 · 0.45, I_y = A·L²/12
    assert!((fp.area_m2 - 2.16).abs() < 1e-5, "{fp:?}");
    assert!(
        (fp.i_pitch_m4 - 2.16 * 2.4 * 2.4 / 12.0).abs() < 1e-5,
        "{fp:?}"
    );
    let want = load_n / (fp.area_m2 * K_PA_PER_M);
    let sink = z_rigid - z_soft;
    assert!(
        (sink - want).abs() < 0.02 * want,
        "sank {:.3} mm, Winkler {:.3} mm",
        sink * 1e3,
        want * 1e3
    );
    assert!(
        (soft.sinkage(0).load_n - load_n).abs() < 0.01 * load_n,
        "{:?}",
        soft.sinkage(0)
    );
    assert!(
        (pitch_soft - pitch_rigid).abs() < 1e-4,
        "a centred load pitched it {pitch_soft}"
    );

    // off centre by e: θ = F·e/(k·I_y), the centroid sinking N/(A·k) as before
    let e_m = 0.3;
    let (z_ecc, pitch_ecc, soft) = pressed_base(force_n as f32, e_m as f32, true);
    let (_, pitch_rigid_ecc, _) = pressed_base(force_n as f32, e_m as f32, false);
    let want_pitch = force_n * e_m / (K_PA_PER_M * fp.i_pitch_m4);
    let pitch = pitch_ecc - pitch_rigid_ecc;
    assert!(
        (pitch - want_pitch).abs() < 0.05 * want_pitch,
        "pitched {pitch} rad, Winkler {want_pitch} rad"
    );
    let sink = z_rigid - z_ecc;
    assert!(
        (sink - want).abs() < 0.03 * want,
        "sank {:.3} mm, Winkler {:.3} mm",
        sink * 1e3,
        want * 1e3
    );
    // the toe pressure N/A·(1 + 6e/L), e the resultant's eccentricity
    let s = soft.expect("soft floor").sinkage(0);
    let e = force_n * e_m / load_n;
    assert!((s.eccentricity_m[0] - e).abs() < 0.01, "{s:?}");
    let toe_pa = K_PA_PER_M * (s.centroid_m + 1.2 * s.pitch_rad);
    let want_toe = load_n / fp.area_m2 * (1.0 + 6.0 * e / 2.4);
    assert!(
        (toe_pa - want_toe).abs() < 0.05 * want_toe,
        "toe {toe_pa} Pa, want {want_toe}"
    );
    println!(
        "base pressed off centre: N = {:.0} kN, centroid sinkage {:.3} mm (Winkler {:.3} mm), pitch {:.3} mrad (Winkler {:.3} mrad), toe pressure {:.3} MPa (N/A·(1 + 6e/L) {:.3} MPa)",
        load_n / 1e3,
        sink * 1e3,
        want * 1e3,
        pitch * 1e3,
        want_pitch * 1e3,
        toe_pa / 1e6,
        want_toe / 1e6
    );
}

/// The small face with `extra` TOML before its `[floor]` table and `settle_s`, on a soft
/// floor when `soft`.
fn small_face(soft: bool, settle_s: f64) -> FaceScenario {
    let soft_table = if soft {
        format!("[floor.soft]\nenabled = true\nmodulus_pa_per_m = {K_PA_PER_M}\n\n")
    } else {
        String::new()
    };
    let text = std::fs::read_to_string(asset("tests/fixtures/face-small.toml"))
        .expect("face-small.toml")
        .replace("settle_s = 0.5", &format!("settle_s = {settle_s}"))
        .replace("[floor]", &format!("{soft_table}[floor]"));
    FaceScenario::from_toml(&text, &asset("tests/fixtures/face-small.toml")).expect("face")
}

/// Support 1 of the small face, set and standing for 8 s: its base's centroid height [m] and
/// pitch [rad], the roof's load on its canopy [N], and its sinkage record.
fn standing_support(soft: bool) -> (f64, f64, f64, Option<facetwin::face::soft_floor::Sinkage>) {
    let mut sim = FaceSim::new(small_face(soft, 30.0)).expect("face");
    sim.drive_externally(1, false);
    while sim.time_s() < 8.0 {
        sim.step();
    }
    let s = &sim.face.supports[1];
    let world = &sim.face.world;
    let dt = f64::from(world.integration_parameters.dt);
    // the roof's vertical load on the canopy, from the canopy's contact impulses
    let mut roof_n = 0.0;
    for h in world.bodies[s.canopy].colliders() {
        for pair in world.narrow_phase.contact_pairs_with(*h) {
            let sign = if pair.collider1 == *h { 1.0 } else { -1.0 };
            roof_n += sign * f64::from(pair.total_impulse().z) / dt;
        }
    }
    let b = &world.bodies[s.base];
    let sinkage = sim.face.soft_floor.as_ref().map(|f| f.sinkage(1));
    let fp_z = sim
        .face
        .soft_floor
        .as_ref()
        .map(|f| f.footprint(1).centroid_m)
        .unwrap_or([0.0, 0.0]);
    let centroid = b
        .position()
        .transform_point(Vector::new(fp_z[0] as f32, fp_z[1] as f32, 0.0));
    let pitch = -f64::from((b.rotation() * Vector::X).z);
    (f64::from(centroid.z), pitch, roof_n, sinkage)
}

#[test]
fn a_standing_support_sinks_by_its_load_over_the_modulus() {
    let (z_rigid, pitch_rigid, _, _) = standing_support(false);
    let (z_soft, pitch_soft, roof_n, sinkage) = standing_support(true);
    let s = sinkage.expect("soft floor");
    let cfg = small_face(true, 30.0);
    let sim = FaceSim::new(cfg).expect("face");
    let fp = sim
        .face
        .soft_floor
        .as_ref()
        .expect("soft floor")
        .footprint(1);
    let weight_n = sim.face.support_mass_kg * 9.81;
    let load_n = weight_n + roof_n;
    // the floor carries the support's weight and the roof's load
    assert!(
        (s.load_n - load_n).abs() < 0.02 * load_n,
        "floor {} N, weight + roof {load_n} N",
        s.load_n
    );
    let want = load_n / (fp.area_m2 * K_PA_PER_M);
    let sink = z_rigid - z_soft;
    assert!(
        (sink - want).abs() < 0.03 * want,
        "sank {:.3} mm, Winkler {:.3} mm (N = {load_n} N)",
        sink * 1e3,
        want * 1e3
    );
    let want_pitch = s.load_n * s.eccentricity_m[0] / (K_PA_PER_M * fp.i_pitch_m4);
    let pitch = pitch_soft - pitch_rigid;
    assert!(
        want_pitch.abs() > 5e-4 && (pitch - want_pitch).abs() < 0.1 * want_pitch.abs(),
        "pitched {pitch} rad, Winkler {want_pitch} rad (e = {:?} m)",
        s.eccentricity_m
    );
    println!(
        "support 1: N = {:.0} kN, e = {:.3} m, sinkage {:.2} mm (Winkler {:.2} mm), pitch {:.2} mrad (Winkler {:.2} mrad), toe pressure {:.2} MPa",
        load_n / 1e3,
        s.eccentricity_m[0],
        sink * 1e3,
        want * 1e3,
        pitch * 1e3,
        want_pitch * 1e3,
        K_PA_PER_M * (s.centroid_m + 1.2 * s.pitch_rad) / 1e6
    );
}

#[test]
fn a_face_on_a_soft_floor_runs_a_full_cycle() {
    let mut sim = FaceSim::new(small_face(true, 0.5)).expect("face");
    let base_x = |sim: &FaceSim| -> Vec<f64> {
        let b = &sim.face.world.bodies;
        sim.face
            .supports
            .iter()
            .map(|s| f64::from(b[s.base].translation().x))
            .collect()
    };
    let x0 = base_x(&sim);
    while !sim.finished() && sim.time_s() < 120.0 {
        sim.step();
    }
    let m = sim.metrics();
    assert!(m.stable, "{:?}", m.events);
    assert!(sim.finished(), "the cycle did not finish");
    assert_eq!(m.cycles[0].pulls.len(), 4);
    // each base advanced its 200 mm step (on the rigid floor this face's pulls end 171.6 to
    // 178.7 mm on, short by the pull's tracking error)
    for (i, (x1, x0)) in base_x(&sim).iter().zip(&x0).enumerate() {
        let advance_mm = (x1 - x0) * 1e3;
        assert!(
            (advance_mm - 200.0).abs() < 20.0,
            "base {i} advanced {advance_mm} mm"
        );
    }
    // every base stands sunk into the floor after the cycle, and metrics.json says how far
    let soft = sim.face.soft_floor.as_ref().expect("soft floor");
    let records = m.soft_floor.as_ref().expect("the soft floor's records");
    assert_eq!(records.len(), 4);
    for (i, r) in records.iter().enumerate() {
        let s = soft.sinkage(i);
        assert!(s.centroid_m > 1e-3, "base {i}: {s:?}");
        assert!((r.sinkage_mm - s.centroid_m * 1e3).abs() < 1e-9, "{r:?}");
        // loaded towards its toe: its deepest point is deeper than its centroid
        assert!(
            r.peak_pressure_mpa > K_PA_PER_M * s.centroid_m / 1e6
                && r.peak_sinkage_mm >= r.sinkage_mm,
            "{r:?}"
        );
    }
    let rigid = FaceSim::new(small_face(false, 0.5))
        .expect("face")
        .metrics();
    assert!(rigid.soft_floor.is_none());
}

#[test]
fn a_bad_soft_floor_key_names_the_file_and_the_key() {
    let try_soft = |table: &str| -> String {
        let text = std::fs::read_to_string(asset("tests/fixtures/face-small.toml"))
            .expect("face-small.toml")
            .replace("[floor]", &format!("{table}\n\n[floor]"));
        match FaceScenario::from_toml(&text, Path::new("face.toml")) {
            Ok(_) => panic!("accepted: {table}"),
            Err(e) => e.to_string(),
        }
    };
    let e = try_soft("[floor.soft]\nenabled = true\nmodulus_pa_per_m = 0.0");
    assert!(
        e.contains("face.toml") && e.contains("floor.soft.modulus_pa_per_m"),
        "{e}"
    );
    let e = try_soft("[floor.soft]\ntime_constant_s = 0.001");
    assert!(e.contains("floor.soft.time_constant_s"), "{e}");
    let e = try_soft("[floor.soft]\nstiffness = 1e8");
    assert!(e.contains("stiffness"), "{e}");
    // off by default, and a disabled table is a rigid floor
    let text = std::fs::read_to_string(asset("tests/fixtures/face-small.toml")).expect("face");
    let cfg = FaceScenario::from_toml(&text, Path::new("face.toml")).expect("face");
    assert!(cfg.soft_floor.is_none());
    let cfg = FaceScenario::from_toml(
        &text.replace("[floor]", "[floor.soft]\nenabled = false\n\n[floor]"),
        Path::new("face.toml"),
    )
    .expect("face");
    assert!(cfg.soft_floor.is_none());
}

/// The floor's modulus is a study axis like any dotted key: every case's scenario carries its
/// value, and a value out of range rejects the study, naming the axis's key.
#[test]
fn the_soft_floor_modulus_is_a_study_axis() {
    use facetwin::study::{design, Study};
    let dir = tempfile::tempdir().expect("tempdir");
    let study = |values: &str| -> Result<Study, String> {
        let path = dir.path().join("soft.toml");
        std::fs::write(
            &path,
            format!(
                "name = \"soft\"\nbase = \"{}\"\n\n[[axis]]\nkey = \"floor.soft.enabled\"\nvalues = [true]\n\n[[axis]]\nkey = \"floor.soft.modulus_pa_per_m\"\nvalues = {values}\n",
                asset("tests/fixtures/face-small.toml").display()
            ),
        )
        .expect("write study");
        Study::load(&path).map_err(|e| e.to_string())
    };
    let s = study("[3e7, 1e8, 1e9]").expect("study");
    let moduli: Vec<f64> = design::cases(&s)
        .iter()
        .map(|c| {
            s.scenario(c)
                .expect("case")
                .soft_floor
                .expect("a soft floor")
                .modulus_pa_per_m
        })
        .collect();
    assert_eq!(moduli, [3e7, 1e8, 1e9]);
    let e = study("[1e8, 0.5]").expect_err("a modulus of 0.5 Pa/m");
    assert!(e.contains("floor.soft.modulus_pa_per_m"), "{e}");
}

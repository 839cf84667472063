//! Each imperfection of the realistic rig does what its equation says: no flow inside the
//! valve's dead band, the hysteresis switches at d ± H/2, the steady velocities at ±u stand in
//! the analytic ratio of the per-direction gains, the Stribeck seal needs its breakaway force
//! to start and drags its pressure-dependent Coulomb force while sliding, and the supply's
//! ripple shows at its frequency and amplitude; with all of them off the plant is the paper's,
//! bit for bit.

use facetwin::hydraulics::imperfections::{
    RigImperfections, StribeckFriction, SupplyRipple, ValveImperfections,
};
use facetwin::hydraulics::{CylinderParams, CylinderPlant};
use facetwin::load::FrictionLoad;
use facetwin::scenario::Scenario;
use std::path::{Path, PathBuf};

fn scenarios() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios")
}

/// The rig cylinder without viscous damping, leakage or lag: the analytic cases.
fn bare_rig() -> CylinderParams {
    let mut p = CylinderParams::rig();
    p.viscous_damping_n_s_per_m = 0.0;
    p.leakage_m3_per_s_pa = 0.0;
    p.valve_time_constant_s = 0.0;
    p
}

fn with_valve(v: ValveImperfections) -> RigImperfections {
    RigImperfections {
        valve: v,
        ..RigImperfections::default()
    }
}

/// Hold `u` for `seconds` in 0.1 ms sub-steps; the position change [m].
fn travel_m(plant: &mut CylinderPlant, u: f64, seconds: f64) -> f64 {
    let y0 = plant.state.position_m;
    let load = FrictionLoad::none();
    let n = (seconds / 1e-4).round() as usize;
    for k in 0..n {
        plant.step(k as f64 * 1e-4, 1e-4, u, &load);
    }
    plant.state.position_m - y0
}

#[test]
fn inside_the_dead_band_no_oil_flows_and_outside_it_the_band_is_subtracted() {
    let d = 0.5;
    let imp = with_valve(ValveImperfections {
        dead_band_v: d,
        ..ValveImperfections::none()
    });
    for u in [0.49, -0.49, 0.3, -0.1] {
        let mut plant = CylinderPlant::at_rest(bare_rig(), 0.15, 0.0).with_imperfections(imp);
        let dy = travel_m(&mut plant, u, 0.5);
        assert!(dy.abs() < 1e-9, "u = {u} V inside the band moved {dy} m");
    }
    // outside the band: the same travel as an ideal valve at u − d
    for u in [0.8, -0.8, 2.0] {
        let mut real = CylinderPlant::at_rest(bare_rig(), 0.15, 0.0).with_imperfections(imp);
        let mut ideal = CylinderPlant::at_rest(bare_rig(), 0.15, 0.0);
        let (a, b) = (
            travel_m(&mut real, u, 0.2),
            travel_m(&mut ideal, u - d * f64::signum(u), 0.2),
        );
        println!("u = {u} V: {a:.6} m with the band, {b:.6} m ideal at u − d");
        assert!(a.abs() > 1e-4, "u = {u} V did not move the rod");
        assert!(((a - b) / b).abs() < 1e-9, "{a} vs {b}");
    }
}

#[test]
fn the_hysteresis_opens_at_d_plus_half_h_and_closes_at_d_minus_half_h() {
    let (d, h) = (0.3, 0.4);
    let imp = with_valve(ValveImperfections {
        dead_band_v: d,
        hysteresis_v: h,
        ..ValveImperfections::none()
    });
    let mut plant = CylinderPlant::at_rest(bare_rig(), 0.15, 0.0).with_imperfections(imp);
    let load = FrictionLoad::none();
    // a slow triangle 0 → 1 V → −1 V in 1 mV steps, the opening watched at each
    let mut opened_at = None;
    let mut closed_at = None;
    let mut reverse_opened_at = None;
    let mut t = 0.0;
    let mut drive = |u: f64, plant: &mut CylinderPlant| {
        plant.step(t, 1e-5, u, &load);
        t += 1e-5;
        plant.effective_opening_v()
    };
    for i in 0..=1000 {
        let u = i as f64 * 1e-3;
        if drive(u, &mut plant) > 0.0 && opened_at.is_none() {
            opened_at = Some(u);
        }
    }
    for i in 0..=2000 {
        let u = 1.0 - i as f64 * 1e-3;
        let e = drive(u, &mut plant);
        if e <= 0.0 && closed_at.is_none() {
            closed_at = Some(u);
        }
        if e < 0.0 && reverse_opened_at.is_none() {
            reverse_opened_at = Some(u);
        }
    }
    let (o, c, r) = (
        opened_at.expect("opened"),
        closed_at.expect("closed"),
        reverse_opened_at.expect("opened retracting"),
    );
    println!("opens at {o} V, closes at {c} V, opens the other way at {r} V");
    assert!((o - (d + 0.5 * h)).abs() <= 1.5e-3, "opens at {o}");
    assert!((c - (d - 0.5 * h)).abs() <= 1.5e-3, "closes at {c}");
    assert!((r - (-d - 0.5 * h)).abs() <= 1.5e-3, "reverse opens at {r}");
}

/// Viscous damping of the steady-speed case [N·s/m]: the rig's b, which also keeps the light
/// rod from ringing at its hydraulic frequency.
const B: f64 = 4500.0;

/// The unloaded rod's steady speed under a valve held at `u` [m/s]. The chambers' common
/// pressure settles with τ ≈ (V/β)/(k·u/(2√Δp)), 0.2 s with the rig's 3 L dead volumes; with
/// 0.5 L it is ≈ 40 ms, so 0.4 s settles it to e⁻¹⁰ within the stroke.
fn steady_speed_m_s(imp: RigImperfections, u: f64) -> f64 {
    let mut p = bare_rig();
    p.mass_kg = 5.0;
    p.viscous_damping_n_s_per_m = B;
    p.dead_volume_cap_m3 = 5e-4;
    p.dead_volume_rod_m3 = 5e-4;
    let mut plant = CylinderPlant::at_rest(p, 0.15, 0.0).with_imperfections(imp);
    let dy_settle = travel_m(&mut plant, u, 0.4);
    let dy = travel_m(&mut plant, u, 0.1);
    assert!(
        (plant.state.position_m - 0.15).abs() < 0.1,
        "{dy_settle} + {dy}"
    );
    dy / 0.1
}

#[test]
fn the_steady_speeds_at_plus_and_minus_u_stand_in_the_ratio_of_the_gains() {
    // Unloaded rod: extending, Q1 = k·u·√(P_s − P1) = A1·v, Q2 = k·u·√P2 = A2·v and
    // A1·P1 − A2·P2 = b·v give c·v² + b·v − A1·P_s = 0 with c = (A1³ + A2³)/(k·u)²;
    // retracting at r·k, c_r·v² + b·v − A2·P_s = 0 with c_r = (A1³ + A2³)/(r·k·u)².
    let r = 0.7;
    let imp = with_valve(ValveImperfections {
        retraction_gain_ratio: r,
        ..ValveImperfections::none()
    });
    let p = bare_rig();
    let (a1, a2, ps) = (p.piston_area_m2, p.annulus_area_m2, p.supply_pressure_pa);
    let k = p.valve_gain_m3_per_s_v_sqrt_pa;
    let u = 1.0;
    let root = |c: f64, f: f64| (-B + (B * B + 4.0 * c * f).sqrt()) / (2.0 * c);
    let cubes = a1.powi(3) + a2.powi(3);
    let want_ext = root(cubes / (k * u).powi(2), a1 * ps);
    let want_ret = root(cubes / (r * k * u).powi(2), a2 * ps);
    let v_ext = steady_speed_m_s(imp, u);
    let v_ret = -steady_speed_m_s(imp, -u);
    println!(
        "v_ext {v_ext:.5} (analytic {want_ext:.5}), v_ret {v_ret:.5} (analytic {want_ret:.5}) m/s"
    );
    assert!(((v_ext - want_ext) / want_ext).abs() < 0.002);
    assert!(((v_ret - want_ret) / want_ret).abs() < 0.002);
    let want_ratio = want_ret / want_ext;
    assert!(((v_ret / v_ext - want_ratio) / want_ratio).abs() < 0.002);
}

fn seal() -> StribeckFriction {
    StribeckFriction {
        preload_n: 150.0,
        pressure_coefficient_n_per_pa: 3.0e-5,
        breakaway_ratio: 1.5,
        breakaway_velocity_m_s: 0.01,
    }
}

#[test]
fn the_stribeck_curve_peaks_at_breakaway_and_slides_at_coulomb() {
    let f = seal();
    let sum = 4.0e6;
    let f_c = 150.0 + 3.0e-5 * sum;
    assert!((f.coulomb_n(sum) - f_c).abs() < 1e-9);
    // the peak over v is the breakaway force, at v_brk
    let (mut peak, mut at) = (0.0f64, 0.0);
    for i in 1..20_000 {
        let v = i as f64 * 1e-6;
        let m = -f.force_n(v, sum);
        if m > peak {
            (peak, at) = (m, v);
        }
    }
    println!(
        "peak {peak:.2} N at {:.2} mm/s; F_brk {:.2} N",
        at * 1e3,
        1.5 * f_c
    );
    assert!((peak - 1.5 * f_c).abs() / (1.5 * f_c) < 0.005);
    assert!((at - 0.01).abs() < 0.001);
    // sliding well above v_brk: Coulomb
    assert!((-f.force_n(0.1, sum) - f_c).abs() / f_c < 0.001);
    assert!((f.force_n(-0.1, sum) - f_c).abs() / f_c < 0.001);
    assert_eq!(f.force_n(0.0, sum), 0.0);
}

/// A mass `m` pushed by `push_n` against the seal and a viscous b from rest: its speed after 2 s.
fn pushed_speed_m_s(push_n: f64) -> f64 {
    let (f, m, b, sum) = (seal(), 90.0, 4500.0, 4.0e6);
    let (mut v, h) = (0.0, 1e-5);
    for _ in 0..200_000 {
        v += h / m * (push_n + f.force_n(v, sum) - b * v);
    }
    v
}

#[test]
fn a_rod_needs_the_breakaway_force_to_start_and_then_drags_the_coulomb_force() {
    let f_c = seal().coulomb_n(4.0e6);
    let f_brk = 1.5 * f_c;
    // below breakaway (and above Coulomb): it creeps, on the rising branch below v_brk
    let creep = pushed_speed_m_s(0.95 * f_brk);
    println!("0.95·F_brk: {:.3} mm/s", creep * 1e3);
    assert!(creep > 0.0 && creep < 0.01, "creeps at {creep} m/s");
    // above it: it breaks loose and slides where push = F_C + b·v
    let slide = pushed_speed_m_s(1.2 * f_brk);
    let want = (1.2 * f_brk - f_c) / 4500.0;
    println!(
        "1.2·F_brk: {:.2} mm/s (F_C + b·v: {:.2})",
        slide * 1e3,
        want * 1e3
    );
    assert!(((slide - want) / want).abs() < 0.01);
}

#[test]
fn the_plant_extending_steadily_holds_the_seals_pressure_dependent_coulomb_force() {
    // Steady extension, no load: A1·P1 − A2·P2 = F_C(P1 + P2) + b·v.
    let mut p = bare_rig();
    p.viscous_damping_n_s_per_m = 4500.0;
    let imp = RigImperfections {
        seal_friction: Some(seal()),
        ..RigImperfections::default()
    };
    let mut plant = CylinderPlant::at_rest(p, 0.05, 0.0).with_imperfections(imp);
    travel_m(&mut plant, 0.5, 0.5);
    let s = plant.state;
    let hydraulic = s.pressures.force_n(&p);
    let want = seal().coulomb_n(s.pressures.cap_pa + s.pressures.rod_pa) + 4500.0 * s.velocity_m_s;
    println!(
        "v = {:.4} m/s: A1P1 − A2P2 = {hydraulic:.2} N, F_C + b·v = {want:.2} N",
        s.velocity_m_s
    );
    assert!(s.velocity_m_s > 0.02);
    assert!(((hydraulic - want) / want).abs() < 0.01);
}

/// The amplitude of `x` (sampled every `dt_s`) at `f_hz` by a single-bin DFT.
fn amplitude_at(x: &[f64], dt_s: f64, f_hz: f64) -> f64 {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let (mut re, mut im) = (0.0, 0.0);
    for (k, v) in x.iter().enumerate() {
        let a = std::f64::consts::TAU * f_hz * k as f64 * dt_s;
        re += (v - mean) * a.cos();
        im += (v - mean) * a.sin();
    }
    2.0 * (re * re + im * im).sqrt() / x.len() as f64
}

#[test]
fn a_stalled_rods_cap_pressure_carries_the_supply_ripple_at_its_frequency() {
    // The rod against its top stop with the valve wide open: P1 follows P_s(t) through the
    // orifice's laminar region, time constant V1·√Δp_lam/(β·k·u) ≈ 0.9 ms, so at 20 Hz it
    // passes the ripple within 1 %.
    let (amp, f_hz) = (2.0e5, 20.0);
    let imp = RigImperfections {
        supply_ripple: SupplyRipple {
            amplitude_pa: amp,
            frequency_hz: f_hz,
            phase_rad: 0.0,
        },
        ..RigImperfections::default()
    };
    let p = bare_rig();
    let mut plant = CylinderPlant::at_rest(p, p.stroke_max_m, 0.0).with_imperfections(imp);
    let load = FrictionLoad::none();
    let h = 1e-4;
    let mut p1 = Vec::new();
    for k in 0..20_000 {
        plant.step(k as f64 * h, h, 10.0, &load);
        if k >= 10_000 {
            p1.push(plant.state.pressures.cap_pa);
        }
    }
    let at_f = amplitude_at(&p1, h, f_hz);
    let mean = p1.iter().sum::<f64>() / p1.len() as f64;
    let others: f64 = [7.0, 13.0, 31.0, 47.0]
        .iter()
        .map(|&f| amplitude_at(&p1, h, f))
        .fold(0.0, f64::max);
    println!(
        "P1 mean {:.4} MPa, {:.1} kPa at {f_hz} Hz, at most {:.2} kPa elsewhere",
        mean * 1e-6,
        at_f * 1e-3,
        others * 1e-3
    );
    assert!(((at_f - amp) / amp).abs() < 0.03, "{at_f}");
    assert!(others < 0.02 * amp);
    assert!((mean - p.supply_pressure_pa).abs() < 0.01 * p.supply_pressure_pa);
}

#[test]
fn an_imperfections_table_left_at_its_defaults_changes_nothing() {
    let path = scenarios().join("paper-rig.toml");
    let text = std::fs::read_to_string(&path).expect("paper-rig");
    let plain = Scenario::from_toml(&text, &path).expect("parses");
    let with_table = format!("{text}\n[imperfections]\nfriction = \"tanh\"\n");
    let same = Scenario::from_toml(&with_table, &path).expect("parses");
    assert!(same.imperfections.is_none());
    let (a, b) = (
        facetwin::sim::simulate(&plain),
        facetwin::sim::simulate(&same),
    );
    for (ca, cb) in a.cylinders.iter().zip(&b.cylinders) {
        assert_eq!(ca.position_m, cb.position_m);
        assert_eq!(ca.cap_pressure_pa, cb.cap_pressure_pa);
    }
}

#[test]
fn paper_rig_real_turns_every_imperfection_on_and_still_does_the_move() {
    let s = Scenario::load(&scenarios().join("paper-rig-real.toml")).expect("paper-rig-real");
    let imp = s.imperfections;
    assert!(imp.valve.dead_band_v > 0.0 && imp.valve.hysteresis_v > 0.0);
    assert!(imp.valve.retraction_gain_ratio != 1.0);
    assert!(imp.seal_friction.is_some() && imp.supply_ripple.amplitude_pa > 0.0);
    assert!(s.plant.valve_time_constant_s > 0.0);
    let rec = facetwin::sim::simulate(&s);
    for c in &rec.cylinders {
        let end = *c.position_m.last().expect("samples");
        assert!((end - 0.25).abs() < 2e-3, "ends at {end}");
    }
}

fn scenario_error(extra: &str) -> String {
    let path = scenarios().join("paper-rig-real.toml");
    let text = std::fs::read_to_string(&path).expect("paper-rig-real");
    let text = text.replace("[imperfections]\n", &format!("[imperfections]\n{extra}\n"));
    let text = remove_duplicate_keys(&text, extra);
    match Scenario::from_toml(&text, Path::new("bad.toml")) {
        Ok(_) => panic!("{extra} accepted"),
        Err(e) => e.to_string(),
    }
}

/// `text` with the later lines that set the keys `extra` sets removed.
fn remove_duplicate_keys(text: &str, extra: &str) -> String {
    let keys: Vec<&str> = extra
        .lines()
        .filter_map(|l| l.split('=').next().map(str::trim))
        .collect();
    let mut seen = std::collections::HashSet::new();
    text.lines()
        .filter(|l| {
            let k = l.split('=').next().map(str::trim).unwrap_or("");
            !keys.contains(&k) || seen.insert(k.to_string())
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn bad_imperfection_settings_are_errors_that_name_the_key() {
    for (extra, key) in [
        ("friction = \"lugre\"", "imperfections.friction"),
        ("dead_band_v = -0.1", "imperfections.dead_band_v"),
        ("breakaway_ratio = 0.5", "imperfections.breakaway_ratio"),
        (
            "supply_ripple_frequency_hz = 4000.0",
            "imperfections.supply_ripple_frequency_hz",
        ),
        (
            "breakaway_velocity_m_s = 0.0001",
            "imperfections.breakaway_velocity_m_s",
        ),
    ] {
        let e = scenario_error(extra);
        assert!(e.contains("bad.toml") && e.contains(key), "{extra}: {e}");
    }
}

//! The standalone cylinder obeys its equations: the orifice-limited steady velocity, the blocked
//! rod's pressure equilibrium, end stops that hold, and sub-step convergence.

use facetwin::hydraulics::{CylinderParams, CylinderPlant};
use facetwin::load::FrictionLoad;
use facetwin::scenario::{ControllerKind, Scenario};
use std::path::Path;

/// Steady state of eqs 1–3 at constant opening u > 0 (no load): the velocity v at which
/// k·u·√(P_s − P1) = A1·v + C_t·(P1 − P2), k·u·√(P2 − P_r) = A2·v + C_t·(P1 − P2) and
/// A1·P1 − A2·P2 = b·v hold together (bisection on v; the pressures follow from v).
fn analytic_extension_velocity(p: &CylinderParams, u: f64) -> f64 {
    let k = p.valve_gain_m3_per_s_v_sqrt_pa * u;
    let (a1, a2) = (p.piston_area_m2, p.annulus_area_m2);
    let force_residual = |v: f64| {
        let (mut p1, mut p2) = (p.supply_pressure_pa, p.return_pressure_pa);
        for _ in 0..50 {
            let leak = p.leakage_m3_per_s_pa * (p1 - p2);
            p1 = p.supply_pressure_pa - ((a1 * v + leak) / k).powi(2);
            p2 = p.return_pressure_pa + ((a2 * v + leak) / k).powi(2);
        }
        a1 * p1 - a2 * p2 - p.viscous_damping_n_s_per_m * v
    };
    let (mut lo, mut hi) = (0.0, k * p.supply_pressure_pa.sqrt() / a1);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if force_residual(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn constant_opening_reaches_the_orifice_velocity() {
    for params in [CylinderParams::rig(), CylinderParams::simulation()] {
        let u = 3.0;
        let want = analytic_extension_velocity(&params, u);
        let mut plant = CylinderPlant::at_rest(params, 0.01, 0.0);
        let none = FrictionLoad::none();
        // Run over 90 % of the stroke; average the velocity over the second half as Δy/Δt,
        // since the 12 t set's hydraulic mode is so lightly damped (ζ ≈ 5·10⁻⁴) that it is still
        // ringing at the end.
        let duration = 0.9 * (params.stroke_max_m - 0.01) / want;
        let steps = (duration / 1e-3) as usize;
        let mut max_v: f64 = 0.0;
        let mut mid = (0.0, 0.0);
        for i in 0..steps {
            plant.advance_by(i as f64 * 1e-3, 1e-3, 1e-4, u, &none);
            max_v = max_v.max(plant.state.velocity_m_s);
            if i + 1 == steps / 2 {
                mid = ((i + 1) as f64 * 1e-3, plant.state.position_m);
            }
        }
        let mean_v = (plant.state.position_m - mid.1) / (steps as f64 * 1e-3 - mid.0);
        assert!(
            ((mean_v - want) / want).abs() < 5e-3,
            "mass {} kg: mean velocity {mean_v} m/s, orifice equation {want} m/s",
            params.mass_kg
        );
        // the pressures at the end give the same velocity through Q1/A1 (eq 2)
        let s = plant.state;
        let q1 = params.valve_gain_m3_per_s_v_sqrt_pa
            * u
            * params
                .laminar_region()
                .root(params.supply_pressure_pa - s.pressures.cap_pa);
        let leak = params.leakage_m3_per_s_pa * (s.pressures.cap_pa - s.pressures.rod_pa);
        let from_orifice = (q1 - leak) / params.piston_area_m2;
        assert!(
            ((from_orifice - want) / want).abs() < 0.1,
            "Q1/A1 = {from_orifice} m/s"
        );
        assert!(
            max_v < 2.0 * want,
            "no runaway: peak {max_v} m/s vs {want} m/s"
        );
    }
}

#[test]
fn blocked_rod_settles_to_the_documented_pressure_equilibrium() {
    // Rod pressed against the upper end stop with the valve open: the only flow left is the
    // cross-port leakage, so k·u·r(P_s − P1) = C_t·(P1 − P2) = k·u·r(P2 − P_r), i.e.
    // P1 = P_s − x, P2 = P_r + x with k·u·r(x) = C_t·(P_s − P_r − 2x).
    let mut params = CylinderParams::rig();
    params.leakage_m3_per_s_pa = 1e-11; // large enough to settle within the test
    let u = 2.0;
    let k = params.valve_gain_m3_per_s_v_sqrt_pa * u;
    let (ps, pr) = (params.supply_pressure_pa, params.return_pressure_pa);
    let (mut lo, mut hi) = (0.0, (ps - pr) / 2.0);
    for _ in 0..200 {
        let x = 0.5 * (lo + hi);
        if k * params.laminar_region().root(x) > params.leakage_m3_per_s_pa * (ps - pr - 2.0 * x) {
            hi = x;
        } else {
            lo = x;
        }
    }
    let x = 0.5 * (lo + hi);
    let mut plant = CylinderPlant::at_rest(params, params.stroke_max_m - 0.002, 0.0);
    let none = FrictionLoad::none();
    for i in 0..20_000 {
        plant.advance_by(i as f64 * 1e-3, 1e-3, 1e-4, u, &none);
    }
    let s = plant.state;
    assert!(
        (s.pressures.cap_pa - (ps - x)).abs() < 1e-3 * ps,
        "P1 = {}, want {}",
        s.pressures.cap_pa,
        ps - x
    );
    assert!(
        (s.pressures.rod_pa - (pr + x)).abs() < 1e-3 * ps,
        "P2 = {}, want {}",
        s.pressures.rod_pa,
        pr + x
    );
    // the end stop holds the full hydraulic force with a sub-millimetre penetration
    let force = s.pressures.force_n(&params);
    let penetration = s.position_m - params.stroke_max_m;
    assert!(
        penetration > 0.0 && penetration < 1e-3,
        "penetration {penetration} m"
    );
    assert!((penetration * params.end_stop_stiffness_n_per_m - force).abs() < 1e-3 * force);
    assert!(s.velocity_m_s.abs() < 1e-6);
}

#[test]
fn end_stops_hold_against_full_command_both_ways() {
    for u in [10.0, -10.0] {
        let params = CylinderParams::simulation();
        let mut plant = CylinderPlant::at_rest(params, 0.35, 0.0);
        let none = FrictionLoad::none();
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for i in 0..30_000 {
            plant.advance_by(i as f64 * 1e-3, 1e-3, 1e-4, u, &none);
            lo = lo.min(plant.state.position_m);
            hi = hi.max(plant.state.position_m);
        }
        assert!(lo > params.stroke_min_m - 2e-3, "u = {u}: reached {lo}");
        assert!(hi < params.stroke_max_m + 2e-3, "u = {u}: reached {hi}");
        assert!(
            plant.state.velocity_m_s.abs() < 1e-4,
            "u = {u}: still moving"
        );
    }
}

/// paper-sim under `kind` with the plant sub-step `h`: each cylinder's true position and max
/// tracking error [mm].
fn run_with_substep(kind: ControllerKind, h: f64) -> (Vec<Vec<f64>>, Vec<f64>) {
    let mut s = paper_sim();
    s.controller_kind = kind;
    s.plant_substep_s = h;
    let rec = facetwin::sim::simulate(&s);
    let m = facetwin::metrics::compute(&rec, "x", "y");
    (
        rec.cylinders.iter().map(|c| c.position_m.clone()).collect(),
        m.cylinders.iter().map(|c| c.max_abs_error_mm).collect(),
    )
}

fn paper_sim() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/paper-sim.toml");
    Scenario::load(&path).expect("shipped scenario")
}

#[test]
fn halving_the_shipped_substep_changes_the_result_by_less_than_a_tenth_of_a_percent() {
    let h = paper_sim().plant_substep_s;
    let stroke = 0.2;
    for kind in [ControllerKind::Pi, ControllerKind::Roc] {
        let (y1, e1) = run_with_substep(kind, h);
        let (y2, e2) = run_with_substep(kind, 0.5 * h);
        for (c, (a, b)) in y1.iter().zip(&y2).enumerate() {
            let worst = a
                .iter()
                .zip(b)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(
                worst / stroke < 1e-3,
                "{kind:?}, cylinder {c}: trajectory differs by {worst} m"
            );
            assert!(
                ((e1[c] - e2[c]) / e2[c]).abs() < 1e-3,
                "{kind:?}, cylinder {c}: max error {} vs {} mm",
                e1[c],
                e2[c]
            );
        }
    }
}

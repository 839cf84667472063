//! The backend contract: the simulated run is the run loop driving the standalone plant
//! backend; command limits follow their formula; every watchdog condition trips, and a trip
//! leaves the valves at 0 V with the recording complete up to the fault.

use facetwin::backend::limits::ChannelLimits;
use facetwin::backend::{
    Backend, CommandLimiter, PlantBackend, Readings, SimulatedClock, TripReason, Watchdog,
    WatchdogConfig,
};
use facetwin::hydraulics::ChamberPressures;
use facetwin::scenario::Scenario;
use facetwin::sim::{self, LoopSettings, NoSink};
use std::path::PathBuf;

fn scenario(name: &str) -> Scenario {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("assets/scenarios")
        .join(name);
    Scenario::load(&p).expect("shipped scenario")
}

/// Recognises one trip reason.
type IsReason = fn(&TripReason) -> bool;

fn cfg(n: usize) -> WatchdogConfig {
    WatchdogConfig {
        position_range_m: vec![(0.0, 0.3); n],
        stroke_limits_m: vec![(0.005, 0.295); n],
        pressure_max_pa: vec![Some(6.0e6); n],
        stale_cycles: 3,
        frozen_cycles: 4,
        frozen_cycles_unmeasured: 4,
        frozen_min_command_v: 0.5,
        frozen_band_m: vec![10e-6; n],
        stall_pressure_pa: vec![Some(4.8e6); n],
        max_overruns: 10,
        max_start_offset_m: 0.002,
    }
}

fn readings(y: &[f64]) -> Readings {
    let mut r = Readings::new(y.len());
    r.positions_m.copy_from_slice(y);
    r
}

#[test]
fn simulate_is_the_run_loop_on_the_plant_backend() {
    let s = scenario("paper-rig.toml");
    let a = sim::simulate(&s);
    let mut plant = PlantBackend::from_scenario(&s);
    let mut controllers = s.build_controllers();
    let mut clock = SimulatedClock {
        period_s: s.control_period_s,
    };
    let out = sim::run_loop(
        &LoopSettings::from_scenario(&s),
        &mut plant,
        &mut controllers,
        &mut clock,
        None,
        &mut NoSink,
    );
    assert!(out.trip.is_none());
    let b = out.recording;
    assert_eq!(a.len(), b.len());
    for (ca, cb) in a.cylinders.iter().zip(&b.cylinders) {
        // Bit for bit.
        assert!(ca
            .position_m
            .iter()
            .zip(&cb.position_m)
            .all(|(x, y)| x.to_bits() == y.to_bits()));
        assert!(ca
            .command_v
            .iter()
            .zip(&cb.command_v)
            .all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}

#[test]
fn limiter_saturates_and_slews_by_its_formula() {
    let s = scenario("paper-rig.toml");
    let lim = ChannelLimits {
        min_v: -10.0,
        max_v: 10.0,
        slew_v_per_s: 1000.0,
    };
    let mut b = CommandLimiter::new(PlantBackend::from_scenario(&s), vec![lim; 2], 0.005);
    // Step 0 → 20 V: at most r·T = 5 V per period, then the 10 V limit.
    let mut got = Vec::new();
    for _ in 0..4 {
        b.write(&[20.0, f64::NAN]).expect("write");
        got.push((b.applied_v(0), b.applied_v(1)));
    }
    assert_eq!(got, vec![(5.0, 0.0), (10.0, 0.0), (10.0, 0.0), (10.0, 0.0)]);
    b.disarm().expect("disarm");
    assert_eq!(b.applied_v(0), 0.0);
    // After a disarm the slew starts from the safe value again.
    b.write(&[-20.0, 1.0]).expect("write");
    assert_eq!((b.applied_v(0), b.applied_v(1)), (-5.0, 1.0));
}

#[test]
fn watchdog_trips_on_each_bad_reading() {
    let mut w = Watchdog::new(cfg(2), None);
    assert_eq!(w.check(&readings(&[0.1, 0.1]), &[0.0, 0.0]), Ok(()));
    let cases: Vec<(Readings, IsReason)> = vec![
        (readings(&[f64::NAN, 0.1]), |t| {
            matches!(t, TripReason::NotFinite { cylinder: 1, .. })
        }),
        (readings(&[0.1, 0.31]), |t| {
            matches!(t, TripReason::OutOfRange { cylinder: 2, .. })
        }),
        (readings(&[0.299, 0.1]), |t| {
            matches!(t, TripReason::StrokeLimit { cylinder: 1, .. })
        }),
        (
            {
                let mut r = readings(&[0.1, 0.1]);
                r.pressures[1] = Some(ChamberPressures {
                    cap_pa: 7.0e6,
                    rod_pa: 1.0e6,
                });
                r
            },
            |t| matches!(t, TripReason::PressureLimit { cylinder: 2, .. }),
        ),
        (
            {
                let mut r = readings(&[0.1, 0.1]);
                r.estop_active = true;
                r
            },
            |t| matches!(t, TripReason::EStop),
        ),
    ];
    for (r, ok) in cases {
        let mut w = Watchdog::new(cfg(2), None);
        let t = w.check(&r, &[0.0, 0.0]).expect_err("must trip");
        assert!(ok(&t), "wrong reason {t:?}");
        assert!(!t.to_string().is_empty());
    }
}

#[test]
fn watchdog_tells_stale_from_frozen() {
    // Stale: the scan counter stops.
    let mut w = Watchdog::new(cfg(1), None);
    let mut r = readings(&[0.1]);
    r.heartbeat = Some(7);
    let mut trips = Vec::new();
    for k in 0..5 {
        r.positions_m[0] = 0.1 + k as f64 * 1e-3;
        trips.push(w.check(&r, &[0.0]).err());
    }
    assert_eq!(trips[..3], [None, None, None]);
    assert_eq!(trips[3], Some(TripReason::Stale { cycles: 3 }));

    // Frozen: new conversions, same value, driven valve (no pressures: the unmeasured window,
    // 4 conversions after the one that opens it); not tripped while the valve rests.
    let mut w = Watchdog::new(cfg(1), None);
    let mut r = readings(&[0.1]);
    for k in 0..10u32 {
        r.heartbeat = Some(k);
        assert_eq!(w.check(&r, &[0.0]), Ok(()), "resting valve, cycle {k}");
    }
    let mut first = None;
    for k in 10..20u32 {
        r.heartbeat = Some(k);
        if let Err(t) = w.check(&r, &[2.0]) {
            first = Some((k, t));
            break;
        }
    }
    assert!(
        matches!(
            first,
            Some((
                14,
                TripReason::Frozen {
                    cylinder: 1,
                    cycles: 4,
                    ..
                }
            ))
        ),
        "{first:?}"
    );
}

#[test]
fn stroke_limit_trip_stops_the_plant_with_the_log_up_to_the_fault() {
    let mut s = scenario("paper-rig.toml");
    // A move that would end past the 0.295 m soft limit.
    s.reference = facetwin::reference::PointToPoint::new(
        s.reference.initial_m,
        0.26,
        s.reference.start_s,
        s.reference.duration_s,
        s.reference.shape,
    );
    let mut plant = PlantBackend::from_scenario(&s);
    let mut controllers = s.build_controllers();
    let mut clock = SimulatedClock {
        period_s: s.control_period_s,
    };
    let mut w = Watchdog::new(cfg(2), None);
    let out = sim::run_loop(
        &LoopSettings::from_scenario(&s),
        &mut plant,
        &mut controllers,
        &mut clock,
        Some(&mut w),
        &mut NoSink,
    );
    let sim::Trip {
        sample: k, reason, ..
    } = out.trip.expect("must trip");
    assert!(
        matches!(reason, TripReason::StrokeLimit { .. }),
        "{reason:?}"
    );
    assert_eq!(out.recording.len(), k);
    assert!(out.disarm_error.is_none());
    assert_eq!((plant.applied_v(0), plant.applied_v(1)), (0.0, 0.0));
    let last = out
        .recording
        .cylinders
        .iter()
        .map(|c| c.measured_m[k - 1])
        .fold(0.0, f64::max);
    assert!(last <= 0.295 && last > 0.28, "last recorded {last}");
}

//! Over loopback Modbus TCP, the ROC driving the emulator reproduces the in-process run of the
//! same scenario within the quantisation and latency tolerances, and every injected fault ends
//! with the valves at 0 V, the outputs disarmed and the log complete up to the fault.
//!
//! Tolerances:
//! - lockstep (one plant step per client cycle, no latency): the in-process run sees the plant
//!   through the same map conversions (16-bit positions: 0.3 m / 65535 = 4.6 µm per count;
//!   16-bit valve outputs: 0.3 mV per count) and the same command limits, so both read the
//!   same counts; only floating-point evaluation order could split them. Bound: 3 counts
//!   (13.7 µm) at every sample.
//! - free-running in real time: a reading is up to one period old and the command acts from
//!   the moment its write arrives, so the loop runs with a latency between 0 and one cycle,
//!   plus the odd late cycle on a shared machine. Against the zero-latency in-process run:
//!   the rms deviation is at most that of one whole cycle of latency (the in-process run with
//!   one sample of computation delay) + 0.2 mm, and the largest at most that of two cycles
//!   + 0.5 mm (the motion is 200 mm; the figures are printed).
//!
//! Request loops are bounded: each run has a fixed number of samples, every request a timeout.

use facetwin::app::rig::{self, drive_rig, drive_rig_with, in_process_reference, write_rig_logs};
use facetwin::app::rig_dir;
use facetwin::backend::modbus::{ChannelMap, Clocking, Emulator, EmulatorConfig, Fault};
use facetwin::backend::{SimulatedClock, TripReason};
use facetwin::scenario::{NoiseKind, Scenario};
use facetwin::sim::Recording;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Duration;

/// Real-time tests must not share the CPU with each other.
static SERIAL: Mutex<()> = Mutex::new(());

fn map() -> ChannelMap {
    let mut m = ChannelMap::load(&rig_dir().join("paper-rig.toml")).expect("shipped map");
    // CI shares its cores: a slow reply or a late emulator step is a scheduling hiccup there,
    // not a fault.
    m.read_timeout_s = 0.05;
    m.stale_cycles = 40;
    m
}

fn scenario() -> Scenario {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios");
    let mut s = Scenario::load(&dir.join("paper-rig.toml")).expect("paper-rig scenario");
    s.sensor.noise = NoiseKind::None;
    s.sensor.noise_amplitude_m = 0.0;
    s
}

fn emulator(map: &ChannelMap, s: &Scenario, clocking: Clocking, faults: Vec<Fault>) -> Emulator {
    Emulator::start(EmulatorConfig {
        map: map.clone(),
        scenario: s.clone(),
        listen: SocketAddr::from(([127, 0, 0, 1], 0)),
        clocking,
        latency_s: 0.0,
        faults,
    })
    .expect("emulator starts on loopback")
}

fn max_diff_m(a: &Recording, b: &Recording) -> f64 {
    let n = a.len().min(b.len());
    let mut d: f64 = 0.0;
    for (ca, cb) in a.cylinders.iter().zip(&b.cylinders) {
        for k in 0..n {
            d = d.max((ca.measured_m[k] - cb.measured_m[k]).abs());
        }
    }
    d
}

fn rms_diff_m(a: &Recording, b: &Recording) -> f64 {
    let n = a.len().min(b.len());
    let (mut sum, mut count) = (0.0, 0usize);
    for (ca, cb) in a.cylinders.iter().zip(&b.cylinders) {
        for k in 0..n {
            sum += (ca.measured_m[k] - cb.measured_m[k]).powi(2);
            count += 1;
        }
    }
    (sum / count.max(1) as f64).sqrt()
}

fn final_position_m(r: &Recording, i: usize) -> f64 {
    *r.cylinders[i].measured_m.last().expect("samples")
}

#[test]
fn lockstep_modbus_run_matches_in_process_run_within_three_counts() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (m, s) = (map(), scenario());
    let reference = in_process_reference(&m, &s);
    let emu = emulator(&m, &s, Clocking::Lockstep, Vec::new());
    let mut clock = SimulatedClock {
        period_s: m.period_s,
    };
    let out = drive_rig_with(&m, &s, emu.addr(), true, None, &mut clock).expect("connects");
    emu.stop();
    assert!(out.trip.is_none(), "unexpected trip: {:?}", out.trip);
    assert_eq!(out.recording.len(), reference.len());
    let d = max_diff_m(&out.recording, &reference);
    let q = m.position_step_m(0);
    println!(
        "lockstep: max |Δy| = {:.3} µm = {:.2} counts",
        d * 1e6,
        d / q
    );
    assert!(d <= 3.0 * q, "max |Δy| = {d} m > 3 counts");
    // The run did the move: 0.05 m → 0.25 m.
    for i in 0..2 {
        assert!((final_position_m(&out.recording, i) - 0.25).abs() < 1e-3);
    }
}

#[test]
fn free_running_modbus_run_stays_within_one_cycle_of_latency_of_the_in_process_run() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (m, s) = (map(), scenario());
    let undelayed = in_process_reference(&m, &s);
    let mut late = s.clone();
    late.computation_delay_samples = 1;
    let delayed = in_process_reference(&m, &late);
    // One run, no retries. A scheduling stall on a shared machine makes the loop skip
    // periods (it never runs them late back-to-back): the bound then is that of the latency
    // the run really had, one cycle plus the longest stall, read off its own timing log.
    let emu = emulator(&m, &s, Clocking::FreeRunning, Vec::new());
    let run = drive_rig(&m, &s, emu.addr(), true, None).expect("connects");
    emu.stop();
    assert!(
        run.outcome.trip.is_none(),
        "unexpected trip: {:?}",
        run.outcome.trip
    );
    let rec = &run.outcome.recording;
    assert_eq!(
        rec.len() + run.outcome.skipped_samples,
        undelayed.len(),
        "every sample run or skipped"
    );
    assert_eq!(run.timing.cycles.len(), rec.len());
    let stall = run
        .timing
        .cycles
        .iter()
        .map(|c| c.skipped)
        .max()
        .unwrap_or(0);
    let delayed_by = |d: usize| {
        let mut late = s.clone();
        late.computation_delay_samples = d;
        in_process_reference(&m, &late)
    };
    let (lat, lat2) = if stall == 0 {
        (delayed, delayed_by(2))
    } else {
        (delayed_by(1 + stall), delayed_by(2 + stall))
    };
    let (d_max, d_rms) = (max_diff_m(rec, &undelayed), rms_diff_m(rec, &undelayed));
    let (one_max, one_rms) = (max_diff_m(&lat, &undelayed), rms_diff_m(&lat, &undelayed));
    let two_max = max_diff_m(&lat2, &undelayed);
    println!(
        "free-running vs in-process (d = 0): max |Δy| = {:.1} µm, rms {:.1} µm\n\
         {} cycle(s) of latency:        max {:.1} µm, rms {:.1} µm\n\
         {} cycles:                  max {:.1} µm\n{}",
        d_max * 1e6,
        d_rms * 1e6,
        1 + stall,
        one_max * 1e6,
        one_rms * 1e6,
        2 + stall,
        two_max * 1e6,
        rig::TimingReport::of(&run.timing).to_text()
    );
    assert!(
        d_rms <= one_rms + 0.2e-3,
        "rms |Δy| = {d_rms} m > {} cycle(s)' {one_rms} m + 0.2 mm",
        1 + stall
    );
    assert!(
        d_max <= two_max + 0.5e-3,
        "max |Δy| = {d_max} m > {} cycles' {two_max} m + 0.5 mm",
        2 + stall
    );
    for i in 0..2 {
        assert!((final_position_m(&run.outcome.recording, i) - 0.25).abs() < 1e-3);
    }
}

struct FaultRun {
    trip: TripReason,
    at_s: f64,
    rec: Recording,
    emu_after: facetwin::backend::modbus::EmulatorSnapshot,
    out: tempfile::TempDir,
}

fn run_with_fault(spec: &str, clocking: Clocking) -> FaultRun {
    let (m, s) = (map(), scenario());
    let fault: Fault = spec.parse().expect("fault spec");
    let emu = emulator(&m, &s, clocking, vec![fault]);
    let run = match clocking {
        Clocking::FreeRunning => drive_rig(&m, &s, emu.addr(), true, None).expect("connects"),
        Clocking::Lockstep => {
            let mut clock = SimulatedClock {
                period_s: m.period_s,
            };
            let outcome =
                drive_rig_with(&m, &s, emu.addr(), true, None, &mut clock).expect("connects");
            rig::RigRun {
                outcome,
                timing: Default::default(),
            }
        }
    };
    // Longer than the device's output timeout (50 ms).
    std::thread::sleep(Duration::from_millis(150));
    let emu_after = emu.snapshot();
    emu.stop();
    let out = tempfile::tempdir().expect("tempdir");
    write_rig_logs(out.path(), &run, &s, true).expect("logs written");
    let facetwin::sim::Trip {
        sample: k,
        t_s: at_s,
        reason: trip,
    } = run
        .outcome
        .trip
        .clone()
        .unwrap_or_else(|| panic!("{spec}: no trip"));
    assert_eq!(
        run.outcome.recording.len(),
        k,
        "{spec}: samples before the trip are all recorded"
    );
    FaultRun {
        trip,
        at_s,
        rec: run.outcome.recording,
        emu_after,
        out,
    }
}

fn assert_safe_and_logged(r: &FaultRun, fault_at_s: f64, spec: &str) {
    assert!(
        r.emu_after.output_v.iter().all(|&u| u == 0.0),
        "{spec}: valves not at 0 V: {:?}",
        r.emu_after.output_v
    );
    // The log runs up to the fault (within the detection time) and no further.
    let last = *r.rec.time_s.last().expect("samples before the fault");
    assert!(
        last >= fault_at_s - 0.05,
        "{spec}: log ends at {last} s, fault at {fault_at_s} s"
    );
    assert!(
        r.at_s <= fault_at_s + 0.3,
        "{spec}: tripped late at {} s",
        r.at_s
    );
    let csv = std::fs::read_to_string(r.out.path().join("timeseries.csv")).expect("csv");
    assert_eq!(csv.lines().count(), r.rec.len() + 1, "{spec}: csv complete");
    let trip = std::fs::read_to_string(r.out.path().join("trip.json")).expect("trip.json");
    assert!(trip.contains("\"message\""), "{trip}");
    assert!(r.out.path().join("loop_timing.csv").is_file());
}

#[test]
fn dropped_replies_trip_on_read_timeout_and_the_device_goes_safe() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let r = run_with_fault("drop@2.0", Clocking::Lockstep);
    assert!(
        matches!(r.trip, TripReason::ReadFailed(ref m) if m.contains("no reply")),
        "{:?}",
        r.trip
    );
    assert_safe_and_logged(&r, 2.0, "drop");
}

#[test]
fn delayed_replies_trip_and_the_safe_write_lands() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let r = run_with_fault("delay@2.0:0.2", Clocking::Lockstep);
    assert!(matches!(r.trip, TripReason::ReadFailed(_)), "{:?}", r.trip);
    assert!(r.emu_after.valve_registers_v.iter().all(|&u| u == 0.0));
    assert!(!r.emu_after.enabled, "enable coil left on");
    assert_safe_and_logged(&r, 2.0, "delay");
}

#[test]
fn frozen_sensor_trips_while_the_valve_is_driven() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let r = run_with_fault("freeze@3.0:1", Clocking::Lockstep);
    assert!(
        matches!(r.trip, TripReason::Frozen { cylinder: 1, .. }),
        "{:?}",
        r.trip
    );
    assert!(r.emu_after.valve_registers_v.iter().all(|&u| u == 0.0));
    assert!(!r.emu_after.enabled);
    assert_safe_and_logged(&r, 3.0, "freeze");
}

#[test]
fn disconnect_trips_and_the_device_watchdog_zeroes_the_valves() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let r = run_with_fault("disconnect@1.5", Clocking::Lockstep);
    // The loss is seen by whichever request comes first after it: a read or a valve write.
    assert!(
        matches!(
            r.trip,
            TripReason::ReadFailed(_) | TripReason::WriteFailed(_)
        ),
        "{:?}",
        r.trip
    );
    assert!(r.emu_after.disconnected);
    assert_safe_and_logged(&r, 1.5, "disconnect");
}

#[test]
fn estop_and_interrupt_trip_with_the_valves_safe() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (m, s) = (map(), scenario());
    let emu = emulator(&m, &s, Clocking::Lockstep, Vec::new());
    emu.set_estop(true);
    let mut clock = SimulatedClock {
        period_s: m.period_s,
    };
    let out = drive_rig_with(&m, &s, emu.addr(), true, None, &mut clock).expect("connects");
    assert!(
        matches!(
            out.trip,
            Some(facetwin::sim::Trip {
                sample: 0,
                reason: TripReason::EStop,
                ..
            })
        ),
        "{:?}",
        out.trip
    );
    // Tripped before arming: never armed, nothing written.
    assert!(!out.armed);
    let snap = emu.snapshot();
    assert!(snap.valve_registers_v.iter().all(|&u| u == 0.0) && !snap.enabled);
    emu.stop();

    let emu = emulator(&m, &s, Clocking::Lockstep, Vec::new());
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true));
    let mut clock = SimulatedClock {
        period_s: m.period_s,
    };
    let out = drive_rig_with(&m, &s, emu.addr(), true, Some(flag), &mut clock).expect("connects");
    assert!(
        matches!(
            out.trip,
            Some(facetwin::sim::Trip {
                sample: 0,
                reason: TripReason::Interrupted,
                ..
            })
        ),
        "{:?}",
        out.trip
    );
    assert!(!emu.snapshot().enabled);
    emu.stop();
}

#[test]
fn unarmed_run_reads_but_never_writes() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (m, mut s) = (map(), scenario());
    s.duration_s = 0.5;
    let emu = emulator(&m, &s, Clocking::FreeRunning, Vec::new());
    let run = drive_rig(&m, &s, emu.addr(), false, None).expect("connects");
    let snap = emu.snapshot();
    emu.stop();
    assert!(run.outcome.trip.is_none(), "{:?}", run.outcome.trip);
    assert_eq!(run.outcome.recording.len(), 101);
    assert!(!snap.enabled);
    assert!(!run.outcome.armed);
    // Nothing wrote the valves (not even 0 V at the end); the rods never moved.
    assert!(snap.valve_registers_v.iter().all(|&u| u == 0.0));
    for p in &snap.positions_m {
        // Closed valves: only oil compliance and leakage let the load move the rod.
        assert!((p - 0.05).abs() < 1e-3, "rod moved to {p}");
    }
    assert!(run.outcome.recording.cylinders[0]
        .command_v
        .iter()
        .all(|&u| u == 0.0));
}

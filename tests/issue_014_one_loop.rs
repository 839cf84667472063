//! One control loop for every backend: the same controller, on the same reference and the same
//! readings, gives the same command sequence whether the loop drives the standalone plant or
//! a lowered support's ram on the rapier twin.
//!
//! Each run's measured positions and chamber pressures (the ROC's pressure feedback reads them)
//! are replayed to a fresh set of the scenario's controllers
//! through the same loop on a backend that only plays back readings; the commands must agree
//! bit for bit at every sample, and the twin's and the plant's commands must differ (the two
//! plants answer differently), so the agreement is not that of two idle loops.

use facetwin::backend::{
    Backend, BackendError, PlantBackend, Readings, SimulatedClock, TwinBackend,
};
use facetwin::face::FaceScenario;
use facetwin::hydraulics::ChamberPressures;
use facetwin::scenario::{ControllerKind, Scenario};
use facetwin::sim::{self, LoopSettings, NoSink, Recording};
use std::path::{Path, PathBuf};

fn asset(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Plays back the measured positions and pressures of a recording, one sample per period.
struct Replay {
    measured_m: Vec<Vec<f64>>,
    /// Per cylinder, per sample: the recorded (P1, P2) [Pa], NaN where none were read.
    pressures_pa: Vec<Vec<(f64, f64)>>,
    period_s: f64,
    written_v: Vec<f64>,
}

impl Replay {
    fn of(rec: &Recording, period_s: f64) -> Self {
        let measured_m: Vec<Vec<f64>> =
            rec.cylinders.iter().map(|c| c.measured_m.clone()).collect();
        let pressures_pa = rec
            .cylinders
            .iter()
            .map(|c| {
                c.cap_pressure_pa
                    .iter()
                    .zip(&c.rod_pressure_pa)
                    .map(|(&p1, &p2)| (p1, p2))
                    .collect()
            })
            .collect();
        Self {
            written_v: vec![0.0; measured_m.len()],
            measured_m,
            pressures_pa,
            period_s,
        }
    }
}

impl Backend for Replay {
    fn describe(&self) -> String {
        "replayed readings".into()
    }
    fn cylinders(&self) -> usize {
        self.measured_m.len()
    }
    fn arm(&mut self) -> Result<(), BackendError> {
        Ok(())
    }
    fn disarm(&mut self) -> Result<(), BackendError> {
        Ok(())
    }
    fn read(&mut self, t_s: f64, readings: &mut Readings) -> Result<(), BackendError> {
        let k = (t_s / self.period_s).round() as usize;
        readings.t_s = t_s;
        for (i, m) in self.measured_m.iter().enumerate() {
            readings.positions_m[i] = m[k];
            let (cap_pa, rod_pa) = self.pressures_pa[i][k];
            readings.pressures[i] = (cap_pa.is_finite() && rod_pa.is_finite())
                .then_some(ChamberPressures { cap_pa, rod_pa });
        }
        Ok(())
    }
    fn write(&mut self, commands_v: &[f64]) -> Result<(), BackendError> {
        self.written_v.copy_from_slice(commands_v);
        Ok(())
    }
    fn applied_v(&self, i: usize) -> f64 {
        self.written_v[i]
    }
}

fn run(s: &Scenario, backend: &mut dyn Backend) -> Recording {
    let mut controllers = s.build_controllers();
    let mut clock = SimulatedClock {
        period_s: s.control_period_s,
    };
    let out = sim::run_loop(
        &LoopSettings::from_scenario(s),
        backend,
        &mut controllers,
        &mut clock,
        None,
        &mut NoSink,
    );
    assert!(out.trip.is_none(), "{:?}", out.trip);
    out.recording
}

/// The commands of `rec` and of its replay agree at every sample of every cylinder.
fn assert_replay_agrees(s: &Scenario, rec: &Recording, what: &str) {
    let replayed = run(s, &mut Replay::of(rec, s.control_period_s));
    assert_eq!(replayed.time_s.len(), rec.time_s.len());
    for (i, (a, b)) in rec.cylinders.iter().zip(&replayed.cylinders).enumerate() {
        assert!(
            a.command_v.iter().any(|u| u.abs() > 0.1),
            "{what}: cylinder {i} was driven"
        );
        for (k, (u, v)) in a.command_v.iter().zip(&b.command_v).enumerate() {
            assert_eq!(
                u.to_bits(),
                v.to_bits(),
                "{what}: cylinder {i}, sample {k}: {u} V against {v} V on the replay"
            );
        }
    }
}

#[test]
fn the_same_readings_give_the_same_commands_on_the_plant_and_on_the_twin() {
    for kind in [ControllerKind::Roc, ControllerKind::Pi] {
        let mut s = Scenario::load(&asset("assets/scenarios/twin-rig.toml")).expect("scenario");
        s.controller_kind = kind;
        // the reference starts at 1 s; 2.5 s covers the start of the move
        s.duration_s = 2.5;
        let face = FaceScenario::load(&asset("assets/scenarios/face-30.toml")).expect("face");
        let mut twin = TwinBackend::new(face, &s, &[]).expect("twin");
        let on_twin = run(&s, &mut twin);
        assert_replay_agrees(&s, &on_twin, &format!("{kind:?} on the twin"));
        let on_plant = run(&s, &mut PlantBackend::from_scenario(&s));
        assert_replay_agrees(&s, &on_plant, &format!("{kind:?} on the plant"));
        let differs = on_twin.cylinders[0]
            .command_v
            .iter()
            .zip(&on_plant.cylinders[0].command_v)
            .any(|(a, b)| (a - b).abs() > 1e-3);
        assert!(
            differs,
            "{kind:?}: the twin and the plant answer differently"
        );
    }
}

/// The face is a backend like the others: its rams (cylinders 0..n) and its legs (support i's
/// leg k is cylinder n + 2i + k) take their valve commands from the loop's control phase, a
/// leg's being the open-loop set, lower or lock command its phase asks for.
#[test]
fn the_face_is_driven_through_the_loop_rams_and_legs_alike() {
    use facetwin::face::cycle::Phase;
    use facetwin::face::FaceSim;
    let text = std::fs::read_to_string(asset("assets/scenarios/face-30.toml"))
        .expect("face")
        .replace("supports = 30", "supports = 8");
    let cfg = FaceScenario::from_toml(&text, &asset("assets/scenarios/face-8.toml")).expect("face");
    let (set_v, lower_v) = (cfg.legs.set_command_v, cfg.legs.lower_command_v);
    let mut sim = FaceSim::new(cfg).expect("face");
    let n = sim.cfg.supports;
    assert_eq!(Backend::cylinders(&sim), 3 * n);
    let legs_v = |sim: &FaceSim, i: usize| {
        [
            Backend::applied_v(sim, n + 2 * i),
            Backend::applied_v(sim, n + 2 * i + 1),
        ]
    };
    let (mut saw_set, mut saw_lower, mut saw_pull) = (false, false, false);
    while sim.time_s() < 60.0 && !(saw_set && saw_lower && saw_pull) {
        sim.step();
        for i in 0..n {
            let s = sim.sample(i);
            let v = legs_v(&sim, i);
            for u in v {
                assert!(
                    u == 0.0 || u == set_v || u == lower_v,
                    "support {i}: leg valve at {u} V"
                );
            }
            match s.phase {
                Phase::Setting if v == [set_v; 2] => saw_set = true,
                Phase::Lowering if v == [lower_v; 2] => saw_lower = true,
                Phase::Pulling if s.ram_command_v.abs() > 0.1 => {
                    // the ram's command is the one the loop wrote
                    assert_eq!(Backend::applied_v(&sim, i), s.ram_command_v);
                    assert_eq!(Backend::accepted_v(&sim, i), s.ram_command_v);
                    saw_pull = true;
                }
                Phase::Set => assert_eq!(v, [0.0; 2], "support {i}: a set support's legs lock"),
                _ => {}
            }
        }
    }
    assert!(saw_set, "a setting support's legs got the set command");
    assert!(saw_lower, "a lowering support's legs got the lower command");
    assert!(saw_pull, "a pulling ram was driven by its controller");
}

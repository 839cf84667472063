//! The face run as a rerun recording (`.rrd`, or streamed to a viewer).
//!
//! Entity paths (support and pan indices zero-padded to three digits):
//!
//! | path | what |
//! |---|---|
//! | `/face/support/017/<link>` | a support link's pose (every logged step it has moved by more than 20 µm or turned by about 40 µrad since its last logged pose) and, static, its collision geometry coloured by part |
//! | `/face/pan/017/<link>` | the same for its line pan |
//! | `/face/support/017/ram/stroke_m`, `…/cap_pressure_pa`, `…/rod_pressure_pa`, `…/command_v`, `…/error_m` | the advancing cylinder's scalars (logged when one of the support's channels changed) |
//! | `/face/support/017/legs/cap_pressure_pa`, `/face/support/017/legs/{0,1}/cap_pressure_pa`, `/face/support/017/phase` | mean leg pressure, each leg's; the cycle phase (0 set, 1 setting, 2 lowering, 3 pulling, 4 pushing) |
//! | `/face/lines/conveyor`, `/face/lines/supports` | the pan and base centre lines |
//! | `/face/straightness/{conveyor,supports}/{head_tail,lsq}_{max,rms}_mm` | per finished cycle |
//! | `/face/shearer_support` | the shearer's position along the face, as a support index |
//! | `/events` | phase timeouts, slips, the run's end or its error |
//!
//! Timelines: `sim_time` [s] and `step` (physics steps).

use super::output::FaceObserver;
use super::run::FaceSim;
use super::world::PITCH_M;
use crate::output::OutputError;
use crate::recording_log::{Axis, LogError, Pose, RunLogger, Shape};
use rapier3d::prelude::*;

/// Each support's channels under `/face/support/NNN/`.
const SCALARS: [&str; 9] = [
    "ram/stroke_m",
    "ram/cap_pressure_pa",
    "ram/rod_pressure_pa",
    "ram/command_v",
    "ram/error_m",
    "legs/cap_pressure_pa",
    "legs/0/cap_pressure_pa",
    "legs/1/cap_pressure_pa",
    "phase",
];

fn to_output(e: LogError) -> OutputError {
    OutputError::Log {
        message: e.to_string(),
    }
}

/// Logs a face run through a [`RunLogger`].
pub struct RerunObserver {
    logger: Option<RunLogger>,
    cycles_logged: usize,
    events_logged: usize,
    last_pose: Vec<[f32; 7]>,
    last_scalars: Vec<[f64; SCALARS.len()]>,
}

fn colour(link: &str) -> [u8; 4] {
    super::scene::part_colour(link).map(|c| (c * 255.0).round() as u8)
}

fn entity(sim: &FaceSim, i: usize, name: &str) -> String {
    let _ = sim;
    match name.strip_prefix("pan/") {
        Some(link) => format!("/face/pan/{i:03}/{link}"),
        None => format!("/face/support/{i:03}/{name}"),
    }
}

fn pose_of(b: &RigidBody) -> Pose {
    let p = b.position();
    Pose::from_parts(p.translation, p.rotation)
}

impl RerunObserver {
    /// Log through `logger`; it is flushed and closed by [`FaceObserver::finish`].
    pub fn new(logger: RunLogger) -> Self {
        Self {
            logger: Some(logger),
            cycles_logged: 0,
            events_logged: 0,
            last_pose: Vec::new(),
            last_scalars: Vec::new(),
        }
    }

    fn logger(&self) -> Result<&RunLogger, OutputError> {
        self.logger.as_ref().ok_or(OutputError::Log {
            message: "the recording is already closed".into(),
        })
    }

    fn log_shapes(&self, sim: &FaceSim) -> Result<(), OutputError> {
        let log = self.logger()?;
        let world = &sim.face.world;
        for (i, s) in sim.face.supports.iter().enumerate() {
            for (h, name) in s.all.iter().zip(&s.names) {
                let path = entity(sim, i, name);
                for (k, ch) in world.bodies[*h].colliders().iter().enumerate() {
                    let c = &world.colliders[*ch];
                    let Some(rel) = c.position_wrt_parent() else {
                        continue;
                    };
                    let body_from_shape = Pose::from_parts(rel.translation, rel.rotation);
                    let shape = if let Some(b) = c.shape().as_cuboid() {
                        Shape::Box {
                            half_extents_m: b.half_extents.to_array(),
                        }
                    } else if let Some(cy) = c.shape().as_cylinder() {
                        Shape::Cylinder {
                            radius_m: cy.radius,
                            half_length_m: cy.half_height,
                            axis: Axis::Y,
                        }
                    } else {
                        continue;
                    };
                    log.log_static_shape(
                        &format!("{path}/shape{k}"),
                        &shape,
                        body_from_shape,
                        colour(name),
                    )
                    .map_err(to_output)?;
                }
            }
        }
        Ok(())
    }

    /// Log the current state; `last` forces every scalar channel (the run's final row).
    fn log_step(&mut self, sim: &FaceSim, last: bool) -> Result<(), OutputError> {
        let world = &sim.face.world;
        let mut k = 0;
        let first = self.last_pose.is_empty();
        let log = self.logger.as_ref().ok_or(OutputError::Log {
            message: "the recording is already closed".into(),
        })?;
        log.set_time(sim.time_s(), sim.steps() as i64);
        for (i, s) in sim.face.supports.iter().enumerate() {
            for (h, name) in s.all.iter().zip(&s.names) {
                let pose = pose_of(&world.bodies[*h]);
                let key = [
                    pose.translation_m[0],
                    pose.translation_m[1],
                    pose.translation_m[2],
                    pose.rotation_xyzw[0],
                    pose.rotation_xyzw[1],
                    pose.rotation_xyzw[2],
                    pose.rotation_xyzw[3],
                ];
                if first {
                    self.last_pose.push(key);
                }
                if first || moved(&self.last_pose[k], &key) {
                    log.log_transform(&entity(sim, i, name), pose)
                        .map_err(to_output)?;
                    self.last_pose[k] = key;
                }
                k += 1;
            }
            log_support_scalars(&mut self.last_scalars, log, sim, i, last)?;
        }
        log.log_scalar(
            "/face/shearer_support",
            sim.sequencer
                .shearer_support(&sim.cfg.advance, sim.time_s(), PITCH_M),
        )
        .map_err(to_output)?;
        let (bases, pans) = sim.lines();
        let to3 = |l: &[(f64, f64)], z: f32| -> Vec<[f32; 3]> {
            l.iter().map(|(y, x)| [*x as f32, *y as f32, z]).collect()
        };
        log.log_line_strip(
            "/face/lines/conveyor",
            &to3(&pans, 0.35),
            [40, 200, 120, 255],
        )
        .map_err(to_output)?;
        log.log_line_strip(
            "/face/lines/supports",
            &to3(&bases, 0.35),
            [200, 120, 40, 255],
        )
        .map_err(to_output)?;
        for c in &sim.cycle_metrics()[self.cycles_logged..] {
            for (line, s) in [("conveyor", &c.conveyor), ("supports", &c.supports)] {
                let b = format!("/face/straightness/{line}");
                log.log_scalars(&[
                    (&format!("{b}/head_tail_max_mm"), s.head_tail_max_mm),
                    (&format!("{b}/head_tail_rms_mm"), s.head_tail_rms_mm),
                    (&format!("{b}/lsq_max_mm"), s.lsq_max_mm),
                    (&format!("{b}/lsq_rms_mm"), s.lsq_rms_mm),
                ])
                .map_err(to_output)?;
            }
        }
        self.cycles_logged = sim.cycle_metrics().len();
        for e in &sim.events()[self.events_logged..] {
            log.log_text("/events", e).map_err(to_output)?;
        }
        self.events_logged = sim.events().len();
        Ok(())
    }
}

impl FaceObserver for RerunObserver {
    fn start(&mut self, sim: &FaceSim) -> Result<(), OutputError> {
        self.logger()?
            .set_recording_name(&sim.cfg.name)
            .map_err(to_output)?;
        self.log_shapes(sim)?;
        self.log_step(sim, false)
    }

    fn log(&mut self, sim: &FaceSim) -> Result<(), OutputError> {
        self.log_step(sim, false)
    }

    fn finish(&mut self, sim: &FaceSim) -> Result<(), OutputError> {
        let step = if super::output::ends_between_logs(sim) {
            self.log_step(sim, true)
        } else {
            Ok(())
        };
        if let Some(log) = self.logger.as_ref() {
            let m = sim.metrics();
            let text = if m.stable {
                format!("run finished at {:.3} s", m.sim_seconds)
            } else {
                format!("run ended unfinished at {:.3} s", m.sim_seconds)
            };
            let _ = log.log_text("/events", &text);
        }
        let close = match self.logger.take() {
            Some(l) => l.flush_and_close().map_err(to_output),
            None => Ok(()),
        };
        step.and(close)
    }
}

/// A logged pose is renewed when the body has moved by more than [`POSE_TOLERANCE_M`] or turned
/// by more than about 2·[`POSE_TOLERANCE_RAD`]: a resting body's sub-micrometre solver jitter is
/// not logged (it made most of a long recording), a visible motion always is.
const POSE_TOLERANCE_M: f32 = 2e-5;
/// See [`POSE_TOLERANCE_M`] (quaternion components, ≈ half the angle in rad).
const POSE_TOLERANCE_RAD: f32 = 2e-5;

fn moved(last: &[f32; 7], now: &[f32; 7]) -> bool {
    (0..3).any(|k| (last[k] - now[k]).abs() > POSE_TOLERANCE_M)
        || (3..7).any(|k| (last[k] - now[k]).abs() > POSE_TOLERANCE_RAD)
}

/// Support `i`'s channels ([`SCALARS`]), where they changed since they were last logged
/// (a frozen support's do not: this keeps a long face recording small), and at the end.
fn log_support_scalars(
    last_scalars: &mut Vec<[f64; SCALARS.len()]>,
    log: &RunLogger,
    sim: &FaceSim,
    i: usize,
    last: bool,
) -> Result<(), OutputError> {
    let x = sim.sample(i);
    let values = [
        x.ram_stroke_m,
        x.ram_cap_pa,
        x.ram_rod_pa,
        x.ram_command_v,
        x.ram_error_m,
        x.leg_cap_pa,
        x.leg_caps_pa[0],
        x.leg_caps_pa[1],
        f64::from(super::output::phase_code(x.phase)),
    ];
    if last_scalars.len() <= i {
        last_scalars.push([f64::NAN; SCALARS.len()]);
    }
    if last_scalars[i] != values || last {
        let p = format!("/face/support/{i:03}");
        let paths: Vec<String> = SCALARS.iter().map(|n| format!("{p}/{n}")).collect();
        let items: Vec<(&str, f64)> = paths.iter().map(String::as_str).zip(values).collect();
        log.log_scalars(&items).map_err(to_output)?;
        last_scalars[i] = values;
    }
    Ok(())
}

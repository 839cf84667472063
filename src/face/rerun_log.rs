//! The face run as a rerun recording (`.rrd`, or streamed to a viewer), with a blueprint that
//! arranges the viewer.
//!
//! Entity paths (support and pan indices zero-padded to three digits):
//!
//! | path | what |
//! |---|---|
//! | `/face/support/017/<link>` | a support link's pose, sampled at `log_pose_rate_hz` (30 Hz) of simulated time and logged when it has moved by more than 0.2 mm or turned by about 0.4 mrad since its last logged pose; static, its collision geometry coloured by part |
//! | `/face/pan/017/<link>` | the same for its line pan |
//! | `/face/support/017/ram/stroke_m`, `…/reference_m`, `…/error_m`, `…/cap_pressure_pa`, `…/rod_pressure_pa`, `…/command_v` | the advancing cylinder's scalars (reference = stroke + error), each logged when it has changed by more than its resolution (1 µm, 1 kPa, 1 mV) since it was last logged, so the latest logged value is within that of the truth |
//! | `/face/support/017/legs/cap_pressure_pa`, `/face/support/017/legs/{0,1}/cap_pressure_pa`, `/face/support/017/phase` | mean leg pressure, each leg's; the cycle phase (0 set, 1 setting, 2 lowering, 3 pulling, 4 pushing) |
//! | `/face/lines/conveyor`, `/face/lines/supports`, `/face/lines/coal_face` | the pan and base centre lines and the cut wall (logged when a point moved by more than 20 µm) |
//! | `/face/shearer` | the shearer: a static box, its translation along the face |
//! | `/face/straightness/{conveyor,supports}/{head_tail,lsq}_{max,rms}_mm` | per finished cycle |
//! | `/face/shearer_support` | the shearer's position along the face, as a support index |
//! | `/events` | phase timeouts, slips, the run's end or its error |
//!
//! Timelines: `sim_time` [s] and `step` (physics steps). Scalars, poses and lines are gathered
//! into columns and sent as one chunk per entity every [`COLUMN_FLUSH_S`] of simulated time
//! (`send_columns`) and at the end: a row logged on its own costs a chunk of about 1.5 kB of
//! schema in the file, a row in a column some 40–70 bytes.
//!
//! The blueprint (sent first): a 3D view of the face beside, in tabs, the first group's ram
//! strokes against their references, their errors and their leg pressures, and the
//! straightness per cycle.

use super::output::FaceObserver;
use super::run::FaceSim;
use super::scene::{SHEARER_HALF_EXTENTS_M, SHEARER_RGBA, SHEARER_Z_M};
use super::world::PITCH_M;
use crate::output::OutputError;
use crate::recording_log::{Axis, LogError, Pose, RunLogger, Shape};
use rapier3d::prelude::*;

/// Each support's channels under `/face/support/NNN/` and the change that renews a logged
/// value (its resolution: 1 µm, 1 kPa, 1 mV; any change of phase).
const SCALARS: [(&str, f64); 10] = [
    ("ram/stroke_m", 1e-6),
    ("ram/reference_m", 1e-6),
    ("ram/error_m", 1e-6),
    ("ram/cap_pressure_pa", 1e3),
    ("ram/rod_pressure_pa", 1e3),
    ("ram/command_v", 1e-3),
    ("legs/cap_pressure_pa", 1e3),
    ("legs/0/cap_pressure_pa", 1e3),
    ("legs/1/cap_pressure_pa", 1e3),
    ("phase", 0.5),
];

/// Gathered columns are sent at least this often [s of simulated time] (a live viewer lags by
/// up to this much).
pub const COLUMN_FLUSH_S: f64 = 20.0;

fn to_output(e: LogError) -> OutputError {
    OutputError::Log {
        message: e.to_string(),
    }
}

/// Timestamps of gathered samples.
#[derive(Debug, Default)]
struct Stamps {
    times_s: Vec<f64>,
    steps: Vec<i64>,
}

impl Stamps {
    fn push(&mut self, sim: &FaceSim) {
        self.times_s.push(sim.time_s());
        self.steps.push(sim.steps() as i64);
    }

    fn clear(&mut self) {
        self.times_s.clear();
        self.steps.clear();
    }
}

/// One body's pose track: its entity, the pose last logged and the poses gathered since.
struct BodyTrack {
    entity: String,
    last: Option<Pose>,
    stamps: Stamps,
    poses: Vec<Pose>,
}

/// One scalar channel: its entity, the value last logged and the column gathered since.
struct ScalarTrack {
    path: String,
    resolution: f64,
    last: f64,
    stamps: Stamps,
    values: Vec<f64>,
}

/// A polyline's track (the face lines).
struct LineTrack {
    entity: &'static str,
    rgba: [u8; 4],
    z_m: f32,
    last: Vec<[f32; 3]>,
    stamps: Stamps,
    strips: Vec<Vec<[f32; 3]>>,
}

/// Logs a face run through a [`RunLogger`].
pub struct RerunObserver {
    logger: Option<RunLogger>,
    cycles_logged: usize,
    events_logged: usize,
    next_pose_s: f64,
    flushed_at_s: f64,
    bodies: Vec<BodyTrack>,
    scalars: Vec<ScalarTrack>,
    lines: Vec<LineTrack>,
    shearer_stamps: Stamps,
    shearer_index: Vec<f64>,
    shearer_at_m: Vec<Pose>,
}

fn colour(link: &str) -> [u8; 4] {
    super::scene::part_colour(link).map(|c| (c * 255.0).round() as u8)
}

fn entity(i: usize, name: &str) -> String {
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
        let line = |entity, rgba, z_m| LineTrack {
            entity,
            rgba,
            z_m,
            last: Vec::new(),
            stamps: Stamps::default(),
            strips: Vec::new(),
        };
        Self {
            logger: Some(logger),
            cycles_logged: 0,
            events_logged: 0,
            next_pose_s: f64::NEG_INFINITY,
            flushed_at_s: 0.0,
            bodies: Vec::new(),
            scalars: Vec::new(),
            lines: vec![
                line("/face/lines/conveyor", [40, 200, 120, 255], 0.35),
                line("/face/lines/supports", [200, 120, 40, 255], 0.35),
                line("/face/lines/coal_face", [150, 150, 150, 255], 0.8),
            ],
            shearer_stamps: Stamps::default(),
            shearer_index: Vec::new(),
            shearer_at_m: Vec::new(),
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
                let path = entity(i, name);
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
        log.log_static_shape(
            "/face/shearer/body",
            &Shape::Box {
                half_extents_m: SHEARER_HALF_EXTENTS_M,
            },
            Pose::IDENTITY,
            SHEARER_RGBA.map(|c| (c * 255.0).round() as u8),
        )
        .map_err(to_output)
    }

    /// Gather every body's pose that moved since its last logged one.
    fn gather_poses(&mut self, sim: &FaceSim) {
        let world = &sim.face.world;
        let mut k = 0;
        for (i, s) in sim.face.supports.iter().enumerate() {
            for (h, name) in s.all.iter().zip(&s.names) {
                if self.bodies.len() <= k {
                    self.bodies.push(BodyTrack {
                        entity: entity(i, name),
                        last: None,
                        stamps: Stamps::default(),
                        poses: Vec::new(),
                    });
                }
                let track = &mut self.bodies[k];
                let pose = pose_of(&world.bodies[*h]);
                // a non-finite pose is the divergence `run_face` reports; it is not logged
                if pose.is_valid() && track.last.is_none_or(|last| moved(&last, &pose)) {
                    track.stamps.push(sim);
                    track.poses.push(pose);
                    track.last = Some(pose);
                }
                k += 1;
            }
        }
    }

    /// Gather the scalars, the lines and the shearer; log straightness and events as rows.
    fn log_step(&mut self, sim: &FaceSim, last: bool) -> Result<(), OutputError> {
        for i in 0..sim.cfg.supports {
            self.gather_support(sim, i, last);
        }
        self.shearer_stamps.push(sim);
        let shearer = super::coal::shearer_index(sim);
        self.shearer_index.push(sim.sequencer.shearer_support(
            &sim.cfg.advance,
            sim.time_s(),
            PITCH_M,
        ));
        self.shearer_at_m.push(Pose::from_translation_m([
            super::coal::shearer_x_m(sim) as f32,
            super::coal::support_y_m(sim, shearer) as f32,
            SHEARER_Z_M,
        ]));
        let (bases, pans) = sim.lines();
        let wall = super::coal::wall_line(sim);
        for (track, line) in self.lines.iter_mut().zip([&pans, &bases, &wall]) {
            let points: Vec<[f32; 3]> = line
                .iter()
                .map(|(y, x)| [*x as f32, *y as f32, track.z_m])
                .collect();
            let changed = track.last.len() != points.len()
                || track
                    .last
                    .iter()
                    .zip(&points)
                    .any(|(a, b)| (0..3).any(|k| (a[k] - b[k]).abs() > LINE_TOLERANCE_M));
            if changed || last {
                track.stamps.push(sim);
                track.strips.push(points.clone());
                track.last = points;
            }
        }
        let log = self.logger.as_ref().ok_or(OutputError::Log {
            message: "the recording is already closed".into(),
        })?;
        log.set_time(sim.time_s(), sim.steps() as i64);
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
        if sim.time_s() - self.flushed_at_s >= COLUMN_FLUSH_S {
            self.flush_columns()?;
            self.flushed_at_s = sim.time_s();
        }
        Ok(())
    }

    /// Support `i`'s channels ([`SCALARS`]): each where it has changed by more than its
    /// resolution since it was last logged (so what the viewer shows, the latest value, is
    /// within that of the truth; a frozen support logs nothing), and every one at the end.
    fn gather_support(&mut self, sim: &FaceSim, i: usize, last: bool) {
        let x = sim.sample(i);
        let values = [
            x.ram_stroke_m,
            x.ram_stroke_m + x.ram_error_m,
            x.ram_error_m,
            x.ram_cap_pa,
            x.ram_rod_pa,
            x.ram_command_v,
            x.leg_cap_pa,
            x.leg_caps_pa[0],
            x.leg_caps_pa[1],
            f64::from(super::output::phase_code(x.phase)),
        ];
        let first = i * SCALARS.len();
        if self.scalars.len() <= first {
            self.scalars
                .extend(SCALARS.iter().map(|(name, resolution)| ScalarTrack {
                    path: format!("/face/support/{i:03}/{name}"),
                    resolution: *resolution,
                    last: f64::NAN,
                    stamps: Stamps::default(),
                    values: Vec::new(),
                }));
        }
        for (track, v) in self.scalars[first..first + SCALARS.len()]
            .iter_mut()
            .zip(values)
        {
            let within = (v - track.last).abs() <= track.resolution;
            // a first value (last is NaN), or a NaN one, is never within: always logged
            if last || !within {
                track.stamps.push(sim);
                track.values.push(v);
                track.last = v;
            }
        }
    }

    /// Send everything gathered, one chunk per entity.
    fn flush_columns(&mut self) -> Result<(), OutputError> {
        let log = self.logger.as_ref().ok_or(OutputError::Log {
            message: "the recording is already closed".into(),
        })?;
        for b in &mut self.bodies {
            if !b.poses.is_empty() {
                log.log_pose_series(&b.entity, &b.stamps.times_s, &b.stamps.steps, &b.poses)
                    .map_err(to_output)?;
                b.stamps.clear();
                b.poses.clear();
            }
        }
        for s in &mut self.scalars {
            if !s.values.is_empty() {
                log.log_scalar_series(&s.path, &s.stamps.times_s, &s.stamps.steps, &s.values)
                    .map_err(to_output)?;
                s.stamps.clear();
                s.values.clear();
            }
        }
        for l in &mut self.lines {
            if !l.strips.is_empty() {
                log.log_line_strip_series(
                    l.entity,
                    &l.stamps.times_s,
                    &l.stamps.steps,
                    &l.strips,
                    l.rgba,
                )
                .map_err(to_output)?;
                l.stamps.clear();
                l.strips.clear();
            }
        }
        if !self.shearer_index.is_empty() {
            let st = &self.shearer_stamps;
            log.log_scalar_series(
                "/face/shearer_support",
                &st.times_s,
                &st.steps,
                &self.shearer_index,
            )
            .map_err(to_output)?;
            log.log_pose_series("/face/shearer", &st.times_s, &st.steps, &self.shearer_at_m)
                .map_err(to_output)?;
            self.shearer_stamps.clear();
            self.shearer_index.clear();
            self.shearer_at_m.clear();
        }
        Ok(())
    }
}

/// The viewer layout of a face run: the 3D face beside tabs of the first group's ram strokes
/// against their references, their errors, their leg pressures, and the straightness per cycle.
pub fn blueprint(sim: &FaceSim) -> re_sdk::blueprint::Blueprint {
    use re_sdk::blueprint::{Blueprint, ContainerLike, Horizontal, Spatial3DView, Tabs};
    use re_sdk::blueprint::{TimeSeriesView, Vertical};
    let group: Vec<usize> = sim.sequencer.groups.first().cloned().unwrap_or_default();
    let names: Vec<String> = group.iter().map(|i| i.to_string()).collect();
    let channels = |suffixes: &[&str]| -> Vec<String> {
        group
            .iter()
            .flat_map(|i| {
                suffixes
                    .iter()
                    .map(move |c| format!("/face/support/{i:03}/{c}"))
            })
            .collect()
    };
    let series = |title: &str, suffixes: &[&str]| -> ContainerLike {
        TimeSeriesView::new(format!("{title}, supports {}", names.join(", ")))
            .with_origin("/face")
            .with_contents(channels(suffixes))
            .into()
    };
    let face = Spatial3DView::new("face").with_origin("/").with_contents([
        "/face/support/**",
        "/face/pan/**",
        "/face/lines/**",
        "/face/shearer/**",
    ]);
    let plots = Vertical::new([
        series(
            "ram stroke and reference [m]",
            &["ram/stroke_m", "ram/reference_m"],
        ),
        series("ram error [m]", &["ram/error_m"]),
        series(
            "leg pressures [Pa]",
            &["legs/0/cap_pressure_pa", "legs/1/cap_pressure_pa"],
        ),
    ]);
    let straightness = TimeSeriesView::new("straightness per cycle [mm]")
        .with_origin("/face/straightness")
        .with_contents(["/face/straightness/**"]);
    Blueprint::new(Horizontal::new([
        face.into(),
        Tabs::new([plots.into(), straightness.into()]).into(),
    ]))
}

impl FaceObserver for RerunObserver {
    fn start(&mut self, sim: &FaceSim) -> Result<(), OutputError> {
        let log = self.logger()?;
        log.send_blueprint(&blueprint(sim)).map_err(to_output)?;
        log.set_recording_name(&sim.cfg.name).map_err(to_output)?;
        self.log_shapes(sim)?;
        self.flushed_at_s = sim.time_s();
        self.step(sim)?;
        self.log_step(sim, false)
    }

    fn step(&mut self, sim: &FaceSim) -> Result<(), OutputError> {
        if sim.time_s() + 1e-9 >= self.next_pose_s {
            self.gather_poses(sim);
            let period_s = 1.0 / sim.cfg.log_pose_rate_hz;
            self.next_pose_s = if self.next_pose_s.is_finite() {
                (self.next_pose_s + period_s).max(sim.time_s())
            } else {
                sim.time_s() + period_s
            };
        }
        Ok(())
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
        let flushed = self.flush_columns();
        if let Some(log) = self.logger.as_ref() {
            let m = sim.metrics();
            let text = if m.stable {
                format!("run finished at {:.3} s", m.sim_seconds)
            } else {
                format!("run ended unfinished at {:.3} s", m.sim_seconds)
            };
            log.set_time(sim.time_s(), sim.steps() as i64);
            let _ = log.log_text("/events", &text);
        }
        let close = match self.logger.take() {
            Some(l) => l.flush_and_close().map_err(to_output),
            None => Ok(()),
        };
        step.and(flushed).and(close)
    }
}

/// A logged pose is renewed when the body has moved by more than [`POSE_TOLERANCE_M`] or turned
/// by more than about 2·[`POSE_TOLERANCE_RAD`]: a resting body's solver jitter and creep are not
/// logged, a visible motion always is. Measured on the default face (30 supports, 271 s, poses
/// at 30 Hz): 20 µm / 40 µrad wrote 40.6 MB, 0.2 mm / 0.4 mrad 32.9 MB, steps far below what
/// the 3D view shows (the face lines, which show millimetres, keep 20 µm).
const POSE_TOLERANCE_M: f32 = 2e-4;
/// See [`POSE_TOLERANCE_M`] (quaternion components, ≈ half the angle in rad).
const POSE_TOLERANCE_RAD: f32 = 2e-4;
/// A face line's point is renewed past this [m].
const LINE_TOLERANCE_M: f32 = 2e-5;

fn moved(last: &Pose, now: &Pose) -> bool {
    (0..3).any(|k| (last.translation_m[k] - now.translation_m[k]).abs() > POSE_TOLERANCE_M)
        || (0..4).any(|k| (last.rotation_xyzw[k] - now.rotation_xyzw[k]).abs() > POSE_TOLERANCE_RAD)
}

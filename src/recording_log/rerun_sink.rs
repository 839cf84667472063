//! [`RunLogger`]: the one owner of a rerun `re_sdk::RecordingStream`, writing a `.rrd` file or
//! streaming to a live viewer.
//!
//! The file sink writes the `.rrd` footer (its chunk manifest) only when the stream is dropped,
//! so the logger owns the stream and nothing else may hold it: dropping the logger — by
//! [`RunLogger::flush_and_close`], by returning an error past it, or by a panic unwinding past
//! it — completes the file. `std::process::exit` (or `panic = "abort"`) while a logger is alive
//! leaves the file without its footer.

use super::error::LogError;
use super::pose::Pose;
use super::shape::Shape;
use re_sdk_types::{archetypes, components};
use std::path::PathBuf;
use std::time::Duration;

/// The timeline of simulated time [s] (a rerun duration timeline).
pub const SIM_TIME_TIMELINE: &str = "sim_time";
/// The timeline of physics or control steps (a rerun sequence timeline).
pub const STEP_TIMELINE: &str = "step";

/// How long [`RunLogger::new`] waits for a viewer to accept a [`LogTarget::Connect`] stream.
pub const CONNECT_TIMEOUT: Duration = Duration::from_secs(5);
/// How long [`RunLogger::flush_and_close`] waits for a live viewer to take pending data.
pub const CLOSE_TIMEOUT: Duration = Duration::from_secs(30);

/// Where a run's log goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LogTarget {
    /// A `.rrd` file, created or truncated.
    File(PathBuf),
    /// A running viewer's gRPC proxy: `None` for rerun's default (`127.0.0.1:9876`), or
    /// `host:port`, or a full `rerun+http://host:port/proxy` URL.
    Connect(Option<String>),
}

impl LogTarget {
    /// The gRPC URL for [`LogTarget::Connect`], `None` for a file.
    pub fn connect_url(&self) -> Option<String> {
        match self {
            LogTarget::File(_) => None,
            LogTarget::Connect(None) => Some(re_sdk::DEFAULT_CONNECT_URL.to_owned()),
            LogTarget::Connect(Some(addr)) if addr.contains("://") => Some(addr.clone()),
            LogTarget::Connect(Some(addr)) => Some(format!("rerun+http://{addr}/proxy")),
        }
    }

    /// The file path or the URL, for messages.
    pub fn describe(&self) -> String {
        match self {
            LogTarget::File(path) => path.display().to_string(),
            LogTarget::Connect(_) => self.connect_url().unwrap_or_default(),
        }
    }
}

/// A run's log: static geometry once, then per step a time, transforms and scalars.
///
/// The world frame is right-handed with z up (as in the URDF models); every body's transform is
/// `world_from_body`. Only the `sim_time` and `step` timelines are recorded (rerun's wall-clock
/// `log_time` and `log_tick` are switched off, so two runs of the same scenario log the same
/// data).
#[derive(Debug)]
pub struct RunLogger {
    stream: re_sdk::RecordingStream,
    target: LogTarget,
}

impl RunLogger {
    /// Open `target` for the application `app_id` (the viewer groups recordings by it).
    ///
    /// For [`LogTarget::Connect`] this waits up to [`CONNECT_TIMEOUT`] for the viewer and
    /// fails with [`LogError::Connect`] when none answers.
    pub fn new(app_id: &str, target: &LogTarget) -> Result<Self, LogError> {
        let app = re_sdk::ApplicationId::try_new(app_id).map_err(|_| LogError::AppId {
            app_id: app_id.to_owned(),
        })?;
        let builder = re_sdk::RecordingStreamBuilder::new(app);
        let stream = match target {
            LogTarget::File(path) => builder.save(path).map_err(|source| LogError::Create {
                path: path.clone(),
                source,
            })?,
            LogTarget::Connect(_) => {
                let url = target.connect_url().unwrap_or_default();
                let stream =
                    builder
                        .connect_grpc_opts(url.clone())
                        .map_err(|source| LogError::Address {
                            url: url.clone(),
                            source,
                        })?;
                Self::await_viewer(&stream, &url)?;
                stream
            }
        };
        stream.set_log_time_enabled(false);
        stream.set_log_tick_enabled(false);
        let logger = Self {
            stream,
            target: target.clone(),
        };
        logger.log_static("/", &archetypes::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        Ok(logger)
    }

    /// A gRPC stream connects lazily: push a flush through it to learn whether a viewer is
    /// there (the flush fails once the connect attempt outlasts rerun's own 5 s limit).
    fn await_viewer(stream: &re_sdk::RecordingStream, url: &str) -> Result<(), LogError> {
        stream
            .flush_with_timeout(CONNECT_TIMEOUT)
            .map_err(|e| LogError::Connect {
                url: url.to_owned(),
                message: e.to_string(),
            })
    }

    /// Where this logger writes.
    pub fn target(&self) -> &LogTarget {
        &self.target
    }

    /// Set the recording's name (shown by the viewer instead of its id).
    pub fn set_recording_name(&self, name: &str) -> Result<(), LogError> {
        self.stream
            .send_recording_name(name)
            .map_err(|source| LogError::Log {
                entity: "/__properties".to_owned(),
                source,
            })
    }

    /// Log `shape` once, statically, at `entity`, placed by `body_from_shape` in the frame of
    /// that entity (the body whose transform [`Self::log_transform`] logs at the same path or
    /// an ancestor), filled with `rgba` (unmultiplied, alpha 255 opaque).
    pub fn log_static_shape(
        &self,
        entity: &str,
        shape: &Shape,
        body_from_shape: Pose,
        rgba: [u8; 4],
    ) -> Result<(), LogError> {
        if let Some(reason) = shape.problem() {
            return Err(invalid(entity, reason));
        }
        if !body_from_shape.is_valid() {
            return Err(invalid(
                entity,
                format!("body_from_shape {body_from_shape:?} is not a valid pose"),
            ));
        }
        let colour = components::Color::from_unmultiplied_rgba(rgba[0], rgba[1], rgba[2], rgba[3]);
        match shape {
            Shape::Box { half_extents_m } => self.log_static(
                entity,
                &archetypes::Boxes3D::from_half_sizes([*half_extents_m])
                    .with_centers([body_from_shape.translation_m])
                    .with_quaternions([body_from_shape.rerun_quaternion()])
                    .with_colors([colour])
                    .with_fill_mode(components::FillMode::Solid),
            ),
            Shape::Cylinder {
                radius_m,
                half_length_m,
                axis,
            } => {
                let along_axis = body_from_shape
                    .then(&Pose::from_parts(glam::Vec3::ZERO, axis.rotation_from_z()));
                self.log_static(
                    entity,
                    &archetypes::Cylinders3D::from_lengths_and_radii(
                        [2.0 * half_length_m],
                        [*radius_m],
                    )
                    .with_centers([body_from_shape.translation_m])
                    .with_quaternions([along_axis.rerun_quaternion()])
                    .with_colors([colour])
                    .with_fill_mode(components::FillMode::Solid),
                )
            }
            Shape::Mesh {
                vertices_m,
                triangles,
            } => self.log_static(
                entity,
                &archetypes::Mesh3D::new(Shape::mesh_vertices_in_body_m(
                    vertices_m,
                    &body_from_shape,
                ))
                .with_triangle_indices(triangles.iter().copied())
                .with_albedo_factor(*colour),
            ),
        }
    }

    /// Set the time of everything logged next on this thread: `sim_time` [s] and `step`.
    pub fn set_time(&self, sim_time_s: f64, step: i64) {
        self.stream.set_duration_secs(SIM_TIME_TIMELINE, sim_time_s);
        self.stream.set_time_sequence(STEP_TIMELINE, step);
    }

    /// Log a body's pose at the current time; `entity`'s geometry (and its children's) follows.
    pub fn log_transform(&self, entity: &str, world_from_body: Pose) -> Result<(), LogError> {
        if !world_from_body.is_valid() {
            return Err(invalid(
                entity,
                format!("world_from_body {world_from_body:?} is not a valid pose"),
            ));
        }
        // Only translation and quaternion: `from_translation_rotation` also clears the six
        // other transform fields in every row, about twice the cost; bodies never set those.
        self.log(
            entity,
            &archetypes::Transform3D::update_fields()
                .with_translation(world_from_body.translation_m)
                .with_quaternion(world_from_body.rerun_quaternion()),
        )
    }

    /// Log one sample of a scalar series at the current time. The unit is in the entity's
    /// last path part (`.../stroke_m`). NaN is logged as is (a gap in the plot).
    pub fn log_scalar(&self, entity: &str, value: f64) -> Result<(), LogError> {
        self.log(entity, &archetypes::Scalars::single(value))
    }

    /// Log one sample of each `(entity, value)` series at the current time.
    pub fn log_scalars(&self, items: &[(&str, f64)]) -> Result<(), LogError> {
        items
            .iter()
            .try_for_each(|(entity, value)| self.log_scalar(entity, *value))
    }

    /// Log a whole scalar series at once (much faster than a row per sample): `values[k]` at
    /// `sim_time = times_s[k]` and `step = steps[k]`. Ignores the time set by [`Self::set_time`].
    pub fn log_scalar_series(
        &self,
        entity: &str,
        times_s: &[f64],
        steps: &[i64],
        values: &[f64],
    ) -> Result<(), LogError> {
        check_series(entity, "scalar", times_s, steps, values.len())?;
        let columns = archetypes::Scalars::new(values.iter().copied()).columns_of_unit_batches();
        self.send_columns(entity, times_s, steps, serialized(entity, columns)?)
    }

    /// Log a whole translation-only pose series at once: `world_from_body` is a translation
    /// `translations_m[k]` at `sim_time = times_s[k]`, `step = steps[k]`.
    pub fn log_translation_series(
        &self,
        entity: &str,
        times_s: &[f64],
        steps: &[i64],
        translations_m: &[[f32; 3]],
    ) -> Result<(), LogError> {
        check_series(entity, "translation", times_s, steps, translations_m.len())?;
        let columns = archetypes::Transform3D::update_fields()
            .with_many_translation(translations_m.iter().copied())
            .columns_of_unit_batches();
        self.send_columns(entity, times_s, steps, serialized(entity, columns)?)
    }

    /// Log a whole pose series at once: `world_from_body` is `poses[k]` at
    /// `sim_time = times_s[k]` and `step = steps[k]` (one chunk instead of a row per pose,
    /// the viewer's efficient path). Ignores the time set by [`Self::set_time`].
    pub fn log_pose_series(
        &self,
        entity: &str,
        times_s: &[f64],
        steps: &[i64],
        poses: &[Pose],
    ) -> Result<(), LogError> {
        check_series(entity, "pose", times_s, steps, poses.len())?;
        if let Some(bad) = poses.iter().find(|p| !p.is_valid()) {
            return Err(invalid(
                entity,
                format!("world_from_body {bad:?} is not a valid pose"),
            ));
        }
        let columns = archetypes::Transform3D::update_fields()
            .with_many_translation(poses.iter().map(|p| p.translation_m))
            .with_many_quaternion(poses.iter().map(Pose::rerun_quaternion))
            .columns_of_unit_batches();
        self.send_columns(entity, times_s, steps, serialized(entity, columns)?)
    }

    /// Send a viewer layout (a rerun blueprint) with the recording, active at once and the
    /// default for the application id: a `.rrd` then opens arranged as `blueprint` says.
    pub fn send_blueprint(&self, blueprint: &re_sdk::blueprint::Blueprint) -> Result<(), LogError> {
        blueprint
            .send(
                &self.stream,
                re_sdk::blueprint::BlueprintActivation {
                    make_active: true,
                    make_default: true,
                },
            )
            .map_err(|source| LogError::Log {
                entity: "blueprint".to_owned(),
                source,
            })
    }

    /// Log a whole polyline series at once: `strips_m[k]` (world [m]) at `sim_time =
    /// times_s[k]` and `step = steps[k]`, drawn in `rgba` (logged once, statically).
    pub fn log_line_strip_series(
        &self,
        entity: &str,
        times_s: &[f64],
        steps: &[i64],
        strips_m: &[Vec<[f32; 3]>],
        rgba: [u8; 4],
    ) -> Result<(), LogError> {
        check_series(entity, "line strip", times_s, steps, strips_m.len())?;
        if strips_m.iter().flatten().flatten().any(|v| !v.is_finite()) {
            return Err(invalid(
                entity,
                "line strip has a non-finite point".to_owned(),
            ));
        }
        let colour = components::Color::from_unmultiplied_rgba(rgba[0], rgba[1], rgba[2], rgba[3]);
        self.log_static(
            entity,
            &archetypes::LineStrips3D::update_fields().with_colors([colour]),
        )?;
        let columns = archetypes::LineStrips3D::update_fields()
            .with_strips(strips_m.iter().map(|s| s.iter().copied()))
            .columns_of_unit_batches();
        self.send_columns(entity, times_s, steps, serialized(entity, columns)?)
    }

    fn send_columns(
        &self,
        entity: &str,
        times_s: &[f64],
        steps: &[i64],
        columns: impl IntoIterator<Item = re_sdk::SerializedComponentColumn>,
    ) -> Result<(), LogError> {
        let sim_time =
            re_sdk::log::TimeColumn::new_duration_secs(SIM_TIME_TIMELINE, times_s.iter().copied());
        let step = re_sdk::log::TimeColumn::new_sequence(STEP_TIMELINE, steps.iter().copied());
        self.stream
            .send_columns(entity, [sim_time, step], columns)
            .map_err(|source| LogError::Log {
                entity: entity.to_owned(),
                source,
            })
    }

    /// Log a polyline at the current time (the face line, a head-to-tail line) in world
    /// coordinates [m], drawn in `rgba`.
    pub fn log_line_strip(
        &self,
        entity: &str,
        points_m: &[[f32; 3]],
        rgba: [u8; 4],
    ) -> Result<(), LogError> {
        if points_m.iter().flatten().any(|v| !v.is_finite()) {
            return Err(invalid(
                entity,
                "line strip has a non-finite point".to_owned(),
            ));
        }
        let colour = components::Color::from_unmultiplied_rgba(rgba[0], rgba[1], rgba[2], rgba[3]);
        self.log(
            entity,
            &archetypes::LineStrips3D::new([points_m.iter().copied()]).with_colors([colour]),
        )
    }

    /// Log a text event at the current time (a run error, a state-machine transition), at
    /// rerun's `INFO` level.
    pub fn log_text(&self, entity: &str, text: &str) -> Result<(), LogError> {
        self.log_text_at_level(entity, text, components::TextLogLevel::INFO)
    }

    /// Log a text event at the current time with a level: `"ERROR"`, `"WARN"`, `"INFO"`, ...
    pub fn log_text_at_level(&self, entity: &str, text: &str, level: &str) -> Result<(), LogError> {
        self.log(entity, &archetypes::TextLog::new(text).with_level(level))
    }

    /// Send everything pending and close the target; for a file this writes the footer.
    ///
    /// Dropping the logger closes it too, but can only report a failure to flush on stderr
    /// (through rerun's own log); this returns it.
    pub fn flush_and_close(self) -> Result<(), LogError> {
        let flushed = match self.target {
            LogTarget::File(_) => self.stream.flush_blocking(),
            LogTarget::Connect(_) => self.stream.flush_with_timeout(CLOSE_TIMEOUT),
        };
        flushed.map_err(|e| LogError::Flush {
            target: self.target.describe(),
            message: e.to_string(),
        })
        // `self` (the last handle on the stream) drops here: the file sink writes its footer
        // and joins its writer thread before this returns.
    }

    fn log(&self, entity: &str, data: &impl re_sdk::AsComponents) -> Result<(), LogError> {
        self.stream
            .log(entity, data)
            .map_err(|source| LogError::Log {
                entity: entity.to_owned(),
                source,
            })
    }

    fn log_static(&self, entity: &str, data: &impl re_sdk::AsComponents) -> Result<(), LogError> {
        self.stream
            .log_static(entity, data)
            .map_err(|source| LogError::Log {
                entity: entity.to_owned(),
                source,
            })
    }
}

/// A series of `rows` values must come with as many times and steps.
fn check_series(
    entity: &str,
    what: &str,
    times_s: &[f64],
    steps: &[i64],
    rows: usize,
) -> Result<(), LogError> {
    if times_s.len() == rows && steps.len() == rows {
        return Ok(());
    }
    Err(invalid(
        entity,
        format!(
            "{what} series of {rows} values has {} times and {} steps",
            times_s.len(),
            steps.len()
        ),
    ))
}

/// The columns of a series, or the serialisation error naming `entity`.
fn serialized<T>(
    entity: &str,
    columns: Result<T, re_sdk::SerializationError>,
) -> Result<T, LogError> {
    columns.map_err(|source| LogError::Serialize {
        entity: entity.to_owned(),
        source,
    })
}

fn invalid(entity: &str, reason: String) -> LogError {
    LogError::Invalid {
        entity: entity.to_owned(),
        reason,
    }
}

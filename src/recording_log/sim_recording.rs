//! Logging a finished standalone-plant [`Recording`] (the `facetwin run` scenarios) in one go.

use super::entity_path::{standalone_cylinder, EVENTS, STANDALONE_REFERENCE_M};
use super::error::LogError;
use super::pose::Pose;
use super::rerun_sink::RunLogger;
use super::shape::{Axis, Shape};
use crate::sim::Recording;

/// Lateral spacing of the schematic cylinders, a typical support pitch [m].
pub const SCHEMATIC_PITCH_M: f32 = 1.75;
/// Barrel of the schematic cylinder: radius [m] and half length [m]. Schematic, not to scale.
const BARREL_RADIUS_M: f32 = 0.09;
const BARREL_HALF_LENGTH_M: f32 = 0.6;
const ROD_RADIUS_M: f32 = 0.05;
const ROD_HALF_LENGTH_M: f32 = 0.6;

/// Log every channel of `rec` (a run named `name`) on the `sim_time` and `step` timelines.
///
/// - `/reference_m` and `/cylinder/<i>/<channel>` for i from 1, one scalar series per
///   `timeseries.csv` column (`/cylinder/1/position_m` is column `c1_position_m`); samples that
///   are NaN ("not estimated", an empty CSV field) are left out, and a channel with none is not
///   logged;
/// - static geometry: `/cylinder/<i>/barrel` (fixed) and `/cylinder/<i>/rod`, whose transform
///   follows the true position along x; cylinder i sits at y = (i − 1)·[`SCHEMATIC_PITCH_M`];
/// - `/events`: one line at the start naming the run.
pub fn log_recording(logger: &RunLogger, rec: &Recording, name: &str) -> Result<(), LogError> {
    logger.set_recording_name(name)?;
    let steps: Vec<i64> = (0..rec.len() as i64).collect();
    logger.set_time(rec.time_s.first().copied().unwrap_or(0.0), 0);
    logger.log_text(
        EVENTS,
        &format!(
            "run {name}: {} cylinders, {} samples",
            rec.cylinders.len(),
            rec.len()
        ),
    )?;
    log_finite(
        logger,
        STANDALONE_REFERENCE_M,
        &rec.time_s,
        &steps,
        &rec.reference_m,
    )?;
    for (i, trace) in rec.cylinders.iter().enumerate() {
        let number = i + 1;
        let y_m = i as f32 * SCHEMATIC_PITCH_M;
        log_schematic(logger, number, y_m)?;
        let rod_m: Vec<[f32; 3]> = trace
            .position_m
            .iter()
            .map(|&x| [x as f32, y_m, 0.0])
            .collect();
        logger.log_translation_series(
            &standalone_cylinder(number, "rod"),
            &rec.time_s,
            &steps,
            &rod_m,
        )?;
        for (channel, values) in trace.columns() {
            log_finite(
                logger,
                &standalone_cylinder(number, channel),
                &rec.time_s,
                &steps,
                values,
            )?;
        }
    }
    Ok(())
}

/// The barrel (fixed, behind x = 0) and the rod (its tip at x = position).
fn log_schematic(logger: &RunLogger, number: usize, y_m: f32) -> Result<(), LogError> {
    let grey = [150, 150, 160, 255];
    let chrome = [210, 210, 220, 255];
    logger.log_static_shape(
        &standalone_cylinder(number, "barrel"),
        &Shape::Cylinder {
            radius_m: BARREL_RADIUS_M,
            half_length_m: BARREL_HALF_LENGTH_M,
            axis: Axis::X,
        },
        Pose::from_translation_m([-BARREL_HALF_LENGTH_M, y_m, 0.0]),
        grey,
    )?;
    logger.log_static_shape(
        &standalone_cylinder(number, "rod"),
        &Shape::Cylinder {
            radius_m: ROD_RADIUS_M,
            half_length_m: ROD_HALF_LENGTH_M,
            axis: Axis::X,
        },
        Pose::from_translation_m([-ROD_HALF_LENGTH_M, 0.0, 0.0]),
        chrome,
    )
}

/// Log the finite samples of one channel; nothing when there are none.
fn log_finite(
    logger: &RunLogger,
    entity: &str,
    times_s: &[f64],
    steps: &[i64],
    values: &[f64],
) -> Result<(), LogError> {
    if values.iter().all(|v| v.is_finite()) {
        return logger.log_scalar_series(entity, times_s, steps, values);
    }
    let kept: Vec<usize> = (0..values.len())
        .filter(|&k| values[k].is_finite())
        .collect();
    if kept.is_empty() {
        return Ok(());
    }
    let pick_f = |v: &[f64]| kept.iter().map(|&k| v[k]).collect::<Vec<_>>();
    let kept_steps: Vec<i64> = kept.iter().map(|&k| steps[k]).collect();
    logger.log_scalar_series(entity, &pick_f(times_s), &kept_steps, &pick_f(values))
}

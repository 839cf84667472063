//! Run metrics: tracking, synchronisation, estimation and actuation figures, written to
//! `metrics.json`. Errors are computed from the *true* rod position against the reference
//! (e = y − y_d); the user-facing figures are in mm.

use crate::sim::Recording;
use serde::Serialize;

/// Figures for one cylinder.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CylinderMetrics {
    /// max |e| [mm].
    pub max_abs_error_mm: f64,
    /// mean |e| [mm].
    pub mean_abs_error_mm: f64,
    /// RMS e [mm].
    pub rms_error_mm: f64,
    /// |e| at the end of the run [mm].
    pub final_abs_error_mm: f64,
    /// RMS of (v̂ − v) [mm/s]; null when the controller estimates no velocity.
    pub velocity_estimate_rms_error_mm_s: Option<f64>,
    /// RMS of (D̂ − D) [m/s³]; null when the controller has no compensator.
    pub nnc_rms_error: Option<f64>,
    /// RMS of the true lumped disturbance D [m/s³].
    pub disturbance_rms: f64,
    /// Fraction of samples with the command at its limit.
    pub saturation_fraction: f64,
    /// RMS of the sample-to-sample command change [V] (chatter).
    pub command_step_rms_v: f64,
    /// max |u| [V].
    pub max_abs_command_v: f64,
}

/// Synchronisation between adjacent cylinders: e_i − e_{i+1}.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SyncMetrics {
    /// max |e_i − e_{i+1}| over all adjacent pairs [mm].
    pub max_abs_mm: f64,
    /// mean |e_i − e_{i+1}| over all adjacent pairs and samples [mm].
    pub mean_abs_mm: f64,
}

/// Everything `metrics.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunMetrics {
    /// Scenario name.
    pub scenario: String,
    /// "pi" or "roc".
    pub controller: String,
    /// Finite, bounded (max |e| < 100 mm) and not saturated most of the time (< 50 %).
    pub stable: bool,
    /// Simulated time [s].
    pub duration_s: f64,
    /// Per cylinder.
    pub cylinders: Vec<CylinderMetrics>,
    /// Adjacent synchronisation.
    pub sync: SyncMetrics,
}

fn rms(it: impl Iterator<Item = f64>) -> (f64, usize) {
    let (mut s, mut n) = (0.0, 0usize);
    for x in it {
        s += x * x;
        n += 1;
    }
    (if n > 0 { (s / n as f64).sqrt() } else { 0.0 }, n)
}

/// Compute the metrics of a recording.
pub fn compute(rec: &Recording, scenario: &str, controller: &str) -> RunMetrics {
    let n = rec.len().max(1) as f64;
    let mut finite = true;
    let cylinders: Vec<CylinderMetrics> = rec
        .cylinders
        .iter()
        .map(|c| {
            let errs: Vec<f64> = c
                .position_m
                .iter()
                .zip(&rec.reference_m)
                .map(|(y, r)| (y - r) * 1e3)
                .collect();
            finite &= errs.iter().all(|e| e.is_finite());
            let (rms_e, _) = rms(errs.iter().copied());
            let vel = rms(c
                .velocity_est_m_s
                .iter()
                .zip(&c.velocity_m_s)
                .filter(|(e, v)| !e.is_nan() && !v.is_nan())
                .map(|(e, v)| (e - v) * 1e3));
            let nnc = rms(c
                .disturbance_est_m_s3
                .iter()
                .zip(&c.disturbance_m_s3)
                .filter(|(e, d)| !e.is_nan() && !d.is_nan())
                .map(|(e, d)| e - d));
            let lim = rec.command_limit_v * (1.0 - 1e-9);
            CylinderMetrics {
                max_abs_error_mm: errs.iter().fold(0.0, |m, e| m.max(e.abs())),
                mean_abs_error_mm: errs.iter().map(|e| e.abs()).sum::<f64>() / n,
                rms_error_mm: rms_e,
                final_abs_error_mm: errs.last().map_or(0.0, |e| e.abs()),
                velocity_estimate_rms_error_mm_s: (vel.1 > 0).then_some(vel.0),
                nnc_rms_error: (nnc.1 > 0).then_some(nnc.0),
                disturbance_rms: rms(c.disturbance_m_s3.iter().copied()).0,
                saturation_fraction: c.command_v.iter().filter(|u| u.abs() >= lim).count() as f64
                    / n,
                command_step_rms_v: rms(c.command_v.windows(2).map(|w| w[1] - w[0])).0,
                max_abs_command_v: c.command_v.iter().fold(0.0, |m, u| m.max(u.abs())),
            }
        })
        .collect();
    let (mut max_sync, mut sum_sync, mut count) = (0.0f64, 0.0, 0usize);
    for pair in rec.cylinders.windows(2) {
        for k in 0..rec.len() {
            let d = ((pair[0].position_m[k] - pair[1].position_m[k]) * 1e3).abs();
            max_sync = max_sync.max(d);
            sum_sync += d;
            count += 1;
        }
    }
    let stable = finite
        && cylinders
            .iter()
            .all(|c| c.max_abs_error_mm < 100.0 && c.saturation_fraction < 0.5);
    RunMetrics {
        scenario: scenario.to_string(),
        controller: controller.to_string(),
        stable,
        duration_s: rec.time_s.last().copied().unwrap_or(0.0),
        cylinders,
        sync: SyncMetrics {
            max_abs_mm: max_sync,
            mean_abs_mm: if count > 0 {
                sum_sync / count as f64
            } else {
                0.0
            },
        },
    }
}

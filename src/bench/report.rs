//! What a face benchmark run reports: timing and the face's geometry. Millimetres appear only
//! here, at the user-facing edge, and every such field says `_mm`.

use rapier3d::prelude::Vector;

use super::face_scene::{base_straightness_m, FaceBenchConfig, FaceVariant, RamMode};
use super::FrictionSource;

/// Timing and geometry of one face benchmark run (serialised as one JSON object).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FaceBenchReport {
    /// Number of supports N.
    pub supports: usize,
    /// Held or free pans.
    pub variant: FaceVariant,
    /// Hydraulic PI or constant ram force.
    pub mode: RamMode,
    /// Simulated time, s.
    pub sim_seconds: f64,
    /// Wall time of the whole step loop (control, forces and physics), s.
    pub wall_seconds: f64,
    /// Wall time inside the physics step call alone, s.
    pub physics_seconds: f64,
    /// Physics steps taken.
    pub steps: u64,
    /// Physics step length, s.
    pub dt_seconds: f64,
    /// Hydraulic + PI sub-steps per physics step.
    pub hydraulic_substeps: u32,
    /// Steps per wall second of the whole loop.
    pub steps_per_second: f64,
    /// Wall seconds of the whole loop per simulated second.
    pub wall_per_sim_second: f64,
    /// Physics seconds per simulated second.
    pub physics_per_sim_second: f64,
    /// Mean advance of the base centres along y, mm.
    pub mean_base_travel_mm: f64,
    /// Smallest base advance, mm.
    pub min_base_travel_mm: f64,
    /// Largest base advance, mm.
    pub max_base_travel_mm: f64,
    /// Mean advance of the pan centres along y, mm (negative: dragged back).
    pub mean_pan_travel_mm: f64,
    /// Largest |x| displacement of any base centre, mm (sideways creep along the face).
    pub max_base_x_drift_mm: f64,
    /// Largest deviation of the final base centres from their least-squares line, mm.
    pub straightness_mm: f64,
    /// Rapier substeps (its `num_solver_iterations`) per step.
    pub solver_iterations: usize,
    /// Gauss–Seidel sweeps per rapier substep.
    pub pgs_iterations: usize,
    /// Where the base friction coefficients came from.
    pub friction_source: FrictionSource,
}

const MM_PER_M: f64 = 1000.0;

impl FaceBenchReport {
    /// Assembles the report from the base/pan centres at start and end (simulation frame).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn from_run(
        cfg: &FaceBenchConfig,
        friction_source: FrictionSource,
        steps: u64,
        wall_seconds: f64,
        physics_seconds: f64,
        start: &[[Vector; 2]],
        end: &[[Vector; 2]],
        x_shift_m: f64,
    ) -> Self {
        let dt_s = cfg.physics_dt_s;
        let sim_seconds = steps as f64 * dt_s;
        let travel_mm = |body: usize| -> Vec<f64> {
            start
                .iter()
                .zip(end)
                .map(|(s, e)| f64::from(e[body].y - s[body].y) * MM_PER_M)
                .collect()
        };
        let base_mm = travel_mm(0);
        let pan_mm = travel_mm(1);
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let x_drift_mm = start
            .iter()
            .zip(end)
            .map(|(s, e)| f64::from((e[0].x - s[0].x).abs()) * MM_PER_M)
            .fold(0.0, f64::max);
        let per_sim = |t: f64| {
            if sim_seconds > 0.0 {
                t / sim_seconds
            } else {
                0.0
            }
        };
        Self {
            supports: cfg.supports,
            variant: cfg.variant,
            mode: cfg.mode,
            sim_seconds,
            wall_seconds,
            physics_seconds,
            steps,
            dt_seconds: dt_s,
            hydraulic_substeps: cfg.hydraulic_substeps.max(1),
            steps_per_second: if wall_seconds > 0.0 {
                steps as f64 / wall_seconds
            } else {
                0.0
            },
            wall_per_sim_second: per_sim(wall_seconds),
            physics_per_sim_second: per_sim(physics_seconds),
            mean_base_travel_mm: mean(&base_mm),
            min_base_travel_mm: base_mm.iter().copied().fold(f64::INFINITY, f64::min),
            max_base_travel_mm: base_mm.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            mean_pan_travel_mm: mean(&pan_mm),
            max_base_x_drift_mm: x_drift_mm,
            straightness_mm: base_straightness_m(end, x_shift_m) * MM_PER_M,
            solver_iterations: cfg.integration_parameters.num_solver_iterations,
            pgs_iterations: cfg.integration_parameters.num_internal_pgs_iterations,
            friction_source,
        }
    }
}

/// Straightness of points `(x, y)`, m: the largest |y − (a + b·x)| about the least-squares line
/// `y = a + b·x`, with `b = Σ(x−x̄)(y−ȳ)/Σ(x−x̄)²`, `a = ȳ − b·x̄`. Fewer than two points, or all at
/// one x, give the largest |y − ȳ|.
pub fn straightness_m(points: &[(f64, f64)]) -> f64 {
    if points.is_empty() {
        return 0.0;
    }
    let n = points.len() as f64;
    let x_mean = points.iter().map(|p| p.0).sum::<f64>() / n;
    let y_mean = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 - x_mean).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - x_mean) * (p.1 - y_mean)).sum();
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    points
        .iter()
        .map(|p| (p.1 - (y_mean + slope * (p.0 - x_mean))).abs())
        .fold(0.0, f64::max)
}

/// The human-readable lines of a report.
pub fn format_human(report: &FaceBenchReport) -> String {
    let r = report;
    format!(
        "face bench: N = {n}, variant {variant}, mode {mode}, {sim:.3} s simulated, dt = {dt_ms} ms, hydraulics every {hyd_ms} ms, rapier {iters} substep(s) x {pgs} PGS sweep(s)\n\
         speed:    {sps:.0} steps/s, {wall_per:.3} wall s per simulated s ({wall:.3} s wall, {phys:.3} s in the physics step = {phys_per:.3} s per simulated s)\n\
         bases:    mean travel {base:.3} mm (min {bmin:.3}, max {bmax:.3}), straightness {straight:.3} mm, max x drift {xd:.3} mm\n\
         pans:     mean travel {pan:.3} mm",
        n = r.supports,
        variant = r.variant.as_str(),
        mode = r.mode.as_str(),
        sim = r.sim_seconds,
        dt_ms = r.dt_seconds * 1000.0,
        hyd_ms = r.dt_seconds * 1000.0 / f64::from(r.hydraulic_substeps.max(1)),
        iters = r.solver_iterations,
        pgs = r.pgs_iterations,
        sps = r.steps_per_second,
        wall_per = r.wall_per_sim_second,
        wall = r.wall_seconds,
        phys = r.physics_seconds,
        phys_per = r.physics_per_sim_second,
        base = r.mean_base_travel_mm,
        bmin = r.min_base_travel_mm,
        bmax = r.max_base_travel_mm,
        straight = r.straightness_mm,
        xd = r.max_base_x_drift_mm,
        pan = r.mean_pan_travel_mm,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straightness_of_a_tilted_line_is_zero() {
        let pts: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, 0.5 + 0.01 * i as f64)).collect();
        assert!(straightness_m(&pts) < 1e-12);
    }

    #[test]
    fn straightness_sees_one_outlier() {
        let mut pts: Vec<(f64, f64)> = (0..11).map(|i| (i as f64, 0.0)).collect();
        pts[5].1 = 1e-3;
        let s = straightness_m(&pts);
        assert!(s > 0.8e-3 && s <= 1e-3, "{s}");
    }
}

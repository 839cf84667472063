//! The human-readable summary of a face run, printed at the end of `facetwin run`.

use super::run::FaceMetrics;
use std::fmt::Write as _;

/// A few lines: stability, travel, tracking, synchronisation and straightness per cycle.
pub fn summary(m: &FaceMetrics) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: {} supports, {} controller, {:.1} s simulated in {} steps, {}",
        m.scenario,
        m.supports,
        m.controller,
        m.sim_seconds,
        m.steps,
        if m.stable {
            "stable"
        } else {
            "NOT finished / unstable"
        }
    );
    let _ = writeln!(
        s,
        "mean base travel per pull: {:.2} mm",
        m.mean_base_travel_mm
    );
    for c in &m.cycles {
        let worst = c
            .pulls
            .iter()
            .fold(0.0f64, |a, p| a.max(p.max_abs_error_mm));
        let mean_rms =
            c.pulls.iter().map(|p| p.rms_error_mm).sum::<f64>() / c.pulls.len().max(1) as f64;
        let _ = writeln!(
            s,
            "cycle {} (ended {:.1} s): pull tracking max {:.2} mm, mean rms {:.2} mm; sync max {:.2} mm, mean {:.2} mm",
            c.cycle, c.end_s, worst, mean_rms, c.sync_max_abs_mm, c.sync_mean_abs_mm
        );
        let _ = writeln!(
            s,
            "  straightness [mm]    head–tail max / rms    least-squares max / rms\n  conveyor             {:>8.2} / {:<8.2}      {:>8.2} / {:<8.2}\n  supports             {:>8.2} / {:<8.2}      {:>8.2} / {:<8.2}",
            c.conveyor.head_tail_max_mm,
            c.conveyor.head_tail_rms_mm,
            c.conveyor.lsq_max_mm,
            c.conveyor.lsq_rms_mm,
            c.supports.head_tail_max_mm,
            c.supports.head_tail_rms_mm,
            c.supports.lsq_max_mm,
            c.supports.lsq_rms_mm
        );
    }
    for e in &m.events {
        let _ = writeln!(s, "event: {e}");
    }
    s
}

//! The human-readable summary of a face run, printed at the end of `facetwin run`.

use super::run::{CycleMetrics, FaceMetrics, MoveMetrics, TrackingMetrics};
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
        let pull = PhaseFigures::of(&c.pulls);
        let push = PhaseFigures::of(&c.pushes);
        let corr = PhaseFigures::of(&c.corrections);
        let _ = writeln!(
            s,
            "cycle {} (ended {:.1} s): pull tracking max {:.2} mm, mean rms {:.2} mm; sync max {:.2} mm, mean {:.2} mm",
            c.cycle, c.end_s, pull.max_mm, pull.mean_rms_mm, c.sync_max_abs_mm, c.sync_mean_abs_mm
        );
        let _ = writeln!(
            s,
            "  control [mm]         tracking max / mean rms    sync max / mean\n  pull ({:>3} rams)      {:>8.2} / {:<8.2}         {:>6.2} / {:<6.2}\n  push ({:>3} rams)      {:>8.2} / {:<8.2}         {:>6.2} / {:<6.2}\n  corrections ({:>3})    {:>8.2} / {:<8.2}",
            pull.moves,
            pull.max_mm,
            pull.mean_rms_mm,
            c.sync_max_abs_mm,
            c.sync_mean_abs_mm,
            push.moves,
            push.max_mm,
            push.mean_rms_mm,
            c.push_sync_max_abs_mm,
            c.push_sync_mean_abs_mm,
            corr.moves,
            corr.max_mm,
            corr.mean_rms_mm,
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
        let v = &c.conveyor_vertical;
        if v.head_tail_max_mm > 0.0 {
            let _ = writeln!(
                s,
                "  conveyor, vertical   {:>8.2} / {:<8.2}      {:>8.2} / {:<8.2}",
                v.head_tail_max_mm, v.head_tail_rms_mm, v.lsq_max_mm, v.lsq_rms_mm
            );
        }
    }
    if let Some(floor) = &m.soft_floor {
        let most = |f: fn(&crate::face::soft_floor::SinkageRecord) -> f64| {
            floor.iter().map(f).fold(0.0, f64::max)
        };
        let _ = writeln!(
            s,
            "soft floor: deepest sinkage {:.2} mm at a base's centroid, highest pressure {:.2} MPa under a base",
            most(|r| r.peak_sinkage_mm),
            most(|r| r.peak_pressure_mpa)
        );
    }
    for e in &m.events {
        let _ = writeln!(s, "event: {e}");
    }
    s
}

/// One phase's tracking over the rams that made it: the worst max |e| and the mean of the
/// rams' RMS e [mm].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PhaseFigures {
    /// Rams that made the move.
    pub moves: usize,
    /// Largest max |e| [mm].
    pub max_mm: f64,
    /// Mean of the rams' RMS e [mm].
    pub mean_rms_mm: f64,
}

/// One ram's tracking in a move, as the report reads it.
pub trait Tracked {
    /// (max |e|, RMS e) [mm].
    fn max_and_rms_mm(&self) -> (f64, f64);
}

impl Tracked for MoveMetrics {
    fn max_and_rms_mm(&self) -> (f64, f64) {
        (self.max_abs_error_mm, self.rms_error_mm)
    }
}

impl Tracked for TrackingMetrics {
    fn max_and_rms_mm(&self) -> (f64, f64) {
        (self.max_abs_error_mm, self.rms_error_mm)
    }
}

impl PhaseFigures {
    /// From each ram's tracking in the phase.
    pub fn of<'a, T: Tracked + 'a>(rams: impl IntoIterator<Item = &'a T>) -> Self {
        let (mut moves, mut max_mm, mut sum_rms) = (0, 0.0f64, 0.0);
        for (max, rms) in rams.into_iter().map(Tracked::max_and_rms_mm) {
            moves += 1;
            max_mm = max_mm.max(max);
            sum_rms += rms;
        }
        Self {
            moves,
            max_mm,
            mean_rms_mm: if moves > 0 {
                sum_rms / moves as f64
            } else {
                0.0
            },
        }
    }
}

/// A face run's control figures over all its cycles (what `facetwin compare` sets side by
/// side): the worst and the mean tracking of each phase, its synchronisation, and the last
/// cycle's straightness [mm].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlFigures {
    /// Main pulls.
    pub pull: PhaseFigures,
    /// Largest / mean |e_i − e_j| of supports pulled together [mm].
    pub pull_sync_mm: (f64, f64),
    /// Main pushes.
    pub push: PhaseFigures,
    /// Largest / mean |e_i − e_j| of pans pushed together [mm].
    pub push_sync_mm: (f64, f64),
    /// Correction moves.
    pub corrections: PhaseFigures,
    /// Conveyor's least-squares straightness, max [mm], after the last cycle.
    pub conveyor_lsq_max_mm: f64,
    /// Supports' least-squares straightness, max [mm], after the last cycle.
    pub supports_lsq_max_mm: f64,
}

impl ControlFigures {
    /// The figures of `m`.
    pub fn of(m: &FaceMetrics) -> Self {
        let cycles = m.cycles.len().max(1) as f64;
        let sync = |f: fn(&CycleMetrics) -> (f64, f64)| {
            let (mut max, mut sum) = (0.0f64, 0.0);
            for c in &m.cycles {
                let (a, b) = f(c);
                max = max.max(a);
                sum += b;
            }
            (max, sum / cycles)
        };
        let last = m.cycles.last();
        Self {
            pull: PhaseFigures::of(m.cycles.iter().flat_map(|c| &c.pulls)),
            pull_sync_mm: sync(|c| (c.sync_max_abs_mm, c.sync_mean_abs_mm)),
            push: PhaseFigures::of(m.cycles.iter().flat_map(|c| &c.pushes)),
            push_sync_mm: sync(|c| (c.push_sync_max_abs_mm, c.push_sync_mean_abs_mm)),
            corrections: PhaseFigures::of(m.cycles.iter().flat_map(|c| &c.corrections)),
            conveyor_lsq_max_mm: last.map_or(0.0, |c| c.conveyor.lsq_max_mm),
            supports_lsq_max_mm: last.map_or(0.0, |c| c.supports.lsq_max_mm),
        }
    }
}

/// The rows of `facetwin compare`'s table.
const ROWS: [&str; 10] = [
    "pull tracking max",
    "pull mean RMS",
    "pull sync max",
    "pull sync mean",
    "push tracking max",
    "push mean RMS",
    "push sync max",
    "correction tracking max",
    "conveyor LSQ max",
    "supports LSQ max",
];

/// One run's figures in the order of [`ROWS`] [mm].
fn column(m: &FaceMetrics) -> [f64; 10] {
    let f = ControlFigures::of(m);
    [
        f.pull.max_mm,
        f.pull.mean_rms_mm,
        f.pull_sync_mm.0,
        f.pull_sync_mm.1,
        f.push.max_mm,
        f.push.mean_rms_mm,
        f.push_sync_mm.0,
        f.corrections.max_mm,
        f.conveyor_lsq_max_mm,
        f.supports_lsq_max_mm,
    ]
}

/// The table of `facetwin compare`: PI against ROC on the same face and seed, and how many
/// times smaller the ROC's figure is (PI / ROC); with the ideal reference, its figures and how
/// many times the ROC's exceeds them (ROC / ideal).
pub fn comparison(pi: &FaceMetrics, roc: &FaceMetrics, ideal: Option<&FaceMetrics>) -> String {
    let (p, r, best) = (column(pi), column(roc), ideal.map(column));
    let ratio = |a: f64, b: f64| {
        if b > 0.0 {
            format!("{:.1}×", a / b)
        } else {
            "—".into()
        }
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} ({} supports, seed as in the scenario): PI against ROC",
        roc.scenario, roc.supports
    );
    match best {
        Some(_) => {
            let _ = writeln!(
                s,
                "| figure [mm] | PI | ROC | PI / ROC | ideal | ROC / ideal |"
            );
            let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|");
        }
        None => {
            let _ = writeln!(s, "| figure [mm] | PI | ROC | PI / ROC |");
            let _ = writeln!(s, "|---|---:|---:|---:|");
        }
    }
    for (k, name) in ROWS.iter().enumerate() {
        let (a, b) = (p[k], r[k]);
        let _ = write!(s, "| {name} | {a:.2} | {b:.2} | {} |", ratio(a, b));
        if let Some(i) = &best {
            let _ = write!(s, " {:.2} | {} |", i[k], ratio(b, i[k]));
        }
        let _ = writeln!(s);
    }
    for (m, label) in [(Some(pi), "PI"), (Some(roc), "ROC"), (ideal, "ideal")] {
        let Some(m) = m else { continue };
        if !m.stable {
            let _ = writeln!(s, "{label}: NOT finished / unstable");
        }
    }
    s
}

//! The figures of one study case: the final cycle's straightness of the conveyor and of the
//! supports, the worst pull and sync errors over all cycles, the mean pull RMS error and the
//! mean base travel, all in mm. Each is a column of the results database named as its field
//! ([`CaseMetrics::COLUMNS`]), so the struct and the SQL columns are defined in one place.

use crate::face::run::CycleMetrics;
use crate::face::FaceMetrics;

/// One figure as a database column: its name (the field's) and how to read and set it.
#[derive(Clone, Copy)]
pub struct Column {
    /// Column name, the same as the field's.
    pub name: &'static str,
    /// The field's value.
    pub get: fn(&CaseMetrics) -> Option<f64>,
    /// Sets the field.
    pub set: fn(&mut CaseMetrics, Option<f64>),
}

/// The names of `columns`, comma-separated (an SQL column list).
pub fn column_names(columns: &[Column]) -> String {
    columns
        .iter()
        .map(|c| c.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The [`Column`] of a field of [`CaseMetrics`], named as the field.
macro_rules! column {
    ($field:ident) => {
        Column {
            name: stringify!($field),
            get: |m| m.$field,
            set: |m, v| m.$field = v,
        }
    };
}

/// The figures of a case (or of one of its cycles) [mm]; `None` before any cycle finished.
/// "ht": from the line through the head and tail ends; "lsq": from the least-squares line.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CaseMetrics {
    /// Conveyor: largest deviation from the head-tail line.
    pub conveyor_ht_max_mm: Option<f64>,
    /// Conveyor: RMS deviation from the head-tail line.
    pub conveyor_ht_rms_mm: Option<f64>,
    /// Conveyor: largest deviation from the least-squares line.
    pub conveyor_lsq_max_mm: Option<f64>,
    /// Conveyor: RMS deviation from the least-squares line.
    pub conveyor_lsq_rms_mm: Option<f64>,
    /// Supports: largest deviation from the head-tail line.
    pub supports_ht_max_mm: Option<f64>,
    /// Supports: RMS deviation from the head-tail line.
    pub supports_ht_rms_mm: Option<f64>,
    /// Supports: largest deviation from the least-squares line.
    pub supports_lsq_max_mm: Option<f64>,
    /// Supports: RMS deviation from the least-squares line.
    pub supports_lsq_rms_mm: Option<f64>,
    /// The largest tracking error of any pull.
    pub pull_max_error_mm: Option<f64>,
    /// The mean of the pulls' RMS tracking errors.
    pub pull_rms_error_mm: Option<f64>,
    /// The largest synchronisation error.
    pub sync_max_mm: Option<f64>,
    /// The mean synchronisation error.
    pub sync_mean_mm: Option<f64>,
    /// The mean travel of a support's base per cycle (case only: `None` for a cycle).
    pub mean_base_travel_mm: Option<f64>,
}

impl CaseMetrics {
    /// Every figure, in the column order of the `cases` table.
    pub const COLUMNS: [Column; 13] = [
        column!(conveyor_ht_max_mm),
        column!(conveyor_ht_rms_mm),
        column!(conveyor_lsq_max_mm),
        column!(conveyor_lsq_rms_mm),
        column!(supports_ht_max_mm),
        column!(supports_ht_rms_mm),
        column!(supports_lsq_max_mm),
        column!(supports_lsq_rms_mm),
        column!(pull_max_error_mm),
        column!(pull_rms_error_mm),
        column!(sync_max_mm),
        column!(sync_mean_mm),
        column!(mean_base_travel_mm),
    ];

    /// The per-cycle figures, in the column order of the `cycles` table: every one but the
    /// mean base travel (the last column).
    pub const CYCLE_COLUMNS: &'static [Column] = Self::COLUMNS.split_last().expect("not empty").1;

    /// The figures of one cycle (every one but the mean base travel).
    pub fn of_cycle(c: &CycleMetrics) -> Self {
        let pulls = c.pulls.len().max(1) as f64;
        Self {
            conveyor_ht_max_mm: Some(c.conveyor.head_tail_max_mm),
            conveyor_ht_rms_mm: Some(c.conveyor.head_tail_rms_mm),
            conveyor_lsq_max_mm: Some(c.conveyor.lsq_max_mm),
            conveyor_lsq_rms_mm: Some(c.conveyor.lsq_rms_mm),
            supports_ht_max_mm: Some(c.supports.head_tail_max_mm),
            supports_ht_rms_mm: Some(c.supports.head_tail_rms_mm),
            supports_lsq_max_mm: Some(c.supports.lsq_max_mm),
            supports_lsq_rms_mm: Some(c.supports.lsq_rms_mm),
            pull_max_error_mm: Some(
                c.pulls
                    .iter()
                    .map(|p| p.max_abs_error_mm)
                    .fold(0.0, f64::max),
            ),
            pull_rms_error_mm: Some(c.pulls.iter().map(|p| p.rms_error_mm).sum::<f64>() / pulls),
            sync_max_mm: Some(c.sync_max_abs_mm),
            sync_mean_mm: Some(c.sync_mean_abs_mm),
            mean_base_travel_mm: None,
        }
    }

    /// The figures of a case: the final cycle's straightness, the pull and sync errors over
    /// all cycles and the mean base travel (all `None` before any cycle finished).
    pub fn of_face(m: &FaceMetrics) -> Self {
        let Some(last) = m.cycles.last() else {
            return Self::default();
        };
        let pulls: Vec<_> = m.cycles.iter().flat_map(|c| c.pulls.iter()).collect();
        let cycles = m.cycles.len() as f64;
        Self {
            pull_max_error_mm: Some(pulls.iter().map(|p| p.max_abs_error_mm).fold(0.0, f64::max)),
            pull_rms_error_mm: Some(
                pulls.iter().map(|p| p.rms_error_mm).sum::<f64>() / pulls.len().max(1) as f64,
            ),
            sync_max_mm: Some(
                m.cycles
                    .iter()
                    .map(|c| c.sync_max_abs_mm)
                    .fold(0.0, f64::max),
            ),
            sync_mean_mm: Some(m.cycles.iter().map(|c| c.sync_mean_abs_mm).sum::<f64>() / cycles),
            mean_base_travel_mm: Some(m.mean_base_travel_mm),
            ..Self::of_cycle(last)
        }
    }

    /// The column named `name`, if there is one.
    pub fn column(name: &str) -> Option<&'static Column> {
        Self::COLUMNS.iter().find(|c| c.name == name)
    }

    /// A figure by its column name (`None` also for an unknown name).
    pub fn get(&self, name: &str) -> Option<f64> {
        Self::column(name).and_then(|c| (c.get)(self))
    }

    /// The figures of `columns`, in their order.
    pub fn values<'a>(&'a self, columns: &'a [Column]) -> impl Iterator<Item = Option<f64>> + 'a {
        columns.iter().map(move |c| (c.get)(self))
    }
}

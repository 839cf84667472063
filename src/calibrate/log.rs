//! A logged run as `calibrate` reads it: `timeseries.csv` as `facetwin rig` and `facetwin run`
//! write it (`time_s`, then per cylinder i `c{i}_measured_m`, `c{i}_command_v` and, where
//! fitted, `c{i}_cap_pressure_pa` and `c{i}_rod_pressure_pa`); the sample period is the
//! median step of `time_s`, and `loop_timing.csv` beside it, where present, gives the count of
//! missed deadlines (cycles whose command came late, which the model cannot know). The command of sample k is taken to act over [t_k, t_k+1), as the
//! loop writes it (a zero-order hold), and the measurement of sample k to be taken at t_k.

use super::CalibrateError;
use std::path::{Path, PathBuf};

/// One cylinder's logged channels.
#[derive(Debug, Clone, Default)]
pub struct CylinderLog {
    /// Measured position [m].
    pub measured_m: Vec<f64>,
    /// Valve command [V].
    pub command_v: Vec<f64>,
    /// Cap-side and rod-side pressures [Pa], where logged (all finite).
    pub pressures_pa: Option<(Vec<f64>, Vec<f64>)>,
}

/// A logged run.
#[derive(Debug, Clone)]
pub struct RunLog {
    /// The file read.
    pub path: PathBuf,
    /// Sample times [s].
    pub time_s: Vec<f64>,
    /// Sample period T [s].
    pub period_s: f64,
    /// One per cylinder.
    pub cylinders: Vec<CylinderLog>,
    /// Missed deadlines in `loop_timing.csv`, where it is there.
    pub missed_deadlines: Option<usize>,
}

impl RunLog {
    /// Read `path` (a `timeseries.csv`).
    pub fn load(path: &Path) -> Result<Self, CalibrateError> {
        let fail = |message: String| CalibrateError::Log {
            path: path.to_path_buf(),
            message,
        };
        let mut reader = csv::Reader::from_path(path).map_err(|e| fail(e.to_string()))?;
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| fail(e.to_string()))?
            .iter()
            .map(str::to_string)
            .collect();
        let col = |name: &str| header.iter().position(|h| h == name);
        let time_col = col("time_s").ok_or_else(|| fail("no column time_s".into()))?;
        let mut cyl_cols = Vec::new();
        for i in 1.. {
            let (Some(y), Some(u)) = (
                col(&format!("c{i}_measured_m")),
                col(&format!("c{i}_command_v")),
            ) else {
                break;
            };
            let p =
                col(&format!("c{i}_cap_pressure_pa")).zip(col(&format!("c{i}_rod_pressure_pa")));
            cyl_cols.push((y, u, p));
        }
        if cyl_cols.is_empty() {
            return Err(fail("no columns c1_measured_m and c1_command_v".into()));
        }
        let mut time_s = Vec::new();
        let mut raw: Vec<[Vec<f64>; 4]> = vec![Default::default(); cyl_cols.len()];
        for (row, record) in reader.records().enumerate() {
            let record = record.map_err(|e| fail(e.to_string()))?;
            let line = row + 2;
            let value = |c: usize| -> Result<f64, CalibrateError> {
                let text = record.get(c).unwrap_or("");
                text.trim().parse::<f64>().map_err(|_| {
                    fail(format!(
                        "line {line}, column {}: not a number: {text:?}",
                        header[c]
                    ))
                })
            };
            time_s.push(value(time_col)?);
            for (r, &(y, u, p)) in raw.iter_mut().zip(&cyl_cols) {
                r[0].push(value(y)?);
                r[1].push(value(u)?);
                if let Some((p1, p2)) = p {
                    r[2].push(value(p1)?);
                    r[3].push(value(p2)?);
                }
            }
        }
        if time_s.len() < 50 {
            return Err(fail(format!(
                "{} samples: too short to identify from",
                time_s.len()
            )));
        }
        for (i, r) in raw.iter().enumerate() {
            if r[0].iter().chain(&r[1]).any(|v| !v.is_finite()) {
                return Err(fail(format!(
                    "cylinder {}: position or command not finite",
                    i + 1
                )));
            }
        }
        let period_s = median_step_s(&time_s);
        let missed_deadlines = missed_deadlines(path);
        if !(period_s.is_finite() && period_s > 0.0) {
            return Err(fail("time_s does not increase".into()));
        }
        let cylinders = raw
            .into_iter()
            .map(|[measured_m, command_v, p1, p2]| {
                let fitted = !p1.is_empty() && p1.iter().chain(&p2).all(|v| v.is_finite());
                CylinderLog {
                    measured_m,
                    command_v,
                    pressures_pa: fitted.then_some((p1, p2)),
                }
            })
            .collect();
        Ok(Self {
            path: path.to_path_buf(),
            time_s,
            period_s,
            cylinders,
            missed_deadlines,
        })
    }

    /// Samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Whether the log has no samples.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// Whether every cylinder's pressures are logged.
    pub fn has_pressures(&self) -> bool {
        self.cylinders.iter().all(|c| c.pressures_pa.is_some())
    }

    /// Drop the pressures (a rig without pressure sensors, or `--map` without them).
    pub fn without_pressures(mut self) -> Self {
        for c in &mut self.cylinders {
            c.pressures_pa = None;
        }
        self
    }
}

fn median_step_s(t: &[f64]) -> f64 {
    let mut d: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    d.sort_by(f64::total_cmp);
    d.get(d.len() / 2).copied().unwrap_or(f64::NAN)
}

/// The cycles `loop_timing.csv` beside `timeseries` marks as having missed their deadline,
/// where the file is there.
fn missed_deadlines(timeseries: &Path) -> Option<usize> {
    let path = timeseries.parent()?.join("loop_timing.csv");
    let mut reader = csv::Reader::from_path(path).ok()?;
    let c = reader
        .headers()
        .ok()?
        .iter()
        .position(|h| h == "missed_deadline")?;
    Some(
        reader
            .records()
            .filter_map(|r| r.ok())
            .filter(|r| matches!(r.get(c).map(str::trim), Some("1" | "true")))
            .count(),
    )
}

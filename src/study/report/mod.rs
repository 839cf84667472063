//! The study report: `report.md` and `report.html` with plots (PNG and SVG) of the response
//! (by default the conveyor's final max deviation from its least-squares line, mm) against each
//! varied parameter, its distribution per controller, the face lines of the best and the worst
//! case, and a ranking of the parameters by influence.
//!
//! **Influence** of an axis: the cases are grouped by its value (a numeric axis with more than
//! six distinct values is cut into five equal-count bins) and the share of the response's
//! variance explained by the group means is computed, η² = Σ_g n_g (ȳ_g − ȳ)² / Σ_i (y_i − ȳ)²
//! (0: no effect; 1: the axis alone explains every difference), beside the range of the group
//! means (max ȳ_g − min ȳ_g, mm). Failed cases are listed, not plotted.
mod markdown;
mod plots;

use super::case_metrics::{column_names, CaseMetrics};
use super::db::{CaseRow, ResultsDb};
use super::StudyError;
use crate::output::OutputError;
use std::path::{Path, PathBuf};

/// One axis's influence on the response.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Influence {
    /// Axis key.
    pub key: String,
    /// Share of variance explained by the axis's groups.
    pub eta_squared: f64,
    /// Range of the group means [response unit].
    pub effect_range: f64,
    /// (group label, n, mean).
    pub groups: Vec<(String, usize, f64)>,
}

/// What the report found.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ReportSummary {
    /// Study name.
    pub study: String,
    /// Response column.
    pub response: String,
    /// Cases stored / in the study.
    pub cases: usize,
    /// Cases in the study definition.
    pub total_cases: usize,
    /// Cases that failed.
    pub failed: usize,
    /// Axes, most influential first.
    pub ranking: Vec<Influence>,
    /// Best case (lowest response): id and value.
    pub best: Option<(u64, f64)>,
    /// Worst case.
    pub worst: Option<(u64, f64)>,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Group `rows` by their value of `key` (numeric axes with many values binned).
fn groups<'a>(rows: &[&'a CaseRow], key: &str) -> Vec<(String, Vec<&'a CaseRow>)> {
    let numeric: Option<Vec<f64>> = rows
        .iter()
        .map(|r| r.param(key).and_then(|p| p.number))
        .collect();
    let mut distinct: Vec<String> = rows
        .iter()
        .map(|r| r.param(key).map(|p| p.value.clone()).unwrap_or_default())
        .collect();
    distinct.sort();
    distinct.dedup();
    if let (Some(values), true) = (numeric, distinct.len() > 6) {
        let mut order: Vec<usize> = (0..rows.len()).collect();
        order.sort_by(|a, b| values[*a].total_cmp(&values[*b]));
        let bins = 5;
        let mut out: Vec<(String, Vec<&CaseRow>)> = Vec::new();
        for b in 0..bins {
            let lo = b * order.len() / bins;
            let hi = (b + 1) * order.len() / bins;
            if hi <= lo {
                continue;
            }
            let members: Vec<&CaseRow> = order[lo..hi].iter().map(|k| rows[*k]).collect();
            let label = format!("{:.4}–{:.4}", values[order[lo]], values[order[hi - 1]]);
            out.push((label, members));
        }
        return out;
    }
    let mut out: Vec<(String, Vec<&CaseRow>)> = Vec::new();
    for r in rows {
        let v = r.param(key).map(|p| p.value.clone()).unwrap_or_default();
        match out.iter_mut().find(|(l, _)| *l == v) {
            Some((_, m)) => m.push(r),
            None => out.push((v, vec![r])),
        }
    }
    // numbers in numeric order, text as first met
    if out
        .iter()
        .all(|(_, m)| m[0].param(key).and_then(|p| p.number).is_some())
    {
        out.sort_by(|a, b| {
            let x = a.1[0].param(key).and_then(|p| p.number).unwrap_or(0.0);
            let y = b.1[0].param(key).and_then(|p| p.number).unwrap_or(0.0);
            x.total_cmp(&y)
        });
    }
    out
}

/// η² and the group-mean range of `key` for `response`.
pub fn influence(rows: &[&CaseRow], key: &str, response: &str) -> Influence {
    let y = |r: &CaseRow| r.metrics.get(response).unwrap_or(0.0);
    let n = rows.len().max(1) as f64;
    let mean = rows.iter().map(|r| y(r)).sum::<f64>() / n;
    let total: f64 = rows.iter().map(|r| (y(r) - mean).powi(2)).sum();
    let gs: Vec<(String, usize, f64)> = groups(rows, key)
        .into_iter()
        .map(|(l, m)| {
            let gm = m.iter().map(|r| y(r)).sum::<f64>() / m.len() as f64;
            (l, m.len(), gm)
        })
        .collect();
    let between: f64 = gs
        .iter()
        .map(|(_, k, gm)| *k as f64 * (gm - mean).powi(2))
        .sum();
    let (lo, hi) = gs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), g| {
            (a.min(g.2), b.max(g.2))
        });
    Influence {
        key: key.to_string(),
        eta_squared: if total > 0.0 { between / total } else { 0.0 },
        effect_range: if gs.is_empty() { 0.0 } else { hi - lo },
        groups: gs,
    }
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let x = q * (sorted.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] * (1.0 - f) + sorted[j] * f
}

fn describe(r: &CaseRow) -> String {
    let mut s: Vec<String> = r
        .params
        .iter()
        .map(|p| format!("{} = {}", p.key, p.value))
        .collect();
    s.push(format!("seed = {}", r.seed));
    s.join(", ")
}

/// Write the report of the study in `db` into `out` (`report.md`, `report.html`, plots).
pub fn write_report(
    db: &ResultsDb,
    out: &Path,
    response: &str,
) -> Result<ReportSummary, StudyError> {
    if CaseMetrics::column(response).is_none() {
        return Err(StudyError::Invalid {
            path: out.to_path_buf(),
            key: "--response".into(),
            message: format!("must be one of {}", column_names(&CaseMetrics::COLUMNS)),
        });
    }
    std::fs::create_dir_all(out).map_err(OutputError::io(out))?;
    let axes = db.axes()?;
    let all = db.rows()?;
    let cases = Cases::gather(db, axes, &all, response)?;
    let mut files = Vec::new();
    let figures = plots::write_plots(db, out, &cases, &mut files)?;
    let md = markdown::markdown(&cases, &figures);
    let Cases {
        study,
        total_cases,
        all,
        ranking,
        failed,
        best,
        worst,
        ..
    } = cases;
    let md_path = out.join("report.md");
    std::fs::write(&md_path, &md).map_err(OutputError::io(&md_path))?;
    files.push(md_path);
    let html_path = out.join("report.html");
    std::fs::write(&html_path, markdown::markdown_to_html(&study, &md))
        .map_err(OutputError::io(&html_path))?;
    files.push(html_path);
    Ok(ReportSummary {
        study,
        response: response.into(),
        cases: all.len(),
        total_cases,
        failed: failed.len(),
        ranking,
        best: best.map(|r| (r.id, r.metrics.get(response).unwrap_or(f64::NAN))),
        worst: worst.map(|r| (r.id, r.metrics.get(response).unwrap_or(f64::NAN))),
        files,
    })
}

/// The stored cases as the report sees them.
struct Cases<'a> {
    /// Study name.
    study: String,
    /// Cases in the study definition.
    total_cases: usize,
    /// Response column.
    response: &'a str,
    /// Axis keys, in the study's order.
    axes: Vec<String>,
    /// Every stored case.
    all: &'a [CaseRow],
    /// The finished cases with a response.
    ok: Vec<&'a CaseRow>,
    /// The failed cases.
    failed: Vec<&'a CaseRow>,
    /// The controllers of the finished cases, sorted.
    controllers: Vec<String>,
    /// Axes, most influential first.
    ranking: Vec<Influence>,
    /// The finished case with the lowest response.
    best: Option<&'a CaseRow>,
    /// The finished case with the highest response.
    worst: Option<&'a CaseRow>,
}

impl<'a> Cases<'a> {
    /// The cases of `all` sorted into finished and failed, their controllers, the ranking of
    /// `axes` by influence on `response`, and the best and the worst case.
    fn gather(
        db: &ResultsDb,
        axes: Vec<String>,
        all: &'a [CaseRow],
        response: &'a str,
    ) -> Result<Self, StudyError> {
        let study = db.meta("study_name")?.unwrap_or_default();
        let total_cases: usize = db
            .meta("total_cases")?
            .and_then(|t| t.parse().ok())
            .unwrap_or(all.len());
        let ok: Vec<&CaseRow> = all
            .iter()
            .filter(|r| r.stable && r.metrics.get(response).is_some())
            .collect();
        let failed: Vec<&CaseRow> = all.iter().filter(|r| !r.stable).collect();
        let mut controllers: Vec<String> = ok.iter().filter_map(|r| r.controller.clone()).collect();
        controllers.sort();
        controllers.dedup();
        let mut ranking: Vec<Influence> =
            axes.iter().map(|a| influence(&ok, a, response)).collect();
        ranking.sort_by(|a, b| b.eta_squared.total_cmp(&a.eta_squared));
        let best = ok
            .iter()
            .min_by(|a, b| {
                a.metrics
                    .get(response)
                    .unwrap_or(0.0)
                    .total_cmp(&b.metrics.get(response).unwrap_or(0.0))
            })
            .copied();
        let worst = ok
            .iter()
            .max_by(|a, b| {
                a.metrics
                    .get(response)
                    .unwrap_or(0.0)
                    .total_cmp(&b.metrics.get(response).unwrap_or(0.0))
            })
            .copied();
        Ok(Self {
            study,
            total_cases,
            response,
            axes,
            all,
            ok,
            failed,
            controllers,
            ranking,
            best,
            worst,
        })
    }
}

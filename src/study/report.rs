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

use super::case_metrics::{column_names, CaseMetrics};
use super::db::{CaseRow, ResultsDb};
use super::StudyError;
use crate::output::OutputError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::fmt::Write as _;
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

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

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

/// Something drawn into both a PNG and an SVG.
trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static;
}

fn save(
    fig: &impl Figure,
    dir: &Path,
    stem: &str,
    files: &mut Vec<PathBuf>,
) -> Result<(), StudyError> {
    let size = (900, 560);
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    let err = |path: &Path| {
        let path = path.to_path_buf();
        move |message: String| OutputError::Plot { path, message }
    };
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        fig.draw(&root).map_err(err(&png))?;
        root.present().map_err(|e| err(&png)(e.to_string()))?;
    }
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        fig.draw(&root).map_err(err(&svg))?;
        root.present().map_err(|e| err(&svg)(e.to_string()))?;
    }
    files.push(png);
    files.push(svg);
    Ok(())
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-6 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// Response against one parameter, coloured by controller.
struct Scatter<'a> {
    key: &'a str,
    response: &'a str,
    rows: &'a [&'a CaseRow],
    controllers: &'a [String],
}

impl Figure for Scatter<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let gs = groups(self.rows, self.key);
        // A few distinct values (a grid axis) are drawn as categories, evenly spaced and
        // labelled exactly; many (a sampled axis) on a numeric axis.
        let mut distinct: Vec<&str> = self
            .rows
            .iter()
            .filter_map(|r| r.param(self.key).map(|p| p.value.as_str()))
            .collect();
        distinct.sort_unstable();
        distinct.dedup();
        let numeric = distinct.len() > 6
            && self
                .rows
                .iter()
                .all(|r| r.param(self.key).and_then(|p| p.number).is_some());
        let labels: Vec<String> = if gs.len() == distinct.len() {
            gs.iter().map(|g| g.0.clone()).collect()
        } else {
            distinct.iter().map(|d| d.to_string()).collect()
        };
        let x_of = |r: &CaseRow| -> f64 {
            if numeric {
                r.param(self.key).and_then(|p| p.number).unwrap_or(0.0)
            } else {
                let v = r
                    .param(self.key)
                    .map(|p| p.value.clone())
                    .unwrap_or_default();
                labels.iter().position(|l| *l == v).unwrap_or(0) as f64
            }
        };
        let (x0, x1) = if numeric {
            bounds(self.rows.iter().map(|r| x_of(r)))
        } else {
            (-0.5, labels.len() as f64 - 0.5)
        };
        let (y0, y1) = bounds(
            self.rows
                .iter()
                .filter_map(|r| r.metrics.get(self.response)),
        );
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("{} against {}", self.response, self.key),
                ("sans-serif", 20),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0.min(0.0)..y1)
            .map_err(|e| e.to_string())?;
        let fmt = |x: &f64| {
            if numeric {
                format!("{x:.4}")
            } else {
                let k = x.round();
                if (x - k).abs() < 1e-6 && k >= 0.0 {
                    labels.get(k as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            }
        };
        chart
            .configure_mesh()
            .x_desc(self.key)
            .y_desc(format!("{} [mm]", self.response))
            .x_label_formatter(&fmt)
            .x_labels(if numeric { 8 } else { labels.len() * 2 + 1 })
            .draw()
            .map_err(|e| e.to_string())?;
        for (k, c) in self.controllers.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let pts: Vec<(f64, f64)> = self
                .rows
                .iter()
                .filter(|r| r.controller.as_deref() == Some(c.as_str()))
                .filter_map(|r| {
                    // spread the controllers sideways a little on a categorical axis
                    let dx = if numeric {
                        0.0
                    } else {
                        0.12 * (k as f64 - 0.5 * (self.controllers.len() as f64 - 1.0))
                    };
                    r.metrics.get(self.response).map(|y| (x_of(r) + dx, y))
                })
                .collect();
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 4, colour.filled())))
                .map_err(|e| e.to_string())?
                .label(c.to_uppercase())
                .legend(move |(x, y)| Circle::new((x, y), 4, colour.filled()));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperMiddle)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        Ok(())
    }
}

/// Box plots of the response per controller.
struct ByController<'a> {
    response: &'a str,
    rows: &'a [&'a CaseRow],
    controllers: &'a [String],
}

impl Figure for ByController<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (y0, y1) = bounds(
            self.rows
                .iter()
                .filter_map(|r| r.metrics.get(self.response)),
        );
        let n = self.controllers.len();
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!(
                    "{} per controller (box: quartiles, whiskers: min–max)",
                    self.response
                ),
                ("sans-serif", 20),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.5..n as f64 - 0.5, y0.min(0.0)..y1)
            .map_err(|e| e.to_string())?;
        let labels = self.controllers.to_vec();
        let fmt = |x: &f64| {
            let k = x.round();
            if (x - k).abs() < 1e-6 && k >= 0.0 {
                labels
                    .get(k as usize)
                    .map(|s| s.to_uppercase())
                    .unwrap_or_default()
            } else {
                String::new()
            }
        };
        chart
            .configure_mesh()
            .x_desc("controller")
            .y_desc(format!("{} [mm]", self.response))
            .x_label_formatter(&fmt)
            .x_labels(2 * n + 1)
            .draw()
            .map_err(|e| e.to_string())?;
        for (k, c) in self.controllers.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let mut v: Vec<f64> = self
                .rows
                .iter()
                .filter(|r| r.controller.as_deref() == Some(c.as_str()))
                .filter_map(|r| r.metrics.get(self.response))
                .collect();
            v.sort_by(f64::total_cmp);
            if v.is_empty() {
                continue;
            }
            let x = k as f64;
            let (q1, q2, q3) = (quantile(&v, 0.25), quantile(&v, 0.5), quantile(&v, 0.75));
            let (lo, hi) = (v[0], v[v.len() - 1]);
            chart
                .draw_series([Rectangle::new(
                    [(x - 0.2, q1), (x + 0.2, q3)],
                    colour.mix(0.3).filled(),
                )])
                .map_err(|e| e.to_string())?;
            chart
                .draw_series([
                    PathElement::new(vec![(x - 0.2, q2), (x + 0.2, q2)], colour.stroke_width(3)),
                    PathElement::new(vec![(x, lo), (x, q1)], colour.stroke_width(1)),
                    PathElement::new(vec![(x, q3), (x, hi)], colour.stroke_width(1)),
                    PathElement::new(vec![(x - 0.1, lo), (x + 0.1, lo)], colour.stroke_width(1)),
                    PathElement::new(vec![(x - 0.1, hi), (x + 0.1, hi)], colour.stroke_width(1)),
                ])
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(v.iter().enumerate().map(|(j, y)| {
                    let dx = 0.3 * ((j as f64 * 0.618_034).fract() - 0.5);
                    Circle::new((x + dx, *y), 3, BLACK.mix(0.6).filled())
                }))
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

/// The final face lines (offsets from the least-squares lines) of the best and worst cases.
struct FaceLines {
    lines: Vec<FaceLine>,
}

/// Legend, (support, offset [mm]) points, colour.
type FaceLine = (String, Vec<(f64, f64)>, RGBColor);

impl Figure for FaceLines {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let n = self
            .lines
            .iter()
            .map(|l| l.1.len())
            .max()
            .unwrap_or(1)
            .max(2);
        let (y0, y1) = bounds(self.lines.iter().flat_map(|l| l.1.iter().map(|p| p.1)));
        let y1 = y1 + 0.45 * (y1 - y0); // room for the legend above the lines
        let mut chart = ChartBuilder::on(root)
            .caption(
                "Face line after the last cycle: offset from the least-squares line",
                ("sans-serif", 20),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..(n - 1) as f64, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("support")
            .y_desc("offset towards the coal [mm]")
            .draw()
            .map_err(|e| e.to_string())?;
        for (label, pts, colour) in &self.lines {
            let c = *colour;
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        Ok(())
    }
}

fn slug(key: &str) -> String {
    key.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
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
    let mut ranking: Vec<Influence> = axes.iter().map(|a| influence(&ok, a, response)).collect();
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
    let mut files = Vec::new();
    let mut figures: Vec<(String, String)> = Vec::new();
    if !ok.is_empty() {
        for a in &axes {
            let stem = format!("vs_{}", slug(a));
            save(
                &Scatter {
                    key: a,
                    response,
                    rows: &ok,
                    controllers: &controllers,
                },
                out,
                &stem,
                &mut files,
            )?;
            figures.push((format!("{response} against {a}"), stem));
        }
        save(
            &ByController {
                response,
                rows: &ok,
                controllers: &controllers,
            },
            out,
            "by_controller",
            &mut files,
        )?;
        figures.push((format!("{response} per controller"), "by_controller".into()));
        let mut lines = Vec::new();
        for (label, row, colours) in [
            ("best", best, (PALETTE[2], RGBColor(120, 200, 120))),
            ("worst", worst, (PALETTE[1], RGBColor(240, 140, 140))),
        ] {
            if let Some(r) = row {
                let off = db.offsets(r.id)?;
                let bases = off
                    .iter()
                    .enumerate()
                    .map(|(k, o)| (k as f64, o.0))
                    .collect();
                let pans = off
                    .iter()
                    .enumerate()
                    .map(|(k, o)| (k as f64, o.1))
                    .collect();
                lines.push((
                    format!("{label} (case {}): supports", r.id),
                    bases,
                    colours.0,
                ));
                lines.push((
                    format!("{label} (case {}): conveyor", r.id),
                    pans,
                    colours.1,
                ));
            }
        }
        save(&FaceLines { lines }, out, "face_lines", &mut files)?;
        figures.push((
            "face lines of the best and the worst case".into(),
            "face_lines".into(),
        ));
    }

    // Markdown
    let mut md = String::new();
    let _ = writeln!(md, "# Study `{study}`\n");
    let _ = writeln!(
        md,
        "{} of {total_cases} cases stored, {} failed. Response: `{response}` (mm, after the last cycle).\n",
        all.len(),
        failed.len()
    );
    let _ = writeln!(md, "## Per controller\n");
    let _ = writeln!(md, "| controller | cases | mean | median | p90 | max |");
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    for c in &controllers {
        let mut v: Vec<f64> = ok
            .iter()
            .filter(|r| r.controller.as_deref() == Some(c.as_str()))
            .filter_map(|r| r.metrics.get(response))
            .collect();
        v.sort_by(f64::total_cmp);
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        let _ = writeln!(
            md,
            "| {} | {} | {mean:.3} | {:.3} | {:.3} | {:.3} |",
            c.to_uppercase(),
            v.len(),
            quantile(&v, 0.5),
            quantile(&v, 0.9),
            v.last().copied().unwrap_or(f64::NAN)
        );
    }
    let _ = writeln!(md, "\n## Parameters ranked by influence\n");
    let _ = writeln!(md, "η²: share of the response's variance explained by the parameter's groups; range: max − min of the group means.\n");
    let _ = writeln!(
        md,
        "| rank | parameter | η² | range of group means (mm) | group means (n) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|");
    for (k, inf) in ranking.iter().enumerate() {
        let gs: Vec<String> = inf
            .groups
            .iter()
            .map(|(l, n, m)| format!("{l}: {m:.3} ({n})"))
            .collect();
        let _ = writeln!(
            md,
            "| {} | `{}` | {:.3} | {:.3} | {} |",
            k + 1,
            inf.key,
            inf.eta_squared,
            inf.effect_range,
            gs.join("; ")
        );
    }
    let _ = writeln!(md, "\n## Best and worst\n");
    for (label, row) in [("best", best), ("worst", worst)] {
        if let Some(r) = row {
            let _ = writeln!(
                md,
                "- **{label}**: case {} — {} → {response} {:.3} mm, supports line {:.3} mm, pull max error {:.2} mm",
                r.id,
                describe(r),
                r.metrics.get(response).unwrap_or(f64::NAN),
                r.metrics.get("supports_lsq_max_mm").unwrap_or(f64::NAN),
                r.metrics.get("pull_max_error_mm").unwrap_or(f64::NAN),
            );
        }
    }
    if !failed.is_empty() {
        let _ = writeln!(md, "\n## Failed cases\n");
        for r in &failed {
            let _ = writeln!(
                md,
                "- case {} ({}): {}",
                r.id,
                describe(r),
                r.error.as_deref().unwrap_or("unstable")
            );
        }
    }
    let _ = writeln!(md, "\n## Plots\n");
    for (title, stem) in &figures {
        let _ = writeln!(
            md,
            "### {title}\n\n![{title}]({stem}.png)\n\n([SVG]({stem}.svg))\n"
        );
    }
    let md_path = out.join("report.md");
    std::fs::write(&md_path, &md).map_err(OutputError::io(&md_path))?;
    files.push(md_path);
    let html_path = out.join("report.html");
    std::fs::write(&html_path, markdown_to_html(&study, &md))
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

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn inline(s: &str) -> String {
    // `code` and **bold**, on escaped text
    let mut out = String::new();
    let mut code = false;
    for (k, part) in escape(s).split('`').enumerate() {
        if k > 0 {
            out.push_str(if code { "</code>" } else { "<code>" });
            code = !code;
        }
        let mut bold = false;
        for (j, p) in part.split("**").enumerate() {
            if j > 0 {
                out.push_str(if bold { "</b>" } else { "<b>" });
                bold = !bold;
            }
            out.push_str(p);
        }
    }
    out
}

/// The report's Markdown as a self-contained HTML page (headings, lists, tables, images).
fn markdown_to_html(title: &str, md: &str) -> String {
    let mut h = format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>Study {}</title>\n<style>\
         body{{font-family:sans-serif;max-width:1000px;margin:2em auto;line-height:1.4}}\
         table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:3px 8px}}\
         img{{max-width:100%}}</style></head><body>\n",
        escape(title)
    );
    let mut in_table = false;
    let mut in_list = false;
    for line in md.lines() {
        let t = line.trim();
        if in_table && !t.starts_with('|') {
            h.push_str("</table>\n");
            in_table = false;
        }
        if in_list && !t.starts_with("- ") {
            h.push_str("</ul>\n");
            in_list = false;
        }
        if let Some(x) = t.strip_prefix("### ") {
            let _ = writeln!(h, "<h3>{}</h3>", inline(x));
        } else if let Some(x) = t.strip_prefix("## ") {
            let _ = writeln!(h, "<h2>{}</h2>", inline(x));
        } else if let Some(x) = t.strip_prefix("# ") {
            let _ = writeln!(h, "<h1>{}</h1>", inline(x));
        } else if t.starts_with('|') {
            if t.starts_with("|---") {
                continue;
            }
            let tag = if in_table { "td" } else { "th" };
            if !in_table {
                h.push_str("<table>\n");
                in_table = true;
            }
            let cells: Vec<String> = t
                .trim_matches('|')
                .split('|')
                .map(|c| format!("<{tag}>{}</{tag}>", inline(c.trim())))
                .collect();
            let _ = writeln!(h, "<tr>{}</tr>", cells.concat());
        } else if let Some(x) = t.strip_prefix("- ") {
            if !in_list {
                h.push_str("<ul>\n");
                in_list = true;
            }
            let _ = writeln!(h, "<li>{}</li>", inline(x));
        } else if let Some(rest) = t.strip_prefix("![") {
            if let Some((alt, src)) = rest.split_once("](") {
                let src = src.trim_end_matches(')');
                let _ = writeln!(
                    h,
                    "<p><img src=\"{}\" alt=\"{}\"></p>",
                    escape(src),
                    escape(alt)
                );
            }
        } else if t.starts_with("([SVG](") {
            let src = t.trim_start_matches("([SVG](").trim_end_matches("))");
            let _ = writeln!(h, "<p><a href=\"{}\">SVG</a></p>", escape(src));
        } else if !t.is_empty() {
            let _ = writeln!(h, "<p>{}</p>", inline(t));
        }
    }
    if in_table {
        h.push_str("</table>\n");
    }
    if in_list {
        h.push_str("</ul>\n");
    }
    h.push_str("</body></html>\n");
    h
}

//! The report's plots, each drawn into a PNG and an SVG: the response against each varied
//! parameter (coloured by controller), its distribution per controller, and the face lines of
//! the best and the worst case.

use super::{groups, quantile, Cases};
use crate::output::OutputError;
use crate::study::db::{CaseRow, ResultsDb};
use crate::study::StudyError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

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

/// The plots of `cases` into `out`: the response against each axis, per controller, and the
/// face lines of the best and the worst case; the files written go to `files`. Returns each
/// plot's title and file stem (none without a finished case).
pub(super) fn write_plots(
    db: &ResultsDb,
    out: &Path,
    cases: &Cases,
    files: &mut Vec<PathBuf>,
) -> Result<Vec<(String, String)>, StudyError> {
    let mut figures: Vec<(String, String)> = Vec::new();
    if cases.ok.is_empty() {
        return Ok(figures);
    }
    let (axes, response, ok, controllers) =
        (&cases.axes, cases.response, &cases.ok, &cases.controllers);
    let (best, worst) = (cases.best, cases.worst);
    for a in axes {
        let stem = format!("vs_{}", slug(a));
        save(
            &Scatter {
                key: a,
                response,
                rows: ok,
                controllers,
            },
            out,
            &stem,
            files,
        )?;
        figures.push((format!("{response} against {a}"), stem));
    }
    save(
        &ByController {
            response,
            rows: ok,
            controllers,
        },
        out,
        "by_controller",
        files,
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
    save(&FaceLines { lines }, out, "face_lines", files)?;
    figures.push((
        "face lines of the best and the worst case".into(),
        "face_lines".into(),
    ));
    Ok(figures)
}

//! PNG plots of a run in the manner of the paper's figures: tracking and synchronisation errors
//! (Fig. 2 / Fig. 7), differentiator estimates against truth (Figs. 3–4 / 8–9) and D̂ against D
//! (Fig. 5 / Fig. 10).

use crate::output::OutputError;
use crate::sim::Recording;
use plotters::prelude::*;
use std::path::Path;

/// One curve: label, y values (same length as the time axis), colour.
pub struct Series<'a> {
    /// Legend text.
    pub label: String,
    /// Values.
    pub values: &'a [f64],
    /// Colour.
    pub color: RGBColor,
}

/// One panel: title, y-axis label and its curves.
pub struct Panel<'a> {
    /// Caption.
    pub title: String,
    /// Y label with unit.
    pub y_label: String,
    /// Curves.
    pub series: Vec<Series<'a>>,
}

const COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
];

fn plot_err(path: &Path) -> impl Fn(String) -> OutputError + '_ {
    move |message| OutputError::Plot {
        path: path.to_path_buf(),
        message,
    }
}

/// Draw panels stacked vertically against a common time axis [s].
pub fn stacked(path: &Path, time_s: &[f64], panels: &[Panel]) -> Result<(), OutputError> {
    let err = plot_err(path);
    let height = 260 * panels.len() as u32;
    let root = BitMapBackend::new(path, (1000, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let areas = root.split_evenly((panels.len(), 1));
    let t_end = time_s.last().copied().unwrap_or(1.0);
    for (area, panel) in areas.iter().zip(panels) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for s in &panel.series {
            for v in s.values.iter().filter(|v| v.is_finite()) {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
        }
        if !lo.is_finite() {
            (lo, hi) = (-1.0, 1.0);
        }
        let pad = ((hi - lo) * 0.05).max(1e-9);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 18))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("time [s]")
            .y_desc(&panel.y_label)
            .draw()
            .map_err(|e| err(e.to_string()))?;
        for s in &panel.series {
            let color = s.color;
            let points = time_s
                .iter()
                .zip(s.values)
                .filter(|(_, v)| v.is_finite())
                .map(|(t, v)| (*t, *v));
            chart
                .draw_series(LineSeries::new(points, color.stroke_width(2)))
                .map_err(|e| err(e.to_string()))?
                .label(s.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))
}

fn tracking_error_mm(rec: &Recording, i: usize) -> Vec<f64> {
    rec.cylinders[i]
        .position_m
        .iter()
        .zip(&rec.reference_m)
        .map(|(y, r)| (y - r) * 1e3)
        .collect()
}

/// Fig. 2-style plot of several runs: positions, tracking errors per cylinder, and the
/// synchronisation error e_1 − e_2, one colour per run.
pub fn tracking_comparison(path: &Path, runs: &[(&str, &Recording)]) -> Result<(), OutputError> {
    let Some((_, first)) = runs.first() else {
        return Ok(());
    };
    let cylinders = first.cylinders.len();
    let errors: Vec<Vec<Vec<f64>>> = runs
        .iter()
        .map(|(_, r)| (0..cylinders).map(|i| tracking_error_mm(r, i)).collect())
        .collect();
    let sync: Vec<Vec<f64>> = errors
        .iter()
        .map(|e| {
            if cylinders > 1 {
                e[0].iter().zip(&e[1]).map(|(a, b)| a - b).collect()
            } else {
                vec![0.0; e[0].len()]
            }
        })
        .collect();
    let positions_mm: Vec<Vec<f64>> = runs
        .iter()
        .map(|(_, r)| r.cylinders[0].position_m.iter().map(|y| y * 1e3).collect())
        .collect();
    let reference_mm: Vec<f64> = first.reference_m.iter().map(|y| y * 1e3).collect();
    let mut panels = vec![Panel {
        title: "Position of cylinder 1".into(),
        y_label: "y [mm]".into(),
        series: std::iter::once(Series {
            label: "reference".into(),
            values: &reference_mm,
            color: BLACK,
        })
        .chain(runs.iter().enumerate().map(|(k, (name, _))| Series {
            label: (*name).to_string(),
            values: &positions_mm[k],
            color: COLORS[k % COLORS.len()],
        }))
        .collect(),
    }];
    for i in 0..cylinders.min(2) {
        panels.push(Panel {
            title: format!("Tracking error of cylinder {}", i + 1),
            y_label: "e [mm]".into(),
            series: runs
                .iter()
                .enumerate()
                .map(|(k, (name, _))| Series {
                    label: (*name).to_string(),
                    values: &errors[k][i],
                    color: COLORS[k % COLORS.len()],
                })
                .collect(),
        });
    }
    if cylinders > 1 {
        panels.push(Panel {
            title: "Synchronisation error e1 − e2".into(),
            y_label: "[mm]".into(),
            series: runs
                .iter()
                .enumerate()
                .map(|(k, (name, _))| Series {
                    label: (*name).to_string(),
                    values: &sync[k],
                    color: COLORS[k % COLORS.len()],
                })
                .collect(),
        });
    }
    stacked(path, &first.time_s, &panels)
}

/// Figs. 3–4-style plot: differentiator estimates against truth for cylinder `i`.
pub fn estimates(path: &Path, rec: &Recording, i: usize) -> Result<(), OutputError> {
    let c = &rec.cylinders[i];
    let to_mm = |v: &[f64]| v.iter().map(|x| x * 1e3).collect::<Vec<_>>();
    let (y, ym) = (to_mm(&c.position_m), to_mm(&c.measured_m));
    let (v, ve) = (to_mm(&c.velocity_m_s), to_mm(&c.velocity_est_m_s));
    let (a, ae) = (to_mm(&c.accel_m_s2), to_mm(&c.accel_est_m_s2));
    let pair = |title: &str,
                unit: &str,
                truth: &[f64],
                est: &[f64]|
     -> (String, String, Vec<f64>, Vec<f64>) {
        (
            title.to_string(),
            unit.to_string(),
            truth.to_vec(),
            est.to_vec(),
        )
    };
    let rows = [
        pair("Position: true and measured", "y [mm]", &y, &ym),
        pair("Velocity: true and estimated", "ẏ [mm/s]", &v, &ve),
        pair("Acceleration: true and estimated", "ÿ [mm/s²]", &a, &ae),
    ];
    let panels: Vec<Panel> = rows
        .iter()
        .map(|(title, unit, truth, est)| Panel {
            title: format!("Cylinder {}: {title}", i + 1),
            y_label: unit.clone(),
            series: vec![
                Series {
                    label: "true".into(),
                    values: truth,
                    color: COLORS[0],
                },
                Series {
                    label: "HOD / sensor".into(),
                    values: est,
                    color: COLORS[1],
                },
            ],
        })
        .collect();
    stacked(path, &rec.time_s, &panels)
}

/// Fig. 5-style plot: the lumped disturbance D and its estimate D̂, per cylinder.
pub fn disturbance(path: &Path, rec: &Recording) -> Result<(), OutputError> {
    let panels: Vec<Panel> = rec
        .cylinders
        .iter()
        .enumerate()
        .map(|(i, c)| Panel {
            title: format!("Cylinder {}: lumped disturbance", i + 1),
            y_label: "D [m/s³]".into(),
            series: vec![
                Series {
                    label: "D (true)".into(),
                    values: &c.disturbance_m_s3,
                    color: COLORS[0],
                },
                Series {
                    label: "D̂ (NNC)".into(),
                    values: &c.disturbance_est_m_s3,
                    color: COLORS[1],
                },
            ],
        })
        .collect();
    stacked(path, &rec.time_s, &panels)
}

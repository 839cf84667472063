//! `facetwin calibrate`: the twin's cylinder parameters from a logged run. It sits outside the
//! loop: it reads a run's `timeseries.csv` (from `facetwin rig` on the real rig, or any run),
//! fits the scenario's cylinder model to it and writes `calibration.toml`, which
//! `--calibration` overlays on the plant, the rig emulator or the controller's model.
//!
//! The phases:
//! 1. read the log ([`log`]) and the nominal scenario (its areas, mass, volumes, supply,
//!    hysteresis and loads are taken as known);
//! 2. equation-error least squares on the force balance and the flow equations for a start
//!    ([`equation_error`]; with pressures only);
//! 3. output-error refinement by Levenberg–Marquardt ([`lm`]) of the simulated trajectory,
//!    segment by segment from the measured states ([`model`]);
//! 4. 95 % confidence intervals from the Jacobian at the minimum, the fit on held-out data
//!    (another log, or the last quarter of this one): the NRMSE of position (of the stroke)
//!    and of the pressures (of the supply), and a plot of measured against simulated.

pub mod equation_error;
pub mod file;
pub mod lm;
pub mod log;
pub mod model;
pub mod smooth;

pub use file::{overlay, Calibration, FitSummary};
pub use log::RunLog;
pub use model::{Model, Param};

use crate::paper::plots::{stacked, Panel, Series};
use crate::scenario::Scenario;
use model::{Prepared, Shooting, Simulated};
use plotters::style::RGBColor;
use std::path::{Path, PathBuf};

/// Why a calibration failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CalibrateError {
    /// The log could not be read.
    #[error("{path}: {message}")]
    Log {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A calibration file is malformed or has a bad value.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The nominal scenario is bad.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The channel map is bad.
    #[error(transparent)]
    Map(#[from] crate::backend::modbus::MapError),
    /// The plot could not be drawn.
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// The log and the scenario disagree.
    #[error("{log}: {message}")]
    Mismatch {
        /// The log.
        log: PathBuf,
        /// What differs.
        message: String,
    },
}

/// What `calibrate` is given.
#[derive(Debug, Clone)]
pub struct CalibrateOptions {
    /// The identification run's `timeseries.csv`.
    pub log: PathBuf,
    /// A held-out run's `timeseries.csv` (`None`: the log's last quarter is held out).
    pub held_out: Option<PathBuf>,
    /// The rig's channel map: where it lacks a cylinder's pressure sensors, positions only are
    /// fitted.
    pub map: Option<PathBuf>,
    /// The nominal scenario (known parameters, loads, starting values).
    pub scenario: PathBuf,
    /// Where to write `calibration.toml` (the plot goes beside it, `<stem>_fit.png`).
    pub out: PathBuf,
    /// Segment length of the output-error fit [s].
    pub segment_s: f64,
}

/// One parameter's result.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ParamResult {
    /// Key.
    pub key: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// Nominal value.
    pub nominal: f64,
    /// Equation-error estimate.
    pub equation_error: f64,
    /// Output-error (final) value.
    pub value: f64,
    /// Half-width of the 95 % interval.
    pub ci95: f64,
}

/// A calibration's results.
#[derive(Debug, Clone)]
pub struct Identification {
    /// The calibrated model.
    pub model: Model,
    /// Per parameter.
    pub params: Vec<ParamResult>,
    /// The file's contents.
    pub calibration: Calibration,
    /// Held-out simulation (for the plot).
    pub held_out: Simulated,
}

impl Identification {
    /// A table of the parameters and the fit, for the terminal.
    pub fn to_text(&self) -> String {
        let mut s = format!(
            "{:<42} {:>12} {:>12} {:>12} {:>12}\n",
            "parameter", "nominal", "eq. error", "identified", "± 95 %"
        );
        for p in &self.params {
            s += &format!(
                "{:<42} {:>12.4e} {:>12.4e} {:>12.4e} {:>12.2e}  {}\n",
                p.key, p.nominal, p.equation_error, p.value, p.ci95, p.unit
            );
        }
        if let Some(f) = &self.calibration.fit {
            s += &format!(
                "held out ({}): position NRMSE {:.3} % of stroke (nominal model {:.3} %)",
                f.held_out,
                100.0 * f.position_nrmse,
                100.0 * f.nominal_position_nrmse
            );
            if let (Some(a), Some(b)) = (f.cap_pressure_nrmse, f.rod_pressure_nrmse) {
                s += &format!(
                    ", pressures {:.2} % / {:.2} % of supply",
                    100.0 * a,
                    100.0 * b
                );
            }
            s += &format!(
                "\noutput error {:.4e} → {:.4e} in {} iterations, {} samples\n",
                f.initial_cost, f.cost, f.iterations, f.samples
            );
        }
        s
    }
}

/// The nominal model of `s`.
pub fn nominal_model(s: &Scenario) -> Model {
    Model {
        params: s.plant,
        imperfections: s.imperfections,
    }
}

/// RMS of (a − b)/scale over the samples where a is finite, per cylinder, then the mean.
fn nrmse(sim: &[Vec<f64>], measured: &[&[f64]], scale: f64) -> f64 {
    let mut total = 0.0;
    for (s, m) in sim.iter().zip(measured) {
        let (mut sum, mut n) = (0.0, 0usize);
        for (a, b) in s.iter().zip(m.iter()) {
            if a.is_finite() {
                sum += ((a - b) / scale).powi(2);
                n += 1;
            }
        }
        total += (sum / n.max(1) as f64).sqrt();
    }
    total / sim.len().max(1) as f64
}

/// The held-out NRMSE of position (of `stroke_m`) and pressures (of the supply).
fn held_out_fit(
    log: &RunLog,
    sim: &Simulated,
    stroke_m: f64,
    supply_pa: f64,
) -> (f64, Option<f64>, Option<f64>) {
    let measured: Vec<&[f64]> = log.cylinders.iter().map(|c| &c.measured_m[..]).collect();
    let pos = nrmse(&sim.position_m, &measured, stroke_m);
    if !log.has_pressures() {
        return (pos, None, None);
    }
    let p1: Vec<&[f64]> = log
        .cylinders
        .iter()
        .filter_map(|c| c.pressures_pa.as_ref().map(|p| &p.0[..]))
        .collect();
    let p2: Vec<&[f64]> = log
        .cylinders
        .iter()
        .filter_map(|c| c.pressures_pa.as_ref().map(|p| &p.1[..]))
        .collect();
    let s1: Vec<Vec<f64>> = sim.pressures_pa.iter().map(|p| p.0.clone()).collect();
    let s2: Vec<Vec<f64>> = sim.pressures_pa.iter().map(|p| p.1.clone()).collect();
    (
        pos,
        Some(nrmse(&s1, &p1, supply_pa)),
        Some(nrmse(&s2, &p2, supply_pa)),
    )
}

/// The fit's scale per parameter (from the nominal values), the start and the lower bounds
/// in scaled units.
fn scaled(params: &[Param], nominal: &[f64], start: &Model) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let scales: Vec<f64> = params
        .iter()
        .zip(nominal)
        .map(|(p, v)| p.scale(*v))
        .collect();
    let z0 = start
        .values(params)
        .iter()
        .zip(&scales)
        .map(|(v, s)| v / s)
        .collect();
    let z_min = params
        .iter()
        .zip(&scales)
        .map(|(p, s)| p.lower_bound() / s)
        .collect();
    (scales, z0, z_min)
}

/// Identify the model of `nominal` from `log`, holding out `held_out` (or the log's last
/// quarter); `stroke_m` normalises the position NRMSE.
pub fn identify(
    log: &RunLog,
    held_out: Option<&RunLog>,
    nominal: &Scenario,
    stroke_m: f64,
    segment_s: f64,
) -> Result<Identification, CalibrateError> {
    if log.cylinders.len() > nominal.cylinders {
        return Err(CalibrateError::Mismatch {
            log: log.path.clone(),
            message: format!(
                "{} cylinders logged, the scenario has {}",
                log.cylinders.len(),
                nominal.cylinders
            ),
        });
    }
    let params: &[Param] = if log.has_pressures() {
        &Param::WITH_PRESSURES
    } else {
        Param::without_pressures()
    };
    let base = nominal_model(nominal);
    let shooting = Shooting {
        segment_samples: ((segment_s / log.period_s).round() as usize).max(4),
        substep_s: nominal.plant_substep_s,
        position_scale_m: 1e-4,
        pressure_scale_pa: log.has_pressures().then_some(1e5),
    };
    let split = if held_out.is_some() {
        log.len()
    } else {
        log.len() * 3 / 4
    };
    let fit_data = Prepared::new(log, &nominal.loads, 0..split, shooting);
    let start = equation_error::estimate(log, &nominal.loads, &base);
    let nominal_values = base.values(params);
    let (scales, z0, z_min) = scaled(params, &nominal_values, &start);
    let model_of = |z: &[f64]| -> Model {
        let theta: Vec<f64> = z.iter().zip(&scales).map(|(z, s)| z * s).collect();
        base.with(params, &theta)
    };
    let residuals = |z: &[f64]| fit_data.residuals(&model_of(z));
    let fit = lm::minimise(&residuals, &z0, &z_min, 60);
    let model = model_of(&fit.z);
    let (held_log, held_name, held_range) = match held_out {
        Some(h) => (h, h.path.display().to_string(), 0..h.len()),
        None => (log, "last 25 % of the log".to_string(), split..log.len()),
    };
    let held_data = Prepared::new(held_log, &nominal.loads, held_range, shooting);
    let held_sim = held_data.simulate(&model);
    let nominal_sim = held_data.simulate(&base);
    let supply = nominal.plant.supply_pressure_pa;
    let (pos, cap, rod) = held_out_fit(held_log, &held_sim, stroke_m, supply);
    let (nominal_pos, _, _) = held_out_fit(held_log, &nominal_sim, stroke_m, supply);
    let mut calibration = Calibration::of(&model, params);
    let start_values = start.values(params);
    let results: Vec<ParamResult> = params
        .iter()
        .enumerate()
        .map(|(i, p)| ParamResult {
            key: p.key(),
            unit: p.unit(),
            nominal: nominal_values[i],
            equation_error: start_values[i],
            value: p.get(&model),
            ci95: 1.96 * fit.std_z[i] * scales[i],
        })
        .collect();
    calibration.confidence_95 = results
        .iter()
        .map(|r| (r.key.to_string(), r.ci95))
        .collect();
    calibration.fit = Some(FitSummary {
        log: log.path.display().to_string(),
        held_out: held_name,
        samples: split,
        initial_cost: fit.initial_cost,
        cost: fit.cost,
        iterations: fit.iterations,
        position_nrmse: pos,
        cap_pressure_nrmse: cap,
        rod_pressure_nrmse: rod,
        nominal_position_nrmse: nominal_pos,
        segment_s,
    });
    Ok(Identification {
        model,
        params: results,
        calibration,
        held_out: held_sim,
    })
}

/// `facetwin calibrate`: identify, write the calibration and the plot; the identification.
pub fn calibrate(opts: &CalibrateOptions) -> Result<Identification, CalibrateError> {
    let nominal = Scenario::load(&opts.scenario)?;
    let mut log = RunLog::load(&opts.log)?;
    let mut held_out = opts.held_out.as_deref().map(RunLog::load).transpose()?;
    for l in std::iter::once(&log).chain(held_out.as_ref()) {
        if let Some(n) = l.missed_deadlines.filter(|n| *n > 0) {
            tracing::warn!(
                "{}: {n} cycles missed their deadline (loop_timing.csv); where the loop skipped \
                 periods against a lockstep emulator, the logged times are not the plant's",
                l.path.display()
            );
        }
    }
    let stroke_m = nominal.plant.stroke_max_m - nominal.plant.stroke_min_m;
    if let Some(map_path) = &opts.map {
        let map = crate::backend::modbus::ChannelMap::load(map_path)?;
        if map.pressures.iter().any(Option::is_none) {
            log = log.without_pressures();
            held_out = held_out.map(RunLog::without_pressures);
        }
    }
    let id = identify(&log, held_out.as_ref(), &nominal, stroke_m, opts.segment_s)?;
    let comment = format!(
        "facetwin calibrate: {} against the nominal {}.\n\
         [plant] and [imperfections] overlay a scenario with --calibration; [identified] has\n\
         every identified value, [confidence_95] the half-widths of their 95 % intervals.",
        opts.log.display(),
        opts.scenario.display()
    );
    id.calibration.save(&opts.out, &comment)?;
    let held = held_out.as_ref().unwrap_or(&log);
    write_plot(&plot_path(&opts.out), held, &id.held_out)?;
    Ok(id)
}

/// `<out stem>_fit.png` beside `out`.
pub fn plot_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "calibration".into());
    out.with_file_name(format!("{stem}_fit.png"))
}

/// Cylinder 1's held-out position and pressures, measured against simulated.
fn write_plot(path: &Path, log: &RunLog, sim: &Simulated) -> Result<(), CalibrateError> {
    let c = &log.cylinders[0];
    let mm = |v: &[f64]| v.iter().map(|y| y * 1e3).collect::<Vec<f64>>();
    let mpa = |v: &[f64]| v.iter().map(|p| p * 1e-6).collect::<Vec<f64>>();
    let (meas_y, sim_y) = (mm(&c.measured_m), mm(&sim.position_m[0]));
    let blue = RGBColor(31, 119, 180);
    let red = RGBColor(214, 39, 40);
    let mut panels = vec![Panel {
        title: "cylinder 1, held out: position".into(),
        y_label: "y [mm]".into(),
        series: vec![
            Series {
                label: "measured".into(),
                values: &meas_y,
                color: blue,
            },
            Series {
                label: "simulated (calibrated)".into(),
                values: &sim_y,
                color: red,
            },
        ],
    }];
    let pressures = c.pressures_pa.as_ref().map(|(p1, p2)| {
        (
            mpa(p1),
            mpa(&sim.pressures_pa[0].0),
            mpa(p2),
            mpa(&sim.pressures_pa[0].1),
        )
    });
    if let Some((m1, s1, m2, s2)) = &pressures {
        for (name, m, s) in [("cap", m1, s1), ("rod", m2, s2)] {
            panels.push(Panel {
                title: format!("cylinder 1, held out: {name} pressure"),
                y_label: "P [MPa]".into(),
                series: vec![
                    Series {
                        label: "measured".into(),
                        values: m,
                        color: blue,
                    },
                    Series {
                        label: "simulated (calibrated)".into(),
                        values: s,
                        color: red,
                    },
                ],
            });
        }
    }
    stacked(path, &log.time_s, &panels)?;
    Ok(())
}

//! Reproduction of the seed paper's results in one command (`facetwin paper --out DIR`).
//!
//! Six cases, each written to `DIR/<case>/` like `facetwin run` (timeseries.csv, metrics.json)
//! plus PNG plots; a table beside the paper's own figures is printed and written to
//! `DIR/summary.md`. The PI cases run the paper's PI as printed, without cross-coupling.

pub mod plots;

use crate::metrics::{self, RunMetrics};
use crate::output::{self, OutputError};
use crate::scenario::{ControllerKind, Scenario, ScenarioError};
use crate::sim::{self, Recording};
use std::fmt::Write as _;
use std::path::Path;

/// What can go wrong in a paper run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PaperError {
    /// A shipped scenario is missing or invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A result could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// One case of the reproduction.
#[derive(Debug, Clone, Copy)]
pub struct PaperCase {
    /// Folder name.
    pub name: &'static str,
    /// Scenario file in the scenarios folder.
    pub scenario_file: &'static str,
    /// Controller.
    pub controller: ControllerKind,
}

/// The six cases.
pub const CASES: [PaperCase; 6] = [
    PaperCase {
        name: "sim-pi",
        scenario_file: "paper-sim.toml",
        controller: ControllerKind::Pi,
    },
    PaperCase {
        name: "sim-roc",
        scenario_file: "paper-sim.toml",
        controller: ControllerKind::Roc,
    },
    PaperCase {
        name: "sim-stress-pi",
        scenario_file: "paper-sim-stress.toml",
        controller: ControllerKind::Pi,
    },
    PaperCase {
        name: "sim-stress-roc",
        scenario_file: "paper-sim-stress.toml",
        controller: ControllerKind::Roc,
    },
    PaperCase {
        name: "rig-pi",
        scenario_file: "paper-rig.toml",
        controller: ControllerKind::Pi,
    },
    PaperCase {
        name: "rig-roc",
        scenario_file: "paper-rig.toml",
        controller: ControllerKind::Roc,
    },
];

/// One finished case.
pub struct CaseResult {
    /// The case.
    pub case: PaperCase,
    /// Its recording.
    pub recording: Recording,
    /// Its metrics.
    pub metrics: RunMetrics,
}

/// Load the scenario of a case with its controller set.
pub fn case_scenario(scenarios_dir: &Path, case: &PaperCase) -> Result<Scenario, ScenarioError> {
    let mut s = Scenario::load(&scenarios_dir.join(case.scenario_file))?;
    s.controller_kind = case.controller;
    if case.controller == ControllerKind::Pi {
        s.sync.enabled = false;
    }
    Ok(s)
}

/// Run one case (no files written).
pub fn run_case(scenarios_dir: &Path, case: &PaperCase) -> Result<CaseResult, ScenarioError> {
    let s = case_scenario(scenarios_dir, case)?;
    let recording = sim::simulate(&s);
    let metrics = metrics::compute(&recording, case.name, case.controller.as_str());
    Ok(CaseResult {
        case: *case,
        recording,
        metrics,
    })
}

/// Run every case, write each into `out/<case>/` with its plots, the comparison plots and
/// `out/summary.md`; returns the results and the summary text.
pub fn run_all(scenarios_dir: &Path, out: &Path) -> Result<(Vec<CaseResult>, String), PaperError> {
    let mut results = Vec::with_capacity(CASES.len());
    for case in &CASES {
        let r = run_case(scenarios_dir, case)?;
        let dir = out.join(case.name);
        output::write_run(&dir, &r.recording, &r.metrics)?;
        if case.controller == ControllerKind::Roc {
            for i in 0..r.recording.cylinders.len().min(2) {
                plots::estimates(
                    &dir.join(format!("hod-cylinder{}.png", i + 1)),
                    &r.recording,
                    i,
                )?;
            }
            plots::disturbance(&dir.join("nnc.png"), &r.recording)?;
        }
        plots::tracking_comparison(&dir.join("tracking.png"), &[(case.name, &r.recording)])?;
        results.push(r);
    }
    for (pi, roc, file) in [
        ("sim-pi", "sim-roc", "fig2-sim.png"),
        ("sim-stress-pi", "sim-stress-roc", "fig2-sim-stress.png"),
        ("rig-pi", "rig-roc", "fig7-rig.png"),
    ] {
        let find = |n: &str| results.iter().find(|r| r.case.name == n);
        if let (Some(a), Some(b)) = (find(pi), find(roc)) {
            plots::tracking_comparison(
                &out.join(file),
                &[(pi, &a.recording), (roc, &b.recording)],
            )?;
        }
    }
    let summary = summary_markdown(&results);
    let path = out.join("summary.md");
    std::fs::write(&path, &summary).map_err(OutputError::io(&path))?;
    Ok((results, summary))
}

fn paper_figure(case: &str) -> &'static str {
    match case {
        "sim-pi" => "max lag ≈ 25 mm, sync ≈ 5 mm",
        "sim-roc" => "errors within 0.5 mm, sync ≈ 0.8 mm",
        "sim-stress-pi" | "sim-stress-roc" => "(not in the paper)",
        "rig-pi" => "max ≈ 7 mm; mean 3.07 / 3.53 mm, sync mean 0.63 mm",
        "rig-roc" => "≈ 1 mm late; mean 1.62 / 2.45 mm, sync mean 1.24 mm",
        _ => "",
    }
}

/// The comparison table (Markdown).
pub fn summary_markdown(results: &[CaseResult]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# facetwin paper reproduction\n");
    let _ = writeln!(
        s,
        "| case | stable | max \\|e\\| c1 / c2 [mm] | mean \\|e\\| c1 / c2 [mm] | sync max / mean [mm] | NNC rms err / D rms [m/s³] | saturated | paper |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for r in results {
        let m = &r.metrics;
        let c = &m.cylinders;
        let pair = |f: fn(&metrics::CylinderMetrics) -> f64| {
            c.iter()
                .map(|x| format!("{:.3}", f(x)))
                .collect::<Vec<_>>()
                .join(" / ")
        };
        let nnc = c
            .iter()
            .map(|x| match x.nnc_rms_error {
                Some(e) => format!("{e:.3} / {:.3}", x.disturbance_rms),
                None => "—".into(),
            })
            .collect::<Vec<_>>()
            .join("; ");
        let sat = c
            .iter()
            .map(|x| format!("{:.1} %", 100.0 * x.saturation_fraction))
            .collect::<Vec<_>>()
            .join(" / ");
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.3} / {:.3} | {} | {} | {} |",
            m.scenario,
            if m.stable { "yes" } else { "NO" },
            pair(|x| x.max_abs_error_mm),
            pair(|x| x.mean_abs_error_mm),
            m.sync.max_abs_mm,
            m.sync.mean_abs_mm,
            nnc,
            sat,
            paper_figure(&m.scenario)
        );
    }
    let find = |n: &str| {
        results
            .iter()
            .find(|r| r.case.name == n)
            .map(|r| &r.metrics)
    };
    let _ = writeln!(s);
    if let (Some(pi), Some(roc)) = (find("rig-pi"), find("rig-roc")) {
        for (i, (a, b)) in pi.cylinders.iter().zip(&roc.cylinders).enumerate() {
            let _ = writeln!(
                s,
                "Rig, cylinder {}: ROC mean error is {:.1} % below PI's (paper: {}).",
                i + 1,
                100.0 * (1.0 - b.mean_abs_error_mm / a.mean_abs_error_mm),
                if i == 0 { "47.2 %" } else { "30.6 %" }
            );
        }
    }
    if let (Some(pi), Some(roc)) = (find("sim-stress-pi"), find("sim-stress-roc")) {
        let worst = |m: &RunMetrics| {
            m.cylinders
                .iter()
                .fold(0.0f64, |a, c| a.max(c.max_abs_error_mm))
        };
        let _ = writeln!(
            s,
            "Stress: ROC max error is {:.3} of PI's.",
            worst(roc) / worst(pi)
        );
    }
    let _ = writeln!(
        s,
        "\nPlots: `fig2-sim.png`, `fig2-sim-stress.png`, `fig7-rig.png` (tracking and sync errors, PI against ROC); in each ROC case `hod-cylinder1.png`, `hod-cylinder2.png` (differentiator estimates against truth) and `nnc.png` (D̂ against D)."
    );
    s
}

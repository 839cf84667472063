//! The `facetwin` binary: parses the command line and calls [`facetwin::app`].

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use facetwin::scenario::ControllerKind;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "facetwin",
    version,
    about = "Digital twin of a longwall face's hydraulic support group"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Clone, Copy, ValueEnum)]
enum ControllerArg {
    Pi,
    Roc,
}

impl From<ControllerArg> for ControllerKind {
    fn from(c: ControllerArg) -> Self {
        match c {
            ControllerArg::Pi => ControllerKind::Pi,
            ControllerArg::Roc => ControllerKind::Roc,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario: a face scenario through the twin (default: the shipped 30-support face),
    /// a cylinder scenario on the standalone plant. Writes CSV and metrics.json into --out.
    Run {
        /// Scenario file (TOML); default assets/scenarios/face-30.toml.
        scenario: Option<PathBuf>,
        /// Output folder.
        #[arg(long, default_value = "out/run")]
        out: PathBuf,
        /// Run without a window even if a display is present.
        #[arg(long)]
        headless: bool,
        /// Use this controller instead of the scenario's.
        #[arg(long, value_enum)]
        controller: Option<ControllerArg>,
    },
    /// Reproduce the paper's results: six cases, plots, and a table beside the paper's figures.
    Paper {
        /// Output folder.
        #[arg(long, default_value = "out/paper")]
        out: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Some(Command::Run {
            scenario,
            out,
            headless: _,
            controller,
        }) => run(scenario, out, controller.map(Into::into)),
        Some(Command::Paper { out }) => paper(out),
        None => run(None, PathBuf::from("out/run"), None),
    }
}

fn run(scenario: Option<PathBuf>, out: PathBuf, controller: Option<ControllerKind>) -> Result<()> {
    let scenario = scenario.unwrap_or_else(facetwin::app::default_face_scenario);
    let outcome = facetwin::app::run_any(&scenario, &out, controller)
        .with_context(|| format!("running {}", scenario.display()))?;
    match outcome {
        facetwin::app::RunOutcome::Cylinders(m) => {
            println!("{}", serde_json::to_string_pretty(&m)?)
        }
        facetwin::app::RunOutcome::Face(m) => println!("{}", facetwin::face::report::summary(&m)),
    }
    eprintln!("wrote {}", out.display());
    Ok(())
}

fn paper(out: PathBuf) -> Result<()> {
    let (_, summary) = facetwin::app::run_paper(&out).context("paper reproduction")?;
    println!("{summary}");
    eprintln!("wrote {}", out.display());
    Ok(())
}

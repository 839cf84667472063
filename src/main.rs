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
    /// Run one scenario on the standalone cylinder plant; writes timeseries.csv and metrics.json.
    Run {
        /// Scenario file (TOML), e.g. assets/scenarios/paper-sim.toml.
        scenario: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out/run")]
        out: PathBuf,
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
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Some(Command::Run {
            scenario,
            out,
            controller,
        }) => {
            let m = facetwin::app::run_scenario(&scenario, &out, controller.map(Into::into))
                .with_context(|| format!("running {}", scenario.display()))?;
            println!("{}", serde_json::to_string_pretty(&m)?);
            eprintln!(
                "wrote {}/timeseries.csv and {}/metrics.json",
                out.display(),
                out.display()
            );
        }
        Some(Command::Paper { out }) => paper(out)?,
        None => paper(PathBuf::from("out/paper"))?,
    }
    Ok(())
}

fn paper(out: PathBuf) -> Result<()> {
    let (_, summary) = facetwin::app::run_paper(&out).context("paper reproduction")?;
    println!("{summary}");
    eprintln!("wrote {}", out.display());
    Ok(())
}

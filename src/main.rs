//! The `facetwin` binary: parses the command line and calls [`facetwin::app`].

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use facetwin::recording_log::LogTarget;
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
        /// Also log the run to this rerun file (.rrd).
        #[arg(long, value_name = "FILE", conflicts_with = "connect")]
        save: Option<PathBuf>,
        /// Also stream the run to a running rerun viewer (default 127.0.0.1:9876, or
        /// host:port, or a rerun+http://…/proxy URL).
        #[arg(long, value_name = "ADDR", num_args = 0..=1)]
        connect: Option<Option<String>>,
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
            save,
            connect,
        }) => {
            let log = save
                .map(LogTarget::File)
                .or(connect.map(LogTarget::Connect));
            let m = facetwin::app::run_scenario(
                &scenario,
                &out,
                controller.map(Into::into),
                log.as_ref(),
            )
            .with_context(|| format!("running {}", scenario.display()))?;
            println!("{}", serde_json::to_string_pretty(&m)?);
            eprintln!(
                "wrote {}/timeseries.csv and {}/metrics.json",
                out.display(),
                out.display()
            );
            if let Some(target) = log {
                eprintln!("logged the run to {}", target.describe());
            }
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

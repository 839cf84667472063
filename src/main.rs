use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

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

#[derive(Subcommand)]
enum Command {
    /// Run one scenario on the standalone plant: writes timeseries.csv and metrics.json.
    Run {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out/run")]
        out: PathBuf,
        /// Override the scenario's controller ("pi" or "roc").
        #[arg(long)]
        controller: Option<String>,
    },
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Run {
            scenario,
            out,
            controller,
        }) => {
            let mut s = facetwin::scenario::Scenario::load(&scenario)?;
            if let Some(c) = controller {
                s.controller_kind = if c == "pi" {
                    facetwin::scenario::ControllerKind::Pi
                } else {
                    facetwin::scenario::ControllerKind::Roc
                };
            }
            let t = std::time::Instant::now();
            let rec = facetwin::sim::simulate(&s);
            let el = t.elapsed();
            let m = facetwin::metrics::compute(&rec, &s.name, s.controller_kind.as_str());
            std::fs::create_dir_all(&out)?;
            rec.write_csv(&out.join("timeseries.csv"))?;
            println!("{}", serde_json::to_string_pretty(&m)?);
            eprintln!("sim {:?}", el);
        }
        None => {}
    }
    Ok(())
}

//! The `facetwin` binary: parses the command line and calls [`facetwin::app`].

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use facetwin::backend::app as rig;
use facetwin::backend::modbus::Fault;
use facetwin::scenario::ControllerKind;
use std::net::SocketAddr;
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
    /// Serve a rig's Modbus TCP register map from a simulated rig (commissioning, CI).
    RigEmulator {
        /// Channel map (TOML), e.g. assets/rig/paper-rig.toml.
        #[arg(long)]
        map: PathBuf,
        /// Address to listen on (loopback unless told otherwise).
        #[arg(long, default_value = "127.0.0.1:5020")]
        listen: SocketAddr,
        /// Scenario giving the plant, loads and sensor noise.
        #[arg(long, default_value = "assets/scenarios/paper-rig.toml")]
        scenario: PathBuf,
        /// Step the plant once per client cycle instead of on the clock.
        #[arg(long)]
        lockstep: bool,
        /// Uniform sensor noise amplitude [m] (0 = none), instead of the scenario's.
        #[arg(long)]
        noise_m: Option<f64>,
        /// Extra delay of every reply [ms].
        #[arg(long, default_value_t = 0.0)]
        latency_ms: f64,
        /// Fault to inject: drop@T[:D], delay@T:X[:D], freeze@T:CYLINDER, disconnect@T
        /// (times in seconds of plant time). Repeatable.
        #[arg(long = "fault")]
        faults: Vec<Fault>,
        /// Stop after this many seconds (default: at Ctrl-C).
        #[arg(long)]
        duration_s: Option<f64>,
    },
    /// Run PI or ROC against a rig over Modbus TCP; without --arm it only reads and reports.
    Rig {
        /// Channel map (TOML).
        #[arg(long)]
        map: PathBuf,
        /// Scenario (controller, gains, reference, duration).
        #[arg(long)]
        scenario: PathBuf,
        /// Device address.
        #[arg(long, default_value = "127.0.0.1:5020")]
        connect: SocketAddr,
        /// Enable and write the valve outputs.
        #[arg(long)]
        arm: bool,
        /// Use this controller instead of the scenario's.
        #[arg(long, value_enum)]
        controller: Option<ControllerArg>,
        /// Run length [s] instead of the scenario's.
        #[arg(long)]
        duration_s: Option<f64>,
        /// Output folder.
        #[arg(long, default_value = "out/rig")]
        out: PathBuf,
    },
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        what: BenchWhat,
    },
}

#[derive(Subcommand)]
enum BenchWhat {
    /// The 200 Hz rig loop over loopback Modbus TCP against the emulator: period jitter and
    /// read→write latency.
    Rig {
        /// Channel map (TOML).
        #[arg(long, default_value = "assets/rig/paper-rig.toml")]
        map: PathBuf,
        /// Scenario for the controllers and the emulated plant.
        #[arg(long, default_value = "assets/scenarios/paper-rig.toml")]
        scenario: PathBuf,
        /// How long to run [s].
        #[arg(long, default_value_t = 10.0)]
        duration_s: f64,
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
        Some(Command::RigEmulator {
            map,
            listen,
            scenario,
            lockstep,
            noise_m,
            latency_ms,
            faults,
            duration_s,
        }) => {
            let opts = rig::EmulatorOptions {
                map,
                scenario,
                listen,
                lockstep,
                noise_m,
                latency_s: latency_ms * 1e-3,
                faults,
                duration_s,
            };
            rig::run_emulator(&opts, |addr| {
                eprintln!("rig emulator serving {} on {addr}", opts.map.display());
            })
            .context("rig emulator")?;
        }
        Some(Command::Rig {
            map,
            scenario,
            connect,
            arm,
            controller,
            duration_s,
            out,
        }) => {
            let opts = rig::RigOptions {
                map,
                scenario,
                connect,
                arm,
                controller: controller.map(Into::into),
                duration_s,
                out,
                ctrl_c: true,
            };
            if !arm {
                eprintln!("not armed: reading and reporting only, no outputs written");
            }
            let report = rig::run_rig(&opts).context("rig run")?;
            println!("{}", serde_json::to_string_pretty(&report.metrics)?);
            println!("{}", report.timing.to_text());
            eprintln!("wrote {}", opts.out.display());
        }
        Some(Command::Bench {
            what:
                BenchWhat::Rig {
                    map,
                    scenario,
                    duration_s,
                },
        }) => {
            let opts = rig::BenchRigOptions {
                map,
                scenario,
                duration_s,
            };
            let t = rig::bench_rig(&opts).context("bench rig")?;
            println!("{}", t.to_text());
        }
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

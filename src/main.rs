//! The `facetwin` binary: parses the command line and calls [`facetwin::app`].

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use facetwin::render::{self, CameraSpec, DemoFace, SUPPORT_PITCH_M};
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
    /// Render one frame of a face offscreen to a PNG (no display needed).
    Snapshot {
        /// Draw a synthetic face of this many supports.
        #[arg(long, default_value_t = 30)]
        demo_supports: usize,
        /// Simulated time of the frame, s.
        #[arg(long, default_value_t = 0.0)]
        at: f64,
        /// Output PNG.
        #[arg(long)]
        out: PathBuf,
        /// Image size, WIDTHxHEIGHT px.
        #[arg(long, default_value = "1280x720", value_parser = parse_size)]
        size: (u32, u32),
        /// eye_x,eye_y,eye_z,target_x,target_y,target_z (m); default: an overview.
        #[arg(long, value_parser = CameraSpec::parse, allow_hyphen_values = true)]
        camera: Option<CameraSpec>,
    },
    /// Open the interactive viewer (falls back to a snapshot when there is no display).
    View {
        /// Draw a synthetic face of this many supports.
        #[arg(long, default_value_t = 30)]
        demo_supports: usize,
        /// Scripted input, one step per frame (see the renderer's script format).
        #[arg(long)]
        script: Option<PathBuf>,
        /// Window size, WIDTHxHEIGHT logical px.
        #[arg(long, default_value = "1280x720", value_parser = parse_size)]
        size: (u32, u32),
        /// eye_x,eye_y,eye_z,target_x,target_y,target_z (m); default: an overview.
        #[arg(long, value_parser = CameraSpec::parse, allow_hyphen_values = true)]
        camera: Option<CameraSpec>,
        /// Where the headless fallback writes its picture.
        #[arg(long, default_value = "out/view.png")]
        headless_out: PathBuf,
        /// At most this many MSAA samples (default: 4 where supported).
        #[arg(long)]
        msaa: Option<u32>,
    },
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        what: BenchWhat,
    },
}

#[derive(Subcommand)]
enum BenchWhat {
    /// Offscreen frame times of the renderer on a synthetic face.
    Render {
        /// Supports on the face.
        #[arg(long, default_value_t = 150)]
        supports: usize,
        /// Frames timed.
        #[arg(long, default_value_t = 120)]
        frames: usize,
        /// Frame size, WIDTHxHEIGHT px.
        #[arg(long, default_value = "1280x720", value_parser = parse_size)]
        size: (u32, u32),
        /// At most this many MSAA samples (default: 4 where supported).
        #[arg(long)]
        msaa: Option<u32>,
    },
}

/// Parses `WIDTHxHEIGHT`.
fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("size '{s}': expected WIDTHxHEIGHT, e.g. 1280x720"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(|| format!("size '{s}': '{v}' is not a positive integer"))
    };
    Ok((parse(w)?, parse(h)?))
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
        Some(Command::Snapshot {
            demo_supports,
            at,
            out,
            size,
            camera,
        }) => {
            let camera =
                camera.unwrap_or_else(|| CameraSpec::overview(demo_supports, SUPPORT_PITCH_M));
            render::snapshot(&mut DemoFace::new(demo_supports), at, size, camera, &out)
                .with_context(|| format!("snapshot to {}", out.display()))?;
            eprintln!("wrote {}", out.display());
        }
        Some(Command::View {
            demo_supports,
            script,
            size,
            camera,
            headless_out,
            msaa,
        }) => view(demo_supports, script, size, camera, headless_out, msaa)?,
        Some(Command::Bench {
            what:
                BenchWhat::Render {
                    supports,
                    frames,
                    size,
                    msaa,
                },
        }) => {
            let camera = CameraSpec::overview(supports, SUPPORT_PITCH_M);
            let times =
                render::bench_render(&mut DemoFace::new(supports), size, frames, camera, msaa)
                    .context("render benchmark")?;
            println!(
                "bench render: {supports} supports at {}x{}: {times}",
                size.0, size.1
            );
        }
        None => paper(PathBuf::from("out/paper"))?,
    }
    Ok(())
}

fn view(
    demo_supports: usize,
    script: Option<PathBuf>,
    size: (u32, u32),
    camera: Option<CameraSpec>,
    headless_out: PathBuf,
    max_msaa_samples: Option<u32>,
) -> Result<()> {
    let script = script
        .map(|p| render::read_script(&p))
        .transpose()
        .context("reading the script")?;
    let opts = render::WindowOptions {
        size,
        camera,
        script,
        max_msaa_samples,
        ..Default::default()
    };
    match render::try_open_window(Box::new(DemoFace::new(demo_supports)), opts) {
        Ok(outcome) => {
            println!(
                "window closed after {} frames, {} script steps, selected {:?}, t = {:.2} s",
                outcome.frames, outcome.actions_applied, outcome.selected, outcome.sim_time_s
            );
            Ok(())
        }
        Err(e) if e.is_no_display() => {
            eprintln!("{e}; rendering headless to {}", headless_out.display());
            let camera =
                camera.unwrap_or_else(|| CameraSpec::overview(demo_supports, SUPPORT_PITCH_M));
            render::snapshot(
                &mut DemoFace::new(demo_supports),
                0.0,
                size,
                camera,
                &headless_out,
            )
            .with_context(|| format!("snapshot to {}", headless_out.display()))
        }
        Err(e) => Err(e).context("viewer"),
    }
}

fn paper(out: PathBuf) -> Result<()> {
    let (_, summary) = facetwin::app::run_paper(&out).context("paper reproduction")?;
    println!("{summary}");
    eprintln!("wrote {}", out.display());
    Ok(())
}

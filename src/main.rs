//! The `facetwin` binary: parses the command line and calls [`facetwin::app`].

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use facetwin::backend::app as rig;
use facetwin::backend::modbus::fault::MAX_REPLY_DELAY_S;
use facetwin::backend::modbus::Fault;
use facetwin::face::config::MAX_SUPPORTS;
use facetwin::recording_log::LogTarget;
use facetwin::render::{self, CameraSpec, DemoFace, SUPPORT_PITCH_M};
use facetwin::scenario::{ControllerKind, MAX_DURATION_S};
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
        /// Also log the run to this rerun file (.rrd). A face run with neither --save nor
        /// --connect saves DIR/run.rrd.
        #[arg(long, value_name = "FILE", conflicts_with = "connect")]
        save: Option<PathBuf>,
        /// Also stream the run to a running rerun viewer (default 127.0.0.1:9876, or
        /// host:port, or a rerun+http://…/proxy URL).
        #[arg(long, value_name = "ADDR", num_args = 0..=1)]
        connect: Option<Option<String>>,
        /// Scripted viewer input for a windowed face run (see the renderer's script format).
        #[arg(long, value_name = "FILE")]
        script: Option<PathBuf>,
        /// Drive a cylinder scenario's cylinders on the rapier twin instead of the standalone
        /// plant: the rams of lowered supports of this face scenario (default face-30.toml).
        #[arg(long, value_name = "FACE", num_args = 0..=1)]
        twin: Option<Option<PathBuf>>,
        /// Which supports' rams the twin drives (comma-separated; default the middle ones).
        #[arg(long, value_name = "I,J,…", value_delimiter = ',', requires = "twin")]
        twin_supports: Vec<usize>,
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
        /// Uniform sensor noise amplitude [m] (0 = none, at most 0.01), instead of the
        /// scenario's.
        #[arg(long, value_parser = parse_noise_m)]
        noise_m: Option<f64>,
        /// Extra delay of every reply [ms] (0 to 5000).
        #[arg(long, default_value_t = 0.0, value_parser = parse_latency_ms)]
        latency_ms: f64,
        /// Fault to inject: drop@T[:D], delay@T:X[:D], freeze@T:CYLINDER, disconnect@T
        /// (times in seconds of plant time). Repeatable.
        #[arg(long = "fault")]
        faults: Vec<Fault>,
        /// Stop after this many seconds (default: at Ctrl-C; at most a day).
        #[arg(long, value_parser = parse_run_s)]
        duration_s: Option<f64>,
        /// Serve the rapier twin of this face scenario (default face-30.toml) instead of the
        /// standalone plant: the rams of lowered supports are the rig's cylinders.
        #[arg(long, value_name = "FACE", num_args = 0..=1)]
        twin: Option<Option<PathBuf>>,
        /// Which supports' rams the twin serves (comma-separated; default the middle ones).
        #[arg(long, value_name = "I,J,…", value_delimiter = ',', requires = "twin")]
        twin_supports: Vec<usize>,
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
        /// Run length [s] instead of the scenario's (at most a day).
        #[arg(long, value_parser = parse_run_s)]
        duration_s: Option<f64>,
        /// Output folder.
        #[arg(long, default_value = "out/rig")]
        out: PathBuf,
    },
    /// Render one frame of a face offscreen to a PNG (no display needed).
    Snapshot {
        /// Face scenario to simulate up to --at (default: a synthetic demo face).
        scenario: Option<PathBuf>,
        /// Draw a synthetic face of this many supports (1 to 300).
        #[arg(long, default_value_t = 30, value_parser = parse_supports)]
        demo_supports: usize,
        /// Simulated time of the frame, s (0 to a day).
        #[arg(long, default_value_t = 0.0, value_parser = parse_time_s)]
        at: f64,
        /// Output PNG.
        #[arg(long)]
        out: PathBuf,
        /// Image size, WIDTHxHEIGHT px (1 to 8192 a side).
        #[arg(long, default_value = "1280x720", value_parser = parse_size)]
        size: (u32, u32),
        /// eye_x,eye_y,eye_z,target_x,target_y,target_z (m); default: an overview.
        #[arg(long, value_parser = CameraSpec::parse, allow_hyphen_values = true)]
        camera: Option<CameraSpec>,
    },
    /// Open the interactive viewer (falls back to a snapshot when there is no display).
    View {
        /// Face scenario to simulate in the window (default: a synthetic demo face).
        scenario: Option<PathBuf>,
        /// Draw a synthetic face of this many supports (1 to 300).
        #[arg(long, default_value_t = 30, value_parser = parse_supports)]
        demo_supports: usize,
        /// Scripted input, one step per frame (see the renderer's script format).
        #[arg(long)]
        script: Option<PathBuf>,
        /// Window size, WIDTHxHEIGHT logical px (1 to 8192 a side).
        #[arg(long, default_value = "1280x720", value_parser = parse_size)]
        size: (u32, u32),
        /// eye_x,eye_y,eye_z,target_x,target_y,target_z (m); default: an overview.
        #[arg(long, value_parser = CameraSpec::parse, allow_hyphen_values = true)]
        camera: Option<CameraSpec>,
        /// Where the headless fallback writes its picture.
        #[arg(long, default_value = "out/view.png")]
        headless_out: PathBuf,
        /// At most this many MSAA samples, 1 to 16 (default: 4 where supported).
        #[arg(long, value_parser = parse_msaa)]
        msaa: Option<u32>,
    },
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        what: BenchWhat,
    },
    /// What-if studies of face straightness: run, merge, export, report.
    Study {
        #[command(subcommand)]
        what: StudyWhat,
    },
}

#[derive(Subcommand)]
enum StudyWhat {
    /// Run a study's cases in parallel into a results database; finished cases are skipped,
    /// so running it again resumes.
    Run {
        /// Study file (TOML), e.g. assets/studies/pi-vs-roc.toml.
        study: PathBuf,
        /// Results database (SQLite; created if missing).
        #[arg(long)]
        db: PathBuf,
        /// Run only shard K of N (cases whose id mod N is K − 1), e.g.
        /// $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Worker threads, up to 1024 (default 0: every core).
        #[arg(long, default_value_t = 0, value_parser = parse_jobs)]
        jobs: usize,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Merge results databases of one study (e.g. its shards) into one.
    Merge {
        /// Databases to merge.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// The merged database (created if missing).
        #[arg(long)]
        into: PathBuf,
    },
    /// Export one CSV row per case: its parameters and metrics.
    Export {
        /// Results database.
        #[arg(long)]
        db: PathBuf,
        /// CSV file to write.
        #[arg(long)]
        csv: PathBuf,
    },
    /// Write report.md, report.html and plots (PNG and SVG).
    Report {
        /// Results database.
        #[arg(long)]
        db: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out/study-report")]
        out: PathBuf,
        /// Response to analyse (a case metric column).
        #[arg(long, default_value = "conveyor_lsq_max_mm")]
        response: String,
    },
}

#[derive(Subcommand)]
enum BenchWhat {
    /// The engine-neutral benchmark face of bench/SCENE.md (boxes and joints, no URDF).
    Face {
        /// Number of supports (1 to 300).
        #[arg(long, default_value_t = 10, value_parser = parse_supports)]
        supports: usize,
        /// free (chained pans) or held (pans welded to the world).
        #[arg(long, default_value = "held")]
        variant: String,
        /// hyd (cylinder + PI) or const (−3 kN).
        #[arg(long, default_value = "hyd")]
        mode: String,
        /// Simulated seconds (default 7 for hyd, 2 for const; at most a day).
        #[arg(long, value_parser = parse_run_s)]
        seconds: Option<f64>,
        /// Folder with friction_N{N}.txt (default: assets/bench).
        #[arg(long)]
        friction_dir: Option<PathBuf>,
        /// Print only the JSON line.
        #[arg(long)]
        json: bool,
    },
    /// The face twin's cost against the length of the face: the default face scenario built
    /// with each N supports and stepped for the same simulated time (build timed apart).
    FaceScaling {
        /// Face lengths, comma-separated (each 1 to 300).
        #[arg(long, value_delimiter = ',', default_value = "30,300", value_parser = parse_supports)]
        supports: Vec<usize>,
        /// Simulated seconds per face (at most a day).
        #[arg(long, default_value_t = 30.0, value_parser = parse_run_s)]
        seconds: f64,
        /// Face scenario to start from (default: the shipped face-30.toml).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Print only the JSON line.
        #[arg(long)]
        json: bool,
    },
    /// The 200 Hz rig loop over loopback Modbus TCP against the emulator: period jitter and
    /// read→write latency.
    Rig {
        /// Channel map (TOML).
        #[arg(long, default_value = "assets/rig/paper-rig.toml")]
        map: PathBuf,
        /// Scenario for the controllers and the emulated plant.
        #[arg(long, default_value = "assets/scenarios/paper-rig.toml")]
        scenario: PathBuf,
        /// How long to run [s] (at most a day).
        #[arg(long, default_value_t = 10.0, value_parser = parse_run_s)]
        duration_s: f64,
    },
    /// Offscreen frame times of the renderer on a synthetic face (or a face scenario's twin).
    Render {
        /// Supports on the face (1 to 300).
        #[arg(long, default_value_t = 150, value_parser = parse_supports)]
        supports: usize,
        /// Time the twin of this face scenario instead (with `supports` overriding its count):
        /// each frame steps the simulation by 1/60 s and draws it.
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Frames timed (1 to 100000).
        #[arg(long, default_value_t = 120, value_parser = parse_frames)]
        frames: usize,
        /// Frame size, WIDTHxHEIGHT px.
        #[arg(long, default_value = "1280x720", value_parser = parse_size)]
        size: (u32, u32),
        /// At most this many MSAA samples, 1 to 16 (default: 4 where supported).
        #[arg(long, value_parser = parse_msaa)]
        msaa: Option<u32>,
    },
}

/// Longest side of an image or window [px]: the 2-D texture size every wgpu adapter supports
/// (an 8192² frame with 4× MSAA is already ≈ 1 GiB of render targets).
const MAX_IMAGE_SIDE_PX: u32 = 8192;
/// Most MSAA samples (no adapter offers more than 16).
const MAX_MSAA_SAMPLES: u32 = 16;
/// Most worker threads of `study run --jobs`.
const MAX_JOBS: usize = 1024;
/// Most frames `bench render` times.
const MAX_FRAMES: usize = 100_000;
/// Largest emulated sensor noise amplitude [m] (the shipped sensors are ±50 µm).
const MAX_NOISE_M: f64 = 0.01;

/// Parses `WIDTHxHEIGHT`, each side 1 to [`MAX_IMAGE_SIDE_PX`].
fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("size '{s}': expected WIDTHxHEIGHT, e.g. 1280x720"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|n| (1..=MAX_IMAGE_SIDE_PX).contains(n))
            .ok_or_else(|| {
                format!(
                    "size '{s}': '{v}' is not a whole number of px from 1 to {MAX_IMAGE_SIDE_PX}"
                )
            })
    };
    Ok((parse(w)?, parse(h)?))
}

/// A number from `lo` to `hi` (`open_lo`: above `lo`); `unit` for the message.
fn number_in(s: &str, lo: f64, open_lo: bool, hi: f64, unit: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    let low_ok = if open_lo { v > lo } else { v >= lo };
    if v.is_finite() && low_ok && v <= hi {
        Ok(v)
    } else {
        let bracket = if open_lo { '(' } else { '[' };
        Err(format!("must be in {bracket}{lo}, {hi}] {unit} (got {s})"))
    }
}

/// A whole number from `lo` to `hi`.
fn count_in(s: &str, lo: usize, hi: usize) -> Result<usize, String> {
    s.trim()
        .parse::<usize>()
        .ok()
        .filter(|n| (lo..=hi).contains(n))
        .ok_or_else(|| format!("must be a whole number from {lo} to {hi} (got {s})"))
}

/// A run length [s], above 0 and at most [`MAX_DURATION_S`].
fn parse_run_s(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, true, MAX_DURATION_S, "s")
}

/// A simulated time [s] from 0 to [`MAX_DURATION_S`].
fn parse_time_s(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, false, MAX_DURATION_S, "s")
}

/// A reply latency [ms] from 0 to [`MAX_REPLY_DELAY_S`].
fn parse_latency_ms(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, false, MAX_REPLY_DELAY_S * 1e3, "ms")
}

/// A noise amplitude [m] from 0 to [`MAX_NOISE_M`].
fn parse_noise_m(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, false, MAX_NOISE_M, "m")
}

/// A number of supports, 1 to [`MAX_SUPPORTS`].
fn parse_supports(s: &str) -> Result<usize, String> {
    count_in(s, 1, MAX_SUPPORTS)
}

/// Worker threads: 0 (every core) to [`MAX_JOBS`].
fn parse_jobs(s: &str) -> Result<usize, String> {
    count_in(s, 0, MAX_JOBS)
}

/// Frames to time: 1 to [`MAX_FRAMES`].
fn parse_frames(s: &str) -> Result<usize, String> {
    count_in(s, 1, MAX_FRAMES)
}

/// MSAA samples: 1 to [`MAX_MSAA_SAMPLES`].
fn parse_msaa(s: &str) -> Result<u32, String> {
    count_in(s, 1, MAX_MSAA_SAMPLES as usize).map(|n| n as u32)
}

/// The error and its causes, each cause left out when the message before already says it.
fn message(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !text.contains(&c) {
            text.push_str(": ");
            text.push_str(&c);
        }
    }
    text
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", message(&e));
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Some(Command::Run {
            scenario,
            out,
            headless,
            controller,
            save,
            connect,
            script,
            twin,
            twin_supports,
        }) => {
            let log = save
                .map(LogTarget::File)
                .or(connect.map(LogTarget::Connect));
            if let Some(face) = twin {
                let scenario = scenario.context("--twin needs a cylinder scenario")?;
                let face = face.unwrap_or_else(facetwin::app::default_face_scenario);
                let m = facetwin::app::run_scenario_on_twin(
                    &scenario,
                    &face,
                    &twin_supports,
                    &out,
                    controller.map(Into::into),
                    log.as_ref(),
                )
                .with_context(|| {
                    format!(
                        "running {} on the {} twin",
                        scenario.display(),
                        face.display()
                    )
                })?;
                println!("{}", serde_json::to_string_pretty(&m)?);
                eprintln!("wrote {}", out.display());
                return Ok(());
            }
            // A face run opens the window when a display is present, unless told to run
            // headless or asked for a rerun log (which the headless run writes).
            let window = (!headless && log.is_none()).then_some(script);
            run_scenario(scenario, out, controller.map(Into::into), log, window)?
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
            twin,
            twin_supports,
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
                twin: twin.map(|f| f.unwrap_or_else(facetwin::app::default_face_scenario)),
                twin_supports,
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
        Some(Command::Study { what }) => study(what)?,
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
        Some(Command::Bench {
            what:
                BenchWhat::Face {
                    supports,
                    variant,
                    mode,
                    seconds,
                    friction_dir,
                    json,
                },
        }) => bench_face(supports, &variant, &mode, seconds, friction_dir, json)?,
        Some(Command::Bench {
            what:
                BenchWhat::FaceScaling {
                    supports,
                    seconds,
                    scenario,
                    json,
                },
        }) => bench_face_scaling(supports, seconds, scenario, json)?,
        None => run_scenario(None, PathBuf::from("out/run"), None, None, Some(None))?,
        Some(Command::Snapshot {
            scenario,
            demo_supports,
            at,
            out,
            size,
            camera,
        }) => {
            let (mut source, default_camera, _) = scene_source(scenario.as_deref(), demo_supports)?;
            render::snapshot(
                source.as_mut(),
                at,
                size,
                camera.unwrap_or(default_camera),
                &out,
            )
            .with_context(|| format!("snapshot to {}", out.display()))?;
            eprintln!("wrote {}", out.display());
        }
        Some(Command::View {
            scenario,
            demo_supports,
            script,
            size,
            camera,
            headless_out,
            msaa,
        }) => view(
            scenario,
            demo_supports,
            script,
            size,
            camera,
            headless_out,
            msaa,
        )?,
        Some(Command::Bench {
            what:
                BenchWhat::Render {
                    supports,
                    scenario,
                    frames,
                    size,
                    msaa,
                },
        }) => {
            let (mut source, camera, what): (Box<dyn render::SceneSource>, _, _) = match scenario {
                Some(path) => {
                    let n = toml::Value::Integer(supports as i64);
                    let cfg = facetwin::face::FaceScenario::load_with(&path, &[("supports", n)])
                        .with_context(|| format!("{} with {supports} supports", path.display()))?;
                    let (source, camera, _) = face_scene(cfg)?;
                    (source, camera, format!("the {} twin", path.display()))
                }
                None => (
                    Box::new(DemoFace::new(supports)) as _,
                    CameraSpec::overview(supports, SUPPORT_PITCH_M),
                    "a synthetic face".to_string(),
                ),
            };
            let times = render::bench_render(source.as_mut(), size, frames, camera, msaa)
                .context("render benchmark")?;
            println!(
                "bench render: {supports} supports ({what}) at {}x{}: {times}",
                size.0, size.1
            );
        }
    }
    Ok(())
}

/// A face's twin as the renderer's source, with its overview camera and a window title.
fn face_scene(
    cfg: facetwin::face::FaceScenario,
) -> Result<(Box<dyn render::SceneSource>, CameraSpec, String)> {
    let camera = facetwin::face::scene::overview_camera(cfg.supports);
    let title = format!("facetwin — {}", cfg.name);
    let source = cfg.source.clone();
    let sim = facetwin::face::FaceSim::new(cfg)
        .with_context(|| format!("building {}", source.display()))?;
    Ok((
        Box::new(facetwin::face::scene::FaceScene::new(sim)),
        camera,
        title,
    ))
}

/// The twin of a face scenario (with its rams' controller replaced when given).
fn face_source(
    path: &std::path::Path,
    controller: Option<ControllerKind>,
) -> Result<(Box<dyn render::SceneSource>, CameraSpec, String)> {
    face_scene(
        facetwin::app::load_face(path, controller)
            .with_context(|| format!("loading {}", path.display()))?,
    )
}

/// The twin of `scenario`, or without one a synthetic face of `demo_supports` supports.
fn scene_source(
    scenario: Option<&std::path::Path>,
    demo_supports: usize,
) -> Result<(Box<dyn render::SceneSource>, CameraSpec, String)> {
    match scenario {
        Some(path) => face_source(path, None),
        None => Ok((
            Box::new(DemoFace::new(demo_supports)),
            CameraSpec::overview(demo_supports, SUPPORT_PITCH_M),
            "facetwin — demo face".to_string(),
        )),
    }
}

fn view(
    scenario: Option<PathBuf>,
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
    let (source, default_camera, title) = scene_source(scenario.as_deref(), demo_supports)?;
    let opts = render::WindowOptions {
        size,
        camera: Some(camera.unwrap_or(default_camera)),
        script,
        max_msaa_samples,
        title,
    };
    match render::try_open_window(source, opts) {
        Ok(outcome) => {
            println!(
                "window closed after {} frames, {} script steps, selected {:?}, t = {:.2} s",
                outcome.frames, outcome.actions_applied, outcome.selected, outcome.sim_time_s
            );
            Ok(())
        }
        Err(e) if e.is_no_display() => {
            eprintln!("{e}; rendering headless to {}", headless_out.display());
            // The window took the source: build it again for the picture.
            let (mut source, default_camera, _) = scene_source(scenario.as_deref(), demo_supports)?;
            render::snapshot(
                source.as_mut(),
                0.0,
                size,
                camera.unwrap_or(default_camera),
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

fn study(what: StudyWhat) -> Result<()> {
    use facetwin::study::{self, db, report, RunOptions, Shard, Study};
    match what {
        StudyWhat::Run {
            study: file,
            db: db_path,
            shard,
            jobs,
            quiet,
        } => {
            let s = Study::load(&file)?;
            let shard = shard
                .as_deref()
                .map(Shard::parse)
                .transpose()?
                .unwrap_or(Shard::ALL);
            let opts = RunOptions {
                shard,
                jobs,
                progress: !quiet,
            };
            let r = study::run(&s, &db_path, &opts)?;
            println!(
                "study {}: {} cases, shard {}/{} holds {}: {} already done, {} run ({} failed) in {:.1} s ({:.1} cases/min, {:.1} s of case time)",
                s.name,
                r.total,
                shard.index,
                shard.count,
                r.in_shard,
                r.skipped,
                r.ran,
                r.failed,
                r.wall_secs,
                r.cases_per_minute(),
                r.case_secs
            );
            println!("results in {}", db_path.display());
        }
        StudyWhat::Merge { inputs, into } => {
            let mut out = db::ResultsDb::open(&into)?;
            for i in &inputs {
                let n = out.merge_from(i)?;
                println!("{}: {n} cases merged", i.display());
            }
            println!(
                "{} holds {} cases",
                into.display(),
                out.finished_ids()?.len()
            );
        }
        StudyWhat::Export { db: db_path, csv } => {
            let d = db::ResultsDb::open_existing(&db_path)?;
            let n = db::export_csv(&d, &csv)?;
            println!("wrote {} ({n} cases)", csv.display());
        }
        StudyWhat::Report {
            db: db_path,
            out,
            response,
        } => {
            let d = db::ResultsDb::open_existing(&db_path)?;
            let r = report::write_report(&d, &out, &response)?;
            println!(
                "study {}: {} of {} cases ({} failed); {response}:",
                r.study, r.cases, r.total_cases, r.failed
            );
            for (k, inf) in r.ranking.iter().enumerate() {
                println!(
                    "  {}. {:<32} eta² {:.3}  range of group means {:.3} mm",
                    k + 1,
                    inf.key,
                    inf.eta_squared,
                    inf.effect_range
                );
            }
            if let (Some(b), Some(w)) = (r.best, r.worst) {
                println!(
                    "  best case {} ({:.3} mm), worst case {} ({:.3} mm)",
                    b.0, b.1, w.0, w.1
                );
            }
            println!("wrote {}", out.join("report.md").display());
        }
    }
    Ok(())
}

/// `window`: open the viewer on a face scenario when a display is present (with this script).
fn run_scenario(
    scenario: Option<PathBuf>,
    out: PathBuf,
    controller: Option<ControllerKind>,
    log: Option<LogTarget>,
    window: Option<Option<PathBuf>>,
) -> Result<()> {
    let scenario = scenario.unwrap_or_else(facetwin::app::default_face_scenario);
    let face = facetwin::app::is_face_scenario(&scenario);
    if let (true, Some(script)) = (face, window) {
        if render::display_present() {
            let script = script
                .map(|p| render::read_script(&p))
                .transpose()
                .context("reading the script")?;
            let (source, camera, title) = face_source(&scenario, controller)?;
            let opts = render::WindowOptions {
                camera: Some(camera),
                script,
                title,
                ..Default::default()
            };
            match render::try_open_window(source, opts) {
                Ok(outcome) => {
                    println!(
                        "window closed after {} frames at t = {:.2} s",
                        outcome.frames, outcome.sim_time_s
                    );
                    if let Some(s) = &outcome.summary {
                        println!("{s}");
                    }
                    if let Some(json) = &outcome.metrics_json {
                        std::fs::create_dir_all(&out)
                            .with_context(|| format!("creating {}", out.display()))?;
                        let path = out.join("metrics.json");
                        std::fs::write(&path, json)
                            .with_context(|| format!("writing {}", path.display()))?;
                        eprintln!("wrote {}", path.display());
                    }
                    return Ok(());
                }
                Err(e) if e.is_no_display() => eprintln!("{e}; running headless"),
                Err(e) => return Err(e).context("viewer"),
            }
        }
    }
    let log = log.or_else(|| face.then(|| LogTarget::File(out.join("run.rrd"))));
    let outcome = facetwin::app::run_any(&scenario, &out, controller, log.as_ref())
        .with_context(|| format!("running {}", scenario.display()))?;
    if let Some(target) = &log {
        eprintln!("logged the run to {}", target.describe());
    }
    match outcome {
        facetwin::app::RunOutcome::Cylinders(m) => {
            println!("{}", serde_json::to_string_pretty(&m)?)
        }
        facetwin::app::RunOutcome::Face(m) => println!("{}", facetwin::face::report::summary(&m)),
    }
    eprintln!("wrote {}", out.display());
    Ok(())
}

fn bench_face(
    supports: usize,
    variant: &str,
    mode: &str,
    seconds: Option<f64>,
    friction_dir: Option<PathBuf>,
    json: bool,
) -> Result<()> {
    use facetwin::bench::{format_human, run_face_bench, FaceBenchConfig};
    let variant = variant.parse().context("--variant")?;
    let mode: facetwin::bench::RamMode = mode.parse().context("--mode")?;
    let dir = friction_dir.unwrap_or_else(facetwin::app::bench_friction_dir);
    let mut cfg = FaceBenchConfig::new(supports, variant, mode, dir);
    if let Some(s) = seconds {
        cfg.sim_seconds = s;
    }
    let report = run_face_bench(&cfg).context("bench face")?;
    if !json {
        println!("{}", format_human(&report));
    }
    println!("{}", serde_json::to_string(&report)?);
    Ok(())
}

fn bench_face_scaling(
    supports: Vec<usize>,
    sim_seconds: f64,
    scenario: Option<PathBuf>,
    json: bool,
) -> Result<()> {
    use facetwin::face::scaling::{format_scaling, run_face_scaling, FaceScalingConfig};
    let cfg = FaceScalingConfig {
        scenario: scenario.unwrap_or_else(facetwin::app::default_face_scenario),
        supports,
        sim_seconds,
    };
    let report = run_face_scaling(&cfg).context("bench face-scaling")?;
    if !json {
        println!("{}", format_scaling(&report));
    }
    println!("{}", serde_json::to_string(&report)?);
    Ok(())
}

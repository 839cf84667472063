//! The binary's command line: every subcommand and flag as clap parses them (a module of the
//! binary, not of the library). [`values`] checks the numbers a flag takes.

pub(crate) mod values;

use clap::{Args, Parser, Subcommand, ValueEnum};
use facetwin::backend::modbus::Fault;
use facetwin::bench::{FaceVariant, RamMode};
use facetwin::render::CameraSpec;
use facetwin::scenario::ControllerKind;
use facetwin::study::Shard;
use std::net::SocketAddr;
use std::path::PathBuf;
#[cfg(feature = "opcua")]
use values::parse_rate_hz;
use values::{
    parse_cpus, parse_frames, parse_jobs, parse_latency_ms, parse_msaa, parse_noise_m, parse_pace,
    parse_run_s, parse_segment_s, parse_shard, parse_shards, parse_size, parse_supports,
    parse_time_s,
};

#[derive(Parser)]
#[command(
    name = "facetwin",
    version,
    about = "Digital twin of a longwall face's hydraulic support group"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Option<Command>,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum ControllerArg {
    Pi,
    Roc,
    /// The ideal reference: the ROC's law on the twin's true state (simulation only).
    Ideal,
}

impl From<ControllerArg> for ControllerKind {
    fn from(c: ControllerArg) -> Self {
        match c {
            ControllerArg::Pi => ControllerKind::Pi,
            ControllerArg::Roc => ControllerKind::Roc,
            ControllerArg::Ideal => ControllerKind::Ideal,
        }
    }
}

/// `bench face --variant`: how the pans are held.
#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum VariantArg {
    /// Pans chained to each other, free on the floor.
    Free,
    /// Pans welded to the world.
    Held,
}

impl From<VariantArg> for FaceVariant {
    fn from(v: VariantArg) -> Self {
        match v {
            VariantArg::Free => FaceVariant::Free,
            VariantArg::Held => FaceVariant::Held,
        }
    }
}

/// `bench face --mode`: what drives the rams.
#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum ModeArg {
    /// Valve-controlled cylinder with the PI position loop.
    Hyd,
    /// A constant −3 kN on every ram.
    Const,
}

impl From<ModeArg> for RamMode {
    fn from(m: ModeArg) -> Self {
        match m {
            ModeArg::Hyd => RamMode::Hyd,
            ModeArg::Const => RamMode::Const,
        }
    }
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Run a scenario: a face scenario through the twin (default: the shipped 30-support face),
    /// a cylinder scenario on the standalone plant. Writes CSV and metrics.json into --out.
    Run(RunArgs),
    /// Run a face under PI and under ROC (same scenario and seed) and print their control
    /// figures side by side with the ratios; each run's outputs go to --out/pi and --out/roc.
    Compare {
        /// Face scenario (TOML); default assets/scenarios/face-30.toml.
        scenario: Option<PathBuf>,
        /// Output folder.
        #[arg(long, default_value = "out/compare")]
        out: PathBuf,
        /// Also run the ideal reference (the ROC's law on the twin's true state, the
        /// measured load fed in; `[controller.ideal]`) into --out/ideal: what any controller
        /// of this loop could reach.
        #[arg(long)]
        ideal: bool,
    },
    /// Reproduce the paper's results: six cases, plots, and a table beside the paper's figures.
    Paper {
        /// Output folder.
        #[arg(long, default_value = "out/paper")]
        out: PathBuf,
    },
    /// Serve a rig's Modbus TCP register map from a simulated rig (commissioning, CI).
    RigEmulator(RigEmulatorArgs),
    /// Run PI or ROC against a rig over Modbus TCP; without --arm it only reads and reports.
    Rig(RigArgs),
    /// Identify a cylinder model's parameters from a logged run (valve gains, dead band, lag,
    /// damping, friction, leakage, bulk modulus) and write calibration.toml for --calibration.
    Calibrate(CalibrateArgs),
    /// Render one frame of a face offscreen to a PNG (no display needed).
    Snapshot(SnapshotArgs),
    /// Open the interactive viewer (falls back to a snapshot when there is no display).
    View(ViewArgs),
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

#[derive(Args)]
pub(crate) struct RunArgs {
    /// Scenario file (TOML); default assets/scenarios/face-30.toml.
    pub(crate) scenario: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out/run")]
    pub(crate) out: PathBuf,
    /// Run without a window even if a display is present.
    #[arg(long)]
    pub(crate) headless: bool,
    /// Use this controller instead of the scenario's.
    #[arg(long, value_enum)]
    pub(crate) controller: Option<ControllerArg>,
    /// Also log the run to this rerun file (.rrd). A face run with neither --save nor
    /// --connect saves DIR/run.rrd.
    #[arg(long, value_name = "FILE", conflicts_with = "connect")]
    pub(crate) save: Option<PathBuf>,
    /// Also stream the run to a running rerun viewer (default 127.0.0.1:9876, or
    /// host:port, or a rerun+http://…/proxy URL).
    #[arg(long, value_name = "ADDR", num_args = 0..=1)]
    pub(crate) connect: Option<Option<String>>,
    /// Scripted viewer input for a windowed face run (see the renderer's script format).
    #[arg(long, value_name = "FILE")]
    pub(crate) script: Option<PathBuf>,
    /// Drive a cylinder scenario's cylinders on the rapier twin instead of the standalone
    /// plant: the rams of lowered supports of this face scenario (default face-30.toml).
    #[arg(long, value_name = "FACE", num_args = 0..=1)]
    pub(crate) twin: Option<Option<PathBuf>>,
    /// Which supports' rams the twin drives (comma-separated; default the middle ones).
    #[arg(long, value_name = "I,J,…", value_delimiter = ',', requires = "twin")]
    pub(crate) twin_supports: Vec<usize>,
    /// Overlay this calibration (from `facetwin calibrate`) on a cylinder scenario.
    #[arg(long, value_name = "FILE")]
    pub(crate) calibration: Option<PathBuf>,
    /// Hold a face run to this many simulated seconds per wall-clock second (1: real time),
    /// so that a client can follow it.
    #[arg(long, value_name = "FACTOR", value_parser = parse_pace)]
    pub(crate) pace: Option<f64>,
    #[cfg(feature = "opcua")]
    #[command(flatten)]
    pub(crate) opcua: OpcUaArgs,
}

/// Serving a face run over OPC UA (built with the `opcua` feature).
#[cfg(feature = "opcua")]
#[derive(Args, Clone)]
pub(crate) struct OpcUaArgs {
    /// Serve the running face over OPC UA on the Mining companion specifications at this
    /// endpoint (default opc.tcp://127.0.0.1:4840). A face run with it runs headless.
    #[arg(long, value_name = "URL", num_args = 0..=1,
          default_missing_value = facetwin::opcua::settings::DEFAULT_ENDPOINT)]
    pub(crate) opcua: Option<String>,
    /// Snapshots the server publishes per second of simulated time.
    #[arg(long, value_name = "HZ", default_value_t = 10.0, value_parser = parse_rate_hz)]
    pub(crate) opcua_rate_hz: f64,
    /// Require Basic256Sha256 and user names even on loopback (always required elsewhere).
    #[arg(long)]
    pub(crate) opcua_secure: bool,
    /// The users of a secured server: one `name:password` a line.
    #[arg(long, value_name = "FILE")]
    pub(crate) opcua_users: Option<PathBuf>,
    /// The server's PKI folder: its certificate (made on first start) and the trusted
    /// clients' (default $XDG_DATA_HOME/facetwin/opcua-pki or ~/.local/share/facetwin/opcua-pki).
    #[arg(long, value_name = "DIR")]
    pub(crate) opcua_pki: Option<PathBuf>,
}

#[cfg(feature = "opcua")]
impl OpcUaArgs {
    /// The server's settings, `None` without `--opcua`.
    pub(crate) fn settings(
        &self,
    ) -> Result<Option<facetwin::opcua::OpcUaSettings>, facetwin::opcua::OpcUaError> {
        let Some(url) = &self.opcua else {
            return Ok(None);
        };
        let mut s = facetwin::opcua::OpcUaSettings::new(url)?;
        s.rate_hz = self.opcua_rate_hz;
        s.secure = self.opcua_secure;
        s.users_file.clone_from(&self.opcua_users);
        if let Some(p) = &self.opcua_pki {
            s.pki_dir.clone_from(p);
        }
        Ok(Some(s))
    }
}

#[derive(Args)]
pub(crate) struct CalibrateArgs {
    /// The identification run's timeseries.csv (from `facetwin rig` or `facetwin run`).
    #[arg(long)]
    pub(crate) log: PathBuf,
    /// A second run's timeseries.csv to judge the fit on (default: the log's last quarter).
    #[arg(long)]
    pub(crate) held_out: Option<PathBuf>,
    /// The rig's channel map: without pressure channels, positions only are fitted.
    #[arg(long)]
    pub(crate) map: Option<PathBuf>,
    /// The nominal scenario: known parameters (areas, mass, volumes, supply), loads, start.
    #[arg(long, default_value = "assets/scenarios/paper-rig-real.toml")]
    pub(crate) scenario: PathBuf,
    /// Where to write the calibration (the plot goes beside it as <stem>_fit.png).
    #[arg(long, default_value = "calibration.toml")]
    pub(crate) out: PathBuf,
    /// Segment length of the output-error fit [s] (0.05 to 60).
    #[arg(long, default_value_t = 1.0, value_parser = parse_segment_s)]
    pub(crate) segment_s: f64,
}

#[derive(Args)]
pub(crate) struct RigEmulatorArgs {
    /// Channel map (TOML), e.g. assets/rig/paper-rig.toml.
    #[arg(long)]
    pub(crate) map: PathBuf,
    /// Address to listen on (loopback unless told otherwise).
    #[arg(long, default_value = "127.0.0.1:5020")]
    pub(crate) listen: SocketAddr,
    /// Scenario giving the plant, loads and sensor noise.
    #[arg(long, default_value = "assets/scenarios/paper-rig.toml")]
    pub(crate) scenario: PathBuf,
    /// Step the plant once per client cycle instead of on the clock.
    #[arg(long)]
    pub(crate) lockstep: bool,
    /// Uniform sensor noise amplitude [m] (0 = none, at most 0.01), instead of the
    /// scenario's.
    #[arg(long, value_parser = parse_noise_m)]
    pub(crate) noise_m: Option<f64>,
    /// Extra delay of every reply [ms] (0 to 5000).
    #[arg(long, default_value_t = 0.0, value_parser = parse_latency_ms)]
    pub(crate) latency_ms: f64,
    /// Fault to inject: drop@T[:D], delay@T:X[:D], freeze@T:CYLINDER, disconnect@T
    /// (times in seconds of plant time). Repeatable.
    #[arg(long = "fault")]
    pub(crate) faults: Vec<Fault>,
    /// Stop after this many seconds (default: at Ctrl-C; at most a day).
    #[arg(long, value_parser = parse_run_s)]
    pub(crate) duration_s: Option<f64>,
    /// Serve the rapier twin of this face scenario (default face-30.toml) instead of the
    /// standalone plant: the rams of lowered supports are the rig's cylinders.
    #[arg(long, value_name = "FACE", num_args = 0..=1)]
    pub(crate) twin: Option<Option<PathBuf>>,
    /// Which supports' rams the twin serves (comma-separated; default the middle ones).
    #[arg(long, value_name = "I,J,…", value_delimiter = ',', requires = "twin")]
    pub(crate) twin_supports: Vec<usize>,
    /// Overlay this calibration (from `facetwin calibrate`) on the emulated plant.
    #[arg(long, value_name = "FILE")]
    pub(crate) calibration: Option<PathBuf>,
}

#[derive(Args)]
pub(crate) struct RigArgs {
    /// Channel map (TOML).
    #[arg(long)]
    pub(crate) map: PathBuf,
    /// Scenario (controller, gains, reference, duration).
    #[arg(long)]
    pub(crate) scenario: PathBuf,
    /// Device address.
    #[arg(long, default_value = "127.0.0.1:5020")]
    pub(crate) connect: SocketAddr,
    /// Enable and write the valve outputs.
    #[arg(long)]
    pub(crate) arm: bool,
    /// Use this controller instead of the scenario's.
    #[arg(long, value_enum)]
    pub(crate) controller: Option<ControllerArg>,
    /// Run length [s] instead of the scenario's (at most a day).
    #[arg(long, value_parser = parse_run_s)]
    pub(crate) duration_s: Option<f64>,
    /// Output folder.
    #[arg(long, default_value = "out/rig")]
    pub(crate) out: PathBuf,
    /// Overlay this calibration (from `facetwin calibrate`) on the scenario: the controller's
    /// model.
    #[arg(long, value_name = "FILE")]
    pub(crate) calibration: Option<PathBuf>,
}

#[derive(Args)]
pub(crate) struct SnapshotArgs {
    /// Face scenario to simulate up to --at (default: a synthetic demo face).
    pub(crate) scenario: Option<PathBuf>,
    /// Draw a synthetic face of this many supports (1 to 300).
    #[arg(long, default_value_t = 30, value_parser = parse_supports)]
    pub(crate) demo_supports: usize,
    /// Simulated time of the frame, s (0 to a day).
    #[arg(long, default_value_t = 0.0, value_parser = parse_time_s)]
    pub(crate) at: f64,
    /// Output PNG.
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Image size, WIDTHxHEIGHT px (1 to 8192 a side).
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    pub(crate) size: (u32, u32),
    /// eye_x,eye_y,eye_z,target_x,target_y,target_z (m); default: the face's first view, an overview of the demo face.
    #[arg(long, value_parser = CameraSpec::parse, allow_hyphen_values = true)]
    pub(crate) camera: Option<CameraSpec>,
}

#[derive(Args)]
pub(crate) struct ViewArgs {
    /// Face scenario to simulate in the window (default: a synthetic demo face).
    pub(crate) scenario: Option<PathBuf>,
    /// Draw a synthetic face of this many supports (1 to 300).
    #[arg(long, default_value_t = 30, value_parser = parse_supports)]
    pub(crate) demo_supports: usize,
    /// Scripted input, one step per frame (see the renderer's script format).
    #[arg(long)]
    pub(crate) script: Option<PathBuf>,
    /// Window size, WIDTHxHEIGHT logical px (1 to 8192 a side).
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    pub(crate) size: (u32, u32),
    /// eye_x,eye_y,eye_z,target_x,target_y,target_z (m); default: the face's first view, an overview of the demo face.
    #[arg(long, value_parser = CameraSpec::parse, allow_hyphen_values = true)]
    pub(crate) camera: Option<CameraSpec>,
    /// Where the headless fallback writes its picture.
    #[arg(long, default_value = "out/view.png")]
    pub(crate) headless_out: PathBuf,
    #[cfg(feature = "opcua")]
    #[command(flatten)]
    pub(crate) opcua: OpcUaArgs,
    /// At most this many MSAA samples, 1 to 16 (default: 4 where supported).
    #[arg(long, value_parser = parse_msaa)]
    pub(crate) msaa: Option<u32>,
}

#[derive(Subcommand)]
pub(crate) enum StudyWhat {
    /// Run a study's cases in parallel into a results database; finished cases are skipped,
    /// so running it again resumes.
    Run(StudyRunArgs),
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
    Report(StudyReportArgs),
    /// Submit the study to Slurm: one array task per shard, each into its own database in
    /// --db-dir, and a job that merges them once every task has succeeded.
    Submit(StudySubmitArgs),
    /// Cases done, failed and left in each shard database of --db-dir, and in the merged one.
    Status {
        /// The folder of the shard databases (`study submit --db-dir`).
        #[arg(long)]
        db_dir: PathBuf,
    },
}

#[derive(Args)]
pub(crate) struct StudySubmitArgs {
    /// Study file (TOML), e.g. assets/studies/pi-vs-roc.toml.
    pub(crate) study: PathBuf,
    /// Folder of the shard databases, the merged one, the batch scripts and the job logs, on a
    /// file system every node sees (created if missing).
    #[arg(long)]
    pub(crate) db_dir: PathBuf,
    /// Shards N: the array's tasks (default 1; with --resume, the first submission's).
    #[arg(long, value_name = "N", value_parser = parse_shards)]
    pub(crate) shards: Option<u64>,
    /// Worker threads of each shard, and the CPUs its task asks for (--cpus-per-task).
    #[arg(long, default_value_t = 1, value_parser = parse_cpus)]
    pub(crate) jobs: usize,
    /// Slurm partition of the array and the merge (default: the cluster's default).
    #[arg(long)]
    pub(crate) partition: Option<String>,
    /// Time limit of each task and of the merge, as Slurm takes it (e.g. 02:00:00, 1-12:00).
    #[arg(long)]
    pub(crate) time: Option<String>,
    /// A further sbatch option for both scripts (repeat it), e.g. --sbatch-arg=--account=geo.
    #[arg(long = "sbatch-arg", value_name = "OPTION", allow_hyphen_values = true)]
    pub(crate) sbatch_args: Vec<String>,
    /// Print the batch scripts instead of submitting them.
    #[arg(long)]
    pub(crate) dry_run: bool,
    /// Resubmit the shards that are neither finished nor queued, with a new merge job, and
    /// cancel the merge jobs of earlier submissions.
    #[arg(long)]
    pub(crate) resume: bool,
}

#[derive(Args)]
pub(crate) struct StudyRunArgs {
    /// Study file (TOML), e.g. assets/studies/pi-vs-roc.toml.
    pub(crate) study: PathBuf,
    /// Results database (SQLite; created if missing).
    #[arg(long)]
    pub(crate) db: PathBuf,
    /// Run only shard K of N (cases whose id mod N is K − 1), e.g.
    /// $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT.
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    pub(crate) shard: Option<Shard>,
    /// Worker threads, up to 1024 (default 0: every core).
    #[arg(long, default_value_t = 0, value_parser = parse_jobs)]
    pub(crate) jobs: usize,
    /// No progress bar.
    #[arg(long)]
    pub(crate) quiet: bool,
}

#[derive(Args)]
pub(crate) struct StudyReportArgs {
    /// Results database.
    #[arg(long)]
    pub(crate) db: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out/study-report")]
    pub(crate) out: PathBuf,
    /// Response to analyse (a case metric column).
    #[arg(long, default_value = "conveyor_lsq_max_mm")]
    pub(crate) response: String,
}

#[derive(Subcommand)]
pub(crate) enum BenchWhat {
    /// The engine-neutral benchmark face of bench/SCENE.md (boxes and joints, no URDF).
    Face(BenchFaceArgs),
    /// The face twin's cost against the length of the face: the default face scenario built
    /// with each N supports and stepped for the same simulated time (build timed apart).
    FaceScaling(BenchFaceScalingArgs),
    /// One full advance cycle of the default face (or another face scenario) with N supports:
    /// wall and simulated time, supports simulated, the wall time by phase, peak memory.
    FaceCycle(BenchFaceCycleArgs),
    /// The 200 Hz rig loop over loopback Modbus TCP against the emulator: period jitter and
    /// read→write latency.
    Rig(BenchRigArgs),
    /// Offscreen frame times of the renderer on a synthetic face (or a face scenario's twin).
    Render(BenchRenderArgs),
}

#[derive(Args)]
pub(crate) struct BenchFaceArgs {
    /// Number of supports (1 to 300).
    #[arg(long, default_value_t = 10, value_parser = parse_supports)]
    pub(crate) supports: usize,
    /// How the pans are held.
    #[arg(long, value_enum, default_value_t = VariantArg::Held)]
    pub(crate) variant: VariantArg,
    /// What drives the rams.
    #[arg(long, value_enum, default_value_t = ModeArg::Hyd)]
    pub(crate) mode: ModeArg,
    /// Simulated seconds (default 7 for hyd, 2 for const; at most a day).
    #[arg(long, value_parser = parse_run_s)]
    pub(crate) seconds: Option<f64>,
    /// Folder with friction_N{N}.txt (default: assets/bench).
    #[arg(long)]
    pub(crate) friction_dir: Option<PathBuf>,
    /// Print only the JSON line.
    #[arg(long)]
    pub(crate) json: bool,
}

#[derive(Args)]
pub(crate) struct BenchFaceScalingArgs {
    /// Face lengths, comma-separated (each 1 to 300).
    #[arg(long, value_delimiter = ',', default_value = "30,300", value_parser = parse_supports)]
    pub(crate) supports: Vec<usize>,
    /// Simulated seconds per face (at most a day).
    #[arg(long, default_value_t = 30.0, value_parser = parse_run_s)]
    pub(crate) seconds: f64,
    /// Face scenario to start from (default: the shipped face-30.toml).
    #[arg(long)]
    pub(crate) scenario: Option<PathBuf>,
    /// Print only the JSON line.
    #[arg(long)]
    pub(crate) json: bool,
}

#[derive(Args)]
pub(crate) struct BenchFaceCycleArgs {
    /// Supports on the face (1 to 300; default: the scenario's own). Another number than the
    /// scenario's raises its time limit to at least 300 s + 20 s per support.
    #[arg(long, value_parser = parse_supports)]
    pub(crate) supports: Option<usize>,
    /// Face scenario (default: the shipped face-30.toml).
    #[arg(long)]
    pub(crate) scenario: Option<PathBuf>,
    /// Output folder (the run's CSVs, and run.rrd with --log).
    #[arg(long, default_value = "out/bench-face-cycle")]
    pub(crate) out: PathBuf,
    /// Also write the rerun log (DIR/run.rrd).
    #[arg(long)]
    pub(crate) log: bool,
    /// Print only the JSON line.
    #[arg(long)]
    pub(crate) json: bool,
}

#[derive(Args)]
pub(crate) struct BenchRigArgs {
    /// Channel map (TOML).
    #[arg(long, default_value = "assets/rig/paper-rig.toml")]
    pub(crate) map: PathBuf,
    /// Scenario for the controllers and the emulated plant.
    #[arg(long, default_value = "assets/scenarios/paper-rig.toml")]
    pub(crate) scenario: PathBuf,
    /// How long to run [s] (at most a day).
    #[arg(long, default_value_t = 10.0, value_parser = parse_run_s)]
    pub(crate) duration_s: f64,
}

#[derive(Args)]
pub(crate) struct BenchRenderArgs {
    /// Supports on the face (1 to 300).
    #[arg(long, default_value_t = 150, value_parser = parse_supports)]
    pub(crate) supports: usize,
    /// Time the twin of this face scenario instead (with `supports` overriding its count):
    /// each frame steps the simulation by 1/60 s and draws it.
    #[arg(long)]
    pub(crate) scenario: Option<PathBuf>,
    /// Frames timed (1 to 100000).
    #[arg(long, default_value_t = 120, value_parser = parse_frames)]
    pub(crate) frames: usize,
    /// Frame size, WIDTHxHEIGHT px.
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    pub(crate) size: (u32, u32),
    /// At most this many MSAA samples, 1 to 16 (default: 4 where supported).
    #[arg(long, value_parser = parse_msaa)]
    pub(crate) msaa: Option<u32>,
}

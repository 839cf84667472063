//! The `facetwin` binary: parses the command line ([`cli`]), calls [`facetwin::app`] and prints
//! what it returns.

mod cli;

use anyhow::{Context, Result};
use clap::Parser;
use cli::{
    BenchFaceArgs, BenchWhat, CalibrateArgs, Cli, Command, RigArgs, RigEmulatorArgs, RunArgs,
    SnapshotArgs, StudyReportArgs, StudySubmitArgs, StudyWhat, ViewArgs,
};
use facetwin::app::{self, rig, view::Viewer};
use facetwin::recording_log::LogTarget;
use facetwin::render;
use facetwin::scenario::ControllerKind;
use std::path::PathBuf;
use std::process::ExitCode;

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

/// Send the library's diagnostics (and those of its dependencies) to stderr, filtered by
/// `RUST_LOG` (e.g. `RUST_LOG=facetwin=debug`); warnings and errors only when it is unset.
fn init_tracing() {
    use tracing_subscriber::EnvFilter;
    let filter = match std::env::var("RUST_LOG") {
        Ok(text) => EnvFilter::try_new(&text).unwrap_or_else(|e| {
            eprintln!("warning: RUST_LOG={text:?} is not a filter ({e}); showing warnings");
            EnvFilter::new("warn")
        }),
        Err(_) => EnvFilter::new("warn"),
    };
    // Fails only when a subscriber is already installed; the first one then stays.
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    init_tracing();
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
        Some(Command::Run(args)) => run_command(args),
        None => run_scenario(
            None,
            PathBuf::from("out/run"),
            None,
            None,
            Some(None),
            None,
            &app::run::FaceRunOptions::default(),
        ),
        Some(Command::Compare {
            scenario,
            out,
            ideal,
        }) => compare(scenario, &out, ideal),
        Some(Command::Paper { out }) => paper(&out),
        Some(Command::RigEmulator(args)) => rig_emulator(args),
        Some(Command::Rig(args)) => rig(args),
        Some(Command::Calibrate(args)) => calibrate(&args),
        Some(Command::Snapshot(args)) => snapshot(&args),
        Some(Command::View(args)) => view(&args),
        Some(Command::Bench { what }) => bench(what),
        Some(Command::Study { what }) => study(what),
    }
}

/// `facetwin compare`.
fn compare(scenario: Option<PathBuf>, out: &std::path::Path, ideal: bool) -> Result<()> {
    let scenario = scenario.unwrap_or_else(app::default_face_scenario);
    let runs = app::run::compare_face(&scenario, out, ideal)
        .with_context(|| format!("comparing PI and ROC on {}", scenario.display()))?;
    print!(
        "{}",
        facetwin::face::report::comparison(&runs.pi, &runs.roc, runs.ideal.as_ref())
    );
    let d = out.display();
    match runs.ideal {
        Some(_) => println!("outputs: {d}/pi, {d}/roc, {d}/ideal"),
        None => println!("outputs: {d}/pi, {d}/roc"),
    }
    Ok(())
}

/// `facetwin run`.
fn run_command(args: RunArgs) -> Result<()> {
    let log = args
        .save
        .map(LogTarget::File)
        .or(args.connect.map(LogTarget::Connect));
    let controller = args.controller.map(Into::into);
    if let Some(face) = args.twin {
        anyhow::ensure!(
            args.pace.is_none(),
            "--pace holds a face run to the clock, not a --twin run"
        );
        #[cfg(feature = "opcua")]
        anyhow::ensure!(
            args.opcua.opcua.is_none(),
            "--opcua serves a face run, not a --twin run"
        );
        let scenario = args.scenario.context("--twin needs a cylinder scenario")?;
        let face = face.unwrap_or_else(app::default_face_scenario);
        let m = app::run::run_scenario_on_twin(
            &scenario,
            &face,
            &args.twin_supports,
            &args.out,
            controller,
            log.as_ref(),
            args.calibration.as_deref(),
        )
        .with_context(|| {
            format!(
                "running {} on the {} twin",
                scenario.display(),
                face.display()
            )
        })?;
        println!("{}", serde_json::to_string_pretty(&m)?);
        eprintln!("wrote {}", args.out.display());
        return Ok(());
    }
    let options = app::run::FaceRunOptions {
        pace: args.pace,
        #[cfg(feature = "opcua")]
        opcua: args.opcua.settings()?,
    };
    #[cfg(feature = "opcua")]
    let served = options.opcua.is_some();
    #[cfg(feature = "opcua")]
    if let Some(s) = &options.opcua {
        let security = if s.requires_security() {
            "Basic256Sha256, user names and passwords"
        } else {
            "security None on loopback"
        };
        eprintln!("OPC UA endpoint {} ({security})", s.url);
    }
    #[cfg(not(feature = "opcua"))]
    let served = false;
    // A face run opens the window when a display is present, unless told to run headless,
    // asked for a rerun log (which the headless run writes) or served over OPC UA.
    let window = (!args.headless && log.is_none() && !served).then_some(args.script);
    run_scenario(
        args.scenario,
        args.out,
        controller,
        log,
        window,
        args.calibration,
        &options,
    )
}

/// `window`: open the viewer on a face scenario when a display is present (with this script).
fn run_scenario(
    scenario: Option<PathBuf>,
    out: PathBuf,
    controller: Option<ControllerKind>,
    log: Option<LogTarget>,
    window: Option<Option<PathBuf>>,
    calibration: Option<PathBuf>,
    options: &app::run::FaceRunOptions,
) -> Result<()> {
    let scenario = scenario.unwrap_or_else(app::default_face_scenario);
    let face = app::run::is_face_scenario(&scenario);
    anyhow::ensure!(
        face || options.pace.is_none(),
        "--pace holds a face run to the clock; {} is a cylinder scenario",
        scenario.display()
    );
    #[cfg(feature = "opcua")]
    anyhow::ensure!(
        face || options.opcua.is_none(),
        "--opcua serves a face run; {} is a cylinder scenario",
        scenario.display()
    );
    if let Some(c) = calibration {
        anyhow::ensure!(
            !face,
            "--calibration overlays a cylinder scenario, not a face"
        );
        let m = app::run::run_calibrated(&scenario, Some(&c), &out, controller, log.as_ref())
            .with_context(|| format!("running {} with {}", scenario.display(), c.display()))?;
        println!("{}", serde_json::to_string_pretty(&m)?);
        eprintln!("wrote {}", out.display());
        return Ok(());
    }
    if let (true, Some(script)) = (face, window) {
        match app::view::face_window(&scenario, controller, script.as_deref())? {
            Some(Viewer::Closed(outcome)) => return print_window_run(&outcome, &out),
            Some(Viewer::NoDisplay(e)) => eprintln!("{e}; running headless"),
            None => {}
        }
    }
    let log = app::run::headless_log(face, &out, log);
    let outcome = app::run::run_any(&scenario, &out, controller, log.as_ref(), options)
        .with_context(|| format!("running {}", scenario.display()))?;
    if let Some(target) = &log {
        eprintln!("logged the run to {}", target.describe());
    }
    match outcome {
        app::run::RunOutcome::Cylinders(m) => println!("{}", serde_json::to_string_pretty(&m)?),
        app::run::RunOutcome::Face(m) => println!("{}", facetwin::face::report::summary(&m)),
    }
    eprintln!("wrote {}", out.display());
    Ok(())
}

/// The script steps the window applied, one line each, and the frames it presented.
fn print_script_log(outcome: &render::WindowOutcome) {
    for line in &outcome.script_log {
        println!("{line}");
    }
    println!("frames: {}", outcome.frames);
}

/// What a face run in the window did, and its results in `out/metrics.json`.
fn print_window_run(outcome: &render::WindowOutcome, out: &std::path::Path) -> Result<()> {
    print_script_log(outcome);
    println!(
        "window closed after {} frames at t = {:.2} s",
        outcome.frames, outcome.sim_time_s
    );
    if let Some(s) = &outcome.summary {
        println!("{s}");
    }
    if let Some(json) = &outcome.metrics_json {
        let path = app::view::write_window_metrics(out, json)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// `facetwin paper`.
fn paper(out: &std::path::Path) -> Result<()> {
    let (_, summary) = app::run::run_paper(out).context("paper reproduction")?;
    println!("{summary}");
    eprintln!("wrote {}", out.display());
    Ok(())
}

/// `facetwin rig-emulator`.
fn rig_emulator(args: RigEmulatorArgs) -> Result<()> {
    let opts = rig::EmulatorOptions {
        map: args.map,
        scenario: args.scenario,
        listen: args.listen,
        lockstep: args.lockstep,
        noise_m: args.noise_m,
        latency_s: args.latency_ms * 1e-3,
        faults: args.faults,
        duration_s: args.duration_s,
        twin: args
            .twin
            .map(|f| f.unwrap_or_else(app::default_face_scenario)),
        twin_supports: args.twin_supports,
        calibration: args.calibration,
    };
    rig::run_emulator(&opts, |addr| {
        eprintln!("rig emulator serving {} on {addr}", opts.map.display());
    })
    .context("rig emulator")
}

/// `facetwin rig`.
fn rig(args: RigArgs) -> Result<()> {
    let opts = rig::RigOptions {
        map: args.map,
        scenario: args.scenario,
        connect: args.connect,
        arm: args.arm,
        controller: args.controller.map(Into::into),
        duration_s: args.duration_s,
        out: args.out,
        ctrl_c: true,
        calibration: args.calibration,
    };
    if !opts.arm {
        eprintln!("not armed: reading and reporting only, no outputs written");
    }
    let report = rig::run_rig(&opts).context("rig run")?;
    println!("{}", serde_json::to_string_pretty(&report.metrics)?);
    println!("{}", report.timing.to_text());
    eprintln!("wrote {}", opts.out.display());
    Ok(())
}

/// `facetwin calibrate`.
fn calibrate(args: &CalibrateArgs) -> Result<()> {
    let opts = facetwin::calibrate::CalibrateOptions {
        log: args.log.clone(),
        held_out: args.held_out.clone(),
        map: args.map.clone(),
        scenario: args.scenario.clone(),
        out: args.out.clone(),
        segment_s: args.segment_s,
    };
    let id = facetwin::calibrate::calibrate(&opts)
        .with_context(|| format!("calibrating from {}", args.log.display()))?;
    print!("{}", id.to_text());
    eprintln!(
        "wrote {} and {}",
        args.out.display(),
        facetwin::calibrate::plot_path(&args.out).display()
    );
    Ok(())
}

/// `facetwin snapshot`.
fn snapshot(args: &SnapshotArgs) -> Result<()> {
    app::view::snapshot(
        args.scenario.as_deref(),
        args.demo_supports,
        args.at,
        args.size,
        args.camera,
        &args.out,
    )?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
}

/// `facetwin view`, falling back to a picture at `--headless-out` without a display.
fn view(args: &ViewArgs) -> Result<()> {
    let opts = app::view::ViewOptions {
        scenario: args.scenario.as_deref(),
        demo_supports: args.demo_supports,
        script: args.script.as_deref(),
        size: args.size,
        camera: args.camera,
        max_msaa_samples: args.msaa,
        #[cfg(feature = "opcua")]
        opcua: args.opcua.settings()?,
    };
    match app::view::view(&opts)? {
        Viewer::Closed(outcome) => {
            print_script_log(&outcome);
            println!(
                "window closed after {} frames, {} script steps, selected {:?}, t = {:.2} s",
                outcome.frames, outcome.actions_applied, outcome.selected, outcome.sim_time_s
            );
        }
        Viewer::NoDisplay(e) => {
            eprintln!("{e}; rendering headless to {}", args.headless_out.display());
            app::view::snapshot(
                opts.scenario,
                opts.demo_supports,
                0.0,
                opts.size,
                opts.camera,
                &args.headless_out,
            )?;
        }
    }
    Ok(())
}

/// `facetwin bench …`.
fn bench(what: BenchWhat) -> Result<()> {
    match what {
        BenchWhat::Face(args) => bench_face(args),
        BenchWhat::FaceScaling(args) => {
            let report = app::bench::bench_face_scaling(args.supports, args.seconds, args.scenario)
                .context("bench face-scaling")?;
            if !args.json {
                println!("{}", facetwin::face::scaling::format_scaling(&report));
            }
            println!("{}", serde_json::to_string(&report)?);
            Ok(())
        }
        BenchWhat::FaceCycle(args) => {
            let opts = app::bench::BenchFaceCycleOptions {
                supports: args.supports,
                scenario: args.scenario,
                out: args.out,
                log: args.log,
            };
            let report = app::bench::bench_face_cycle(&opts).context("bench face-cycle")?;
            if !args.json {
                println!("{}", app::bench::format_face_cycle(&report));
            }
            println!("{}", serde_json::to_string(&report)?);
            Ok(())
        }
        BenchWhat::Rig(args) => {
            let opts = rig::BenchRigOptions {
                map: args.map,
                scenario: args.scenario,
                duration_s: args.duration_s,
            };
            let t = rig::bench_rig(&opts).context("bench rig")?;
            println!("{}", t.to_text());
            Ok(())
        }
        BenchWhat::Render(args) => {
            let opts = app::bench::BenchRenderOptions {
                supports: args.supports,
                scenario: args.scenario,
                frames: args.frames,
                size: args.size,
                max_msaa_samples: args.msaa,
            };
            let (times, what) = app::bench::bench_render(&opts)?;
            println!(
                "bench render: {} supports ({what}) at {}x{}: {times}",
                opts.supports, opts.size.0, opts.size.1
            );
            Ok(())
        }
    }
}

/// `facetwin bench face`.
fn bench_face(args: BenchFaceArgs) -> Result<()> {
    let opts = app::bench::BenchFaceOptions {
        supports: args.supports,
        variant: args.variant.into(),
        mode: args.mode.into(),
        seconds: args.seconds,
        friction_dir: args.friction_dir,
    };
    let report = app::bench::bench_face(&opts).context("bench face")?;
    if !args.json {
        println!("{}", facetwin::bench::format_human(&report));
    }
    println!("{}", serde_json::to_string(&report)?);
    Ok(())
}

/// `facetwin study …`.
fn study(what: StudyWhat) -> Result<()> {
    match what {
        StudyWhat::Run(args) => {
            let run = app::study::run(&args.study, &args.db, args.shard, args.jobs, !args.quiet)?;
            let r = &run.summary;
            println!(
                "study {}: {} cases, shard {}/{} holds {}: {} already done, {} run ({} failed) in {:.1} s ({:.1} cases/min, {:.1} s of case time)",
                run.study.name,
                r.total,
                run.shard.index,
                run.shard.count,
                r.in_shard,
                r.skipped,
                r.ran,
                r.failed,
                r.wall_secs,
                r.cases_per_minute(),
                r.case_secs
            );
            println!("results in {}", args.db.display());
        }
        StudyWhat::Merge { inputs, into } => {
            let held = app::study::merge(&inputs, &into, |input, n| {
                println!("{}: {n} cases merged", input.display());
            })?;
            println!("{} holds {held} cases", into.display());
        }
        StudyWhat::Export { db, csv } => {
            let n = app::study::export(&db, &csv)?;
            println!("wrote {} ({n} cases)", csv.display());
        }
        StudyWhat::Report(args) => study_report(&args)?,
        StudyWhat::Submit(args) => study_submit(args)?,
        StudyWhat::Status { db_dir } => study_status(&db_dir)?,
    }
    Ok(())
}

/// `facetwin study submit`: the job ids printed (with `--dry-run`, the batch scripts).
fn study_submit(args: StudySubmitArgs) -> Result<()> {
    let opts = app::study::SubmitOptions {
        shards: args.shards,
        jobs: args.jobs,
        partition: args.partition,
        time: args.time,
        sbatch_args: args.sbatch_args,
        dry_run: args.dry_run,
        resume: args.resume,
    };
    let s = app::study::submit(&args.study, &args.db_dir, &opts)?;
    let tasks = |t: &[u64]| t.iter().map(u64::to_string).collect::<Vec<_>>().join(" ");
    if s.already_merged {
        println!(
            "study {}: {} holds every case already; nothing to submit",
            s.study.name,
            facetwin::study::shards::merged_db(&args.db_dir).display()
        );
        return Ok(());
    }
    if args.dry_run {
        if let Some(script) = &s.array_script {
            println!(
                "# --- array: shards {} of {} ---",
                tasks(&s.tasks),
                s.shards
            );
            print!("{script}");
        }
        println!("# --- merge ---");
        print!("{}", s.merge_script);
        if !s.cancelled.is_empty() {
            println!(
                "# --- would cancel merge job(s) {} ---",
                s.cancelled.join(" ")
            );
        }
        return Ok(());
    }
    println!("study {}: {} shards", s.study.name, s.shards);
    if !s.cancelled.is_empty() {
        println!("cancelled merge job {}", s.cancelled.join(" "));
    }
    if let Some(id) = &s.array_job {
        println!("array job {id}: shards {}", tasks(&s.tasks));
    }
    if !s.still_queued.is_empty() {
        println!("still queued: {}", s.still_queued.join(" "));
    }
    if let Some(id) = &s.merge_job {
        println!("merge job {id}");
    }
    println!(
        "watch it with: facetwin study status --db-dir {}",
        args.db_dir.display()
    );
    Ok(())
}

/// `facetwin study status`: one line per shard database and one for the merged one.
fn study_status(db_dir: &std::path::Path) -> Result<()> {
    let p = app::study::status(db_dir)?;
    println!(
        "study {} (fingerprint {}): {} cases in {} shards",
        p.study,
        p.study_hash,
        p.total_cases,
        p.shards.len()
    );
    println!(
        "{:<10} {:>8} {:>8} {:>8}  database",
        "shard", "done", "failed", "left"
    );
    for (shard, d) in &p.shards {
        println!(
            "{:<10} {:>8} {:>8} {:>8}  {}{}",
            format!("{}/{}", shard.index, shard.count),
            d.done(),
            d.failed(),
            d.left(),
            d.db.display(),
            if d.exists { "" } else { " (not started)" }
        );
    }
    let (done, failed, left) = p.shard_totals();
    println!("{:<10} {done:>8} {failed:>8} {left:>8}", "shards");
    let m = &p.merged;
    println!(
        "{:<10} {:>8} {:>8} {:>8}  {}{}",
        "merged",
        m.done(),
        m.failed(),
        m.left(),
        m.db.display(),
        if m.exists { "" } else { " (not merged yet)" }
    );
    Ok(())
}

/// `facetwin study report`: the ranking of the parameters printed, the report written.
fn study_report(args: &StudyReportArgs) -> Result<()> {
    let response = &args.response;
    let r = app::study::report(&args.db, &args.out, response)?;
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
    println!("wrote {}", args.out.join("report.md").display());
    Ok(())
}

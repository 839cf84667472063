//! Face-straightness what-if studies: a base face scenario, axes to vary (grid, random or
//! Latin-hypercube samples, replicate seeds), every case run in parallel and stored in SQLite
//! one transaction per case, so a study resumes where it stopped, splits into shards for a
//! batch scheduler, merges back, exports to CSV and reports with plots.
//!
//! - [`file`]: the study file and its validation;
//! - [`design`]: which parameter values each case gets;
//! - [`case`]: one case through the face twin;
//! - [`case_metrics`]: the figures of a case, one database column each;
//! - [`db`]: the results database (schema in `docs/studies.md`);
//! - [`shards`]: a folder of shard databases, their names and how far each has got;
//! - [`slurm`]: the shards as a Slurm job array and the job that merges them;
//! - [`report`]: Markdown / HTML report with plots.

pub mod case;
pub mod case_metrics;
pub mod db;
pub mod design;
pub mod file;
pub mod report;
pub mod shards;
pub mod slurm;

pub use case::{run_case, CaseResult};
pub use file::{Axis, AxisRange, Method, Study};

use serde::Serialize;
use std::path::{Path, PathBuf};

/// Why a study command failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// A file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// TOML syntax, a wrong type or an unknown key (the message has line and column).
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// A study setting out of range.
    #[error("{path}: `{key}` {message}")]
    Invalid {
        /// The study file.
        path: PathBuf,
        /// Dotted key.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A case's scenario is not a valid face scenario.
    #[error("{path}: case {case} ({params}) is not a valid face scenario: {source}")]
    Case {
        /// The study file.
        path: PathBuf,
        /// Case id.
        case: u64,
        /// Its parameters.
        params: String,
        /// What the face scenario said.
        source: Box<crate::scenario::ScenarioError>,
    },
    /// A case's value does not fit its key (wrong type, unknown key).
    #[error("{path}: case {case} ({params}): {message}")]
    CaseValue {
        /// The study file.
        path: PathBuf,
        /// Case id.
        case: u64,
        /// Its parameters.
        params: String,
        /// What the scenario parser said.
        message: String,
    },
    /// The results database.
    #[error("{path}: {message}")]
    Db {
        /// The database file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A database written by a newer facetwin (a layout version this one does not know).
    #[error(
        "{path}: written by a newer facetwin (database schema version {found}; facetwin {} \
         reads versions up to {supported}): open it with that facetwin",
        db::FACETWIN_VERSION
    )]
    NewerDatabase {
        /// The database file.
        path: PathBuf,
        /// Its `PRAGMA user_version`.
        found: i64,
        /// The newest this facetwin reads ([`db::SCHEMA_VERSION`]).
        supported: i64,
    },
    /// Resuming a study whose results another facetwin version wrote.
    #[error(
        "{path}: holds results of facetwin {stored}, this is facetwin {running}: resuming would \
         mix the results of two builds; resume with facetwin {stored} or use a new --db"
    )]
    OtherBuild {
        /// The database file.
        path: PathBuf,
        /// The version that wrote it (`meta.facetwin_version`).
        stored: String,
        /// This facetwin's version.
        running: String,
    },
    /// Storing a case failed: `study run` stopped there, starting no further case; the cases
    /// stored before are kept.
    #[error(
        "{source}; the run stopped: {stored} cases stored by this run, {not_started} not started"
    )]
    Stopped {
        /// The write error.
        source: Box<StudyError>,
        /// Cases this run stored before the error.
        stored: usize,
        /// Pending cases that never started.
        not_started: usize,
    },
    /// A `--shard` that is not K/N with 1 ≤ K ≤ N.
    #[error("--shard {0}: must be K/N with 1 ≤ K ≤ N (e.g. 3/8)")]
    Shard(String),
    /// A report or export file could not be written.
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// Submitting to Slurm, or the folder of a submitted study.
    #[error(transparent)]
    Slurm(#[from] slurm::SlurmError),
}

/// One case: a design point with one replicate seed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Case {
    /// Id, unique in the study: point × replicates + replicate.
    pub id: u64,
    /// Design point.
    pub point: u64,
    /// Replicate.
    pub replicate: u64,
    /// Scenario seed (floor friction, sensor noise, disturbance phases).
    pub seed: u64,
    /// Axis key → value.
    pub params: Vec<(String, toml::Value)>,
}

impl Case {
    /// `key = value, …, seed = s`.
    pub fn describe(&self) -> String {
        let mut parts: Vec<String> = self
            .params
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        parts.push(format!("seed = {}", self.seed));
        parts.join(", ")
    }
}

/// Shard K of N: the cases whose id mod N is K − 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K, from 1.
    pub index: u64,
    /// N.
    pub count: u64,
}

impl Shard {
    /// Every case.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Parse `K/N`.
    pub fn parse(text: &str) -> Result<Self, StudyError> {
        let bad = || StudyError::Shard(text.to_string());
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let index: u64 = k.trim().parse().map_err(|_| bad())?;
        let count: u64 = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index == 0 || index > count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }

    /// Whether case `id` is in this shard.
    pub fn contains(&self, id: u64) -> bool {
        id % self.count == self.index - 1
    }

    /// How many of the ids 0 … `total` − 1 of a study of `total` cases are in this shard.
    pub fn size(&self, total: u64) -> u64 {
        if total < self.index {
            0
        } else {
            (total - self.index) / self.count + 1
        }
    }
}

/// What `study run` did.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// Cases in the study.
    pub total: usize,
    /// Cases in this shard.
    pub in_shard: usize,
    /// Already in the database when the run started.
    pub skipped: usize,
    /// Run now.
    pub ran: usize,
    /// Of those, how many failed (diverged or did not finish their cycles).
    pub failed: usize,
    /// Wall time of the run [s].
    pub wall_secs: f64,
    /// Sum of the cases' own wall times [s].
    pub case_secs: f64,
}

impl RunSummary {
    /// Cases per minute of wall time.
    pub fn cases_per_minute(&self) -> f64 {
        if self.wall_secs > 0.0 {
            self.ran as f64 * 60.0 / self.wall_secs
        } else {
            0.0
        }
    }
}

/// Options of `study run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Which cases.
    pub shard: Shard,
    /// Worker threads (0 = every core).
    pub jobs: usize,
    /// Show a progress bar (on a terminal).
    pub progress: bool,
}

/// Run every case of `study` in `shard` that `db_path` does not hold yet, in parallel, storing
/// each as it finishes (one transaction per case). A write error stops the run at once: no
/// further case starts, those in flight are dropped, and [`StudyError::Stopped`] says how many
/// were stored.
pub fn run(study: &Study, db_path: &Path, opts: &RunOptions) -> Result<RunSummary, StudyError> {
    use rayon::prelude::*;
    let start = std::time::Instant::now();
    let cases = design::cases(study);
    let mut db = db::ResultsDb::open(db_path)?;
    db.bind_study(study, &cases)?;
    let done = db.finished_ids()?;
    let in_shard: Vec<&Case> = cases.iter().filter(|c| opts.shard.contains(c.id)).collect();
    let pending: Vec<&Case> = in_shard
        .iter()
        .copied()
        .filter(|c| !done.contains(&c.id))
        .collect();
    let mut summary = RunSummary {
        total: cases.len(),
        in_shard: in_shard.len(),
        skipped: in_shard.len() - pending.len(),
        ran: 0,
        failed: 0,
        wall_secs: 0.0,
        case_secs: 0.0,
    };
    let bar = progress_bar(pending.len() as u64, opts.progress);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs)
        .thread_name(|i| format!("study-{i}"))
        .build()
        .map_err(|e| StudyError::Db {
            path: db_path.to_path_buf(),
            message: format!("cannot start the worker threads: {e}"),
        })?;
    let (tx, rx) = std::sync::mpsc::channel::<CaseResult>();
    // Set on a write error: workers start no further case.
    let stop = std::sync::atomic::AtomicBool::new(false);
    let started = std::sync::atomic::AtomicUsize::new(0);
    let mut write_error = None;
    let mut stored = 0;
    std::thread::scope(|scope| {
        let (pending, stop, started) = (&pending, &stop, &started);
        scope.spawn(move || {
            pool.install(|| {
                pending.par_iter().for_each_with(tx, |tx, case| {
                    use std::sync::atomic::Ordering;
                    if stop.load(Ordering::SeqCst) {
                        return;
                    }
                    started.fetch_add(1, Ordering::SeqCst);
                    // The receiver only goes away when writing failed: stop quietly then.
                    let _ = tx.send(run_case(study, case));
                })
            })
        });
        for result in rx {
            summary.ran += 1;
            summary.case_secs += result.wall_secs;
            if !result.ok() {
                summary.failed += 1;
                bar.println(format!(
                    "case {} ({}) failed: {}",
                    result.case.id,
                    result.case.describe(),
                    result.failure().unwrap_or_default()
                ));
            }
            bar.inc(1);
            if let Err(e) = db.insert(&result) {
                stop.store(true, std::sync::atomic::Ordering::SeqCst);
                write_error = Some(e);
                break; // drops the receiver: results still in flight are not stored
            }
            stored += 1;
        }
    });
    bar.finish_and_clear();
    summary.wall_secs = start.elapsed().as_secs_f64();
    match write_error {
        Some(e) => Err(StudyError::Stopped {
            source: Box::new(e),
            stored,
            not_started: pending.len() - started.into_inner(),
        }),
        None => Ok(summary),
    }
}

fn progress_bar(len: u64, show: bool) -> indicatif::ProgressBar {
    use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
    let bar = ProgressBar::with_draw_target(
        Some(len),
        if show {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    if let Ok(style) = ProgressStyle::with_template(
        "{bar:40} {pos}/{len} cases  {per_sec}  elapsed {elapsed}  ETA {eta}",
    ) {
        bar.set_style(style);
    }
    bar.enable_steady_tick(std::time::Duration::from_millis(500));
    bar
}

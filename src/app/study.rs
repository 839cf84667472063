//! `facetwin study run`, `merge`, `export`, `report`, `submit` and `status`: what-if studies of
//! face straightness from their file to a results database (on this machine or as a Slurm job
//! array), and from the database to CSV and a report.

use crate::study::db::{self, ResultsDb};
use crate::study::report::{self, ReportSummary};
use crate::study::shards::{self, FolderProgress};
use crate::study::slurm::{
    array_script, merge_script, plan_resume, JobLog, ResumePlan, Slurm, SlurmError, Submission,
    SubmitSpec,
};
use crate::study::{self, RunOptions, RunSummary, Shard, Study, StudyError};
use std::path::{Path, PathBuf};

/// What `facetwin study run` ran.
#[derive(Debug)]
pub struct StudyRun {
    /// The study.
    pub study: Study,
    /// The shard run.
    pub shard: Shard,
    /// How many cases ran, were skipped or failed, and how long it took.
    pub summary: RunSummary,
}

/// `facetwin study run`: the cases of `file` in shard `shard` (default all) on `jobs`
/// threads (0: every core) into the database `db`, skipping those already there.
pub fn run(
    file: &Path,
    db: &Path,
    shard: Option<Shard>,
    jobs: usize,
    progress: bool,
) -> Result<StudyRun, StudyError> {
    let study = Study::load(file)?;
    let shard = shard.unwrap_or(Shard::ALL);
    let opts = RunOptions {
        shard,
        jobs,
        progress,
    };
    let summary = study::run(&study, db, &opts)?;
    Ok(StudyRun {
        study,
        shard,
        summary,
    })
}

/// `facetwin study merge`: every case of `inputs` into `into`; `on_merged` hears how many
/// cases each input added. Returns how many cases `into` then holds.
pub fn merge(
    inputs: &[PathBuf],
    into: &Path,
    mut on_merged: impl FnMut(&Path, usize),
) -> Result<usize, StudyError> {
    let mut out = ResultsDb::open(into)?;
    for input in inputs {
        let n = out.merge_from(input)?;
        on_merged(input, n);
    }
    Ok(out.finished_ids()?.len())
}

/// `facetwin study export`: one CSV row per case of `db`; returns how many.
pub fn export(db: &Path, csv: &Path) -> Result<usize, StudyError> {
    db::export_csv(&ResultsDb::open_read_only(db)?, csv)
}

/// `facetwin study report`: `report.md`, `report.html` and plots of `response` into `out`.
pub fn report(db: &Path, out: &Path, response: &str) -> Result<ReportSummary, StudyError> {
    report::write_report(&ResultsDb::open_read_only(db)?, out, response)
}

/// What `facetwin study submit` asks of Slurm.
#[derive(Debug, Clone, Default)]
pub struct SubmitOptions {
    /// N (default 1; on a resume, the first submission's).
    pub shards: Option<u64>,
    /// Worker threads and CPUs of each task.
    pub jobs: usize,
    /// `--partition`.
    pub partition: Option<String>,
    /// `--time`.
    pub time: Option<String>,
    /// Further sbatch options.
    pub sbatch_args: Vec<String>,
    /// Print the scripts, submit nothing.
    pub dry_run: bool,
    /// Resubmit the unfinished shards of an earlier submission.
    pub resume: bool,
}

/// What `facetwin study submit` did (or, with `--dry-run`, would do).
#[derive(Debug, Clone)]
pub struct Submitted {
    /// The study.
    pub study: Study,
    /// N.
    pub shards: u64,
    /// The shards the array runs (none: every shard is finished or still queued).
    pub tasks: Vec<u64>,
    /// The array batch script (none when `tasks` is empty).
    pub array_script: Option<String>,
    /// The merge batch script.
    pub merge_script: String,
    /// The array's job id (none on a dry run or when `tasks` is empty).
    pub array_job: Option<String>,
    /// The merge job's id (none on a dry run).
    pub merge_job: Option<String>,
    /// Tasks of earlier arrays still queued or running, which the merge waits for too.
    pub still_queued: Vec<String>,
    /// Merge jobs of earlier submissions cancelled (on a dry run: to be cancelled).
    pub cancelled: Vec<String>,
    /// Whether the merged database already holds every case (a resume then submits nothing).
    pub already_merged: bool,
}

/// Stands for the array's job id in a dry run's merge script.
pub const ARRAY_JOB_PLACEHOLDER: &str = "ARRAY_JOB_ID";

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> StudyError + '_ {
    move |source| StudyError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn folder_err(path: &Path, message: impl Into<String>) -> StudyError {
    SlurmError::Folder {
        path: path.to_path_buf(),
        message: message.into(),
    }
    .into()
}

/// How many cases of `shard` the database `db` holds, checking it holds `study` (fingerprint
/// `hash`); none when it does not exist.
fn stored_in(db: &Path, shard: Shard, hash: &str) -> Result<Option<u64>, StudyError> {
    if !db.is_file() {
        return Ok(None);
    }
    let d = ResultsDb::open_read_only(db)?;
    match d.meta("study_hash")? {
        Some(h) if h != hash => Err(StudyError::Db {
            path: db.to_path_buf(),
            message: format!(
                "holds another study (fingerprint {h}) than the study file (fingerprint {hash})"
            ),
        }),
        _ => Ok(Some(d.counts(shard)?.stored)),
    }
}

/// `facetwin study submit`: the study `file` as a Slurm array of `opts.shards` tasks, each
/// into its own database in `db_dir`, and a job merging them once all have succeeded. With
/// `opts.resume`, only the shards neither finished nor still queued are submitted again, with
/// a new merge job waiting for them and for the queued ones; earlier merge jobs are cancelled.
/// The job ids go to `DIR/slurm/jobs.json`.
pub fn submit(file: &Path, db_dir: &Path, opts: &SubmitOptions) -> Result<Submitted, StudyError> {
    let study = Study::load(file)?;
    let cases = study::design::cases(&study);
    let hash = db::study_hash(&study, &cases);
    let study_path = std::fs::canonicalize(file).map_err(io_err(file))?;
    if !opts.dry_run {
        std::fs::create_dir_all(db_dir.join("slurm")).map_err(io_err(db_dir))?;
    }
    let db_dir = if db_dir.is_dir() {
        std::fs::canonicalize(db_dir).map_err(io_err(db_dir))?
    } else {
        std::path::absolute(db_dir).map_err(io_err(db_dir))?
    };
    let log = JobLog::load(&db_dir)?;
    let shards = shard_count_of(log.as_ref(), opts, &study_path, &db_dir)?;
    let facetwin = std::env::current_exe().map_err(io_err(Path::new("facetwin")))?;
    let spec = SubmitSpec {
        facetwin,
        study: study_path,
        study_name: study.name.clone(),
        db_dir: db_dir.clone(),
        shards,
        jobs: opts.jobs,
        partition: opts.partition.clone(),
        time: opts.time.clone(),
        sbatch_args: opts.sbatch_args.clone(),
    };
    spec.check()?;

    // Which shards to run, which queued tasks the merge waits for, which merges it replaces.
    let total = cases.len() as u64;
    let unfinished = unfinished_shards(&db_dir, shards, total, &hash)?;
    let merged = stored_in(&shards::merged_db(&db_dir), Shard::ALL, &hash)?;
    let already_merged = merged == Some(total);
    let plan = match &log {
        Some(log) if !already_merged => {
            let plan = plan_resume(log, &unfinished, &Slurm.queue()?);
            if !plan.completing.is_empty() {
                return Err(folder_err(
                    &db_dir,
                    format!(
                        "Slurm is still ending task(s) {} of this study, which may still \
                         write to their databases: resume once they have left the queue \
                         (squeue --me)",
                        plan.completing.join(", ")
                    ),
                ));
            }
            plan
        }
        Some(_) => ResumePlan::default(),
        None => ResumePlan {
            tasks: (1..=shards).collect(),
            ..ResumePlan::default()
        },
    };
    let mut out = Submitted {
        study,
        shards,
        tasks: plan.tasks.clone(),
        array_script: (!plan.tasks.is_empty()).then(|| array_script(&spec, &plan.tasks)),
        merge_script: String::new(),
        array_job: None,
        merge_job: None,
        still_queued: plan.still_queued.clone(),
        cancelled: plan.stale_merges.clone(),
        already_merged,
    };
    let mut after = plan.still_queued.clone();
    if opts.dry_run || already_merged {
        if !plan.tasks.is_empty() {
            after.insert(0, ARRAY_JOB_PLACEHOLDER.to_string());
        }
        out.merge_script = merge_script(&spec, &after);
        return Ok(out);
    }

    send(&spec, log, &plan, after, &mut out)?;
    Ok(out)
}

/// N of a submission into `db_dir`: `opts.shards` (default 1) on a first one, the logged
/// one on a resume; a first submission into a folder submitted to already is refused, and so
/// is a resume of another study file or with another N.
fn shard_count_of(
    log: Option<&JobLog>,
    opts: &SubmitOptions,
    study_path: &Path,
    db_dir: &Path,
) -> Result<u64, StudyError> {
    let n = match (log, opts.resume) {
        (Some(log), false) => {
            return Err(folder_err(
                &JobLog::path(db_dir),
                format!(
                    "the study was submitted here already ({} shards, {} submission(s)): \
                     `study submit --resume` resubmits its unfinished shards",
                    log.shards,
                    log.submissions.len()
                ),
            ))
        }
        (None, true) => {
            return Err(folder_err(
                &JobLog::path(db_dir),
                "not found: nothing was submitted into this folder to resume (submit without \
                 --resume first)",
            ))
        }
        (Some(log), true) => {
            if log.study != study_path {
                return Err(folder_err(
                    &JobLog::path(db_dir),
                    format!(
                        "was submitted for the study file {}, not {}",
                        log.study.display(),
                        study_path.display()
                    ),
                ));
            }
            match opts.shards {
                Some(n) if n != log.shards => {
                    return Err(folder_err(
                        &JobLog::path(db_dir),
                        format!(
                            "the study was submitted as {} shards: a resume keeps them \
                             (--shards {n} asked for)",
                            log.shards
                        ),
                    ))
                }
                _ => log.shards,
            }
        }
        (None, false) => opts.shards.unwrap_or(1),
    };
    if db_dir.is_dir() {
        if let Ok(found) = shards::shard_count(db_dir) {
            if n != found {
                return Err(folder_err(
                    db_dir,
                    format!(
                        "holds the databases of {found} shards, not {n}: one folder holds one \
                         sharded study"
                    ),
                ));
            }
        }
    }
    Ok(n)
}

/// The shards of `count` in `db_dir` whose database is missing or holds fewer cases than
/// the shard has (of a study of `total` cases, fingerprint `hash`).
fn unfinished_shards(
    db_dir: &Path,
    count: u64,
    total: u64,
    hash: &str,
) -> Result<Vec<u64>, StudyError> {
    let mut unfinished = Vec::new();
    for index in 1..=count {
        let shard = Shard { index, count };
        let stored = stored_in(&shards::shard_db(db_dir, shard), shard, hash)?;
        if stored.is_none_or(|n| n < shard.size(total)) {
            unfinished.push(index);
        }
    }
    Ok(unfinished)
}

/// Submit `out`'s scripts: the stale merges of `plan` cancelled first (a new one replaces
/// them), then the array, then the merge (waiting for the array and `after`), each id logged
/// in `log` as soon as it is known.
fn send(
    spec: &SubmitSpec,
    log: Option<JobLog>,
    plan: &ResumePlan,
    mut after: Vec<String>,
    out: &mut Submitted,
) -> Result<(), StudyError> {
    let db_dir = &spec.db_dir;
    let shards = spec.shards;
    let mut log = log.unwrap_or(JobLog {
        study: spec.study.clone(),
        shards,
        submissions: Vec::new(),
    });
    Slurm.cancel(&plan.stale_merges)?;
    let k = log.submissions.len() + 1;
    log.submissions.push(Submission {
        array_job: None,
        tasks: plan.tasks.clone(),
        merge_job: None,
    });
    let slurm_dir = spec.slurm_dir();
    if let Some(script) = &out.array_script {
        let path = slurm_dir.join(format!("array-{k}.sh"));
        std::fs::write(&path, script).map_err(io_err(&path))?;
        let id = Slurm.submit(&path)?;
        after.insert(0, id.clone());
        out.array_job = Some(id.clone());
        if let Some(s) = log.submissions.last_mut() {
            s.array_job = Some(id);
        }
        log.save(db_dir)?;
    }
    out.merge_script = merge_script(spec, &after);
    let path = slurm_dir.join(format!("merge-{k}.sh"));
    std::fs::write(&path, &out.merge_script).map_err(io_err(&path))?;
    let id = Slurm.submit(&path)?;
    out.merge_job = Some(id.clone());
    if let Some(s) = log.submissions.last_mut() {
        s.merge_job = Some(id);
    }
    log.save(db_dir)?;
    Ok(())
}

/// `facetwin study status`: how far the shards in `db_dir` and their merge have got, read
/// from the databases alone. The number of shards comes from the job log of `study submit`
/// when there is one, else from the databases' names.
pub fn status(db_dir: &Path) -> Result<FolderProgress, StudyError> {
    let count = match JobLog::load(db_dir)? {
        Some(log) => log.shards,
        None => shards::shard_count(db_dir)?,
    };
    shards::progress(db_dir, count)
}

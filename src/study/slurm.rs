//! A study on a Slurm cluster: its shards as one job array (task K runs `facetwin study run
//! --shard K/N` into its own database, resuming what that database holds) and one job that
//! merges them once every task has succeeded (`--dependency=afterok`).
//!
//! The batch scripts are made by pure functions ([`array_script`], [`merge_script`]) from a
//! [`SubmitSpec`]; [`Slurm`] runs the client commands (`sbatch`, `squeue`, `scancel`) found on
//! `PATH`; [`JobLog`] keeps the job ids of each submission in the study's folder, so that a
//! resubmission knows which jobs it replaces ([`plan_resume`]).

use super::shards::{merged_db, shard_db};
use super::Shard;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Why talking to Slurm, or preparing a submission, failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SlurmError {
    /// A client command is not installed.
    #[error(
        "`{program}` is not on PATH: submitting needs Slurm's client commands (sbatch, squeue, \
         scancel; run this on a node of the cluster that submits jobs)"
    )]
    NotFound {
        /// `sbatch`, `squeue` or `scancel`.
        program: String,
    },
    /// A client command could not be started.
    #[error("`{command}` could not be run: {source}")]
    Spawn {
        /// The command line.
        command: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A client command exited with an error.
    #[error("`{command}` failed ({status}): {stderr}")]
    Failed {
        /// The command line.
        command: String,
        /// Its exit status.
        status: String,
        /// What it said on stderr.
        stderr: String,
    },
    /// `sbatch --parsable` printed something that is not a job id.
    #[error("`{command}` printed {output:?}, not a job id")]
    NoJobId {
        /// The command line.
        command: String,
        /// What it printed.
        output: String,
    },
    /// A flag's value cannot go into a batch script.
    #[error("{flag} {value:?}: {message}")]
    Arg {
        /// The flag.
        flag: &'static str,
        /// Its value.
        value: String,
        /// What is wrong.
        message: String,
    },
    /// The study's folder or its job log.
    #[error("{path}: {message}")]
    Folder {
        /// The folder or file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// What a submission runs: the binary, the study, the folder of its databases and the
/// resources each array task asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct SubmitSpec {
    /// The facetwin binary the jobs run (absolute: jobs start elsewhere).
    pub facetwin: PathBuf,
    /// The study file (absolute).
    pub study: PathBuf,
    /// The study's name (the jobs' names are made from it).
    pub study_name: String,
    /// The folder of the shard databases, the merged one, the scripts and the logs (absolute,
    /// on a file system every node sees).
    pub db_dir: PathBuf,
    /// N: how many shards.
    pub shards: u64,
    /// Worker threads of each shard, and the CPUs its task asks for (`--cpus-per-task`).
    pub jobs: usize,
    /// `--partition`.
    pub partition: Option<String>,
    /// `--time` of each task and of the merge.
    pub time: Option<String>,
    /// Further `#SBATCH` options, each as sbatch takes it (`--account=…`, `--mem=4G`).
    pub sbatch_args: Vec<String>,
}

fn arg_err(flag: &'static str, value: &str, message: impl Into<String>) -> SlurmError {
    SlurmError::Arg {
        flag,
        value: value.to_string(),
        message: message.into(),
    }
}

/// A Slurm time limit: `M`, `M:S`, `H:M:S`, `D-H`, `D-H:M`, `D-H:M:S`, or `UNLIMITED`.
pub fn check_time(text: &str) -> Result<(), SlurmError> {
    let bad = || {
        arg_err(
            "--time",
            text,
            "expected minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS or UNLIMITED \
             (e.g. 02:00:00)",
        )
    };
    if ["UNLIMITED", "INFINITE"].contains(&text.to_ascii_uppercase().as_str()) {
        return Ok(());
    }
    let digits = |s: &str| !s.is_empty() && s.len() <= 6 && s.bytes().all(|b| b.is_ascii_digit());
    let (days, clock) = match text.split_once('-') {
        Some((d, c)) => (Some(d), c),
        None => (None, text),
    };
    let parts: Vec<&str> = clock.split(':').collect();
    let ok_parts = parts.iter().all(|p| digits(p));
    let ok_count = match days {
        Some(d) => digits(d) && (1..=3).contains(&parts.len()),
        None => (1..=3).contains(&parts.len()),
    };
    if ok_parts && ok_count {
        Ok(())
    } else {
        Err(bad())
    }
}

/// Text that goes on an `#SBATCH` line: no line breaks or other control characters.
fn check_line(flag: &'static str, value: &str) -> Result<(), SlurmError> {
    if value.chars().any(char::is_control) {
        return Err(arg_err(
            flag,
            value,
            "holds a line break or another control character, which a batch script line cannot",
        ));
    }
    Ok(())
}

impl SubmitSpec {
    /// Whether every value fits a batch script: a partition is one word, a time limit a Slurm
    /// time, an extra option starts with `-`, a path has no line break, `"` or `%` (sbatch
    /// reads `%` in an output path as a pattern).
    pub fn check(&self) -> Result<(), SlurmError> {
        if let Some(p) = &self.partition {
            if p.is_empty() || p.chars().any(|c| c.is_whitespace() || c.is_control()) {
                return Err(arg_err("--partition", p, "must be one word"));
            }
        }
        if let Some(t) = &self.time {
            check_time(t)?;
        }
        for a in &self.sbatch_args {
            check_line("--sbatch-arg", a)?;
            if !a.starts_with('-') {
                return Err(arg_err(
                    "--sbatch-arg",
                    a,
                    "must be an sbatch option (e.g. --account=geo or --mem=4G)",
                ));
            }
        }
        for (flag, path) in [
            ("--db-dir", &self.db_dir),
            ("study file", &self.study),
            ("facetwin binary", &self.facetwin),
        ] {
            let text = path.to_string_lossy();
            check_line(flag, &text)?;
            if flag == "--db-dir" && (text.contains('"') || text.contains('%')) {
                return Err(arg_err(
                    flag,
                    &text,
                    "holds `\"` or `%`, which sbatch's --output path cannot carry",
                ));
            }
        }
        if self.jobs == 0 {
            return Err(arg_err(
                "--jobs",
                "0",
                "must be at least 1 (the CPUs each task asks for)",
            ));
        }
        if self.shards == 0 {
            return Err(arg_err("--shards", "0", "must be at least 1"));
        }
        Ok(())
    }

    /// The jobs' name: `facetwin-` and the study's name, in letters, digits, `.`, `_`, `-`.
    pub fn job_name(&self) -> String {
        let name: String = self
            .study_name
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "._-".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        format!("facetwin-{name}")
    }

    /// The folder of the scripts and the jobs' logs.
    pub fn slurm_dir(&self) -> PathBuf {
        self.db_dir.join("slurm")
    }

    /// The `#SBATCH` lines both scripts share: partition, time limit, further options.
    fn common_options(&self, s: &mut String) {
        if let Some(p) = &self.partition {
            let _ = writeln!(s, "#SBATCH --partition={p}");
        }
        if let Some(t) = &self.time {
            let _ = writeln!(s, "#SBATCH --time={t}");
        }
        for a in &self.sbatch_args {
            let _ = writeln!(s, "#SBATCH {a}");
        }
    }
}

/// `text` quoted for bash (single quotes, a `'` inside as `'\''`).
pub fn shell_quote(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

/// Task ids as sbatch's `--array` takes them: runs of consecutive ids as `a-b`, the rest
/// listed (`1-4,7,9-10`).
pub fn array_ranges(tasks: &[u64]) -> String {
    let mut sorted = tasks.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    let mut parts = Vec::new();
    let mut k = 0;
    while k < sorted.len() {
        let start = sorted[k];
        let mut end = start;
        while k + 1 < sorted.len() && sorted[k + 1] == end + 1 {
            k += 1;
            end = sorted[k];
        }
        parts.push(if end == start {
            start.to_string()
        } else {
            format!("{start}-{end}")
        });
        k += 1;
    }
    parts.join(",")
}

/// The array batch script: task K (one of `tasks`, each in 1 ≤ K ≤ N) runs shard K of N on
/// `jobs` threads into `DIR/shard-K-of-N.sqlite`, resuming the cases it already holds; its
/// log goes (appended, so a requeued task continues it) to `DIR/slurm/shard-K-of-N.out`.
pub fn array_script(spec: &SubmitSpec, tasks: &[u64]) -> String {
    let n = spec.shards;
    let dir = spec.db_dir.to_string_lossy();
    let mut s = String::from("#!/bin/bash\n");
    let _ = writeln!(
        s,
        "# facetwin study {:?}: array task K runs shard K of {n} into\n# {dir}/shard-K-of-{n}.sqlite, \
         resuming the cases it already holds.\n# Written by `facetwin study submit`.",
        spec.study_name
    );
    let _ = writeln!(s, "#SBATCH --job-name={}", spec.job_name());
    let _ = writeln!(s, "#SBATCH --array={}", array_ranges(tasks));
    let _ = writeln!(s, "#SBATCH --ntasks=1");
    let _ = writeln!(s, "#SBATCH --cpus-per-task={}", spec.jobs);
    let _ = writeln!(s, "#SBATCH --requeue");
    let _ = writeln!(s, "#SBATCH --open-mode=append");
    let _ = writeln!(
        s,
        "#SBATCH --output=\"{}/shard-%a-of-{n}.out\"",
        spec.slurm_dir().to_string_lossy()
    );
    spec.common_options(&mut s);
    let _ = writeln!(s, "set -euo pipefail");
    let _ = writeln!(s, "db_dir={}", shell_quote(&dir));
    let _ = writeln!(
        s,
        "exec {} study run {} \\\n    --db \"$db_dir/shard-$SLURM_ARRAY_TASK_ID-of-{n}.sqlite\" \
         \\\n    --shard \"$SLURM_ARRAY_TASK_ID/{n}\" --jobs {} --quiet",
        shell_quote(&spec.facetwin.to_string_lossy()),
        shell_quote(&spec.study.to_string_lossy()),
        spec.jobs
    );
    s
}

/// The merge batch script: once every job of `after` has succeeded (`afterok`; none: at
/// once), all N shard databases into `DIR/merged.sqlite`, then the folder's status printed
/// into its log `DIR/slurm/merge.out`.
pub fn merge_script(spec: &SubmitSpec, after: &[String]) -> String {
    let n = spec.shards;
    let dir = spec.db_dir.to_string_lossy();
    let mut s = String::from("#!/bin/bash\n");
    let _ = writeln!(
        s,
        "# facetwin study {:?}: merges its {n} shard databases into\n# {dir}/merged.sqlite once \
         the array has succeeded.\n# Written by `facetwin study submit`.",
        spec.study_name
    );
    let _ = writeln!(s, "#SBATCH --job-name={}-merge", spec.job_name());
    if !after.is_empty() {
        let _ = writeln!(s, "#SBATCH --dependency=afterok:{}", after.join(":"));
    }
    let _ = writeln!(s, "#SBATCH --ntasks=1");
    let _ = writeln!(s, "#SBATCH --cpus-per-task=1");
    let _ = writeln!(s, "#SBATCH --open-mode=append");
    let _ = writeln!(
        s,
        "#SBATCH --output=\"{}/merge.out\"",
        spec.slurm_dir().to_string_lossy()
    );
    spec.common_options(&mut s);
    let _ = writeln!(s, "set -euo pipefail");
    let _ = writeln!(
        s,
        "facetwin={}",
        shell_quote(&spec.facetwin.to_string_lossy())
    );
    let _ = writeln!(s, "\"$facetwin\" study merge \\");
    for index in 1..=n {
        let db = shard_db(&spec.db_dir, Shard { index, count: n });
        let _ = writeln!(s, "    {} \\", shell_quote(&db.to_string_lossy()));
    }
    let _ = writeln!(
        s,
        "    --into {}",
        shell_quote(&merged_db(&spec.db_dir).to_string_lossy())
    );
    let _ = writeln!(
        s,
        "exec \"$facetwin\" study status --db-dir {}",
        shell_quote(&dir)
    );
    s
}

/// One job (or array task) in Slurm's queue, as `squeue` lists it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct QueuedJob {
    /// The job id (`%i`: `123`, or `123_4` for an array task).
    pub id: String,
    /// The array's job id (`%F`; the job id for a job that is not an array).
    pub array_job: String,
    /// The array task (`%K`), for an array task.
    pub task: Option<u64>,
    /// Its state (`%T`: PENDING, RUNNING, …).
    pub state: String,
}

impl QueuedJob {
    /// Whether it may still run (or runs): not ending or ended.
    pub fn active(&self) -> bool {
        !matches!(
            self.state.as_str(),
            "COMPLETING"
                | "COMPLETED"
                | "CANCELLED"
                | "FAILED"
                | "TIMEOUT"
                | "NODE_FAIL"
                | "BOOT_FAIL"
                | "DEADLINE"
                | "OUT_OF_MEMORY"
                | "PREEMPTED"
                | "SPECIAL_EXIT"
        )
    }
}

/// The `--format` [`Slurm::queue`] asks `squeue` for.
pub const SQUEUE_FORMAT: &str = "%i|%F|%K|%T";

/// Parse `squeue --noheader --format=%i|%F|%K|%T` output (blank lines skipped).
pub fn parse_squeue(text: &str) -> Result<Vec<QueuedJob>, String> {
    let mut out = Vec::new();
    for line in text.lines().map(str::trim).filter(|l| !l.is_empty()) {
        let f: Vec<&str> = line.split('|').collect();
        let [id, array_job, task, state] = f[..] else {
            return Err(format!("squeue line {line:?}: expected {SQUEUE_FORMAT}"));
        };
        out.push(QueuedJob {
            id: id.to_string(),
            array_job: array_job.to_string(),
            task: task.parse().ok(),
            state: state.to_string(),
        });
    }
    Ok(out)
}

/// The job id in `sbatch --parsable` output (`id` or `id;cluster`).
pub fn parse_job_id(output: &str) -> Option<String> {
    let id = output.trim().split(';').next()?.trim();
    (!id.is_empty() && id.bytes().all(|b| b.is_ascii_digit())).then(|| id.to_string())
}

/// Slurm's client commands, run from `PATH`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Slurm;

impl Slurm {
    /// Run `program args…`; its stdout, or an error naming the command and what it said.
    fn run(program: &str, args: &[String]) -> Result<String, SlurmError> {
        let command = std::iter::once(program.to_string())
            .chain(args.iter().cloned())
            .collect::<Vec<_>>()
            .join(" ");
        let out = Command::new(program)
            .args(args)
            .output()
            .map_err(|source| {
                if source.kind() == std::io::ErrorKind::NotFound {
                    SlurmError::NotFound {
                        program: program.to_string(),
                    }
                } else {
                    SlurmError::Spawn {
                        command: command.clone(),
                        source,
                    }
                }
            })?;
        if !out.status.success() {
            return Err(SlurmError::Failed {
                command,
                status: out.status.to_string(),
                stderr: String::from_utf8_lossy(&out.stderr).trim().to_string(),
            });
        }
        Ok(String::from_utf8_lossy(&out.stdout).into_owned())
    }

    /// `sbatch --parsable SCRIPT`: the new job's id.
    pub fn submit(&self, script: &Path) -> Result<String, SlurmError> {
        let args = vec![
            "--parsable".to_string(),
            script.to_string_lossy().into_owned(),
        ];
        let out = Self::run("sbatch", &args)?;
        parse_job_id(&out).ok_or_else(|| SlurmError::NoJobId {
            command: format!("sbatch {}", args.join(" ")),
            output: out.trim().to_string(),
        })
    }

    /// This user's jobs in the queue, each array task on its own.
    pub fn queue(&self) -> Result<Vec<QueuedJob>, SlurmError> {
        let args: Vec<String> = ["--me", "--array", "--noheader"]
            .iter()
            .map(|s| s.to_string())
            .chain(std::iter::once(format!("--format={SQUEUE_FORMAT}")))
            .collect();
        let out = Self::run("squeue", &args)?;
        parse_squeue(&out).map_err(|message| SlurmError::Failed {
            command: format!("squeue {}", args.join(" ")),
            status: "exit status: 0".into(),
            stderr: message,
        })
    }

    /// `scancel IDS…`.
    pub fn cancel(&self, ids: &[String]) -> Result<(), SlurmError> {
        if ids.is_empty() {
            return Ok(());
        }
        Self::run("scancel", ids).map(|_| ())
    }
}

/// One `study submit`: the array it submitted (none when every shard was finished or still
/// queued) and its merge job.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Submission {
    /// The array's job id.
    pub array_job: Option<String>,
    /// Its tasks: the shards it runs.
    pub tasks: Vec<u64>,
    /// The merge job's id (none until submitted).
    pub merge_job: Option<String>,
}

/// The job ids of every submission of the study in a folder (`DIR/slurm/jobs.json`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct JobLog {
    /// The study file.
    pub study: PathBuf,
    /// N.
    pub shards: u64,
    /// Oldest first.
    pub submissions: Vec<Submission>,
}

impl JobLog {
    /// Where the log of `db_dir` lives.
    pub fn path(db_dir: &Path) -> PathBuf {
        db_dir.join("slurm").join("jobs.json")
    }

    /// The log of `db_dir`, if it has one.
    pub fn load(db_dir: &Path) -> Result<Option<Self>, SlurmError> {
        let path = Self::path(db_dir);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => {
                return Err(SlurmError::Folder {
                    path,
                    message: format!("cannot read: {e}"),
                })
            }
        };
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| SlurmError::Folder {
                path,
                message: format!("not a job log of `facetwin study submit`: {e}"),
            })
    }

    /// Write it (to a temporary file first, then renamed: a crash leaves the old log whole).
    pub fn save(&self, db_dir: &Path) -> Result<(), SlurmError> {
        let path = Self::path(db_dir);
        let tmp = path.with_extension("json.tmp");
        let err = |e: std::io::Error| SlurmError::Folder {
            path: path.clone(),
            message: format!("cannot write: {e}"),
        };
        let text = serde_json::to_string_pretty(self).map_err(|e| SlurmError::Folder {
            path: path.clone(),
            message: e.to_string(),
        })?;
        std::fs::write(&tmp, text + "\n").map_err(err)?;
        std::fs::rename(&tmp, &path).map_err(err)
    }

    /// Every array job id submitted.
    pub fn array_jobs(&self) -> impl Iterator<Item = &str> {
        self.submissions
            .iter()
            .filter_map(|s| s.array_job.as_deref())
    }

    /// Every merge job id submitted.
    pub fn merge_jobs(&self) -> impl Iterator<Item = &str> {
        self.submissions
            .iter()
            .filter_map(|s| s.merge_job.as_deref())
    }
}

/// What a resubmission does.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ResumePlan {
    /// Shards to submit again (unfinished and not queued any more).
    pub tasks: Vec<u64>,
    /// Tasks of earlier arrays still queued or running (`123_4`): not resubmitted, the new
    /// merge waits for them too.
    pub still_queued: Vec<String>,
    /// Merge jobs of earlier submissions still in the queue: cancelled.
    pub stale_merges: Vec<String>,
    /// Tasks of earlier arrays Slurm is still ending (`COMPLETING`): their process may still
    /// write to the shard's database, so a resubmission waits until they have gone.
    pub completing: Vec<String>,
}

/// Which shards to submit again: those of `unfinished` that no task of an array in `log`
/// still runs or waits to run in `queue`; which queued tasks the new merge waits for; which
/// queued merge jobs of `log` it replaces.
pub fn plan_resume(log: &JobLog, unfinished: &[u64], queue: &[QueuedJob]) -> ResumePlan {
    let arrays: Vec<&str> = log.array_jobs().collect();
    let merges: Vec<&str> = log.merge_jobs().collect();
    let mut plan = ResumePlan::default();
    let mut queued_shards = Vec::new();
    for j in queue {
        let ours = arrays.contains(&j.array_job.as_str());
        match (ours, j.task) {
            (true, Some(_)) if j.state == "COMPLETING" => plan.completing.push(j.id.clone()),
            (true, Some(task)) if j.active() => {
                plan.still_queued.push(j.id.clone());
                queued_shards.push(task);
            }
            _ if j.active() && merges.contains(&j.id.as_str()) => {
                plan.stale_merges.push(j.id.clone())
            }
            _ => {}
        }
    }
    plan.tasks = unfinished
        .iter()
        .copied()
        .filter(|k| !queued_shards.contains(k))
        .collect();
    plan
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> SubmitSpec {
        SubmitSpec {
            facetwin: "/opt/facetwin/bin/facetwin".into(),
            study: "/home/a/it's.toml".into(),
            study_name: "pi vs roc".into(),
            db_dir: "/scratch/a/results".into(),
            shards: 16,
            jobs: 8,
            partition: Some("long".into()),
            time: Some("02:00:00".into()),
            sbatch_args: vec!["--account=geo".into()],
        }
    }

    #[test]
    fn the_array_script_runs_one_shard_per_task_into_its_own_database() {
        let s = array_script(&spec(), &(1..=16).collect::<Vec<_>>());
        for line in [
            "#!/bin/bash",
            "#SBATCH --job-name=facetwin-pi_vs_roc",
            "#SBATCH --array=1-16",
            "#SBATCH --cpus-per-task=8",
            "#SBATCH --partition=long",
            "#SBATCH --time=02:00:00",
            "#SBATCH --account=geo",
            "#SBATCH --output=\"/scratch/a/results/slurm/shard-%a-of-16.out\"",
            "db_dir='/scratch/a/results'",
            "exec '/opt/facetwin/bin/facetwin' study run '/home/a/it'\\''s.toml' \\",
            "    --db \"$db_dir/shard-$SLURM_ARRAY_TASK_ID-of-16.sqlite\" \\",
            "    --shard \"$SLURM_ARRAY_TASK_ID/16\" --jobs 8 --quiet",
        ] {
            assert!(s.lines().any(|l| l == line), "{line:?} missing from\n{s}");
        }
        // Options come before the first command: sbatch stops reading #SBATCH there.
        let lines: Vec<&str> = s.lines().collect();
        let first_command = lines.iter().position(|l| l.starts_with("set ")).unwrap();
        let last_option = lines
            .iter()
            .rposition(|l| l.starts_with("#SBATCH"))
            .unwrap();
        assert!(last_option < first_command);
    }

    #[test]
    fn the_merge_script_waits_for_the_array_and_lists_every_shard() {
        let s = merge_script(&spec(), &["41".into(), "40_3".into()]);
        assert!(s.contains("#SBATCH --dependency=afterok:41:40_3\n"), "{s}");
        for k in 1..=16 {
            assert!(
                s.contains(&format!("'/scratch/a/results/shard-{k}-of-16.sqlite' \\\n")),
                "shard {k} missing from\n{s}"
            );
        }
        assert!(s.contains("--into '/scratch/a/results/merged.sqlite'\n"));
        assert!(!merge_script(&spec(), &[]).contains("--dependency"));
    }

    #[test]
    fn array_ranges_join_consecutive_tasks() {
        assert_eq!(array_ranges(&[1, 2, 3, 4]), "1-4");
        assert_eq!(array_ranges(&[9, 1, 3, 4, 7, 10]), "1,3-4,7,9-10");
        assert_eq!(array_ranges(&[5]), "5");
    }

    #[test]
    fn values_a_batch_script_cannot_carry_are_refused() {
        let with = |f: &dyn Fn(&mut SubmitSpec)| {
            let mut s = spec();
            f(&mut s);
            s.check().map_err(|e| e.to_string())
        };
        assert!(with(&|_| {}).is_ok());
        for t in [
            "90",
            "30:00",
            "2:00:00",
            "1-12",
            "1-12:30",
            "1-12:30:00",
            "unlimited",
        ] {
            assert!(check_time(t).is_ok(), "{t}");
        }
        for t in ["", "2h", "1:2:3:4", "-1", "1-", "1-2:3:4:5", "01:aa"] {
            let e = check_time(t).unwrap_err().to_string();
            assert!(e.starts_with("--time"), "{t}: {e}");
        }
        let e = with(&|s| s.partition = Some("a b".into())).unwrap_err();
        assert!(e.contains("--partition") && e.contains("one word"), "{e}");
        let e = with(&|s| s.sbatch_args = vec!["mem=4G".into()]).unwrap_err();
        assert!(
            e.contains("--sbatch-arg") && e.contains("sbatch option"),
            "{e}"
        );
        let e = with(&|s| s.sbatch_args = vec!["--mem=4G\nrm -rf /".into()]).unwrap_err();
        assert!(e.contains("line break"), "{e}");
        let e = with(&|s| s.db_dir = "/scratch/100%".into()).unwrap_err();
        assert!(e.contains("--db-dir") && e.contains('%'), "{e}");
    }

    #[test]
    fn squeue_and_sbatch_output_parse() {
        let q =
            parse_squeue("40_1|40|1|RUNNING\n40_3|40|3|PENDING\n41|41|N/A|PENDING\n\n").unwrap();
        assert_eq!(q.len(), 3);
        assert_eq!(q[1].task, Some(3));
        assert_eq!(q[2].task, None);
        assert!(parse_squeue("40 RUNNING").is_err());
        assert_eq!(parse_job_id("1234\n").as_deref(), Some("1234"));
        assert_eq!(parse_job_id("1234;cluster\n").as_deref(), Some("1234"));
        assert_eq!(parse_job_id("Submitted batch job 12"), None);
    }

    #[test]
    fn a_resume_resubmits_the_unfinished_shards_no_task_still_runs() {
        let log = JobLog {
            study: "/s.toml".into(),
            shards: 4,
            submissions: vec![Submission {
                array_job: Some("40".into()),
                tasks: vec![1, 2, 3, 4],
                merge_job: Some("41".into()),
            }],
        };
        let job = |id: &str, array: &str, task: Option<u64>, state: &str| QueuedJob {
            id: id.into(),
            array_job: array.into(),
            task,
            state: state.into(),
        };
        let queue = [
            job("40_3", "40", Some(3), "RUNNING"),
            job("40_4", "40", Some(4), "COMPLETING"),
            job("41", "41", None, "PENDING"),
            job("77", "77", None, "RUNNING"),
        ];
        let plan = plan_resume(&log, &[2, 3, 4], &queue);
        assert_eq!(plan.tasks, vec![2, 4]);
        assert_eq!(plan.still_queued, vec!["40_3".to_string()]);
        assert_eq!(plan.stale_merges, vec!["41".to_string()]);
        assert_eq!(plan.completing, vec!["40_4".to_string()]);
        // a cancelled task is gone: its shard is resubmitted
        let queue = [job("40_3", "40", Some(3), "CANCELLED"), queue[2].clone()];
        let plan = plan_resume(&log, &[3], &queue);
        assert_eq!(plan.tasks, vec![3]);
        assert!(plan.still_queued.is_empty() && plan.completing.is_empty());
    }
}

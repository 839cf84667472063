//! A study on Slurm: `study submit --dry-run` writes an array of one task per shard, each into
//! its own database, and a merge that waits for it (`afterok`); run by hand those scripts give
//! the unsharded results, and `study status` counts them. On a real one-node cluster
//! (tests/slurm/cluster.sh: munged, slurmctld, slurmd) the submitted study merges to the
//! unsharded results, and a task cancelled mid-run is recovered by `study submit --resume`
//! (only its shard resubmitted, the stale merge cancelled) with nothing lost or duplicated.
//!
//! The cluster test needs `sbatch` and root; without `sbatch` it is skipped with a message,
//! unless FACETWIN_REQUIRE_SLURM is set (CI sets it), and then it fails.

use facetwin::study::db::{export_csv, ResultsDb};
use facetwin::study::{self, RunOptions, Shard, Study};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// An 8-case study (PI / ROC × two friction spreads × two replicates) on the 4-support test
/// face.
fn eight_cases(dir: &Path) -> PathBuf {
    let path = dir.join("eight.toml");
    let base = fixtures().join("face-small.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"eight\"\nbase = \"{}\"\nseed = 19\nreplicates = 2\n\n[[axis]]\n\
             key = \"controller.kind\"\nvalues = [\"pi\", \"roc\"]\n\n[[axis]]\n\
             key = \"floor.friction_spread\"\nvalues = [0.0, 0.1]\n",
            base.display()
        ),
    )
    .unwrap();
    path
}

/// The CSV export without its timing column (`wall_secs`, the last).
fn results_without_timing(db: &Path) -> String {
    let d = ResultsDb::open_read_only(db).unwrap();
    let csv = db.with_extension("csv");
    export_csv(&d, &csv).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.lines().next().unwrap().ends_with(",wall_secs"));
    text.lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n")
        .collect()
}

/// The unsharded run of [`eight_cases`] every sharded one is compared with.
fn reference() -> &'static String {
    static REF: OnceLock<String> = OnceLock::new();
    REF.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let s = Study::load(&eight_cases(dir.path())).unwrap();
        let db = dir.path().join("all.sqlite");
        let opts = RunOptions {
            shard: Shard::ALL,
            jobs: 2,
            progress: false,
        };
        let r = study::run(&s, &db, &opts).unwrap();
        assert_eq!((r.total, r.ran, r.failed), (8, 8, 0));
        results_without_timing(&db)
    })
}

/// Rows of `cases`, distinct case ids, rows of `params` (0 when unreadable or missing).
fn stored(db: &Path) -> (i64, i64, i64) {
    let Ok(c) =
        rusqlite::Connection::open_with_flags(db, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY)
    else {
        return (0, 0, 0);
    };
    let _ = c.busy_timeout(Duration::from_secs(5));
    let q = |sql: &str| c.query_row(sql, [], |r| r.get::<_, i64>(0)).unwrap_or(0);
    (
        q("SELECT COUNT(*) FROM cases"),
        q("SELECT COUNT(DISTINCT id) FROM cases"),
        q("SELECT COUNT(*) FROM params"),
    )
}

fn facetwin(args: &[&str], env: &[(&str, &Path)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_facetwin"));
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "failed: {}\n{}",
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// The `study status` row of `name`: done, failed, left.
fn status_row(text: &str, name: &str) -> (u64, u64, u64) {
    let line = text
        .lines()
        .find(|l| l.split_whitespace().next() == Some(name))
        .unwrap_or_else(|| panic!("no {name} row in\n{text}"));
    let f: Vec<u64> = line
        .split_whitespace()
        .skip(1)
        .take(3)
        .map(|v| v.parse().unwrap())
        .collect();
    (f[0], f[1], f[2])
}

/// The two scripts of a dry run's output.
fn scripts(text: &str) -> (String, String) {
    let (array, merge) = text
        .split_once("# --- merge ---\n")
        .expect("a merge script");
    let array = array
        .split_once("# --- array: shards 1 2 3 of 3 ---\n")
        .expect("an array of shards 1 2 3")
        .1;
    (array.to_string(), merge.to_string())
}

#[test]
fn the_dry_run_scripts_shard_into_one_database_each_and_merge_to_the_unsharded_results() {
    let tmp = tempfile::tempdir().unwrap();
    let file = eight_cases(tmp.path());
    let dir = tmp.path().join("results");
    let text = ok(&facetwin(
        &[
            "study",
            "submit",
            p(&file),
            "--db-dir",
            p(&dir),
            "--shards",
            "3",
            "--jobs",
            "2",
            "--partition",
            "short",
            "--time",
            "00:20:00",
            "--sbatch-arg=--account=geo",
            "--dry-run",
        ],
        &[],
    ));
    assert!(!dir.exists(), "a dry run writes nothing");
    let (array, merge) = scripts(&text);
    let d = p(&dir);
    for line in [
        "#SBATCH --array=1-3".to_string(),
        "#SBATCH --cpus-per-task=2".into(),
        "#SBATCH --partition=short".into(),
        "#SBATCH --time=00:20:00".into(),
        "#SBATCH --account=geo".into(),
        "#SBATCH --requeue".into(),
        format!("#SBATCH --output=\"{d}/slurm/shard-%a-of-3.out\""),
        format!("db_dir='{d}'"),
        "    --db \"$db_dir/shard-$SLURM_ARRAY_TASK_ID-of-3.sqlite\" \\".into(),
        "    --shard \"$SLURM_ARRAY_TASK_ID/3\" --jobs 2 --quiet".into(),
    ] {
        assert!(
            array.lines().any(|l| l == line),
            "{line:?} missing from\n{array}"
        );
    }
    for line in [
        "#SBATCH --dependency=afterok:ARRAY_JOB_ID".to_string(),
        "#SBATCH --partition=short".into(),
        format!("    '{d}/shard-1-of-3.sqlite' \\"),
        format!("    '{d}/shard-2-of-3.sqlite' \\"),
        format!("    '{d}/shard-3-of-3.sqlite' \\"),
        format!("    --into '{d}/merged.sqlite'"),
    ] {
        assert!(
            merge.lines().any(|l| l == line),
            "{line:?} missing from\n{merge}"
        );
    }
    assert!(!array.contains("--dependency"));

    // The scripts as Slurm would run them: tasks 1 and 3, then the status, then task 2 and
    // the merge.
    std::fs::create_dir_all(&dir).unwrap();
    let (array_sh, merge_sh) = (tmp.path().join("array.sh"), tmp.path().join("merge.sh"));
    std::fs::write(&array_sh, &array).unwrap();
    std::fs::write(&merge_sh, &merge).unwrap();
    let task = |k: &str| {
        let out = Command::new("bash")
            .arg(&array_sh)
            .env("SLURM_ARRAY_TASK_ID", k)
            .output()
            .unwrap();
        ok(&out)
    };
    task("1");
    task("3");
    let status = ok(&facetwin(&["study", "status", "--db-dir", d], &[]));
    // shard K of 3 holds the ids ≡ K − 1 (mod 3) of 0…7: 3, 3 and 2 cases
    assert_eq!(status_row(&status, "1/3"), (3, 0, 0), "{status}");
    assert_eq!(status_row(&status, "2/3"), (0, 0, 3), "{status}");
    assert_eq!(status_row(&status, "3/3"), (2, 0, 0), "{status}");
    assert_eq!(status_row(&status, "shards"), (5, 0, 3), "{status}");
    assert_eq!(status_row(&status, "merged"), (0, 0, 8), "{status}");
    assert!(
        status.contains("shard-2-of-3.sqlite (not started)"),
        "{status}"
    );
    assert!(status.contains("study eight"), "{status}");
    task("2");
    let merged = ok(&Command::new("bash").arg(&merge_sh).output().unwrap());
    assert_eq!(status_row(&merged, "merged"), (8, 0, 0), "{merged}");
    assert_eq!(stored(&dir.join("merged.sqlite")), (8, 8, 16));
    assert_eq!(
        &results_without_timing(&dir.join("merged.sqlite")),
        reference()
    );
}

#[test]
fn bad_submissions_are_refused_with_the_reason() {
    let tmp = tempfile::tempdir().unwrap();
    let file = eight_cases(tmp.path());
    let dir = tmp.path().join("results");
    let err = |args: &[&str]| {
        let out = facetwin(args, &[]);
        assert!(!out.status.success(), "{args:?} was accepted");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let base = [
        "study",
        "submit",
        p(&file),
        "--db-dir",
        p(&dir),
        "--dry-run",
    ];
    let with = |extra: &[&'static str]| {
        let mut v: Vec<&str> = base.to_vec();
        v.extend_from_slice(extra);
        v
    };
    let e = err(&with(&["--resume"]));
    assert!(
        e.contains("jobs.json") && e.contains("nothing was submitted"),
        "{e}"
    );
    let e = err(&with(&["--time", "2h"]));
    assert!(e.contains("--time") && e.contains("HH:MM:SS"), "{e}");
    let e = err(&with(&["--jobs", "0"]));
    assert!(e.contains("--jobs"), "{e}");
    let e = err(&with(&["--shards", "0"]));
    assert!(e.contains("--shards"), "{e}");
    let e = err(&with(&["--sbatch-arg", "mem=4G"]));
    assert!(
        e.contains("--sbatch-arg") && e.contains("sbatch option"),
        "{e}"
    );
    let e = err(&["study", "status", "--db-dir", p(tmp.path())]);
    assert!(e.contains("holds no shard databases"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// A real cluster

/// A one-node cluster started by tests/slurm/cluster.sh in a temporary folder; stopped (its
/// daemons killed by their process ids) when dropped.
struct Cluster {
    dir: tempfile::TempDir,
    conf: PathBuf,
}

impl Cluster {
    fn script() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/slurm/cluster.sh")
    }

    /// `None` (the test skipped) when there is no Slurm here and none is required.
    fn start() -> Option<Self> {
        let have_sbatch = Command::new("sbatch").arg("--version").output().is_ok();
        if !have_sbatch {
            assert!(
                std::env::var_os("FACETWIN_REQUIRE_SLURM").is_none(),
                "FACETWIN_REQUIRE_SLURM is set but `sbatch` is not on PATH \
                 (apt-get install slurm-wlm munge)"
            );
            eprintln!(
                "skipped: `sbatch` is not on PATH (apt-get install slurm-wlm munge, or set \
                 FACETWIN_REQUIRE_SLURM to make this a failure)"
            );
            return None;
        }
        let dir = tempfile::tempdir().unwrap();
        // Ports of our own: another cluster may hold Slurm's defaults.
        let port = 20_000 + 2 * (std::process::id() % 10_000);
        let out = Command::new("bash")
            .arg(Self::script())
            .arg("start")
            .arg(dir.path())
            .env("FACETWIN_SLURM_PORT", port.to_string())
            .output()
            .unwrap();
        let conf = dir.path().join("slurm.conf");
        let cluster = Cluster { dir, conf };
        assert!(
            out.status.success(),
            "the cluster did not start: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        Some(cluster)
    }

    fn env(&self) -> [(&'static str, &Path); 1] {
        [("SLURM_CONF", self.conf.as_path())]
    }

    /// `PROGRAM ARGS…` against this cluster; its stdout.
    fn client(&self, program: &str, args: &[&str]) -> String {
        let out = Command::new(program)
            .args(args)
            .env("SLURM_CONF", &self.conf)
            .output()
            .unwrap();
        ok(&out)
    }

    /// A job's state (`JobState=` of `scontrol show job`), e.g. PENDING, COMPLETED.
    fn state(&self, job: &str) -> String {
        let text = self.client("scontrol", &["show", "job", "--oneliner", job]);
        text.split_whitespace()
            .find_map(|f| f.strip_prefix("JobState="))
            .unwrap_or_else(|| panic!("no JobState in {text}"))
            .to_string()
    }

    /// Wait until `job` has ended; its final state. A job still queued after `limit` fails
    /// the test (a guard against a hang, not a timing check).
    fn wait(&self, job: &str, logs: &Path, limit: Duration) -> String {
        let t0 = Instant::now();
        loop {
            let s = self.state(job);
            if ![
                "PENDING",
                "RUNNING",
                "CONFIGURING",
                "COMPLETING",
                "REQUEUED",
            ]
            .contains(&s.as_str())
            {
                return s;
            }
            if t0.elapsed() > limit {
                panic!("job {job} still {s} after {limit:?}\n{}", self.logs(logs));
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// The jobs' logs in `DIR/slurm` and the daemons' ones, for a failure message.
    fn logs(&self, slurm_dir: &Path) -> String {
        let mut text = String::new();
        for d in [slurm_dir.to_path_buf(), self.dir.path().join("log")] {
            for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
                let path = e.path();
                if path.extension().is_some_and(|x| x == "out" || x == "log") {
                    let body = std::fs::read_to_string(&path).unwrap_or_default();
                    let tail: Vec<&str> = body.lines().rev().take(30).collect();
                    text += &format!("--- {}\n", path.display());
                    for l in tail.into_iter().rev() {
                        text += l;
                        text.push('\n');
                    }
                }
            }
        }
        text
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .arg(Self::script())
            .arg("stop")
            .arg(self.dir.path())
            .status();
    }
}

/// The id printed on the line starting with `prefix` (`array job 12: …`, `merge job 13`).
fn job_id(text: &str, prefix: &str) -> String {
    text.lines()
        .find_map(|l| l.strip_prefix(prefix))
        .and_then(|rest| rest.split(':').next())
        .map(|id| id.trim().to_string())
        .unwrap_or_else(|| panic!("no {prefix:?} line in\n{text}"))
}

const LIMIT: Duration = Duration::from_secs(240);

#[test]
fn on_a_real_slurm_the_study_merges_to_the_unsharded_results_and_resumes_a_cancelled_task() {
    let Some(cluster) = Cluster::start() else {
        return;
    };
    let env = cluster.env();
    let tmp = tempfile::tempdir().unwrap();
    let file = eight_cases(tmp.path());
    let whole = reference();

    // 1. submitted, merged, equal to the unsharded run
    let dir = tmp.path().join("submitted");
    let submit = |dir: &Path, extra: &[&str]| {
        let mut args = vec!["study", "submit", p(&file), "--db-dir", p(dir)];
        args.extend_from_slice(extra);
        facetwin(&args, &env)
    };
    let text = ok(&submit(&dir, &["--shards", "2", "--jobs", "1"]));
    assert!(
        text.contains("array job ") && text.contains(": shards 1 2\n"),
        "{text}"
    );
    let merge = job_id(&text, "merge job ");
    let state = cluster.wait(&merge, &dir.join("slurm"), LIMIT);
    assert_eq!(state, "COMPLETED", "{}", cluster.logs(&dir.join("slurm")));
    assert_eq!(stored(&dir.join("merged.sqlite")), (8, 8, 16));
    assert_eq!(&results_without_timing(&dir.join("merged.sqlite")), whole);
    let status = ok(&facetwin(&["study", "status", "--db-dir", p(&dir)], &[]));
    assert_eq!(status_row(&status, "1/2"), (4, 0, 0), "{status}");
    assert_eq!(status_row(&status, "2/2"), (4, 0, 0), "{status}");
    assert_eq!(status_row(&status, "merged"), (8, 0, 0), "{status}");
    // submitting again is refused; resuming a merged study submits nothing
    let again = submit(&dir, &["--shards", "2"]);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--resume"));
    let text = ok(&submit(&dir, &["--resume"]));
    assert!(text.contains("holds every case already"), "{text}");

    // 2. task 1 cancelled once it has stored a case; resumed
    let dir = tmp.path().join("resumed");
    let text = ok(&submit(&dir, &["--shards", "2", "--jobs", "1"]));
    let array = job_id(&text, "array job ");
    let stale_merge = job_id(&text, "merge job ");
    let shard1 = dir.join("shard-1-of-2.sqlite");
    let t0 = Instant::now();
    while stored(&shard1).0 < 1 {
        assert!(
            t0.elapsed() < LIMIT,
            "shard 1 stored nothing\n{}",
            cluster.logs(&dir.join("slurm"))
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let task1 = format!("{array}_1");
    cluster.client("scancel", &[&task1]);
    assert_eq!(cluster.wait(&task1, &dir.join("slurm"), LIMIT), "CANCELLED");
    let (n, distinct, params) = stored(&shard1);
    assert!(
        (1..4).contains(&n),
        "{n} of shard 1's 4 cases stored at the cancel"
    );
    assert_eq!((distinct, params), (n, 2 * n), "every stored case is whole");
    assert_eq!(
        cluster.state(&stale_merge),
        "PENDING",
        "waits for the cancelled task"
    );

    let text = ok(&submit(&dir, &["--resume"]));
    assert!(
        text.contains(&format!("cancelled merge job {stale_merge}\n")),
        "{text}"
    );
    assert!(
        text.contains(": shards 1\n"),
        "only shard 1 resubmitted:\n{text}"
    );
    let merge = job_id(&text, "merge job ");
    assert_ne!(merge, stale_merge);
    let state = cluster.wait(&merge, &dir.join("slurm"), LIMIT);
    assert_eq!(state, "COMPLETED", "{}", cluster.logs(&dir.join("slurm")));
    assert_eq!(cluster.state(&stale_merge), "CANCELLED");
    assert_eq!(
        stored(&shard1),
        (4, 4, 8),
        "shard 1 finished, nothing run twice"
    );
    assert_eq!(stored(&dir.join("merged.sqlite")), (8, 8, 16));
    assert_eq!(&results_without_timing(&dir.join("merged.sqlite")), whole);
    let log = std::fs::read_to_string(dir.join("slurm/shard-1-of-2.out")).unwrap();
    assert!(
        log.contains(&format!("{n} already done, {} run", 4 - n)),
        "the resubmitted task resumed the shard:\n{log}"
    );
}

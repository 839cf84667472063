//! What-if studies: the study file's errors, the designs, per-seed reproducibility, resume after
//! a kill, shards merged against an unsharded run, and the report.

use facetwin::study::db::{export_csv, ResultsDb};
use facetwin::study::{self, design, report, run_case, RunOptions, Shard, Study, StudyError};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// A 4-case study (PI / ROC × two friction spreads) on the 4-support test face.
fn four_cases(dir: &Path) -> PathBuf {
    let path = dir.join("four.toml");
    let base = fixtures().join("face-small.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"four\"\nbase = \"{}\"\nseed = 11\n\n[[axis]]\nkey = \"controller.kind\"\n\
             values = [\"pi\", \"roc\"]\n\n[[axis]]\nkey = \"floor.friction_spread\"\n\
             values = [0.0, 0.1]\n",
            base.display()
        ),
    )
    .unwrap();
    path
}

fn opts(shard: Shard) -> RunOptions {
    RunOptions {
        shard,
        jobs: 2,
        progress: false,
    }
}

/// The CSV export without its timing column (`wall_secs`, the last).
fn results_without_timing(db: &Path) -> String {
    let d = ResultsDb::open_existing(db).unwrap();
    let csv = db.with_extension("csv");
    export_csv(&d, &csv).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(*header.last().unwrap(), "wall_secs");
    assert!(
        header
            .iter()
            .filter(|h| h.contains("secs") || h.contains("wall"))
            .count()
            == 1,
        "timings only in _secs columns: {header:?}"
    );
    text.lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n")
        .collect()
}

/// The unsharded, uninterrupted run every other run is compared with.
fn reference() -> &'static (tempfile::TempDir, String) {
    static REF: OnceLock<(tempfile::TempDir, String)> = OnceLock::new();
    REF.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let s = Study::load(&four_cases(dir.path())).unwrap();
        let db = dir.path().join("all.sqlite");
        let r = study::run(&s, &db, &opts(Shard::ALL)).unwrap();
        assert_eq!((r.total, r.ran, r.skipped, r.failed), (4, 4, 0, 0));
        let csv = results_without_timing(&db);
        (dir, csv)
    })
}

fn study_error(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    let base = fixtures().join("face-small.toml");
    std::fs::write(
        &path,
        format!("name = \"bad\"\nbase = \"{}\"\n{text}", base.display()),
    )
    .unwrap();
    let e = Study::load(&path).expect_err("the study must be rejected");
    let msg = e.to_string();
    assert!(msg.contains("bad.toml"), "names the file: {msg}");
    msg
}

#[test]
fn a_bad_study_file_is_a_clear_error_naming_the_key() {
    let m = study_error("replicate = 2\n");
    assert!(m.contains("replicate"), "{m}");
    let m = study_error("[design]\nmethod = \"sobol\"\n");
    assert!(m.contains("design.method") && m.contains("sobol"), "{m}");
    let m = study_error("[design]\nmethod = \"latin-hypercube\"\n[[axis]]\nkey = \"floor.friction_mean\"\nmin = 0.2\nmax = 0.4\n");
    assert!(m.contains("design.samples"), "{m}");
    let m = study_error("[[axis]]\nkey = \"floor.friction_mean\"\nvalues = []\n");
    assert!(m.contains("axis[0].values"), "{m}");
    let m =
        study_error("[[axis]]\nkey = \"floor.friction_mean\"\nmin = 0.4\nmax = 0.2\nsteps = 3\n");
    assert!(m.contains("axis[0].max"), "{m}");
    // a value the face scenario rejects: named by case, axis value and scenario key
    let m = study_error("[[axis]]\nkey = \"floor.friction_mean\"\nvalues = [0.3, 7.0]\n");
    assert!(
        m.contains("floor.friction_mean = 7.0") && m.contains("`floor.friction_mean`"),
        "{m}"
    );
    // a key the face scenario does not have
    let m = study_error("[[axis]]\nkey = \"floor.fricton_mean\"\nvalues = [0.3]\n");
    assert!(m.contains("fricton_mean"), "{m}");
    // a wrong type
    let m = study_error("[[axis]]\nkey = \"advance.group_size\"\nvalues = [\"two\"]\n");
    assert!(
        m.contains("advance.group_size") || m.contains("group_size"),
        "{m}"
    );
    let m = study_error("[[axis]]\nkey = \"seed\"\nvalues = [1, 2]\n");
    assert!(m.contains("axis[0].key"), "{m}");
    assert!(matches!(Shard::parse("3/2"), Err(StudyError::Shard(_))));
    assert!(matches!(Shard::parse("0/2"), Err(StudyError::Shard(_))));
    assert_eq!(Shard::parse("2/5").unwrap(), Shard { index: 2, count: 5 });
}

#[test]
fn designs_cover_their_space() {
    let dir = tempfile::tempdir().unwrap();
    let base = fixtures().join("face-small.toml");
    let write = |name: &str, body: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, format!("base = \"{}\"\n{body}", base.display())).unwrap();
        Study::load(&p).unwrap()
    };
    // grid: every combination, the last axis fastest, replicates with seed, seed + 1, …
    let g = write(
        "grid.toml",
        "seed = 40\nreplicates = 3\n[[axis]]\nkey = \"controller.kind\"\nvalues = [\"pi\", \"roc\"]\n\
         [[axis]]\nkey = \"floor.friction_spread\"\nmin = 0.0\nmax = 0.1\nsteps = 3\n",
    );
    let cases = design::cases(&g);
    assert_eq!(cases.len(), 2 * 3 * 3);
    assert_eq!(
        cases[0].describe(),
        "controller.kind = \"pi\", floor.friction_spread = 0.0, seed = 40"
    );
    assert_eq!(
        cases[4].describe(),
        "controller.kind = \"pi\", floor.friction_spread = 0.05, seed = 41"
    );
    assert_eq!(
        cases[17].describe(),
        "controller.kind = \"roc\", floor.friction_spread = 0.1, seed = 42"
    );
    assert!(cases.iter().enumerate().all(|(k, c)| c.id == k as u64));
    // Latin hypercube: each of n strata of every axis holds exactly one point; integers stay
    // integers; the draw is a function of the seed
    let text = "seed = 9\n[design]\nmethod = \"latin-hypercube\"\nsamples = 8\n\
                [[axis]]\nkey = \"floor.friction_mean\"\nmin = 0.2\nmax = 0.4\n\
                [[axis]]\nkey = \"advance.group_size\"\nmin = 1\nmax = 4\n";
    let l = write("lhs.toml", text);
    let cases = design::cases(&l);
    assert_eq!(cases.len(), 8);
    let mut strata: Vec<usize> = cases
        .iter()
        .map(|c| {
            let mu = c.params[0].1.as_float().unwrap();
            assert!((0.2..0.4).contains(&mu));
            ((mu - 0.2) / 0.2 * 8.0) as usize
        })
        .collect();
    strata.sort();
    assert_eq!(strata, (0..8).collect::<Vec<_>>());
    let mut groups: Vec<i64> = cases
        .iter()
        .map(|c| c.params[1].1.as_integer().unwrap())
        .collect();
    groups.sort();
    assert_eq!(groups, vec![1, 1, 2, 2, 3, 3, 4, 4]);
    assert_eq!(design::cases(&write("lhs2.toml", text)), cases);
    // random: in range, reproducible, a different seed draws differently
    let r1 = write("r1.toml", "seed = 3\n[design]\nmethod = \"random\"\nsamples = 5\n[[axis]]\nkey = \"sensor.noise_amplitude_m\"\nmin = 0.0\nmax = 1e-4\n");
    let r2 = write("r2.toml", "seed = 4\n[design]\nmethod = \"random\"\nsamples = 5\n[[axis]]\nkey = \"sensor.noise_amplitude_m\"\nmin = 0.0\nmax = 1e-4\n");
    assert_eq!(design::cases(&r1), design::cases(&write("r1b.toml", "seed = 3\n[design]\nmethod = \"random\"\nsamples = 5\n[[axis]]\nkey = \"sensor.noise_amplitude_m\"\nmin = 0.0\nmax = 1e-4\n")));
    assert_ne!(design::cases(&r1)[0].params, design::cases(&r2)[0].params);
}

#[test]
fn results_are_identical_per_seed() {
    let dir = tempfile::tempdir().unwrap();
    let s = Study::load(&four_cases(dir.path())).unwrap();
    let cases = design::cases(&s);
    let a = run_case(&s, &cases[3]);
    let b = run_case(&s, &cases[3]);
    assert!(a.ok(), "{:?}", a.failure());
    assert_eq!(a.metrics, b.metrics, "same case and seed, same numbers");
    // and the stored, exported numbers match a study run's bit for bit
    let (_, csv) = reference();
    let row = csv.lines().nth(4).unwrap();
    let lsq = a
        .metrics
        .as_ref()
        .unwrap()
        .cycles
        .last()
        .unwrap()
        .conveyor
        .lsq_max_mm;
    assert!(row.contains(&lsq.to_string()), "{row} holds {lsq}");
    // another seed is another floor
    let mut other = cases[3].clone();
    other.seed += 100;
    let c = run_case(&s, &other);
    assert_ne!(a.metrics.unwrap().cycles, c.metrics.unwrap().cycles);
}

#[test]
fn shards_merged_equal_an_unsharded_run() {
    let (_, whole) = reference();
    let dir = tempfile::tempdir().unwrap();
    let s = Study::load(&four_cases(dir.path())).unwrap();
    let mut dbs = Vec::new();
    for k in 1..=3 {
        let db = dir.path().join(format!("shard{k}.sqlite"));
        let r = study::run(&s, &db, &opts(Shard { index: k, count: 3 })).unwrap();
        assert_eq!(r.in_shard, if k == 1 { 2 } else { 1 });
        dbs.push(db);
    }
    let all = dir.path().join("merged.sqlite");
    let mut merged = ResultsDb::open(&all).unwrap();
    let mut copied = 0;
    for d in &dbs {
        copied += merged.merge_from(d).unwrap();
    }
    // merging again copies nothing: no case is ever stored twice
    assert_eq!(merged.merge_from(&dbs[0]).unwrap(), 0);
    assert_eq!(copied, 4);
    drop(merged);
    assert_eq!(&results_without_timing(&all), whole);
    // a database of another study does not merge in
    let other_dir = tempfile::tempdir().unwrap();
    let other = fixtures().join("study-small.toml");
    let mut text = std::fs::read_to_string(&other).unwrap();
    text = text.replace(
        "base = \"face-small.toml\"",
        &format!(
            "base = \"{}\"",
            fixtures().join("face-small.toml").display()
        ),
    );
    text = text
        .replace("replicates = 2", "replicates = 1")
        .replace("[0.0, 0.1]", "[0.05]");
    let p = other_dir.path().join("other.toml");
    std::fs::write(&p, text).unwrap();
    let o = Study::load(&p).unwrap();
    let odb = other_dir.path().join("other.sqlite");
    study::run(
        &o,
        &odb,
        &RunOptions {
            shard: Shard { index: 1, count: 2 },
            ..opts(Shard::ALL)
        },
    )
    .unwrap();
    let mut merged = ResultsDb::open(&all).unwrap();
    let e = merged.merge_from(&odb).expect_err("another study");
    assert!(e.to_string().contains("another study"), "{e}");
    // nor does a study run into a database of another
    let e = study::run(&o, &all, &opts(Shard::ALL)).expect_err("another study");
    assert!(e.to_string().contains("another study"), "{e}");
}

fn stored(db: &Path) -> (i64, i64, i64) {
    let c = rusqlite::Connection::open(db).unwrap();
    let q = |sql: &str| c.query_row(sql, [], |r| r.get::<_, i64>(0)).unwrap_or(0);
    (
        q("SELECT COUNT(*) FROM cases"),
        q("SELECT COUNT(DISTINCT id) FROM cases"),
        q("SELECT COUNT(*) FROM params"),
    )
}

#[test]
fn resume_after_kill_loses_and_duplicates_nothing() {
    let (_, whole) = reference();
    let dir = tempfile::tempdir().unwrap();
    let file = four_cases(dir.path());
    let db = dir.path().join("killed.sqlite");
    // `facetwin study run FILE --db DB --quiet`, with `--jobs 1` for the run to be killed
    let study_run = |one_worker: bool| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_facetwin"));
        c.args(["study", "run"])
            .arg(&file)
            .arg("--db")
            .arg(&db)
            .arg("--quiet");
        if one_worker {
            c.args(["--jobs", "1"]);
        }
        c
    };
    // one worker, killed (SIGKILL) once the first case is stored and the second is in flight
    let mut child = study_run(true).spawn().unwrap();
    let t0 = Instant::now();
    loop {
        if db.exists() && stored(&db).0 >= 1 {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(300), "no case finished");
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended before it was killed: {status}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    let (n, distinct, params) = stored(&db);
    assert!((1..4).contains(&n), "{n} cases stored at the kill");
    assert_eq!(n, distinct);
    assert_eq!(
        params,
        2 * n,
        "every stored case is whole (its parameters too)"
    );
    // resume: the stored cases are skipped, the rest run, the result is the uninterrupted one
    let out = study_run(false).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains(&format!("{n} already done, {} run", 4 - n)),
        "{text}"
    );
    let (n, distinct, params) = stored(&db);
    assert_eq!((n, distinct, params), (4, 4, 8));
    assert_eq!(&results_without_timing(&db), whole);
    // a third run has nothing left to do
    let out = study_run(false).output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("4 already done, 0 run"));
}

#[test]
fn the_report_ranks_the_parameters_and_draws_its_plots() {
    let (dir, _) = reference();
    let db = ResultsDb::open_existing(&dir.path().join("all.sqlite")).unwrap();
    let out = tempfile::tempdir().unwrap();
    let r = report::write_report(&db, out.path(), "conveyor_lsq_max_mm").unwrap();
    assert_eq!((r.cases, r.total_cases, r.failed), (4, 4, 0));
    assert_eq!(r.ranking.len(), 2);
    for inf in &r.ranking {
        assert!((0.0..=1.0).contains(&inf.eta_squared), "{inf:?}");
        assert_eq!(inf.groups.len(), 2);
        assert_eq!(inf.groups.iter().map(|g| g.1).sum::<usize>(), 4);
    }
    assert!(r.ranking[0].eta_squared >= r.ranking[1].eta_squared);
    let (best, worst) = (r.best.unwrap(), r.worst.unwrap());
    assert!(best.1 <= worst.1);
    for f in [
        "report.md",
        "report.html",
        "vs_controller_kind.png",
        "vs_floor_friction_spread.svg",
        "by_controller.png",
        "face_lines.png",
    ] {
        let p = out.path().join(f);
        assert!(
            p.is_file() && std::fs::metadata(&p).unwrap().len() > 500,
            "{f}"
        );
    }
    let md = std::fs::read_to_string(out.path().join("report.md")).unwrap();
    assert!(md.contains("ranked by influence") && md.contains("`floor.friction_spread`"));
    // a PNG that is a picture, not a blank page
    let png = std::fs::read(out.path().join("face_lines.png")).unwrap();
    assert!(png.len() > 10_000, "{} bytes", png.len());
    // an unknown response is an error naming it
    let e = report::write_report(&db, out.path(), "straightness").expect_err("unknown");
    assert!(e.to_string().contains("--response"));
}

#[test]
fn every_shipped_study_loads_with_all_its_cases_valid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/studies");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).expect("studies folder") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "toml") {
            let s = Study::load(&path).unwrap_or_else(|e| panic!("{e}"));
            let cases = design::cases(&s);
            assert!(!cases.is_empty(), "{} has no cases", path.display());
            for c in &cases {
                s.scenario(c).unwrap_or_else(|e| panic!("{e}"));
            }
            n += 1;
        }
    }
    assert!(n >= 2, "only {n} shipped studies");
}

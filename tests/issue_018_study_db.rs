//! The study database knows its layout version: a newer one is refused naming the file and
//! both versions, an unversioned one of the current layout is migrated; results of another
//! facetwin build are never mixed in; `study merge` leaves its inputs byte for byte unchanged;
//! a stored case that cannot be read is an error; and a write error stops `study run` at once.

use facetwin::study::db::{ResultsDb, FACETWIN_VERSION, SCHEMA_VERSION, UNKNOWN_VERSION};
use facetwin::study::{self, design, CaseResult, RunOptions, Shard, Study, StudyError};
use std::path::{Path, PathBuf};
use std::process::Command;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// A 4-case study (PI / ROC × two friction spreads) on the 4-support test face.
fn four_cases(dir: &Path) -> PathBuf {
    let path = dir.join("four.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"four\"\nbase = \"{}\"\nseed = 11\n\n[[axis]]\nkey = \"controller.kind\"\n\
             values = [\"pi\", \"roc\"]\n\n[[axis]]\nkey = \"floor.friction_spread\"\n\
             values = [0.0, 0.1]\n",
            fixtures().join("face-small.toml").display()
        ),
    )
    .unwrap();
    path
}

/// A database of the four-case study holding `ids` as failed cases (no simulation run).
fn database_with(dir: &Path, name: &str, ids: &[u64]) -> PathBuf {
    let study = Study::load(&four_cases(dir)).unwrap();
    let cases = design::cases(&study);
    let path = dir.join(name);
    let mut db = ResultsDb::open(&path).unwrap();
    db.bind_study(&study, &cases).unwrap();
    for &id in ids {
        db.insert(&CaseResult {
            case: cases[id as usize].clone(),
            metrics: None,
            error: Some("not run (test)".into()),
            wall_secs: 0.0,
        })
        .unwrap();
    }
    path
}

fn sql(path: &Path, statements: &str) {
    rusqlite::Connection::open(path)
        .unwrap()
        .execute_batch(statements)
        .unwrap();
}

fn user_version(path: &Path) -> i64 {
    rusqlite::Connection::open(path)
        .unwrap()
        .query_row("PRAGMA user_version", [], |r| r.get(0))
        .unwrap()
}

fn err_text<T>(r: Result<T, StudyError>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_new_database_carries_the_schema_version_and_the_facetwin_version() {
    let dir = tempfile::tempdir().unwrap();
    let path = database_with(dir.path(), "new.sqlite", &[0]);
    assert_eq!(user_version(&path), SCHEMA_VERSION);
    let db = ResultsDb::open_read_only(&path).unwrap();
    assert_eq!(
        db.meta("facetwin_version").unwrap().as_deref(),
        Some(FACETWIN_VERSION)
    );
}

#[test]
fn a_database_of_a_newer_facetwin_is_refused_naming_the_file_and_both_versions() {
    let dir = tempfile::tempdir().unwrap();
    let path = database_with(dir.path(), "newer.sqlite", &[0]);
    let newer = SCHEMA_VERSION + 1;
    sql(&path, &format!("PRAGMA user_version = {newer};"));
    let before = std::fs::read(&path).unwrap();
    for e in [
        err_text(ResultsDb::open(&path)),
        err_text(ResultsDb::open_read_only(&path)),
        err_text(
            ResultsDb::open(&dir.path().join("into.sqlite")).and_then(|mut d| d.merge_from(&path)),
        ),
    ] {
        assert!(e.contains("newer.sqlite"), "{e}");
        assert!(e.contains("newer facetwin"), "{e}");
        assert!(e.contains(&format!("schema version {newer}")), "{e}");
        assert!(e.contains(&format!("up to {SCHEMA_VERSION}")), "{e}");
    }
    // refused without touching it, and the command line says the same and fails
    assert_eq!(std::fs::read(&path).unwrap(), before);
    let out = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .args(["study", "export", "--db"])
        .arg(&path)
        .arg("--csv")
        .arg(dir.path().join("x.csv"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!("schema version {newer}")),
        "{stderr}"
    );
}

#[test]
fn an_unversioned_database_of_the_current_layout_is_migrated() {
    let dir = tempfile::tempdir().unwrap();
    let path = database_with(dir.path(), "old.sqlite", &[0, 2]);
    // what an earlier build wrote: no user_version, no facetwin_version
    sql(
        &path,
        "PRAGMA user_version = 0; DELETE FROM meta WHERE key = 'facetwin_version';",
    );
    // read-only, it is read as it is and left unversioned
    let ro = ResultsDb::open_read_only(&path).unwrap();
    assert_eq!(ro.finished_ids().unwrap().len(), 2);
    drop(ro);
    assert_eq!(user_version(&path), 0);
    // opened for writing, it is migrated, its cases kept
    let mut db = ResultsDb::open(&path).unwrap();
    assert_eq!(user_version(&path), SCHEMA_VERSION);
    assert_eq!(db.finished_ids().unwrap().len(), 2);
    assert_eq!(
        db.facetwin_version().unwrap().as_deref(),
        Some(UNKNOWN_VERSION)
    );
    // and resuming it with this build is refused, naming both builds
    let s = Study::load(&dir.path().join("four.toml")).unwrap();
    let e = err_text(db.bind_study(&s, &design::cases(&s)));
    assert!(
        e.contains("old.sqlite") && e.contains(UNKNOWN_VERSION),
        "{e}"
    );
    assert!(
        e.contains(&format!("this is facetwin {FACETWIN_VERSION}")),
        "{e}"
    );
}

#[test]
fn an_unversioned_database_of_another_layout_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("foreign.sqlite");
    sql(
        &path,
        "CREATE TABLE cases (id INTEGER PRIMARY KEY, what TEXT);",
    );
    let e = err_text(ResultsDb::open(&path));
    assert!(e.contains("foreign.sqlite") && e.contains("`meta`"), "{e}");
    assert_eq!(user_version(&path), 0, "not marked as migrated");
}

#[test]
fn resuming_with_another_facetwin_version_is_refused_naming_both() {
    let dir = tempfile::tempdir().unwrap();
    let path = database_with(dir.path(), "other-build.sqlite", &[1]);
    sql(
        &path,
        "UPDATE meta SET value = '0.0.1-old' WHERE key = 'facetwin_version';",
    );
    let s = Study::load(&dir.path().join("four.toml")).unwrap();
    let e = err_text(study::run(
        &s,
        &path,
        &RunOptions {
            shard: Shard::ALL,
            jobs: 1,
            progress: false,
        },
    ));
    assert!(e.contains("other-build.sqlite"), "{e}");
    assert!(e.contains("facetwin 0.0.1-old"), "{e}");
    assert!(e.contains(&format!("facetwin {FACETWIN_VERSION}")), "{e}");
    // nothing ran into it
    let db = ResultsDb::open_read_only(&path).unwrap();
    assert_eq!(db.finished_ids().unwrap().len(), 1);
    // nor does it merge with results of this build
    let this = database_with(dir.path(), "this-build.sqlite", &[0]);
    let e = err_text(ResultsDb::open(&this).and_then(|mut d| d.merge_from(&path)));
    assert!(
        e.contains("0.0.1-old") && e.contains(FACETWIN_VERSION),
        "{e}"
    );
}

#[test]
fn merge_leaves_its_inputs_unchanged_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let a = database_with(dir.path(), "a.sqlite", &[0, 2]);
    let b = database_with(dir.path(), "b.sqlite", &[1, 3]);
    // a rollback-journal input: opening it for writing would switch it to WAL
    for p in [&a, &b] {
        sql(p, "PRAGMA journal_mode = DELETE;");
    }
    let before: Vec<Vec<u8>> = [&a, &b].iter().map(|p| std::fs::read(p).unwrap()).collect();
    let into = dir.path().join("merged.sqlite");
    let out = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .args(["study", "merge"])
        .args([&a, &b])
        .arg("--into")
        .arg(&into)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for (p, bytes) in [&a, &b].iter().zip(&before) {
        assert!(
            std::fs::read(p).unwrap() == *bytes,
            "{} changed",
            p.display()
        );
    }
    let merged = ResultsDb::open_read_only(&into).unwrap();
    assert_eq!(merged.finished_ids().unwrap().len(), 4);
    assert_eq!(
        merged.facetwin_version().unwrap().as_deref(),
        Some(FACETWIN_VERSION)
    );
    // export and report read read-only too
    let csv = dir.path().join("a.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .args(["study", "export", "--db"])
        .arg(&a)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(std::fs::read(&a).unwrap(), before[0]);
}

#[test]
fn a_stored_case_that_cannot_be_read_is_an_error_not_a_case_to_run_again() {
    let dir = tempfile::tempdir().unwrap();
    let path = database_with(dir.path(), "damaged.sqlite", &[0, 1]);
    sql(&path, "UPDATE cases SET seed = 'garbage' WHERE id = 1;");
    let db = ResultsDb::open(&path).unwrap();
    let e = err_text(db.finished_ids());
    assert!(
        e.contains("damaged.sqlite") && e.contains("row 1") && e.contains("`seed`"),
        "{e}"
    );
    drop(db);
    let s = Study::load(&dir.path().join("four.toml")).unwrap();
    let e = err_text(study::run(
        &s,
        &path,
        &RunOptions {
            shard: Shard::ALL,
            jobs: 1,
            progress: false,
        },
    ));
    assert!(e.contains("row 1"), "{e}");
    let c = rusqlite::Connection::open(&path).unwrap();
    let n: i64 = c
        .query_row("SELECT COUNT(*) FROM cases", [], |r| r.get(0))
        .unwrap();
    assert_eq!(n, 2, "no case ran");
}

#[test]
fn a_write_error_stops_the_run_at_once_keeping_what_was_stored() {
    let dir = tempfile::tempdir().unwrap();
    let path = database_with(dir.path(), "full.sqlite", &[]);
    // the second case stored fails, as on a full disk
    sql(
        &path,
        "CREATE TRIGGER full BEFORE INSERT ON cases WHEN (SELECT COUNT(*) FROM cases) >= 1 \
         BEGIN SELECT RAISE(ABORT, 'simulated full disk'); END;",
    );
    let out = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .args(["study", "run"])
        .arg(dir.path().join("four.toml"))
        .arg("--db")
        .arg(&path)
        .args(["--jobs", "1", "--quiet"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(stderr.contains("simulated full disk"), "{stderr}");
    assert!(
        stderr.contains("the run stopped: 1 cases stored"),
        "{stderr}"
    );
    // one worker: the second case failed to store while the third ran; the fourth never started
    let not_started: usize = stderr
        .split("cases stored by this run, ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no count in {stderr}"));
    assert!(not_started >= 1, "{stderr}");
    let db = ResultsDb::open_read_only(&path).unwrap();
    assert_eq!(
        db.finished_ids().unwrap().len(),
        1,
        "what was stored is kept"
    );
}

//! The results database (SQLite). One row per finished case in `cases` (its parameters in
//! `params`, per-cycle figures in `cycles`, each pull in `pulls`, the final per-support offsets
//! in `offsets`), written in one transaction per case, so a killed run loses at most the cases
//! in flight and a case is never stored twice (its id is the primary key). `meta` holds the
//! study's name, definition and a hash of its base scenario and case list: a database only
//! ever holds one study. Tables and columns: `docs/studies.md`.

use super::case_metrics::{column_names, CaseMetrics, Column};
use super::{Case, CaseResult, Study, StudyError};
use crate::face::FaceMetrics;
use rusqlite::{params, Connection, OpenFlags, OptionalExtension};
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// The layout version this facetwin writes and reads (`PRAGMA user_version`). 0 is the
/// unversioned layout of earlier builds, migrated on opening for writing.
pub const SCHEMA_VERSION: i64 = 1;

/// The version of facetwin that writes a database, kept in `meta.facetwin_version` and mixed
/// into the study's fingerprint.
pub const FACETWIN_VERSION: &str = env!("CARGO_PKG_VERSION");

/// What `meta.facetwin_version` says in a database migrated from the unversioned layout.
pub const UNKNOWN_VERSION: &str = "unknown (written before schema version 1)";

/// The migrations, in order: entry k takes a database from version k to k + 1.
const MIGRATIONS: [fn(&rusqlite::Transaction) -> rusqlite::Result<()>; 1] = [migrate_0_to_1];

/// 0 → 1: the tables stay as they are; the build that wrote the results is recorded as
/// unknown, so resuming such a study with this build is refused instead of mixing results.
fn migrate_0_to_1(tx: &rusqlite::Transaction) -> rusqlite::Result<()> {
    tx.execute(
        "INSERT OR IGNORE INTO meta (key, value) \
         SELECT 'facetwin_version', ?1 WHERE EXISTS (SELECT 1 FROM meta WHERE key = 'study_hash')",
        [UNKNOWN_VERSION],
    )?;
    Ok(())
}

fn schema() -> String {
    let cols = |columns: &[Column]| {
        columns
            .iter()
            .map(|c| format!("{} REAL", c.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
         CREATE TABLE IF NOT EXISTS cases (
             id INTEGER PRIMARY KEY, point INTEGER NOT NULL, replicate INTEGER NOT NULL,
             seed INTEGER NOT NULL, controller TEXT, supports INTEGER, stable INTEGER NOT NULL,
             error TEXT, cycles_done INTEGER NOT NULL, simulated_s REAL NOT NULL,
             steps INTEGER NOT NULL, events INTEGER NOT NULL, {}, wall_secs REAL NOT NULL);
         CREATE TABLE IF NOT EXISTS params (
             case_id INTEGER NOT NULL, key TEXT NOT NULL, value TEXT NOT NULL, number REAL,
             PRIMARY KEY (case_id, key));
         CREATE TABLE IF NOT EXISTS cycles (
             case_id INTEGER NOT NULL, cycle INTEGER NOT NULL, end_s REAL NOT NULL, {},
             PRIMARY KEY (case_id, cycle));
         CREATE TABLE IF NOT EXISTS pulls (
             case_id INTEGER NOT NULL, cycle INTEGER NOT NULL, support INTEGER NOT NULL,
             max_abs_error_mm REAL, mean_abs_error_mm REAL, rms_error_mm REAL,
             base_travel_mm REAL, PRIMARY KEY (case_id, cycle, support));
         CREATE TABLE IF NOT EXISTS offsets (
             case_id INTEGER NOT NULL, support INTEGER NOT NULL, base_offset_mm REAL,
             pan_offset_mm REAL, PRIMARY KEY (case_id, support));",
        cols(&CaseMetrics::COLUMNS),
        cols(CaseMetrics::CYCLE_COLUMNS)
    )
}

/// `path` as an SQLite URI that opens it read-only (`mode=ro`), with the characters a URI
/// reserves percent-encoded.
fn read_only_uri(path: &Path) -> String {
    let mut uri = String::from("file:");
    for b in path.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            uri.push(char::from(b));
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri.push_str("?mode=ro");
    uri
}

fn no_database(path: &Path) -> StudyError {
    StudyError::Db {
        path: path.to_path_buf(),
        message: "no such results database".into(),
    }
}

/// `PRAGMA user_version`.
fn schema_version(conn: &Connection) -> rusqlite::Result<i64> {
    conn.pragma_query_value(None, "user_version", |r| r.get(0))
}

fn has_table(conn: &Connection, name: &str) -> rusqlite::Result<bool> {
    conn.query_row(
        "SELECT EXISTS (SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?1)",
        [name],
        |r| r.get(0),
    )
}

/// The tables and their columns, in order.
fn layout(conn: &Connection) -> rusqlite::Result<Vec<(String, Vec<String>)>> {
    let mut out = Vec::new();
    for table in ["meta", "cases", "params", "cycles", "pulls", "offsets"] {
        let mut st = conn.prepare("SELECT name FROM pragma_table_info(?1)")?;
        let cols = st
            .query_map([table], |r| r.get(0))?
            .collect::<rusqlite::Result<Vec<String>>>()?;
        out.push((table.to_string(), cols));
    }
    Ok(out)
}

/// Whether an unversioned database has the tables and columns of version 1 (the only
/// unversioned layout this facetwin migrates); the message says which table differs.
fn check_layout(conn: &Connection) -> Result<(), String> {
    let expected = Connection::open_in_memory()
        .and_then(|m| m.execute_batch(&schema()).map(|()| m))
        .and_then(|m| layout(&m))
        .map_err(|e| e.to_string())?;
    let found = layout(conn).map_err(|e| e.to_string())?;
    for ((table, want), (_, have)) in expected.iter().zip(&found) {
        if want != have {
            return Err(format!(
                "an unversioned database (schema version 0) whose table `{table}` is not \
                 the layout facetwin {FACETWIN_VERSION} migrates (columns {have:?}): it cannot \
                 be read"
            ));
        }
    }
    Ok(())
}

/// The text of a parameter value: strings bare, everything else as TOML writes it.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn value_number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Boolean(b) => Some(f64::from(u8::from(*b))),
        _ => None,
    }
}

/// FNV-1a, 64 bit: the study's fingerprint (stable across runs and machines).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The fingerprint of a study: the facetwin version, its base scenario and every case's
/// parameters and seed.
pub fn study_hash(study: &Study, cases: &[Case]) -> String {
    let mut text = format!("facetwin {FACETWIN_VERSION}\n{}", study.base_text);
    for c in cases {
        text.push_str(&format!("\n{}|{}", c.id, c.describe()));
    }
    format!("{:016x}", fnv1a(text.as_bytes()))
}

/// An open results database.
pub struct ResultsDb {
    conn: Connection,
    path: PathBuf,
}

impl ResultsDb {
    /// Open for writing, creating it and its tables if needed and migrating a database of an
    /// older layout to [`SCHEMA_VERSION`]; a database of a newer facetwin is refused.
    pub fn open(path: &Path) -> Result<Self, StudyError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| StudyError::Db {
                path: path.to_path_buf(),
                message: format!("cannot create its folder: {e}"),
            })?;
        }
        let conn = Connection::open(path).map_err(|e| StudyError::Db {
            path: path.to_path_buf(),
            message: format!("cannot open: {e}"),
        })?;
        let mut db = Self {
            conn,
            path: path.to_path_buf(),
        };
        db.check_not_newer()?;
        db.conn
            .execute_batch("PRAGMA journal_mode = WAL; PRAGMA synchronous = NORMAL;")
            .map_err(|e| db.err(e))?;
        db.upgrade()?;
        Ok(db)
    }

    /// Open an existing database for writing (an error if there is none or it holds no study).
    pub fn open_existing(path: &Path) -> Result<Self, StudyError> {
        if !path.is_file() {
            return Err(no_database(path));
        }
        let db = Self::open(path)?;
        db.require_study()?;
        Ok(db)
    }

    /// Open an existing database read-only (`SQLITE_OPEN_READ_ONLY`): nothing in it changes,
    /// not even its journal mode. An unversioned database of the current layout is read as it
    /// is; one of a newer facetwin is refused.
    pub fn open_read_only(path: &Path) -> Result<Self, StudyError> {
        if !path.is_file() {
            return Err(no_database(path));
        }
        let flags = OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        let conn = Connection::open_with_flags(path, flags).map_err(|e| StudyError::Db {
            path: path.to_path_buf(),
            message: format!("cannot open read-only: {e}"),
        })?;
        let db = Self {
            conn,
            path: path.to_path_buf(),
        };
        if db.check_not_newer()? == 0 {
            check_layout(&db.conn).map_err(|m| db.err(m))?;
        }
        db.require_study()?;
        Ok(db)
    }

    fn require_study(&self) -> Result<(), StudyError> {
        if self.meta("study_hash")?.is_none() {
            return Err(self.err("holds no study (was it written by `facetwin study run`?)"));
        }
        Ok(())
    }

    /// The layout version (`PRAGMA user_version`), refused when newer than this facetwin's.
    fn check_not_newer(&self) -> Result<i64, StudyError> {
        let found = schema_version(&self.conn).map_err(|e| self.err(e))?;
        if found > SCHEMA_VERSION {
            return Err(StudyError::NewerDatabase {
                path: self.path.clone(),
                found,
                supported: SCHEMA_VERSION,
            });
        }
        Ok(found)
    }

    /// Bring the layout to [`SCHEMA_VERSION`] in one transaction: a new database gets the
    /// tables, an older one its migrations.
    fn upgrade(&mut self) -> Result<(), StudyError> {
        let path = self.path.clone();
        let e = |e: rusqlite::Error| StudyError::Db {
            path: path.clone(),
            message: format!("migrating the database: {e}"),
        };
        let tx = self
            .conn
            .transaction_with_behavior(rusqlite::TransactionBehavior::Immediate)
            .map_err(e)?;
        let found = schema_version(&tx).map_err(e)?;
        if found == SCHEMA_VERSION {
            return Ok(());
        }
        if found == 0 && !has_table(&tx, "cases").map_err(e)? {
            tx.execute_batch(&schema()).map_err(e)?;
        } else {
            if found == 0 {
                check_layout(&tx).map_err(|message| StudyError::Db {
                    path: path.clone(),
                    message,
                })?;
            }
            for migrate in &MIGRATIONS[found as usize..] {
                migrate(&tx).map_err(e)?;
            }
        }
        tx.pragma_update(None, "user_version", SCHEMA_VERSION)
            .map_err(e)?;
        tx.commit().map_err(e)
    }

    fn err(&self, e: impl std::fmt::Display) -> StudyError {
        StudyError::Db {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    /// A `meta` value.
    pub fn meta(&self, key: &str) -> Result<Option<String>, StudyError> {
        self.conn
            .query_row("SELECT value FROM meta WHERE key = ?1", [key], |r| r.get(0))
            .optional()
            .map_err(|e| self.err(e))
    }

    /// The facetwin version that wrote the study's results (`None` before a study is bound).
    pub fn facetwin_version(&self) -> Result<Option<String>, StudyError> {
        if self.meta("study_hash")?.is_none() {
            return Ok(None);
        }
        Ok(Some(
            self.meta("facetwin_version")?
                .unwrap_or_else(|| UNKNOWN_VERSION.to_string()),
        ))
    }

    /// Record `study` as this database's study, or check it is the one already recorded by
    /// this facetwin version.
    pub fn bind_study(&mut self, study: &Study, cases: &[Case]) -> Result<(), StudyError> {
        if let Some(stored) = self.facetwin_version()? {
            if stored != FACETWIN_VERSION {
                return Err(StudyError::OtherBuild {
                    path: self.path.clone(),
                    stored,
                    running: FACETWIN_VERSION.to_string(),
                });
            }
        }
        let hash = study_hash(study, cases);
        match self.meta("study_hash")? {
            Some(h) if h == hash => Ok(()),
            Some(h) => Err(self.err(format!(
                "holds another study (fingerprint {h}; `{}` is {hash}: its base scenario or \
                 axes changed): use a new --db",
                study.source.display()
            ))),
            None => {
                let axes: Vec<&str> = study.axes.iter().map(|a| a.key.as_str()).collect();
                let definition = serde_json::json!({
                    "name": study.name,
                    "description": study.description,
                    "base": study.base_path,
                    "seed": study.seed,
                    "replicates": study.replicates,
                    "method": study.method,
                    "samples": study.samples,
                    "axes": study.axes,
                    "total_cases": cases.len(),
                });
                let path = self.path.clone();
                let tx = self.conn.transaction().map_err(|e| StudyError::Db {
                    path: path.clone(),
                    message: e.to_string(),
                })?;
                for (k, v) in [
                    ("study_hash", hash),
                    ("facetwin_version", FACETWIN_VERSION.to_string()),
                    ("study_name", study.name.clone()),
                    ("axes", serde_json::to_string(&axes).unwrap_or_default()),
                    ("definition", definition.to_string()),
                    ("total_cases", cases.len().to_string()),
                ] {
                    tx.execute(
                        "INSERT INTO meta (key, value) VALUES (?1, ?2)",
                        params![k, v],
                    )
                    .map_err(|e| StudyError::Db {
                        path: path.clone(),
                        message: e.to_string(),
                    })?;
                }
                tx.commit().map_err(|e| StudyError::Db {
                    path,
                    message: e.to_string(),
                })
            }
        }
    }

    /// How many cases the study has (`meta.total_cases`).
    pub fn total_cases(&self) -> Result<u64, StudyError> {
        let text = self
            .meta("total_cases")?
            .ok_or_else(|| self.err("meta.total_cases is missing"))?;
        text.parse()
            .map_err(|_| self.err(format!("meta.total_cases is not a count ({text:?})")))
    }

    /// The stored cases of `shard`: how many, and how many of them failed (diverged or did not
    /// finish their cycles; `stable = 0`).
    pub fn counts(&self, shard: super::Shard) -> Result<StoredCounts, StudyError> {
        let count = i64::try_from(shard.count).map_err(|e| self.err(e))?;
        self.conn
            .query_row(
                "SELECT COUNT(*), COALESCE(SUM(stable = 0), 0) FROM cases WHERE id % ?1 = ?2",
                params![count, shard.index as i64 - 1],
                |r| {
                    Ok(StoredCounts {
                        stored: r.get::<_, i64>(0)? as u64,
                        failed: r.get::<_, i64>(1)? as u64,
                    })
                },
            )
            .map_err(|e| self.err(e))
    }

    /// Ids of the cases stored. A stored case whose id, design point, replicate or seed
    /// cannot be read is an error naming it (not a case to run again).
    pub fn finished_ids(&self) -> Result<HashSet<u64>, StudyError> {
        let mut st = self
            .conn
            .prepare("SELECT id, point, replicate, seed FROM cases ORDER BY id")
            .map_err(|e| self.err(e))?;
        let mut rows = st.query([]).map_err(|e| self.err(e))?;
        let mut ids = HashSet::new();
        while let Some(r) = rows.next().map_err(|e| self.err(e))? {
            let id = r
                .get::<_, i64>(0)
                .map_or_else(|_| "?".into(), |i| i.to_string());
            for (k, column) in ["id", "point", "replicate", "seed"].iter().enumerate() {
                r.get::<_, i64>(k).map_err(|e| {
                    self.err(format!(
                        "table `cases`, row {id}: `{column}` cannot be read ({e}); the \
                         database is damaged: repair or remove that row"
                    ))
                })?;
            }
            ids.insert(r.get::<_, i64>(0).map_err(|e| self.err(e))? as u64);
        }
        Ok(ids)
    }

    /// Store one case and everything it measured, in one transaction. A case already stored
    /// is left as it is.
    pub fn insert(&mut self, r: &CaseResult) -> Result<(), StudyError> {
        let path = self.path.clone();
        let e = |e: rusqlite::Error| StudyError::Db {
            path: path.clone(),
            message: format!("storing case {}: {e}", r.case.id),
        };
        let tx = self.conn.transaction().map_err(e)?;
        let m = r.metrics.as_ref();
        let values = m.map(CaseMetrics::of_face).unwrap_or_default();
        let placeholders = (1..=CaseMetrics::COLUMNS.len() + 13)
            .map(|k| format!("?{k}"))
            .collect::<Vec<_>>()
            .join(", ");
        let sql = format!(
            "INSERT OR IGNORE INTO cases (id, point, replicate, seed, controller, supports, \
             stable, error, cycles_done, simulated_s, steps, events, {}, wall_secs) \
             VALUES ({placeholders})",
            column_names(&CaseMetrics::COLUMNS)
        );
        let mut args: Vec<rusqlite::types::Value> = vec![
            (r.case.id as i64).into(),
            (r.case.point as i64).into(),
            (r.case.replicate as i64).into(),
            (r.case.seed as i64).into(),
            m.map(|m| m.controller.clone()).into(),
            m.map(|m| m.supports as i64).into(),
            i64::from(r.ok()).into(),
            r.failure().into(),
            (m.map_or(0, |m| m.cycles.len()) as i64).into(),
            m.map_or(0.0, |m| m.sim_seconds).into(),
            (m.map_or(0, |m| m.steps) as i64).into(),
            (m.map_or(0, |m| m.events.len()) as i64).into(),
        ];
        args.extend(
            values
                .values(&CaseMetrics::COLUMNS)
                .map(rusqlite::types::Value::from),
        );
        args.push(r.wall_secs.into());
        let inserted = tx
            .execute(&sql, rusqlite::params_from_iter(args))
            .map_err(e)?;
        if inserted == 0 {
            return Ok(()); // already stored: the transaction rolls back on drop
        }
        let id = r.case.id as i64;
        for (k, v) in &r.case.params {
            tx.execute(
                "INSERT INTO params (case_id, key, value, number) VALUES (?1, ?2, ?3, ?4)",
                params![id, k, value_text(v), value_number(v)],
            )
            .map_err(e)?;
        }
        if let Some(m) = m {
            insert_measurements(&tx, id, m).map_err(e)?;
        }
        tx.commit().map_err(e)
    }

    /// The axis keys, in the study's order.
    pub fn axes(&self) -> Result<Vec<String>, StudyError> {
        let text = self.meta("axes")?.unwrap_or_else(|| "[]".into());
        serde_json::from_str(&text).map_err(|e| self.err(format!("meta.axes: {e}")))
    }

    /// Every stored case, by id.
    pub fn rows(&self) -> Result<Vec<CaseRow>, StudyError> {
        let sql = format!(
            "SELECT id, point, replicate, seed, controller, supports, stable, error, \
             cycles_done, simulated_s, steps, events, {}, wall_secs FROM cases ORDER BY id",
            column_names(&CaseMetrics::COLUMNS)
        );
        let mut st = self.conn.prepare(&sql).map_err(|e| self.err(e))?;
        let mut rows: Vec<CaseRow> = st
            .query_map([], |r| {
                let mut metrics = CaseMetrics::default();
                for c in &CaseMetrics::COLUMNS {
                    (c.set)(&mut metrics, r.get(c.name)?);
                }
                Ok(CaseRow {
                    id: r.get::<_, i64>(0)? as u64,
                    point: r.get::<_, i64>(1)? as u64,
                    replicate: r.get::<_, i64>(2)? as u64,
                    seed: r.get::<_, i64>(3)? as u64,
                    controller: r.get(4)?,
                    supports: r.get::<_, Option<i64>>(5)?.map(|s| s as usize),
                    stable: r.get::<_, i64>(6)? != 0,
                    error: r.get(7)?,
                    cycles_done: r.get::<_, i64>(8)? as usize,
                    simulated_s: r.get(9)?,
                    steps: r.get::<_, i64>(10)? as u64,
                    events: r.get::<_, i64>(11)? as u64,
                    metrics,
                    wall_secs: r.get("wall_secs")?,
                    params: Vec::new(),
                })
            })
            .map_err(|e| self.err(e))?
            .collect::<Result<_, _>>()
            .map_err(|e| self.err(e))?;
        let mut st = self
            .conn
            .prepare("SELECT case_id, key, value, number FROM params ORDER BY case_id, key")
            .map_err(|e| self.err(e))?;
        let params: Vec<(u64, String, String, Option<f64>)> = st
            .query_map([], |r| {
                Ok((r.get::<_, i64>(0)? as u64, r.get(1)?, r.get(2)?, r.get(3)?))
            })
            .map_err(|e| self.err(e))?
            .collect::<Result<_, _>>()
            .map_err(|e| self.err(e))?;
        let index: std::collections::HashMap<u64, usize> =
            rows.iter().enumerate().map(|(k, r)| (r.id, k)).collect();
        for (id, key, value, number) in params {
            if let Some(&k) = index.get(&id) {
                rows[k].params.push(Param { key, value, number });
            }
        }
        Ok(rows)
    }

    /// Final (base, pan) offsets from the least-squares lines of case `id` [mm].
    pub fn offsets(&self, id: u64) -> Result<Vec<(f64, f64)>, StudyError> {
        let mut st = self
            .conn
            .prepare(
                "SELECT base_offset_mm, pan_offset_mm FROM offsets WHERE case_id = ?1 \
                 ORDER BY support",
            )
            .map_err(|e| self.err(e))?;
        let v = st
            .query_map([id as i64], |r| Ok((r.get(0)?, r.get(1)?)))
            .map_err(|e| self.err(e))?
            .collect::<Result<_, _>>()
            .map_err(|e| self.err(e))?;
        Ok(v)
    }

    /// Copy every case of `other` that this database lacks (both must hold the same study,
    /// written by the same facetwin version). `other` is opened read-only and attached
    /// read-only: nothing in it changes. Returns how many were copied.
    pub fn merge_from(&mut self, other: &Path) -> Result<usize, StudyError> {
        let src = Self::open_read_only(other)?;
        let theirs = src.meta("study_hash")?;
        let their_build = src.facetwin_version()?.unwrap_or_default();
        let mine = self.meta("study_hash")?;
        if let Some(my_build) = self.facetwin_version()? {
            if my_build != their_build {
                return Err(StudyError::Db {
                    path: other.to_path_buf(),
                    message: format!(
                        "holds results of facetwin {their_build}, {} those of facetwin \
                         {my_build}: results of two builds are not merged",
                        self.path.display()
                    ),
                });
            }
        }
        let tx = self.conn.transaction().map_err(|e| StudyError::Db {
            path: self.path.clone(),
            message: e.to_string(),
        })?;
        let path = self.path.clone();
        let e = |e: rusqlite::Error| StudyError::Db {
            path: path.clone(),
            message: format!("merging {}: {e}", other.display()),
        };
        if let (Some(a), Some(b)) = (&mine, &theirs) {
            if a != b {
                return Err(StudyError::Db {
                    path: other.to_path_buf(),
                    message: format!(
                        "holds another study (fingerprint {b}) than {} ({a})",
                        self.path.display()
                    ),
                });
            }
        }
        tx.execute("ATTACH DATABASE ?1 AS src", [read_only_uri(other)])
            .map_err(e)?;
        if mine.is_none() {
            tx.execute("INSERT INTO meta SELECT * FROM src.meta", [])
                .map_err(e)?;
            tx.execute(
                "INSERT OR IGNORE INTO meta (key, value) VALUES ('facetwin_version', ?1)",
                [&their_build],
            )
            .map_err(e)?;
        }
        drop(src);
        tx.execute_batch(
            "CREATE TEMP TABLE new_ids AS
                 SELECT id FROM src.cases WHERE id NOT IN (SELECT id FROM main.cases);
             INSERT INTO main.cases SELECT * FROM src.cases WHERE id IN (SELECT id FROM new_ids);
             INSERT INTO main.params SELECT * FROM src.params
                 WHERE case_id IN (SELECT id FROM new_ids);
             INSERT INTO main.cycles SELECT * FROM src.cycles
                 WHERE case_id IN (SELECT id FROM new_ids);
             INSERT INTO main.pulls SELECT * FROM src.pulls
                 WHERE case_id IN (SELECT id FROM new_ids);
             INSERT INTO main.offsets SELECT * FROM src.offsets
                 WHERE case_id IN (SELECT id FROM new_ids);",
        )
        .map_err(e)?;
        let copied: i64 = tx
            .query_row("SELECT COUNT(*) FROM new_ids", [], |r| r.get(0))
            .map_err(e)?;
        tx.execute_batch("DROP TABLE new_ids;").map_err(e)?;
        tx.commit().map_err(e)?;
        self.conn.execute("DETACH DATABASE src", []).map_err(e)?;
        Ok(copied as usize)
    }
}

/// The per-cycle figures, the pulls and the final offsets of a case's face run.
fn insert_measurements(
    tx: &rusqlite::Transaction,
    id: i64,
    m: &FaceMetrics,
) -> rusqlite::Result<()> {
    let sql = format!(
        "INSERT INTO cycles (case_id, cycle, end_s, {}) VALUES (?1, ?2, ?3, {})",
        column_names(CaseMetrics::CYCLE_COLUMNS),
        (4..4 + CaseMetrics::CYCLE_COLUMNS.len())
            .map(|k| format!("?{k}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for c in &m.cycles {
        let mut a: Vec<rusqlite::types::Value> =
            vec![id.into(), (c.cycle as i64).into(), c.end_s.into()];
        a.extend(
            CaseMetrics::of_cycle(c)
                .values(CaseMetrics::CYCLE_COLUMNS)
                .map(rusqlite::types::Value::from),
        );
        tx.execute(&sql, rusqlite::params_from_iter(a))?;
        for p in &c.pulls {
            tx.execute(
                "INSERT INTO pulls VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                params![
                    id,
                    c.cycle as i64,
                    p.support as i64,
                    p.max_abs_error_mm,
                    p.mean_abs_error_mm,
                    p.rms_error_mm,
                    p.base_travel_mm
                ],
            )?;
        }
    }
    if let Some(last) = m.cycles.last() {
        for (k, (b, p)) in last
            .support_offsets_mm
            .iter()
            .zip(&last.pan_offsets_mm)
            .enumerate()
        {
            tx.execute(
                "INSERT INTO offsets VALUES (?1, ?2, ?3, ?4)",
                params![id, k as i64, b, p],
            )?;
        }
    }
    Ok(())
}

/// The cases a database holds (of one shard or all).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StoredCounts {
    /// Cases stored (finished, whether they failed or not).
    pub stored: u64,
    /// Of those, the failed ones (`stable = 0`).
    pub failed: u64,
}

/// A parameter of a stored case.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Axis key.
    pub key: String,
    /// Value as text.
    pub value: String,
    /// Value as a number, if it is one.
    pub number: Option<f64>,
}

/// A stored case.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseRow {
    /// Id.
    pub id: u64,
    /// Design point.
    pub point: u64,
    /// Replicate.
    pub replicate: u64,
    /// Seed.
    pub seed: u64,
    /// "pi" / "roc".
    pub controller: Option<String>,
    /// Supports.
    pub supports: Option<usize>,
    /// Finished its cycles with finite states.
    pub stable: bool,
    /// Why not.
    pub error: Option<String>,
    /// Cycles finished.
    pub cycles_done: usize,
    /// Simulated time [s].
    pub simulated_s: f64,
    /// Physics steps.
    pub steps: u64,
    /// Events (slips, timeouts).
    pub events: u64,
    /// The case's figures.
    pub metrics: CaseMetrics,
    /// Wall time of the case [s].
    pub wall_secs: f64,
    /// Axis values.
    pub params: Vec<Param>,
}

impl CaseRow {
    /// An axis value.
    pub fn param(&self, key: &str) -> Option<&Param> {
        self.params.iter().find(|p| p.key == key)
    }
}

/// Write one CSV row per case: id, design point, replicate, seed, each axis, the outcome, the
/// [`CaseMetrics`], and the case's wall time (`wall_secs`, the only timing column).
pub fn export_csv(db: &ResultsDb, csv: &Path) -> Result<usize, StudyError> {
    use crate::output::CsvTable;
    let axes = db.axes()?;
    let rows = db.rows()?;
    let mut header: Vec<&str> = vec!["id", "point", "replicate", "seed"];
    header.extend(axes.iter().map(String::as_str));
    header.extend([
        "controller",
        "supports",
        "stable",
        "error",
        "cycles_done",
        "simulated_s",
        "steps",
        "events",
    ]);
    header.extend(CaseMetrics::COLUMNS.iter().map(|c| c.name));
    header.push("wall_secs");
    if let Some(dir) = csv.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(crate::output::OutputError::io(dir))?;
    }
    let mut t = CsvTable::create(csv, &header)?;
    for r in &rows {
        for v in [r.id, r.point, r.replicate, r.seed] {
            t.int(v)?;
        }
        for a in &axes {
            t.text(r.param(a).map_or("", |p| p.value.as_str()))?;
        }
        t.text(r.controller.as_deref().unwrap_or_default())?;
        t.opt_int(r.supports)?;
        t.int(u8::from(r.stable))?;
        t.text(r.error.as_deref().unwrap_or_default())?;
        t.int(r.cycles_done)?;
        t.f64(r.simulated_s)?;
        t.int(r.steps)?;
        t.int(r.events)?;
        for v in r.metrics.values(&CaseMetrics::COLUMNS) {
            t.opt_f64(v)?;
        }
        t.f64(r.wall_secs)?;
        t.end_row()?;
    }
    t.flush()?;
    Ok(rows.len())
}

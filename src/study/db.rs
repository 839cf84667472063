//! The results database (SQLite). One row per finished case in `cases` (its parameters in
//! `params`, per-cycle figures in `cycles`, each pull in `pulls`, the final per-support offsets
//! in `offsets`), written in one transaction per case, so a killed run loses at most the cases
//! in flight and a case is never stored twice (its id is the primary key). `meta` holds the
//! study's name, definition and a hash of its base scenario and case list: a database only
//! ever holds one study. Tables and columns: `docs/studies.md`.

use super::case_metrics::{column_names, CaseMetrics, Column};
use super::{Case, CaseResult, Study, StudyError};
use crate::face::FaceMetrics;
use rusqlite::{params, Connection, OptionalExtension};
use std::collections::HashSet;
use std::path::{Path, PathBuf};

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

/// The fingerprint of a study: its base scenario and every case's parameters and seed.
pub fn study_hash(study: &Study, cases: &[Case]) -> String {
    let mut text = study.base_text.clone();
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
    /// Open (creating it and its tables if needed).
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
        let db = Self {
            conn,
            path: path.to_path_buf(),
        };
        db.conn
            .execute_batch(&format!(
                "PRAGMA journal_mode = WAL; PRAGMA synchronous = NORMAL; {}",
                schema()
            ))
            .map_err(|e| db.err(e))?;
        Ok(db)
    }

    /// Open an existing database (an error if there is none).
    pub fn open_existing(path: &Path) -> Result<Self, StudyError> {
        if !path.is_file() {
            return Err(StudyError::Db {
                path: path.to_path_buf(),
                message: "no such results database".into(),
            });
        }
        let db = Self::open(path)?;
        if db.meta("study_hash")?.is_none() {
            return Err(StudyError::Db {
                path: path.to_path_buf(),
                message: "holds no study (was it written by `facetwin study run`?)".into(),
            });
        }
        Ok(db)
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

    /// Record `study` as this database's study, or check it is the one already recorded.
    pub fn bind_study(&mut self, study: &Study, cases: &[Case]) -> Result<(), StudyError> {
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

    /// Ids of the cases stored.
    pub fn finished_ids(&self) -> Result<HashSet<u64>, StudyError> {
        let mut st = self
            .conn
            .prepare("SELECT id FROM cases")
            .map_err(|e| self.err(e))?;
        let ids = st
            .query_map([], |r| r.get::<_, i64>(0))
            .map_err(|e| self.err(e))?
            .filter_map(Result::ok)
            .map(|i| i as u64)
            .collect();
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

    /// Copy every case of `other` that this database lacks (both must hold the same study).
    /// Returns how many were copied.
    pub fn merge_from(&mut self, other: &Path) -> Result<usize, StudyError> {
        let src = Self::open_existing(other)?;
        let theirs = src.meta("study_hash")?;
        let mine = self.meta("study_hash")?;
        let tx = self.conn.transaction().map_err(|e| StudyError::Db {
            path: self.path.clone(),
            message: e.to_string(),
        })?;
        let path = self.path.clone();
        let e = |e: rusqlite::Error| StudyError::Db {
            path: path.clone(),
            message: format!("merging {}: {e}", other.display()),
        };
        match (&mine, &theirs) {
            (Some(a), Some(b)) if a != b => {
                return Err(StudyError::Db {
                    path: other.to_path_buf(),
                    message: format!(
                        "holds another study (fingerprint {b}) than {} ({a})",
                        self.path.display()
                    ),
                })
            }
            (None, _) => {
                tx.execute(
                    "ATTACH DATABASE ?1 AS src",
                    [other.to_string_lossy().as_ref()],
                )
                .map_err(e)?;
                tx.execute("INSERT INTO meta SELECT * FROM src.meta", [])
                    .map_err(e)?;
            }
            _ => {
                tx.execute(
                    "ATTACH DATABASE ?1 AS src",
                    [other.to_string_lossy().as_ref()],
                )
                .map_err(e)?;
            }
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

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Write one CSV row per case: id, design point, replicate, seed, each axis, the outcome, the
/// [`CaseMetrics`], and the case's wall time (`wall_secs`, the only timing column).
pub fn export_csv(db: &ResultsDb, csv: &Path) -> Result<usize, StudyError> {
    let axes = db.axes()?;
    let rows = db.rows()?;
    let mut out = String::new();
    let mut header: Vec<String> = ["id", "point", "replicate", "seed"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    header.extend(axes.iter().cloned());
    header.extend(
        [
            "controller",
            "supports",
            "stable",
            "error",
            "cycles_done",
            "simulated_s",
            "steps",
            "events",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    header.extend(CaseMetrics::COLUMNS.iter().map(|c| c.name.to_string()));
    header.push("wall_secs".into());
    out.push_str(
        &header
            .iter()
            .map(|h| csv_field(h))
            .collect::<Vec<_>>()
            .join(","),
    );
    out.push('\n');
    let num = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
    for r in &rows {
        let mut f: Vec<String> = vec![
            r.id.to_string(),
            r.point.to_string(),
            r.replicate.to_string(),
            r.seed.to_string(),
        ];
        for a in &axes {
            f.push(r.param(a).map(|p| p.value.clone()).unwrap_or_default());
        }
        f.push(r.controller.clone().unwrap_or_default());
        f.push(r.supports.map(|s| s.to_string()).unwrap_or_default());
        f.push(u8::from(r.stable).to_string());
        f.push(r.error.clone().unwrap_or_default());
        f.push(r.cycles_done.to_string());
        f.push(r.simulated_s.to_string());
        f.push(r.steps.to_string());
        f.push(r.events.to_string());
        f.extend(r.metrics.values(&CaseMetrics::COLUMNS).map(num));
        f.push(r.wall_secs.to_string());
        out.push_str(&f.iter().map(|x| csv_field(x)).collect::<Vec<_>>().join(","));
        out.push('\n');
    }
    if let Some(dir) = csv.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| crate::output::OutputError::Io {
            path: dir.to_path_buf(),
            source: e,
        })?;
    }
    std::fs::write(csv, out).map_err(|e| crate::output::OutputError::Io {
        path: csv.to_path_buf(),
        source: e,
    })?;
    Ok(rows.len())
}

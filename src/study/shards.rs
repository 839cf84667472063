//! A folder of shard databases: shard K of N writes `shard-K-of-N.sqlite`, the merge writes
//! `merged.sqlite`. [`progress`] reads how far each has got from the databases alone (opened
//! read-only), so it needs no scheduler and works while the shards run.

use super::db::{ResultsDb, StoredCounts};
use super::{Shard, StudyError};
use std::path::{Path, PathBuf};

/// The database shard `shard` writes in `dir`.
pub fn shard_db(dir: &Path, shard: Shard) -> PathBuf {
    dir.join(format!("shard-{}-of-{}.sqlite", shard.index, shard.count))
}

/// The database the shards are merged into.
pub fn merged_db(dir: &Path) -> PathBuf {
    dir.join("merged.sqlite")
}

/// `Some(shard)` when `name` is `shard-K-of-N.sqlite`.
pub fn parse_shard_db_name(name: &str) -> Option<Shard> {
    let rest = name.strip_prefix("shard-")?.strip_suffix(".sqlite")?;
    let (k, n) = rest.split_once("-of-")?;
    let (index, count) = (k.parse().ok()?, n.parse().ok()?);
    (1..=count)
        .contains(&index)
        .then_some(Shard { index, count })
}

/// How far one database has got.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DbProgress {
    /// The database.
    pub db: PathBuf,
    /// Whether it exists (a shard that has not started has none).
    pub exists: bool,
    /// Cases it should end up holding.
    pub cases: u64,
    /// What it holds.
    pub stored: StoredCounts,
}

impl DbProgress {
    /// Cases stored that finished their cycles with finite states.
    pub fn done(&self) -> u64 {
        self.stored.stored - self.stored.failed
    }

    /// Cases stored that failed (they count as finished: they are not run again).
    pub fn failed(&self) -> u64 {
        self.stored.failed
    }

    /// Cases not stored yet.
    pub fn left(&self) -> u64 {
        self.cases.saturating_sub(self.stored.stored)
    }

    /// Whether every case is stored.
    pub fn finished(&self) -> bool {
        self.exists && self.left() == 0
    }
}

/// How far a sharded study in a folder has got.
#[derive(Debug, Clone)]
pub struct FolderProgress {
    /// The study's name (`meta.study_name`).
    pub study: String,
    /// Its fingerprint (`meta.study_hash`), the same in every database of the folder.
    pub study_hash: String,
    /// Cases in the study.
    pub total_cases: u64,
    /// Shard K is entry K − 1.
    pub shards: Vec<(Shard, DbProgress)>,
    /// `merged.sqlite`.
    pub merged: DbProgress,
}

impl FolderProgress {
    /// Done, failed and left summed over the shards.
    pub fn shard_totals(&self) -> (u64, u64, u64) {
        self.shards.iter().fold((0, 0, 0), |(d, f, l), (_, p)| {
            (d + p.done(), f + p.failed(), l + p.left())
        })
    }
}

fn folder_err(dir: &Path, message: impl Into<String>) -> StudyError {
    StudyError::Db {
        path: dir.to_path_buf(),
        message: message.into(),
    }
}

/// The number of shards of the study in `dir`, from the names of its shard databases (all
/// must agree).
pub fn shard_count(dir: &Path) -> Result<u64, StudyError> {
    let entries = std::fs::read_dir(dir).map_err(|source| StudyError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut count: Option<(u64, String)> = None;
    for entry in entries {
        let entry = entry.map_err(|source| StudyError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(shard) = parse_shard_db_name(&name) else {
            continue;
        };
        match &count {
            Some((n, first)) if *n != shard.count => {
                return Err(folder_err(
                    dir,
                    format!(
                        "holds shards of two splits ({first} and {name}): one folder holds one \
                         sharded study"
                    ),
                ))
            }
            Some(_) => {}
            None => count = Some((shard.count, name)),
        }
    }
    count.map(|(n, _)| n).ok_or_else(|| {
        folder_err(
            dir,
            "holds no shard databases (shard-K-of-N.sqlite, written by `facetwin study run \
             --shard K/N` or `facetwin study submit`)",
        )
    })
}

/// One database's counts, opened read-only; `None` when it does not exist. Returns its study
/// fingerprint, name and case count beside.
fn read(
    db: &Path,
    shard: Shard,
) -> Result<Option<(StoredCounts, String, String, u64)>, StudyError> {
    if !db.is_file() {
        return Ok(None);
    }
    let d = ResultsDb::open_read_only(db)?;
    let hash = d.meta("study_hash")?.unwrap_or_default();
    let name = d.meta("study_name")?.unwrap_or_default();
    Ok(Some((d.counts(shard)?, hash, name, d.total_cases()?)))
}

/// How far the `count` shards in `dir` and their merge have got, read from the databases
/// (opened read-only). Every database must hold the same study.
pub fn progress(dir: &Path, count: u64) -> Result<FolderProgress, StudyError> {
    let mut found = Vec::new();
    for index in 1..=count {
        let shard = Shard { index, count };
        let db = shard_db(dir, shard);
        let r = read(&db, shard)?;
        found.push((shard, db, r));
    }
    let merged_path = merged_db(dir);
    let merged = read(&merged_path, Shard::ALL)?;
    let mut first: Option<(String, String, u64, PathBuf)> = None;
    for (db, r) in found
        .iter()
        .map(|(_, db, r)| (db, r))
        .chain(std::iter::once((&merged_path, &merged)))
    {
        let Some((_, hash, name, total)) = r else {
            continue;
        };
        match &first {
            Some((h, _, _, first_db)) if h != hash => {
                return Err(folder_err(
                    db,
                    format!(
                        "holds another study (fingerprint {hash}) than {} ({h})",
                        first_db.display()
                    ),
                ))
            }
            Some(_) => {}
            None => first = Some((hash.clone(), name.clone(), *total, db.clone())),
        }
    }
    let (study_hash, study, total_cases, _) = first.ok_or_else(|| {
        folder_err(
            dir,
            format!("none of the {count} shard databases has been written yet"),
        )
    })?;
    let entry =
        |db: PathBuf, cases: u64, r: Option<(StoredCounts, String, String, u64)>| DbProgress {
            db,
            exists: r.is_some(),
            cases,
            stored: r.map(|r| r.0).unwrap_or_default(),
        };
    Ok(FolderProgress {
        study,
        study_hash,
        total_cases,
        shards: found
            .into_iter()
            .map(|(shard, db, r)| (shard, entry(db, shard.size(total_cases), r)))
            .collect(),
        merged: entry(merged_path, total_cases, merged),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_names_read_back() {
        let s = Shard {
            index: 3,
            count: 12,
        };
        let p = shard_db(Path::new("/r"), s);
        assert_eq!(p, Path::new("/r/shard-3-of-12.sqlite"));
        assert_eq!(parse_shard_db_name("shard-3-of-12.sqlite"), Some(s));
        for bad in [
            "shard-0-of-2.sqlite",
            "shard-3-of-2.sqlite",
            "shard-1-of-2.db",
            "merged.sqlite",
            "shard-x-of-2.sqlite",
        ] {
            assert_eq!(parse_shard_db_name(bad), None, "{bad}");
        }
    }

    #[test]
    fn shard_sizes_add_up_to_the_study() {
        for total in 0..40u64 {
            for count in 1..12u64 {
                let sum: u64 = (1..=count)
                    .map(|index| Shard { index, count }.size(total))
                    .sum();
                assert_eq!(sum, total, "{total} cases in {count} shards");
                for index in 1..=count {
                    let s = Shard { index, count };
                    let n = (0..total).filter(|&id| s.contains(id)).count() as u64;
                    assert_eq!(s.size(total), n);
                }
            }
        }
    }
}

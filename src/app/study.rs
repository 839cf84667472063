//! `facetwin study run`, `merge`, `export` and `report`: what-if studies of face straightness
//! from their file to a results database, and from the database to CSV and a report.

use crate::study::db::{self, ResultsDb};
use crate::study::report::{self, ReportSummary};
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

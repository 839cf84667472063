//! The checks of a scenario's values: each failure names the file and the key
//! (`controller.roc.k1_per_s`) with the range it broke, and reading and parsing errors name the
//! file (TOML syntax errors and unknown keys with the parser's line and column).

use super::{ScenarioError, MAX_SUBSTEPS_PER_PERIOD, MAX_SUBSTEP_S, MIN_SUBSTEP_S};
use std::path::Path;

/// Range checks that name the file and key of a failing value.
pub(crate) struct Checker<'a> {
    pub(crate) path: &'a Path,
}

impl Checker<'_> {
    pub(crate) fn fail(&self, key: &str, message: impl Into<String>) -> ScenarioError {
        ScenarioError::Invalid {
            path: self.path.to_path_buf(),
            key: key.to_string(),
            message: message.into(),
        }
    }
    pub(crate) fn positive(&self, key: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.fail(
                key,
                format!("must be a finite number > 0 (got {})", show(v)),
            ))
        }
    }
    pub(crate) fn non_negative(&self, key: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.fail(
                key,
                format!("must be a finite number ≥ 0 (got {})", show(v)),
            ))
        }
    }
    pub(crate) fn finite(&self, key: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.fail(key, format!("must be finite (got {})", show(v))))
        }
    }
    pub(crate) fn within(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v > lo && v <= hi {
            Ok(v)
        } else {
            Err(self.fail(
                key,
                format!("must be in ({}, {}] (got {})", show(lo), show(hi), show(v)),
            ))
        }
    }
    /// `v` in the closed range [lo, hi].
    pub(crate) fn range(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(v)
        } else {
            Err(self.fail(
                key,
                format!("must be in [{}, {}] (got {})", show(lo), show(hi), show(v)),
            ))
        }
    }
    /// A count `n` from `lo` to `hi`.
    pub(crate) fn count(
        &self,
        key: &str,
        n: usize,
        lo: usize,
        hi: usize,
    ) -> Result<usize, ScenarioError> {
        if (lo..=hi).contains(&n) {
            Ok(n)
        } else {
            Err(self.fail(key, format!("must be {lo} to {hi} (got {n})")))
        }
    }
    /// A plant sub-step that fits its period: at most the period and at most
    /// [`MAX_SUBSTEPS_PER_PERIOD`] of them in it (`period_key` names the period in messages).
    pub(crate) fn substep(
        &self,
        key: &str,
        substep_s: f64,
        period_key: &str,
        period_s: f64,
    ) -> Result<f64, ScenarioError> {
        let substep_s = self.range(key, substep_s, MIN_SUBSTEP_S, MAX_SUBSTEP_S)?;
        if substep_s > period_s * (1.0 + 1e-9) {
            return Err(self.fail(
                key,
                format!(
                    "must not exceed {period_key} ({}) (got {})",
                    show(period_s),
                    show(substep_s)
                ),
            ));
        }
        let ratio = period_s / substep_s;
        if ratio > MAX_SUBSTEPS_PER_PERIOD * (1.0 + 1e-9) {
            return Err(self.fail(
                key,
                format!(
                    "gives {} sub-steps per {period_key} ({}); at most \
                     {MAX_SUBSTEPS_PER_PERIOD} (use a sub-step ≥ {})",
                    show(ratio.round()),
                    show(period_s),
                    show(period_s / MAX_SUBSTEPS_PER_PERIOD)
                ),
            ));
        }
        Ok(substep_s)
    }
}

/// `v` for a message: as written for everyday magnitudes, in exponent form for the very large
/// and very small (`1e300`, not three hundred digits).
pub(crate) fn show(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e7).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A scenario file's text, or an error naming the file.
pub(crate) fn read_file(path: &Path) -> Result<String, ScenarioError> {
    std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// TOML text into `T`, syntax errors and unknown keys reported with `path`, line and column.
pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(
    text: &str,
    path: &Path,
) -> Result<T, ScenarioError> {
    toml::from_str(text).map_err(|e| ScenarioError::Parse {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })
}

/// The written name, else the file stem, else `fallback`.
pub(crate) fn name_or_stem(name: Option<&str>, path: &Path, fallback: &str) -> String {
    name.map(str::to_string).unwrap_or_else(|| {
        path.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| fallback.into())
    })
}

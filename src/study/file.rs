//! The study file (TOML): a base face scenario, the axes to vary and how to sample them.
//!
//! ```toml
//! name = "pi-vs-roc"
//! base = "../scenarios/face-50.toml"   # relative to this file
//! seed = 1                              # sampling and replicate seeds
//! replicates = 2                        # seeds per design point: seed, seed + 1, …
//!
//! [design]
//! method = "grid"                       # or "random" / "latin-hypercube" (with `samples`)
//!
//! [[axis]]
//! key = "controller.kind"               # any dotted key of the face scenario
//! values = ["pi", "roc"]                # a list (grid, or categorical when sampled) …
//!
//! [[axis]]
//! key = "floor.friction_spread"
//! min = 0.0                             # … or a range: `steps` points on a grid,
//! max = 0.1                             #   uniform / stratified draws when sampled
//! steps = 3
//! ```
//!
//! Every case's scenario is validated when the study is loaded, so a value the face scenario
//! rejects is an error naming the study file, the axis and the scenario key.

use super::StudyError;
use crate::face::config::set_dotted;
use crate::face::FaceScenario;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Most seeds per design point.
pub const MAX_REPLICATES: usize = 1000;
/// Most design points of a random or Latin-hypercube design.
pub const MAX_SAMPLES: usize = 100_000;
/// Most cases of a study (design points × replicates), counted before any is made: at the
/// 2.7 cases per minute of two cores on a 50-support face, 10⁶ cases are a week of a
/// 500-core cluster; each case's scenario is validated when the study loads.
pub const MAX_CASES: usize = 1_000_000;
/// Largest magnitude of an integer axis' ends: integers above 2⁵³ are not exact as `f64`.
pub const MAX_INTEGER_AXIS: f64 = 9_007_199_254_740_992.0;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    name: Option<String>,
    #[serde(default)]
    description: String,
    base: PathBuf,
    #[serde(default = "one")]
    seed: u64,
    #[serde(default = "one_usize")]
    replicates: usize,
    #[serde(default)]
    design: DesignSection,
    #[serde(default)]
    axis: Vec<AxisSection>,
}

fn one() -> u64 {
    1
}
fn one_usize() -> usize {
    1
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct DesignSection {
    #[serde(default = "default_method")]
    method: String,
    samples: Option<usize>,
}

fn default_method() -> String {
    "grid".into()
}

impl Default for DesignSection {
    fn default() -> Self {
        Self {
            method: default_method(),
            samples: None,
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisSection {
    key: String,
    values: Option<Vec<toml::Value>>,
    min: Option<toml::Value>,
    max: Option<toml::Value>,
    steps: Option<usize>,
}

/// How the design points are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Every combination of the axes' values.
    Grid,
    /// `samples` independent uniform draws.
    Random,
    /// `samples` points, each axis stratified into `samples` equal bins, one draw per bin.
    LatinHypercube,
}

/// What an axis ranges over.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AxisRange {
    /// Listed values (numbers, strings or booleans).
    Values(Vec<toml::Value>),
    /// A continuous range [min, max] (integers when both ends are integers); `steps` points
    /// for a grid.
    Range {
        /// Lower end.
        min: f64,
        /// Upper end.
        max: f64,
        /// Whether the key takes integers.
        integer: bool,
        /// Grid points (grid method only).
        steps: usize,
    },
}

/// One varied parameter.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Axis {
    /// Dotted key of the face scenario, e.g. `floor.friction_spread`.
    pub key: String,
    /// Its values.
    pub range: AxisRange,
}

impl Axis {
    /// Whether the values are numbers (plotted on a numeric axis).
    pub fn is_numeric(&self) -> bool {
        match &self.range {
            AxisRange::Range { .. } => true,
            AxisRange::Values(v) => v.iter().all(|x| x.as_float().is_some() || x.is_integer()),
        }
    }
}

/// A validated study.
#[derive(Debug, Clone)]
pub struct Study {
    /// Name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// The base face scenario file.
    pub base_path: PathBuf,
    /// Its text (every case is this with the axes' values set).
    pub base_text: String,
    /// Seed for sampling; replicate r of every design point runs with seed + r.
    pub seed: u64,
    /// Seeds per design point.
    pub replicates: usize,
    /// Sampling method.
    pub method: Method,
    /// Design points for random and Latin-hypercube sampling.
    pub samples: usize,
    /// The varied parameters.
    pub axes: Vec<Axis>,
    /// The study file.
    pub source: PathBuf,
}

fn invalid(path: &Path, key: &str, message: impl Into<String>) -> StudyError {
    StudyError::Invalid {
        path: path.to_path_buf(),
        key: key.to_string(),
        message: message.into(),
    }
}

fn number(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

impl Study {
    /// Read and validate a study file, its base scenario, and every case it defines.
    pub fn load(path: &Path) -> Result<Self, StudyError> {
        let text = std::fs::read_to_string(path).map_err(|source| StudyError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml(&text, path)
    }

    /// Parse and validate study text (`path` names it in messages and anchors `base`).
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, StudyError> {
        let raw: StudyFile = toml::from_str(text).map_err(|e| StudyError::Parse {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let (base_path, base_text, base_value) = read_base(path, &raw.base)?;
        let method = design_method(path, &raw.design.method)?;
        let samples = design_samples(path, method, raw.design.samples)?;
        if raw.replicates == 0 || raw.replicates > MAX_REPLICATES {
            return Err(invalid(
                path,
                "replicates",
                format!("must be 1 to {MAX_REPLICATES} (got {})", raw.replicates),
            ));
        }
        let axes = axes(path, method, &raw.axis)?;
        let study = Self {
            name: raw.name.unwrap_or_else(|| {
                path.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "study".into())
            }),
            description: raw.description,
            base_path,
            base_text,
            seed: raw.seed,
            replicates: raw.replicates,
            method,
            samples,
            axes,
            source: path.to_path_buf(),
        };
        study.check_case_count()?;
        study.check_cases(&base_value)?;
        Ok(study)
    }

    /// The number of cases (design points × replicates) is at most [`MAX_CASES`]; counted
    /// before the cases are made, as a grid's product of axis lengths can be huge.
    fn check_case_count(&self) -> Result<(), StudyError> {
        match super::design::case_count(self) {
            Some(n) if n <= MAX_CASES => Ok(()),
            n => Err(invalid(
                &self.source,
                "axis",
                format!(
                    "define {} cases (design points × replicates); at most {MAX_CASES}",
                    n.map_or_else(|| "more than 2^64".to_string(), |n| n.to_string())
                ),
            )),
        }
    }

    /// Every case must be a valid face scenario: find out now, not an hour into the run.
    /// The replicates of a design point differ only in their seed, so the first one stands
    /// for all.
    fn check_cases(&self, base_value: &toml::Table) -> Result<(), StudyError> {
        for case in super::design::cases(self)
            .iter()
            .filter(|c| c.replicate == 0)
        {
            self.scenario_checked(base_value, case)?;
        }
        Ok(())
    }

    /// The face scenario of `case`, as the face runner reads it.
    pub fn scenario(&self, case: &super::Case) -> Result<FaceScenario, StudyError> {
        let base: toml::Table = toml::from_str(&self.base_text).map_err(|e| StudyError::Parse {
            path: self.base_path.clone(),
            message: e.to_string().trim_end().to_string(),
        })?;
        self.scenario_checked(&base, case)
    }

    fn scenario_checked(
        &self,
        base: &toml::Table,
        case: &super::Case,
    ) -> Result<FaceScenario, StudyError> {
        let mut table = base.clone();
        for (key, value) in &case.params {
            set_dotted(&mut table, key, value.clone()).map_err(|m| {
                invalid(
                    &self.source,
                    key,
                    format!("cannot be set in the base scenario: {m}"),
                )
            })?;
        }
        table.insert("seed".into(), toml::Value::Integer(case.seed as i64));
        table.insert(
            "name".into(),
            toml::Value::String(format!("{}-case-{}", self.name, case.id)),
        );
        let text = toml::to_string(&table).map_err(|e| StudyError::Parse {
            path: self.base_path.clone(),
            message: e.to_string(),
        })?;
        FaceScenario::from_toml(&text, &self.base_path).map_err(|e| match e {
            // The parser's line and column point into the case's generated text, not the base
            // file: keep only what it says is wrong (the case's values name the key).
            crate::scenario::ScenarioError::Parse { message, .. } => StudyError::CaseValue {
                path: self.source.clone(),
                case: case.id,
                params: case.describe(),
                message: message
                    .lines()
                    .rev()
                    .find(|l| !l.trim().is_empty())
                    .unwrap_or_default()
                    .trim()
                    .to_string(),
            },
            other => StudyError::Case {
                path: self.source.clone(),
                case: case.id,
                params: case.describe(),
                source: Box::new(other),
            },
        })
    }
}

/// `base` relative to the study file's folder, else as given, else from the crate root.
fn resolve_base(study: &Path, base: &Path) -> PathBuf {
    if base.is_absolute() {
        return base.to_path_buf();
    }
    let beside = study.parent().unwrap_or(Path::new(".")).join(base);
    if beside.exists() {
        return beside;
    }
    crate::assets::locate(base).unwrap_or(beside)
}

/// The base scenario named by `base`: where it is, its text and its table.
fn read_base(path: &Path, base: &Path) -> Result<(PathBuf, String, toml::Table), StudyError> {
    let base_path = resolve_base(path, base);
    let base_text = std::fs::read_to_string(&base_path).map_err(|source| StudyError::Io {
        path: base_path.clone(),
        source,
    })?;
    let base_value: toml::Table = toml::from_str(&base_text).map_err(|e| StudyError::Parse {
        path: base_path.clone(),
        message: e.to_string().trim_end().to_string(),
    })?;
    Ok((base_path, base_text, base_value))
}

/// `design.method`.
fn design_method(path: &Path, method: &str) -> Result<Method, StudyError> {
    match method {
        "grid" => Ok(Method::Grid),
        "random" => Ok(Method::Random),
        "latin-hypercube" | "lhs" => Ok(Method::LatinHypercube),
        other => Err(invalid(
            path,
            "design.method",
            format!("must be \"grid\", \"random\" or \"latin-hypercube\" (got \"{other}\")"),
        )),
    }
}

/// `design.samples`: none for a grid, 1 to [`MAX_SAMPLES`] for the sampled designs.
fn design_samples(
    path: &Path,
    method: Method,
    samples: Option<usize>,
) -> Result<usize, StudyError> {
    match (method, samples) {
        (Method::Grid, Some(_)) => Err(invalid(
            path,
            "design.samples",
            "applies to random and latin-hypercube designs only (a grid has every combination)",
        )),
        (Method::Grid, None) => Ok(0),
        (_, Some(n)) if (1..=MAX_SAMPLES).contains(&n) => Ok(n),
        (_, Some(n)) => Err(invalid(
            path,
            "design.samples",
            format!("must be 1 to {MAX_SAMPLES} (got {n})"),
        )),
        (_, None) => Err(invalid(
            path,
            "design.samples",
            "is required for a random or latin-hypercube design",
        )),
    }
}

/// The `[[axis]]` tables in order: each key varied once, never `seed` or `name`.
fn axes(path: &Path, method: Method, raw: &[AxisSection]) -> Result<Vec<Axis>, StudyError> {
    let mut axes = Vec::with_capacity(raw.len());
    for (k, a) in raw.iter().enumerate() {
        let at = format!("axis[{k}]");
        let key = a.key.trim();
        if key.is_empty() {
            return Err(invalid(path, &format!("{at}.key"), "must not be empty"));
        }
        if key == "seed" || key == "name" {
            return Err(invalid(
                path,
                &format!("{at}.key"),
                format!("`{key}` cannot be varied (seeds come from `seed` and `replicates`)"),
            ));
        }
        if axes.iter().any(|x: &Axis| x.key == key) {
            return Err(invalid(
                path,
                &format!("{at}.key"),
                format!("`{key}` is varied twice"),
            ));
        }
        let range = match (&a.values, &a.min, &a.max) {
            (Some(v), None, None) => axis_values(path, &at, v, a.steps)?,
            (None, Some(lo), Some(hi)) => axis_range(path, &at, method, lo, hi, a.steps)?,
            _ => {
                return Err(invalid(
                    path,
                    &at,
                    "needs either `values = [...]` or both `min` and `max`",
                ))
            }
        };
        axes.push(Axis {
            key: key.to_string(),
            range,
        });
    }
    Ok(axes)
}

/// An axis over listed values (`at` is its key, `axis[k]`): some, and no `steps`.
fn axis_values(
    path: &Path,
    at: &str,
    values: &[toml::Value],
    steps: Option<usize>,
) -> Result<AxisRange, StudyError> {
    if values.is_empty() {
        return Err(invalid(path, &format!("{at}.values"), "must not be empty"));
    }
    if steps.is_some() {
        return Err(invalid(
            path,
            &format!("{at}.steps"),
            "applies to a min/max range only",
        ));
    }
    Ok(AxisRange::Values(values.to_vec()))
}

/// An axis over [min, max] (`at` is its key, `axis[k]`): finite numbers with min < max,
/// integers within ±2⁵³, and grid steps for a grid only.
fn axis_range(
    path: &Path,
    at: &str,
    method: Method,
    lo: &toml::Value,
    hi: &toml::Value,
    steps: Option<usize>,
) -> Result<AxisRange, StudyError> {
    let (Some(min), Some(max)) = (number(lo), number(hi)) else {
        return Err(invalid(
            path,
            &format!("{at}.min"),
            "min and max must be numbers",
        ));
    };
    if !(min.is_finite() && max.is_finite() && min < max) {
        return Err(invalid(
            path,
            &format!("{at}.max"),
            format!("must be finite and above min (got min {min}, max {max})"),
        ));
    }
    let integer = lo.is_integer() && hi.is_integer();
    if integer && (min.abs() > MAX_INTEGER_AXIS || max.abs() > MAX_INTEGER_AXIS) {
        return Err(invalid(
            path,
            &format!("{at}.max"),
            format!("an integer range must lie within ±2^53 (got min {min}, max {max})"),
        ));
    }
    Ok(AxisRange::Range {
        min,
        max,
        integer,
        steps: range_steps(path, at, method, steps)?,
    })
}

/// A range axis' `steps`: 2 to [`MAX_CASES`] for a grid, absent otherwise.
fn range_steps(
    path: &Path,
    at: &str,
    method: Method,
    steps: Option<usize>,
) -> Result<usize, StudyError> {
    match (method, steps) {
        (Method::Grid, Some(s)) if (2..=MAX_CASES).contains(&s) => Ok(s),
        (Method::Grid, Some(s)) if s >= 2 => Err(invalid(
            path,
            &format!("{at}.steps"),
            format!("must be 2 to {MAX_CASES} (got {s})"),
        )),
        (Method::Grid, _) => Err(invalid(
            path,
            &format!("{at}.steps"),
            "a grid over a min/max range needs steps ≥ 2",
        )),
        (_, Some(_)) => Err(invalid(
            path,
            &format!("{at}.steps"),
            "applies to a grid design only",
        )),
        (_, None) => Ok(0),
    }
}

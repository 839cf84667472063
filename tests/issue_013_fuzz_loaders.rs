//! Every loader, fed a few thousand mutations of every shipped TOML file (a number made extreme
//! or scaled, a value of another type, a line deleted or doubled, a key added, the file cut
//! short, bytes changed), returns an `Err` or a value inside the documented input ranges —
//! never a panic, never a hang.
//!
//! Only loading and validation run: a value that loads is checked against the ranges, its
//! controllers are built, and nothing is simulated. A face scenario loads no URDF (the twin
//! reads them when it is built), so every loader takes well under a millisecond and the case
//! counts below keep the whole test to seconds. The runner's seed is fixed: the same mutations
//! every run.

use facetwin::backend::modbus::map::{self, ChannelMap};
use facetwin::face::config as face;
use facetwin::face::FaceScenario;
use facetwin::scenario::{self as scn, ControllerKind, Scenario};
use facetwin::study::{self, Study};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Mutations per shipped file (10 files: 5000 loads of a scenario, a face scenario or a map,
/// 1200 of a study, which validates each of its 4 or 8 cases' face scenarios).
const CASES_PER_FILE: u32 = 1000;
/// Mutations per shipped study.
const CASES_PER_STUDY: u32 = 600;
/// A load that takes this long has hung (they take microseconds to a few milliseconds).
const HANG_LIMIT: Duration = Duration::from_secs(30);

/// Replacement values: the boundaries and beyond of every range, other types, and TOML that
/// parses into something odd.
const VALUES: &[&str] = &[
    "0",
    "-0.0",
    "-1",
    "1",
    "2",
    "0.5",
    "1e-300",
    "1e300",
    "-1e300",
    "nan",
    "inf",
    "-inf",
    "1e-15",
    "1e-6",
    "1e-5",
    "1e12",
    "86400.0",
    "86400.1",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967295",
    "4294967296",
    "65535",
    "65536",
    "1000001",
    "100000",
    "10001",
    "300",
    "301",
    "true",
    "\"\"",
    "\"x\"",
    "\"grid\"",
    "\"random\"",
    "\"latin-hypercube\"",
    "\"s-curve\"",
    "\"gaussian\"",
    "\"pi\"",
    "\"f32\"",
    "\"holding\"",
    "[]",
    "[1e300, nan, -1]",
    "[\"velocity\", \"velocity\", \"velocity\", \"velocity\"]",
    "{}",
    "{ a = 1 }",
    "1979-05-27T07:32:00Z",
];

/// Factors a number is scaled by.
const FACTORS: &[f64] = &[
    -1.0, 0.0, 1e-12, 1e-6, 1e-3, 0.1, 0.5, 1.5, 2.0, 10.0, 1e3, 1e6, 1e12, 1e300,
];

/// Keys a mutation may add (anywhere: in the wrong table it is an unknown key), many of them
/// absent from the shipped files, so their defaults are replaced too.
const KEYS: &[&str] = &[
    "duration_s",
    "control_period_s",
    "plant_substep_s",
    "computation_delay_samples",
    "cylinders",
    "quantisation_m",
    "accel_fraction",
    "jerk_fraction",
    "start_s",
    "valve_time_constant_s",
    "model_valve_time_constant_s",
    "order",
    "substeps",
    "centres_per_axis",
    "supports",
    "physics_dt_s",
    "hydraulic_substep_s",
    "settle_s",
    "max_duration_s",
    "log_every_steps",
    "pull_duration_s",
    "push_duration_s",
    "trail_supports",
    "snake_supports",
    "first_support",
    "last_support",
    "ram_reserve_m",
    "max_corrections",
    "correction_min_duration_s",
    "replicates",
    "samples",
    "method",
    "steps",
    "min",
    "max",
    "period_s",
    "read_timeout_s",
    "stale_cycles",
    "frozen_cycles",
    "device_timeout_s",
    "unit_id",
    "address",
    "cylinder",
    "slew_v_per_s",
];

/// Bytes a byte edit writes: TOML's punctuation, digits, letters, whitespace.
const BYTES: &[u8] = b"0123456789.-+eE_=[]{}\"'#,:\n \tazxn\\";

#[derive(Debug, Clone)]
enum Mutation {
    /// The `which`-th number of the file (mod their count) becomes `to`.
    Number { which: usize, to: &'static str },
    /// The `which`-th number is multiplied by `factor` (an integer stays an integer).
    Scale { which: usize, factor: f64 },
    /// The value of the `which`-th `key = value` line becomes `to`.
    Value { which: usize, to: &'static str },
    /// A line is deleted.
    DeleteLine(usize),
    /// A line is written twice.
    DuplicateLine(usize),
    /// `key = to` is inserted after a line.
    InsertKey {
        line: usize,
        key: &'static str,
        to: &'static str,
    },
    /// The file ends at this byte (mod its length).
    Truncate(usize),
    /// A byte is replaced (0), inserted (1) or deleted (2).
    Byte { at: usize, op: u8, byte: u8 },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let value = || prop::sample::select(VALUES);
    prop_oneof![
        4 => (any::<usize>(), value()).prop_map(|(which, to)| Mutation::Number { which, to }),
        3 => (any::<usize>(), prop::sample::select(FACTORS))
            .prop_map(|(which, factor)| Mutation::Scale { which, factor }),
        3 => (any::<usize>(), value()).prop_map(|(which, to)| Mutation::Value { which, to }),
        1 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        2 => (any::<usize>(), prop::sample::select(KEYS), value())
            .prop_map(|(line, key, to)| Mutation::InsertKey { line, key, to }),
        1 => any::<usize>().prop_map(Mutation::Truncate),
        2 => (any::<usize>(), 0u8..3, prop::sample::select(BYTES))
            .prop_map(|(at, op, byte)| Mutation::Byte { at, op, byte }),
    ]
}

/// The byte range of the value of each `key = value` line (its comment left out).
fn value_spans(text: &str) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut start = 0;
    for line in text.split_inclusive('\n') {
        let body = line.trim_end_matches('\n');
        if let (Some(eq), false) = (body.find('='), body.trim_start().starts_with(['#', '['])) {
            let rhs = &body[eq + 1..];
            let end = comment_start(rhs).unwrap_or(rhs.len());
            let value = rhs[..end].trim();
            if !value.is_empty() {
                let offset = start + eq + 1 + rhs[..end].find(value).unwrap_or(0);
                spans.push((offset, offset + value.len()));
            }
        }
        start += line.len();
    }
    spans
}

/// Where a `#` outside a string starts a comment.
fn comment_start(s: &str) -> Option<usize> {
    let mut quoted = false;
    for (i, c) in s.char_indices() {
        match c {
            '"' => quoted = !quoted,
            '#' if !quoted => return Some(i),
            _ => {}
        }
    }
    None
}

/// The byte range of every number in a value (outside strings).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for (from, to) in value_spans(text) {
        let v = &text.as_bytes()[from..to];
        let mut i = 0;
        let mut quoted = false;
        while i < v.len() {
            let c = v[i];
            if c == b'"' {
                quoted = !quoted;
            }
            let starts = c.is_ascii_digit()
                || ((c == b'-' || c == b'+') && v.get(i + 1).is_some_and(u8::is_ascii_digit));
            if !quoted && starts && (i == 0 || !v[i - 1].is_ascii_alphanumeric()) {
                let mut j = i + 1;
                while j < v.len()
                    && (v[j].is_ascii_digit()
                        || matches!(v[j], b'.' | b'e' | b'E' | b'_')
                        || (matches!(v[j], b'-' | b'+') && matches!(v[j - 1], b'e' | b'E')))
                {
                    j += 1;
                }
                out.push((from + i, from + j));
                i = j;
            } else {
                i += 1;
            }
        }
    }
    out
}

fn scaled(token: &str, factor: f64) -> String {
    let plain = token.replace('_', "");
    match plain.parse::<i64>() {
        // `as` saturates: a huge product becomes i64::MAX, still an integer.
        Ok(n) => format!("{}", (n as f64 * factor).round() as i64),
        Err(_) => {
            let x = plain.parse::<f64>().unwrap_or(1.0) * factor;
            if x.is_nan() {
                "nan".into()
            } else {
                format!("{x:e}")
            }
        }
    }
}

fn splice(text: &str, (from, to): (usize, usize), with: &str) -> String {
    format!("{}{with}{}", &text[..from], &text[to..])
}

fn floor_boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(text: &str, m: &Mutation) -> String {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    match *m {
        Mutation::Number { which, to } => match number_spans(text) {
            s if s.is_empty() => text.to_string(),
            s => splice(text, s[which % s.len()], to),
        },
        Mutation::Scale { which, factor } => match number_spans(text) {
            s if s.is_empty() => text.to_string(),
            s => {
                let span = s[which % s.len()];
                splice(text, span, &scaled(&text[span.0..span.1], factor))
            }
        },
        Mutation::Value { which, to } => match value_spans(text) {
            s if s.is_empty() => text.to_string(),
            s => splice(text, s[which % s.len()], to),
        },
        Mutation::DeleteLine(k) if !lines.is_empty() => {
            let k = k % lines.len();
            [&lines[..k], &lines[k + 1..]].concat().concat()
        }
        Mutation::DuplicateLine(k) if !lines.is_empty() => {
            let k = k % lines.len();
            let mut out = lines.clone();
            out.insert(k, lines[k]);
            out.concat()
        }
        Mutation::InsertKey { line, key, to } => {
            let k = line % (lines.len() + 1);
            let new = format!("{key} = {to}\n");
            let mut out = lines.clone();
            if k > 0 && !out[k - 1].ends_with('\n') {
                out.insert(k, "\n");
                out.insert(k + 1, &new);
            } else {
                out.insert(k, &new);
            }
            out.concat()
        }
        Mutation::Truncate(at) => text[..floor_boundary(text, at % (text.len() + 1))].to_string(),
        Mutation::Byte { at, op, byte } => {
            let mut bytes = text.as_bytes().to_vec();
            let at = at % (bytes.len() + 1);
            match op {
                0 if at < bytes.len() => bytes[at] = byte,
                2 if at < bytes.len() => {
                    bytes.remove(at);
                }
                _ => bytes.insert(at, byte),
            }
            // A byte edit inside a multi-byte character leaves invalid UTF-8, which the loaders
            // never see as text (reading the file fails first): replace it.
            String::from_utf8_lossy(&bytes).into_owned()
        }
        _ => text.to_string(),
    }
}

/// Exits the test binary, naming the input, when one load runs past [`HANG_LIMIT`]: a hung
/// loader would otherwise stall CI without a word.
struct HangGuard {
    current: Arc<Mutex<Option<(Instant, String)>>>,
    done: Arc<AtomicBool>,
}

impl HangGuard {
    fn new(what: String) -> Self {
        let current: Arc<Mutex<Option<(Instant, String)>>> = Arc::default();
        let done = Arc::new(AtomicBool::new(false));
        let (c, d) = (current.clone(), done.clone());
        std::thread::spawn(move || {
            while !d.load(Ordering::SeqCst) {
                std::thread::sleep(Duration::from_millis(100));
                let slot = c.lock().unwrap_or_else(|e| e.into_inner());
                if let Some((t, input)) = slot.as_ref() {
                    if t.elapsed() > HANG_LIMIT {
                        eprintln!("{what}: a load hung for {HANG_LIMIT:?} on:\n{input}");
                        std::process::exit(2);
                    }
                }
            }
        });
        Self { current, done }
    }

    fn run<T>(&self, input: &str, load: impl FnOnce() -> T) -> T {
        *self.current.lock().unwrap_or_else(|e| e.into_inner()) =
            Some((Instant::now(), input.to_string()));
        let out = load();
        *self.current.lock().unwrap_or_else(|e| e.into_inner()) = None;
        out
    }
}

impl Drop for HangGuard {
    fn drop(&mut self) {
        self.done.store(true, Ordering::SeqCst);
    }
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn shipped(dir: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join(dir))
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no TOML in {dir}");
    files
}

/// Runs `check` on `cases` mutated copies of `file` (one to three mutations each) with a seed
/// fixed by the file's name; a panic or a failed check fails the test, shrunk to its smallest
/// mutation list.
fn fuzz(file: &Path, cases: u32, check: impl Fn(&str) -> Result<(), TestCaseError>) {
    let original = std::fs::read_to_string(file).expect("shipped file readable");
    let name = file.file_name().unwrap_or_default().to_string_lossy();
    let mut seed = [0x13u8; 32];
    for (i, b) in name.bytes().enumerate() {
        seed[i % 32] = seed[i % 32].rotate_left(3) ^ b;
    }
    let config = Config {
        cases,
        failure_persistence: None,
        max_shrink_iters: 200,
        rng_algorithm: RngAlgorithm::ChaCha,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &seed));
    let guard = HangGuard::new(file.display().to_string());
    let result = runner.run(&prop::collection::vec(mutation(), 1..=3), |ms| {
        let text = ms.iter().fold(original.clone(), |t, m| apply(&t, m));
        guard.run(&text, || check(&text))
    });
    if let Err(e) = result {
        panic!("{}: {e}", file.display());
    }
}

/// A loaded scenario keeps to the documented ranges and builds both controllers.
fn check_scenario(s: &Scenario, standalone: bool) -> Result<(), TestCaseError> {
    prop_assert!(s.duration_s > 0.0 && s.duration_s <= scn::MAX_DURATION_S);
    prop_assert!(
        (scn::MIN_CONTROL_PERIOD_S..=scn::MAX_CONTROL_PERIOD_S).contains(&s.control_period_s)
    );
    prop_assert!((scn::MIN_SUBSTEP_S..=scn::MAX_SUBSTEP_S).contains(&s.plant_substep_s));
    prop_assert!(s.control_period_s / s.plant_substep_s <= scn::MAX_SUBSTEPS_PER_PERIOD * 1.001);
    prop_assert!(s.plant_substep_s <= s.control_period_s * 1.001);
    prop_assert!((1..=scn::MAX_CYLINDERS).contains(&s.cylinders));
    prop_assert!(s.computation_delay_samples <= scn::MAX_DELAY_SAMPLES);
    prop_assert_eq!(s.loads.len(), s.cylinders);
    prop_assert!(s.plant.valve_time_constant_s <= scn::MAX_VALVE_TIME_CONSTANT_S);
    prop_assert!(s.roc.hod.substeps <= scn::MAX_HOD_SUBSTEPS);
    if standalone {
        let samples = (s.duration_s / s.control_period_s).round() + 1.0;
        prop_assert!(samples * s.cylinders as f64 <= scn::MAX_RECORDED_CYLINDER_SAMPLES);
    }
    for kind in [ControllerKind::Pi, ControllerKind::Roc] {
        drop(s.build_controller(kind));
    }
    Ok(())
}

fn check_face(f: &FaceScenario) -> Result<(), TestCaseError> {
    prop_assert!((1..=face::MAX_SUPPORTS).contains(&f.supports));
    prop_assert!((face::MIN_PHYSICS_DT_S..=face::MAX_PHYSICS_DT_S).contains(&f.physics_dt_s));
    prop_assert!(f.physics_dt_s / f.hydraulic_substep_s <= scn::MAX_SUBSTEPS_PER_PERIOD * 1.001);
    prop_assert!(f.max_duration_s > 0.0 && f.max_duration_s <= scn::MAX_DURATION_S);
    prop_assert!(f.max_duration_s / f.physics_dt_s <= face::MAX_PHYSICS_STEPS);
    prop_assert!((0.0..=scn::MAX_DURATION_S).contains(&f.settle_s));
    prop_assert!((1..=face::MAX_LOG_EVERY_STEPS).contains(&f.log_every_steps));
    let a = &f.advance;
    for d in [a.pull_duration_s, a.push_duration_s] {
        prop_assert!((face::MIN_MOVE_DURATION_S..=scn::MAX_DURATION_S).contains(&d));
    }
    prop_assert!(a.trail_supports <= face::MAX_SUPPORTS && a.snake_supports <= face::MAX_SUPPORTS);
    prop_assert!((1..=face::MAX_CYCLES).contains(&a.cycles));
    prop_assert!(a.first_support <= a.last_support && a.last_support < f.supports);
    prop_assert_eq!(f.rams.cylinders, f.supports);
    check_scenario(&f.rams, false)
}

fn check_map(m: &ChannelMap) -> Result<(), TestCaseError> {
    prop_assert!((map::MIN_PERIOD_S..=map::MAX_PERIOD_S).contains(&m.period_s));
    for t in [m.read_timeout_s, m.device_timeout_s] {
        prop_assert!((map::MIN_TIMEOUT_S..=map::MAX_TIMEOUT_S).contains(&t));
    }
    prop_assert!(m.device_timeout_s >= m.period_s);
    prop_assert!(m.stale_cycles <= map::MAX_WATCHDOG_CYCLES);
    prop_assert!(m.frozen_cycles <= map::MAX_WATCHDOG_CYCLES);
    prop_assert!(m.cylinders() >= 1 && m.valves.len() == m.cylinders());
    prop_assert!(m
        .read_blocks
        .iter()
        .all(|b| b.count <= map::MAX_READ_REGISTERS
            && u32::from(b.start) + u32::from(b.count) <= 65_536));
    drop(m.watchdog_config());
    Ok(())
}

#[test]
fn mutated_cylinder_and_face_scenarios_load_or_fail_cleanly() {
    for file in shipped("assets/scenarios") {
        if facetwin::app::run::is_face_scenario(&file) {
            fuzz(
                &file,
                CASES_PER_FILE,
                |text| match FaceScenario::from_toml(text, &file) {
                    Ok(f) => check_face(&f),
                    Err(_) => Ok(()),
                },
            );
        } else {
            fuzz(&file, CASES_PER_FILE, |text| {
                match Scenario::from_toml(text, &file) {
                    Ok(s) => check_scenario(&s, true),
                    Err(_) => Ok(()),
                }
            });
        }
    }
}

#[test]
fn mutated_studies_load_or_fail_cleanly() {
    // Loaded under their own path, so `base` still finds the shipped face scenario.
    for file in shipped("assets/studies") {
        fuzz(&file, CASES_PER_STUDY, |text| {
            match Study::from_toml(text, &file) {
                Ok(s) => {
                    prop_assert!(s.replicates >= 1 && s.replicates <= study::file::MAX_REPLICATES);
                    let n = study::design::case_count(&s);
                    prop_assert!(
                        n.is_some_and(|n| n <= study::file::MAX_CASES),
                        "{n:?} cases"
                    );
                    Ok(())
                }
                Err(_) => Ok(()),
            }
        });
    }
}

#[test]
fn mutated_rig_maps_load_or_fail_cleanly() {
    for file in shipped("assets/rig") {
        fuzz(&file, CASES_PER_FILE, |text| {
            match ChannelMap::from_toml(text, &file) {
                Ok(m) => check_map(&m),
                Err(_) => Ok(()),
            }
        });
    }
}

#[test]
fn the_mutations_do_what_they_say() {
    let text = "a = 1.5 # one\nb = [2, -3e4]\nc = \"x9\"\n[t]\nd = 7\n";
    assert_eq!(
        number_spans(text)
            .iter()
            .map(|&(f, t)| &text[f..t])
            .collect::<Vec<_>>(),
        ["1.5", "2", "-3e4", "7"]
    );
    let m = |m: Mutation| apply(text, &m);
    assert_eq!(
        m(Mutation::Number {
            which: 2,
            to: "nan"
        }),
        "a = 1.5 # one\nb = [2, nan]\nc = \"x9\"\n[t]\nd = 7\n"
    );
    assert!(m(Mutation::Scale {
        which: 3,
        factor: 1e300
    })
    .ends_with(&format!("d = {}\n", i64::MAX)));
    assert_eq!(
        m(Mutation::Value { which: 2, to: "[]" }),
        "a = 1.5 # one\nb = [2, -3e4]\nc = []\n[t]\nd = 7\n"
    );
    assert_eq!(
        m(Mutation::DeleteLine(1)),
        "a = 1.5 # one\nc = \"x9\"\n[t]\nd = 7\n"
    );
    assert_eq!(m(Mutation::Truncate(3)), "a =");
    assert_eq!(
        m(Mutation::InsertKey {
            line: 4,
            key: "k",
            to: "0"
        }),
        "a = 1.5 # one\nb = [2, -3e4]\nc = \"x9\"\n[t]\nk = 0\nd = 7\n"
    );
}

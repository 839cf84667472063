//! The same numbers on every x86-64 Linux machine. glibc picks its libm code paths by CPU at
//! load time (FMA/AVX2 variants of sin, cos, exp, log, pow, atan, expm1 and the single-precision
//! trigonometry), and those variants differ in the last bits. facetwin's hot paths use its own
//! `exp` and `sin_cos` (`src/math`), so its results must not depend on which variant the
//! machine gets. Each run here is repeated with glibc's generic paths forced
//! (`GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA`, what a CPU without FMA gets) and its outputs
//! must be byte for byte those of the default run. On a machine without FMA, or without glibc,
//! both runs take the same path.

use std::path::{Path, PathBuf};
use std::process::Command;

fn asset(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// `facetwin run SCENARIO --headless --out DIR`, with `tunables` for glibc when given.
fn run(scenario: &Path, out: &Path, tunables: Option<&str>) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_facetwin"));
    cmd.args(["run", "--headless"])
        .arg(scenario)
        .arg("--out")
        .arg(out);
    match tunables {
        Some(t) => cmd.env("GLIBC_TUNABLES", t),
        None => cmd.env_remove("GLIBC_TUNABLES"),
    };
    let o = cmd.output().expect("facetwin run");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn same_files(a: &Path, b: &Path, files: &[&str]) {
    for f in files {
        let x = std::fs::read(a.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        let y = std::fs::read(b.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(
            x == y,
            "{f} differs between glibc's FMA and generic libm paths"
        );
    }
}

const GENERIC_LIBM: &str = "glibc.cpu.hwcaps=-AVX2,-FMA";

#[test]
fn the_stressed_paper_case_does_not_depend_on_the_libm_variant() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scenario = asset("assets/scenarios/paper-sim-stress.toml");
    let (a, b) = (dir.path().join("default"), dir.path().join("generic"));
    run(&scenario, &a, None);
    run(&scenario, &b, Some(GENERIC_LIBM));
    same_files(&a, &b, &["timeseries.csv", "metrics.json"]);
}

#[test]
fn a_face_does_not_depend_on_the_libm_variant() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scenario = asset("tests/fixtures/face-small.toml");
    let (a, b) = (dir.path().join("default"), dir.path().join("generic"));
    run(&scenario, &a, None);
    run(&scenario, &b, Some(GENERIC_LIBM));
    same_files(
        &a,
        &b,
        &["face_timeseries.csv", "cycles.csv", "metrics.json"],
    );
}

//! `--variant`, `--mode` and `--shard` are typed on the command line: a bad value is refused
//! before anything runs, naming the flag and what it accepts.

use std::process::Command;

/// `facetwin ARGS`: (exit code, stderr).
fn facetwin(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_facetwin"))
        .args(args)
        .output()
        .expect("run facetwin");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_bad_variant_or_mode_names_the_flag_and_the_values_it_takes() {
    let (code, err) = facetwin(&["bench", "face", "--variant", "loose"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("'loose'") && err.contains("--variant"),
        "{err}"
    );
    assert!(err.contains("free") && err.contains("held"), "{err}");
    let (code, err) = facetwin(&["bench", "face", "--mode", "fast"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("'fast'") && err.contains("--mode"), "{err}");
    assert!(err.contains("hyd") && err.contains("const"), "{err}");
}

#[test]
fn a_bad_shard_is_refused_before_the_study_is_read() {
    for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
        let (code, err) = facetwin(&[
            "study",
            "run",
            "no-such-study.toml",
            "--db",
            "no-such.sqlite",
            "--shard",
            bad,
        ]);
        assert_eq!(code, Some(2), "{bad}: {err}");
        assert!(
            err.contains(&format!("'{bad}'")) && err.contains("--shard"),
            "{err}"
        );
        assert!(err.contains("K/N with 1 ≤ K ≤ N"), "{err}");
        assert!(!err.contains("no-such-study"), "{err}");
    }
}

//! A bad scenario is a clear error naming the file and the key (and the line for syntax and
//! unknown keys), never a panic.

use facetwin::scenario::Scenario;
use std::path::Path;

fn shipped() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/paper-sim.toml"),
    )
    .expect("shipped scenario")
}

fn error_of(text: &str) -> String {
    match Scenario::from_toml(text, Path::new("bad.toml")) {
        Ok(_) => panic!("scenario accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn every_shipped_scenario_is_valid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios");
    for entry in std::fs::read_dir(dir).expect("scenarios folder") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "toml") {
            if facetwin::app::run::is_face_scenario(&path) {
                facetwin::face::FaceScenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
            } else {
                Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
            }
        }
    }
}

#[test]
fn unknown_key_names_key_and_line() {
    let text = shipped().replace("k1_per_s = 20.0", "k1_per_s = 20.0\nk4_per_s = 1.0");
    let e = error_of(&text);
    assert!(
        e.contains("bad.toml") && e.contains("k4_per_s") && e.contains("line"),
        "{e}"
    );
}

#[test]
fn out_of_range_value_names_the_key() {
    let e = error_of(&shipped().replace("k2_per_s = 20.0", "k2_per_s = -3.0"));
    assert!(
        e.contains("bad.toml") && e.contains("controller.roc.k2_per_s") && e.contains("-3"),
        "{e}"
    );
    let e = error_of(&shipped().replace("control_period_s = 0.001", "control_period_s = 0.0"));
    assert!(e.contains("control_period_s"), "{e}");
    let e = error_of(&shipped().replace("stroke_m = 0.2", "stroke_m = 2.0"));
    assert!(
        e.contains("reference.stroke_m") && e.contains("outside the cylinder stroke"),
        "{e}"
    );
    let e = error_of(&shipped().replace("lambdas = [8.0, 5.0, 2.0, 1.0]", "lambdas = [8.0, 5.0]"));
    assert!(e.contains("controller.roc.hod.lambdas"), "{e}");
    let e = error_of(&shipped().replace("friction_n = 20000.0", "friction_n = nan"));
    assert!(e.contains("load[1].friction_n"), "{e}");
    // nodes narrower than a quarter of their spacing (0.5 here) would leave gaps
    let e = error_of(&shipped().replace("width = 0.5", "width = 0.1"));
    assert!(
        e.contains("controller.roc.nnc.width") && e.contains("quarter of the centre spacing"),
        "{e}"
    );
}

#[test]
fn syntax_errors_and_wrong_types_give_the_line() {
    let e = error_of(&shipped().replace("cylinders = 2", "cylinders = \"two\""));
    assert!(
        e.contains("bad.toml") && e.contains("line") && e.contains("cylinders"),
        "{e}"
    );
    let e = error_of("duration_s = [");
    assert!(e.contains("bad.toml") && e.contains("line"), "{e}");
}

#[test]
fn missing_file_names_the_file() {
    let e = Scenario::load(Path::new("no/such/scenario.toml")).expect_err("missing file");
    assert!(e.to_string().contains("no/such/scenario.toml"));
}

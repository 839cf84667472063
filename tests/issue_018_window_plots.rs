//! The window's live plots follow the selected support: its samples accumulate as the
//! simulation runs, start again when another support is selected, keep only the last
//! `HISTORY_S` of simulated time, and carry the stroke's reference (stroke + error) and both
//! legs' pressures; the face twin reports each base's and pan's offset from its line.

use facetwin::render::{DemoFace, PlotHistory, SceneSource, HISTORY_S};
use std::path::Path;

#[test]
fn the_history_follows_the_selected_support() {
    let mut face = DemoFace::new(6);
    let mut history = PlotHistory::default();
    history.record(None, &face);
    assert_eq!(history.samples().count(), 0);
    for _ in 0..10 {
        face.step(0.1);
        history.record(Some(2), &face);
    }
    assert_eq!(history.support(), Some(2));
    assert_eq!(history.samples().count(), 10);
    // no new time, no new sample
    history.record(Some(2), &face);
    assert_eq!(history.samples().count(), 10);
    for (_, s) in history.samples() {
        assert!((s.reference_m - (s.stroke_m + s.error_m)).abs() < 1e-12);
    }
    face.step(0.1);
    history.record(Some(4), &face);
    assert_eq!((history.support(), history.samples().count()), (Some(4), 1));
    for _ in 0..((HISTORY_S + 10.0) / 0.5) as usize {
        face.step(0.5);
        history.record(Some(4), &face);
    }
    let times: Vec<f64> = history.samples().map(|(t, _)| *t).collect();
    let span = times[times.len() - 1] - times[0];
    assert!(span <= HISTORY_S && span > HISTORY_S - 1.0, "span {span} s");
}

#[test]
fn the_face_twin_reports_its_lines_and_leg_pressures() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/face-30.toml"),
    )
    .expect("shipped face")
    .replace("supports = 30", "supports = 5");
    let cfg = facetwin::face::FaceScenario::from_toml(&text, Path::new("f5.toml")).expect("face");
    let view = facetwin::app::view::face_scene(cfg).expect("face builds");
    let mut source = view.source;
    source.step(0.2);
    let f = source
        .face_line_offsets_m()
        .expect("the twin has a face line");
    assert_eq!((f.y_m.len(), f.bases_m.len(), f.pans_m.len()), (5, 5, 5));
    assert!(f.y_m.windows(2).all(|w| (w[1] - w[0] - 1.5).abs() < 1e-9));
    // built on a straight line: every offset far below a millimetre
    assert!(f.bases_m.iter().chain(&f.pans_m).all(|o| o.abs() < 1e-3));
    let s = source.support_info(1).expect("support 1");
    // set legs hold about the set pressure (20 MPa)
    assert!(s.leg_pressures_pa.iter().all(|p| *p > 10e6), "{s:?}");
    assert_eq!(
        s.leg_pressure_pa,
        s.leg_pressures_pa[0].max(s.leg_pressures_pa[1])
    );
}

//! The window's egui overlay: playback status, the selected support's state and its live plots
//! (ram stroke against its reference, the error, the leg pressures), the face-line plot (each
//! base's and pan's offset from its line), the key help. User-facing units: mm and MPa (SI
//! inside).

use std::collections::VecDeque;

use super::controls::{ViewState, HELP};
use super::scene::{SceneSource, SupportInfo};

/// How much simulated time the live plots keep [s].
pub const HISTORY_S: f64 = 60.0;

/// The selected support's recent samples, for the live plots; it starts again when another
/// support is selected.
#[derive(Debug, Default)]
pub struct PlotHistory {
    support: Option<usize>,
    samples: VecDeque<(f64, SupportInfo)>,
}

impl PlotHistory {
    /// Adds the state of `selected` at the source's current time (when the time moved on), and
    /// drops samples older than [`HISTORY_S`].
    pub fn record(&mut self, selected: Option<usize>, source: &dyn SceneSource) {
        if selected != self.support {
            self.support = selected;
            self.samples.clear();
        }
        let (Some(i), t_s) = (selected, source.sim_time_s()) else {
            return;
        };
        if self.samples.back().is_some_and(|(last, _)| *last >= t_s) {
            return;
        }
        if let Some(info) = source.support_info(i) {
            self.samples.push_back((t_s, info));
        }
        while self
            .samples
            .front()
            .is_some_and(|(t0, _)| *t0 < t_s - HISTORY_S)
        {
            self.samples.pop_front();
        }
    }

    /// Samples held, oldest first: (time [s], state).
    pub fn samples(&self) -> impl Iterator<Item = &(f64, SupportInfo)> {
        self.samples.iter()
    }

    /// The support the samples are of.
    pub fn support(&self) -> Option<usize> {
        self.support
    }

    /// One series of (time [s], `value(state)`).
    fn series(&self, value: impl Fn(&SupportInfo) -> f64) -> Vec<[f64; 2]> {
        self.samples.iter().map(|(t, s)| [*t, value(s)]).collect()
    }
}

/// Height of one live plot [logical px].
const PLOT_HEIGHT_PX: f32 = 110.0;
/// Width of the plots [logical px].
const PLOT_WIDTH_PX: f32 = 320.0;

/// One live plot of named series against time.
fn time_plot(ui: &mut egui::Ui, id: &str, y_label: &str, lines: Vec<(&str, Vec<[f64; 2]>)>) {
    egui_plot::Plot::new(id)
        .height(PLOT_HEIGHT_PX)
        .width(PLOT_WIDTH_PX)
        .y_axis_label(y_label)
        .legend(egui_plot::Legend::default())
        .allow_scroll(false)
        .show(ui, |plot| {
            for (name, points) in lines {
                plot.line(egui_plot::Line::new(name, points));
            }
        });
}

/// The selected support's ram stroke against its reference, its error and its leg pressures.
fn support_plots(ui: &mut egui::Ui, history: &PlotHistory) {
    let mm = |v: f64| v * 1e3;
    let mpa = |v: f64| v * 1e-6;
    time_plot(
        ui,
        "ram stroke",
        "ram stroke [mm]",
        vec![
            ("stroke", history.series(|s| mm(s.stroke_m))),
            ("reference", history.series(|s| mm(s.reference_m))),
        ],
    );
    time_plot(
        ui,
        "ram error",
        "error [mm]",
        vec![("reference − stroke", history.series(|s| mm(s.error_m)))],
    );
    time_plot(
        ui,
        "leg pressures",
        "legs [MPa]",
        vec![
            ("left leg", history.series(|s| mpa(s.leg_pressures_pa[0]))),
            ("right leg", history.series(|s| mpa(s.leg_pressures_pa[1]))),
        ],
    );
}

/// Each base's and pan's offset from its line, along the face.
fn face_line_plot(ui: &mut egui::Ui, source: &dyn SceneSource) {
    let Some(f) = source.face_line_offsets_m() else {
        return;
    };
    let along = |offsets: &[f64]| -> Vec<[f64; 2]> {
        f.y_m
            .iter()
            .zip(offsets)
            .map(|(y, o)| [*y, o * 1e3])
            .collect()
    };
    ui.label("face line: offset from the straight line");
    egui_plot::Plot::new("face line")
        .height(PLOT_HEIGHT_PX)
        .width(PLOT_WIDTH_PX)
        .x_axis_label("along the face [m]")
        .y_axis_label("offset [mm]")
        .legend(egui_plot::Legend::default())
        .allow_scroll(false)
        .show(ui, |plot| {
            plot.line(egui_plot::Line::new("bases", along(&f.bases_m)));
            plot.line(egui_plot::Line::new("pans", along(&f.pans_m)));
        });
}

/// Draws the overlay for one frame.
pub fn draw(
    ctx: &egui::Context,
    view: &ViewState,
    source: &dyn SceneSource,
    history: &PlotHistory,
    fps: f32,
) {
    egui::Window::new("facetwin")
        .anchor(egui::Align2::LEFT_TOP, [8.0, 8.0])
        .resizable(false)
        .collapsible(false)
        .show(ctx, |ui| {
            ui.label(format!(
                "t = {:.2} s   {}   speed {}x   {:.0} fps",
                source.sim_time_s(),
                if view.paused { "paused" } else { "playing" },
                view.speed(),
                fps
            ));
            ui.label(format!(
                "{} supports   colour: {}   follow: {}",
                source.support_count(),
                view.color_mode.label(),
                if view.follow { "on" } else { "off" }
            ));
            ui.separator();
            match view
                .selected
                .and_then(|i| source.support_info(i).map(|s| (i, s)))
            {
                Some((i, s)) => {
                    ui.strong(format!("support {i}"));
                    egui::Grid::new("support info").show(ui, |ui| {
                        let mut row = |name: &str, value: String| {
                            ui.label(name);
                            ui.monospace(value);
                            ui.end_row();
                        };
                        row("stroke", format!("{:8.1} mm", s.stroke_m * 1e3));
                        row(
                            "cap pressure",
                            format!("{:8.2} MPa", s.cap_pressure_pa * 1e-6),
                        );
                        row(
                            "rod pressure",
                            format!("{:8.2} MPa", s.rod_pressure_pa * 1e-6),
                        );
                        row("command", format!("{:8.2} V", s.command_v));
                        row("tracking error", format!("{:8.2} mm", s.error_m * 1e3));
                        row("straightness", format!("{:8.1} mm", s.straightness_m * 1e3));
                        row("controller", s.controller.as_str().to_uppercase());
                    });
                }
                None => {
                    ui.label("click a support to inspect it");
                }
            }
            if view.selected.is_some() && history.support() == view.selected {
                support_plots(ui, history);
            }
            face_line_plot(ui, source);
        });
    if view.show_help {
        egui::Window::new("keys (H)")
            .anchor(egui::Align2::RIGHT_TOP, [-8.0, 8.0])
            .resizable(false)
            .collapsible(false)
            .show(ctx, |ui| {
                egui::Grid::new("help").show(ui, |ui| {
                    for (key, what) in HELP {
                        ui.monospace(*key);
                        ui.label(*what);
                        ui.end_row();
                    }
                });
            });
    }
}

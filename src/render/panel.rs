//! The window's egui overlay: playback status, the selected support's state, the key help.
//! User-facing units: mm and MPa (SI inside).

use super::controls::{ViewState, HELP};
use super::scene::SceneSource;

/// Draws the overlay for one frame.
pub fn draw(ctx: &egui::Context, view: &ViewState, source: &dyn SceneSource, fps: f32) {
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

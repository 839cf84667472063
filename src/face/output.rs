//! Recording a face run: observers called by [`run_face`] at the start, every
//! `log_every_steps` physics steps and at the end. The CSV observer writes
//! `face_timeseries.csv` (one row per logged step: `time_s, shearer_support`, then per support
//! `s{i}_phase, s{i}_ram_stroke_m, s{i}_ram_error_m, s{i}_ram_command_v, s{i}_ram_cap_pa,
//! s{i}_ram_rod_pa, s{i}_leg_cap_pa` (the legs' mean), `s{i}_leg0_cap_pa, s{i}_leg1_cap_pa,
//! s{i}_base_x_m, s{i}_pan_x_m`) and `cycles.csv` (one row per cycle and support: offsets,
//! travel, pull tracking and each leg's pressure record); rows are written as they come,
//! so an interrupted run keeps everything up to its last logged step.

use super::run::FaceSim;
use super::world::PITCH_M;
use crate::output::OutputError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The leg columns of `cycles.csv`, for leg 0 then leg 1 (pressures in MPa, an empty cell
/// where the leg did not set or was not lowered in the cycle).
const LEG_COLUMNS: &str = ",leg0_set_mpa,leg0_final_mpa,leg0_mean_mpa,leg0_max_mpa,leg0_yields,leg0_yield_s,leg1_set_mpa,leg1_final_mpa,leg1_mean_mpa,leg1_max_mpa,leg1_yields,leg1_yield_s";

/// One leg's cells of a `cycles.csv` row, each after a comma.
fn leg_cells(l: &crate::face::run::LegCycleMetrics) -> String {
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.4}"));
    format!(
        ",{},{},{:.4},{:.4},{},{:.4}",
        opt(l.set_pressure_mpa),
        opt(l.final_pressure_mpa),
        l.mean_pressure_mpa,
        l.max_pressure_mpa,
        l.yield_count,
        l.yield_time_s
    )
}

/// Something that records a face run.
pub trait FaceObserver {
    /// Once, before the first step.
    fn start(&mut self, sim: &FaceSim) -> Result<(), OutputError>;
    /// Every `log_every_steps` steps.
    fn log(&mut self, sim: &FaceSim) -> Result<(), OutputError>;
    /// After every physics step, before [`Self::log`] on a logged one (the rerun log samples
    /// poses at its own rate here); nothing by default.
    fn step(&mut self, _sim: &FaceSim) -> Result<(), OutputError> {
        Ok(())
    }
    /// Once, after the last step (also after an error, with what was reached).
    fn finish(&mut self, sim: &FaceSim) -> Result<(), OutputError>;
}

/// CSV files in a folder; rows at the start, every `log_every_steps` and at the end.
pub struct CsvObserver {
    dir: PathBuf,
    series: Option<std::io::BufWriter<std::fs::File>>,
}

impl CsvObserver {
    /// Write into `dir` (created).
    pub fn new(dir: &Path) -> Result<Self, OutputError> {
        std::fs::create_dir_all(dir).map_err(OutputError::io(dir))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            series: None,
        })
    }

    fn path(&self) -> PathBuf {
        self.dir.join("face_timeseries.csv")
    }
}

/// Phase as a small integer for CSV: 0 set, 1 setting, 2 lowering, 3 pulling, 4 pushing.
pub(crate) fn phase_code(p: super::cycle::Phase) -> u8 {
    use super::cycle::Phase::*;
    match p {
        Set => 0,
        Setting => 1,
        Lowering => 2,
        Pulling => 3,
        Pushing => 4,
    }
}

impl FaceObserver for CsvObserver {
    fn start(&mut self, sim: &FaceSim) -> Result<(), OutputError> {
        let path = self.path();
        let f = std::fs::File::create(&path).map_err(OutputError::io(&path))?;
        let mut w = std::io::BufWriter::new(f);
        let mut header = String::from("time_s,shearer_support");
        for i in 0..sim.cfg.supports {
            for c in [
                "phase",
                "ram_stroke_m",
                "ram_error_m",
                "ram_command_v",
                "ram_cap_pa",
                "ram_rod_pa",
                "leg_cap_pa",
                "leg0_cap_pa",
                "leg1_cap_pa",
                "base_x_m",
                "pan_x_m",
            ] {
                header.push_str(&format!(",s{i}_{c}"));
            }
        }
        writeln!(w, "{header}").map_err(OutputError::io(&path))?;
        self.series = Some(w);
        self.log(sim)
    }

    fn log(&mut self, sim: &FaceSim) -> Result<(), OutputError> {
        let path = self.path();
        let Some(w) = self.series.as_mut() else {
            return Ok(());
        };
        let t = sim.time_s();
        let mut line = format!(
            "{t:.4},{:.3}",
            sim.sequencer.shearer_support(&sim.cfg.advance, t, PITCH_M)
        );
        for i in 0..sim.cfg.supports {
            let s = sim.sample(i);
            line.push_str(&format!(
                ",{},{:.9},{:.9e},{:.6},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9},{:.9}",
                phase_code(s.phase),
                s.ram_stroke_m,
                s.ram_error_m,
                s.ram_command_v,
                s.ram_cap_pa,
                s.ram_rod_pa,
                s.leg_cap_pa,
                s.leg_caps_pa[0],
                s.leg_caps_pa[1],
                s.base_x_m,
                s.pan_x_m
            ));
        }
        writeln!(w, "{line}").map_err(OutputError::io(&path))
    }

    fn finish(&mut self, sim: &FaceSim) -> Result<(), OutputError> {
        let path = self.path();
        if ends_between_logs(sim) {
            self.log(sim)?;
        }
        if let Some(w) = self.series.as_mut() {
            w.flush().map_err(OutputError::io(&path))?;
        }
        let cycles = self.dir.join("cycles.csv");
        let mut w = std::io::BufWriter::new(
            std::fs::File::create(&cycles).map_err(OutputError::io(&cycles))?,
        );
        writeln!(
            w,
            "cycle,support,friction,support_offset_mm,pan_offset_mm,base_travel_mm,pull_max_abs_error_mm,pull_rms_error_mm{}",
            LEG_COLUMNS
        )
        .map_err(OutputError::io(&cycles))?;
        for c in sim.cycle_metrics() {
            for i in 0..sim.cfg.supports {
                let pull = c.pulls.iter().find(|p| p.support == i);
                let legs = c.legs.iter().find(|l| l.support == i).map_or_else(
                    || ",,,,,,".repeat(2),
                    |l| l.legs.iter().map(leg_cells).collect::<String>(),
                );
                writeln!(
                    w,
                    "{},{},{:.4},{:.4},{:.4},{},{},{}{}",
                    c.cycle,
                    i,
                    sim.friction[i],
                    c.support_offsets_mm[i],
                    c.pan_offsets_mm[i],
                    pull.map_or(String::new(), |p| format!("{:.4}", p.base_travel_mm)),
                    pull.map_or(String::new(), |p| format!("{:.4}", p.max_abs_error_mm)),
                    pull.map_or(String::new(), |p| format!("{:.4}", p.rms_error_mm)),
                    legs,
                )
                .map_err(OutputError::io(&cycles))?;
            }
        }
        w.flush().map_err(OutputError::io(&cycles))?;
        crate::output::write_json(&self.dir.join("metrics.json"), &sim.metrics())
    }
}

/// Whether the run's last step was not a logged one: observers then log it once more, so every
/// record holds the same instants (the start, every `log_every_steps`, the end).
pub(crate) fn ends_between_logs(sim: &FaceSim) -> bool {
    sim.steps() % sim.cfg.log_every_steps as u64 != 0
}

/// Why a face run stopped early.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FaceRunError {
    /// The model could not be built.
    #[error(transparent)]
    Model(#[from] crate::twin::TwinError),
    /// A result could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A body left the finite numbers.
    #[error("the simulation diverged at t = {time_s:.3} s (a body position is not finite)")]
    Diverged {
        /// When.
        time_s: f64,
    },
}

/// Run a built face to its end, calling the observers. On divergence or a write error, every
/// observer still gets `finish` with what was reached before the error is returned.
pub fn run_face(
    sim: &mut FaceSim,
    observers: &mut [&mut dyn FaceObserver],
) -> Result<(), FaceRunError> {
    for o in observers.iter_mut() {
        o.start(sim)?;
    }
    let every = sim.cfg.log_every_steps as u64;
    let mut result = Ok(());
    while !sim.finished() {
        sim.step();
        for o in observers.iter_mut() {
            if let Err(e) = o.step(sim) {
                result = Err(e.into());
            }
        }
        if result.is_err() {
            break;
        }
        if sim.steps() % every == 0 {
            if !sim.all_finite() {
                result = Err(FaceRunError::Diverged {
                    time_s: sim.time_s(),
                });
                break;
            }
            for o in observers.iter_mut() {
                if let Err(e) = o.log(sim) {
                    result = Err(e.into());
                }
            }
            if result.is_err() {
                break;
            }
        }
    }
    for o in observers.iter_mut() {
        let r = o.finish(sim);
        if result.is_ok() {
            result = r.map_err(Into::into);
        }
    }
    result
}

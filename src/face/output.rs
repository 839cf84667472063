//! Recording a face run: observers called by [`run_face`] at the start, every
//! `log_every_steps` physics steps and at the end. The CSV observer writes
//! `face_timeseries.csv` (one row per logged step: `time_s, shearer_support`, then per support
//! `s{i}_phase, s{i}_ram_stroke_m, s{i}_ram_error_m, s{i}_ram_command_v, s{i}_ram_cap_pa,
//! s{i}_ram_rod_pa, s{i}_leg_cap_pa` (the legs' mean), `s{i}_leg0_cap_pa, s{i}_leg1_cap_pa,
//! s{i}_base_x_m, s{i}_pan_x_m`) and `cycles.csv` (one row per cycle and support: offsets,
//! travel, pull tracking and each leg's pressure record), numbers in their shortest round-trip
//! form (see [`CsvTable`]); rows are written as they come,
//! so an interrupted run keeps everything up to its last logged step.

use super::run::FaceSim;
use super::world::PITCH_M;
use crate::output::{CsvTable, OutputError};
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The columns of one support in `face_timeseries.csv`, each after `s{i}_`.
const SERIES_COLUMNS: [&str; 11] = [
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
];

/// The columns of `cycles.csv` before the legs'.
const CYCLE_COLUMNS: [&str; 8] = [
    "cycle",
    "support",
    "friction",
    "support_offset_mm",
    "pan_offset_mm",
    "base_travel_mm",
    "pull_max_abs_error_mm",
    "pull_rms_error_mm",
];

/// The columns of one leg in `cycles.csv`, each after `leg{j}_` (pressures in MPa, an empty
/// cell where the leg did not set or was not lowered in the cycle).
const LEG_COLUMNS: [&str; 6] = [
    "set_mpa",
    "final_mpa",
    "mean_mpa",
    "max_mpa",
    "yields",
    "yield_s",
];

/// One leg's cells of a `cycles.csv` row; `None` leaves them empty.
fn leg_cells<W: Write>(
    t: &mut CsvTable<W>,
    l: Option<&crate::face::run::LegCycleMetrics>,
) -> Result<(), OutputError> {
    let Some(l) = l else {
        return LEG_COLUMNS.iter().try_for_each(|_| t.text(""));
    };
    t.opt_f64(l.set_pressure_mpa)?;
    t.opt_f64(l.final_pressure_mpa)?;
    t.f64(l.mean_pressure_mpa)?;
    t.f64(l.max_pressure_mpa)?;
    t.int(l.yield_count)?;
    t.f64(l.yield_time_s)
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
    /// The observer's input port: what it hands the face after each physics step (after
    /// [`Self::step`]), taken until it returns `None`; nothing by default.
    fn input(&mut self) -> Option<FaceInput> {
        None
    }
}

/// What an observer hands back to the running face (see [`FaceObserver::input`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum FaceInput {
    /// An outside alignment system's offsets (see [`FaceSim::set_alignment_offsets`]).
    AlignmentOffsets {
        /// Its CurrentSequenceNumber.
        sequence_number: u16,
        /// (support index, offset [m] from the face line, > 0 towards the coal).
        offsets: Vec<(usize, f64)>,
    },
}

impl FaceSim {
    /// Take an observer's input.
    pub fn apply_input(&mut self, input: FaceInput) {
        match input {
            FaceInput::AlignmentOffsets {
                sequence_number,
                offsets,
            } => self.set_alignment_offsets(sequence_number, &offsets),
        }
    }
}

/// CSV files in a folder; rows at the start, every `log_every_steps` and at the end.
pub struct CsvObserver {
    dir: PathBuf,
    series: Option<CsvTable<File>>,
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
        let mut header = vec!["time_s".to_string(), "shearer_support".to_string()];
        for i in 0..sim.cfg.supports {
            header.extend(SERIES_COLUMNS.iter().map(|c| format!("s{i}_{c}")));
        }
        self.series = Some(CsvTable::create(&self.path(), &header)?);
        self.log(sim)
    }

    fn log(&mut self, sim: &FaceSim) -> Result<(), OutputError> {
        let Some(w) = self.series.as_mut() else {
            return Ok(());
        };
        let t = sim.time_s();
        w.f64(t)?;
        w.f64(sim.sequencer.shearer_support(&sim.cfg.advance, t, PITCH_M))?;
        for i in 0..sim.cfg.supports {
            let s = sim.sample(i);
            w.int(phase_code(s.phase))?;
            for v in [
                s.ram_stroke_m,
                s.ram_error_m,
                s.ram_command_v,
                s.ram_cap_pa,
                s.ram_rod_pa,
                s.leg_cap_pa,
                s.leg_caps_pa[0],
                s.leg_caps_pa[1],
                s.base_x_m,
                s.pan_x_m,
            ] {
                w.f64(v)?;
            }
        }
        w.end_row()
    }

    fn finish(&mut self, sim: &FaceSim) -> Result<(), OutputError> {
        if ends_between_logs(sim) {
            self.log(sim)?;
        }
        if let Some(w) = self.series.as_mut() {
            w.flush()?;
        }
        let mut header: Vec<String> = CYCLE_COLUMNS.iter().map(|c| c.to_string()).collect();
        for leg in 0..2 {
            header.extend(LEG_COLUMNS.iter().map(|c| format!("leg{leg}_{c}")));
        }
        let mut w = CsvTable::create(&self.dir.join("cycles.csv"), &header)?;
        for c in sim.cycle_metrics() {
            for i in 0..sim.cfg.supports {
                let pull = c.pulls.iter().find(|p| p.support == i);
                let legs = c.legs.iter().find(|l| l.support == i);
                w.int(c.cycle)?;
                w.int(i)?;
                w.f64(sim.friction[i])?;
                w.f64(c.support_offsets_mm[i])?;
                w.f64(c.pan_offsets_mm[i])?;
                w.opt_f64(pull.map(|p| p.base_travel_mm))?;
                w.opt_f64(pull.map(|p| p.max_abs_error_mm))?;
                w.opt_f64(pull.map(|p| p.rms_error_mm))?;
                for leg in 0..2 {
                    leg_cells(&mut w, legs.map(|l| &l.legs[leg]))?;
                }
                w.end_row()?;
            }
        }
        w.flush()?;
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

/// Call `f` on every observer (each, even after one fails; the last error is returned), its
/// wall time counted as the step's logging.
fn each_observer(
    sim: &mut FaceSim,
    observers: &mut [&mut dyn FaceObserver],
    f: impl Fn(&mut dyn FaceObserver, &FaceSim) -> Result<(), OutputError>,
) -> Result<(), FaceRunError> {
    let start = std::time::Instant::now();
    let mut result = Ok(());
    for o in observers.iter_mut() {
        if let Err(e) = f(&mut **o, sim) {
            result = Err(e.into());
        }
    }
    sim.step_times_mut()
        .add(super::run::timing::StepPhase::Logging, start.elapsed());
    result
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
        result = each_observer(sim, observers, |o, sim| o.step(sim));
        if result.is_err() {
            break;
        }
        for o in observers.iter_mut() {
            while let Some(input) = o.input() {
                sim.apply_input(input);
            }
        }
        if sim.steps() % every == 0 {
            if !sim.all_finite() {
                result = Err(FaceRunError::Diverged {
                    time_s: sim.time_s(),
                });
                break;
            }
            result = each_observer(sim, observers, |o, sim| o.log(sim));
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

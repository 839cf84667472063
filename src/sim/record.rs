//! The recorded time series of a run (the "record" phase) and its CSV form. Live sinks (a
//! viewer, a streaming log) observe each sample as it is recorded through [`SampleSink`].

use crate::control::model::PreparedModel;
use crate::output::{CsvTable, OutputError};
use std::path::Path;

/// One cylinder's channels, one value per control sample. `NaN` marks "not estimated".
#[derive(Debug, Clone, Default)]
pub struct CylinderTrace {
    /// Measured position [m].
    pub measured_m: Vec<f64>,
    /// True position [m].
    pub position_m: Vec<f64>,
    /// True velocity [m/s].
    pub velocity_m_s: Vec<f64>,
    /// Estimated velocity [m/s].
    pub velocity_est_m_s: Vec<f64>,
    /// True acceleration [m/s²].
    pub accel_m_s2: Vec<f64>,
    /// Estimated acceleration [m/s²].
    pub accel_est_m_s2: Vec<f64>,
    /// Applied valve command [V].
    pub command_v: Vec<f64>,
    /// Cap-side pressure P1 [Pa].
    pub cap_pressure_pa: Vec<f64>,
    /// Rod-side pressure P2 [Pa].
    pub rod_pressure_pa: Vec<f64>,
    /// True rod jerk [m/s³] (kept for forming D; not a CSV column).
    pub jerk_m_s3: Vec<f64>,
    /// True lumped disturbance D [m/s³] (NaN until [`Recording::form_true_disturbance`]).
    pub disturbance_m_s3: Vec<f64>,
    /// Estimated lumped disturbance D̂ [m/s³].
    pub disturbance_est_m_s3: Vec<f64>,
}

impl CylinderTrace {
    fn with_capacity(n: usize) -> Self {
        let v = || Vec::with_capacity(n);
        Self {
            measured_m: v(),
            position_m: v(),
            velocity_m_s: v(),
            velocity_est_m_s: v(),
            accel_m_s2: v(),
            accel_est_m_s2: v(),
            command_v: v(),
            cap_pressure_pa: v(),
            rod_pressure_pa: v(),
            jerk_m_s3: v(),
            disturbance_m_s3: v(),
            disturbance_est_m_s3: v(),
        }
    }

    /// The channels with their `timeseries.csv` column names (without the `c{i}_` prefix), in
    /// CSV order.
    pub fn columns(&self) -> [(&'static str, &Vec<f64>); 11] {
        let values = [
            &self.measured_m,
            &self.position_m,
            &self.velocity_m_s,
            &self.velocity_est_m_s,
            &self.accel_m_s2,
            &self.accel_est_m_s2,
            &self.command_v,
            &self.cap_pressure_pa,
            &self.rod_pressure_pa,
            &self.disturbance_m_s3,
            &self.disturbance_est_m_s3,
        ];
        std::array::from_fn(|i| (CSV_CHANNELS[i], values[i]))
    }

    /// Sample `k`'s cells in the order of [`CSV_CHANNELS`], with the true disturbance D
    /// `disturbance_m_s3` given (it is formed after the run, see
    /// [`Recording::form_true_disturbance`]).
    fn cells(&self, k: usize, disturbance_m_s3: f64) -> [f64; 11] {
        [
            self.measured_m[k],
            self.position_m[k],
            self.velocity_m_s[k],
            self.velocity_est_m_s[k],
            self.accel_m_s2[k],
            self.accel_est_m_s2[k],
            self.command_v[k],
            self.cap_pressure_pa[k],
            self.rod_pressure_pa[k],
            disturbance_m_s3,
            self.disturbance_est_m_s3[k],
        ]
    }
}

/// A cylinder's `timeseries.csv` columns, without the `c{i}_` prefix, in CSV order.
pub const CSV_CHANNELS: [&str; 11] = [
    "measured_m",
    "position_m",
    "velocity_m_s",
    "velocity_est_m_s",
    "accel_m_s2",
    "accel_est_m_s2",
    "command_v",
    "cap_pressure_pa",
    "rod_pressure_pa",
    "disturbance_m_s3",
    "disturbance_est_m_s3",
];

/// The header of `timeseries.csv` for `cylinders` cylinders.
fn csv_header(cylinders: usize) -> Vec<String> {
    let mut header = vec!["time_s".to_string(), "reference_m".to_string()];
    for i in 1..=cylinders {
        header.extend(CSV_CHANNELS.iter().map(|name| format!("c{i}_{name}")));
    }
    header
}

/// All channels of a run.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    /// Sample times [s].
    pub time_s: Vec<f64>,
    /// Reference y_d [m].
    pub reference_m: Vec<f64>,
    /// One trace per cylinder.
    pub cylinders: Vec<CylinderTrace>,
    /// Command saturation limit [V], for the metrics.
    pub command_limit_v: f64,
}

impl Recording {
    /// Empty recording for `cylinders` cylinders and about `samples` samples.
    pub fn with_capacity(cylinders: usize, samples: usize, command_limit_v: f64) -> Self {
        Self {
            time_s: Vec::with_capacity(samples),
            reference_m: Vec::with_capacity(samples),
            cylinders: (0..cylinders)
                .map(|_| CylinderTrace::with_capacity(samples))
                .collect(),
            command_limit_v,
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// Form the true lumped disturbance D of eq 5 of every sample from the recorded true state
    /// (y, ẏ, ÿ, the jerk) and the applied command, with `model`'s parameters: the part of the
    /// jerk the model does not explain [m/s³]. NaN where the jerk is unknown (hardware, the
    /// twin).
    pub fn form_true_disturbance(&mut self, model: &PreparedModel) {
        for c in &mut self.cylinders {
            c.disturbance_m_s3 = (0..c.jerk_m_s3.len())
                .map(|k| {
                    model.lumped_disturbance_m_s3(
                        c.position_m[k],
                        c.velocity_m_s[k],
                        c.accel_m_s2[k],
                        c.jerk_m_s3[k],
                        c.command_v[k],
                    )
                })
                .collect();
        }
    }

    /// Write `timeseries.csv`: `time_s, reference_m`, then for cylinder i (from 1) the columns
    /// `c{i}_measured_m, c{i}_position_m, c{i}_velocity_m_s, c{i}_velocity_est_m_s,
    /// c{i}_accel_m_s2, c{i}_accel_est_m_s2, c{i}_command_v, c{i}_cap_pressure_pa,
    /// c{i}_rod_pressure_pa, c{i}_disturbance_m_s3, c{i}_disturbance_est_m_s3`; an estimate the
    /// controller does not make is an empty field. Numbers in their shortest round-trip form.
    pub fn write_csv(&self, path: &Path) -> Result<(), OutputError> {
        let mut t = CsvTable::create(path, csv_header(self.cylinders.len()))?;
        for k in 0..self.len() {
            t.f64(self.time_s[k])?;
            t.f64(self.reference_m[k])?;
            for c in &self.cylinders {
                for v in c.cells(k, c.disturbance_m_s3[k]) {
                    t.f64(v)?;
                }
            }
            t.end_row()?;
        }
        t.flush()
    }

    pub(crate) fn trace_mut(&mut self, i: usize) -> &mut CylinderTrace {
        &mut self.cylinders[i]
    }
}

/// Something that watches a run sample by sample (a live viewer, a streaming logger). The loop
/// calls [`SampleSink::sample`] after the record phase of every sample; the whole
/// [`Recording`] is still returned at the end.
pub trait SampleSink {
    /// Sample `k` has just been appended to `rec`.
    fn sample(&mut self, rec: &Recording, k: usize);
}

/// The sink that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoSink;

impl SampleSink for NoSink {
    fn sample(&mut self, _rec: &Recording, _k: usize) {}
}

/// Rows a [`TimeseriesStream`] hands its writer thread at a time.
const STREAM_CHUNK_ROWS: usize = 1024;

/// `timeseries.csv` written while the run goes: a [`SampleSink`] that passes each sample's row
/// to a writer thread, a chunk of rows at a time, so that formatting the numbers overlaps the
/// simulation instead of following it. Each row's true disturbance D is formed as it is
/// recorded, with the model [`Recording::form_true_disturbance`] would be given, and kept for
/// the recording ([`TimeseriesStream::finish`]), so the file is byte for byte the one
/// [`Recording::write_csv`] writes of the finished run; a run stopped early keeps its rows up
/// to there.
pub struct TimeseriesStream {
    path: std::path::PathBuf,
    model: PreparedModel,
    /// D of every sample so far, per cylinder [m/s³].
    disturbance_m_s3: Vec<Vec<f64>>,
    row_cells: usize,
    pending: Vec<f64>,
    tx: Option<std::sync::mpsc::Sender<Vec<f64>>>,
    writer: Option<std::thread::JoinHandle<Result<(), OutputError>>>,
}

impl TimeseriesStream {
    /// Create `path` with its header for `cylinders` cylinders and start its writer; D of each
    /// row is formed with `model`.
    pub fn create(
        path: &Path,
        cylinders: usize,
        model: PreparedModel,
    ) -> Result<Self, OutputError> {
        let mut table = CsvTable::create(path, csv_header(cylinders))?;
        let row_cells = 2 + CSV_CHANNELS.len() * cylinders;
        let (tx, rx) = std::sync::mpsc::channel::<Vec<f64>>();
        let writer = std::thread::Builder::new()
            .name("timeseries.csv".into())
            .spawn(move || {
                for chunk in rx {
                    for row in chunk.chunks_exact(row_cells) {
                        for &v in row {
                            table.f64(v)?;
                        }
                        table.end_row()?;
                    }
                }
                table.flush()
            })
            .map_err(OutputError::io(path))?;
        Ok(Self {
            path: path.to_path_buf(),
            model,
            disturbance_m_s3: vec![Vec::new(); cylinders],
            row_cells,
            pending: Vec::with_capacity(STREAM_CHUNK_ROWS * row_cells),
            tx: Some(tx),
            writer: Some(writer),
        })
    }

    /// Write the rows still pending and wait until the file is complete. Puts the true
    /// disturbance D of every sample into `rec` (the recording the stream watched, what
    /// [`Recording::form_true_disturbance`] would form); the writer's error, if it had one.
    pub fn finish(mut self, rec: &mut Recording) -> Result<(), OutputError> {
        self.send();
        self.tx = None;
        for (c, d) in rec.cylinders.iter_mut().zip(&mut self.disturbance_m_s3) {
            c.disturbance_m_s3 = std::mem::take(d);
        }
        match self.writer.take().map(std::thread::JoinHandle::join) {
            Some(Ok(written)) => written,
            Some(Err(_)) => Err(OutputError::Io {
                path: self.path.clone(),
                source: std::io::Error::other("the writer thread panicked"),
            }),
            None => Ok(()),
        }
    }

    fn send(&mut self) {
        if self.pending.is_empty() {
            return;
        }
        let chunk = std::mem::replace(
            &mut self.pending,
            Vec::with_capacity(STREAM_CHUNK_ROWS * self.row_cells),
        );
        // A writer that stopped did so on an error, which `finish` returns.
        if self.tx.as_ref().is_some_and(|tx| tx.send(chunk).is_err()) {
            self.tx = None;
        }
    }
}

impl SampleSink for TimeseriesStream {
    fn sample(&mut self, rec: &Recording, k: usize) {
        self.pending.push(rec.time_s[k]);
        self.pending.push(rec.reference_m[k]);
        for (c, ds) in rec.cylinders.iter().zip(&mut self.disturbance_m_s3) {
            let d = self.model.lumped_disturbance_m_s3(
                c.position_m[k],
                c.velocity_m_s[k],
                c.accel_m_s2[k],
                c.jerk_m_s3[k],
                c.command_v[k],
            );
            ds.push(d);
            self.pending.extend_from_slice(&c.cells(k, d));
        }
        if self.pending.len() >= STREAM_CHUNK_ROWS * self.row_cells {
            self.send();
        }
    }
}

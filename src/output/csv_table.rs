//! The one CSV writer behind every table facetwin writes (`timeseries.csv`,
//! `face_timeseries.csv`, `cycles.csv`, `loop_timing.csv`, a study's export): a header, then
//! rows cell by cell. Floats are written in their shortest form that reads back to the same
//! `f64` (zmij), integers with itoa, text quoted only where CSV needs it; a NaN or a missing
//! value is an empty cell. Every row must have the header's number of cells (the `csv` crate
//! checks it when the row ends).

use super::OutputError;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Bytes the writer gathers before each write to the file.
const BUFFER_BYTES: usize = 256 * 1024;

/// A CSV table being written. Errors name the file.
pub struct CsvTable<W: Write> {
    out: csv::Writer<W>,
    path: PathBuf,
    float: zmij::Buffer,
    int: itoa::Buffer,
}

impl CsvTable<File> {
    /// Create (or truncate) `path` and write the header row.
    pub fn create<I, T>(path: &Path, header: I) -> Result<Self, OutputError>
    where
        I: IntoIterator<Item = T>,
        T: AsRef<[u8]>,
    {
        let file = File::create(path).map_err(OutputError::io(path))?;
        Self::new(file, path, header)
    }
}

impl<W: Write> CsvTable<W> {
    /// Write the header row to `out`; `path` names it in errors.
    pub fn new<I, T>(out: W, path: &Path, header: I) -> Result<Self, OutputError>
    where
        I: IntoIterator<Item = T>,
        T: AsRef<[u8]>,
    {
        let out = csv::WriterBuilder::new()
            .buffer_capacity(BUFFER_BYTES)
            .from_writer(out);
        let mut table = Self {
            out,
            path: path.to_path_buf(),
            float: zmij::Buffer::new(),
            int: itoa::Buffer::new(),
        };
        let r = table.out.write_record(header);
        table.check(r)?;
        Ok(table)
    }

    fn check(&self, r: csv::Result<()>) -> Result<(), OutputError> {
        r.map_err(|e| OutputError::Io {
            path: self.path.clone(),
            source: e.into(),
        })
    }

    /// A float cell, shortest round-trip form; NaN is an empty cell. An infinity is written
    /// as `inf` / `-inf`, which Python's `float` and Rust's `parse` read back.
    pub fn f64(&mut self, v: f64) -> Result<(), OutputError> {
        let r = if v.is_nan() {
            self.out.write_field([])
        } else if v.is_infinite() {
            self.out.write_field(if v > 0.0 { "inf" } else { "-inf" })
        } else {
            self.out.write_field(self.float.format_finite(v))
        };
        self.check(r)
    }

    /// A float cell, or an empty one for `None`.
    pub fn opt_f64(&mut self, v: Option<f64>) -> Result<(), OutputError> {
        self.f64(v.unwrap_or(f64::NAN))
    }

    /// An integer cell.
    pub fn int<I: itoa::Integer>(&mut self, v: I) -> Result<(), OutputError> {
        let r = self.out.write_field(self.int.format(v));
        self.check(r)
    }

    /// An integer cell, or an empty one for `None`.
    pub fn opt_int<I: itoa::Integer>(&mut self, v: Option<I>) -> Result<(), OutputError> {
        match v {
            Some(v) => self.int(v),
            None => self.text(""),
        }
    }

    /// A text cell (quoted where it holds a comma, a quote or a line break).
    pub fn text(&mut self, s: &str) -> Result<(), OutputError> {
        let r = self.out.write_field(s);
        self.check(r)
    }

    /// End the row; an error if it has another number of cells than the header.
    pub fn end_row(&mut self) -> Result<(), OutputError> {
        let r = self.out.write_record(None::<&[u8]>);
        self.check(r)
    }

    /// Write out what is buffered (the table stays open).
    pub fn flush(&mut self) -> Result<(), OutputError> {
        self.out.flush().map_err(OutputError::io(&self.path))
    }

    /// Flush and hand back the underlying writer.
    pub fn into_inner(self) -> Result<W, OutputError> {
        let path = self.path;
        self.out.into_inner().map_err(|e| OutputError::Io {
            path,
            source: std::io::Error::new(e.error().kind(), e.error().to_string()),
        })
    }
}

//! The one CSV writer behind every table facetwin writes (`timeseries.csv`,
//! `face_timeseries.csv`, `cycles.csv`, `loop_timing.csv`, a study's export): a header, then
//! rows cell by cell. Floats are written in their shortest form that reads back to the same
//! `f64` (zmij), integers with itoa, text quoted only where CSV needs it; a NaN or a missing
//! value is an empty cell. The writer itself never quotes (a number never needs it, and
//! checking each of a run's hundreds of thousands of number cells cost a fifth of writing
//! them): [`CsvTable::text`] and the header quote a cell themselves (RFC 4180: in double
//! quotes, a quote doubled) where it holds a comma, a quote or a line break. Every row must have the header's number of cells (the `csv` crate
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
    /// A quoted text cell as it is formed.
    quoted: Vec<u8>,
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
            .quote_style(csv::QuoteStyle::Never)
            .from_writer(out);
        let mut table = Self {
            out,
            path: path.to_path_buf(),
            float: zmij::Buffer::new(),
            int: itoa::Buffer::new(),
            quoted: Vec::new(),
        };
        for name in header {
            table.text_bytes(name.as_ref())?;
        }
        table.end_row()?;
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
        self.text_bytes(s.as_bytes())
    }

    fn text_bytes(&mut self, s: &[u8]) -> Result<(), OutputError> {
        let r = if s.iter().any(|b| matches!(b, b',' | b'"' | b'\n' | b'\r')) {
            self.quoted.clear();
            self.quoted.push(b'"');
            for &b in s {
                if b == b'"' {
                    self.quoted.push(b'"');
                }
                self.quoted.push(b);
            }
            self.quoted.push(b'"');
            self.out.write_field(&self.quoted)
        } else {
            self.out.write_field(s)
        };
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

#[cfg(test)]
mod tests {
    use super::CsvTable;
    use std::path::Path;

    /// The writer quotes nothing itself: header names and text that need quotes get them here
    /// (and nothing else does), and the `csv` crate's reader reads every cell back.
    #[test]
    fn header_and_text_quoted_only_where_needed() {
        let mut t = CsvTable::new(Vec::new(), Path::new("t.csv"), ["a", "b,c", "d\"e"]).unwrap();
        t.f64(0.1).unwrap();
        t.f64(f64::NAN).unwrap();
        t.text("plain").unwrap();
        t.end_row().unwrap();
        t.int(-7).unwrap();
        t.text("x,\"y\"\nz").unwrap();
        t.f64(f64::NEG_INFINITY).unwrap();
        t.end_row().unwrap();
        let bytes = t.into_inner().unwrap();
        assert_eq!(
            std::str::from_utf8(&bytes).unwrap(),
            "a,\"b,c\",\"d\"\"e\"\n0.1,,plain\n-7,\"x,\"\"y\"\"\nz\",-inf\n"
        );
        let mut r = csv::Reader::from_reader(bytes.as_slice());
        assert_eq!(r.headers().unwrap(), vec!["a", "b,c", "d\"e"]);
        let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
        assert_eq!(rows[0], vec!["0.1", "", "plain"]);
        assert_eq!(rows[1], vec!["-7", "x,\"y\"\nz", "-inf"]);
    }
}

//! `trace.csv` written as the run produces it: a [`RowSink`] over a buffered CSV
//! writer, so memory does not grow with the run's duration.

use std::fmt::Write as _;
use std::fs::File;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use rotorsim_model::sink::RowSink;

/// Streams rows to a CSV file. A write error stops the run (the sink returns
/// `Break`) and is kept for [`CsvSink::finish`].
pub struct CsvSink {
    path: PathBuf,
    writer: csv::Writer<File>,
    record: csv::StringRecord,
    text: String,
    rows: u64,
    error: Option<csv::Error>,
}

impl CsvSink {
    /// Create the file and write the header.
    pub fn create(path: &Path, columns: &[String]) -> Result<Self> {
        let mut writer = csv::WriterBuilder::new()
            .buffer_capacity(1 << 16)
            .from_path(path)
            .with_context(|| format!("creating {}", path.display()))?;
        writer
            .write_record(columns)
            .with_context(|| format!("writing {}", path.display()))?;
        Ok(CsvSink {
            path: path.to_path_buf(),
            writer,
            record: csv::StringRecord::new(),
            text: String::new(),
            rows: 0,
            error: None,
        })
    }

    /// Rows written (after the header).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Flush everything written; the first write error, if any, is returned here.
    pub fn finish(mut self) -> Result<u64> {
        if let Some(e) = self.error.take() {
            return Err(e).with_context(|| format!("writing {}", self.path.display()));
        }
        self.writer
            .flush()
            .with_context(|| format!("writing {}", self.path.display()))?;
        Ok(self.rows)
    }
}

impl RowSink for CsvSink {
    fn push(&mut self, row: &[f64]) -> ControlFlow<()> {
        if self.error.is_some() {
            return ControlFlow::Break(());
        }
        self.record.clear();
        for v in row {
            // Rust's `{}` for f64 is the shortest text that round-trips exactly.
            self.text.clear();
            let _ = write!(self.text, "{v}");
            self.record.push_field(&self.text);
        }
        match self.writer.write_record(&self.record) {
            Ok(()) => {
                self.rows += 1;
                ControlFlow::Continue(())
            }
            Err(e) => {
                self.error = Some(e);
                ControlFlow::Break(())
            }
        }
    }
}

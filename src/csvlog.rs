//! Append-only CSV logs, one row per step of a run (training updates, curriculum
//! iterations): a line and a flush per row, so a run killed mid-way leaves every finished
//! row readable, and a resumed run drops the rows logged after its checkpoint.

use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::marker::PhantomData;
use std::path::Path;

/// A row type of a CSV log.
pub trait CsvRow: Sized {
    const HEADER: &'static str;
    fn csv(&self) -> String;
    /// `None` for a malformed line.
    fn parse(line: &str) -> Option<Self>;
    /// The row's place in its run (update, iteration), by which a resume truncates.
    fn key(&self) -> u64;
}

/// Every row of the log at `path`; a malformed line is an error naming it.
pub fn read_rows<R: CsvRow>(path: &Path) -> anyhow::Result<Vec<R>> {
    let file =
        File::open(path).map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
    let mut rows = Vec::new();
    for (n, line) in BufReader::new(file).lines().enumerate().skip(1) {
        let line = line?;
        rows.push(
            R::parse(&line).ok_or_else(|| {
                anyhow::anyhow!("{} line {}: malformed row", path.display(), n + 1)
            })?,
        );
    }
    Ok(rows)
}

pub struct CsvLog<R> {
    file: File,
    row: PhantomData<R>,
}

impl<R: CsvRow> CsvLog<R> {
    /// Starts the log, keeping only the rows up to key `keep_through` (none for a fresh
    /// run). The kept rows are rewritten atomically first.
    pub fn open(path: &Path, keep_through: Option<u64>) -> anyhow::Result<CsvLog<R>> {
        let kept: Vec<R> = match keep_through {
            Some(last) if path.exists() => read_rows::<R>(path)?
                .into_iter()
                .filter(|r| r.key() <= last)
                .collect(),
            _ => Vec::new(),
        };
        let mut text = format!("{}\n", R::HEADER);
        for row in &kept {
            text.push_str(&row.csv());
            text.push('\n');
        }
        crate::fsutil::write_atomic(path, text.as_bytes())
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| anyhow::anyhow!("cannot open {}: {e}", path.display()))?;
        Ok(CsvLog {
            file,
            row: PhantomData,
        })
    }

    pub fn write(&mut self, row: &R) -> std::io::Result<()> {
        writeln!(self.file, "{}", row.csv())?;
        self.file.flush()
    }
}

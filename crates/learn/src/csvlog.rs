//! Append-only CSV logs, one row per step of a run (training updates, curriculum
//! iterations): a line and a flush per row, so a run killed mid-way leaves every finished
//! row readable, and a resumed run drops the rows logged after its checkpoint.
//!
//! The row type is the schema: rows are written through its `Serialize` (the header from
//! its field names) and read back through its `Deserialize`, column by name, with the
//! `csv` crate.

use std::fs::File;
use std::path::Path;

use crate::error::{LearnError, Result};
use quadseek_sim::FileError;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// A row type of a CSV log.
pub trait CsvRow: Serialize + DeserializeOwned {
    /// The row's place in its run (update, iteration), by which a resume truncates.
    fn key(&self) -> u64;
}

/// Every row of the log at `path`, each read under the file's own header; a malformed
/// row is an error naming the file and the line.
pub fn read_rows<R: DeserializeOwned>(path: &Path) -> Result<Vec<R>> {
    let cannot_read = |e| LearnError::Context {
        context: format!("cannot read {}", path.display()),
        source: Box::new(LearnError::Csv(e)),
    };
    let mut reader = csv::Reader::from_path(path).map_err(cannot_read)?;
    let header = reader.headers().map_err(cannot_read)?.clone();
    reader
        .deserialize()
        .map(|row| {
            row.map_err(|e| {
                let line = e.position().map_or(0, csv::Position::line);
                let column = match e.kind() {
                    csv::ErrorKind::Deserialize { err, .. } => err.field(),
                    _ => None,
                }
                .and_then(|i| header.get(i as usize));
                match column {
                    Some(name) => {
                        LearnError::malformed(path, format!(" line {line}, column `{name}`: {e}"))
                    }
                    None => LearnError::malformed(path, format!(" line {line}: {e}")),
                }
            })
        })
        .collect()
}

/// A row's `(column, value)` pairs, the values as the log writes them.
pub fn columns<R: Serialize>(row: &R) -> Result<Vec<(String, String)>> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer.serialize(row)?;
    let bytes = writer
        .into_inner()
        .map_err(|e| csv::Error::from(e.into_error()))?;
    let text = String::from_utf8_lossy(&bytes).into_owned();
    let mut lines = text.lines();
    let (header, values) = (lines.next().unwrap_or(""), lines.next().unwrap_or(""));
    Ok(header
        .split(',')
        .zip(values.split(','))
        .map(|(name, value)| (name.to_owned(), value.to_owned()))
        .collect())
}

pub struct CsvLog<R> {
    writer: csv::Writer<File>,
    row: std::marker::PhantomData<R>,
}

impl<R: CsvRow> CsvLog<R> {
    /// Starts the log, keeping only the rows up to key `keep_through` (none for a fresh
    /// run). The kept rows are rewritten atomically first.
    pub fn open(path: &Path, keep_through: Option<u64>) -> Result<CsvLog<R>> {
        let kept: Vec<R> = match keep_through {
            Some(last) if path.exists() => read_rows::<R>(path)?
                .into_iter()
                .filter(|r| r.key() <= last)
                .collect(),
            _ => Vec::new(),
        };
        let mut text = csv::Writer::from_writer(Vec::new());
        for row in &kept {
            text.serialize(row)?;
        }
        let text = text
            .into_inner()
            .map_err(|e| csv::Error::from(e.into_error()))?;
        crate::fsutil::write_file(path, &text)?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(FileError::of("open", path))?;
        // A file without rows gets its header with the first one.
        let writer = csv::WriterBuilder::new()
            .has_headers(kept.is_empty())
            .from_writer(file);
        Ok(CsvLog {
            writer,
            row: std::marker::PhantomData,
        })
    }

    pub fn write(&mut self, row: &R) -> Result<()> {
        self.writer.serialize(row)?;
        self.writer.flush().map_err(|e| LearnError::Csv(e.into()))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use serde::Deserialize;

    use super::*;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Row {
        step: u64,
        name: String,
        rate: f32,
        spare: Option<u32>,
    }

    impl CsvRow for Row {
        fn key(&self) -> u64 {
            self.step
        }
    }

    fn row(step: u64, rate: f32) -> Row {
        Row {
            step,
            name: "train".into(),
            rate,
            spare: None,
        }
    }

    #[test]
    fn rows_are_written_and_read_by_column_name_and_a_resume_drops_later_ones() {
        let dir = std::env::temp_dir().join(format!("quadseek-csvlog-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("log.csv");
        let mut log = CsvLog::<Row>::open(&path, None).unwrap();
        for step in 1..=3 {
            log.write(&row(step, f32::NAN)).unwrap();
        }
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().next(), Some("step,name,rate,spare"));
        let mut log = CsvLog::<Row>::open(&path, Some(2)).unwrap();
        log.write(&row(3, 0.5)).unwrap();
        let rows: Vec<Row> = read_rows(&path).unwrap();
        assert_eq!(rows.len(), 3);
        assert!(rows[0].rate.is_nan() && rows[0].spare.is_none());
        assert_eq!(rows[2], row(3, 0.5));
        // Columns are found by name, in any order.
        std::fs::write(&path, "rate,spare,name,step\n0.1,3,x,7\n").unwrap();
        let rows: Vec<Row> = read_rows(&path).unwrap();
        assert_eq!((rows[0].step, rows[0].spare), (7, Some(3)));
        std::fs::write(&path, "step,name,rate,spare\none,x,0.5,\n").unwrap();
        let err = quadseek_sim::error::describe(&read_rows::<Row>(&path).unwrap_err());
        assert!(err.contains("line 2, column `step`"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn columns_pair_names_with_the_written_values() {
        let pairs = columns(&row(4, 1.5)).unwrap();
        assert_eq!(pairs[0], ("step".to_owned(), "4".to_owned()));
        assert_eq!(pairs[2], ("rate".to_owned(), "1.5".to_owned()));
        assert_eq!(pairs.len(), 4);
    }
}

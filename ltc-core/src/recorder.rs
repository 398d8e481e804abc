//! Metric recorders: a [`Recorder`] trait with a CSV sink that rewrites its file atomically and can resume, and an
//! in-memory sink for tests.

use std::path::{Path, PathBuf};

use crate::error::{CoreError, CoreResult};
use crate::fsutil::write_atomic;

/// One cell of a record.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A number.
    Float(f64),
    /// An integer (steps, counts).
    Int(i64),
    /// No value in this row (for example the evaluation return between evaluations).
    Empty,
}

impl Value {
    fn render(&self) -> String {
        match self {
            Value::Float(x) => format!("{x}"),
            Value::Int(i) => i.to_string(),
            Value::Empty => String::new(),
        }
    }
}

/// A row: named values in column order.
pub type Record = Vec<(String, Value)>;

/// A sink for metric rows.
pub trait Recorder {
    /// Appends one row.
    fn record(&mut self, row: &Record) -> CoreResult<()>;
}

/// Keeps rows in memory (tests).
#[derive(Debug, Default, Clone)]
pub struct MemoryRecorder {
    /// Rows recorded so far.
    pub rows: Vec<Record>,
}

impl Recorder for MemoryRecorder {
    fn record(&mut self, row: &Record) -> CoreResult<()> {
        self.rows.push(row.clone());
        Ok(())
    }
}

/// A CSV file with a fixed header. Every row rewrites the file atomically (metric files are small), so an
/// interrupted run never leaves a torn file. A row may add columns to the header's, keeping its order (a resumed run
/// whose binary records more statistics); the earlier rows get blanks in them. Any other change of columns (one
/// dropped, renamed or moved) is an error.
#[derive(Debug)]
pub struct CsvRecorder {
    path: PathBuf,
    header: Vec<String>,
    lines: Vec<Vec<String>>,
}

impl CsvRecorder {
    /// A new, empty CSV at `path` (overwritten on the first row).
    pub fn create(path: &Path) -> Self {
        Self {
            path: path.to_owned(),
            header: Vec::new(),
            lines: Vec::new(),
        }
    }

    /// Opens an existing CSV to continue it, keeping only rows whose column `key` is at most `upto` (rows written
    /// after the checkpoint being resumed are dropped). A missing file starts empty.
    pub fn resume(path: &Path, key: &str, upto: f64) -> CoreResult<Self> {
        let mut rec = Self::create(path);
        if !path.exists() {
            return Ok(rec);
        }
        let csv_err = |source| CoreError::Csv {
            path: path.to_owned(),
            source,
        };
        let mut rd = csv::Reader::from_path(path).map_err(csv_err)?;
        rec.header = rd
            .headers()
            .map_err(csv_err)?
            .iter()
            .map(str::to_owned)
            .collect();
        let col = rec.header.iter().position(|h| h == key);
        for r in rd.records() {
            let r = r.map_err(csv_err)?;
            let keep = col
                .and_then(|c| r.get(c))
                .and_then(|v| v.parse::<f64>().ok())
                .is_none_or(|v| v <= upto);
            if keep {
                rec.lines.push(r.iter().map(str::to_owned).collect());
            }
        }
        Ok(rec)
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.lines.len()
    }

    /// Whether there are no data rows.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    fn flush(&self) -> CoreResult<()> {
        let mut w = csv::Writer::from_writer(Vec::new());
        let csv_err = |source| CoreError::Csv {
            path: self.path.clone(),
            source,
        };
        w.write_record(&self.header).map_err(csv_err)?;
        for l in &self.lines {
            w.write_record(l).map_err(csv_err)?;
        }
        let bytes = w
            .into_inner()
            .map_err(|e| CoreError::io(&self.path, e.into_error()))?;
        write_atomic(&self.path, &bytes)
    }
}

/// Where each of `old`'s columns sits in `new`, when `new` is `old` with columns added (in order) and is longer.
fn subsequence_positions(old: &[String], new: &[String]) -> Option<Vec<usize>> {
    if new.len() <= old.len() {
        return None;
    }
    let mut at = Vec::with_capacity(old.len());
    let mut next = 0;
    for o in old {
        let i = next + new[next..].iter().position(|n| n == o)?;
        at.push(i);
        next = i + 1;
    }
    Some(at)
}

impl Recorder for CsvRecorder {
    fn record(&mut self, row: &Record) -> CoreResult<()> {
        let names: Vec<String> = row.iter().map(|(k, _)| k.clone()).collect();
        if self.header.is_empty() {
            self.header = names;
        } else if let Some(at) = subsequence_positions(&self.header, &names) {
            // A resumed file meets a newer binary that records more statistics: the earlier rows hold blanks in
            // the new columns (not measured), as a warm-up row's update columns do.
            for l in &mut self.lines {
                let mut wide = vec![String::new(); names.len()];
                for (v, &i) in l.drain(..).zip(&at) {
                    wide[i] = v;
                }
                *l = wide;
            }
            self.header = names;
        } else if self.header != names {
            return Err(CoreError::Columns {
                path: self.path.clone(),
                expected: self.header.clone(),
                got: names,
            });
        }
        self.lines
            .push(row.iter().map(|(_, v)| v.render()).collect());
        self.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(step: i64, x: f64) -> Record {
        vec![
            ("step".into(), Value::Int(step)),
            ("x".into(), Value::Float(x)),
            ("e".into(), Value::Empty),
        ]
    }

    #[test]
    fn csv_round_trip_and_resume_drops_later_rows() {
        let dir = std::env::temp_dir().join(format!("ltc-rec-{}", std::process::id()));
        let p = dir.join("m.csv");
        let mut r = CsvRecorder::create(&p);
        for s in 1..=4 {
            r.record(&row(s * 10, s as f64 * 0.5)).expect("record");
        }
        let text = std::fs::read_to_string(&p).expect("read");
        assert_eq!(text.lines().next(), Some("step,x,e"));
        assert_eq!(text.lines().nth(2), Some("20,1,"));
        let mut r2 = CsvRecorder::resume(&p, "step", 20.0).expect("resume");
        assert_eq!(r2.len(), 2);
        r2.record(&row(30, 9.0)).expect("record");
        let text = std::fs::read_to_string(&p).expect("read");
        assert_eq!(text.lines().count(), 4);
        assert!(text.ends_with("30,9,\n"));
        let bad = vec![("other".to_string(), Value::Int(1))];
        assert!(r2.record(&bad).is_err());
        // New columns, in the middle and at the end: the earlier rows get blanks there, the header grows.
        let mut wider = row(40, 1.5);
        wider.insert(2, ("mid".into(), Value::Int(7)));
        wider.push(("new".into(), Value::Float(2.0)));
        r2.record(&wider).expect("columns added");
        let text = std::fs::read_to_string(&p).expect("read");
        assert_eq!(text.lines().next(), Some("step,x,mid,e,new"));
        assert_eq!(text.lines().nth(3), Some("30,9,,,"));
        assert!(text.ends_with("40,1.5,7,,2\n"));
        // Dropping a column again, or moving one, is an error.
        assert!(r2.record(&row(50, 1.0)).is_err());
        let mut moved = wider.clone();
        moved.swap(0, 1);
        moved.push(("more".into(), Value::Int(0)));
        assert!(r2.record(&moved).is_err());
        let _ = std::fs::remove_dir_all(dir);
    }
}

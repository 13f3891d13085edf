//! `history.csv`: one row per accepted time step.
//!
//! The whole table is rewritten atomically after every step, so the file on
//! disk is always a complete, valid CSV (a reader, or a run that is killed,
//! never sees half a row).

use std::path::PathBuf;

use super::vtk::write_atomically;

pub struct History {
    path: PathBuf,
    columns: Vec<String>,
    text: String,
}

impl History {
    pub fn new(path: PathBuf, columns: Vec<String>) -> History {
        let text = columns.join(",") + "\n";
        History { path, columns, text }
    }

    /// Continue the table of an interrupted run from its file, keeping the
    /// rows of the first `steps` steps (a row written after the last
    /// checkpoint is dropped: the resumed run computes that step again).
    pub fn resume(path: PathBuf, columns: Vec<String>, steps: usize) -> Result<History, String> {
        let old = std::fs::read_to_string(&path).map_err(|e| format!("cannot read {} to continue it: {e}", path.display()))?;
        let mut lines = old.lines();
        let header = columns.join(",");
        if lines.next() != Some(header.as_str()) {
            return Err(format!("{} does not have this scene's columns ({header}): it belongs to another run", path.display()));
        }
        let mut text = header + "\n";
        let mut rows = 0;
        for line in lines.take(steps) {
            if line.split(',').next().and_then(|s| s.parse::<usize>().ok()) != Some(rows + 1) {
                break;
            }
            text.push_str(line);
            text.push('\n');
            rows += 1;
        }
        if rows != steps {
            return Err(format!("{} has {rows} complete rows, but the checkpoint is at step {steps}: the folder was changed after the run stopped", path.display()));
        }
        Ok(History { path, columns, text })
    }

    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Append a row (same order as the columns) and rewrite the file.
    pub fn push(&mut self, row: &[f64]) -> std::io::Result<()> {
        assert_eq!(row.len(), self.columns.len(), "history row does not match its columns");
        let cells: Vec<String> = row.iter().map(|v| format_number(*v)).collect();
        self.text.push_str(&cells.join(","));
        self.text.push('\n');
        self.flush()
    }

    pub fn flush(&self) -> std::io::Result<()> {
        write_atomically(&self.path, self.text.as_bytes())
    }
}

/// Integers as integers, everything else with 17 significant digits (round trip).
fn format_number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v:.16e}")
    }
}

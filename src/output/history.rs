//! `history.csv`: one row per accepted time step.
//!
//! The columns are registered by the code that produces their values (each
//! producer adds its names to [`Columns`], in the order of the file), and a
//! [`Row`] is filled and read by name, so that no value travels by its
//! position.
//!
//! The whole table is rewritten atomically after every step, so the file on
//! disk is always a complete, valid CSV (a reader, or a run that is killed,
//! never sees half a row).

use std::path::PathBuf;
use std::rc::Rc;

use super::atomic::write_atomically;

/// The names of the columns, in file order.
#[derive(Debug, Clone, Default)]
pub struct Columns {
    names: Vec<String>,
}

impl Columns {
    pub fn new() -> Columns {
        Columns::default()
    }

    /// Register a column (after those registered before it).
    pub fn add(&mut self, name: impl Into<String>) {
        let name = name.into();
        assert!(!self.names.contains(&name), "history column {name} registered twice");
        self.names.push(name);
    }

    pub fn names(&self) -> &[String] {
        &self.names
    }

    fn header(&self) -> String {
        self.names.join(",")
    }
}

/// One row of the history: every column's value, set by name.
#[derive(Debug, Clone)]
pub struct Row {
    names: Rc<[String]>,
    values: Vec<Option<f64>>,
}

impl Row {
    fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Set the value of column `name` (a column that was not registered is
    /// a bug of the producer, and so is a value set twice).
    pub fn set(&mut self, name: &str, value: f64) {
        let i = self.index(name).unwrap_or_else(|| panic!("history has no column {name}"));
        assert!(self.values[i].is_none(), "history column {name} set twice in one row");
        self.values[i] = Some(value);
    }

    /// The value of column `name`, if the row has that column and it is set.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.values[self.index(name)?]
    }

    /// The values in column order; every column must be set.
    fn cells(&self) -> Vec<f64> {
        let unset: Vec<&str> = self.names.iter().zip(&self.values).filter(|(_, v)| v.is_none()).map(|(n, _)| n.as_str()).collect();
        assert!(unset.is_empty(), "history row without a value for {}", unset.join(", "));
        self.values.iter().map(|v| v.expect("checked")).collect()
    }
}

pub struct History {
    path: PathBuf,
    columns: Rc<[String]>,
    text: String,
}

impl History {
    pub fn new(path: PathBuf, columns: &Columns) -> History {
        let text = columns.header() + "\n";
        History { path, columns: columns.names.clone().into(), text }
    }

    /// Continue the table of an interrupted run from its file, keeping the
    /// rows of the first `steps` steps (a row written after the last
    /// checkpoint is dropped: the resumed run computes that step again).
    pub fn resume(path: PathBuf, columns: &Columns, steps: usize) -> Result<History, String> {
        let old = std::fs::read_to_string(&path).map_err(|e| format!("cannot read {} to continue it: {e}", path.display()))?;
        let mut lines = old.lines();
        let header = columns.header();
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
        Ok(History { path, columns: columns.names.clone().into(), text })
    }

    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// An empty row of this history's columns, to fill by name.
    pub fn row(&self) -> Row {
        Row { names: self.columns.clone(), values: vec![None; self.columns.len()] }
    }

    /// Append a row (of this history's columns) and rewrite the file.
    pub fn push(&mut self, row: &Row) -> std::io::Result<()> {
        assert!(Rc::ptr_eq(&row.names, &self.columns) || row.names == self.columns, "history row does not match its columns");
        let cells: Vec<String> = row.cells().iter().map(|v| format_number(*v)).collect();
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

#[cfg(test)]
mod tests {
    use super::*;

    fn columns(names: &[&str]) -> Columns {
        let mut c = Columns::new();
        for n in names {
            c.add(*n);
        }
        c
    }

    #[test]
    fn a_row_is_written_in_column_order_whatever_order_it_is_filled_in() {
        let dir = std::env::temp_dir().join(format!("porocontact_history_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("history.csv");
        let mut h = History::new(path.clone(), &columns(&["step", "time", "F_n"]));
        let mut row = h.row();
        row.set("F_n", 0.25);
        row.set("step", 1.0);
        row.set("time", 1e-3);
        assert_eq!(row.get("F_n"), Some(0.25));
        assert_eq!(row.get("F_s"), None);
        h.push(&row).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text, "step,time,F_n\n1,1.0000000000000000e-3,2.5000000000000000e-1\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    #[should_panic(expected = "without a value for time")]
    fn a_row_with_an_unset_column_is_refused() {
        let h = History::new(std::env::temp_dir().join("porocontact_never_written.csv"), &columns(&["step", "time"]));
        let mut row = h.row();
        row.set("step", 1.0);
        let _ = row.cells();
    }

    #[test]
    #[should_panic(expected = "has no column F_s")]
    fn a_value_for_an_unregistered_column_is_refused() {
        let h = History::new(std::env::temp_dir().join("porocontact_never_written.csv"), &columns(&["step"]));
        h.row().set("F_s", 1.0);
    }
}

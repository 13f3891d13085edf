//! What `sweep` and `study` share: scene variants built by editing keys of a
//! base scene, many `porocontact run` processes side by side, and reading
//! back the CSV tables they write.
//!
//! Each case runs as its own process (one rank each, `jobs` at a time), so a
//! failed case does not stop the others and the solver's memory is returned
//! after every case.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Instant;

use serde::Deserialize;
use toml::Spanned;

use crate::config::{Checker, ConfigError};
use crate::output::atomic::write_atomically;

/// Merge `set` into `t`: tables merge key by key, anything else replaces;
/// a key with dots ("mesh.x") addresses nested tables.
pub fn merge(t: &mut toml::Table, set: &toml::Table) -> Result<(), String> {
    for (key, value) in set {
        let mut parts: Vec<&str> = key.split('.').collect();
        let last = parts.pop().unwrap_or_default();
        let mut cur = &mut *t;
        for p in parts {
            cur = cur
                .entry(p)
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .ok_or_else(|| format!("`{key}`: `{p}` is not a table in the base scene"))?;
        }
        match (cur.get_mut(last), value) {
            (Some(toml::Value::Table(old)), toml::Value::Table(new)) => merge(old, new)?,
            _ => {
                cur.insert(last.to_string(), value.clone());
            }
        }
    }
    Ok(())
}

/// Remove the dotted key `key` from `t`.
pub fn remove(t: &mut toml::Table, key: &str) -> Result<(), String> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().unwrap_or_default();
    let mut cur = &mut *t;
    for p in parts {
        cur = cur.get_mut(p).and_then(|v| v.as_table_mut()).ok_or_else(|| format!("`{key}`: the base scene has no table `{p}`"))?;
    }
    cur.remove(last).map(|_| ()).ok_or_else(|| format!("`{key}`: the base scene has no such key"))
}

/// A named change of the base scene: keys merged in, keys removed.
#[derive(Clone, Debug)]
pub struct Variant {
    pub label: String,
    /// Keys merged into the scene; a dotted key ("mesh.x") or nested tables.
    pub set: toml::Table,
    /// Dotted keys removed from the scene.
    pub unset: Vec<String>,
    /// PETSc options for this case's run (e.g. a different linear solver).
    pub options: Vec<String>,
}

/// A variant as a sweep's `[[variant]]` or a study's `[[setting]]` gives
/// it; the label keeps its place in the file for the error messages.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantFile {
    pub label: Spanned<String>,
    #[serde(default)]
    pub set: toml::Table,
    #[serde(default)]
    pub unset: Vec<String>,
    #[serde(default)]
    pub options: Vec<String>,
    /// Study settings only: the refinement parameter of the ladder
    /// (element size or time step), for the Richardson extrapolation.
    pub h: Option<Spanned<f64>>,
}

impl VariantFile {
    pub fn variant(&self) -> Variant {
        Variant { label: self.label.get_ref().clone(), set: self.set.clone(), unset: self.unset.clone(), options: self.options.clone() }
    }
}

impl Variant {
    pub fn apply(&self, t: &mut toml::Table) -> Result<(), String> {
        merge(t, &self.set)?;
        for key in &self.unset {
            remove(t, key)?;
        }
        Ok(())
    }
}

/// The variants of `files` (the tables `table[i]` of the file); labels must
/// tell them apart (they name folders and legends).
pub fn variants(c: &Checker, table: &str, files: &[VariantFile]) -> Result<Vec<Variant>, ConfigError> {
    let labels: Vec<&str> = files.iter().map(|v| v.label.get_ref().as_str()).collect();
    for (i, v) in files.iter().enumerate() {
        if labels[i].trim().is_empty() || labels[..i].contains(&labels[i]) {
            return c.err(&format!("{table}[{i}].label"), v.label.span(), format!("labels must be distinct and non-empty: {labels:?}"));
        }
    }
    Ok(files.iter().map(VariantFile::variant).collect())
}

/// The base scene of a sweep or study file at `path`, as a table to edit.
pub fn read_base(c: &Checker, path: &Path, base: &Spanned<String>) -> Result<toml::Table, ConfigError> {
    let base_path = path.parent().unwrap_or(Path::new(".")).join(base.get_ref());
    let text = std::fs::read_to_string(&base_path).map_err(|e| c.error("base", base.span(), format!("cannot read {}: {e}", base_path.display())))?;
    crate::config::parse(&text).map_err(|e| c.error("base", base.span(), format!("{}: {e}", base_path.display())))
}

/// A folder name for a label.
pub fn slug(label: &str) -> String {
    let s: String = label.chars().map(|c| if c.is_ascii_alphanumeric() || c == '.' { c.to_ascii_lowercase() } else { '_' }).collect();
    s.split('_').filter(|p| !p.is_empty()).collect::<Vec<_>>().join("_")
}

/// One `porocontact run` to do.
pub struct Job {
    /// The case folder: scene.toml, log.txt and the run's out/ go here.
    pub dir: PathBuf,
    pub scene: String,
    /// Extra arguments of the run (PETSc options).
    pub args: Vec<String>,
    /// Shown in the progress lines.
    pub label: String,
    /// A job whose solution this one starts from (`run --guess`), once it
    /// has completed: the next job waits for it.
    pub guess_from: Option<usize>,
}

/// How a job ended.
pub struct Done {
    pub completed: bool,
    /// Seconds, from the run's own run.json when it was kept from before.
    pub wall: f64,
    pub kept: bool,
}

/// The wall time of a completed run of exactly this scene and these
/// arguments in `dir`, if any.
fn completed_before(job: &Job) -> Option<f64> {
    let same_scene = std::fs::read_to_string(job.dir.join("scene.toml")).is_ok_and(|t| t == job.scene);
    let same_args = std::fs::read_to_string(job.dir.join("args.txt")).unwrap_or_default() == job.args.join("\n");
    if !(same_scene && same_args) {
        return None;
    }
    let run: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(job.dir.join("out/run.json")).ok()?).ok()?;
    run["status"].as_str()?.starts_with("completed").then(|| run["wall_seconds"].as_f64().unwrap_or(0.0))
}

/// Run `jobs`, `parallel` at a time, calling `done(i, how)` as each ends
/// (`resume`: keep the completed runs of an earlier batch in the same
/// folders; `force`: let the runs overwrite earlier output).
pub fn run_all(jobs: &[Job], parallel: usize, force: bool, resume: bool, mut done: impl FnMut(usize, Done)) -> std::io::Result<()> {
    let exe = std::env::current_exe()?;
    let mut running: Vec<(usize, Child, Instant)> = Vec::new();
    // how each job ended (None: not yet), and the jobs not yet started
    let mut ended: Vec<Option<bool>> = vec![None; jobs.len()];
    let mut pending: Vec<usize> = (0..jobs.len()).collect();
    let mut finished = 0;
    while finished < jobs.len() {
        while running.len() < parallel.max(1) {
            // the first job whose guess (if any) has ended
            let Some(k) = pending.iter().position(|&i| jobs[i].guess_from.is_none_or(|g| ended[g].is_some())) else { break };
            let next = pending.remove(k);
            let job = &jobs[next];
            if let Some(wall) = completed_before(job).filter(|_| resume) {
                done(next, Done { completed: true, wall, kept: true });
                ended[next] = Some(true);
                finished += 1;
                continue;
            }
            let guess: Vec<std::ffi::OsString> = match job.guess_from {
                Some(g) if ended[g] == Some(true) => vec!["--guess".into(), jobs[g].dir.join("out").into()],
                _ => Vec::new(),
            };
            std::fs::create_dir_all(&job.dir)?;
            let scene_path = job.dir.join("scene.toml");
            write_atomically(&scene_path, job.scene.as_bytes())?;
            write_atomically(&job.dir.join("args.txt"), job.args.join("\n").as_bytes())?;
            let log = std::fs::File::create(job.dir.join("log.txt"))?;
            let child = Command::new(&exe)
                .arg("run")
                .arg(&scene_path)
                .arg("--out")
                .arg(job.dir.join("out"))
                .args((force || resume).then_some("--force"))
                .args(&guess)
                .args(&job.args)
                // one core per run: OpenBLAS's threads would fight the other runs
                .env("OPENBLAS_NUM_THREADS", "1")
                .stdout(Stdio::from(log.try_clone()?))
                .stderr(Stdio::from(log))
                .spawn()?;
            running.push((next, child, Instant::now()));
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
        let mut k = 0;
        while k < running.len() {
            if let Some(status) = running[k].1.try_wait()? {
                let (i, _, t0) = running.remove(k);
                ended[i] = Some(status.success());
                done(i, Done { completed: status.success(), wall: t0.elapsed().as_secs_f64(), kept: false });
                finished += 1;
            } else {
                k += 1;
            }
        }
    }
    Ok(())
}

/// When `points` (time, value) has done half of its change since time `t0`:
/// from its value at the last sample at or before `t0` to its last value.
/// Measured from `t0`, interpolated linearly in log time between samples
/// (relaxation curves are drawn and read on a log axis). NaN if the series
/// does not cover `t0` or never gets there.
pub fn half_time(points: &[(f64, f64)], t0: f64) -> f64 {
    let Some(start) = points.iter().rfind(|p| p.0 <= t0 * (1.0 + 1e-12)) else { return f64::NAN };
    let Some(&(_, f_end)) = points.last() else { return f64::NAN };
    let target = 0.5 * (start.1 + f_end);
    let sign = (start.1 - f_end).signum();
    let mut prev = *start;
    for &(t, f) in points.iter().filter(|p| p.0 > t0 * (1.0 + 1e-12)) {
        if sign * (f - target) <= 0.0 {
            let (ta, tb) = (prev.0 - t0, t - t0);
            if ta <= 0.0 || prev.1 == f {
                return tb;
            }
            let w = (prev.1 - target) / (prev.1 - f);
            return (ta.ln() + w * (tb.ln() - ta.ln())).exp();
        }
        prev = (t, f);
    }
    f64::NAN
}

/// The item whose time (`time(item)`) is nearest to `t`; the first of
/// equally near ones.
pub fn nearest<T>(items: impl IntoIterator<Item = T>, t: f64, time: impl Fn(&T) -> f64) -> Option<T> {
    items.into_iter().min_by(|a, b| (time(a) - t).abs().total_cmp(&(time(b) - t).abs()))
}

/// The mean of column `k` over `rows` (NaN for no rows).
pub fn mean(rows: &[&Vec<f64>], k: usize) -> f64 {
    rows.iter().map(|r| r[k]).sum::<f64>() / rows.len() as f64
}

/// A CSV table with a header (history.csv, a contact profile).
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    pub fn read(path: &Path) -> Option<Table> {
        let text = std::fs::read_to_string(path).ok()?;
        let mut lines = text.lines();
        let header: Vec<String> = lines.next()?.split(',').map(String::from).collect();
        let rows = lines.map(|l| l.split(',').filter_map(|v| v.parse().ok()).collect::<Vec<f64>>()).filter(|r| r.len() == header.len()).collect();
        Some(Table { header, rows })
    }
    pub fn col(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }
    /// The steady tail of a sliding run: the rows whose sliding distance
    /// (column `u_s`) is within `tail` of `end`.
    pub fn tail(&self, u_s: usize, end: f64, tail: f64) -> Vec<&Vec<f64>> {
        self.rows.iter().filter(|r| r[u_s] > end - tail - 1e-12).collect()
    }
    /// (x, y) pairs of two columns (empty if either is missing).
    pub fn series(&self, x: &str, y: &str) -> Vec<(f64, f64)> {
        match (self.col(x), self.col(y)) {
            (Some(cx), Some(cy)) => self.rows.iter().map(|r| (r[cx], r[cy])).collect(),
            _ => Vec::new(),
        }
    }
}

/// The files of configs/ whose name starts with `prefix` (for the tests
/// that every shipped sweep and study file is accepted).
#[cfg(test)]
pub fn config_files(prefix: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let files: Vec<PathBuf> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).filter(|p| p.file_name().unwrap().to_string_lossy().starts_with(prefix)).collect();
    assert!(files.len() >= 3, "configs/ has {} {prefix}* files", files.len());
    files
}

/// The contact profile of the highest output step in `dir`.
pub fn last_profile(dir: &Path) -> Option<PathBuf> {
    std::fs::read_dir(dir).ok()?.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|e| e == "csv")).max()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merge_sets_nested_and_dotted_keys() {
        let mut t: toml::Table = toml::from_str("[material]\nmodel = \"poroelastic\"\nshear_modulus = 1.0\n[mesh]\nx = [0.0, 1.0]\n").unwrap();
        let set: toml::Table = toml::from_str("material = { model = \"elastic\" }\n\"mesh.x\" = [-2.0, 2.0]\n").unwrap();
        merge(&mut t, &set).unwrap();
        assert_eq!(t["material"]["model"].as_str(), Some("elastic"));
        assert_eq!(t["material"]["shear_modulus"].as_float(), Some(1.0));
        assert_eq!(t["mesh"]["x"].as_array().unwrap()[0].as_float(), Some(-2.0));
        assert!(remove(&mut t, "material.shear_modulus").is_ok());
        assert!(remove(&mut t, "material.nope").unwrap_err().contains("material.nope"));
    }

    #[test]
    fn half_time_of_an_exponential() {
        // f = exp(-(t - 1)) after a hold starting at t = 1, sampled on a log
        // grid: half the change at ln 2 after the start
        let pts: Vec<(f64, f64)> = std::iter::once((1.0, 1.0)).chain((0..300).map(|k| 1e-3 * 1.05f64.powi(k)).map(|t| (1.0 + t, (-t).exp()))).collect();
        let th = half_time(&pts, 1.0);
        assert!((th - 2f64.ln()).abs() < 0.01, "{th}");
        assert!(half_time(&pts, 0.5).is_nan(), "no sample at or before the start");
    }

    #[test]
    fn slugs_are_folder_names() {
        assert_eq!(slug("elastic, nu = 0.28"), "elastic_nu_0.28");
        assert_eq!(slug("R/120"), "r_120");
    }
}

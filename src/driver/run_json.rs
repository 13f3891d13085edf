//! `run.json`: the resolved scene, what was solved with what, and the
//! run's status (written at the start, and again at the end).

use std::path::PathBuf;

use super::{Error, Unknowns};
use crate::output::atomic::write_atomically;
use crate::scene::Scene;

/// Derived quantities written to run.json.
fn derived(scene: &Scene) -> serde_json::Value {
    let m = &scene.material;
    serde_json::json!({
        "diffusivity": m.diffusivity(),
        "mobility": m.mobility(),
        "lame_lambda": m.lame_lambda(),
        "oedometric_modulus": m.lame_lambda() + 2.0 * m.shear_modulus(),
    })
}

/// Peak resident memory of this process (rank 0's, in run.json), MiB, from
/// the kernel's high-water mark; None where /proc is not available.
fn peak_memory_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let kib: f64 = status.lines().find_map(|l| l.strip_prefix("VmHWM:"))?.trim().trim_end_matches("kB").trim().parse().ok()?;
    Some(kib / 1024.0)
}

/// What run.json says besides the status, fixed at set-up.
pub struct RunJson<'a> {
    pub path: PathBuf,
    pub scene: &'a Scene,
    pub counts: Unknowns,
    pub petsc_version: String,
    pub ranks: usize,
    /// The solver options porocontact put in (scene's and defaults).
    pub options: Vec<(String, String)>,
}

impl RunJson<'_> {
    pub fn write(&self, status: &str, steps: usize, wall: f64) -> Result<(), Error> {
        self.write_with(status, steps, wall, None, None, None)
    }

    /// With the steady state's report and how the contact steps' linear
    /// systems were solved (the last write of a run).
    pub fn write_with(&self, status: &str, steps: usize, wall: f64, steady: Option<&serde_json::Value>, detector: Option<&serde_json::Value>, linear: Option<&serde_json::Value>) -> Result<(), Error> {
        let options: serde_json::Map<String, serde_json::Value> = self
            .options
            .iter()
            .map(|(k, v)| (k.clone(), serde_json::Value::String(v.clone())))
            .collect();
        let json = serde_json::json!({
            "status": status,
            "scene": self.scene,
            "derived": derived(self.scene),
            "unknowns": self.counts,
            "petsc_version": self.petsc_version,
            "ranks": self.ranks,
            "solver_options_applied": options,
            "steps_completed": steps,
            "wall_seconds": wall,
            "peak_memory_mib": peak_memory_mib(),
            "steady_state": steady,
            "steady_detector": detector,
            "contact_linear_solver": linear,
        });
        write_atomically(&self.path, serde_json::to_string_pretty(&json)?.as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", self.path.display()))?;
        Ok(())
    }
}

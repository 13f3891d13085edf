//! Helpers for the integration tests: run the `porocontact` binary (on one or
//! two MPI ranks) on a scene text and read what it wrote.
#![allow(dead_code)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub const BIN: &str = env!("CARGO_BIN_EXE_porocontact");

/// The exit code of `sweep` and `study` for a refused file (refused input).
pub const REFUSED_BATCH_EXIT: i32 = 2;

/// The text of a scene in configs/.
pub fn config(name: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("configs").join(name))
        .unwrap_or_else(|e| panic!("configs/{name}: {e}"))
}

/// A fresh folder for one test case.
pub fn workdir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Command for the binary on `ranks` MPI ranks.
pub fn command(ranks: usize) -> Command {
    if ranks == 1 {
        Command::new(BIN)
    } else {
        let mut c = Command::new("mpirun");
        c.args(["-n", &ranks.to_string(), "--oversubscribe", BIN]);
        c.env("OMPI_ALLOW_RUN_AS_ROOT", "1").env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1");
        c
    }
}

/// Run `porocontact <args>` and return the process output.
pub fn porocontact(ranks: usize, args: &[&str]) -> Output {
    command(ranks).args(args).output().expect("could not start porocontact (is mpirun installed?)")
}

/// Write `scene` into a fresh folder, run it, and return the output folder.
/// Panics with the program's stderr if the run fails.
pub fn run_scene(name: &str, scene: &str, ranks: usize, extra: &[&str]) -> PathBuf {
    let dir = workdir(name);
    let path = dir.join("scene.toml");
    std::fs::write(&path, scene).unwrap();
    let out = dir.join("out");
    let mut args = vec!["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = porocontact(ranks, &args);
    assert!(
        o.status.success(),
        "porocontact run failed on {ranks} rank(s):\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

/// history.csv as rows of column -> value.
pub fn history(out: &Path) -> Vec<HashMap<String, f64>> {
    let text = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(|v| v.parse::<f64>().unwrap()))
                .collect()
        })
        .collect()
}

/// Replace `from` by `to` in a scene text, insisting that `from` occurs.
pub fn edit(scene: &str, from: &str, to: &str) -> String {
    assert!(scene.contains(from), "scene has no `{from}`");
    scene.replacen(from, to, 1)
}

/// Least-squares slope of log(err) against log(h).
pub fn rate(h: &[f64], err: &[f64]) -> f64 {
    let n = h.len() as f64;
    let x: Vec<f64> = h.iter().map(|v| v.ln()).collect();
    let y: Vec<f64> = err.iter().map(|v| v.ln()).collect();
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// Run `scene` with `-snes_test_jacobian` (PETSc compares the hand-coded
/// Jacobian with finite differences at every Newton iterate) and return
/// the ratios it printed, with the printed text for messages.
pub fn fd_jacobian_check(name: &str, scene: &str) -> (Vec<f64>, String) {
    fd_jacobian_check_on(name, scene, 1)
}

/// [`fd_jacobian_check`] on `ranks` MPI ranks.
pub fn fd_jacobian_check_on(name: &str, scene: &str, ranks: usize) -> (Vec<f64>, String) {
    let dir = workdir(name);
    let path = dir.join("scene.toml");
    std::fs::write(&path, scene).unwrap();
    let o = porocontact(ranks, &["run", path.to_str().unwrap(), "--out", dir.join("out").to_str().unwrap(), "-snes_test_jacobian"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    (jacobian_ratios(&text), text)
}

/// The ||J - J_fd||_F / ||J||_F ratios that `-snes_test_jacobian` printed.
pub fn jacobian_ratios(stdout: &str) -> Vec<f64> {
    stdout
        .lines()
        .filter_map(|l| l.split("||J - Jfd||_F/||J||_F = ").nth(1))
        .map(|r| r.split(',').next().unwrap().trim().parse().unwrap())
        .collect()
}

/// An indentation scene of configs/ on a small domain (0.6 x 0.15 m) and a
/// coarse mesh (2 mm under the contact): fast, for solver checks.
pub fn small_indent_mesh(scene: &str) -> String {
    let s = edit(scene, "x = [-1.5, 1.5]", "x = [-0.3, 0.3]");
    let s = edit(&s, "y = [-1.5, 0.0]", "y = [-0.15, 0.0]");
    let s = edit(&s, "h_min = 1.0e-3", "h_min = 2.0e-3");
    edit(&s, "growth = 1.3", "growth = 2.0")
}

/// The edge bands that `EDGE_BANDS` (given at the sweep's mesh_depth or
/// mesh_force, with refine_h = 5e-4) become at half the contact's width.
pub const EDGE_BANDS: &str = "\"mesh.refine_x\" = [[-0.008, -0.004], [0.004, 0.006]], \"mesh.refine_h\" = 5.0e-4";

/// Run the sweep file `text` in `dir` (as `name`.toml) and return the
/// scene of its case `case`.
pub fn sweep_case_scene(dir: &Path, name: &str, text: &str, case: &str) -> toml::Table {
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    let o = porocontact(1, &["sweep", file.to_str().unwrap(), "--out", dir.join(name).to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::read_to_string(dir.join(name).join(case).join("scene.toml")).unwrap().parse().unwrap()
}

/// A sweep case's mesh is `base`'s scaled by 1/2 (h_min, refine_h, and the
/// bands of `EDGE_BANDS` about the indenter at x0 = 0).
pub fn assert_mesh_halved(scene: &toml::Table, base: &toml::Table) {
    let h = |t: &toml::Table| t["mesh"]["h_min"].as_float().unwrap();
    assert!((h(scene) / h(base) - 0.5).abs() < 1e-12, "h_min {} against {}", h(scene), h(base));
    assert_eq!(scene["mesh"]["refine_h"].as_float(), Some(2.5e-4));
    let bands: Vec<f64> = scene["mesh"]["refine_x"].as_array().unwrap().iter().flat_map(|b| b.as_array().unwrap().iter().map(|v| v.as_float().unwrap())).collect();
    assert_eq!(bands, [-0.004, -0.002, 0.002, 0.003]);
}

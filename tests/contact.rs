//! Frictionless hard contact of the rigid cylinder (Lagrange multipliers,
//! semismooth Newton), checked against plane-strain Hertz (paper eq. 8-10,
//! src/analytic/hertz.rs) at reduced resolution (R/30 under the contact):
//! the elastic control, the undrained instant after fast indentation
//! (Hertz with nu = 0.5) and the drained end of the hold (nu = 0.28).

mod common;
use common::*;
use porocontact::analytic::Hertz;
use std::collections::HashMap;
use std::path::Path;

const R: f64 = 0.03;
const G: f64 = 27.9e3;

/// Contact profile of an output step: (x, contact pressure) of active nodes.
fn profile(out: &Path, step: usize) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(out.join(format!("contact/step_{step:05}.csv"))).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (cx, cp, ca) = (col("x"), col("contact_pressure"), col("active"));
    lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| f[ca] == "1")
        .map(|f| (f[cx].parse().unwrap(), f[cp].parse().unwrap()))
        .collect()
}

/// Half-width a and peak p0 of the Hertzian profile p^2 = p0^2 (1 - x^2/a^2)
/// fitted by least squares to the nodal pressures (the outermost nodes,
/// with partial support, left out): the width is found between nodes.
fn fit(p: &[(f64, f64)]) -> (f64, f64) {
    let xmax = p.iter().map(|q| q.0.abs()).fold(0.0, f64::max);
    let pts: Vec<(f64, f64)> = p.iter().copied().filter(|q| q.0.abs() < 0.85 * xmax).collect();
    // linear least squares for p^2 = c0 + c1 x^2
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), q| (a + q.0 * q.0, b + q.1 * q.1));
    let (sxx, sxy) = pts.iter().fold((0.0, 0.0), |(a, b), q| (a + q.0.powi(4), b + q.0 * q.0 * q.1 * q.1));
    let c1 = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    let c0 = (sy - c1 * sx) / n;
    ((-c0 / c1).sqrt(), c0.sqrt())
}

fn assert_hertz(row: &HashMap<String, f64>, p: &[(f64, f64)], nu: f64, tol: f64, what: &str) {
    let hertz = Hertz { radius: R, shear_modulus: G, poisson: nu };
    let f = row["F_n"];
    let (a, p0) = fit(p);
    let (ah, p0h) = (hertz.half_width(f), hertz.peak_pressure(f));
    eprintln!("{what}: F_n = {f:.4} N/m, a = {a:.5e} (Hertz nu={nu}: {ah:.5e}), p0 = {p0:.1} ({p0h:.1})");
    assert!((a - ah).abs() < tol * ah, "{what}: half-width {a} vs Hertz {ah}");
    assert!((p0 - p0h).abs() < tol * p0h, "{what}: peak pressure {p0} vs Hertz {p0h}");
}

#[test]
fn elastic_indentation_matches_hertz_and_is_symmetric() {
    let s = edit(&config("indent_elastic.toml"), "every = 0", "every = 1");
    let out = run_scene("contact_elastic", &s, 1, &[]);
    let h = history(&out);
    // every load step from u_n = 1 mm on (at 0.5 mm only 9 nodes touch);
    // measured at R/30, u_n = 3 mm: a 1.8 % and p0 1.3 % below Hertz
    for (k, r) in h.iter().enumerate().skip(1) {
        assert_hertz(r, &profile(&out, k + 1), 0.28, 0.03, &format!("elastic, u_n = {} mm", r["u_n"] * 1e3));
    }
    for r in &h {
        // symmetric indentation: no horizontal force beyond round-off
        assert!(r["F_s"].abs() < 1e-9 * r["F_n"], "F_s = {}", r["F_s"]);
        assert!((r["a_left"] - r["a_right"]).abs() < 1e-9 * r["a_right"]);
        // global balance: the contact force is carried by the fixed base
        assert!((r["F_n"] - r["reaction_y_bottom"]).abs() < 1e-8 * r["F_n"]);
        // semismooth Newton settles the active set in a few iterations
        assert!(r["newton_iterations"] <= 8.0, "{} Newton iterations", r["newton_iterations"]);
    }
}

/// The paper's indentation and hold at reduced resolution (R/30).
fn reduced_indent() -> String {
    let s = at_r30(&config("indent.toml"));
    let s = edit(&s, "until = 1.0e5\nsteps = 60", "until = 1.0e7\nsteps = 30");
    edit(&s, "every = 10", "every = 1")
}

#[test]
fn poroelastic_indentation_is_undrained_then_drained() {
    let out = run_scene("contact_poro", &reduced_indent(), 1, &[]);
    let h = history(&out);
    // step 6: end of the 0.3 s indentation (a^2/D = 33 s: undrained, but
    // the drained surface under the contact relaxes a layer sqrt(D t) =
    // 0.5 mm deep, one element here); measured a +2.7 %, p0 -3.0 % at R/30
    // (VERIFICATION.md has R/120); allow 4 %
    let k0 = h.iter().position(|r| (r["time"] - 0.3).abs() < 1e-9).unwrap();
    assert_hertz(&h[k0], &profile(&out, k0 + 1), 0.5, 0.04, "undrained, t = 0.3 s");
    // the hard first hold step of 1e-6 s converges at once
    assert!(h[k0 + 1]["newton_iterations"] <= 3.0);
    assert!((h[k0 + 1]["time"] - h[k0]["time"] - 1e-6).abs() < 1e-12);
    let end = h.last().unwrap();
    assert_hertz(end, &profile(&out, h.len()), 0.28, 0.03, "drained, t = 1e7 s");
    // relaxation at fixed depth: monotone, to a plateau
    for w in h[k0..].windows(2) {
        assert!(w[1]["F_n"] <= w[0]["F_n"] * (1.0 + 1e-9), "F_n rose at t = {}", w[1]["time"]);
    }
    let ratio = end["F_n"] / h[k0]["F_n"];
    eprintln!("F_n(inf)/F_n(0) = {ratio:.4} (Hui et al.: 1/(2-2nu) = 0.6944 at fixed contact width)");
    // fully drained, the gel is the elastic control (same mesh, nu = 0.28):
    // measured 57.8707 against 57.8601 N/m
    let elastic = history(&run_scene("contact_poro_control", &config("indent_elastic.toml"), 1, &[]));
    let fe = elastic.last().unwrap()["F_n"];
    assert!((end["F_n"] - fe).abs() < 1e-3 * fe, "drained F_n {} vs elastic control {fe}", end["F_n"]);
    // measured 0.6716 against Hui et al.'s 1/(2-2nu) = 0.6944, which holds
    // at a fixed contact width; here the width (Hertz fit) shrinks from 5.58
    // to 5.25 mm as the gel drains (VERIFICATION.md); within 4 %
    assert!((ratio - 0.6944).abs() < 0.04 * 0.6944, "F_n(inf)/F_n(0) = {ratio}");
    // the exact limits of this geometry are the two elastic controls: the
    // relaxation runs from the undrained one (k = 0) to the drained one.
    // Measured: plateau ratio 0.6716 against 57.86/86.525 = 0.6687 (0.4 %,
    // the gel having drained a little during the 0.3 s indentation)
    let fu = history(&run_scene("contact_poro_undrained", &undrained_reduced(5), 1, &[])).last().unwrap()["F_n"];
    let limits = fe / fu;
    eprintln!("elastic limits of this geometry: F_drained/F_undrained = {limits:.4}");
    assert!((ratio - limits).abs() < 0.01 * limits, "F_n(inf)/F_n(0) = {ratio} vs {limits}");
}

#[test]
fn fast_indentation_is_undrained_hertz() {
    // The paper's 10 mm/s indentation leaves the gel 2.7 % (R/30) to 3.5 %
    // (R/120) wider than undrained Hertz, because a surface layer drains
    // during the 0.3 s of loading. Indenting 100 times faster (1 m/s) removes
    // that: measured at R/120 a +0.16 %, p0 +0.7 % (at 100 m/s: -0.02 %,
    // +0.8 %), at R/30 a +0.2 %, p0 -0.8 %. So the deviation is drainage,
    // not the model.
    let s = reduced_indent();
    let s = edit(&s, "[0.3, 3.0e-3]", "[0.003, 3.0e-3]");
    let s = edit(&s, "until = 0.3\n", "until = 0.003\n");
    let s = edit(&s, "until = 0.300001", "until = 0.003001");
    let s = edit(&s, "until = 1.0e7\nsteps = 30", "until = 1.0\nsteps = 2");
    let out = run_scene("contact_fast", &s, 1, &[]);
    let h = history(&out);
    let k0 = h.iter().position(|r| (r["time"] - 0.003).abs() < 1e-12).unwrap();
    assert_hertz(&h[k0], &profile(&out, k0 + 1), 0.5, 0.015, "undrained, indentation at 1 m/s");
}

#[test]
fn two_ranks_reproduce_one_rank_with_contact() {
    let scene = config("indent_elastic.toml");
    let (one, two) = (history(&run_scene("contact_1", &scene, 1, &[])), history(&run_scene("contact_2", &scene, 2, &[])));
    // to Newton's tolerance (tests/common; the fine box's Q2 nodes are
    // 0.5 mm apart)
    assert_same_contact_run("2 ranks", &one, &two, &["F_n", "F_s", "reaction_y_bottom"], snes_atol(GEL_SHEAR_MODULUS, INDENTER_RADIUS), GEL_SHEAR_MODULUS, 0.5e-3);
    for b in &two {
        // frictionless on a mesh symmetric about the indenter: F_s is zero
        // to Newton's tolerance
        assert!(b["F_s"].abs() < newton_tolerance("F_s", snes_atol(GEL_SHEAR_MODULUS, INDENTER_RADIUS), GEL_SHEAR_MODULUS, 0.5e-3), "F_s = {} of F_n = {}", b["F_s"], b["F_n"]);
    }
}

#[test]
fn contact_jacobian_matches_finite_differences() {
    // a small poroelastic indentation; PETSc compares the hand-coded
    // Jacobian (contact rows included) with finite differences at every
    // Newton iterate. Measured 5e-10 to 4e-9; an error in a contact
    // derivative gives 1e-4 or more
    let s = config("indent_elastic.toml");
    let s = edit(&s, "model = \"elastic\"", "model = \"poroelastic\"\npermeability = 9.9e-9\nfluid_viscosity = 1.0e3");
    let s = s.replace("solid = \"free\"", "solid = \"free\"\nfluid = \"drained\"").replace("solid = \"fixed\"", "solid = \"fixed\"\nfluid = \"impermeable\"");
    let s = small_indent_mesh(&s);
    let s = edit(&s, "steps = 6", "steps = 2");
    let (ratios, text) = fd_jacobian_check("contact_jac", &s);
    assert!(ratios.len() >= 4, "expected several Newton iterates: {text}");
    for r in ratios {
        assert!(r < 1e-6, "||J - Jfd||/||J|| = {r}");
    }
}

#[test]
fn undrained_control_matches_hertz_at_half_and_does_not_relax() {
    // zero permeability: the pressure is the incompressibility multiplier
    let out = run_scene("contact_undrained", &undrained_reduced(5), 1, &[]);
    let h = history(&out);
    // measured at R/30: a +0.2 %, p0 -0.8 % from Hertz with nu = 0.5
    assert_hertz(h.last().unwrap(), &profile(&out, h.len()), 0.5, 0.03, "undrained control");
    let k0 = h.iter().position(|r| (r["time"] - 0.3).abs() < 1e-9).unwrap();
    for r in &h[k0..] {
        assert!((r["F_n"] - h[k0]["F_n"]).abs() < 1e-8 * h[k0]["F_n"], "F_n changed in the hold: {}", r["F_n"]);
    }
}

/// The undrained control (k = 0) at R/30 with `hold` relaxation steps.
fn undrained_reduced(hold: usize) -> String {
    edit(&at_r30(&config("indent_undrained.toml")), "steps = 60", &format!("steps = {hold}"))
}

/// An R/120 indentation scene of configs/ at R/30 (the fine box widened
/// to keep the same reach).
fn at_r30(scene: &str) -> String {
    let s = edit(scene, "h_min = 2.5e-4", "h_min = 1.0e-3");
    let s = edit(&s, "fine_x = [-0.012, 0.012]", "fine_x = [-0.02, 0.02]");
    let s = edit(&s, "fine_y = [-0.006, 0.0]", "fine_y = [-0.01, 0.0]");
    edit(&s, "growth = 1.15", "growth = 1.3")
}

/// A small elastic indentation (fast to run many times).
fn small_elastic() -> String {
    small_indent_mesh(&config("indent_elastic.toml"))
}

#[test]
fn a_failed_newton_step_is_cut_and_retried() {
    let scene = small_elastic();
    let base = history(&run_scene("cut_base", &scene, 1, &[]));
    // at most 3 Newton iterations: the 0.5 mm load steps need more, so they
    // fail and are retried in halves
    let dir = workdir("cut_retry");
    let path = dir.join("scene.toml");
    std::fs::write(&path, &scene).unwrap();
    let out = dir.join("out");
    let o = porocontact(1, &["run", path.to_str().unwrap(), "--out", out.to_str().unwrap(), "-snes_max_it", "3"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("SNES_DIVERGED_MAX_IT") && err.contains("retrying with dt"), "{err}");
    let cut = history(&out);
    assert!(cut.len() > base.len(), "the cut run takes more (smaller) steps");
    // the same end state: the elastic contact problem has no history
    let (a, b) = (base.last().unwrap(), cut.last().unwrap());
    assert_eq!(a["time"], b["time"]);
    assert!((a["F_n"] - b["F_n"]).abs() < 1e-8 * a["F_n"], "{} vs {}", a["F_n"], b["F_n"]);
}

#[test]
fn a_run_that_cannot_continue_says_why_and_is_marked_failed() {
    // tolerances no solve can meet: every step fails, also after 10 cuts
    let dir = workdir("cut_fail");
    let path = dir.join("scene.toml");
    std::fs::write(&path, small_elastic()).unwrap();
    let out = dir.join("out");
    let o = porocontact(
        1,
        &["run", path.to_str().unwrap(), "--out", out.to_str().unwrap(), "-snes_rtol", "0", "-snes_atol", "0", "-snes_stol", "0", "-snes_max_it", "2"],
    );
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("step 1 ") && err.contains("SNES_DIVERGED_MAX_IT") && err.contains("cut 10 of at most 10"), "{err}");
    let run: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let status = run["status"].as_str().unwrap();
    assert!(status.starts_with("failed: step 1 "), "{status}");
    // no accepted step: the history has its header only
    assert_eq!(history(&out).len(), 0);
}

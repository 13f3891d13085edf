//! Frictionless sliding (paper Sec. 3.1): the poroelastic gel resists the
//! motion although the interface has no friction, with the leading edge of
//! the contact wider than the trailing one; the elastic control does not.
//! Reduced: R/30, 15 mm of sliding at 0.7 mm/s.

mod common;
use common::*;

fn shortened(scene: &str) -> String {
    let s = edit(scene, "[43.157, 0.03]", "[21.7286, 0.015]");
    edit(&s, "until = 43.157\nsteps = 60", "until = 21.7286\nsteps = 30")
}

#[test]
fn poroelastic_sliding_produces_friction_without_interface_friction() {
    let h = history(&run_scene("slide_poro", &shortened(&config("slide.toml")), 1, &[]));
    // the last third of the sliding: past the transient (10 mm, ~2 a)
    let tail = &h[h.len() - 10..];
    let mean = |k: &str| tail.iter().map(|r| r[k]).sum::<f64>() / tail.len() as f64;
    let (fs, fn_) = (mean("F_s"), mean("F_n"));
    eprintln!("poroelastic sliding: F_s = {fs:.4} N/m, F_n = {fn_:.3} N/m, a_left = {:.3e}, a_right = {:.3e}", mean("a_left"), mean("a_right"));
    // measured 1.0 N/m against 81 N/m (1.2 %); a resisting force of at least
    // 0.5 % of F_n, and on every step of the tail
    assert!(fs > 0.005 * fn_, "F_s = {fs}");
    assert!(tail.iter().all(|r| r["F_s"] > 0.0));
    // sliding to the left: the leading (left) half-width is the larger
    // (measured 5.89 against 5.40 mm)
    assert!(mean("a_left") > 1.05 * mean("a_right"));
    // (15 mm is not yet steady: F_s still grows 6 % per 2 mm; the means
    // over 4 mm windows are 0.75, 0.84, 0.89 N/m at u_s = 9, 11, 13 mm)
}

#[test]
fn sliding_can_stop_at_the_steady_state() {
    // a loose criterion (20 % over 3 mm windows) that the transient meets
    // before the end of the 15 mm path
    // (configs/slide.toml sets the detector's keys itself: replaced here)
    let s = edit(
        &shortened(&config("slide.toml")),
        "steady_distance = 5.0e-3\nsteady_tolerance = 5.0e-3",
        "steady_distance = 0.003\nsteady_tolerance = 0.2\nstop_at_steady = true",
    );
    let out = run_scene("slide_stop", &s, 1, &[]);
    let run: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["status"], "completed (steady state reached)");
    let h = history(&out);
    let last = h.last().unwrap();
    assert!(last["u_s"] < 0.015 - 1e-9, "stopped before the end of the path (u_s = {})", last["u_s"]);
    assert!(run["steady_state"]["F_s"].as_f64().unwrap() > 0.0);
    // the fields and contact profile of the last step are written
    assert!(out.join(format!("contact/step_{:05}.csv", h.len())).exists());
}

#[test]
fn elastic_sliding_produces_no_friction() {
    let s = shortened(&config("slide.toml"));
    let s = edit(&s, "model = \"poroelastic\"", "model = \"elastic\"");
    let s = s.replace("permeability = 9.9e-9\n", "").replace("fluid_viscosity = 1.0e3\n", "");
    let s = s.lines().filter(|l| !l.starts_with("fluid = ")).collect::<Vec<_>>().join("\n");
    let h = history(&run_scene("slide_elastic", &s, 1, &[]));
    for r in &h {
        // paper: the elastic control has a symmetric contact and zero F_s;
        // the discrete contact set moving over the nodes leaves a small
        // residue, below 1e-3 F_n
        assert!(r["F_s"].abs() < 1e-3 * r["F_n"], "t = {}: F_s = {}, F_n = {}", r["time"], r["F_s"], r["F_n"]);
    }
}

#[test]
fn the_predictor_saves_newton_iterations_and_changes_nothing_else() {
    // Newton starts from the last step's trend (src/driver/stepper.rs); on the
    // paper's sliding at R/30 it took 157 iterations against 327 from the
    // last solution, with the same F_s to 4e-9 N/m (BENCHMARKS.md); on this
    // small mesh 82 against 129
    let s = small_indent_mesh(&shortened(&config("slide.toml")));
    let with = history(&run_scene("predictor_on", &s, 1, &[]));
    let without = history(&run_scene("predictor_off", &s, 1, &["-porocontact_predictor", "0"]));
    let total = |h: &[std::collections::HashMap<String, f64>]| h.iter().map(|r| r["newton_iterations"]).sum::<f64>();
    let (a, b) = (total(&with), total(&without));
    eprintln!("Newton iterations: {a} with the predictor, {b} without");
    assert!(a < 0.75 * b, "{a} vs {b}");
    // the same states, to Newton's tolerance (tests/common): Newton only
    // starts elsewhere
    assert_same_contact_run("predictor", &with, &without, &["F_s", "F_n"], snes_atol(GEL_SHEAR_MODULUS, INDENTER_RADIUS), GEL_SHEAR_MODULUS, SMALL_MESH_NODE_SPACING);
}

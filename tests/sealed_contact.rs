//! A sealed contact (`indenter.drainage = "sealed"`; issue 12, part 2):
//! zero flux where the top surface is in contact, p = 0 where it is free,
//! switching with the contact set inside Newton. Checked on the small
//! domain (2 mm elements): the pressure at the surface, the two limits
//! (slow sliding is the drained top, fast sliding the impermeable one), the
//! exact Jacobian and one rank against two.

mod common;
use common::*;
use std::collections::HashMap;

/// Probes on the surface under the indenter's centre and 20 mm ahead of it
/// (free), and 2 mm below the centre.
const PROBES: &str = "\n[[output.probes]]\nname = \"centre\"\nx = 0.0\ny = 0.0\n[[output.probes]]\nname = \"free\"\nx = 0.02\ny = 0.0\n[[output.probes]]\nname = \"below\"\nx = 0.0\ny = -0.002\n";

/// configs/slide_steady.toml (u_n = 3 mm, solved in the indenter's frame)
/// on the small domain at `velocity`, with the top `top`: "drained",
/// "sealed" (the drained top, sealed under the contact) or "impermeable".
fn steady(velocity: &str, top: &str) -> String {
    let s = small_indent_mesh(&config("slide_steady.toml"));
    let s = edit(&s, "velocity = 0.7e-3", &format!("velocity = {velocity}"));
    let s = match top {
        "sealed" => edit(&s, "direction = \"left\"", "direction = \"left\"\ndrainage = \"sealed\""),
        "impermeable" => edit(&s, "[boundary.top]\nsolid = \"free\"\nfluid = \"drained\"", "[boundary.top]\nsolid = \"free\"\nfluid = \"impermeable\""),
        _ => s,
    };
    format!("{s}{PROBES}")
}

fn only_row(out: &std::path::Path) -> HashMap<String, f64> {
    history(out).pop().unwrap()
}

#[test]
fn a_sealed_contact_holds_pressure_under_the_indenter_and_none_beside_it() {
    let rows: Vec<HashMap<String, f64>> = ["drained", "sealed", "impermeable"].iter().map(|top| only_row(&run_scene(&format!("sealed_{top}"), &steady("0.7e-3", top), 1, &[]))).collect();
    let (drained, sealed, closed) = (&rows[0], &rows[1], &rows[2]);
    eprintln!("0.7 mm/s: p under the centre {:.1} / {:.1} / {:.1} Pa, F_n {:.3} / {:.3} / {:.3}, F_s {:.4} / {:.4} / {:.4} (drained / sealed / impermeable)", drained["p_centre"], sealed["p_centre"], closed["p_centre"], drained["F_n"], sealed["F_n"], closed["F_n"], drained["F_s"], sealed["F_s"], closed["F_s"]);
    // the free surface is drained, exactly (the drainage row p = 0)
    assert!(sealed["p_free"].abs() < 1e-12 * sealed["p_centre"], "p beside the contact: {}", sealed["p_free"]);
    // under the contact the pressure is held: measured 7.2 kPa against 0
    // drained and 8.5 kPa under an impermeable top
    assert_eq!(drained["p_centre"], 0.0);
    assert!(sealed["p_centre"] > 0.5 * closed["p_centre"] && sealed["p_centre"] < closed["p_centre"], "{} vs {}", sealed["p_centre"], closed["p_centre"]);
    // and the normal force lies between the two limits (measured 143.1,
    // 153.2, 157.6 N/m); Newton does not cycle (measured 6 iterations)
    assert!(drained["F_n"] < sealed["F_n"] && sealed["F_n"] < closed["F_n"]);
    assert!(sealed["newton_iterations"] <= 8.0, "{} Newton iterations", sealed["newton_iterations"]);
}

#[test]
fn slow_sliding_is_the_drained_top_and_fast_sliding_the_impermeable_one() {
    let run = |v: &str, top: &str| only_row(&run_scene(&format!("sealed_limit_{v}_{top}"), &steady(v, top), 1, &[]));
    // 1e-9 m/s: everything drains; the sealed contact is today's drained
    // model (measured F_n to 1e-7, against 3e-5 for the impermeable top)
    let (d, s) = (run("1.0e-9", "drained"), run("1.0e-9", "sealed"));
    assert!((s["F_n"] - d["F_n"]).abs() < 1e-6 * d["F_n"], "slow: {} vs {}", s["F_n"], d["F_n"]);
    // 10 m/s: nothing drains but through the surface itself, so sealing
    // the contact is sealing the top (measured F_n 159.22 against 159.11
    // impermeable and 156.41 drained)
    let (s, c) = (run("10.0", "sealed"), run("10.0", "impermeable"));
    assert!((s["F_n"] - c["F_n"]).abs() < 2e-3 * c["F_n"], "fast: {} vs {}", s["F_n"], c["F_n"]);
}

#[test]
fn the_sealed_jacobian_matches_finite_differences_and_two_ranks_match_one() {
    // steady (5 mm elements), and a transient: indent and hold (friction on).
    // On 4 mm elements the steady semismooth Newton cycles between two
    // active sets (residual 4.1e-2 and 0.55 in turn) since SUPG's length
    // became the node spacing: RELIABILITY.md, "Known limits"
    let s = edit(&steady("0.7e-3", "sealed"), "h_min = 2.0e-3", "h_min = 5.0e-3");
    let (ratios, text) = fd_jacobian_check("sealed_steady_jac", &s);
    assert!(ratios.len() >= 3, "{text}");
    assert!(ratios.iter().all(|&r| r < 1e-6), "steady: {ratios:?}");
    let t = small_indent_mesh(&config("relax.toml"));
    let t = edit(&t, "direction = \"left\"", "direction = \"left\"\ndrainage = \"sealed\"\nfriction = 0.2");
    let t = edit(&edit(&t, "h_min = 2.0e-3", "h_min = 4.0e-3"), "until = 0.3\nsteps = 6", "until = 0.3\nsteps = 2");
    let t = edit(&t, "until = 3.6333333\nsteps = 8", "until = 3.6333333\nsteps = 2");
    let t = edit(&t, "[[time.stage]]                # relaxation, log-spaced\nuntil = 1.0e5\nsteps = 40\nspacing = \"geometric\"\nfirst_step = 1.0e-5\n", "");
    let (ratios, text) = fd_jacobian_check("sealed_transient_jac", &t);
    assert!(ratios.len() >= 6, "{text}");
    // PETSc: O(1e-8) means correct (tests/parallel.rs)
    assert!(ratios.iter().all(|&r| r < 1e-6), "transient: {ratios:?}");
    // one rank against two, to Newton's tolerance (tests/common)
    let one = only_row(&run_scene("sealed_1rank", &steady("0.7e-3", "sealed"), 1, &[]));
    let two = only_row(&run_scene("sealed_2ranks", &steady("0.7e-3", "sealed"), 2, &[]));
    assert_same_contact_run("2 ranks", &[one], &[two], &["F_n", "F_s", "p_centre", "p_below", "p_min", "p_max"], snes_atol(GEL_SHEAR_MODULUS, INDENTER_RADIUS), GEL_SHEAR_MODULUS, SMALL_MESH_NODE_SPACING);
}

#[test]
fn a_sealed_relaxation_keeps_the_pressure_under_the_contact() {
    // configs/relax.toml (frictionless, u_n = 3 mm, u_s = 2 mm, held to
    // 1e5 s) on the small domain: the pressure under the contact decays by
    // drainage through the bulk and the free surface only
    let relax = |sealed: bool| {
        let s = small_indent_mesh(&config("relax.toml"));
        let s = if sealed { edit(&s, "direction = \"left\"", "direction = \"left\"\ndrainage = \"sealed\"") } else { s };
        let s = edit(&s, "until = 1.0e5\nsteps = 40", "until = 1.0e5\nsteps = 20");
        history(&run_scene(if sealed { "sealed_relax" } else { "drained_relax" }, &format!("{s}{PROBES}"), 1, &[]))
    };
    let (drained, sealed) = (relax(false), relax(true));
    let at = |h: &[HashMap<String, f64>], t: f64| h.iter().find(|r| r["time"] >= t).unwrap().clone();
    let (d1, s1) = (at(&drained, 10.0), at(&sealed, 10.0));
    eprintln!("t = {:.3} s: p under the centre {:.1} Pa sealed (0 drained), 2 mm below {:.1} / {:.1} Pa, F_n {:.3} / {:.3}", s1["time"], s1["p_centre"], d1["p_below"], s1["p_below"], d1["F_n"], s1["F_n"]);
    for r in &sealed {
        assert!(r["p_free"].abs() <= 1e-12 * r["p_max"].abs().max(1.0), "t = {}: p beside the contact {}", r["time"], r["p_free"]);
    }
    assert!(s1["p_centre"] > 0.0 && s1["p_below"] > d1["p_below"], "sealing holds the pressure");
    // the sealed gel relaxes more slowly: more force left at 10 s
    assert!(s1["F_n"] > d1["F_n"]);
}

#[test]
fn the_field_split_is_refused_with_a_sealed_contact_before_any_output() {
    // The drainage multipliers fit neither split (src/solver.rs): refused
    // with a message that says why, exit code 2, nothing written
    let s = small_indent_mesh(&config("relax.toml"));
    let s = edit(&s, "direction = \"left\"", "direction = \"left\"\ndrainage = \"sealed\"");
    let dir = workdir("sealed_fieldsplit");
    let path = dir.join("scene.toml");
    std::fs::write(&path, s).unwrap();
    let out = dir.join("out");
    let o = porocontact(1, &["run", path.to_str().unwrap(), "--out", out.to_str().unwrap(), "-pc_type", "fieldsplit"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("fieldsplit") && err.contains("sealed"), "{err}");
    assert!(!out.exists(), "nothing written");
}

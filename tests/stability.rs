//! The stability suite: the cases that break poroelastic contact codes, at
//! reduced size (the scenes of configs/ on a 0.6 m x 0.15 m domain, 2 mm
//! elements under the contact, see `small_indent_mesh`). Each case runs on
//! one and on two ranks (the two must be the same run to Newton's
//! tolerance, tests/common) and asserts
//! - convergence within a stated Newton budget per step,
//! - bounded fields (the pore-pressure range, F_s against F_n),
//! - global force balance: the force on the indenter equals the reaction of
//!   the fixed base (the other sides are free), to 1e-6 F_n.
//!
//! The numbers quoted as "measured" are from these reduced runs.

mod common;
use common::*;
use std::collections::HashMap;

type Row = HashMap<String, f64>;

/// An indentation scene of configs/ (R/120) on the small test mesh.
fn small(name: &str) -> String {
    let s = edit(&config(name), "h_min = 2.5e-4", "h_min = 1.0e-3");
    small_indent_mesh(&edit(&s, "growth = 1.15", "growth = 1.3"))
}

/// Run `scene` on one and two ranks; the histories must be the same run to
/// Newton's tolerance (tests/common::assert_same_contact_run: forces,
/// pressures, the depth and the half-widths, the contact set up to its
/// edge nodes), the other columns (the schedule, the prescribed motion) to
/// 1e-8 of their largest value. Returns the one-rank history.
fn both_ranks(name: &str, scene: &str) -> Vec<Row> {
    let one = history(&run_scene(&format!("{name}_1"), scene, 1, &[]));
    let two = history(&run_scene(&format!("{name}_2"), scene, 2, &[]));
    assert_eq!(one.len(), two.len(), "{name}: the same steps on one and two ranks");
    // iteration counts may differ where a residual ends near the
    // tolerance: not compared
    // a node exactly on the friction cone may count as stuck on one and
    // slipping on the other (its traction is the same either way)
    for (a, b) in one.iter().zip(&two).filter(|(a, _)| a.contains_key("n_stick")) {
        assert!((a["n_stick"] - b["n_stick"]).abs() <= 1.0, "{name}: n_stick {} vs {}", a["n_stick"], b["n_stick"]);
    }
    // the node spacing is at most h_min (Q1 and Q2 alike)
    let h_min: f64 = scene.lines().find_map(|l| l.strip_prefix("h_min = ")).and_then(|v| v.split_whitespace().next()?.parse().ok()).expect("the scene's h_min");
    let newton: Vec<&str> = one[0].keys().map(|k| k.as_str()).filter(|k| k.starts_with("F_") || k.starts_with("reaction_") || k.starts_with("p_") || k.starts_with("ux_") || k.starts_with("uy_") || *k == "u_n").collect();
    assert_same_contact_run(name, &one, &two, &newton, snes_atol(GEL_SHEAR_MODULUS, INDENTER_RADIUS), GEL_SHEAR_MODULUS, h_min);
    let counted = ["wall_seconds", "linear_iterations", "newton_iterations", "n_stick", "n_contact", "a_left", "a_right"];
    for k in one[0].keys().map(|k| k.as_str()).filter(|k| !newton.contains(k) && !counted.contains(k)) {
        // the schedule and the prescribed motion (time, dt, u_s): the same
        // numbers computed the same way on each rank
        let scale = one.iter().map(|r| r[k].abs()).fold(1e-300, f64::max);
        for (a, b) in one.iter().zip(&two) {
            assert!((a[k] - b[k]).abs() <= 1e-8 * scale, "{name}: {k} = {} on one rank, {} on two", a[k], b[k]);
        }
    }
    one
}

/// Newton budget, force balance and bounded F_s on every step.
fn check_steps(name: &str, h: &[Row], newton_budget: f64) {
    let most = h.iter().map(|r| r["newton_iterations"]).fold(0.0, f64::max);
    eprintln!("{name}: {} steps, at most {most} Newton iterations in a step", h.len());
    for r in h {
        let t = r["time"];
        assert!(r["newton_iterations"] <= newton_budget, "{name}, t = {t}: {} Newton iterations (budget {newton_budget})", r["newton_iterations"]);
        // the bottom is the only supported side: it carries the whole load
        let scale = r["F_n"].abs().max(1e-9);
        assert!((r["F_n"] - r["reaction_y_bottom"]).abs() < 1e-6 * scale, "{name}, t = {t}: F_n {} vs base {}", r["F_n"], r["reaction_y_bottom"]);
        // sliding to the left: F_s (resisting) and the base's x reaction agree
        assert!((r["F_s"] - r["reaction_x_bottom"]).abs() < 1e-6 * scale, "{name}, t = {t}: F_s {} vs base {}", r["F_s"], r["reaction_x_bottom"]);
    }
}

/// Pressure probes down the axis under the indenter, one per element
/// boundary (2 mm) to 20 mm deep.
fn axis_probes(scene: &str) -> String {
    let probes: Vec<String> = (0..=10).map(|k| format!("{{ name = \"z{k}\", x = 0.0, y = {} }}", -0.002 * k as f64)).collect();
    let s = edit(scene, "[output]", &format!("[output]\nprobes = [{}]", probes.join(", ")));
    edit(&s, "fine_y = [-0.006, 0.0]", "fine_y = [-0.02, 0.0]")
}

/// Node-to-node oscillation of the axis pressure below the first `skip`
/// nodes: where successive differences d_i = p_i - p_(i-1) change sign, the
/// smaller of the two, summed, relative to the largest pressure. A smooth
/// profile with at most one extremum scores (nearly) zero, a checkerboard
/// of amplitude A about 2 A per node pair. (The curvature of a smooth
/// profile does not count, unlike a second difference.)
fn oscillation_index(r: &Row, skip: usize) -> f64 {
    let p: Vec<f64> = (0..=10).map(|k| r[&format!("p_z{k}")]).collect();
    let top = p.iter().skip(skip).map(|v| v.abs()).fold(0.0, f64::max);
    let d: Vec<f64> = p.windows(2).skip(skip).map(|w| w[1] - w[0]).collect();
    d.windows(2).filter(|w| w[0] * w[1] < 0.0).map(|w| w[0].abs().min(w[1].abs())).sum::<f64>() / top
}

#[test]
fn the_undrained_instant_and_steps_far_below_the_vermeer_verruijt_bound() {
    // indentation to 3 mm in 0.3 s, one step of 1e-6 s, then steps growing
    // from 1e-6 s to 0.5 s: all below h^2/(6D) = 0.74 s for h = 2 mm
    let s = axis_probes(&small("indent.toml"));
    let s = edit(&s, "until = 1.0e5\nsteps = 60\nspacing = \"geometric\"\nfirst_step = 1.0e-5", "until = 0.5\nsteps = 12\nspacing = \"geometric\"\nfirst_step = 1.0e-6");
    let mut index = HashMap::new();
    for elements in ["Q2Q1", "Q1Q1"] {
        let s = edit(&s, "elements = \"Q2Q1\"", &format!("elements = \"{elements}\""));
        let h = both_ranks(&format!("vv_{elements}"), &s);
        check_steps(elements, &h, 8.0);
        let k0 = h.iter().position(|r| (r["time"] - 0.3).abs() < 1e-12).unwrap();
        // the 1e-6 s step barely moves the state: Newton converges at once
        assert!(h[k0 + 1]["newton_iterations"] <= 3.0);
        // bounded: no step raises the pressure above the undrained instant's,
        // and no spurious suction below a small fraction of it
        let p0 = h[k0]["p_max"];
        for r in &h[k0..] {
            assert!(r["p_max"] <= 1.001 * p0, "{elements}, t = {}: p_max {} above the undrained {p0}", r["time"], r["p_max"]);
            assert!(r["p_min"] >= -0.2 * p0, "{elements}, t = {}: p_min {}", r["time"], r["p_min"]);
        }
        // the oscillation index after the smallest steps
        let worst = h[k0 + 1..k0 + 4].iter().map(|r| oscillation_index(r, 1)).fold(0.0, f64::max);
        eprintln!("{elements}: oscillation index of the axis pressure below 2 mm in the first 1e-6 s steps: {worst:.3e}");
        index.insert(elements, worst);
    }
    // Q2/Q1 (inf-sup stable) decays monotonically with depth below the
    // drained surface layer (measured 0: 11344, 7260, 6039, ... Pa; the
    // node at 2 mm overshoots, as in Terzaghi, VERIFICATION.md). Q1/Q1's
    // value is reported, and larger (measured 0.074: 14270, 6610, 6649,
    // ..., 2872, 3362, 758 Pa)
    assert!(index["Q2Q1"] < 1e-3, "Q2Q1 oscillation index {}", index["Q2Q1"]);
    assert!(index["Q1Q1"] > index["Q2Q1"], "Q1Q1 {} vs Q2Q1 {}", index["Q1Q1"], index["Q2Q1"]);
}

/// configs/slide.toml on the small mesh: `distance` of sliding at `v` (m/s).
fn sliding(v: f64, distance: f64, steps: usize) -> String {
    let s = small_indent_mesh(&config("slide.toml"));
    let t_end = 0.3 + distance / v;
    let s = edit(&s, "[43.157, 0.03]", &format!("[{t_end}, {distance}]"));
    edit(&s, "until = 43.157\nsteps = 60", &format!("until = {t_end}\nsteps = {steps}"))
}

#[test]
fn sliding_at_the_extreme_velocities() {
    // 500 mm/s: undrained, the contact moves over the nodes in 20 steps of
    // 0.5 mm (4 ms each); 0.01 mm/s: drained, steps of 50 s
    for (v, name) in [(0.5, "fast"), (1e-5, "slow")] {
        let h = both_ranks(&format!("slide_{name}"), &sliding(v, 0.01, 20));
        check_steps(name, &h, 8.0);
        for r in &h {
            // no spurious friction: |F_s| stays a small fraction of F_n
            // (measured: the peak F_s/F_n at 0.7 mm/s is 1.2 %)
            assert!(r["F_s"].abs() < 0.03 * r["F_n"], "{name}, t = {}: F_s {} F_n {}", r["time"], r["F_s"], r["F_n"]);
            assert!(r["p_min"] > -0.2 * r["p_max"].max(1.0), "{name}, t = {}: p_min {} p_max {}", r["time"], r["p_min"], r["p_max"]);
        }
    }
}

/// configs/relax.toml on a mesh of `h` under the contact, with friction mu:
/// u_n = 3 mm, u_s = 2 mm at 500 mm/s, hold to 1e6 s.
fn relaxation(mu: f64, h: f64) -> String {
    let s = small_indent_mesh(&config("relax.toml"));
    let s = edit(&s, "h_min = 2.0e-3", &format!("h_min = {h}"));
    let s = edit(&s, "direction = \"left\"", &format!("direction = \"left\"\nfriction = {mu}"));
    let s = edit(&s, "[3.6333333, 2.0e-3]", "[0.304, 2.0e-3]");
    let s = edit(&s, "until = 3.6333333", "until = 0.304");
    edit(&s, "until = 1.0e5\nsteps = 40", "until = 1.0e6\nsteps = 30")
}

#[test]
fn shear_relaxation_at_mu_2_has_no_early_collapse_and_is_mesh_converged() {
    // the paper saw a fast relaxation event before 1e-3 s at mu = 0.8-2
    // and kept it under 20x refinement; we check what we see at two meshes
    let mut ratios = Vec::new();
    for h_min in [2.0e-3, 1.0e-3] {
        let h = both_ranks(&format!("relax_mu2_{h_min}"), &relaxation(2.0, h_min));
        // measured at most 5 Newton iterations per step at both meshes
        check_steps("mu = 2", &h, 10.0);
        let k0 = h.iter().position(|r| (r["time"] - 0.304).abs() < 1e-12).unwrap();
        let f0 = h[k0]["F_s"];
        let early = h.iter().filter(|r| r["time"] > 0.304 && r["time"] <= 0.304 + 1e-3).map(|r| r["F_s"] / f0).fold(f64::INFINITY, f64::min);
        let end = h.last().unwrap()["F_s"] / f0;
        eprintln!("h = {h_min}: F_s(t <= 1e-3 s)/F_s(0) >= {early:.4}, F_s(end)/F_s(0) = {end:.4}");
        // no fast event: F_s within 2 % of its start for the first 1e-3 s
        // (measured: unchanged to 1e-4; plateaus 0.7556 and 0.7509)
        assert!(early > 0.98, "h = {h_min}: F_s drops to {early} of its start within 1e-3 s");
        ratios.push(end);
    }
    // the plateau agrees between the two meshes within 3 %
    assert!((ratios[0] - ratios[1]).abs() < 0.03 * ratios[1], "plateaus {ratios:?}");
}

#[test]
fn deep_indentation_on_a_coarse_mesh() {
    // u_n = 3 mm on 4 mm elements: the contact half-width (5.5 mm) spans
    // about one and a half elements
    let s = small("indent.toml");
    let s = edit(&s, "h_min = 2.0e-3", "h_min = 4.0e-3");
    let s = edit(&s, "until = 1.0e5\nsteps = 60", "until = 1.0e5\nsteps = 10");
    let h = both_ranks("coarse", &s);
    check_steps("coarse", &h, 10.0);
    let r = h.iter().find(|r| (r["time"] - 0.3).abs() < 1e-12).unwrap();
    eprintln!("coarse: n_contact = {}, a = {:.3e} / {:.3e} m", r["n_contact"], r["a_left"], r["a_right"]);
    assert!(r["n_contact"] >= 3.0);
}

#[test]
fn abrupt_changes_of_the_step_size() {
    // 1e-6 s, 1e3 s, 1e-6 s, 1e3 s right after the indentation
    let s = small("indent.toml");
    let s = edit(
        &s,
        "[[time.stage]]                # relaxation, log-spaced\nuntil = 1.0e5\nsteps = 60\nspacing = \"geometric\"\nfirst_step = 1.0e-5",
        "[[time.stage]]\nuntil = 1000.300001\nsteps = 1\n[[time.stage]]\nuntil = 1000.300002\nsteps = 1\n[[time.stage]]\nuntil = 2000.300002\nsteps = 1",
    );
    let h = both_ranks("abrupt", &s);
    check_steps("abrupt", &h, 8.0);
    let k0 = h.iter().position(|r| (r["time"] - 0.3).abs() < 1e-12).unwrap();
    let dts: Vec<f64> = h[k0 + 1..].iter().map(|r| r["dt"]).collect();
    eprintln!("abrupt: steps {dts:?}");
    assert_eq!(dts.len(), 4);
    // F_n relaxes monotonically through the jumps; the pressure stays bounded
    for w in h[k0..].windows(2) {
        assert!(w[1]["F_n"] <= w[0]["F_n"] * (1.0 + 1e-9), "F_n rose at t = {}", w[1]["time"]);
        assert!(w[1]["p_max"] <= h[k0]["p_max"] * 1.001);
    }
}

#[test]
fn the_whole_contact_set_arrives_in_one_step() {
    // elastic, frictionless: indenting 3 mm in one step activates every
    // contact node at once; the contact problem has no history, so the end
    // state must equal that of six smaller steps
    let s = small_indent_mesh(&config("indent_elastic.toml"));
    let one_step = edit(&s, "until = 0.3\nsteps = 6", "until = 0.3\nsteps = 1");
    let a = both_ranks("one_step", &one_step);
    let b = history(&run_scene("six_steps", &s, 1, &[]));
    check_steps("one step", &a, 15.0);
    let (ra, rb) = (a.iter().find(|r| r["time"] == 0.3).unwrap(), b.iter().find(|r| r["time"] == 0.3).unwrap());
    eprintln!("one step: {} Newton iterations, n_contact {} (six steps: {})", ra["newton_iterations"], ra["n_contact"], rb["n_contact"]);
    assert!(ra["n_contact"] >= 5.0);
    assert_eq!(ra["n_contact"], rb["n_contact"]);
    assert!((ra["F_n"] - rb["F_n"]).abs() < 1e-8 * rb["F_n"], "F_n {} vs {}", ra["F_n"], rb["F_n"]);
}

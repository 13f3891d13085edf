//! Verification against analytic solutions (src/analytic/, one file per
//! problem: terzaghi.rs, mandel.rs, hertz.rs, cheng.rs; itself
//! checked against independent series and finite differences): Terzaghi's
//! consolidation and Mandel's problem, spatial and temporal convergence
//! rates, and the early-time pressure oscillation of Q1/Q1 next to Q2/Q1.
//! Tolerances are stated with each assertion; the measured values are in
//! VERIFICATION.md.

mod common;
use common::*;

fn last(out: &std::path::Path) -> std::collections::HashMap<String, f64> {
    history(out).pop().unwrap()
}

fn rel(row: &std::collections::HashMap<String, f64>, err: &str, norm: &str) -> f64 {
    row[err] / row[norm]
}

#[test]
fn terzaghi_matches_the_analytic_solution() {
    let out = run_scene("terzaghi", &config("terzaghi.toml"), 1, &[]);
    let r = last(&out);
    // space error alone (vs the backward-Euler series, exact in space):
    // measured 3.3e-4 (u) and 4.4e-4 (p) at h = L/20; allow 1e-3
    assert!(rel(&r, "l2_error_u_be", "l2_norm_u") < 1e-3, "{r:?}");
    assert!(rel(&r, "l2_error_p_be", "l2_norm_p") < 1e-3, "{r:?}");
    // against the exact solution the backward-Euler error (dt = 5 s,
    // first order) dominates: measured about 1.1 %; allow 2 %
    assert!(rel(&r, "l2_error_p", "l2_norm_p") < 0.02, "{r:?}");
    // global equilibrium: the base carries load x width = 1e4 Pa x 0.1 m
    assert!((r["reaction_y_bottom"] - 1000.0).abs() < 1e-9 * 1000.0, "{r:?}");
    // first step: undrained, the base pressure equals the load (10 kPa)
    // up to the diffusion during one step: sqrt(c dt) = 0.12 m << L
    let first = &history(&out)[0];
    assert!((first["p_base"] - 1.0e4).abs() < 1e-3 * 1.0e4, "{first:?}");
}

#[test]
fn mandel_matches_the_analytic_solution_and_shows_the_mandel_cryer_effect() {
    let out = run_scene("mandel", &config("mandel.toml"), 1, &[]);
    let h = history(&out);
    let p0 = 1.0e4 / 2.0; // F/(2a)
    // undrained first step: plate at -F(1 - nu_u)/(2G) b = -2.5 mm, the
    // centre at p0 (tolerance: one step of diffusion, 1 %)
    assert!((h[0]["plate_displacement"] + 2.5e-3).abs() < 0.01 * 2.5e-3, "{:?}", h[0]);
    assert!((h[0]["p_centre"] - p0).abs() < 0.01 * p0);
    // Mandel-Cryer: the centre pressure rises above p0; the exact peak is
    // 1.1069 p0 (src/analytic/mandel.rs, nu = 0.2); the geometric steps resolve it
    // within 3 %
    let peak = h.iter().map(|r| r["p_centre"]).fold(0.0, f64::max) / p0;
    assert!((peak - 1.1069).abs() < 0.03 * 1.1069, "peak {peak}");
    // late time: drained plate displacement -F(1 - nu) b/(2Ga) = -4 mm,
    // reached to within 1 % at t = 4 a^2/D
    let end = h.last().unwrap();
    assert!((end["plate_displacement"] + 4.0e-3).abs() < 0.01 * 4.0e-3, "{end:?}");
    // equilibrium: the bottom roller carries the plate force
    for r in &h {
        assert!((r["reaction_y_bottom"] - 1.0e4).abs() < 1e-8 * 1.0e4);
    }
}

/// Mandel with uniform steps on an h x h mesh; returns the final row.
fn mandel_uniform(name: &str, h: f64, elements: &str, steps: usize) -> std::collections::HashMap<String, f64> {
    let m = config("mandel.toml");
    let m = edit(&m, "h_min = 0.05", &format!("h_min = {h}"));
    let m = edit(&m, "elements = \"Q2Q1\"", &format!("elements = \"{elements}\""));
    let m = edit(&m, "until = 1500.0\nsteps = 40\nspacing = \"geometric\"\nfirst_step = 0.01", &format!("until = 100.0\nsteps = {steps}"));
    last(&run_scene(name, &m, 1, &[]))
}

#[test]
fn spatial_convergence_rates_on_mandel() {
    let hs = [0.25, 0.125, 0.0625];
    for (el, min_p, min_u) in [("Q2Q1", 1.9, 1.9), ("Q1Q1", 1.8, 1.9)] {
        let rows: Vec<_> = hs.iter().map(|&h| mandel_uniform(&format!("mandel_h{h}_{el}"), h, el, 10)).collect();
        let eu: Vec<f64> = rows.iter().map(|r| rel(r, "l2_error_u_be", "l2_norm_u")).collect();
        let ep: Vec<f64> = rows.iter().map(|r| rel(r, "l2_error_p_be", "l2_norm_p")).collect();
        let (ru, rp) = (rate(&hs, &eu), rate(&hs, &ep));
        eprintln!("{el}: u errors {eu:?} rate {ru:.2}; p errors {ep:?} rate {rp:.2}");
        // Q1 pressure: L2 rate 2. The displacement follows the pressure's
        // O(h^2) diffusion error (in Terzaghi u is the integral of p), so 2
        // for both pairs (VERIFICATION.md); allow 0.1 below
        assert!(rp > min_p, "{el}: pressure rate {rp}");
        assert!(ru > min_u, "{el}: displacement rate {ru}");
    }
}

#[test]
fn backward_euler_is_first_order_in_time() {
    // Terzaghi on a fine mesh (spatial error ~1e-4 of the solution, far below
    // the time error); dt = 20, 10, 5 s to t = 100 s
    let t = config("terzaghi.toml");
    let t = edit(&t, "h_min = 0.05", "h_min = 0.025");
    let t = edit(&t, "x = [0.0, 0.1]", "x = [0.0, 0.05]");
    let t = edit(&t, "x = 0.05, y = -1.0", "x = 0.025, y = -1.0");
    let t = edit(&t, "x = 0.05, y = 0.0", "x = 0.025, y = 0.0");
    let dts = [20.0, 10.0, 5.0];
    let errs: Vec<f64> = dts
        .iter()
        .map(|dt| {
            let s = edit(&t, "steps = 20", &format!("steps = {}", (100.0 / dt) as usize));
            let r = last(&run_scene(&format!("terzaghi_dt{dt}"), &s, 1, &[]));
            rel(&r, "l2_error_p", "l2_norm_p")
        })
        .collect();
    let order = rate(&dts, &errs);
    eprintln!("backward Euler: p errors {errs:?}, order {order:.2}");
    // first order: 1 within 0.15
    assert!((order - 1.0).abs() < 0.15, "temporal order {order}");
}

/// Node-to-node oscillation away from the boundary layer: the largest
/// second difference |p[i-1] - 2 p[i] + p[i+1]| over nodes at least `skip`
/// nodes from the drained top, relative to the load. The exact early-time
/// profile is flat (p = load) there, so any value is spurious.
fn checkerboard_index(p: &[f64], skip: usize, load: f64) -> f64 {
    (skip.max(1)..p.len() - 1).map(|i| (p[i - 1] - 2.0 * p[i] + p[i + 1]).abs() / load).fold(0.0, f64::max)
}

fn early_profile(elements: &str) -> Vec<f64> {
    // One step of 1e-4 s, far below the Vermeer-Verruijt bound
    // h^2/(6D) = 0.139 s: the drained top is a sharp boundary layer.
    let t = config("terzaghi.toml");
    let t = edit(&t, "elements = \"Q2Q1\"", &format!("elements = \"{elements}\""));
    let t = edit(&t, "until = 100.0\nsteps = 20", "until = 1.0e-4\nsteps = 1");
    let probes: Vec<String> = (0..=10).map(|k| format!("{{ name = \"z{k}\", x = 0.05, y = {} }}", -0.05 * k as f64)).collect();
    let t = edit(
        &t,
        "probes = [{ name = \"base\", x = 0.05, y = -1.0 }, { name = \"top\", x = 0.05, y = 0.0 }]",
        &format!("probes = [{}]", probes.join(", ")),
    );
    let r = last(&run_scene(&format!("early_{elements}"), &t, 1, &[]));
    (0..=10).map(|k| r[&format!("p_z{k}")]).collect()
}

#[test]
fn taylor_hood_is_free_of_the_early_time_oscillation_of_equal_order() {
    let th = early_profile("Q2Q1");
    let eq = early_profile("Q1Q1");
    let load = 1.0e4;
    let (ci_th, ci_eq) = (checkerboard_index(&th, 6, load), checkerboard_index(&eq, 6, load));
    let over_th = th.iter().cloned().fold(f64::MIN, f64::max) / load - 1.0;
    let over_eq = eq.iter().cloned().fold(f64::MIN, f64::max) / load - 1.0;
    eprintln!("early-time profile (dt = 1e-4 s, h = 0.05 m), Q2Q1: {th:?}\n  overshoot {over_th:.3e}, checkerboard index beyond 6h {ci_th:.3e}");
    eprintln!("early-time profile (dt = 1e-4 s, h = 0.05 m), Q1Q1: {eq:?}\n  overshoot {over_eq:.3e}, checkerboard index beyond 6h {ci_eq:.3e}");
    // Q2/Q1 (inf-sup stable): the boundary layer, 100 times thinner than an
    // element, gives an overshoot next to the drained top that decays by
    // about 4x per element (measured 27 %, see VERIFICATION.md); beyond 6
    // elements the profile is flat to 0.5 % of the load (measured 0.2 %)
    assert!(ci_th < 0.005, "Q2Q1 checkerboard index {ci_th}");
    // Q1/Q1: a checkerboard through the whole column (measured 1.6 x load)
    assert!(ci_eq > 0.5, "Q1Q1 checkerboard index {ci_eq}");
    assert!(over_eq > 2.0 * over_th, "overshoots Q1Q1 {over_eq} vs Q2Q1 {over_th}");
}

#[test]
fn adaptive_steps_reach_the_end_and_get_more_accurate_with_the_tolerance() {
    // Terzaghi with TSAdapt (basic) choosing the steps from a first step of
    // 0.01 s; measured (VERIFICATION.md): tolerance 1e-2 -> 80 steps, 1.8 %
    // pressure error; 1e-3 -> 242 steps, 0.71 %
    let t = config("terzaghi.toml");
    let t = edit(&t, "steps = 20", "spacing = \"adaptive\"\nfirst_step = 0.01\ntolerance = TOL");
    let mut errors = Vec::new();
    for tol in ["1e-2", "1e-3"] {
        let h = history(&run_scene(&format!("adaptive_{tol}"), &t.replace("TOL", tol), 1, &[]));
        let end = h.last().unwrap();
        assert_eq!(end["time"], 100.0, "the adaptive stage ends exactly at its end time");
        assert!(h.windows(2).all(|w| w[1]["time"] > w[0]["time"]));
        errors.push((end["step"], rel(end, "l2_error_p", "l2_norm_p")));
    }
    eprintln!("adaptive (steps, relative p error): {errors:?}");
    assert!(errors[1].0 > errors[0].0, "a tighter tolerance takes more steps");
    assert!(errors[1].1 < 0.6 * errors[0].1, "and gives a smaller error: {errors:?}");
    assert!(errors[1].1 < 0.01, "tolerance 1e-3 gives under 1 % ({:?})", errors[1]);
}

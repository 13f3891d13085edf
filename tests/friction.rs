//! Coulomb friction at the indenter (tangential multipliers, radial-return
//! NCP, slip measured relative to the indenter): stick then slip on an
//! elastic substrate, the exact Jacobian, and no tangential unknowns when
//! mu = 0.

mod common;
use common::*;

/// Elastic substrate, indent 1 mm in 0.1 s, then slide 3 mm in 0.3 s
/// (10 mm/s, the paper's Fig. 6 loading) with friction coefficient `mu`.
fn sliding_with_friction(mu: f64) -> String {
    let s = config("indent_elastic.toml");
    let s = edit(
        &s,
        "depth = [[0.0, 0.0], [0.3, 3.0e-3], [1.0e6, 3.0e-3]]",
        &format!("depth = [[0.0, 0.0], [0.1, 1.0e-3], [1.0e6, 1.0e-3]]\nshear = [[0.0, 0.0], [0.1, 0.0], [0.4, 3.0e-3]]\nfriction = {mu}"),
    );
    let s = edit(&s, "fine_x = [-0.02, 0.02]", "fine_x = [-0.02, 0.01]");
    edit(&s, "[[time.stage]]\nuntil = 0.3\nsteps = 6", "[[time.stage]]\nuntil = 0.1\nsteps = 2\n[[time.stage]]\nuntil = 0.4\nsteps = 30")
}

#[test]
fn elastic_sliding_sticks_then_slips_at_the_coulomb_force() {
    let mu = 0.2;
    let h = history(&run_scene("friction_elastic", &sliding_with_friction(mu), 1, &[]));
    for r in &h {
        // measured at most 6 (VERIFICATION.md)
        assert!(r["newton_iterations"] <= 8.0, "t = {}: {} Newton iterations", r["time"], r["newton_iterations"]);
    }
    // static stage: F_s grows with u_s while part of the contact sticks
    // (measured: 3 steps of 0.1 mm at mu = 0.2 before gross slip)
    let sliding: Vec<_> = h.iter().filter(|r| r["u_s"] > 0.0).collect();
    let sticking = sliding.iter().take_while(|r| r["n_stick"] > 0.0).count();
    assert!(sticking >= 2, "a static stage of {sticking} steps");
    for w in sliding[..sticking].windows(2) {
        assert!(w[1]["F_s"] > w[0]["F_s"]);
    }
    // gross slip: no node sticks, F_s = mu F_n up to the curvature of the
    // contact (the tractions follow the circle); measured 0.981
    let end = h.last().unwrap();
    assert_eq!(end["n_stick"], 0.0);
    let ratio = end["F_s"] / (mu * end["F_n"]);
    assert!((ratio - 1.0).abs() < 0.05, "F_s/(mu F_n) = {ratio}");
}

#[test]
fn friction_jacobian_matches_finite_differences() {
    let s = small_indent_mesh(&sliding_with_friction(0.2));
    let s = edit(&s, "steps = 30", "steps = 4");
    let s = edit(&s, "[0.4, 3.0e-3]", "[0.4, 1.0e-3]");
    let (ratios, text) = fd_jacobian_check("friction_jac", &s);
    assert!(ratios.len() >= 10, "expected the sticking and slipping iterates: {text}");
    // measured at most 1.6e-9
    for r in ratios {
        assert!(r < 1e-6, "||J - Jfd||/||J|| = {r}");
    }
}

#[test]
fn only_a_frictional_scene_has_tangential_unknowns() {
    let dir = workdir("friction_plan");
    for (mu, expect) in [(0.0, false), (0.2, true)] {
        let path = dir.join(format!("mu{mu}.toml"));
        std::fs::write(&path, sliding_with_friction(mu)).unwrap();
        let o = porocontact(1, &["plan", path.to_str().unwrap()]);
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(text.contains("contact (normal multipliers)"), "{text}");
        assert_eq!(text.contains("friction multipliers"), expect, "mu = {mu}: {text}");
    }
}

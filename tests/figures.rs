//! The paper's checks on relaxation (Figs. 7 and 9) and on the static
//! friction stage (Fig. 6), run through `porocontact sweep` at reduced size:
//! the scenes of configs/ on a small domain (0.6 m x 0.15 m, 2 mm elements
//! under the contact; see `small_indent_mesh`). The full-size figures are in
//! VERIFICATION.md.

mod common;
use common::*;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Run a sweep file whose base is the reduced `base_config`; returns the
/// output folder and the rows of sweep.csv.
fn sweep(name: &str, base_config: &str, body: &str) -> (PathBuf, Vec<HashMap<String, String>>) {
    sweep_on(name, &small_indent_mesh(&config(base_config)), body)
}

fn sweep_on(name: &str, base: &str, body: &str) -> (PathBuf, Vec<HashMap<String, String>>) {
    let dir = workdir(name);
    std::fs::write(dir.join("base.toml"), base).unwrap();
    std::fs::write(dir.join("sweep.toml"), format!("base = \"base.toml\"\n{body}")).unwrap();
    let out = dir.join("out");
    let o = porocontact(1, &["sweep", dir.join("sweep.toml").to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines.map(|l| header.iter().cloned().zip(l.split(',').map(String::from)).collect()).collect();
    (out, rows)
}

fn num(r: &HashMap<String, String>, k: &str) -> f64 {
    r[k].parse().unwrap_or_else(|_| panic!("{k} = {}", r[k]))
}

fn svg_exists(out: &Path, name: &str) {
    let svg = std::fs::read_to_string(out.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(svg.starts_with("<svg") && svg.contains("<polyline"), "{name}");
}

#[test]
fn frictionless_shear_force_relaxes_to_zero_much_faster_than_the_normal_force() {
    // Fig. 7: u_n = 3 mm, u_s = 2 mm at 0.6 and 500 mm/s, then held. On this
    // domain (0.15 m deep) drainage ends by L^2/D = 2.5e4 s.
    let (out, rows) = sweep(
        "fig7",
        "relax.toml",
        "program = \"relaxation\"\ndepths = [3.0e-3]\nvelocities = [6.0e-4, 5.0e-1]\ndistance = 2.0e-3\nsteps = 8\nhold = 1.0e6\nhold_steps = 30\n\
         indent_steps = 3\nset = { \"solver.options\" = \"-ts_type bdf -ts_bdf_order 2\" }\n",
    );
    // the figures' path (configs/sweep_fig7.toml): the sweep's `set` and
    // `indent_steps` reach every case, BDF2 with 3 + 8 + 30 steps
    for case in ["un3.000mm_v6.0000e-4", "un3.000mm_v5.0000e-1"] {
        let scene = std::fs::read_to_string(out.join(case).join("scene.toml")).unwrap();
        assert!(scene.contains("-ts_type bdf -ts_bdf_order 2"), "{case}: {scene}");
        let h = history(&out.join(case).join("out"));
        assert_eq!(h.iter().filter(|r| r["time"] <= 0.3 * (1.0 + 1e-9)).count(), 3, "{case}: indentation steps");
        assert_eq!(h.len(), 3 + 8 + 30, "{case}: steps");
    }
    for r in &rows {
        let (fs, fn_) = (num(r, "Fs_ratio"), num(r, "Fn_ratio"));
        let (ts, tn) = (num(r, "Fs_t_half"), num(r, "Fn_t_half"));
        eprintln!("V_s = {}: F_s(end)/F_s(0) = {fs:.4}, F_n(end)/F_n(0) = {fn_:.4}, half-times {ts:.3e} s and {tn:.3e} s", r["V_s"]);
        // paper: "the long-term limit of F_s is practically zero"
        // (measured 0.3-0.5 % at R/30 on the full domain, -1.6 % and -4.5 %
        // on this coarse mesh)
        assert!(fs.abs() < 0.06, "F_s(end)/F_s(0) = {fs}");
        // F_n relaxes to the drained plateau: 1/(2 - 2 nu) = 0.694 in a
        // half-space at fixed width, 0.669 for the full domain's elastic
        // limits (tests/contact.rs); this shallow domain is stiffer
        assert!(fn_ > 0.6 && fn_ < 0.8, "F_n(end)/F_n(0) = {fn_}");
        // "F_s relaxes much faster than F_n": measured 0.5-7 s against
        // 800 s at R/30 on the full domain; at least 20 times here
        assert!(ts * 20.0 < tn, "half-times: F_s {ts} s, F_n {tn} s");
    }
    svg_exists(&out, "relaxation_Fs.svg");
    svg_exists(&out, "relaxation_normalised.svg");
}

#[test]
fn friction_slows_the_shear_relaxation_towards_the_normal_one() {
    // Figs. 8-9: u_n = 3 mm, u_s = 2 mm at 500 mm/s, then held
    let (out, rows) = sweep(
        "fig9",
        "relax.toml",
        "program = \"relaxation\"\ndepths = [3.0e-3]\nvelocities = [5.0e-1]\nfrictions = [0.01, 0.2, 2.0]\ndistance = 2.0e-3\nsteps = 8\nhold = 1.0e6\nhold_steps = 30\n",
    );
    let ratio: Vec<f64> = rows.iter().map(|r| num(r, "Fs_ratio")).collect();
    let half: Vec<f64> = rows.iter().map(|r| num(r, "Fs_t_half")).collect();
    let fn_ratio = num(&rows[2], "Fn_ratio");
    eprintln!("F_s(end)/F_s(0) at mu = 0.01, 0.2, 2: {ratio:?}; half-times {half:?} s; F_n(end)/F_n(0) = {fn_ratio:.4}");
    // the plateau and the relaxation time grow with mu (paper Figs. 8, 9)
    assert!(ratio[0] < ratio[1] && ratio[1] < ratio[2], "{ratio:?}");
    assert!(half[0] < half[1] && half[1] < half[2], "{half:?}");
    // large mu: F_s relaxes like F_n (measured at R/30 on the full domain,
    // mu = 2: 0.766 against F_n's 0.672; the paper has both at 0.694)
    assert!((ratio[2] - fn_ratio).abs() < 0.2 * fn_ratio, "mu = 2: {} vs F_n {fn_ratio}", ratio[2]);
    // With the contact stuck, the plateau is the ratio of this geometry's
    // drained and undrained shear stiffnesses, which is not the normal one:
    // the same shear on the elastic control (nu = 0.28) and the undrained
    // one (k = 0). Measured at R/30 on the full domain: 30.24/38.87 = 0.778
    // against the relaxation's 0.766; within 3 %
    let elastic = "set = { material = { model = \"elastic\" } }\nunset = [\"material.permeability\", \"material.fluid_viscosity\", \"boundary.left.fluid\", \"boundary.right.fluid\", \"boundary.bottom.fluid\", \"boundary.top.fluid\"]\n";
    let (_, limits) = sweep(
        "fig9_limits",
        "relax.toml",
        &format!("program = \"relaxation\"\ndepths = [3.0e-3]\nvelocities = [5.0e-1]\nfrictions = [2.0]\ndistance = 2.0e-3\nsteps = 8\nhold = 1.0\nhold_steps = 2\nplots = []\n[[variant]]\nlabel = \"undrained\"\nset = {{ \"material.permeability\" = 0.0 }}\n[[variant]]\nlabel = \"drained\"\n{elastic}"),
    );
    let stuck = num(&limits[1], "Fs_hold") / num(&limits[0], "Fs_hold");
    eprintln!("stuck shear: F_s drained / undrained = {stuck:.4} against the relaxation plateau {:.4}", ratio[2]);
    assert!((ratio[2] - stuck).abs() < 0.03 * stuck, "mu = 2: plateau {} vs elastic limits {stuck}", ratio[2]);
    // small mu: the drained gel's inward surface displacement reverses the
    // slip under half the contact, and F_s nearly vanishes (measured 0.049
    // at R/30 on the full domain, 0.023-0.026 converged from R/60 on, with
    // either element pair; the paper reports about 0.2, VERIFICATION.md)
    assert!(ratio[0] < 0.15, "mu = 0.01: {}", ratio[0]);
    svg_exists(&out, "plateau_vs_mu.svg");
}

#[test]
fn static_friction_stage_of_the_gel_matches_the_nearly_incompressible_elastic_control() {
    // Fig. 6: u_n = 1 mm, sliding 0.2 mm at 10 mm/s with mu = 0.01, steps
    // growing from 1 um so that the stick stage (about 15 um) is resolved
    let elastic = |nu: f64| {
        format!(
            "set = {{ \"indenter.friction\" = 0.01, material = {{ model = \"elastic\", poisson_ratio = {nu} }} }}\nunset = [\"material.permeability\", \"material.fluid_viscosity\", \"boundary.left.fluid\", \"boundary.right.fluid\", \"boundary.bottom.fluid\", \"boundary.top.fluid\"]\n"
        )
    };
    let body = format!(
        "depths = [1.0e-3]\nvelocities = [1.0e-2]\ndistance = 2.0e-4\nsteps = 20\nfirst_slide_step = 1.0e-6\ntail = 5.0e-5\nmethod = \"transient\"\nplots = [\"Fs_vs_us\"]\n\
         [[variant]]\nlabel = \"gel\"\nset = {{ \"indenter.friction\" = 0.01 }}\n\
         [[variant]]\nlabel = \"elastic 0.495\"\n{}\
         [[variant]]\nlabel = \"elastic 0.28\"\n{}",
        elastic(0.495),
        elastic(0.28)
    );
    // 0.5 mm elements: 12 nodes across the 3 mm contact half-width
    let base = edit(&small_indent_mesh(&config("slide.toml")), "h_min = 2.0e-3", "h_min = 5.0e-4");
    let (out, _) = sweep_on("fig6", &base, &body);
    let runs: Vec<Vec<HashMap<String, f64>>> = ["gel", "elastic_0.495", "elastic_0.28"].iter().map(|v| history(&out.join(v).join("un1.000mm_v1.0000e-2/out"))).collect();
    // F_s against u_s from the start of sliding, less what the indentation
    // left (the friction of nodes that stuck as they touched)
    let sliding = |h: &[HashMap<String, f64>]| -> Vec<(f64, f64, f64)> {
        let f0 = h.iter().rfind(|r| r["u_s"] == 0.0).unwrap()["F_s"];
        h.iter().filter(|r| r["u_s"] > 0.0).map(|r| (r["u_s"], r["F_s"] - f0, r["n_stick"])).collect()
    };
    let (gel, e495, e28) = (sliding(&runs[0]), sliding(&runs[1]), sliding(&runs[2]));
    // the static stage: the steps in which part of the gel's contact sticks
    let stick = gel.iter().take_while(|p| p.2 > 0.0).count();
    assert!(stick >= 4, "a resolved static stage ({stick} steps)");
    for k in 0..stick {
        let (us, fg, _) = gel[k];
        let (f495, f28) = (e495[k].1, e28[k].1);
        eprintln!("u_s = {us:.3e} m: F_s gel {fg:.5e}, elastic nu = 0.495 {f495:.5e}, nu = 0.28 {f28:.5e}");
        // paper: the nu = 0.495 control "approaches the poroelastic case
        // during the static friction stage" (measured within 0.7 %; the
        // nu = 0.28 one is 25 % more compliant); within 5 %
        assert!((fg - f495).abs() < 0.05 * f495.abs(), "u_s = {us}: gel {fg} vs nu = 0.495 {f495}");
        // and the drained control is more compliant (smaller F_s at the same u_s)
        assert!(f28 < fg, "u_s = {us}: nu = 0.28 {f28} vs gel {fg}");
    }
    // "the onset of sliding occurs at the same F_s" (gross slip: no node
    // sticks; measured 0.444 against 0.458 N/m); the drained control slips
    // at a lower force (0.268 N/m: its F_n is lower)
    let onset = |p: &[(f64, f64, f64)]| p.iter().find(|q| q.2 == 0.0).unwrap().1;
    let (og, o495, o28) = (onset(&gel), onset(&e495), onset(&e28));
    eprintln!("onset of sliding: F_s gel {og:.5e}, nu = 0.495 {o495:.5e}, nu = 0.28 {o28:.5e}");
    assert!((og - o495).abs() < 0.05 * o495, "onset: gel {og} vs nu = 0.495 {o495}");
    assert!(o28 < 0.8 * og, "onset: nu = 0.28 {o28} vs gel {og}");
    svg_exists(&out, "Fs_vs_us.svg");
}

#[test]
fn the_stick_and_sealed_relaxation_sweeps_run_their_variants() {
    // the paths of configs/sweep_fig9b_stick.toml (a relaxation with
    // friction whose variants change the stick) and sweep_sealed_relax.toml
    // (a frictionless relaxation whose variant seals the contact), at the
    // figures' scheme (BDF2, indent_steps, set) on the small domain
    let common = "program = \"relaxation\"\ndepths = [3.0e-3]\ndistance = 2.0e-3\nsteps = 8\nindent_steps = 6\nhold = 1.0e6\nhold_steps = 30\nplots = [\"relaxation\"]\n\
                  set = { \"solver.options\" = \"-ts_type bdf -ts_bdf_order 2\" }\n";
    let (_, stick) = sweep(
        "fig9b_stick_small",
        "relax.toml",
        &format!("{common}velocities = [5.0e-1]\nfrictions = [0.01]\n[[variant]]\nlabel = \"exact stick\"\n[[variant]]\nlabel = \"gamma 100 um\"\nset = {{ \"indenter.elastic_slip\" = 1.0e-4 }}\n"),
    );
    let (exact, elastic) = (num(&stick[0], "Fs_ratio_at"), num(&stick[1], "Fs_ratio_at"));
    eprintln!("F_s(1e5 s)/F_s(0) at mu = 0.01: exact stick {exact:.4}, gamma = 100 um {elastic:.4}");
    // an elastic slip keeps the stuck traction that exact stick reverses as
    // the gel drains inwards (VERIFICATION.md, Figs. 8 and 9): the plateau
    // rises with gamma (tests/elastic_stick.rs measured 0.021 and 0.24 on
    // this mesh with backward Euler); at least three times here
    assert!(exact.abs() < 0.15 && elastic > 3.0 * exact.abs(), "exact {exact}, gamma 100 um {elastic}");
    let (_, sealed) = sweep(
        "sealed_relax_small",
        "relax.toml",
        &format!("{common}velocities = [6.0e-4]\n[[variant]]\nlabel = \"top drained\"\n[[variant]]\nlabel = \"contact sealed\"\nset = {{ \"indenter.drainage\" = \"sealed\" }}\n"),
    );
    let (d, s) = (&sealed[0], &sealed[1]);
    eprintln!(
        "drained: F_s(0) {:.4} N/m, half-time {:.3} s; sealed: {:.4} N/m, {:.3} s",
        num(d, "Fs_hold"),
        num(d, "Fs_t_half"),
        num(s, "Fs_hold"),
        num(s, "Fs_t_half")
    );
    // sealing the contact keeps fluid under it: a smaller shear asymmetry
    // that relaxes more slowly (full size: 2.6 times smaller, 1.46 times
    // slower; VERIFICATION.md, "A sealed contact")
    assert!(num(s, "Fs_hold") < num(d, "Fs_hold") && num(s, "Fs_t_half") > num(d, "Fs_t_half"), "{d:?}\n{s:?}");
}

//! Second-order time stepping (`-ts_type bdf -ts_bdf_order 2`): porocontact's
//! variable-step BDF2 on backward Euler's steps. Checked against Terzaghi's
//! analytic solution (its order), and for contact with friction: one rank
//! against two, and a stopped and resumed run against an uninterrupted one.

mod common;
use common::*;

use std::path::Path;

const BDF2: &str = "\n[solver]\noptions = \"-ts_type bdf -ts_bdf_order 2\"\n";

fn last(out: &Path) -> std::collections::HashMap<String, f64> {
    history(out).pop().unwrap()
}

/// Terzaghi on a fine mesh (spatial error ~1e-4 of the solution), dt = 20,
/// 10, 5 s to t = 100 s: the L2 error of p relative to its norm.
fn terzaghi_errors(extra: &str) -> Vec<f64> {
    let t = config("terzaghi.toml");
    let t = edit(&t, "h_min = 0.05", "h_min = 0.025");
    let t = edit(&t, "x = [0.0, 0.1]", "x = [0.0, 0.05]");
    let t = edit(&t, "x = 0.05, y = -1.0", "x = 0.025, y = -1.0");
    let t = edit(&t, "x = 0.05, y = 0.0", "x = 0.025, y = 0.0");
    [20.0, 10.0, 5.0]
        .iter()
        .map(|dt| {
            let s = edit(&t, "steps = 20", &format!("steps = {}", (100.0 / dt) as usize)) + extra;
            let r = last(&run_scene(&format!("order_terzaghi_{}_{dt}", extra.len()), &s, 1, &[]));
            r["l2_error_p"] / r["l2_norm_p"]
        })
        .collect()
}

#[test]
fn bdf2_is_second_order_in_time_on_terzaghi() {
    let be = terzaghi_errors("");
    let bdf2 = terzaghi_errors(BDF2);
    let order = rate(&[20.0, 10.0, 5.0], &bdf2);
    eprintln!("Terzaghi, p errors: backward Euler {be:?}, BDF2 {bdf2:?} (order {order:.2})");
    // second order (measured 2.3: the first step is backward Euler's, whose
    // error decays); and at every dt well below backward Euler's
    assert!(order > 1.8, "BDF2's temporal order {order}");
    for (b, e) in bdf2.iter().zip(&be) {
        assert!(b * 3.0 < *e, "BDF2 {b} against backward Euler {e}");
    }
}

/// configs/slide.toml on the small domain: indent 3 mm, slide 10 mm at
/// 0.7 mm/s in 20 steps, mu = 0.3, with BDF2.
fn small_slide_bdf2() -> String {
    let s = small_indent_mesh(&config("slide.toml"));
    let s = edit(&s, "fine_x = [-0.045, 0.012]", "fine_x = [-0.025, 0.012]");
    let s = edit(&s, "shear = [[0.0, 0.0], [0.3, 0.0], [43.157, 0.03]]", "shear = [[0.0, 0.0], [0.3, 0.0], [14.586, 0.01]]");
    let s = edit(&s, "direction = \"left\"", "direction = \"left\"\nfriction = 0.3");
    edit(&s, "until = 43.157\nsteps = 60", "until = 14.586\nsteps = 20") + BDF2
}

/// The same run to Newton's tolerance (tests/common::assert_same_contact_run):
/// F_s and F_n within 10 atol, and the half-widths within Newton's length
/// tolerance, or one node spacing where an edge node's label differs.
fn same_run(what: &str, a: &Path, b: &Path) {
    assert_same_contact_run(what, &history(a), &history(b), &["F_s", "F_n"], snes_atol(GEL_SHEAR_MODULUS, INDENTER_RADIUS), GEL_SHEAR_MODULUS, SMALL_MESH_NODE_SPACING);
}

/// Run `scene` on `ranks` with a test hook set: (scene path, output
/// folder, the process's output).
fn run_with_hook(name: &str, scene: &str, ranks: usize, (var, value): (&str, &str)) -> (std::path::PathBuf, std::path::PathBuf, std::process::Output) {
    let dir = workdir(name);
    let path = dir.join("scene.toml");
    std::fs::write(&path, scene).unwrap();
    let out = dir.join("out");
    let mut c = command(ranks);
    c.args(["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()]).env(var, value);
    let o = c.output().unwrap();
    (path, out, o)
}

#[test]
fn bdf2_with_friction_gives_the_same_run_on_two_ranks_and_after_a_resume() {
    let scene = small_slide_bdf2();
    let one = run_scene("order_bdf2_1", &scene, 1, &[]);
    let two = run_scene("order_bdf2_2", &scene, 2, &[]);
    same_run("2 ranks", &one, &two);
    let applied = std::fs::read_to_string(one.join("run.json")).unwrap();
    assert!(applied.contains("porocontact's BDF2"), "run.json says which scheme ran");
    // BDF2 differs from backward Euler (the scheme is in use)
    let be = run_scene("order_be_1", &scene.replace(BDF2, ""), 1, &[]);
    let (fb, fe) = (last(&one)["F_s"], last(&be)["F_s"]);
    assert!((fb - fe).abs() > 1e-4 * fe.abs(), "BDF2 {fb} against backward Euler {fe}");
    // stopped in step 15 (a sliding step with a BDF2 history) and resumed:
    // the checkpoint holds both past states, so the history is the same to
    // Newton's tolerance (not bit for bit: RELIABILITY.md); a resume that
    // lost U_(n-1) would run backward Euler's step, 1e-4 of F_s away
    let (path, out, stopped) = run_with_hook("order_bdf2_resume", &scene, 1, ("POROCONTACT_STOP_AFTER_STEP", "15"));
    assert_eq!(stopped.status.code(), Some(128 + 15), "{}", String::from_utf8_lossy(&stopped.stderr));
    let resumed = porocontact(1, &["run", path.to_str().unwrap(), "--resume", out.to_str().unwrap()]);
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    same_run("resumed", &one, &out);
}

#[test]
fn a_cut_bdf2_step_gives_the_run_scheduled_with_that_step_in_halves() {
    // step 15 (the 9th of the slide: dt = 0.7143 s, a BDF2 step) is rejected
    // once and retried as two halves: BDF2's ratios are then 0.5, 1 and 2,
    // with U_(n-1) kept over the cut. The same steps scheduled as stages
    // (stage boundaries are not kinks: BDF2 and its history carry on)
    // must give the same run, to Newton's tolerance (tests/common).
    let scene = small_slide_bdf2();
    let (_, cut, o) = run_with_hook("order_bdf2_cut", &scene, 2, ("POROCONTACT_REJECT_STEP", "15"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("step 15 ") && err.contains("POROCONTACT_REJECT_STEP") && err.contains("retrying with dt = 3.571e-1"), "{err}");
    let dt = (14.586 - 0.3) / 20.0;
    let (t8, t9) = (0.3 + 8.0 * dt, 0.3 + 9.0 * dt);
    let halves = edit(&scene, "until = 14.586\nsteps = 20", &format!("until = {t8:.17e}\nsteps = 8\n[[time.stage]]\nuntil = {t9:.17e}\nsteps = 2\n[[time.stage]]\nuntil = 14.586\nsteps = 11"));
    let planned = run_scene("order_bdf2_halves", &halves, 1, &[]);
    assert_eq!(history(&cut).len(), 27, "6 + 20 steps and the extra half");
    same_run("cut", &planned, &cut);
    // the scheduled halves run BDF2 (its history carries over the stage
    // boundaries), so the equality above says the cut's retry did too; and
    // the scheme is in use: backward Euler on the same schedule differs
    let be = run_scene("order_bdf2_halves_be", &halves.replace(BDF2, ""), 1, &[]);
    let (fb, fe) = (last(&planned)["F_s"], last(&be)["F_s"]);
    assert!((fb - fe).abs() > 1e-4 * fe.abs(), "BDF2 {fb} against backward Euler {fe}");
}

#[test]
fn a_bdf_order_porocontact_does_not_run_is_refused() {
    let dir = workdir("order_bad");
    let path = dir.join("scene.toml");
    std::fs::write(&path, small_slide_bdf2()).unwrap();
    let out = dir.join("out");
    let o = porocontact(1, &["run", path.to_str().unwrap(), "--out", out.to_str().unwrap(), "-ts_bdf_order", "3"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("-ts_bdf_order 3"), "{err}");
    assert!(!out.exists());
}

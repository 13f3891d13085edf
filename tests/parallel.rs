//! One rank and two ranks give the same answer (relative difference at most
//! 1e-8 in every history column and every field value), and the hand-coded
//! Jacobian matches PETSc's finite-difference Jacobian.

mod common;
use common::*;

/// The same linear run on 1 and 2 ranks (tests/common::assert_same_linear_run):
/// every column to 1e-8 of its physical scale, so that a reaction along a
/// roller is compared with the load. Two ranks factor another matrix
/// ordering and sum the partition's contributions in another order: the
/// direct solve's round-off, ε κ of the scale (measured at most 3e-13 in the
/// runs without contact, under the README's round-off perturbations); a missing or doubled contribution at the
/// partition's interface is 1e-3 of the scale or more.
fn compare_histories(a: &std::path::Path, b: &std::path::Path) {
    assert_same_linear_run("2 ranks", &history(a), &history(b), 1e-8);
}

#[test]
fn two_ranks_reproduce_one_rank_for_mandel() {
    let scene = config("mandel.toml");
    let one = run_scene("par_mandel_1", &scene, 1, &[]);
    let two = run_scene("par_mandel_2", &scene, 2, &[]);
    compare_histories(&one, &two);
    let (f1, f2) = (fields(&one), fields(&two));
    assert_eq!(f1.len(), f2.len(), "both runs cover the same nodes");
    let smax = f1.iter().map(|f| f.1[1].abs()).fold(0.0, f64::max);
    let pmax = f1.iter().map(|f| f.1[0].abs()).fold(0.0, f64::max);
    for (a, b) in f1.iter().zip(&f2) {
        assert_eq!(a.0, b.0);
        assert!((a.1[0] - b.1[0]).abs() <= 1e-8 * pmax, "pressure at {:?}: {} vs {}", a.0, a.1[0], b.1[0]);
        assert!((a.1[1] - b.1[1]).abs() <= 1e-8 * smax, "stress_yy at {:?}: {} vs {}", a.0, a.1[1], b.1[1]);
    }
    // the VTK values (read by meshio) are the solver's: the probe at the
    // centre and the plate displacement at the top corner, from history.csv
    let end = history(&one).pop().unwrap();
    let at = |x: i64, y: i64| f1.iter().find(|f| f.0 == (x, y)).unwrap().1;
    assert!((at(0, 0)[0] - end["p_centre"]).abs() <= 1e-12 * end["p_centre"].abs());
    assert!((at(1_000_000_000, 1_000_000_000)[2] - end["plate_displacement"]).abs() <= 1e-12 * end["plate_displacement"].abs());
    // the two-rank output is a .pvtu with one piece per rank
    assert!(two.join("fields/step_00040.pvtu").exists());
    assert!(two.join("fields/step_00040_1.vtu").exists());
}

#[test]
fn two_ranks_reproduce_one_rank_for_terzaghi_q1q1() {
    let scene = edit(&config("terzaghi.toml"), "elements = \"Q2Q1\"", "elements = \"Q1Q1\"");
    let one = run_scene("par_terz_1", &scene, 1, &[]);
    let two = run_scene("par_terz_2", &scene, 2, &[]);
    compare_histories(&one, &two);
}

#[test]
fn hand_coded_jacobian_matches_finite_differences() {
    for (name, ranks) in [("mandel.toml", 1), ("terzaghi.toml", 2)] {
        let text = config(name);
        let every = text.lines().find(|l| l.starts_with("every = ")).unwrap().to_string();
        // small mesh and two steps: PETSc's finite-difference Jacobian costs
        // one residual per unknown
        let scene = edit(&text, &every, "every = 0");
        let h = scene.lines().find(|l| l.starts_with("h_min = ")).unwrap().to_string();
        let scene = edit(&scene, &h, "h_min = 0.1");
        let steps = scene.lines().find(|l| l.starts_with("steps = ")).unwrap().to_string();
        let scene = edit(&scene, &steps, "steps = 2");
        let (ratios, text) = fd_jacobian_check_on(&format!("jac_{ranks}"), &scene, ranks);
        assert!(!ratios.is_empty(), "no Jacobian test output: {text}");
        // PETSc: O(1e-8) means correct; a wrong entry gives O(1e-2) or more
        for r in ratios {
            assert!(r < 1e-7, "{name}: ||J - Jfd||/||J|| = {r}");
        }
    }
}

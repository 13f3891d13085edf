//! `porocontact study`: a mesh ladder of Mandel's problem (small, fast),
//! checked against what Richardson extrapolation must give for a
//! second-order method, and the refusal of bad study files.

mod common;
use common::*;
use std::collections::HashMap;

const LADDER: &str = "base = \"mandel.toml\"\nmeasure = \"at\"\nat = 20.4\noutputs = [\"p_centre\", \"ux_edge\"]\nreference = \"richardson\"\njobs = 2\n\
[[setting]]\nlabel = \"h = 1/5\"\nh = 0.2\nset = { \"mesh.h_min\" = 0.2 }\n\
[[setting]]\nlabel = \"h = 1/10\"\nh = 0.1\nset = { \"mesh.h_min\" = 0.1 }\n\
[[setting]]\nlabel = \"h = 1/20\"\nh = 0.05\n\
[[setting]]\nlabel = \"h = 1/10 Q1Q1\"\nset = { \"mesh.h_min\" = 0.1, \"mesh.elements\" = \"Q1Q1\" }\n";

fn rows(text: &str) -> Vec<HashMap<String, String>> {
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines.map(|l| header.iter().cloned().zip(l.split(',').map(String::from)).collect()).collect()
}

#[test]
fn a_mesh_ladder_gives_second_order_richardson_and_marks_the_cheapest_setting() {
    let dir = workdir("study_mandel");
    std::fs::write(dir.join("mandel.toml"), config("mandel.toml")).unwrap();
    std::fs::write(dir.join("study.toml"), LADDER).unwrap();
    let out = dir.join("out");
    let o = porocontact(1, &["study", dir.join("study.toml").to_str().unwrap(), "--out", out.to_str().unwrap(), "--tol", "0.001"]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}\n{stdout}", String::from_utf8_lossy(&o.stderr));
    let table = rows(&std::fs::read_to_string(out.join("study.csv")).unwrap());
    assert_eq!(table.len(), 4);
    let num = |r: &HashMap<String, String>, k: &str| -> f64 { r[k].parse().unwrap() };
    // Q2/Q1 is second order (VERIFICATION.md: 2.00 in both fields), so the
    // three-level Richardson must find an order near 2 for the centre
    // pressure, and each halving must cut the error about four times
    let refs = std::fs::read_to_string(out.join("reference.csv")).unwrap();
    let p_ref = refs.lines().find(|l| l.starts_with("p_centre,")).unwrap();
    let order: f64 = p_ref.split("observed order ").nth(1).unwrap().trim_end_matches(')').trim_end_matches(')').parse().unwrap();
    eprintln!("{p_ref}");
    assert!((order - 2.0).abs() < 0.3, "observed order {order}");
    let (e5, e10) = (num(&table[0], "error_p_centre"), num(&table[1], "error_p_centre"));
    assert!(e5 / e10 > 3.0 && e5 / e10 < 5.5, "error ratio {}", e5 / e10);
    // every setting reports its cost
    for r in &table {
        assert_eq!(r["status"], "completed");
        assert!(num(r, "unknowns") > 0.0 && num(r, "newton_iterations") >= 40.0 && num(r, "wall_seconds") > 0.0 && num(r, "peak_memory_mib") > 0.0, "{r:?}");
    }
    // the cheapest setting within 1e-3 on both outputs is named (measured
    // errors on p: 7.4e-3, 1.8e-3, 4.2e-4 from h = 1/5 to 1/20, and 2.5e-3
    // for Q1/Q1 at 1/10, whose edge displacement is exact to 1e-6)
    assert!(stdout.contains("all outputs within 0.001: h = 1/20 "), "{stdout}");
    // "Cheapest" is by measured wall time, which the machine's load sets
    // (h = 1/10 and h = 1/10 Q1Q1 take about 1 s each and run side by side,
    // jobs = 2): the named setting is the one of least wall time in the
    // table among those within 0.001 on ux_edge, not a fixed one
    let within: Vec<&HashMap<String, String>> = table.iter().filter(|r| num(r, "error_ux_edge") < 0.001).collect();
    assert!(within.len() >= 2, "ux_edge within 0.001: {within:?}");
    // (the table has the wall time to 0.01 s: a tie there may go either way)
    let least = within.iter().map(|r| num(r, "wall_seconds")).fold(f64::INFINITY, f64::min);
    let cheapest: Vec<&str> = within.iter().filter(|r| num(r, "wall_seconds") == least).map(|r| r["setting"].as_str()).collect();
    let ux = stdout.split("ux_edge").nth(1).unwrap_or_else(|| panic!("{stdout}"));
    assert!(cheapest.iter().any(|c| ux.contains(&format!("cheapest within 0.001: {c} ("))), "expected one of {cheapest:?} (least wall time within 0.001):\n{stdout}");
    let svg = std::fs::read_to_string(out.join("front.svg")).unwrap();
    assert!(svg.contains("h = 1/10 Q1Q1") && svg.matches("<circle").count() >= 3, "the front labels its points");
    // again: refused without --force or --resume; --resume keeps all four
    let study = dir.join("study.toml");
    assert_eq!(porocontact(1, &["study", study.to_str().unwrap(), "--out", out.to_str().unwrap()]).status.code(), Some(2));
    let again = porocontact(1, &["study", study.to_str().unwrap(), "--out", out.to_str().unwrap(), "--resume"]);
    assert!(again.status.success());
    assert_eq!(String::from_utf8_lossy(&again.stderr).matches("kept from the earlier study").count(), 4);
}

#[test]
fn a_bad_study_file_is_refused_before_anything_runs() {
    let dir = workdir("study_bad");
    std::fs::write(dir.join("mandel.toml"), config("mandel.toml")).unwrap();
    let out = dir.join("out");
    for (edit_from, edit_to, expect) in [
        ("measure = \"at\"", "measure = \"mean\"", "line 2: `measure`: value \"mean\" is not allowed: must be one of last, steady, at"),
        ("reference = \"richardson\"", "reference = \"h = 1/3\"", "line 5: `reference`: value \"h = 1/3\""),
        ("at = 20.4\n", "", "line 2: `at`: is required for measure = \"at\""),
        ("\"mesh.h_min\" = 0.2", "\"mesh.h_min\" = -0.2", "line 8: `setting[0]`: \"h = 1/5\": `mesh.h_min`"),
        ("label = \"h = 1/20\"", "label = \"h = 1/10\"", "line 16: `setting[2].label`: labels must be distinct"),
        ("\"ux_edge\"]", "\"curve:\"]", "line 4: `outputs`: value \"curve:\" is not allowed: a history column, \"p_max\", \"t_half:COLUMN\", \"ratio:COLUMN\" or \"curve:COLUMN[@X]\""),
        ("\"ux_edge\"]", "\"ratio:ux_edge\"]", "line 4: `hold_start`: is required for a t_half or ratio output (s)"),
    ] {
        let text = edit(LADDER, edit_from, edit_to);
        std::fs::write(dir.join("study.toml"), text).unwrap();
        let o = porocontact(1, &["study", dir.join("study.toml").to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(REFUSED_BATCH_EXIT), "{err}");
        assert!(err.contains(expect), "expected `{expect}` in: {err}");
        assert!(!out.exists(), "nothing is written for a bad study file");
    }
    // and the tolerance on the command line
    std::fs::write(dir.join("study.toml"), LADDER).unwrap();
    let o = porocontact(1, &["study", dir.join("study.toml").to_str().unwrap(), "--out", out.to_str().unwrap(), "--tol", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--tol -1"));
}

#[test]
fn a_curve_output_is_compared_point_by_point_with_its_richardson_curve() {
    // the whole history p_centre(t) of Mandel's problem as one output, on
    // three meshes with the same time steps (a spatial ladder)
    let dir = workdir("study_curve");
    std::fs::write(dir.join("mandel.toml"), config("mandel.toml")).unwrap();
    let study = "base = \"mandel.toml\"\nmeasure = \"at\"\nat = 20.4\noutputs = [\"curve:p_centre@time\", \"ratio:p_centre\"]\nhold_start = 1.0\nreference = \"richardson\"\njobs = 2\n\
[[setting]]\nlabel = \"h = 1/5\"\nh = 0.2\nset = { \"mesh.h_min\" = 0.2 }\n\
[[setting]]\nlabel = \"h = 1/10\"\nh = 0.1\nset = { \"mesh.h_min\" = 0.1 }\n\
[[setting]]\nlabel = \"h = 1/20\"\nh = 0.05\n";
    std::fs::write(dir.join("study.toml"), study).unwrap();
    let out = dir.join("out");
    let o = porocontact(1, &["study", dir.join("study.toml").to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}\n{stdout}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("Richardson point by point"), "{stdout}");
    let table = rows(&std::fs::read_to_string(out.join("study.csv")).unwrap());
    assert_eq!(table.len(), 3);
    let num = |r: &HashMap<String, String>, k: &str| -> f64 { r[k].parse().unwrap() };
    // a convergent discretization: each halving of h brings the curve
    // nearer the limit
    let e: Vec<f64> = table.iter().map(|r| num(r, "error_curve:p_centre@time")).collect();
    assert!(e[0] > e[1] && e[1] > e[2] && e[2] > 0.0, "curve errors {e:?}");
    // the error is the largest deviation from the reference curve relative
    // to the curve's largest |p|: recomputed here from the finest run's
    // history, to the prints' rounding (the reference with 11 digits,
    // study.csv's errors with 5)
    let reference: Vec<(f64, f64)> = std::fs::read_to_string(out.join("reference_curve_p_centre_time.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let (t, p) = l.split_once(',').unwrap();
            (t.parse().unwrap(), p.parse().unwrap())
        })
        .collect();
    assert!(reference.len() > 10, "{} points", reference.len());
    let hist = history(&out.join("h_1_20").join("out"));
    let mine = |t: f64| hist.iter().find(|r| (r["time"] - t).abs() <= 1e-9 * t).map(|r| r["p_centre"]).unwrap();
    let scale = reference.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    let worst = reference.iter().map(|&(t, p)| (mine(t) - p).abs()).fold(0.0, f64::max) / scale;
    assert!((worst - e[2]).abs() <= 5e-5 * e[2] + 1e-10, "recomputed {worst:e}, study {:e}", e[2]);
    // the ratio output: p_centre at the step nearest t = 20.4 s over its
    // value at the last step by t = 1 s (study.csv prints it with 9
    // significant digits: 1e-8 covers the rounding)
    let near = hist.iter().min_by(|a, b| (a["time"] - 20.4).abs().total_cmp(&(b["time"] - 20.4).abs())).unwrap()["p_centre"];
    let start = hist.iter().rfind(|r| r["time"] <= 1.0 + 1e-12).unwrap()["p_centre"];
    let ratio = num(&table[2], "ratio:p_centre");
    assert!((ratio - near / start).abs() <= 1e-8 * ratio, "ratio {ratio} against {}", near / start);
}

//! `porocontact sweep`: a small grid of sliding velocities run side by side,
//! collected into a table with the peak velocity and drawn as an SVG.

mod common;
use common::*;

fn small_base() -> String {
    small_indent_mesh(&config("slide.toml"))
}

#[test]
fn a_velocity_sweep_finds_the_friction_peak_and_draws_it() {
    let dir = workdir("sweep_small");
    std::fs::write(dir.join("base.toml"), small_base()).unwrap();
    std::fs::write(
        dir.join("sweep.toml"),
        "base = \"base.toml\"\ndepths = [3.0e-3]\nvelocities = [5.0e-5, 7.0e-4, 1.0e-1]\ndistance = 0.01\nsteps = 10\ntail = 0.004\n",
    )
    .unwrap();
    let out = dir.join("out");
    let o = porocontact(1, &["sweep", dir.join("sweep.toml").to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // progress lines, one per run
    assert_eq!(String::from_utf8_lossy(&o.stderr).matches("] u_n = 3.00 mm").count(), 3);
    let table = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let header: Vec<&str> = table.lines().next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let rows: Vec<Vec<&str>> = table.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3);
    assert!(rows.iter().all(|r| r[col("status")] == "completed"));
    let fs: Vec<f64> = rows.iter().map(|r| r[col("F_s")].parse().unwrap()).collect();
    // non-monotonic in V_s: the middle velocity resists most (measured
    // 0.62, 1.17, 0.23 N/m on this coarse mesh)
    assert!(fs[1] > fs[0] && fs[1] > fs[2], "{fs:?}");
    let peaks = std::fs::read_to_string(out.join("peaks.csv")).unwrap();
    let peak: Vec<f64> = peaks.lines().nth(1).unwrap().split(',').skip(1).map(|v| v.parse().unwrap()).collect();
    // the refined peak lies between the neighbouring samples (mm/s), and
    // the paper's fit for 3 mm is 2.18/4.03 = 0.541 mm/s
    assert!(peak[1] > 0.05 && peak[1] < 100.0, "{peak:?}");
    assert!((peak[2] - 2.18 / 4.03).abs() < 1e-6);
    let svg = std::fs::read_to_string(out.join("Fs_vs_Vs.svg")).unwrap();
    assert_eq!(svg.matches("<circle").count(), 3);
    // each run is kept with its scene and log
    assert_eq!(std::fs::read_dir(&out).unwrap().filter(|e| e.as_ref().unwrap().path().is_dir()).count(), 3);
    // the same sweep again: refused without --force or --resume; --resume
    // keeps the three completed cases and writes the same table
    let sweep = dir.join("sweep.toml");
    let again = porocontact(1, &["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(again.status.code(), Some(2));
    let resumed = porocontact(1, &["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--resume"]);
    assert!(resumed.status.success());
    assert_eq!(String::from_utf8_lossy(&resumed.stderr).matches("kept from the earlier sweep").count(), 3);
    // the same results (the wall time of a kept case is its solver's, from run.json)
    let wall = col("wall_seconds");
    let strip = |t: &str| -> Vec<String> { t.lines().map(|l| l.split(',').enumerate().filter(|(i, _)| *i != wall).map(|(_, v)| v).collect::<Vec<_>>().join(",")).collect() };
    assert_eq!(strip(&std::fs::read_to_string(out.join("sweep.csv")).unwrap()), strip(&table));
}

#[test]
fn a_bad_sweep_file_is_refused_before_anything_runs() {
    let dir = workdir("sweep_bad");
    std::fs::write(dir.join("base.toml"), small_base()).unwrap();
    std::fs::write(dir.join("sweep.toml"), "base = \"base.toml\"\ndepths = []\nvelocities = [1e-3]\ndistance = 0.01\nsteps = 10\ntail = 0.004\n").unwrap();
    let out = dir.join("out");
    let o = porocontact(1, &["sweep", dir.join("sweep.toml").to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("`depths` must be"));
    assert!(!out.exists());
    // each bad key is named, with what is allowed, before anything is written
    for (text, key) in [
        ("program = \"creep\"\n", "`program` is \"creep\": must be \"steady\" or \"relaxation\""),
        ("plots = [\"histogram\"]\n", "`plots` has \"histogram\""),
        ("plots = [\"relaxation\"]\n", "which needs program = \"relaxation\""),
        ("hold = 10.0\n", "`hold` does not apply"),
        ("[[variant]]\nlabel = \"w\"\nset = { \"mesh.elements\" = \"Q3\" }\n", "case \"u_n = 3.00 mm, V_s = 1.0000e0 mm/s\": `mesh.elements`: value \"Q3\""),
        ("[[variant]]\nlabel = \"w\"\nunset = [\"mesh.nothing\"]\n", "`mesh.nothing`"),
    ] {
        let body = format!("base = \"base.toml\"\ndepths = [3e-3]\nvelocities = [1e-3]\ndistance = 0.01\nsteps = 10\ntail = 0.004\n{text}");
        std::fs::write(dir.join("sweep.toml"), body).unwrap();
        let o = porocontact(1, &["sweep", dir.join("sweep.toml").to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains(key), "expected `{key}` in: {err}");
        assert!(!out.exists());
    }
}

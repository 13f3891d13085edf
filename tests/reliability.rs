//! Runs that survive (RELIABILITY.md): a stopped run resumes to the same
//! history as an uninterrupted one, on 1 and 2 ranks; a failure on one rank
//! stops every rank with that rank's message and never hangs; a full disk
//! or an unwritable folder is reported by path with the last checkpoint
//! whole; a scene too large for memory is refused before any output.
//!
//! Every multi-rank run goes through `timeout`, so a hang fails the test
//! instead of blocking it.

mod common;
use common::*;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Longest a run of these tiny scenes may take before it counts as a hang.
const HANG: &str = "120";

/// `porocontact <args>` on `ranks` ranks under `timeout`, with `env` set.
fn porocontact_env(ranks: usize, args: &[&str], env: &[(&str, &str)]) -> Output {
    let inner = command(ranks);
    let mut c = Command::new("timeout");
    c.arg(HANG).arg(inner.get_program()).args(inner.get_args()).args(args);
    for (k, v) in inner.get_envs() {
        if let Some(v) = v {
            c.env(k, v);
        }
    }
    c.envs(env.iter().copied());
    let o = c.output().expect("could not start porocontact");
    assert_ne!(o.status.code(), Some(124), "porocontact hung (killed by timeout after {HANG} s):\n{}", text(&o));
    o
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// Terzaghi's column, 20 steps, fields every 5: about a second.
fn column() -> String {
    config("terzaghi.toml")
}

/// A folder with the scene in it; returns (scene path, output folder).
fn setup(name: &str, scene: &str) -> (PathBuf, PathBuf) {
    let dir = workdir(name);
    let path = dir.join("scene.toml");
    std::fs::write(&path, scene).unwrap();
    (path, dir.join("out"))
}

fn run_args<'a>(scene: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()];
    a.extend_from_slice(extra);
    a
}

fn status(out: &Path) -> String {
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    v["status"].as_str().unwrap().to_string()
}

/// The step the checkpoint is at (from its one-line JSON header).
fn checkpoint_step(out: &Path) -> usize {
    let bytes = std::fs::read(out.join("checkpoint/state.ckpt")).unwrap();
    let text = String::from_utf8_lossy(&bytes);
    let json = text.lines().nth(1).unwrap();
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    v["step"].as_u64().unwrap() as usize
}

/// A resumed run against the uninterrupted one. Not bit for bit: within a
/// stage of constant dt the matrix is kept from the stage's first step
/// (the scheduled dt differ in their last bits, `Assembly::bulk_assembled_at`),
/// and a resumed run factors it at the step it resumes from, whose dt
/// differs from the first step's in those bits; with contact the
/// condensation's columns are computed at other steps too. So the two
/// agree to the solver's tolerance (RELIABILITY.md, "Interruption and
/// restart"):
/// - without contact (Terzaghi: every step one direct solve of a linear
///   system, `-snes_type ksponly`), to 1e-10 of each quantity's physical
///   scale (tests/common::assert_same_linear_run: the largest |value| over
///   all columns of its kind, so that a reaction zero by symmetry is
///   compared with the load). A direct solve's error is
///   round-off, ε κ of that scale (measured at most 3e-13 under the
///   README's round-off perturbations, "Testing"); an error of the resume (a lost
///   state, a wrong dt) is a step's change, 1e-3 of the scale or more. The
///   counts are 1 by design (one linear solve per step) and equal;
/// - with contact, to Newton's tolerance (tests/common), the counts not
///   compared (whether a step's last residual lands above or below atol
///   turns on round-off);
/// - the step, and the time and dt to 1e-10 relative: planned times are
///   restored from the checkpoint, but an adaptive dt comes from TSAdapt's
///   error estimate, a difference of two solutions 1e-2 apart (the
///   stage's tolerance), which magnifies their round-off 100-fold, over
///   80 steps (measured 1e-12 relative on the development machine). A lost
///   TSAdapt history changes the next dt far more (RELIABILITY.md).
fn same_history(a: &[HashMap<String, f64>], b: &[HashMap<String, f64>], what: &str) {
    if !a[0].contains_key("F_n") {
        assert_same_linear_run(what, a, b, 1e-10);
        return;
    }
    assert_eq!(a.len(), b.len(), "{what}: {} rows against {}", a.len(), b.len());
    for (ra, rb) in a.iter().zip(b) {
        assert_eq!(ra["step"], rb["step"], "{what}: step");
        for k in ["time", "dt"] {
            assert!((ra[k] - rb[k]).abs() <= 1e-10 * ra[k].abs(), "{what}: {k} at step {}: {} against {}", ra["step"], ra[k], rb[k]);
        }
    }
    // every column but the counts (newton_iterations, linear_iterations,
    // n_stick) and those assert_same_contact_run checks itself
    let columns: Vec<&str> = a[0].keys().map(|k| k.as_str()).filter(|k| k.starts_with("F_") || k.starts_with("reaction_") || k.starts_with("p_") || k.starts_with("u_")).collect();
    assert_same_contact_run(what, a, b, &columns, snes_atol(GEL_SHEAR_MODULUS, INDENTER_RADIUS), GEL_SHEAR_MODULUS, SMALL_MESH_NODE_SPACING);
}

/// Stop `scene` in step `n` (the hook sends SIGTERM, as a user would),
/// check what the stopped run left, resume it on `resume_ranks`, and
/// compare with `reference`.
fn stop_and_resume(name: &str, scene: &str, ranks: usize, resume_ranks: usize, n: usize, reference: &Path) {
    let (path, out) = setup(name, scene);
    let stopped = porocontact_env(ranks, &run_args(&path, &out, &[]), &[("POROCONTACT_STOP_AFTER_STEP", &n.to_string())]);
    let said = text(&stopped);
    assert_eq!(stopped.status.code(), Some(128 + 15), "{name}: a stop is exit code 143 (SIGTERM):\n{said}");
    assert!(said.contains("stopped by SIGTERM after step") && said.contains("--resume"), "{name}: the message says how to resume:\n{said}");
    assert!(status(&out).starts_with("interrupted"), "{name}: run.json says {}", status(&out));
    assert_eq!(history(&out).len(), n, "{name}: the step in progress is finished");
    assert_eq!(checkpoint_step(&out), n, "{name}: and checkpointed");
    let resumed = porocontact_env(resume_ranks, &["run", path.to_str().unwrap(), "--resume", out.to_str().unwrap()], &[]);
    assert!(resumed.status.success(), "{name}: resume failed:\n{}", text(&resumed));
    assert_eq!(status(&out), "completed");
    same_history(&history(reference), &history(&out), name);
    // the time collection lists the same outputs at the same times (to
    // same_history's 1e-10: an adaptive step size is as sensitive as the
    // error estimate)
    let pvd = |d: &Path| -> Vec<(f64, String)> {
        let text = std::fs::read_to_string(d.join("fields.pvd")).unwrap();
        let attr = |l: &str, a: &str| l.split(&format!("{a}=\"")).nth(1).unwrap().split('"').next().unwrap().to_string();
        text.lines().filter(|l| l.contains("<DataSet")).map(|l| (attr(l, "timestep").parse().unwrap(), attr(l, "file"))).collect()
    };
    let (a, b) = (pvd(reference), pvd(&out));
    assert_eq!(a.len(), b.len(), "{name}: fields.pvd entries");
    for (ea, eb) in a.iter().zip(&b) {
        assert_eq!(ea.1, eb.1, "{name}: fields.pvd");
        assert!((ea.0 - eb.0).abs() <= 1e-10 * ea.0.abs(), "{name}: fields.pvd time {} against {}", ea.0, eb.0);
    }
}

#[test]
fn a_stopped_run_resumes_to_the_same_history_on_one_and_two_ranks() {
    let one = run_scene("rel_ref_1", &column(), 1, &[]);
    let two = run_scene("rel_ref_2", &column(), 2, &[]);
    stop_and_resume("rel_stop_1", &column(), 1, 1, 7, &one);
    stop_and_resume("rel_stop_2", &column(), 2, 2, 7, &two);
    // the checkpoint is in node order: a 2-rank run resumes on 1 rank
    // (to the 1e-8 that 1 and 2 ranks agree to, tests/parallel.rs)
    let (path, out) = setup("rel_stop_2_to_1", &column());
    porocontact_env(2, &run_args(&path, &out, &[]), &[("POROCONTACT_STOP_AFTER_STEP", "12")]);
    let o = porocontact_env(1, &["run", path.to_str().unwrap(), "--resume", out.to_str().unwrap()], &[]);
    assert!(o.status.success(), "{}", text(&o));
    let (a, b) = (history(&one), history(&out));
    assert_eq!(a.len(), b.len());
    for (ra, rb) in a.iter().zip(&b) {
        let (pa, pb) = (ra["p_base"], rb["p_base"]);
        assert!((pa - pb).abs() <= 1e-8 * pa.abs(), "p_base at step {}: {pa} against {pb}", ra["step"]);
    }
}

#[test]
fn adaptive_steps_and_friction_resume_to_the_same_history() {
    // adaptive: TSAdapt's next step depends on the last two solutions
    let adaptive = edit(&column(), "steps = 20", "spacing = \"adaptive\"\nfirst_step = 0.01\ntolerance = 1e-2");
    let reference = run_scene("rel_adapt_ref", &adaptive, 1, &[]);
    assert!(history(&reference).len() > 12);
    stop_and_resume("rel_adapt", &adaptive, 1, 1, 10, &reference);
    // Coulomb friction on the poroelastic gel while sliding: the slip is
    // measured from the state at the start of each step
    let s = small_indent_mesh(&config("slide.toml"));
    let s = edit(&s, "direction = \"left\"", "direction = \"left\"\nfriction = 0.3");
    let s = edit(&s, "until = 0.3\nsteps = 6", "until = 0.3\nsteps = 3");
    let sliding = edit(&s, "until = 43.157\nsteps = 60", "until = 10.0\nsteps = 6");
    let reference = run_scene("rel_friction_ref", &sliding, 1, &[]);
    assert!(history(&reference).iter().any(|r| r["n_stick"] > 0.0), "some nodes stick");
    stop_and_resume("rel_friction", &sliding, 1, 1, 5, &reference);
}

#[test]
fn a_real_sigterm_or_sigint_stops_after_the_step_in_progress() {
    // long enough to be caught in the middle; the signal comes from outside
    let long = edit(&column(), "steps = 20", "steps = 5000");
    for (ranks, signal, code) in [(1, "-INT", 130), (1, "-TERM", 143), (2, "-TERM", 0)] {
        let (path, out) = setup(&format!("rel_signal_{ranks}_{}", &signal[1..]), &long);
        let inner = command(ranks);
        let child = Command::new(inner.get_program())
            .args(inner.get_args())
            .envs(inner.get_envs().filter_map(|(k, v)| Some((k, v?))))
            .args(run_args(&path, &out, &[]))
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let started = std::time::Instant::now();
        while std::fs::read_to_string(out.join("history.csv")).map_or(0, |h| h.lines().count()) < 4 {
            assert!(started.elapsed().as_secs() < 60, "the run did not start");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        // to mpirun, which forwards SIGTERM to every rank
        Command::new("kill").arg(signal).arg(child.id().to_string()).status().unwrap();
        let o = child.wait_with_output().unwrap();
        let said = text(&o);
        if code != 0 {
            assert_eq!(o.status.code(), Some(code), "{signal} on {ranks} rank(s):\n{said}");
        } else {
            assert!(!o.status.success(), "{said}");
        }
        assert!(said.contains("--resume"), "{said}");
        assert!(status(&out).starts_with("interrupted"), "{}", status(&out));
        let rows = history(&out).len();
        assert!(rows < 5000, "stopped early");
        assert_eq!(checkpoint_step(&out), rows, "the checkpoint is at the history's last step");
    }
}

#[test]
fn resume_refuses_another_scene_and_a_folder_without_a_checkpoint() {
    let (path, out) = setup("rel_refuse", &column());
    porocontact_env(1, &run_args(&path, &out, &[]), &[("POROCONTACT_STOP_AFTER_STEP", "3")]);
    let other = path.with_file_name("other.toml");
    std::fs::write(&other, edit(&column(), "permeability = 1.0e-12", "permeability = 2.0e-12")).unwrap();
    let o = porocontact_env(1, &["run", other.to_str().unwrap(), "--resume", out.to_str().unwrap()], &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("different scene"), "{}", text(&o));
    assert_eq!(history(&out).len(), 3, "the stopped run is untouched");
    // a changed comment is the same scene
    std::fs::write(&other, column().replace("# Terzaghi", "# A comment changed; Terzaghi")).unwrap();
    let o = porocontact_env(1, &["run", other.to_str().unwrap(), "--resume", out.to_str().unwrap()], &[]);
    assert!(o.status.success(), "{}", text(&o));
    // a completed run has nothing to continue
    let o = porocontact_env(1, &["run", path.to_str().unwrap(), "--resume", out.to_str().unwrap()], &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("nothing to continue"), "{}", text(&o));
    // no run there at all
    let empty = workdir("rel_refuse_empty");
    let o = porocontact_env(1, &["run", path.to_str().unwrap(), "--resume", empty.to_str().unwrap()], &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("no run"), "{}", text(&o));
}

#[test]
fn a_nan_on_one_rank_stops_every_rank_with_its_message() {
    for (ranks, hook) in [(1, "0:3"), (2, "1:3")] {
        let (path, out) = setup(&format!("rel_nan_{ranks}"), &column());
        let o = porocontact_env(ranks, &run_args(&path, &out, &[]), &[("POROCONTACT_INJECT_NAN", hook)]);
        let said = text(&o);
        assert!(!o.status.success(), "{said}");
        assert!(said.contains("non-finite") && said.contains("step 3"), "{said}");
        if ranks == 2 {
            assert!(said.contains("rank 1: the residual has a non-finite entry"), "the failed rank is named:\n{said}");
        }
        let s = status(&out);
        assert!(s.starts_with("failed") && s.contains("non-finite"), "run.json: {s}");
        assert_eq!(history(&out).len(), 2, "no row for the failed step");
        assert_eq!(checkpoint_step(&out), 2, "the checkpoint before it is whole");
    }
}

#[test]
fn an_error_or_a_crash_on_one_rank_stops_every_rank() {
    // an error in rank 1's outputs only
    let (path, out) = setup("rel_fail_2", &column());
    let o = porocontact_env(2, &run_args(&path, &out, &[]), &[("POROCONTACT_INJECT_FAILURE", "1:4")]);
    let said = text(&o);
    assert_eq!(o.status.code(), Some(1), "{said}");
    assert!(said.contains("rank 1: POROCONTACT_INJECT_FAILURE"), "{said}");
    assert!(status(&out).starts_with("failed: rank 1"), "{}", status(&out));
    assert_eq!(checkpoint_step(&out), 3);
    // rank 1 dies (as on a failed allocation): mpirun ends rank 0 too
    let (path, out) = setup("rel_abort_2", &column());
    let o = porocontact_env(2, &run_args(&path, &out, &[]), &[("POROCONTACT_INJECT_ABORT", "1:4")]);
    assert!(!o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("rank 1: POROCONTACT_INJECT_ABORT"), "{}", text(&o));
    assert!(!status(&out).starts_with("completed"));
    assert_eq!(checkpoint_step(&out), 3);
}

#[test]
fn an_unwritable_output_folder_is_named() {
    // CI runs as root, which may write anywhere but not make a folder in /proc
    for ranks in [1, 2] {
        let (path, _) = setup(&format!("rel_proc_{ranks}"), &column());
        let o = porocontact_env(ranks, &["run", path.to_str().unwrap(), "--out", "/proc/porocontact-test/out"], &[]);
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        assert!(text(&o).contains("cannot create the output folder /proc/porocontact-test/out"), "{}", text(&o));
    }
}

#[test]
fn a_full_disk_stops_the_run_by_path_with_the_checkpoint_whole() {
    // 120 steps and fields only at the ends: history.csv outgrows every
    // other file, so a file-size limit between the two fails its write mid-run
    let scene = edit(&edit(&column(), "steps = 20", "steps = 120"), "every = 5", "every = 0");
    let reference = run_scene("rel_disk_ref", &scene, 1, &[]);
    let size = |p: PathBuf| std::fs::metadata(p).unwrap().len();
    let biggest_other = [reference.join("fields/step_00000.vtu"), reference.join("checkpoint/state.ckpt"), reference.join("run.json")]
        .into_iter()
        .map(size)
        .max()
        .unwrap();
    let history_size = size(reference.join("history.csv"));
    assert!(biggest_other + 8192 < history_size, "the history must outgrow the other files: {biggest_other} against {history_size} bytes");
    let limit_kib = ((biggest_other + history_size) / 2 / 1024).to_string();
    for ranks in [1, 2] {
        let (path, out) = setup(&format!("rel_disk_{ranks}"), &scene);
        let inner = command(ranks);
        let mut line = format!("ulimit -f {limit_kib}; exec timeout {HANG} {}", inner.get_program().to_str().unwrap());
        for a in inner.get_args().chain(run_args(&path, &out, &[]).iter().map(std::ffi::OsStr::new)) {
            line.push(' ');
            line.push_str(a.to_str().unwrap());
        }
        let o = Command::new("bash")
            .arg("-c")
            .arg(&line)
            .envs(inner.get_envs().filter_map(|(k, v)| Some((k, v?))))
            // MPI's own shared-memory files must not hit the limit: PMIx
            // keeps its store in memory, and the two ranks talk over TCP
            .env("PMIX_MCA_gds", "hash")
            .env("OMPI_MCA_btl", "self,tcp")
            .output()
            .unwrap();
        let said = text(&o);
        assert_eq!(o.status.code(), Some(1), "{ranks} rank(s):\n{said}");
        assert!(said.contains("cannot write the history") && said.contains("history.csv") && said.contains("File too large"), "{said}");
        assert!(status(&out).starts_with("failed"), "{}", status(&out));
        let rows = history(&out).len();
        assert!(rows > 10 && rows < 120, "{rows} rows");
        assert_eq!(checkpoint_step(&out), rows, "the checkpoint matches the last complete history");
        // with room again, the run continues to the same answer
        let o = porocontact_env(ranks, &["run", path.to_str().unwrap(), "--resume", out.to_str().unwrap()], &[]);
        assert!(o.status.success(), "{}", text(&o));
        if ranks == 1 {
            same_history(&history(&reference), &history(&out), "after a full disk");
        } else {
            assert_eq!(history(&out).len(), 120);
        }
    }
}

#[test]
fn a_scene_too_large_for_memory_is_refused_before_any_output() {
    // 5 million Q2Q1 elements: valid, but a direct solve needs ~300 GB
    let huge = edit(&edit(&column(), "h_min = 0.05", "h_min = 2.0e-4"), "x = [0.0, 0.1]", "x = [0.0, 0.2]");
    for ranks in [1, 2] {
        let (path, out) = setup(&format!("rel_memory_{ranks}"), &huge);
        let o = porocontact_env(ranks, &run_args(&path, &out, &[]), &[]);
        let said = text(&o);
        assert_eq!(o.status.code(), Some(2), "{said}");
        assert!(said.contains("needs an estimated") && said.contains("MemTotal"), "{said}");
        assert_eq!(said.lines().filter(|l| l.starts_with("porocontact:")).count(), 1, "one message (from rank 0): {said}");
        assert!(!out.exists(), "nothing written");
    }
    // the limit can be set: on the command line or in the environment
    let (path, out) = setup("rel_memory_limit", &column());
    let o = porocontact_env(1, &run_args(&path, &out, &["--memory-limit", "1"]), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("more than the limit of 1 MiB (--memory-limit)"), "{}", text(&o));
    let o = porocontact_env(1, &run_args(&path, &out, &[]), &[("POROCONTACT_MEMORY_LIMIT_MIB", "2")]);
    assert!(text(&o).contains("limit of 2 MiB (POROCONTACT_MEMORY_LIMIT_MIB)"), "{}", text(&o));
    assert!(!out.exists());
    let o = porocontact_env(1, &run_args(&path, &out, &["--memory-limit", "100"]), &[]);
    assert!(o.status.success(), "{}", text(&o));
}

//! The command line as a user meets it: help and version, exit codes of a
//! bad command line, PETSc options passed through, the progress line on a
//! terminal (and not in a pipe), and the result line at the end of a run.

mod common;
use common::*;

use std::process::{Command, Output, Stdio};

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// A small indentation: an elastic substrate, a coarse mesh, three steps.
fn small_indent() -> String {
    edit(&edit(&config("indent_elastic.toml"), "h_min = 1.0e-3", "h_min = 2.0e-3"), "steps = 6", "steps = 3")
}

#[test]
fn help_on_every_command_and_version_exit_0() {
    for args in [&["--help"][..], &["-h"], &["help"], &["run", "--help"], &["plan", "--help"], &["sweep", "--help"], &["study", "--help"], &["help", "study"]] {
        let o = porocontact(1, args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", text(&o));
        assert!(String::from_utf8_lossy(&o.stdout).contains("Usage: porocontact"), "{args:?}: {}", text(&o));
    }
    let o = porocontact(1, &["study", "--help"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("--tol <TOL>"), "{}", text(&o));
    let o = porocontact(1, &["--version"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), format!("porocontact {}", env!("CARGO_PKG_VERSION")));
}

#[test]
fn a_bad_command_line_exits_2() {
    let dir = workdir("cli_bad");
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, small_indent()).unwrap();
    let s = scene.to_str().unwrap();
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    for (args, says) in [
        (&[][..], "Usage"),
        (&["solve", s], "unrecognized subcommand"),
        (&["run"], "<SCENE>"),
        (&["run", s, "--out"], "--out <DIR>"),
        (&["run", s, "--memory-limit", "0"], "--memory-limit 0 is not allowed"),
        (&["run", s, "--memory-limit", "lots"], "invalid value 'lots'"),
        (&["run", s, "--resume", o, "--force"], "give one of them"),
        (&["run", s, "--resume", o, "--out", "elsewhere"], "give no other --out"),
        (&["run", s, "--quiet", "--progress"], "cannot be used with"),
        (&["run", s, "--out", o, "-ksp_monitor", "--force"], "unknown option --force here"),
        (&["plan", s, "--force"], "unknown option --force here"),
        (&["sweep", s, "--tol", "0.1"], "unexpected argument '--tol'"),
        (&["study", s, "--tol", "-1"], "--tol -1: must be a relative error > 0"),
    ] {
        let r = porocontact(1, args);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", text(&r));
        assert!(text(&r).contains(says), "{args:?}: expected `{says}` in: {}", text(&r));
    }
    assert!(!out.exists(), "nothing is written for a refused command line");
}

#[test]
fn petsc_options_reach_petsc_untouched() {
    let dir = workdir("cli_petsc");
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, small_indent()).unwrap();
    // -snes_view in an options file shows what the command line chose
    let opts = dir.join("petsc.opts");
    std::fs::write(&opts, "-snes_view\n").unwrap();
    let out = dir.join("out");
    let args = ["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "-snes_type", "ksponly", "-options_file", opts.to_str().unwrap(), "-log_view"];
    let o = porocontact(1, &args);
    let said = text(&o);
    assert!(o.status.success(), "{said}");
    // the contact scene's default is newtonls: ksponly is the command line's
    assert!(said.contains("SNES Object") && said.contains("type: ksponly"), "-options_file and -snes_type: {said}");
    assert!(said.contains("Performance Summary"), "-log_view: {said}");
    let h = history(&out);
    assert_eq!(h.len(), 3);
    assert!(h.iter().all(|r| r["newton_iterations"] == 1.0), "ksponly: one iteration per step");
}

/// Run `porocontact <args>` with stderr on a pseudo-terminal (`script`,
/// from util-linux); returns what the terminal showed.
fn on_terminal(args: &[&str]) -> Output {
    let line = std::iter::once(BIN).chain(args.iter().copied()).map(|a| format!("'{a}'")).collect::<Vec<_>>().join(" ");
    Command::new("script")
        .args(["-qec", &line, "/dev/null"])
        .stdin(Stdio::null())
        .output()
        .expect("could not start `script` (util-linux)")
}

#[test]
fn run_shows_a_progress_line_on_a_terminal_only() {
    let dir = workdir("cli_progress");
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, small_indent()).unwrap();
    let s = scene.to_str().unwrap();
    let out = |name: &str| dir.join(name).to_str().unwrap().to_string();

    let tty = on_terminal(&["run", s, "--out", &out("tty")]);
    let shown = String::from_utf8_lossy(&tty.stdout).into_owned();
    assert!(tty.status.success(), "{shown}");
    for step in 1..=3 {
        assert!(shown.contains(&format!("\rstep {step} of 3  t = ")), "step {step} in: {shown:?}");
    }
    for part in ["dt = ", "Newton ", "F_n = ", "F_s = ", "elapsed 0:", "left ~"] {
        assert!(shown.contains(part), "`{part}` in: {shown:?}");
    }
    // the line is cleared before the summary, which says the result
    assert!(shown.contains("\x1b[K"), "{shown:?}");
    assert!(shown.contains("last step: F_n = "), "{shown:?}");

    // in a pipe: no progress line, the same summary and history
    let piped = porocontact(1, &["run", s, "--out", &out("pipe")]);
    assert!(piped.status.success(), "{}", text(&piped));
    let said = text(&piped);
    assert!(!said.contains("step 1 of 3") && !said.contains('\r'), "{said:?}");
    assert!(said.contains("last step: F_n = "), "{said}");
    let strip = |name: &str| -> Vec<Vec<String>> {
        history(&dir.join(name)).iter().map(|r| {
            let mut cells: Vec<String> = r.iter().filter(|(k, _)| *k != "wall_seconds").map(|(k, v)| format!("{k}={v:e}")).collect();
            cells.sort();
            cells
        }).collect()
    };
    assert_eq!(strip("tty"), strip("pipe"), "the progress line changes no output");

    // --quiet on a terminal: no progress line; --progress in a pipe: the line
    let quiet = on_terminal(&["run", s, "--out", &out("quiet"), "--quiet"]);
    let shown = String::from_utf8_lossy(&quiet.stdout);
    assert!(quiet.status.success() && !shown.contains("step 1 of 3"), "{shown:?}");
    let forced = porocontact(1, &["run", s, "--out", &out("forced"), "--progress"]);
    assert!(forced.status.success() && String::from_utf8_lossy(&forced.stderr).contains("\rstep 3 of 3"), "{}", text(&forced));
}

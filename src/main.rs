//! `porocontact`: command-line entry point.
//!
//! ```text
//! porocontact run  SCENE.toml [--out DIR | --resume DIR] [--force] [--memory-limit MiB] [PETSc options]
//! porocontact plan SCENE.toml [PETSc options]
//! porocontact sweep SWEEP.toml [--out DIR] [--force | --resume]
//! porocontact study STUDY.toml [--out DIR] [--force | --resume] [--tol TOL]
//! ```
//!
//! Exit codes: 0 done; 1 a failure (a solve, a write, any rank); 2 refused
//! input (the scene, the command line, a checkpoint of another scene, a
//! scene that does not fit in memory); 128 + N stopped by signal N (130 for
//! SIGINT, 143 for SIGTERM) with a checkpoint to resume from.
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;
use std::rc::Rc;

use mpi::traits::*;
use porocontact::collective::{Agreement, Shared};
use porocontact::driver::{self, MemoryLimit, RunOptions};
use porocontact::{petsc, scene::Scene};

const USAGE: &str = "usage:
  porocontact run  SCENE.toml [--out DIR | --resume DIR] [--force] [--memory-limit MiB] [PETSc options]
  porocontact plan SCENE.toml [PETSc options]
  porocontact sweep SWEEP.toml [--out DIR] [--force | --resume]
  porocontact study STUDY.toml [--out DIR] [--force | --resume] [--tol TOL]

  run   solves the scene and writes DIR/run.json, DIR/history.csv,
        DIR/fields.pvd and a checkpoint after every step (default DIR:
        out/<scene name>); SIGINT or SIGTERM stops it after the step in
        progress, and `run SCENE --resume DIR` continues from there
  plan  prints the fields, unknown counts, loading program, time steps,
        solver options and memory estimate a run would use, without solving
  sweep runs a scene over a grid (variants x depths x velocities x friction
        coefficients) with the paper's steady-sliding or relaxation program,
        side by side, and writes sweep.csv and the figures (SVG) it names
  study runs a scene across a ladder of settings (mesh, elements, time step,
        solver), measures each setting's error against a reference and its
        cost, and writes study.csv and front.svg; --tol (default 0.01) marks
        the cheapest setting within that relative error
  --force overwrites an output folder that holds an earlier run (refused
  otherwise); sweep/study --resume keeps the cases completed before.
  --memory-limit MiB refuses a scene whose estimated memory is larger
  (default: POROCONTACT_MEMORY_LIMIT_MIB, else the physical memory).
  PETSc options (e.g. -pc_type fieldsplit -ksp_monitor -log_view) are passed
  through; they override the scene's [solver] options.";

struct Cli {
    command: String,
    scene: PathBuf,
    out: Option<PathBuf>,
    /// Overwrite an output folder that holds an earlier run.
    force: bool,
    /// sweep, study: keep the completed cases of an earlier sweep or study;
    /// run: continue from the checkpoint in the output folder.
    resume: bool,
    memory_limit: Option<f64>,
    /// study: the tolerance on the relative error.
    tol: Option<f64>,
    petsc_args: Vec<String>,
}

fn parse_cli(args: &[String]) -> Result<Cli, String> {
    let mut it = args.iter().skip(1);
    let command = it.next().ok_or("no command given")?.clone();
    if command == "-h" || command == "--help" || command == "help" {
        return Err(String::new());
    }
    if !["run", "plan", "sweep", "study"].contains(&command.as_str()) {
        return Err(format!("unknown command \"{command}\": must be run, plan, sweep or study"));
    }
    // The scene comes first; after it, --out DIR and PETSc options.
    let scene = match it.next() {
        Some(s) if !s.starts_with('-') => PathBuf::from(s),
        _ => return Err("no scene file given (it comes right after the command)".into()),
    };
    let mut out = None;
    let mut force = false;
    let mut resume = false;
    let mut memory_limit = None;
    let mut tol = None;
    let mut petsc_args = vec![args[0].clone()];
    while let Some(a) = it.next() {
        if a == "--force" {
            force = true;
        } else if a == "--resume" && (command == "sweep" || command == "study") {
            resume = true;
        } else if a == "--tol" && command == "study" {
            let v = it.next().ok_or("--tol needs a value")?;
            match v.parse::<f64>() {
                Ok(t) if t > 0.0 && t.is_finite() => tol = Some(t),
                _ => return Err(format!("--tol {v}: must be a relative error > 0 (e.g. 0.01)")),
            }
        } else if a == "--resume" && command == "run" {
            let dir = PathBuf::from(it.next().ok_or("--resume needs the output folder of the run to continue")?);
            if out.as_ref().is_some_and(|o| *o != dir) {
                return Err("--resume DIR continues the run in DIR: give no other --out".into());
            }
            out = Some(dir);
            resume = true;
        } else if a == "--out" {
            let dir = PathBuf::from(it.next().ok_or("--out needs a folder")?);
            if resume && command == "run" && out.as_ref() != Some(&dir) {
                return Err("--resume DIR continues the run in DIR: give no other --out".into());
            }
            out = Some(dir);
        } else if a == "--memory-limit" {
            let v = it.next().ok_or("--memory-limit needs a number of MiB")?;
            match v.parse::<f64>() {
                Ok(m) if m > 0.0 && m.is_finite() => memory_limit = Some(m),
                _ => return Err(format!("--memory-limit {v} is not allowed: must be a number of MiB > 0")),
            }
        } else {
            petsc_args.push(a.clone());
        }
    }
    if resume && force && command == "run" {
        return Err("--resume continues the run in its folder and --force starts it afresh: give one of them".into());
    }
    Ok(Cli { command, scene, out, force, resume, memory_limit, tol, petsc_args })
}

/// --out, or out/<scene file name>.
fn output_folder(cli: &Cli) -> PathBuf {
    let stem = cli.scene.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or("scene".into());
    cli.out.clone().unwrap_or_else(|| PathBuf::from("out").join(stem))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let cli = match parse_cli(&args) {
        Ok(c) => c,
        Err(e) => {
            if e.is_empty() {
                println!("{USAGE}");
                return ExitCode::SUCCESS;
            }
            eprintln!("porocontact: {e}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    // An earlier run's results are not overwritten by accident (a resumed
    // run continues them).
    if cli.command == "run" && cli.resume {
        let out = output_folder(&cli);
        let status = std::fs::read_to_string(out.join("run.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| v["status"].as_str().map(String::from));
        match status {
            None => {
                eprintln!("porocontact: --resume {}: no run.json there, so no run to continue", out.display());
                return ExitCode::from(2);
            }
            Some(s) if s.starts_with("completed") => {
                eprintln!("porocontact: --resume {}: that run is {s}: nothing to continue (--force runs it again)", out.display());
                return ExitCode::from(2);
            }
            Some(_) => {}
        }
    }
    if cli.command != "plan" {
        let out = output_folder(&cli);
        let marker = match cli.command.as_str() {
            "sweep" => "sweep.csv",
            "study" => "study.csv",
            _ => "run.json",
        };
        if out.join(marker).exists() && !cli.force && !cli.resume {
            eprintln!(
                "porocontact: the output folder {} holds an earlier {} ({}): pass --force to overwrite it, or --out another folder",
                out.display(),
                cli.command,
                marker
            );
            return ExitCode::from(2);
        }
    }
    if cli.command == "sweep" {
        // the sweep only orchestrates `porocontact run` processes
        return match porocontact::sweep::run(&cli.scene, Some(output_folder(&cli)), cli.force, cli.resume) {
            Ok(out) => {
                println!("porocontact sweep: table {}, figures {}/*.svg", out.join("sweep.csv").display(), out.display());
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("porocontact: {e}");
                ExitCode::from(1)
            }
        };
    }
    if cli.command == "study" {
        return match porocontact::study::run(&cli.scene, Some(output_folder(&cli)), cli.force, cli.resume, cli.tol) {
            Ok(_) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("porocontact: {e}");
                ExitCode::from(1)
            }
        };
    }
    let Some(universe) = mpi::initialize() else {
        eprintln!("porocontact: MPI could not be initialised");
        return ExitCode::from(1);
    };
    let world = universe.world();
    let rank = world.rank();
    // Every rank reads and validates the same file, so every rank fails
    // alike on bad input: no rank is left waiting.
    let scene = match Scene::from_file(&cli.scene) {
        Ok(s) => s,
        Err(e) => {
            if rank == 0 {
                eprintln!("porocontact: invalid scene {}: {e}", cli.scene.display());
            }
            return ExitCode::from(2);
        }
    };
    // A scene that would not fit is refused before anything is allocated
    // or written (the same estimate and limit on every rank).
    if cli.command == "run" {
        let checked = MemoryLimit::resolve(cli.memory_limit).and_then(|limit| driver::check_memory(&scene, &limit));
        if let Err(e) = checked {
            if rank == 0 {
                eprintln!("porocontact: {}: {e}", cli.scene.display());
            }
            return ExitCode::from(2);
        }
    }
    let code = {
        let petsc = match petsc::Petsc::init(&cli.petsc_args, "porocontact: poroelastic indentation\n") {
            Ok(p) => p,
            Err(e) => {
                eprintln!("porocontact: {e}");
                return ExitCode::from(1);
            }
        };
        // after PETSc's own handlers, which they replace
        if let Err(e) = petsc::signals::install() {
            eprintln!("porocontact: cannot install the signal handlers: {e}");
            return ExitCode::from(1);
        }
        let version = petsc.version();
        let agreement = Rc::new(Agreement::new(&world));
        let out = output_folder(&cli);
        let result = match cli.command.as_str() {
            "plan" => driver::plan(&scene, &world).map(|_| None),
            _ => {
                let options = RunOptions { scene_path: &cli.scene, resume: cli.resume, progress: false };
                driver::run(&scene, &out, &world, &version, &options, agreement).map(Some)
            }
        };
        match result {
            Ok(Some(summary)) => {
                if rank == 0 {
                    println!(
                        "porocontact: {} steps in {:.2} s on {} rank(s); output in {}",
                        summary.steps,
                        summary.wall_seconds,
                        world.size(),
                        out.display()
                    );
                    println!("  open {} in ParaView (File > Open), or read it with meshio", out.join("fields.pvd").display());
                }
                ExitCode::SUCCESS
            }
            Ok(None) => ExitCode::SUCCESS,
            Err(e) => match e.downcast_ref::<Shared>() {
                // every rank knows: rank 0 says it once
                Some(s) => {
                    if rank == 0 {
                        eprintln!("porocontact: {s}");
                    }
                    ExitCode::from(s.code)
                }
                // only this rank knows (the run failed before the ranks
                // could agree): say it, and end the other ranks too
                None => {
                    eprintln!("porocontact: rank {rank}: {e}");
                    if world.size() > 1 {
                        world.abort(1);
                    }
                    ExitCode::from(1)
                }
            },
        }
    };
    code
}

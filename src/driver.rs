//! The time-stepping driver: set up the discretization and PETSc objects,
//! step through the scene's schedule with TS, and write history, fields and
//! run.json.

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::{Duration, Instant};

use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

use crate::assembly::{Discretization, Simulation};
use crate::checkpoint;
use crate::collective::{exit_code, Agreement, Shared};
use crate::output::fields::FieldWriter;
use crate::output::history::History;
use crate::output::vtk::write_atomically;
use crate::petsc::{self, Mat, Scatter, Ts, Vector};
use crate::physics::poroelastic;
use crate::scene::{Scene, Side, SolidBc};
use crate::solver;
use crate::verification::{self, Reference};

pub type Error = Box<dyn std::error::Error>;

/// Counts of unknowns, as `plan` and run.json report them.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Unknowns {
    pub displacement: usize,
    pub pressure: usize,
    pub plate: usize,
    /// Normal contact multipliers (one per surface node in the window).
    pub contact_normal: usize,
    /// Tangential (friction) multipliers: none for a frictionless interface.
    pub contact_tangential: usize,
    pub total: usize,
    pub elements: usize,
    pub nodes: usize,
}

pub fn unknowns(disc: &Discretization) -> Unknowns {
    let plate = disc.dofs.plate.is_some() as usize;
    Unknowns {
        displacement: disc.dofs.n_displacement - plate,
        pressure: disc.dofs.n_pressure,
        plate,
        contact_normal: disc.dofs.n_contact,
        contact_tangential: disc.dofs.n_contact_t,
        total: disc.dofs.n_global(),
        elements: disc.mesh.n_elements(),
        nodes: disc.mesh.n_nodes(),
    }
}

/// Derived quantities written to run.json.
fn derived(scene: &Scene) -> serde_json::Value {
    let m = &scene.material;
    serde_json::json!({
        "diffusivity": m.diffusivity(),
        "mobility": m.mobility(),
        "lame_lambda": m.lame_lambda(),
        "oedometric_modulus": m.lame_lambda() + 2.0 * m.shear_modulus(),
    })
}

/// Sides whose reactions are reported (those with eliminated displacements).
fn reaction_sides(scene: &Scene) -> Vec<Side> {
    Side::ALL
        .into_iter()
        .filter(|&s| matches!(scene.boundary.side(s).solid, SolidBc::Fixed | SolidBc::Roller))
        .collect()
}

/// `porocontact plan`: what a run would do, without solving.
pub fn plan(scene: &Scene, world: &SimpleCommunicator) -> Result<(), Error> {
    let disc = Discretization::new(scene.clone(), world.rank() as usize, world.size() as usize);
    let (applied, _) = solver::configure(scene)?;
    if world.rank() != 0 {
        return Ok(());
    }
    let u = unknowns(&disc);
    println!("scene: {}", if scene.title.is_empty() { "(untitled)" } else { &scene.title });
    println!("material: {}", serde_json::to_string(&scene.material)?);
    println!("  diffusivity D = {:.6e} m^2/s", scene.material.diffusivity());
    println!(
        "mesh: {} x {} = {} elements ({:?}), {} nodes, smallest element {:.4e} m",
        disc.mesh.nx, disc.mesh.ny, u.elements, scene.mesh.elements, u.nodes, scene.mesh.h_min
    );
    println!("fields and unknowns:");
    println!("  displacement  {:>10}", u.displacement);
    if scene.material.has_pressure() {
        println!("  pressure      {:>10}", u.pressure);
    }
    if u.plate > 0 {
        println!("  plate         {:>10}", u.plate);
    }
    if u.contact_normal > 0 {
        println!("  contact (normal multipliers) {:>10}", u.contact_normal);
    }
    if u.contact_tangential > 0 {
        println!("  contact (friction multipliers) {:>8}", u.contact_tangential);
    }
    println!("  total         {:>10}", u.total);
    println!("boundary:");
    for s in Side::ALL {
        let b = scene.boundary.side(s);
        println!(
            "  {:<7} solid {}{}",
            s.name(),
            serde_json::to_string(&b.solid)?,
            b.fluid.map(|f| format!(", fluid {f:?}")).unwrap_or_default()
        );
    }
    let times = scene.step_times();
    println!("time steps: {} scheduled up to t = {:.6e} s", times.len(), scene.end_time());
    for (i, st) in scene.stages.iter().enumerate() {
        println!(
            "  stage {i}: until {:.6e} s, {}{}",
            st.until,
            match st.spacing {
                crate::scene::Spacing::Adaptive => format!(
                    "adaptive (TSAdapt basic, relative tolerance {:.1e}, at most {} steps)",
                    st.tolerance.unwrap_or(1e-3),
                    st.steps
                ),
                sp => format!("{} {sp:?} steps", st.steps),
            },
            st.first_step.map(|f| format!(", first {f:.3e} s")).unwrap_or_default()
        );
    }
    if let (Some(first), Some(last)) = (times.first(), times.last()) {
        let dts: Vec<f64> = std::iter::once(*first).chain(times.windows(2).map(|w| w[1] - w[0])).collect();
        let min = dts.iter().cloned().fold(f64::INFINITY, f64::min);
        let max = dts.iter().cloned().fold(0.0, f64::max);
        println!("  dt from {min:.3e} to {max:.3e} s, last step at {last:.6e} s");
    }
    if let Some(ind) = &scene.indenter {
        println!(
            "indenter: R = {} m, {}, contact window x in [{:.4e}, {:.4e}] m, c_n = {:.4e} Pa",
            ind.radius,
            if ind.friction > 0.0 { format!("Coulomb friction mu = {}", ind.friction) } else { "frictionless".into() },
            ind.window[0],
            ind.window[1],
            ind.complementarity
        );
        println!("  depth u_n(t): {:?}", ind.depth.points);
        println!("  shear u_s(t): {:?} (direction {})", ind.shear.points, if ind.direction < 0.0 { "left" } else { "right" });
    }
    println!(
        "output: fields every {} step(s), probes: {}",
        scene.output.every,
        scene.output.probes.iter().map(|p| p.name.as_str()).collect::<Vec<_>>().join(", ")
    );
    println!("solver options (defaults and scene options not overridden by the user):");
    for (k, v) in &applied {
        println!("  {k} {v}");
    }
    println!("estimated memory: {:.1} MiB", estimate_memory_mib(&disc));
    match MemoryLimit::resolve(None).ok().and_then(|l| l.mib().map(|m| (m, l))) {
        Some((mib, l)) => println!("memory limit: {mib:.0} MiB ({})", l.source()),
        None => println!("memory limit: none known"),
    }
    Ok(())
}

/// Rough memory estimate: the COO pattern, the matrix, and a direct
/// factorization with fill ~ 30x the matrix in 2D (measured order of magnitude).
pub fn estimate_memory_mib(disc: &Discretization) -> f64 {
    memory_mib(disc.mesh.n_elements(), disc.n_loc)
}

/// The same estimate from the scene alone, without building the mesh or
/// the unknowns: `run` checks it before allocating anything.
pub fn estimate_scene_memory_mib(scene: &Scene) -> f64 {
    let n_u = (scene.mesh.elements.displacement_order() + 1).pow(2);
    let n_loc = 2 * n_u + if scene.material.has_pressure() { 4 } else { 0 };
    memory_mib(crate::mesh::cell_count(&scene.mesh), n_loc)
}

fn memory_mib(n_elements: usize, n_loc: usize) -> f64 {
    let nnz = n_elements as f64 * (n_loc * n_loc) as f64;
    let bytes = nnz * (8.0 + 4.0 + 4.0) + nnz * 12.0 + 30.0 * nnz * 0.3 * 12.0;
    bytes / (1024.0 * 1024.0)
}

/// Where the memory limit of a run comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum MemoryLimit {
    /// `--memory-limit MiB` on the command line.
    CommandLine(f64),
    /// The POROCONTACT_MEMORY_LIMIT_MIB environment variable.
    Environment(f64),
    /// MemTotal in /proc/meminfo: the machine's physical memory.
    Physical(f64),
    /// Nothing to compare with (no /proc/meminfo): no check.
    Unknown,
}

impl MemoryLimit {
    /// The command line's value, else the environment's, else MemTotal.
    pub fn resolve(cli: Option<f64>) -> Result<MemoryLimit, String> {
        if let Some(v) = cli {
            return Ok(MemoryLimit::CommandLine(v));
        }
        if let Ok(text) = std::env::var("POROCONTACT_MEMORY_LIMIT_MIB") {
            return match text.trim().parse::<f64>() {
                Ok(v) if v > 0.0 && v.is_finite() => Ok(MemoryLimit::Environment(v)),
                _ => Err(format!("POROCONTACT_MEMORY_LIMIT_MIB = \"{text}\" is not allowed: must be a number of MiB > 0")),
            };
        }
        let total = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
            let line = m.lines().find(|l| l.starts_with("MemTotal:"))?.to_string();
            let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
            Some(kib / 1024.0)
        });
        Ok(total.map_or(MemoryLimit::Unknown, MemoryLimit::Physical))
    }

    pub fn mib(&self) -> Option<f64> {
        match *self {
            MemoryLimit::CommandLine(v) | MemoryLimit::Environment(v) | MemoryLimit::Physical(v) => Some(v),
            MemoryLimit::Unknown => None,
        }
    }

    fn source(&self) -> &'static str {
        match self {
            MemoryLimit::CommandLine(_) => "--memory-limit",
            MemoryLimit::Environment(_) => "POROCONTACT_MEMORY_LIMIT_MIB",
            MemoryLimit::Physical(_) => "the physical memory, MemTotal in /proc/meminfo",
            MemoryLimit::Unknown => "unknown",
        }
    }
}

/// Refuse a scene whose estimated memory exceeds the limit (all ranks of
/// one machine share it, so the estimate is for the whole problem).
pub fn check_memory(scene: &Scene, limit: &MemoryLimit) -> Result<f64, String> {
    let need = estimate_scene_memory_mib(scene);
    match limit.mib() {
        Some(have) if need > have => Err(format!(
            "the scene needs an estimated {need:.0} MiB of memory, more than the limit of {have:.0} MiB ({}): coarsen mesh.h_min, raise mesh.growth, or set a higher limit with --memory-limit MiB",
            limit.source()
        )),
        _ => Ok(need),
    }
}

/// Summary of a finished run.
#[derive(Debug, Clone)]
pub struct RunSummary {
    pub steps: usize,
    pub wall_seconds: f64,
}

/// Detects steady sliding: the mean of F_s over the last `distance` of
/// sliding agrees with the mean over the `distance` before it (means, not
/// extremes, because the discrete contact set makes F_s ripple as nodes
/// enter and leave the contact).
struct SteadyDetector {
    distance: f64,
    tolerance: f64,
    samples: Vec<(f64, f64, f64)>, // (u_s, F_s, F_n)
}

impl SteadyDetector {
    /// Add a sample; returns (mean F_s, mean F_n) once steady.
    fn push(&mut self, u_s: f64, f_s: f64, f_n: f64) -> Option<(f64, f64)> {
        self.samples.push((u_s, f_s, f_n));
        let now = u_s;
        if now < 2.0 * self.distance {
            return None;
        }
        let mean = |lo: f64, hi: f64| -> Option<(f64, f64)> {
            let w: Vec<_> = self.samples.iter().filter(|s| s.0 > lo && s.0 <= hi).collect();
            if w.len() < 3 {
                return None;
            }
            let n = w.len() as f64;
            Some((w.iter().map(|s| s.1).sum::<f64>() / n, w.iter().map(|s| s.2).sum::<f64>() / n))
        };
        let last = mean(now - self.distance, now)?;
        let before = mean(now - 2.0 * self.distance, now - self.distance)?;
        ((last.0 - before.0).abs() <= self.tolerance * last.0.abs()).then_some(last)
    }
}

/// Consecutive halvings of a scheduled step before a run gives up.
const MAX_CUTS: usize = 10;

/// How `run` was asked to run.
pub struct RunOptions<'a> {
    /// The scene file as given on the command line (for the resume hint).
    pub scene_path: &'a Path,
    /// Continue from the checkpoint in the output folder.
    pub resume: bool,
}

/// Test hooks, read from the environment: each stands for a failure that
/// is hard to cause on purpose at a chosen moment (RELIABILITY.md lists
/// them). Steps count from 1, ranks from 0.
#[derive(Debug, Default)]
struct Hooks {
    /// POROCONTACT_STOP_AFTER_STEP=N: rank 0 sends itself SIGTERM during
    /// step N, exactly as a user or a batch system would.
    stop_in_step: Option<usize>,
    /// POROCONTACT_INJECT_NAN=RANK:STEP: a NaN in that rank's residual in
    /// that step.
    nan: Option<(usize, usize)>,
    /// POROCONTACT_INJECT_FAILURE=RANK:STEP: that rank's outputs of that
    /// step fail (an error on one rank only).
    failure: Option<(usize, usize)>,
    /// POROCONTACT_INJECT_ABORT=RANK:STEP: that rank dies in that step
    /// (abort), as it does when an allocation fails.
    abort: Option<(usize, usize)>,
}

impl Hooks {
    fn from_env() -> Result<Hooks, String> {
        let rank_step = |name: &str| -> Result<Option<(usize, usize)>, String> {
            let Ok(v) = std::env::var(name) else { return Ok(None) };
            let parsed = v.split_once(':').and_then(|(r, s)| Some((r.trim().parse().ok()?, s.trim().parse().ok()?)));
            parsed.map(Some).ok_or(format!("{name} = \"{v}\" is not allowed: must be RANK:STEP, e.g. 1:3"))
        };
        let stop_in_step = match std::env::var("POROCONTACT_STOP_AFTER_STEP") {
            Err(_) => None,
            Ok(v) => Some(v.trim().parse().map_err(|_| format!("POROCONTACT_STOP_AFTER_STEP = \"{v}\" is not allowed: must be a step number >= 1"))?),
        };
        Ok(Hooks {
            stop_in_step,
            nan: rank_step("POROCONTACT_INJECT_NAN")?,
            failure: rank_step("POROCONTACT_INJECT_FAILURE")?,
            abort: rank_step("POROCONTACT_INJECT_ABORT")?,
        })
    }
}

/// A local outcome as an error of its own (the original stays with its owner).
fn outcome<T>(r: &Result<T, Error>) -> Result<(), Error> {
    match r {
        Ok(_) => Ok(()),
        Err(e) => Err(Shared::error(exit_code(e), e.to_string())),
    }
}

/// Set this rank's entries of `u` from values in node order.
fn load_node_ordered(u: &mut Vector, node_order: &[i32], values: &[f64]) -> Result<(), Error> {
    let (lo, hi) = u.ownership_range()?;
    let mut owned = u.write()?;
    for (&g, &v) in node_order.iter().zip(values) {
        let g = g as usize;
        if (lo..hi).contains(&g) {
            owned[g - lo] = v;
        }
    }
    Ok(())
}

/// The output folders, made by rank 0.
fn make_folders(out: &Path, contact: bool) -> Result<(), Error> {
    let mut dirs = vec![out.to_path_buf(), out.join("fields"), out.join("checkpoint")];
    if contact {
        dirs.push(out.join("contact"));
    }
    for d in dirs {
        std::fs::create_dir_all(&d).map_err(|e| format!("cannot create the output folder {}: {e}", d.display()))?;
    }
    Ok(())
}

/// `porocontact run`: set up, then step through the stages, writing the
/// history, the fields and a checkpoint after each step; stop early on a
/// signal (after the step's outputs) or on a failure of any rank.
pub fn run(
    scene: &Scene,
    out: &Path,
    world: &SimpleCommunicator,
    petsc_version: &str,
    options: &RunOptions,
    agreement: Rc<Agreement>,
) -> Result<RunSummary, Error> {
    let mut start = Instant::now();
    let rank = world.rank() as usize;
    let size = world.size() as usize;
    // the same environment on every rank: every rank refuses alike
    let hooks = Hooks::from_env().map_err(|e| Shared::error(2, e))?;
    let comm = petsc::comm_world();
    let disc = Discretization::new(scene.clone(), rank, size);
    let counts = unknowns(&disc);
    let node_order = checkpoint::node_order(&disc.dofs);
    let n_owned = disc.dofs.n_owned();
    let (rows, cols) = disc.coo_pattern();
    let mut jac = Mat::new_aij_coo(comm, n_owned, &rows, &cols)?;
    drop((rows, cols));
    jac.set_name("jacobian")?;
    let mut u = Vector::new_mpi(comm, n_owned)?;
    u.set_name("solution")?;
    u.set_all(0.0)?;
    let r = u.duplicate()?;
    let sim = Rc::new(RefCell::new(Simulation::new(disc, &u, agreement.clone())?));
    let mut ts = Ts::new(comm, sim.clone(), &r, &jac)?;
    ts.set_solution(&u)?;
    ts.set_time(0.0)?;
    // an unknown option value fails on every rank; a failure on one rank
    // only is caught by the agreement's time-out
    let configured = (|| -> Result<_, Error> {
        let (applied, program_options) = solver::configure(scene)?;
        ts.set_from_options()?;
        let s = sim.borrow();
        let fields = solver::register_fields(&ts, &s.disc, s.schur_pre.as_ref(), &program_options)?;
        Ok((applied, program_options, fields))
    })();
    agreement.check(outcome(&configured), 0)?;
    let Ok((applied, program_options, _fields)) = configured else { unreachable!("the ranks agreed that none failed") };

    // Resume: every rank reads the checkpoint and takes the values it owns.
    let resumed = if options.resume {
        let ckpt = checkpoint::path(out);
        let read = checkpoint::read(&ckpt).and_then(|(state, values)| {
            let hash = checkpoint::scene_hash(scene);
            if state.scene_hash != hash {
                return Err(format!(
                    "the checkpoint {} was written for a different scene (fingerprint {}, this scene's is {hash}): resume with the scene the run started with (its values are in {})",
                    ckpt.display(),
                    state.scene_hash,
                    out.join("run.json").display()
                ));
            }
            let expected = node_order.len() * if state.previous_time.is_some() || state.last_dt.is_some() { 2 } else { 1 };
            if values.len() != expected {
                return Err(format!("the checkpoint {} holds {} values, this scene needs {expected}", ckpt.display(), values.len()));
            }
            Ok((state, values))
        });
        agreement.check(read.as_ref().map(|_| ()).map_err(|e| Shared::error(2, e.clone())), 0)?;
        let Ok((state, mut values)) = read else { unreachable!("the ranks agreed that none failed") };
        let previous = values.split_off(node_order.len());
        load_node_ordered(&mut u, &node_order, &values)?;
        ts.set_time(state.time)?;
        // TS is set up as in the original run, whose first step set it up:
        // Theta keeps the solution history TSAdapt needs only when the
        // adaptor at set-up is not "none"
        ts.set_adapt_type(if scene.stage_times(0).is_some() { "none" } else { "basic" })?;
        ts.set_up()?;
        start = Instant::now().checked_sub(Duration::from_secs_f64(state.wall_seconds)).unwrap_or(start);
        Some((state, values, previous))
    } else {
        None
    };
    let resumed_values = resumed.as_ref().map(|r| (r.1.clone(), r.2.clone()));
    let resumed = resumed.map(|r| r.0);

    // Outputs (only now: a bad scene never gets this far).
    let indenter = scene.indenter.clone();
    agreement.check(if rank == 0 { make_folders(out, indenter.is_some()) } else { Ok(()) }, 0)?;
    let mut writer = FieldWriter::new(out, &sim.borrow())?;
    let sides = reaction_sides(scene);
    let plate = scene.boundary.plate().map(|(s, f)| (s, f.clone()));
    let mut columns: Vec<String> =
        ["step", "time", "dt", "newton_iterations", "linear_iterations", "wall_seconds"].iter().map(|s| s.to_string()).collect();
    // the row is filled in this order: base, contact, reactions, plate, probes
    if indenter.is_some() {
        for c in ["u_n", "u_s", "F_n", "F_s", "n_contact", "a_left", "a_right"] {
            columns.push(c.into());
        }
        if indenter.as_ref().is_some_and(|i| i.friction > 0.0) {
            columns.push("n_stick".into());
        }
    }
    for s in &sides {
        columns.push(format!("reaction_x_{}", s.name()));
        columns.push(format!("reaction_y_{}", s.name()));
    }
    // the pore-pressure range: a bounded, oscillation-free field is a check
    // of every hard case (a spurious undershoot shows first here)
    if scene.material.has_pressure() {
        columns.push("p_min".into());
        columns.push("p_max".into());
    }
    if plate.is_some() {
        columns.push("plate_displacement".into());
        columns.push("plate_force".into());
    }
    for p in &scene.output.probes {
        for f in ["ux", "uy", "p"] {
            columns.push(format!("{f}_{}", p.name));
        }
    }
    let reference = Reference::from_scene(scene);
    if reference.is_some() {
        for c in ["l2_error_u", "l2_error_p", "l2_norm_u", "l2_norm_p"] {
            columns.push(c.into());
        }
        if verification::decays(scene, 1.0, 1).1.is_some() {
            columns.push("l2_error_u_be".into());
            columns.push("l2_error_p_be".into());
        }
    }
    let history_path = out.join("history.csv");
    let history = match (&resumed, rank) {
        (Some(state), 0) => History::resume(history_path, columns, state.step).map_err(|e| Shared::error(2, e)),
        _ => Ok(History::new(history_path, columns)),
    };
    agreement.check(outcome(&history), 0)?;
    let Ok(mut history) = history else { unreachable!("the ranks agreed that none failed") };
    let run_json = RunJson {
        path: out.join("run.json"),
        scene,
        counts: &counts,
        petsc_version,
        ranks: size,
        options: &applied,
    };
    // rank 0 gathers the whole solution, in node order, for the checkpoint
    let mut ckpt_gather = Scatter::new(&u, if rank == 0 { &node_order } else { &[] })?;
    let ckpt_path = checkpoint::path(out);

    let every = scene.output.every;
    let mut t_prev = resumed.as_ref().map_or(0.0, |s| s.time);
    let mut step = resumed.as_ref().map_or(0, |s| s.step);
    let (mut newton_prev, mut linear_prev) = (0, 0);
    let user_adapt = program_options.ts_adapt_type;
    let mut u_prev = u.duplicate()?;
    // The predictor of contact steps: Newton starts from the last step's
    // trend, u_n + (dt/dt_(n-1)) (u_n - u_(n-1)), instead of u_n. With the
    // contact set moving steadily (sliding, relaxation) this halves the
    // Newton iterations and so the factorizations (BENCHMARKS.md). It is
    // skipped where the trend says nothing: in adaptive stages (TSAdapt
    // picks dt inside TS), after a kink of the loading programs, when the
    // step grows more than twice, and on a retry after a failed step.
    let kinks: Vec<f64> = scene.indenter.as_ref().map(|ind| ind.depth.breakpoints().chain(ind.shear.breakpoints()).collect()).unwrap_or_default();
    let mut last_dt: Option<f64> = None;
    // `-porocontact_predictor 0` turns it off (for comparison, BENCHMARKS.md)
    let predictor_on = program_options.predictor;
    let mut steady = scene.indenter.as_ref().and_then(|ind| {
        ind.steady_distance.map(|d| SteadyDetector { distance: d, tolerance: ind.steady_tolerance, samples: Vec::new() })
    });
    let mut steady_state: Option<serde_json::Value> = None;
    if let Some(state) = &resumed {
        if let Some(det) = steady.as_mut() {
            det.samples = state.steady_samples.clone();
        }
        steady_state = state.steady_state.clone();
        writer.resume(state.outputs.clone());
    }
    let mut stop = false;
    let mut stopped_by = 0;
    let n_stages = scene.stages.len();
    let first_stage = resumed.as_ref().map_or(0, |s| s.stage);

    let outcome = (|| -> Result<(), Error> {
        // The first outputs: the header-only history, run.json, and (on a
        // fresh run) the fields of the initial state.
        let first = if rank == 0 {
            let status = match &resumed {
                Some(s) => format!("running (resumed at step {})", s.step),
                None => "running".into(),
            };
            history.flush().map_err(Error::from).and_then(|_| run_json.write(&status, step, start.elapsed().as_secs_f64()))
        } else {
            Ok(())
        };
        agreement.check(first, 0)?;
        if resumed.is_none() {
            let pieces = writer.write_pieces(0, 0.0, &mut sim.borrow_mut(), &u);
            agreement.check(pieces, 0)?;
            agreement.check(writer.write_index(out).map_err(Error::from), 0)?;
        }

        'stages: for i in first_stage..n_stages {
            let stage = &scene.stages[i];
            // where a resumed run picks the stage up
            let resuming = resumed.as_ref().filter(|_| i == first_stage);
            let planned = scene.stage_times(i);
            ts.set_max_time(stage.until)?;
            match &planned {
                Some(_) => {
                    ts.set_adapt_type("none")?;
                    ts.set_max_snes_failures(1)?;
                }
                None => {
                    if !user_adapt {
                        ts.set_adapt_type("basic")?;
                    }
                    // unknowns are displacements (m) and p/G: the absolute part of
                    // the error weight is the tolerance times 1 µm
                    let tol = stage.tolerance.unwrap_or(1e-3);
                    ts.set_relative_tolerance(tol, tol * 1e-6)?;
                    // a failed solve makes TSAdapt retry with a smaller step
                    ts.set_max_snes_failures(MAX_CUTS as i32)?;
                    match (resuming, &resumed_values) {
                        (Some(s), Some((last, previous))) if s.previous_time.is_some() => {
                            // TSAdapt's next step depends on the last two
                            // solutions, which only TS holds: take the last
                            // step again from the one before it (the same
                            // solve), then put the stored solution back
                            let t0 = s.previous_time.expect("checked");
                            load_node_ordered(&mut u, &node_order, previous)?;
                            ts.set_time(t0)?;
                            ts.set_time_step(s.time - t0)?;
                            sim.borrow_mut().set_step_start(&u)?;
                            let report = ts.step()?;
                            if !report.converged {
                                return Err(format!("resuming: the repeat of step {} failed: {}, {}", s.step, report.ts_reason, report.snes_reason).into());
                            }
                            load_node_ordered(&mut u, &node_order, last)?;
                            ts.set_time(s.time)?;
                            ts.set_time_step(s.time_step)?;
                            (newton_prev, linear_prev) = ts.iteration_counts()?;
                        }
                        (Some(s), _) => ts.set_time_step(s.time_step)?,
                        _ => ts.set_time_step(stage.first_step.unwrap_or(stage.until - t_prev))?,
                    }
                }
            }
            // Scheduled steps are targets on a stack: a step whose Newton solve
            // fails is retried as two halves (up to MAX_CUTS times in a row),
            // with the reason logged; adaptive stages leave that to TSAdapt.
            if let (Some(s), Some((_, previous))) = (resuming, &resumed_values) {
                if s.last_dt.is_some() {
                    load_node_ordered(&mut u_prev, &node_order, previous)?;
                    last_dt = s.last_dt;
                }
            }
            let mut targets: Vec<f64> = match resuming {
                Some(s) => s.targets.clone(),
                None => planned.iter().flatten().rev().copied().collect(),
            };
            let mut cuts = 0;
            let mut k = resuming.map_or(0, |s| s.stage_steps);
            loop {
                let reached = t_prev >= stage.until * (1.0 - 1e-12);
                match &planned {
                    Some(_) => match targets.last() {
                        None => break,
                        Some(&target) => ts.set_time_step(target - t_prev)?,
                    },
                    None if reached => break,
                    None if k == stage.steps => {
                        return Err(format!(
                            "adaptive stage {i} stopped at t = {t_prev:.6e} s after its {} steps, before reaching {:.6e} s: raise time.stage[{i}].steps or the tolerance",
                            stage.steps, stage.until
                        )
                        .into());
                    }
                    None => {}
                }
                if hooks.stop_in_step == Some(step + 1) && rank == 0 && cuts == 0 {
                    petsc::signals::raise(petsc::signals::SIGTERM);
                }
                if hooks.abort == Some((rank, step + 1)) {
                    eprintln!("porocontact: rank {rank}: POROCONTACT_INJECT_ABORT: this rank dies in step {} (test hook)", step + 1);
                    std::process::abort();
                }
                sim.borrow_mut().inject_nan = hooks.nan == Some((rank, step + 1));
                let guess = match (&planned, &indenter, last_dt, targets.last()) {
                    (Some(_), Some(_), Some(h), Some(&target)) if cuts == 0 && predictor_on => {
                        let ratio = (target - t_prev) / h;
                        let kink = kinks.iter().any(|&k| (k - t_prev).abs() <= 1e-9 * k.abs().max(1e-3));
                        (ratio <= 2.0 && !kink).then_some(ratio)
                    }
                    _ => None,
                };
                {
                    let mut s = sim.borrow_mut();
                    if guess.is_some() && s.guess_increment.is_none() {
                        s.guess_increment = Some(u.duplicate()?);
                    }
                    if let Some(d) = s.guess_increment.as_mut() {
                        match guess {
                            Some(ratio) => {
                                d.copy_from(&u)?;
                                d.axpy(-1.0, &u_prev)?;
                                d.scale(ratio)?;
                            }
                            None => d.set_all(0.0)?,
                        }
                    }
                }
                u_prev.copy_from(&u)?;
                sim.borrow_mut().set_step_start(&u)?;
                let report = ts.step()?;
                sim.borrow_mut().inject_nan = false;
                let t = match &planned {
                    Some(_) => *targets.last().unwrap(),
                    None => ts.time()?,
                };
                let dt = t - t_prev;
                if !report.converged {
                    let why = format!(
                        "step {} (t = {t:.6e} s, dt = {dt:.3e} s) failed: {}, {}, {}{}",
                        step + 1,
                        report.ts_reason,
                        report.snes_reason,
                        report.ksp_reason,
                        report.callback_error.as_ref().map(|e| format!(": {e}")).unwrap_or_default()
                    );
                    if planned.is_some() && report.callback_error.is_none() && cuts < MAX_CUTS {
                        // back to the last accepted state, and try half the step
                        u.copy_from(&u_prev)?;
                        ts.set_time(t_prev)?;
                        ts.clear_failure()?;
                        cuts += 1;
                        targets.push(t_prev + 0.5 * dt);
                        if rank == 0 {
                            eprintln!("porocontact: {why}; retrying with dt = {:.3e} s (cut {cuts} of at most {MAX_CUTS})", 0.5 * dt);
                        }
                        continue;
                    }
                    return Err(why.into());
                }
                cuts = 0;
                targets.pop();
                step += 1;
                last_dt = planned.is_some().then_some(dt);
                // a NaN that got past the residual check (from the linear
                // solver, say) ends the run here, not in the outputs
                let norm = u.norm2()?;
                if !norm.is_finite() {
                    return Err(format!("step {step} (t = {t:.6e} s) gave a non-finite solution (2-norm {norm})").into());
                }
                let (newton, linear) = ts.iteration_counts()?;
                let mut row = vec![
                    step as f64,
                    t,
                    dt,
                    (newton - newton_prev) as f64,
                    (linear - linear_prev) as f64,
                    start.elapsed().as_secs_f64(),
                ];
                (newton_prev, linear_prev) = (newton, linear);
                // This rank's own writes of the step: the first failure
                // skips the rest (so that the checkpoint never gets ahead of
                // the history), and the ranks agree on it at the end.
                let mut io: Result<(), Error> = Ok(());
                if hooks.failure == Some((rank, step)) {
                    io = Err(format!("POROCONTACT_INJECT_FAILURE: the outputs of step {step} fail on this rank (test hook)").into());
                }
                // TS updates `u` (the vector given to TSSetSolution) in place
                let write_fields = (i + 1 == n_stages
                    && match &planned {
                        Some(_) => targets.is_empty(),
                        None => t >= stage.until * (1.0 - 1e-12),
                    })
                    || (every > 0 && step % every == 0);
                let mut profile = None;
                if let Some(ind) = &indenter {
                    let base = row.len();
                    profile = Some(contact_summary(&mut sim.borrow_mut(), &u, t, dt, ind, world, &mut row)?);
                    // row[base..]: u_n, u_s, F_n, F_s, ...
                    if let (Some(det), None) = (steady.as_mut(), &steady_state) {
                        if let Some((fs, fn_)) = det.push(row[base + 1], row[base + 3], row[base + 2]) {
                            steady_state = Some(serde_json::json!({
                                "F_s": fs, "F_n": fn_, "u_s": row[base + 1], "time": t, "step": step,
                                "window": det.distance, "tolerance": det.tolerance,
                            }));
                            if rank == 0 {
                                eprintln!("porocontact: steady sliding at u_s = {:.4e} m (t = {t:.4e} s): F_s = {fs:.6e} N/m, F_n = {fn_:.6e} N/m", row[base + 1]);
                            }
                            stop = ind.stop_at_steady;
                        }
                    }
                }
                post_step(&mut sim.borrow_mut(), &u, t, &sides, plate.as_ref(), world, &mut row)?;
                if let Some(r) = &reference {
                    let values = sim.borrow_mut().gather(&u)?;
                    let (exact, be) = verification::decays(scene, t, step);
                    let mut local = verification::squared_errors(&sim.borrow().disc, &values, r, exact).to_vec();
                    if let Some(be) = be {
                        local.extend_from_slice(&verification::squared_errors(&sim.borrow().disc, &values, r, be)[..2]);
                    }
                    let mut total = vec![0.0f64; local.len()];
                    world.all_reduce_into(&local[..], &mut total[..], SystemOperation::sum());
                    row.extend(total.iter().map(|v: &f64| v.sqrt()));
                }
                k += 1;
                t_prev = t;
                let output = write_fields || stop;
                if rank == 0 && io.is_ok() {
                    if let (Some(text), true) = (&profile, output) {
                        io = write_atomically(&out.join(format!("contact/step_{step:05}.csv")), text.as_bytes())
                            .map_err(|e| format!("cannot write the contact profile: {e}").into());
                    }
                }
                if rank == 0 && io.is_ok() {
                    io = history.push(&row).map_err(|e| format!("cannot write the history: {e}").into());
                }
                if output {
                    io = io.and(writer.write_pieces(step, t, &mut sim.borrow_mut(), &u));
                }
                // Every rank's outputs of the step are on disk, or a rank says
                // why not, before rank 0 indexes them (the pieces) and before
                // the checkpoint says the step is done.
                agreement.check(io, 0)?;
                io = Ok(());
                if output {
                    io = writer.write_index(out).map_err(Error::from);
                }
                // an adaptive stage also keeps the solution before (see the
                // resume), and so does a contact scene's scheduled stage (the
                // predictor)
                let predictor_state = planned.is_some() && indenter.is_some();
                let mut values = ckpt_gather.gather(&u)?.to_vec();
                if planned.is_none() || predictor_state {
                    values.extend_from_slice(&ckpt_gather.gather(&u_prev)?);
                }
                if rank == 0 && io.is_ok() {
                    let state = checkpoint::State {
                        scene_hash: checkpoint::scene_hash(scene),
                        ranks: size,
                        step,
                        time: t,
                        stage: i,
                        stage_steps: k,
                        targets: targets.clone(),
                        time_step: ts.time_step()?,
                        steady_samples: steady.as_ref().map(|d| d.samples.clone()).unwrap_or_default(),
                        steady_state: steady_state.clone(),
                        outputs: writer.entries().to_vec(),
                        wall_seconds: start.elapsed().as_secs_f64(),
                        previous_time: planned.is_none().then_some(t - dt),
                        last_dt: last_dt.filter(|_| predictor_state),
                        n_values: values.len(),
                    };
                    io = checkpoint::write(&ckpt_path, &state, &values).map_err(|e| format!("cannot write the checkpoint: {e}").into());
                }
                drop(values);
                let signal = agreement.check(io, petsc::signals::pending())?;
                if signal != 0 {
                    stopped_by = signal;
                    break 'stages;
                }
                if stop {
                    break 'stages;
                }
            }
        }
        Ok(())
    })();
    // a failure that was not agreed on yet (a PETSc call that failed on one
    // rank) is agreed on now, while every PETSc object is still alive: the
    // solver's destructors are collective
    let outcome = match outcome {
        Err(e) if !e.is::<Shared>() => agreement.check(Err(e), 0).map(|_| ()),
        o => o,
    };

    let wall = start.elapsed().as_secs_f64();
    if let Err(e) = outcome {
        if rank == 0 {
            // best effort: the folder may be what failed
            let _ = run_json.write(&format!("failed: {e}"), step, wall);
        }
        return Err(e);
    }
    if stopped_by != 0 {
        let message = format!(
            "stopped by {} after step {step} (t = {t_prev:.6e} s), with that step's outputs and checkpoint written: continue with `porocontact run {} --resume {}`",
            petsc::signals::name(stopped_by),
            options.scene_path.display(),
            out.display()
        );
        if rank == 0 {
            let _ = run_json.write(&format!("interrupted: {message}"), step, wall);
        }
        return Err(Shared::error((128 + stopped_by).min(255) as u8, message));
    }
    let status = if stop { "completed (steady state reached)" } else { "completed" };
    agreement.check(if rank == 0 { run_json.write_with(status, step, wall, steady_state.as_ref()) } else { Ok(()) }, 0)?;
    Ok(RunSummary {
        steps: step,
        wall_seconds: wall,
    })
}

/// Reactions, plate state and probe values at the converged state, appended to `row`.
fn post_step(
    sim: &mut Simulation,
    u: &Vector,
    t: f64,
    sides: &[Side],
    plate: Option<&(Side, crate::scene::Program)>,
    world: &SimpleCommunicator,
    row: &mut Vec<f64>,
) -> Result<(), Error> {
    let reac = sim.reactions(u)?;
    let flat: Vec<f64> = reac.iter().flatten().copied().collect();
    let mut total = vec![0.0; flat.len()];
    world.all_reduce_into(&flat[..], &mut total[..], SystemOperation::sum());
    for &s in sides {
        row.push(total[2 * s as usize]);
        row.push(total[2 * s as usize + 1]);
    }
    let values = sim.gather(u)?;
    let disc = &sim.disc;
    let (e0, e1) = disc.dofs.elements;
    let mut lv = vec![0.0; disc.n_loc];
    if disc.with_pressure {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for k in 0..e1 - e0 {
            disc.physical_values(k, &values, &mut lv);
            for &p in &lv[2 * disc.re.n_u..] {
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        let (mut glo, mut ghi) = (0.0, 0.0);
        world.all_reduce_into(&lo, &mut glo, SystemOperation::min());
        world.all_reduce_into(&hi, &mut ghi, SystemOperation::max());
        row.push(glo);
        row.push(ghi);
    }
    let mut local = Vec::new();
    if plate.is_some() {
        let (index, _) = disc.dofs.plate.expect("plate scene has a plate unknown");
        let v = match disc.gathered.binary_search(&index) {
            Ok(i) if disc.dofs.owns(index) => values[i],
            _ => 0.0,
        };
        local.push(v);
    }
    // probes: evaluated by the rank that owns the element containing the point
    for p in &disc.scene.output.probes {
        let mut vals = [0.0; 3];
        if let Some(e) = disc.mesh.locate(p.x, p.y) {
            if e >= e0 && e < e1 {
                disc.physical_values(e - e0, &values, &mut lv);
                let (lo, h) = disc.mesh.element_box(e);
                let xi = 2.0 * (p.x - lo[0]) / h[0] - 1.0;
                let eta = 2.0 * (p.y - lo[1]) / h[1] - 1.0;
                let nu = disc.re.n_u;
                let (mut sv, mut dx, mut dy) = (vec![0.0; nu], vec![0.0; nu], vec![0.0; nu]);
                crate::fe::shape_2d(disc.re.u_order, xi, eta, &mut sv, &mut dx, &mut dy);
                for k in 0..nu {
                    vals[0] += sv[k] * lv[2 * k];
                    vals[1] += sv[k] * lv[2 * k + 1];
                }
                if disc.with_pressure {
                    vals[2] = poroelastic::pressure_at(xi, eta, &lv[2 * nu..]);
                }
            }
        }
        local.extend_from_slice(&vals);
    }
    if !local.is_empty() {
        let mut sum = vec![0.0; local.len()];
        world.all_reduce_into(&local[..], &mut sum[..], SystemOperation::sum());
        let mut values = sum.into_iter();
        if let Some((_, force)) = plate {
            row.extend(values.next());
            row.push(force.value(t));
        }
        row.extend(values);
    }
    Ok(())
}

/// Forces on the indenter and contact widths (history columns u_n, u_s,
/// F_n, F_s, n_contact, a_left, a_right), and the contact profile as CSV
/// text (complete on rank 0).
#[allow(clippy::too_many_arguments)]
fn contact_summary(
    sim: &mut Simulation,
    u: &Vector,
    t: f64,
    dt: f64,
    ind: &crate::scene::IndenterSpec,
    world: &SimpleCommunicator,
    row: &mut Vec<f64>,
) -> Result<String, Error> {
    let values = sim.gather(u)?;
    let disc = &sim.disc;
    let states = disc.contact_states(t, dt, &values, sim.step_start());
    let circle = disc.circle(t).expect("indenter scene");
    let c = circle.centre;
    // sums: force on the substrate, active count; extremes of active x
    let mut sums = [0.0; 4];
    let (mut xmin, mut xmax) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &states {
        sums[0] += s.force[0];
        sums[1] += s.force[1];
        if s.stick {
            sums[3] += 1.0;
        }
        if s.active {
            sums[2] += 1.0;
            xmin = xmin.min(s.x[0]);
            xmax = xmax.max(s.x[0]);
        }
    }
    let mut total = [0.0; 4];
    world.all_reduce_into(&sums[..], &mut total[..], SystemOperation::sum());
    let (mut gmin, mut gmax) = (0.0, 0.0);
    world.all_reduce_into(&xmin, &mut gmin, SystemOperation::min());
    world.all_reduce_into(&xmax, &mut gmax, SystemOperation::max());
    let load = crate::physics::contact::indenter_loads(
        crate::physics::contact::indenter_force([[total[0], total[1]]]),
        [ind.direction, 0.0],
    );
    let (a_left, a_right) = if total[2] > 0.0 { (c[0] - gmin, gmax - c[0]) } else { (0.0, 0.0) };
    row.extend_from_slice(&[ind.depth.value(t), ind.shear.value(t), load.normal, load.shear, total[2], a_left, a_right]);
    if ind.friction > 0.0 {
        row.push(total[3]);
    }

    // profile: every contact node, gathered by its ordinal along the surface
    let all: Vec<usize> = disc.dofs.contact_dof.iter().enumerate().filter(|(_, &g)| g >= 0).map(|(n, _)| n).collect();
    const COLS: usize = 8;
    let mut table = vec![0.0; all.len() * COLS];
    for (cn, s) in disc.contact.iter().zip(&states) {
        let k = all.binary_search(&cn.node).expect("contact node");
        table[k * COLS..(k + 1) * COLS].copy_from_slice(&[s.x[0], s.x[1], s.lambda, s.lambda / s.weight, s.gap, s.active as i32 as f64, s.lambda_t / s.weight, s.stick as i32 as f64]);
    }
    let mut full = vec![0.0; table.len()];
    world.all_reduce_into(&table[..], &mut full[..], SystemOperation::sum());
    let mut text = String::from("x,y,theta,lambda_n,contact_pressure,gap,active,shear_traction,stick\n");
    for r in full.chunks(COLS) {
        let theta = circle.arc_angle([r[0], r[1]]);
        text.push_str(&format!(
            "{:.12e},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e},{},{:.12e},{}\n",
            r[0], r[1], theta, r[2], r[3], r[4], r[5] as i32, r[6], r[7] as i32
        ));
    }
    Ok(text)
}

/// Peak resident memory of this process (rank 0's, in run.json), MiB, from
/// the kernel's high-water mark; None where /proc is not available.
fn peak_memory_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let kib: f64 = status.lines().find_map(|l| l.strip_prefix("VmHWM:"))?.trim().trim_end_matches("kB").trim().parse().ok()?;
    Some(kib / 1024.0)
}

struct RunJson<'a> {
    path: PathBuf,
    scene: &'a Scene,
    counts: &'a Unknowns,
    petsc_version: &'a str,
    ranks: usize,
    options: &'a [(String, String)],
}

impl RunJson<'_> {
    fn write(&self, status: &str, steps: usize, wall: f64) -> Result<(), Error> {
        self.write_with(status, steps, wall, None)
    }

    fn write_with(&self, status: &str, steps: usize, wall: f64, steady: Option<&serde_json::Value>) -> Result<(), Error> {
        let options: serde_json::Map<String, serde_json::Value> = self
            .options
            .iter()
            .map(|(k, v)| (k.clone(), serde_json::Value::String(v.clone())))
            .collect();
        let json = serde_json::json!({
            "status": status,
            "scene": self.scene,
            "derived": derived(self.scene),
            "unknowns": self.counts,
            "petsc_version": self.petsc_version,
            "ranks": self.ranks,
            "solver_options_applied": options,
            "steps_completed": steps,
            "wall_seconds": wall,
            "peak_memory_mib": peak_memory_mib(),
            "steady_state": steady,
        });
        write_atomically(&self.path, serde_json::to_string_pretty(&json)?.as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", self.path.display()))?;
        Ok(())
    }
}

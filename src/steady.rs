//! Steady sliding solved in the indenter's frame: one nonlinear solve
//! instead of a long transient.
//!
//! In steady sliding the fields do not change in a frame that moves with
//! the indenter, ξ = x - x_c(t). The material rate of a field f is then
//! -ẋ_c ∂f/∂ξ, and the problem on the same mesh (now fixed to the
//! indenter) reads
//!
//! ```text
//! equilibrium:   ∇·(σ'(u) - p I) = 0                      (unchanged)
//! mass balance:  -ẋ_c ∂_ξ(∇·u) - ∇·((k/η) ∇p) = 0
//! contact:       the exact gap and normal of the fixed circle, the min-NCP;
//!                with friction every contact point slips one way, so
//!                λ_t = μ λ_n against the substrate's slip
//! ```
//!
//! (`poroelastic::convective_matrix`, `contact::steady_slip_ncp`). The
//! discrete system is the transient one with the rate matrix replaced by the
//! transport matrix (`assembly::Frame::Comoving`), solved by PETSc's SNES
//! with the same options and defaults as the TS's Newton solver.
//!
//! The first solve starts from the undeformed state; if semismooth Newton
//! does not converge from there, the depth is reached in steps (each solve
//! starting from the last), and the message says so.

use std::cell::RefCell;
use std::path::Path;
use std::rc::Rc;
use std::time::Instant;

use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

use crate::assembly::{Discretization, Frame, Simulation};
use crate::checkpoint;
use crate::collective::{Agreement, Shared};
use crate::driver::{self, Error, RunJson, RunSummary};
use crate::output::fields::FieldWriter;
use crate::output::history::History;
use crate::output::vtk::write_atomically;
use crate::petsc::{self, Mat, NonlinearSolver, Scatter, SolveReport, Vector};
use crate::scene::{FluidBc, Scene};
use crate::solver;

/// Depth fractions of the fallback continuation.
const DEPTH_RAMP: [f64; 4] = [0.25, 0.5, 0.75, 1.0];

/// The comoving frame of a steady scene: the indenter's signed velocity, the
/// final depth of its program, and the reference time of the mass-balance
/// rows, the time to cross the smallest element (as a transient step of
/// one element's sliding would be).
pub fn frame(scene: &Scene) -> Option<Frame> {
    let (ind, st) = (scene.indenter.as_ref()?, scene.steady.as_ref()?);
    let (time, depth) = *ind.depth.points.last()?;
    Some(Frame::Comoving { vx: ind.direction * st.velocity, tau: scene.mesh.h_min / st.velocity, depth, time, supg: st.supg })
}

/// The scene as the comoving frame solves it: the side where the material
/// enters carries the transport's inflow condition, the material arrives
/// undisturbed (ε_v = 0, imposed weakly by the integrated transport term),
/// in place of a drained condition.
///
/// Why: the transport term -vx ∂_ξ ε_v is first order along ξ and needs an
/// inflow value; a drained side (p = 0) removes the pressure test
/// functions there, so nothing would fix the part of ε_v that is constant
/// along a streamline (measured: the undrained limit 3 % too compliant on a
/// 0.6 m domain, 0.7 % on the paper's; with the inflow condition 0.1 %).
/// Far upstream (tens of contact widths) p = 0 and ε_v = 0 both hold; the
/// transient solver gets ε_v = 0 from its initial state instead.
pub fn comoving_scene(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    let moving_left = s.indenter.as_ref().is_some_and(|i| i.direction < 0.0);
    let inflow = if moving_left { &mut s.boundary.left } else { &mut s.boundary.right };
    if inflow.fluid == Some(FluidBc::Drained) {
        inflow.fluid = Some(FluidBc::Impermeable);
    }
    s
}

/// What a steady solve found, besides the history row.
struct Solved {
    report: SolveReport,
    /// Depth steps taken (1: straight to the depth).
    depth_steps: usize,
    wall_seconds: f64,
}

/// Solve F(U) = 0 from `u` (updated in place): straight to the depth, or,
/// when that fails, through `DEPTH_RAMP`.
fn solve(snes: &mut NonlinearSolver, sim: &Rc<RefCell<Simulation>>, u: &mut Vector, world: &SimpleCommunicator) -> Result<(SolveReport, usize), Error> {
    let Some(Frame::Comoving { depth, .. }) = frame(&sim.borrow().disc.scene) else { unreachable!("a steady scene") };
    let set_depth = |d: f64| {
        if let Frame::Comoving { depth, .. } = &mut sim.borrow_mut().disc.frame {
            *depth = d;
        }
    };
    let mut start = u.duplicate()?;
    start.copy_from(u)?;
    let report = snes.solve(u)?;
    if report.converged {
        return Ok((report, 1));
    }
    if world.rank() == 0 {
        eprintln!(
            "porocontact: the steady solve straight to u_n = {depth:.4e} m failed ({}, {}); reaching the depth in {} steps",
            report.snes_reason,
            report.ksp_reason,
            DEPTH_RAMP.len()
        );
    }
    u.copy_from(&start)?;
    let mut last = report;
    for f in DEPTH_RAMP {
        set_depth(f * depth);
        last = snes.solve(u)?;
        if !last.converged {
            return Err(format!(
                "the steady solve failed at u_n = {:.4e} m ({} of the depth): {}, {}{}",
                f * depth,
                f,
                last.snes_reason,
                last.ksp_reason,
                last.callback_error.as_ref().map(|e| format!(": {e}")).unwrap_or_default()
            )
            .into());
        }
    }
    Ok((last, DEPTH_RAMP.len()))
}

/// `porocontact run` of a steady scene: set up as the transient run does,
/// solve once, and write the same files (one history row, one field step,
/// one contact profile, run.json, and the solution as a checkpoint).
pub fn run(
    scene: &Scene,
    out: &Path,
    world: &SimpleCommunicator,
    petsc_version: &str,
    agreement: Rc<Agreement>,
) -> Result<RunSummary, Error> {
    let start = Instant::now();
    let (rank, size) = (world.rank() as usize, world.size() as usize);
    let comm = petsc::comm_world();
    let mut disc = Discretization::new(comoving_scene(scene), rank, size);
    disc.frame = frame(scene).expect("a steady scene has an indenter and [steady]");
    let counts = driver::unknowns(&disc);
    let n_owned = disc.dofs.n_owned();
    let (rows, cols) = disc.coo_pattern();
    let jac = Mat::new_aij_coo(comm, n_owned, &rows, &cols)?;
    drop((rows, cols));
    let mut u = Vector::new_mpi(comm, n_owned)?;
    u.set_name("solution")?;
    u.set_all(0.0)?;
    let r = u.duplicate()?;
    let sim = Rc::new(RefCell::new(Simulation::new(disc, &u, agreement.clone())?));
    let mut snes = NonlinearSolver::new(comm, sim.clone(), &r, &jac)?;
    let configured = (|| -> Result<_, Error> {
        let applied = solver::configure(scene)?;
        snes.set_from_options()?;
        let s = sim.borrow();
        let fields = solver::register_fields(&snes.view(), &s.disc, s.schur_pre.as_ref())?;
        Ok((applied, fields))
    })();
    agreement.check(configured.as_ref().map(|_| ()).map_err(|e| Shared::error(1, e.to_string())), 0)?;
    let Ok((applied, _fields)) = configured else { unreachable!("the ranks agreed that none failed") };
    agreement.check(if rank == 0 { driver::make_folders(out, true) } else { Ok(()) }, 0)?;
    let run_json = RunJson { path: out.join("run.json"), scene, counts: &counts, petsc_version, ranks: size, options: &applied };

    let solved = solve(&mut snes, &sim, &mut u, world);
    let solved = match solved {
        Ok((report, depth_steps)) => Solved { report, depth_steps, wall_seconds: start.elapsed().as_secs_f64() },
        Err(e) => {
            let e = agreement.check(Err(e), 0).err().expect("a failure");
            if rank == 0 {
                let _ = run_json.write(&format!("failed: {e}"), 0, start.elapsed().as_secs_f64());
            }
            return Err(e);
        }
    };
    let summary = write_outputs(scene, out, world, &sim, &u, &solved, &run_json, agreement.as_ref())?;
    Ok(summary)
}

/// The outputs of a solved steady state.
#[allow(clippy::too_many_arguments)]
fn write_outputs(
    scene: &Scene,
    out: &Path,
    world: &SimpleCommunicator,
    sim: &Rc<RefCell<Simulation>>,
    u: &Vector,
    solved: &Solved,
    run_json: &RunJson,
    agreement: &Agreement,
) -> Result<RunSummary, Error> {
    let rank = world.rank() as usize;
    let ind = scene.indenter.as_ref().expect("a steady scene has an indenter");
    let Some(Frame::Comoving { vx, time, .. }) = frame(scene) else { unreachable!("a steady scene") };
    let sides = driver::reaction_sides(scene);
    let plate = scene.boundary.plate().map(|(s, f)| (s, f.clone()));
    let columns = driver::history_columns(scene, &sides, plate.is_some(), false);
    let mut row = vec![1.0, time, 0.0, solved.report.iterations as f64, solved.report.linear_iterations as f64, solved.wall_seconds];
    let base = row.len();
    let profile = driver::contact_summary(&mut sim.borrow_mut(), u, time, 0.0, ind, world, &mut row)?;
    driver::post_step(&mut sim.borrow_mut(), u, time, &sides, plate.as_ref(), world, &mut row)?;
    let (f_n, f_s, a_left, a_right) = (row[base + 2], row[base + 3], row[base + 5], row[base + 6]);
    let reversals = slip_reversals(&profile);

    let mut writer = FieldWriter::new(out, &sim.borrow())?;
    let mut io: Result<(), Error> = Ok(());
    if rank == 0 {
        let mut history = History::new(out.join("history.csv"), columns);
        io = write_atomically(&out.join("contact/step_00001.csv"), profile.as_bytes())
            .map_err(|e| format!("cannot write the contact profile: {e}").into())
            .and_then(|_| history.push(&row).map_err(|e| format!("cannot write the history: {e}").into()));
    }
    io = io.and(writer.write_pieces(1, time, &mut sim.borrow_mut(), u));
    agreement.check(io, 0)?;
    // the solution, node by node, for a later run to start from
    let node_order = checkpoint::node_order(&sim.borrow().disc.dofs);
    let mut gather = Scatter::new(u, if rank == 0 { &node_order } else { &[] })?;
    let values = gather.gather(u)?.to_vec();
    let mut io: Result<(), Error> = writer.write_index(out).map_err(Error::from);
    if rank == 0 && io.is_ok() {
        let state = checkpoint::State {
            scene_hash: checkpoint::scene_hash(scene),
            ranks: world.size() as usize,
            step: 1,
            time,
            stage: 0,
            stage_steps: 1,
            targets: Vec::new(),
            time_step: 0.0,
            steady_samples: Vec::new(),
            steady_state: None,
            outputs: writer.entries().to_vec(),
            wall_seconds: solved.wall_seconds,
            previous_time: None,
            last_dt: None,
            n_values: values.len(),
        };
        io = checkpoint::write(&checkpoint::path(out), &state, &values).map_err(|e| format!("cannot write the checkpoint: {e}").into());
    }
    agreement.check(io, 0)?;

    let m = &scene.material;
    let a = 0.5 * (a_left + a_right);
    let velocity = vx.abs();
    let steady = serde_json::json!({
        "method": "comoving",
        "velocity": velocity,
        "F_s": f_s,
        "F_n": f_n,
        "a_left": a_left,
        "a_right": a_right,
        "Vs_a_over_D": velocity * a / m.diffusivity(),
        "Pe_1": velocity * a / (4.0 * m.diffusivity()),
        "snes_iterations": solved.report.iterations,
        "linear_iterations": solved.report.linear_iterations,
        "snes_reason": solved.report.snes_reason,
        "depth_steps": solved.depth_steps,
        "slip_reversals": reversals,
    });
    if rank == 0 && reversals > 0 {
        eprintln!("porocontact: the slip of {reversals} contact node(s) runs against the sliding: the steady friction law assumes one slip direction");
    }
    let wall = solved.wall_seconds;
    agreement.check(if rank == 0 { run_json.write_with("completed", 1, wall, Some(&steady)) } else { Ok(()) }, 0)?;
    Ok(RunSummary { steps: 1, wall_seconds: wall })
}

/// Contact nodes whose slip relative to the indenter runs against the
/// sliding, from the contact profile (complete on rank 0).
///
/// A surface point streams past the indenter at -ẋ_c (e_ξ + ∂u/∂ξ): along
/// the deformed surface, whose direction at node k is x_(k+1) - x_(k-1)
/// (current positions of the neighbouring surface nodes). The steady
/// friction law assumes that every node in contact slips as -ẋ_c e_ξ does;
/// a node where the deformed surface folds back would not.
fn slip_reversals(profile: &str) -> usize {
    let pts: Vec<(f64, f64, bool)> = profile
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Some((f.first()?.parse().ok()?, f.get(1)?.parse().ok()?, *f.get(6)? == "1"))
        })
        .collect();
    (1..pts.len().saturating_sub(1))
        .filter(|&k| pts[k].2)
        // the slip along ξ is -vx dx/dX: against -vx where dx ≤ 0
        .filter(|&k| pts[k + 1].0 - pts[k - 1].0 <= 0.0)
        .count()
}

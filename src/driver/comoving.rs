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
//! (`poroelastic::convective_matrix`, with SUPG for Q2/Q1:
//! `poroelastic::supg_matrix`; `contact::steady_slip_ncp`). The discrete
//! system is the transient one with the rate matrix replaced by the
//! transport matrix (`assembly::Frame::Comoving`), solved by PETSc's SNES
//! with the same options and defaults as the TS's Newton solver. The side
//! where the material enters carries the inflow condition
//! (`frame::comoving_scene`). `run --guess DIR` starts from another steady state.
//!
//! The first solve starts from the undeformed state; if semismooth Newton
//! does not converge from there, the depth is reached in steps (each solve
//! starting from the last), and the message says so.

use std::cell::RefCell;
use std::rc::Rc;

use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

use super::measures::StepInfo;
use super::outputs::{Outputs, Position};
use super::frame::frame;
use super::initial_state::start_from;
use super::steady::Steady;
use super::{finish, End, Error, Forces, RunContext, RunOptions, RunSummary};
use crate::assembly::{Frame, Simulation};
use crate::collective::{Agreement, Shared};
use crate::petsc::{self, NonlinearSolver, SolveReport, Vector};
use crate::scene::Scene;

/// Depth fractions of the fallback continuation.
const DEPTH_RAMP: [f64; 4] = [0.25, 0.5, 0.75, 1.0];

/// Solve F(U) = 0 from `u` (updated in place): straight to the depth, or,
/// when that fails, through `DEPTH_RAMP` (of the force, under force
/// control).
fn solve(snes: &mut NonlinearSolver, sim: &Rc<RefCell<Simulation>>, u: &mut Vector, world: &SimpleCommunicator) -> Result<(SolveReport, usize), Error> {
    let Some(Frame::Comoving { depth, time, .. }) = frame(&sim.borrow().disc.scene) else { unreachable!("a steady scene") };
    let force = sim.borrow().disc.scene.indenter.as_ref().and_then(|i| i.force.as_ref()).map(|f| f.value(time));
    // the fraction f of the load: the depth, or the force
    let set_depth = |f: f64| {
        let mut s = sim.borrow_mut();
        if let (Some(force), Some(ind)) = (force, s.disc.scene.indenter.as_mut()) {
            ind.force = Some(crate::scene::Program::constant(f * force));
        }
        if let Frame::Comoving { depth: d, .. } = &mut s.disc.frame {
            *d = f * depth;
        }
    };
    // Newton must start in contact under force control (seed_depth)
    sim.borrow().disc.seed_depth(u)?;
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
        set_depth(f);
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

/// `porocontact run` of a steady scene: the transient run's set-up and
/// outputs around one nonlinear solve (one history row, one field step in
/// the indenter's frame, one contact profile, run.json with the steady
/// state, and the solution as a checkpoint).
pub fn run(
    scene: &Scene,
    out: &std::path::Path,
    world: &SimpleCommunicator,
    petsc_version: &str,
    options: &RunOptions,
    agreement: Rc<Agreement>,
) -> Result<RunSummary, Error> {
    let frame = frame(scene).expect("a steady scene has an indenter and [steady]");
    let Frame::Comoving { vx, time, .. } = frame else { unreachable!("the comoving frame") };
    let mut ctx = RunContext::in_frame(scene, out, world, agreement, frame)?;
    let mut outputs = Outputs::new(&ctx, petsc_version, None)?;
    let mut steady = Steady::new(scene, None);
    if let Some(dir) = options.guess {
        start_from(&mut ctx, dir, "--guess")?;
    }
    let end = (|| -> Result<(End, Forces), Error> {
        outputs.announce(&mut ctx, None)?;
        let mut snes = NonlinearSolver::new(petsc::comm_world(), ctx.sim.clone(), &ctx.residual, &ctx.jac)?;
        ctx.agreement.check(snes.set_from_options().map_err(|e| Shared::error(1, e.to_string())), 0)?;
        let solved = solve(&mut snes, &ctx.sim, &mut ctx.u, world);
        let (report, depth_steps) = ctx.agreement.check(solved.as_ref().map(|_| ()).map_err(|e| Shared::error(1, e.to_string())), 0).and(solved)?;
        let info = StepInfo {
            step: 1,
            time,
            dt: 0.0,
            newton_iterations: report.iterations,
            linear_iterations: report.linear_iterations,
            wall_seconds: ctx.start.elapsed().as_secs_f64(),
        };
        let measures = outputs.record(&mut ctx, info, true)?;
        let contact = measures.contact.as_ref().expect("a steady scene has an indenter");
        let reversals = slip_reversals(&contact.profile);
        steady.state = Some(steady_state(scene, vx, &report, depth_steps, contact, reversals, options.guess));
        if ctx.rank == 0 && reversals > 0 {
            eprintln!("porocontact: the slip of {reversals} contact node(s) runs against the sliding: the steady friction law assumes one slip direction");
        }
        let outside = edges_outside_bands(&contact.profile, &scene.mesh.refine_x);
        if let (Some(state), false) = (steady.state.as_mut(), scene.mesh.refine_x.is_empty()) {
            state["edges_outside_bands"] = serde_json::json!(outside);
        }
        if ctx.rank == 0 && !outside.is_empty() {
            let which = if outside.len() == 2 { "left and right edges lie".to_string() } else { format!("{} edge lies", outside[0]) };
            eprintln!(
                "porocontact: the contact's {which} outside the bands of mesh.refine_x {:?} (m): move the bands there, or the last node in contact jumps from mesh to mesh (F_s scatters by up to 1 % at fast sliding)",
                scene.mesh.refine_x
            );
        }
        let position = Position { stage: 0, stage_steps: 1, targets: Vec::new(), previous_time: None, last_dt: None, previous: None };
        outputs.checkpoint(&mut ctx, &info, position, &steady, Ok(()))?;
        Ok((End::Completed, Forces { normal: contact.normal_force, shear: contact.shear_force }))
    })();
    let forces = end.as_ref().ok().map(|e| e.1);
    finish(&ctx, &outputs, (1, time), &steady, end.map(|e| e.0), options).map(|(steps, wall_seconds)| RunSummary {
        steps,
        wall_seconds,
        last_forces: None,
        steady_forces: forces,
    })
}

/// What run.json says of a steady solve.
fn steady_state(
    scene: &Scene,
    vx: f64,
    report: &SolveReport,
    depth_steps: usize,
    contact: &super::measures::ContactMeasures,
    reversals: usize,
    guess: Option<&std::path::Path>,
) -> serde_json::Value {
    let d = scene.material.diffusivity();
    let a = 0.5 * (contact.a_left + contact.a_right);
    let velocity = vx.abs();
    // at a fixed normal force, the paper's eq. 19: Pe_1 = V_s a / (4 D
    // (a/a_0)^2), a_0 the long-term (drained) Hertz half-width under F_n;
    // at a fixed depth a/a_0 is not defined and Pe_1 = V_s a / (4 D)
    let ind = scene.indenter.as_ref().expect("a steady scene has an indenter");
    let a_over_a0 = ind.is_force_controlled().then(|| {
        let hertz = crate::analytic::Hertz { radius: ind.radius, shear_modulus: scene.material.shear_modulus(), poisson: scene.material.poisson_ratio() };
        a / hertz.half_width(contact.normal_force)
    });
    let pe_1 = velocity * a / (4.0 * d * a_over_a0.map_or(1.0, |r| r * r));
    serde_json::json!({
        "method": "comoving",
        "velocity": velocity,
        "F_s": contact.shear_force,
        "F_n": contact.normal_force,
        "a_left": contact.a_left,
        "a_right": contact.a_right,
        "Vs_a_over_D": velocity * a / d,
        "Pe_1": pe_1,
        "a_over_a0": a_over_a0,
        "u_n": contact.depth,
        "snes_iterations": report.iterations,
        "linear_iterations": report.linear_iterations,
        "snes_reason": report.snes_reason,
        "depth_steps": depth_steps,
        "stabilization": if scene.steady.as_ref().is_some_and(|s| s.supg) { "supg" } else { "none" },
        "slip_reversals": reversals,
        "initial_guess": guess.map(|d| d.display().to_string()),
    })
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

/// The contact's edges (`left`, `right`) that do not lie inside a band of
/// `bands`: an edge lies between its side's outermost node in contact and
/// the next node out, in reference coordinates (the profile's x_ref), and
/// that whole interval must be inside one band. Empty without bands.
fn edges_outside_bands(profile: &str, bands: &[[f64; 2]]) -> Vec<&'static str> {
    if bands.is_empty() {
        return Vec::new();
    }
    // (x_ref, active) along the surface
    let mut pts: Vec<(f64, bool)> = profile
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Some((f.get(9)?.parse().ok()?, *f.get(6)? == "1"))
        })
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (Some(first), Some(last)) = (pts.iter().position(|p| p.1), pts.iter().rposition(|p| p.1)) else { return Vec::new() };
    // the profile's x_ref is printed to 12 digits: a node on a band's end
    // may read a few 1e-15 m outside it
    let inside = |lo: f64, hi: f64| bands.iter().any(|b| {
        let tol = 1e-9 * (b[1] - b[0]);
        b[0] - tol <= lo && hi <= b[1] + tol
    });
    // a contact that reaches the profile's end has no edge node pair there
    let left = (first > 0).then(|| (pts[first - 1].0, pts[first].0));
    let right = (last + 1 < pts.len()).then(|| (pts[last].0, pts[last + 1].0));
    [("left", left), ("right", right)].into_iter().filter(|(_, edge)| !edge.is_some_and(|(lo, hi)| inside(lo, hi))).map(|(side, _)| side).collect()
}

#[cfg(test)]
mod tests {
    use super::edges_outside_bands;

    /// A profile of surface nodes at x_ref = -4..4 (mm as m), in contact
    /// for |x| <= 2.
    fn profile() -> String {
        let mut s = String::from("x,y,theta,lambda_n,contact_pressure,gap,active,shear_traction,stick,x_ref,force_x,force_y\n");
        for k in -4..=4 {
            let x = k as f64;
            s += &format!("{x},0,0,0,0,0,{},0,0,{x},0,0\n", u8::from(x.abs() <= 2.0));
        }
        s
    }

    #[test]
    fn an_edge_is_inside_a_band_only_with_the_node_gap_beyond_it() {
        let p = profile();
        assert!(edges_outside_bands(&p, &[]).is_empty(), "no bands, nothing to check");
        assert!(edges_outside_bands(&p, &[[-3.5, -1.5], [1.5, 3.5]]).is_empty());
        // the left edge lies in [-3, -2]: a band ending at -2.5 misses it
        assert_eq!(edges_outside_bands(&p, &[[-3.5, -2.5], [1.5, 3.5]]), ["left"]);
        assert_eq!(edges_outside_bands(&p, &[[-3.5, -1.5]]), ["right"]);
        assert_eq!(edges_outside_bands(&p, &[[-1.0, 1.0]]), ["left", "right"]);
        // a node a rounding error outside a band's end is on it
        assert!(edges_outside_bands(&p, &[[-3.0 + 1e-15, -1.5], [1.5, 3.0 - 1e-15]]).is_empty());
        // a contact up to the profile's last node has no right edge inside
        let reaching = profile().replace(",0,0,0,0,0,0,0,0,4,0,0", ",0,0,0,0,0,1,0,0,4,0,0");
        assert_eq!(edges_outside_bands(&reaching, &[[-3.5, -1.5], [1.5, 4.5]]), ["right"]);
    }
}

//! Solver wiring: default PETSc options, the scene's options, and the named
//! fields for PCFIELDSPLIT.
//!
//! Precedence (highest first): the command line, `PETSC_OPTIONS` and
//! `-options_file`; the scene's `[solver] options`; our defaults. All solvers
//! of the main TS use PETSc's standard prefixes (`-ts_`, `-snes_`, `-ksp_`,
//! `-pc_`, and `-fieldsplit_displacement_`, `-fieldsplit_pressure_` for the
//! splits); no other solver exists in a run, so nothing else can pick up a
//! bare `-pc_type`.
//!
//! Defaults: backward Euler; Newton with a full step (every model here is
//! linear until contact enters, and the Jacobian is exact); a parallel direct
//! solve (MUMPS LU, with an ordering Debian's MUMPS has: no METIS/SCOTCH).

use crate::assembly::Discretization;
use crate::options::ProgramOptions;
use crate::petsc::{self, IndexSet, Mat, NullSpace, Options, Snes, Vector};
use crate::scene::Scene;

/// MUMPS ordering (ICNTL(7)): 2 = AMF, measured fastest here on these
/// saddle-point matrices (see BENCHMARKS.md).
pub const MUMPS_ORDERING: &str = "2";

/// Put the scene's options and our defaults into the options database,
/// without overriding anything the user set, and read porocontact's own
/// options (once, between the two). Returns the defaults applied and the
/// options read.
pub fn configure(scene: &Scene) -> petsc::Result<(Vec<(String, String)>, ProgramOptions)> {
    let mut applied = Vec::new();
    for (name, value) in &scene.solver_options {
        if Options::set_default(name, value)? {
            applied.push((name.clone(), value.clone()));
        }
    }
    let options = ProgramOptions::read()?;
    apply_defaults(scene, &options, &mut applied)?;
    Ok((applied, options))
}

/// Our defaults, where the user and the scene set nothing.
fn apply_defaults(scene: &Scene, options: &ProgramOptions, applied: &mut Vec<(String, String)>) -> petsc::Result<()> {
    let mut default = |name: &str, value: &str| -> petsc::Result<()> {
        if Options::set_default(name, value)? {
            applied.push((name.to_string(), value.to_string()));
        }
        Ok(())
    };
    if options.pc_type.is_none() {
        default("-ksp_type", "preonly")?;
        default("-pc_type", "lu")?;
        default("-pc_factor_mat_solver_type", "mumps")?;
    } else {
        default("-ksp_type", "fgmres")?;
    }
    if options.pc_type.as_deref() == Some("fieldsplit") {
        // A scalable block preconditioner that needs nothing else on the
        // command line: lower-triangular Schur factorization, one GAMG
        // V-cycle on the displacement block (with its rigid-body modes) and
        // one on the fixed-stress approximation of the Schur complement.
        // Measured in BENCHMARKS.md; every piece can be overridden.
        default("-pc_fieldsplit_type", "schur")?;
        default("-pc_fieldsplit_schur_fact_type", "lower")?;
        default("-fieldsplit_displacement_ksp_type", "preonly")?;
        default("-fieldsplit_displacement_pc_type", "gamg")?;
        default("-fieldsplit_pressure_ksp_type", "preonly")?;
        default("-fieldsplit_pressure_pc_type", "gamg")?;
    }
    if let Some(ind) = &scene.indenter {
        // Contact: semismooth Newton with full steps on the min-NCP (the
        // generalized Jacobian is exact); it ends when the active set and
        // the residual settle.
        default("-snes_type", "newtonls")?;
        default("-snes_rtol", "1e-10")?;
        // absolute: nodal forces to 1e-9 of G R (N/m), above the round-off
        // floor (~1e-12 of the contact force at the paper's resolution,
        // which a hold step that barely changes the state starts close to)
        let atol = 1e-9 * scene.material.shear_modulus() * ind.radius;
        default("-snes_atol", &format!("{atol:e}"))?;
        default("-snes_stol", "1e-14")?;
        default("-snes_max_it", "40")?;
    } else {
        // Without contact every model is linear: one exact linear solve is
        // the whole step, so the default nonlinear solver is just that.
        default("-snes_type", "ksponly")?;
    }
    default("-mat_mumps_icntl_7", MUMPS_ORDERING)?;
    default("-snes_linesearch_type", "basic")?;
    default("-ts_type", "beuler")?;
    Ok(())
}

/// The index sets naming the fields, and the displacement split's
/// near-null space; kept alive as long as the solver.
pub struct Fields {
    pub displacement: IndexSet,
    pub pressure: Option<IndexSet>,
    pub rigid_body_modes: NullSpace,
}

/// The rigid-body modes (x and y translation, rotation) in the numbering of
/// the displacement split, for GAMG on that block. The plate unknown moves
/// with the y translation and not with the rotation (a rotated plate is not
/// one vertical displacement).
fn rigid_body_modes(disc: &Discretization, owned_u: &[i32]) -> petsc::Result<NullSpace> {
    let comm = petsc::comm_world();
    let plate = disc.dofs.plate.map(|(g, _)| g);
    let mut modes = Vec::new();
    for m in 0..3 {
        let mut v = Vector::new_mpi(comm, owned_u.len())?;
        {
            let mut a = v.write()?;
            a.fill(0.0);
            for (n, d) in disc.dofs.node_dofs.iter().enumerate() {
                for (c, &g) in d.iter().enumerate().take(2) {
                    if !disc.dofs.owns(g) || Some(g) == plate {
                        continue;
                    }
                    let i = owned_u.binary_search(&g).expect("owned displacement dof");
                    let [x, y] = disc.mesh.node_coords(n);
                    a[i] = match (m, c) {
                        (0, 0) | (1, 1) => 1.0,
                        (2, 0) => -y,
                        (2, 1) => x,
                        _ => 0.0,
                    };
                }
            }
            if let Some(g) = plate.filter(|&g| disc.dofs.owns(g)) {
                a[owned_u.binary_search(&g).unwrap()] = if m == 1 { 1.0 } else { 0.0 };
            }
        }
        modes.push(v);
    }
    NullSpace::from_vectors(comm, modes)
}

/// Register `displacement` and `pressure` with the PC (a no-op unless the
/// PC is PCFIELDSPLIT, so it is done always and the command line decides).
/// The displacement split gets the rigid-body modes as its near-null space
/// (for GAMG), and the Schur complement is preconditioned by the
/// fixed-stress matrix unless `-pc_fieldsplit_schur_precondition` is given.
pub fn register_fields(snes: &Snes, disc: &Discretization, schur_pre: Option<&Mat>, options: &ProgramOptions) -> petsc::Result<Fields> {
    let (u, p) = disc.dofs.owned_fields();
    let comm = petsc::comm_world();
    let fields = Fields {
        displacement: IndexSet::new(comm, &u)?,
        pressure: if disc.with_pressure {
            Some(IndexSet::new(comm, &p)?)
        } else {
            None
        },
        rigid_body_modes: rigid_body_modes(disc, &u)?,
    };
    fields.rigid_body_modes.compose_with(&fields.displacement)?;
    let ksp = snes.ksp()?;
    let pc = ksp.pc()?;
    pc.fieldsplit_set_is("displacement", &fields.displacement)?;
    if let Some(p) = &fields.pressure {
        pc.fieldsplit_set_is("pressure", p)?;
    }
    if let Some(sp) = schur_pre {
        if !options.schur_precondition {
            pc.fieldsplit_set_schur_pre(sp)?;
        }
    }
    Ok(fields)
}

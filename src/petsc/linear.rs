//! A standalone direct solver (a KSP of its own, `preonly` + LU by MUMPS
//! unless its options say otherwise) for a matrix that is factored once and
//! solved with many times: the contact-free bulk Jacobian of the contact
//! condensation (`crate::condensation`).
//!
//! It has its own options prefix, so that the main solver's `-ksp_type` or
//! `-pc_type` do not reach it, and the user can still tune it
//! (`-bulk_pc_factor_mat_solver_type`, `-bulk_mat_mumps_icntl_7`, ...).

use std::ffi::CString;

use super::error::{call, Result};
use super::ffi;
use super::matrix::Mat;
use super::vector::Vector;

pub struct DirectSolver {
    ksp: LuKsp,
    /// Solves done (each right-hand side counts once).
    pub solves: usize,
}

/// A KSP of its own over one matrix, preconditioned by LU (MUMPS), with
/// an options prefix; released in `Drop`.
struct LuKsp {
    raw: ffi::KSP,
}

impl LuKsp {
    /// `ksp_type` on `op`, then `prefix`'s options (which may change any of it).
    fn new(comm: ffi::MPI_Comm, op: &Mat, prefix: &str, ksp_type: &str, tolerances: Option<(f64, i32)>) -> Result<LuKsp> {
        let mut raw: ffi::KSP = std::ptr::null_mut();
        call!(KSPCreate(comm, &mut raw))?;
        let ksp = LuKsp { raw };
        let p = CString::new(prefix).unwrap_or_default();
        call!(KSPSetOptionsPrefix(ksp.raw, p.as_ptr()))?;
        call!(KSPSetOperators(ksp.raw, op.raw, op.raw))?;
        let t = CString::new(ksp_type).unwrap_or_default();
        call!(KSPSetType(ksp.raw, t.as_ptr()))?;
        if let Some((rtol, max_it)) = tolerances {
            call!(KSPSetTolerances(ksp.raw, rtol, 1e-50, 1e5, max_it))?;
        }
        let mut pc: ffi::PC = std::ptr::null_mut();
        call!(KSPGetPC(ksp.raw, &mut pc))?;
        let lu = CString::new("lu").unwrap();
        call!(PCSetType(pc, lu.as_ptr()))?;
        let mumps = CString::new("mumps").unwrap();
        call!(PCFactorSetMatSolverType(pc, mumps.as_ptr()))?;
        call!(KSPSetFromOptions(ksp.raw))?;
        Ok(ksp)
    }
}

impl Drop for LuKsp {
    fn drop(&mut self) {
        // SAFETY: we own the KSP.
        unsafe {
            ffi::KSPDestroy(&mut self.raw);
        }
    }
}

impl DirectSolver {
    /// A solver for `op` on `comm`, configured from the options with
    /// `prefix` (defaults: preonly, LU, MUMPS).
    pub fn new(comm: ffi::MPI_Comm, op: &Mat, prefix: &str) -> Result<DirectSolver> {
        Ok(DirectSolver { ksp: LuKsp::new(comm, op, prefix, "preonly", None)?, solves: 0 })
    }

    /// x = A^-1 b (factoring A first if its values changed since the last
    /// factorization). A failed solve (a singular A) is an error.
    pub fn solve(&mut self, b: &Vector, x: &mut Vector) -> Result<()> {
        call!(KSPSolve(self.ksp.raw, b.raw, x.raw))?;
        self.solves += 1;
        let mut reason = 0;
        call!(KSPGetConvergedReason(self.ksp.raw, &mut reason))?;
        if reason < 0 {
            return Err(super::PetscError::bad_state(format!(
                "the bulk matrix's direct solve failed ({})",
                super::ts::ksp_reason_name(reason)
            )));
        }
        Ok(())
    }

    /// X = A^-1 B for the columns of the dense `b` (one factorization pass
    /// over many right-hand sides: the factor is read once per block).
    pub fn solve_many(&mut self, b: &DenseMat, x: &mut DenseMat) -> Result<()> {
        call!(KSPMatSolve(self.ksp.raw, b.raw, x.raw))?;
        self.solves += b.columns;
        Ok(())
    }
}

/// GMRES on a matrix that changes a little between solves, preconditioned
/// by an LU factor (MUMPS) that is rebuilt only when asked: a kept factor
/// of a nearby matrix takes a few iterations. A solve with a fresh factor
/// is one triangular solve (a `preonly` KSP on the same PC): GMRES around
/// an exact factor would spend two or three of them confirming it. A solve
/// with a kept factor that fails is repeated at once with a fresh factor,
/// so a solve never fails for the factor's age.
pub struct LaggedSolver {
    ksp: LuKsp,
    /// `preonly` on `ksp`'s PC (the same factor), for fresh factors.
    exact: ffi::KSP,
    /// Factorizations, and solves with a kept factor.
    pub factorizations: usize,
    pub kept: usize,
}

impl LaggedSolver {
    pub fn new(comm: ffi::MPI_Comm, op: &Mat, prefix: &str) -> Result<LaggedSolver> {
        // as exact as the direct solve's Newton iterates (to 1e-9), and a
        // kept factor worth less than 30 solves is not worth keeping
        let ksp = LuKsp::new(comm, op, prefix, "gmres", Some((1e-9, 30)))?;
        let mut exact: ffi::KSP = std::ptr::null_mut();
        call!(KSPCreate(comm, &mut exact))?;
        let solver = LaggedSolver { ksp, exact, factorizations: 0, kept: 0 };
        let preonly = CString::new("preonly").unwrap();
        call!(KSPSetType(solver.exact, preonly.as_ptr()))?;
        let mut pc: ffi::PC = std::ptr::null_mut();
        call!(KSPGetPC(solver.ksp.raw, &mut pc))?;
        // the PC is reference-counted: both KSPs hold it
        call!(KSPSetPC(solver.exact, pc))?;
        call!(KSPSetOperators(solver.exact, op.raw, op.raw))?;
        Ok(solver)
    }

    /// x = A^-1 b, with the last factor if `keep` (and there is one), else
    /// a new one. Returns the GMRES iterations (1 for a fresh factor).
    pub fn solve(&mut self, b: &Vector, x: &mut Vector, keep: bool) -> Result<i32> {
        let keep = keep && self.factorizations > 0;
        let (its, reason) = self.attempt(b, x, keep)?;
        if reason >= 0 {
            return Ok(its);
        }
        if keep {
            let (its, reason) = self.attempt(b, x, false)?;
            if reason >= 0 {
                return Ok(its);
            }
            return Err(super::PetscError::bad_state(format!("the Jacobian's solve failed ({})", super::ts::ksp_reason_name(reason))));
        }
        Err(super::PetscError::bad_state(format!("the Jacobian's solve failed ({})", super::ts::ksp_reason_name(reason))))
    }

    fn attempt(&mut self, b: &Vector, x: &mut Vector, keep: bool) -> Result<(i32, i32)> {
        let ksp = if keep { self.ksp.raw } else { self.exact };
        // the flag lives on the shared PC: set it for this solve
        call!(KSPSetReusePreconditioner(ksp, if keep { ffi::PETSC_TRUE } else { ffi::PETSC_FALSE }))?;
        call!(KSPSolve(ksp, b.raw, x.raw))?;
        if keep {
            self.kept += 1;
        } else {
            self.factorizations += 1;
        }
        let (mut its, mut reason) = (0, 0);
        call!(KSPGetIterationNumber(ksp, &mut its))?;
        call!(KSPGetConvergedReason(ksp, &mut reason))?;
        Ok((its, reason))
    }
}

impl Drop for LaggedSolver {
    fn drop(&mut self) {
        // SAFETY: we own `exact`; the PC it shares stays alive in `ksp`
        // until that is dropped after this.
        unsafe {
            ffi::KSPDestroy(&mut self.exact);
        }
    }
}

/// A distributed dense matrix with the row layout of the system's vectors
/// (right-hand sides and solutions of `DirectSolver::solve_many`).
pub struct DenseMat {
    raw: ffi::Mat,
    rows_local: usize,
    columns: usize,
}

impl DenseMat {
    pub fn new(comm: ffi::MPI_Comm, rows_local: usize, columns: usize) -> Result<DenseMat> {
        let mut raw: ffi::Mat = std::ptr::null_mut();
        call!(MatCreateDense(
            comm,
            rows_local as ffi::PetscInt,
            ffi::PETSC_DECIDE as ffi::PetscInt,
            ffi::PETSC_DETERMINE as ffi::PetscInt,
            columns as ffi::PetscInt,
            std::ptr::null_mut(),
            &mut raw
        ))?;
        Ok(DenseMat { raw, rows_local, columns })
    }

    /// Run `f` on this rank's block, column-major (rows_local x columns).
    pub fn with_values<T>(&mut self, f: impl FnOnce(&mut [f64]) -> T) -> Result<T> {
        let mut ptr: *mut f64 = std::ptr::null_mut();
        call!(MatDenseGetArray(self.raw, &mut ptr))?;
        // SAFETY: PETSc hands out the local column-major block of
        // rows_local x columns values until the restore below (a dense
        // matrix made by MatCreateDense has leading dimension rows_local).
        let values = unsafe { std::slice::from_raw_parts_mut(ptr, self.rows_local * self.columns) };
        let out = f(values);
        call!(MatDenseRestoreArray(self.raw, &mut ptr))?;
        call!(MatAssemblyBegin(self.raw, ffi::MAT_FINAL_ASSEMBLY))?;
        call!(MatAssemblyEnd(self.raw, ffi::MAT_FINAL_ASSEMBLY))?;
        Ok(out)
    }
}

impl Drop for DenseMat {
    fn drop(&mut self) {
        // SAFETY: we own the matrix.
        unsafe {
            ffi::MatDestroy(&mut self.raw);
        }
    }
}

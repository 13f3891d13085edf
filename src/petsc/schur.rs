//! A MUMPS factorization of a matrix with a Schur complement over a few of
//! its unknowns, whose dense Schur block the caller may replace between
//! solves: then `solve` solves the matrix with that block instead.
//!
//! Why: the contact blocks of a Jacobian sit on a few unknowns (the contact
//! window's nodes). Factor the contact-free bulk A once, with those unknowns
//! last; MUMPS returns S_A = A_ss - A_sb A_bb⁻¹ A_bs. The Jacobian J = A + E
//! (E on the s block only) has the Schur complement S_A + E, so a solve with
//! J is MUMPS's forward pass (the reduced right-hand side), a dense solve
//! with S_A + E, and its backward pass (ICNTL(26) = 1, 2, which PETSc's
//! MatSolve runs when a Schur set is given): one solve's cost, with no new
//! sparse factorization for a new E.
//!
//! PETSc 3.18 does MUMPS's Schur complement on one rank only ("Parallel
//! Schur complements not yet supported"); `new` refuses more.

use std::ffi::CString;

use super::error::{call, Result};
use super::ffi;
use super::index_set::IndexSet;
use super::matrix::Mat;
use super::vector::Vector;

pub struct SchurFactor {
    factor: ffi::Mat,
    /// The Schur unknowns' count, and S_A (column-major) from the last
    /// numeric factorization.
    size: usize,
    bulk_schur: Vec<f64>,
    /// Numeric factorizations (the first comes after the symbolic one).
    factorizations: usize,
}

impl SchurFactor {
    /// A factor of `a` (on one rank; its values may come later) with the
    /// unknowns `schur` (sorted, distinct) ordered last; without any, a
    /// plain LU factor. MUMPS reads its options with `prefix`.
    pub fn new(a: &Mat, schur: &[i32], prefix: &str) -> Result<SchurFactor> {
        let mut size = 0;
        // SAFETY: a query of PETSc's (valid, initialized) world communicator.
        unsafe {
            mpi::ffi::MPI_Comm_size(super::comm_world(), &mut size);
        }
        if size != 1 {
            return Err(super::PetscError::bad_state("MUMPS's Schur complement runs on one rank only in PETSc 3.18".into()));
        }
        assert!(schur.windows(2).all(|w| w[0] < w[1]), "the Schur unknowns are sorted and distinct");
        let mut factor: ffi::Mat = std::ptr::null_mut();
        let mumps = CString::new("mumps").unwrap();
        call!(MatGetFactor(a.raw, mumps.as_ptr(), ffi::MAT_FACTOR_LU, &mut factor))?;
        let f = SchurFactor { factor, size: schur.len(), bulk_schur: Vec::new(), factorizations: 0 };
        // MatGetFactor names the factor's options by `a`'s factor prefix,
        // which only a KSP sets: name them here (read at the symbolic
        // factorization)
        let p = CString::new(prefix).unwrap_or_default();
        call!(MatSetOptionsPrefix(f.factor, p.as_ptr()))?;
        if !schur.is_empty() {
            let is = IndexSet::new_self(schur)?;
            call!(MatFactorSetSchurIS(f.factor, is.raw))?;
        }
        Ok(f)
    }

    /// The numeric factorization of `a` (its values changed; its pattern
    /// does not), after the symbolic one the first time. Keeps S_A for
    /// `set_schur_block`.
    pub fn factor(&mut self, a: &Mat) -> Result<()> {
        if self.factorizations == 0 {
            // (PETSc asks MUMPS for the Schur block by columns, ICNTL(19) =
            // 3, and hands it out as S itself, column-major)
            call!(MatLUFactorSymbolic(self.factor, a.raw, std::ptr::null_mut(), std::ptr::null_mut(), std::ptr::null()))?;
        }
        call!(MatLUFactorNumeric(self.factor, a.raw, std::ptr::null()))?;
        let mut error: ffi::MatFactorError = 0;
        call!(MatFactorGetError(self.factor, &mut error))?;
        if error != ffi::MAT_FACTOR_NOERROR {
            return Err(super::PetscError::bad_state(format!("the bulk matrix's factorization failed (MatFactorError {error})")));
        }
        self.factorizations += 1;
        if self.size == 0 {
            return Ok(());
        }
        let mut s = std::mem::take(&mut self.bulk_schur);
        self.with_schur(|values| {
            s.clear();
            s.extend_from_slice(values);
        })?;
        self.bulk_schur = s;
        Ok(())
    }

    /// S_A of the last factorization, column-major, `size` x `size`.
    pub fn bulk_schur(&self) -> &[f64] {
        &self.bulk_schur
    }

    pub fn size(&self) -> usize {
        self.size
    }

    /// Replace the Schur block the solves use (column-major, `size` x
    /// `size`); it is factored (dense LU) at the next solve.
    pub fn set_schur_block(&mut self, values: &[f64]) -> Result<()> {
        assert_eq!(values.len(), self.size * self.size);
        if self.size == 0 {
            return Ok(());
        }
        self.with_schur(|s| s.copy_from_slice(values))
    }

    /// x = M⁻¹ b, M the factored matrix with the Schur block last set.
    pub fn solve(&mut self, b: &Vector, x: &mut Vector) -> Result<()> {
        if self.size > 0 {
            // PETSc runs MUMPS's condensation and expansion phases itself
            // only while ICNTL(26) is -1, which a failed dense solve of the
            // Schur block leaves at 1
            call!(MatMumpsSetIcntl(self.factor, 26, -1))?;
        }
        call!(MatSolve(self.factor, b.raw, x.raw))
    }

    /// Run `f` on the factor's own Schur block; it is unfactored after.
    fn with_schur<T>(&mut self, f: impl FnOnce(&mut [f64]) -> T) -> Result<T> {
        let mut s: ffi::Mat = std::ptr::null_mut();
        let mut status: ffi::MatFactorSchurStatus = 0;
        call!(MatFactorGetSchurComplement(self.factor, &mut s, &mut status))?;
        let mut ptr: *mut f64 = std::ptr::null_mut();
        let (mut rows, mut cols, mut lda) = (0, 0, 0);
        call!(MatGetSize(s, &mut rows, &mut cols))?;
        call!(MatDenseGetLDA(s, &mut lda))?;
        assert!(rows as usize == self.size && cols as usize == self.size && lda == rows, "a packed square Schur block");
        call!(MatDenseGetArray(s, &mut ptr))?;
        // SAFETY: PETSc hands out the dense Schur block's size x size
        // column-major values (lda == size, checked) until the restore.
        let values = unsafe { std::slice::from_raw_parts_mut(ptr, self.size * self.size) };
        let out = f(values);
        call!(MatDenseRestoreArray(s, &mut ptr))?;
        call!(MatFactorRestoreSchurComplement(self.factor, &mut s, ffi::MAT_FACTOR_SCHUR_UNFACTORED))?;
        Ok(out)
    }
}

impl Drop for SchurFactor {
    fn drop(&mut self) {
        // SAFETY: we own the factor.
        unsafe {
            ffi::MatDestroy(&mut self.factor);
        }
    }
}

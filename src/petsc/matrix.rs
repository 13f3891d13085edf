//! `Mat`: distributed AIJ matrices assembled through PETSc's COO interface.
//!
//! Why COO: each rank lists the (row, column) pairs its own elements touch,
//! once, with global indices (rows may belong to another rank). PETSc then
//! works out the preallocation and the communication, and every later assembly
//! is a single `MatSetValuesCOO` with the values in the same order: no
//! hand-written preallocation, no mallocs during assembly, and negative indices
//! (eliminated Dirichlet dofs) are dropped by PETSc.

use std::ffi::CString;
use std::mem::ManuallyDrop;

use super::error::{call, Result};
use super::ffi;
use super::index_set::IndexSet;
use super::vector::Vector;

pub struct Mat {
    pub(crate) raw: ffi::Mat,
}

impl Mat {
    /// A square AIJ matrix with `local` rows (and columns) on this rank,
    /// preallocated for the COO pattern (`rows[k]`, `cols[k]`).
    pub fn new_aij_coo(comm: ffi::MPI_Comm, local: usize, rows: &[i32], cols: &[i32]) -> Result<Mat> {
        assert_eq!(rows.len(), cols.len());
        let mut raw: ffi::Mat = std::ptr::null_mut();
        call!(MatCreate(comm, &mut raw))?;
        let mat = Mat { raw };
        call!(MatSetSizes(
            mat.raw,
            local as ffi::PetscInt,
            local as ffi::PetscInt,
            ffi::PETSC_DETERMINE as ffi::PetscInt,
            ffi::PETSC_DETERMINE as ffi::PetscInt
        ))?;
        let aij = CString::new("aij").unwrap();
        call!(MatSetType(mat.raw, aij.as_ptr()))?;
        // PETSc may reorder the index arrays it is given: hand it copies.
        let mut r = rows.to_vec();
        let mut c = cols.to_vec();
        call!(MatSetPreallocationCOO(
            mat.raw,
            r.len() as ffi::PetscCount,
            r.as_mut_ptr(),
            c.as_mut_ptr()
        ))?;
        Ok(mat)
    }

    pub(crate) fn borrowed(raw: ffi::Mat) -> ManuallyDrop<Mat> {
        ManuallyDrop::new(Mat { raw })
    }

    /// Replace all values, in the order of the COO pattern given at creation.
    pub fn set_values_coo(&mut self, values: &[f64]) -> Result<()> {
        call!(MatSetValuesCOO(self.raw, values.as_ptr(), ffi::INSERT_VALUES))
    }

    pub fn set_name(&mut self, name: &str) -> Result<()> {
        let c = CString::new(name).unwrap_or_default();
        call!(PetscObjectSetName(self.raw as ffi::PetscObject, c.as_ptr()))
    }

    /// A vector with this matrix's row layout.
    pub fn create_vector(&self) -> Result<Vector> {
        let mut raw: ffi::Vec = std::ptr::null_mut();
        call!(MatCreateVecs(self.raw, std::ptr::null_mut(), &mut raw))?;
        Ok(Vector { raw })
    }

    /// y = A x
    pub fn mult(&self, x: &Vector, y: &mut Vector) -> Result<()> {
        call!(MatMult(self.raw, x.raw, y.raw))
    }

    pub fn norm_frobenius(&self) -> Result<f64> {
        let mut n = 0.0;
        call!(MatNorm(self.raw, ffi::NORM_FROBENIUS, &mut n))?;
        Ok(n)
    }

    /// Attach the rigid-body modes computed from nodal coordinates (interleaved
    /// x, y, block size 2) as the near-null space used by GAMG.
    pub fn set_near_null_space_rigid_body(&mut self, coords: &Vector) -> Result<()> {
        let space = NullSpace::rigid_body(coords)?;
        call!(MatSetNearNullSpace(self.raw, space.raw))
    }
}

impl Drop for Mat {
    fn drop(&mut self) {
        // SAFETY: we own the handle (borrowed ones are in ManuallyDrop).
        unsafe {
            ffi::MatDestroy(&mut self.raw);
        }
    }
}

/// A (near-)null space, e.g. the rigid-body modes of the displacement block.
pub struct NullSpace {
    pub(crate) raw: ffi::MatNullSpace,
}

impl NullSpace {
    /// A near-null space spanned by `vectors`, made orthonormal here
    /// (modified Gram-Schmidt), as PETSc requires.
    pub fn from_vectors(comm: ffi::MPI_Comm, mut vectors: Vec<Vector>) -> Result<NullSpace> {
        for i in 0..vectors.len() {
            let (done, rest) = vectors.split_at_mut(i);
            let v = &mut rest[0];
            for q in done.iter() {
                let d = v.dot(q)?;
                v.axpy(-d, q)?;
            }
            v.normalize()?;
        }
        let raws: Vec<ffi::Vec> = vectors.iter().map(|v| v.raw).collect();
        let mut raw: ffi::MatNullSpace = std::ptr::null_mut();
        call!(MatNullSpaceCreate(
            comm,
            ffi::PETSC_FALSE,
            raws.len() as ffi::PetscInt,
            raws.as_ptr(),
            &mut raw
        ))?;
        // the null space holds its own references to the vectors
        Ok(NullSpace { raw })
    }

    pub fn rigid_body(coords: &Vector) -> Result<NullSpace> {
        let mut raw: ffi::MatNullSpace = std::ptr::null_mut();
        call!(MatNullSpaceCreateRigidBody(coords.raw, &mut raw))?;
        Ok(NullSpace { raw })
    }

    /// Make the null space known to PCFIELDSPLIT for the field named by `is`:
    /// the split's submatrix gets it as its near-null space.
    pub fn compose_with(&self, is: &IndexSet) -> Result<()> {
        let key = CString::new("nearnullspace").unwrap();
        call!(PetscObjectCompose(
            is.raw as ffi::PetscObject,
            key.as_ptr(),
            self.raw as ffi::PetscObject
        ))
    }
}

impl Drop for NullSpace {
    fn drop(&mut self) {
        // SAFETY: we own our reference (PETSc objects are reference counted).
        unsafe {
            ffi::MatNullSpaceDestroy(&mut self.raw);
        }
    }
}

//! `Vec`: distributed vectors, array guards, and scatters to local copies.

use std::mem::ManuallyDrop;

use super::error::{call, Result};
use super::ffi;
use super::index_set::IndexSet;

/// A PETSc `Vec` (named `Vector` to keep Rust's `Vec` free).
pub struct Vector {
    pub(crate) raw: ffi::Vec,
}

impl Vector {
    /// A distributed vector with `local` entries on this rank.
    pub fn new_mpi(comm: ffi::MPI_Comm, local: usize) -> Result<Vector> {
        let mut raw: ffi::Vec = std::ptr::null_mut();
        call!(VecCreateMPI(
            comm,
            local as ffi::PetscInt,
            ffi::PETSC_DETERMINE as ffi::PetscInt,
            &mut raw
        ))?;
        Ok(Vector { raw })
    }

    /// A sequential (one-rank) vector of length `n`.
    pub fn new_seq(n: usize) -> Result<Vector> {
        let mut raw: ffi::Vec = std::ptr::null_mut();
        call!(VecCreateSeq(
            super::comm_self(),
            n as ffi::PetscInt,
            &mut raw
        ))?;
        Ok(Vector { raw })
    }

    /// A view of a vector PETSc owns (e.g. a callback argument): never destroyed by us.
    pub(crate) fn borrowed(raw: ffi::Vec) -> ManuallyDrop<Vector> {
        ManuallyDrop::new(Vector { raw })
    }

    pub fn duplicate(&self) -> Result<Vector> {
        let mut raw: ffi::Vec = std::ptr::null_mut();
        call!(VecDuplicate(self.raw, &mut raw))?;
        Ok(Vector { raw })
    }

    pub fn copy_from(&mut self, other: &Vector) -> Result<()> {
        call!(VecCopy(other.raw, self.raw))
    }

    pub fn set_all(&mut self, value: f64) -> Result<()> {
        call!(VecSet(self.raw, value))
    }

    pub fn set_name(&mut self, name: &str) -> Result<()> {
        let c = std::ffi::CString::new(name).unwrap_or_default();
        call!(PetscObjectSetName(self.raw as ffi::PetscObject, c.as_ptr()))
    }

    /// (first, one past last) global index owned by this rank.
    pub fn ownership_range(&self) -> Result<(usize, usize)> {
        let (mut lo, mut hi) = (0, 0);
        call!(VecGetOwnershipRange(self.raw, &mut lo, &mut hi))?;
        Ok((lo as usize, hi as usize))
    }

    pub fn global_size(&self) -> Result<usize> {
        let mut n = 0;
        call!(VecGetSize(self.raw, &mut n))?;
        Ok(n as usize)
    }

    pub fn local_size(&self) -> Result<usize> {
        let mut n = 0;
        call!(VecGetLocalSize(self.raw, &mut n))?;
        Ok(n as usize)
    }

    /// Add (or insert) values at global indices, which may belong to other
    /// ranks; negative indices are ignored. Call `assemble` afterwards.
    pub fn set_values(&mut self, indices: &[i32], values: &[f64], add: bool) -> Result<()> {
        assert_eq!(indices.len(), values.len());
        // Eliminated unknowns carry index -1: PETSc skips them with this option.
        call!(VecSetOption(self.raw, ffi::VEC_IGNORE_NEGATIVE_INDICES, ffi::PETSC_TRUE))?;
        let mode = if add {
            ffi::ADD_VALUES
        } else {
            ffi::INSERT_VALUES
        };
        call!(VecSetValues(
            self.raw,
            indices.len() as ffi::PetscInt,
            indices.as_ptr(),
            values.as_ptr(),
            mode
        ))
    }

    /// Communicate values set for other ranks' entries.
    pub fn assemble(&mut self) -> Result<()> {
        call!(VecAssemblyBegin(self.raw))?;
        call!(VecAssemblyEnd(self.raw))
    }

    pub fn dot(&self, other: &Vector) -> Result<f64> {
        let mut d = 0.0;
        call!(VecDot(self.raw, other.raw, &mut d))?;
        Ok(d)
    }

    /// self *= alpha
    pub fn scale(&mut self, alpha: f64) -> Result<()> {
        call!(VecScale(self.raw, alpha))
    }

    /// self += alpha x
    pub fn axpy(&mut self, alpha: f64, x: &Vector) -> Result<()> {
        call!(VecAXPY(self.raw, alpha, x.raw))
    }

    /// Scale to unit 2-norm; returns the norm it had.
    pub fn normalize(&mut self) -> Result<f64> {
        let mut n = 0.0;
        call!(VecNormalize(self.raw, &mut n))?;
        Ok(n)
    }

    pub fn norm2(&self) -> Result<f64> {
        let mut n = 0.0;
        call!(VecNorm(self.raw, ffi::NORM_2, &mut n))?;
        Ok(n)
    }

    pub fn norm_inf(&self) -> Result<f64> {
        let mut n = 0.0;
        call!(VecNorm(self.raw, ffi::NORM_INFINITY, &mut n))?;
        Ok(n)
    }

    /// Read access to the locally owned entries; restored when the guard drops.
    pub fn read(&self) -> Result<ReadGuard<'_>> {
        let mut ptr: *const f64 = std::ptr::null();
        call!(VecGetArrayRead(self.raw, &mut ptr))?;
        let n = self.local_size()?;
        Ok(ReadGuard { vec: self, ptr, n })
    }

    /// Write access to the locally owned entries; restored when the guard drops.
    pub fn write(&mut self) -> Result<WriteGuard<'_>> {
        let mut ptr: *mut f64 = std::ptr::null_mut();
        call!(VecGetArray(self.raw, &mut ptr))?;
        let n = self.local_size()?;
        Ok(WriteGuard { vec: self, ptr, n })
    }
}

impl Drop for Vector {
    fn drop(&mut self) {
        // SAFETY: we own the handle (borrowed ones are wrapped in ManuallyDrop).
        unsafe {
            ffi::VecDestroy(&mut self.raw);
        }
    }
}

pub struct ReadGuard<'a> {
    vec: &'a Vector,
    ptr: *const f64,
    n: usize,
}

impl std::ops::Deref for ReadGuard<'_> {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        if self.n == 0 {
            return &[];
        }
        // SAFETY: VecGetArrayRead returned a pointer to n valid entries that
        // stay valid until VecRestoreArrayRead in Drop.
        unsafe { std::slice::from_raw_parts(self.ptr, self.n) }
    }
}

impl Drop for ReadGuard<'_> {
    fn drop(&mut self) {
        // SAFETY: pairs the VecGetArrayRead in `read`.
        unsafe {
            ffi::VecRestoreArrayRead(self.vec.raw, &mut self.ptr);
        }
    }
}

pub struct WriteGuard<'a> {
    vec: &'a mut Vector,
    ptr: *mut f64,
    n: usize,
}

impl std::ops::Deref for WriteGuard<'_> {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        if self.n == 0 {
            return &[];
        }
        // SAFETY: see ReadGuard.
        unsafe { std::slice::from_raw_parts(self.ptr, self.n) }
    }
}

impl std::ops::DerefMut for WriteGuard<'_> {
    fn deref_mut(&mut self) -> &mut [f64] {
        if self.n == 0 {
            return &mut [];
        }
        // SAFETY: VecGetArray gave exclusive access to n entries until restore.
        unsafe { std::slice::from_raw_parts_mut(self.ptr, self.n) }
    }
}

impl Drop for WriteGuard<'_> {
    fn drop(&mut self) {
        // SAFETY: pairs the VecGetArray in `write`.
        unsafe {
            ffi::VecRestoreArray(self.vec.raw, &mut self.ptr);
        }
    }
}

/// Gathers chosen global entries of a distributed vector into a local
/// sequential vector (the values a rank's elements need, owned or not).
pub struct Scatter {
    raw: ffi::VecScatter,
    local: Vector,
}

impl Scatter {
    /// `global_indices[i]` of `template`'s layout goes to local entry i.
    pub fn new(template: &Vector, global_indices: &[i32]) -> Result<Scatter> {
        let local = Vector::new_seq(global_indices.len())?;
        let from = IndexSet::new_self(global_indices)?;
        let mut raw: ffi::VecScatter = std::ptr::null_mut();
        call!(VecScatterCreate(
            template.raw,
            from.raw,
            local.raw,
            std::ptr::null_mut(),
            &mut raw
        ))?;
        Ok(Scatter { raw, local })
    }

    /// Scatter `global` and return the local copy.
    pub fn gather(&mut self, global: &Vector) -> Result<ReadGuard<'_>> {
        call!(VecScatterBegin(
            self.raw,
            global.raw,
            self.local.raw,
            ffi::INSERT_VALUES,
            ffi::SCATTER_FORWARD
        ))?;
        call!(VecScatterEnd(
            self.raw,
            global.raw,
            self.local.raw,
            ffi::INSERT_VALUES,
            ffi::SCATTER_FORWARD
        ))?;
        self.local.read()
    }
}

impl Drop for Scatter {
    fn drop(&mut self) {
        // SAFETY: we own the scatter.
        unsafe {
            ffi::VecScatterDestroy(&mut self.raw);
        }
    }
}

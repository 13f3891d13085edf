//! The PETSc layer: thin safe wrappers over Debian's PETSc 3.18.
//!
//! One wrapper per PETSc object (Vec, Mat, IS, VecScatter, TS with its SNES,
//! KSP and PC, Viewer), each releasing its handle in `Drop`; every call returns
//! `Result<_, PetscError>` with PETSc's message and the call site; array access
//! goes through guards that pair each Get with its Restore; callbacks go
//! through trampolines that catch panics; the signal handlers for stop
//! requests live here too. This is the only module with `unsafe` code.

pub mod error;
pub mod ffi;
pub mod index_set;
pub mod init;
pub mod linear;
pub mod matrix;
pub mod reuse;
pub mod schur;
pub mod shell;
pub mod signals;
pub mod snes;
pub mod ts;
pub mod vector;
pub mod viewer;

pub use error::{PetscError, Result};
pub use index_set::IndexSet;
pub use init::{Options, Petsc};
pub use linear::{DenseMat, DirectSolver, LaggedSolver};
pub use matrix::{Mat, NullSpace};
pub use reuse::FactorReuse;
pub use schur::SchurFactor;
pub use shell::{ShellHandle, ShellPreconditioner};
pub use snes::{NonlinearSolver, NonlinearSystem, SolveReport};
pub use ts::{CallbackError, ImplicitSystem, Snes, StepReport, Ts};
pub use vector::{Scatter, Vector};

/// PETSC_COMM_WORLD (valid after `Petsc::init`).
pub fn comm_world() -> ffi::MPI_Comm {
    // SAFETY: a plain read of PETSc's global communicator, set by PetscInitialize.
    unsafe { ffi::PETSC_COMM_WORLD }
}

/// MPI_COMM_SELF, from rsmpi (PETSC_COMM_SELF is a C macro, not a symbol).
pub fn comm_self() -> ffi::MPI_Comm {
    // SAFETY: RSMPI_COMM_SELF is a constant handle exported by rsmpi's shim.
    unsafe { mpi::ffi::RSMPI_COMM_SELF }
}

//! The options porocontact itself reads from PETSc's options database, read
//! once, in one place (as PETSc's ts ex53 reads its own in `ProcessOptions`).
//!
//! They are read after the scene's `[solver] options` are in the database,
//! so a scene can set them as the command line can (the command line,
//! `PETSC_OPTIONS` and `-options_file` still win: the scene's options are
//! put in only where the user set nothing). Everything else PETSc reads by
//! itself in `TSSetFromOptions`.

use crate::petsc::{self, Options};

/// porocontact's own option and the PETSc options its defaults depend on.
#[derive(Debug, Clone)]
pub struct ProgramOptions {
    /// `-porocontact_predictor` (default on; `0`, `false` or `no` turn it
    /// off): Newton starts a contact step from the last step's trend
    /// (BENCHMARKS.md compares with and without).
    pub predictor: bool,
    /// `-pc_type`, if set: a direct solve (MUMPS LU) is the default only
    /// without it, and `fieldsplit` gets the block preconditioner's defaults.
    pub pc_type: Option<String>,
    /// `-ts_adapt_type` is set: adaptive stages then leave TSAdapt's type to it.
    pub ts_adapt_type: bool,
    /// `-pc_fieldsplit_schur_precondition` is set: the Schur complement is
    /// then not preconditioned by the fixed-stress matrix.
    pub schur_precondition: bool,
}

impl ProgramOptions {
    /// Read them from the options database (after `PetscInitialize` and the
    /// scene's options).
    pub fn read() -> petsc::Result<ProgramOptions> {
        Ok(ProgramOptions {
            predictor: !matches!(Options::get("-porocontact_predictor")?.as_deref(), Some("0" | "false" | "no")),
            pc_type: Options::get("-pc_type")?,
            ts_adapt_type: Options::has("-ts_adapt_type")?,
            schur_precondition: Options::has("-pc_fieldsplit_schur_precondition")?,
        })
    }
}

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
    /// `-porocontact_reuse_factor` (`condensed`, the default; `lagged`;
    /// `0`, `false` or `no` for the baseline of a new factor of the whole
    /// Jacobian at every Newton iteration): how a contact step avoids
    /// refactoring (`crate::condensation`, `petsc::reuse`).
    pub reuse_factor: ReuseFactor,
    /// `-porocontact_reuse_max_its` (default 10): a kept factor whose
    /// solve took more GMRES iterations is rebuilt.
    pub reuse_max_its: i32,
    /// The order of the time discretization of scheduled stages: 1
    /// (backward Euler, the default) or 2 (variable-step BDF2), chosen with
    /// PETSc's names `-ts_type bdf -ts_bdf_order 2` (PETSc's default order
    /// for bdf is 2). porocontact runs BDF2 itself on backward Euler's
    /// steps (`crate::assembly::Bdf2`), so that its history is the
    /// driver's: the predictor, step cuts, checkpoints and resumed runs see
    /// the same two past states.
    pub time_order: u8,
    /// `-porocontact_reuse_across_dt` (default off): keep the factor over a
    /// change of dt too (a relaxation's growing steps).
    pub reuse_across_dt: bool,
    /// `-porocontact_condensed_columns` (default on): the condensation
    /// keeps the whole columns of A⁻¹ it solves for (within its memory
    /// budget), so a condensed solve is one solve with the bulk factor;
    /// off, it solves twice (the path before, for comparison).
    pub condensed_columns: bool,
    /// `-porocontact_schur` (default on): on one rank, stages whose dt
    /// changes at every step solve the contact Jacobian through one bulk
    /// factor per dt with MUMPS's Schur complement over the contact window
    /// (`crate::condensation`); off, through a factor of the whole Jacobian
    /// kept over the step's Newton iterations (the path before).
    pub schur: bool,
}

impl ProgramOptions {
    /// Read them from the options database (after `PetscInitialize` and the
    /// scene's options).
    pub fn read() -> petsc::Result<ProgramOptions> {
        Ok(ProgramOptions {
            predictor: switch("-porocontact_predictor", true)?,
            reuse_factor: ReuseFactor::read()?,
            reuse_max_its: match Options::get("-porocontact_reuse_max_its")? {
                None => 10,
                Some(v) => v.trim().parse().ok().filter(|&n: &i32| n >= 1).ok_or_else(|| {
                    petsc::PetscError::bad_option(format!("-porocontact_reuse_max_its {v}: expected a whole number >= 1"))
                })?,
            },
            reuse_across_dt: switch("-porocontact_reuse_across_dt", false)?,
            condensed_columns: switch("-porocontact_condensed_columns", true)?,
            schur: schur_switch()?,
            time_order: time_order()?,
            pc_type: Options::get("-pc_type")?,
            ts_adapt_type: Options::has("-ts_adapt_type")?,
            schur_precondition: Options::has("-pc_fieldsplit_schur_precondition")?,
        })
    }
}

/// How a contact step's linear solves reuse a factorization.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReuseFactor {
    /// A new LU factor of the Jacobian at every Newton iteration.
    Off,
    /// The last factor preconditions GMRES while that stays cheap.
    Lagged,
    /// One factor of the contact-free bulk per dt; the contact rows through
    /// a small dense system (exact).
    Condensed,
}

impl ReuseFactor {
    fn read() -> petsc::Result<ReuseFactor> {
        const NAME: &str = "-porocontact_reuse_factor";
        Ok(match Options::get(NAME)?.as_deref().map(str::trim) {
            None | Some("" | "1" | "true" | "yes" | "condensed") => ReuseFactor::Condensed,
            Some("0" | "false" | "no") => ReuseFactor::Off,
            Some("lagged") => ReuseFactor::Lagged,
            Some(other) => {
                return Err(petsc::PetscError::bad_option(format!(
                    "{NAME} {other}: expected condensed (the default), lagged, or 0 (a new factorization at every Newton iteration)"
                )))
            }
        })
    }
}

/// 1 unless `-ts_type bdf`, then `-ts_bdf_order` (default 2), which must be
/// 1 or 2.
fn time_order() -> petsc::Result<u8> {
    if Options::get("-ts_type")?.as_deref().map(str::trim) != Some("bdf") {
        return Ok(1);
    }
    match Options::get("-ts_bdf_order")?.as_deref().map(str::trim) {
        None => Ok(2),
        Some("1") => Ok(1),
        Some("2") => Ok(2),
        Some(other) => Err(petsc::PetscError::bad_option(format!(
            "-ts_bdf_order {other}: porocontact's BDF has orders 1 (backward Euler) and 2"
        ))),
    }
}

/// `-porocontact_schur`, and the bulk factor's MUMPS options the Schur
/// path sets itself: ICNTL(19) = 0 would drop its Schur block, ICNTL(26)
/// would stop PETSc's condensation and expansion around it.
fn schur_switch() -> petsc::Result<bool> {
    for name in ["-bulk_mat_mumps_icntl_19", "-bulk_mat_mumps_icntl_26"] {
        if Options::has(name)? {
            return Err(petsc::PetscError::bad_option(format!(
                "{name}: the bulk factor's Schur complement is porocontact's to set (leave it out; -porocontact_schur 0 turns the Schur path off)"
            )));
        }
    }
    switch("-porocontact_schur", true)
}

/// An on/off option: absent gives `default`; `0`, `false`, `no` turn it off
/// and anything else (or no value) on.
fn switch(name: &str, default: bool) -> petsc::Result<bool> {
    Ok(match Options::get(name)? {
        None if !Options::has(name)? => default,
        value => !matches!(value.as_deref(), Some("0" | "false" | "no")),
    })
}

//! porocontact: a rigid circular indenter on a thick poroelastic (gel)
//! substrate in plane strain, after the ABAQUS study in the shared reference
//! paper, on PETSc (TS/SNES/KSP) and MPI.
//!
//! Module map:
//! - [`petsc`]: the thin safe layer over PETSc (the only `unsafe` code);
//! - [`config`]: what the scene, sweep and study files share (located
//!   errors, checks of values, [`config::Refused`] for refused input);
//! - [`scene`]: the TOML scene, validated into SI values;
//! - [`mesh`], [`dofs`]: the graded structured mesh, unknowns, partition;
//! - [`fe`]: shape functions and quadrature;
//! - [`physics`]: pointwise kernels (poroelastic and elastic, contact with
//!   Coulomb friction);
//! - [`assembly`]: the one assembly loop and the system TS solves;
//! - [`solver`]: PETSc option defaults and field-split wiring;
//! - [`driver`]: the time loop; [`output`]: history, fields, run.json;
//! - [`checkpoint`]: the state a stopped run resumes from;
//!   [`collective`]: how the ranks agree on failures and stop requests;
//! - [`analytic`]: reference solutions (Terzaghi, Mandel, Hertz) for verification;
//! - [`batch`]: many runs side by side, for [`sweep`] (parameter grids and
//!   the paper's figures) and [`study`] (what accuracy costs).
#![deny(unsafe_code)]

/// The error of a step that can fail in many ways (a file, PETSc, a refused
/// input): callers that care about the kind downcast it (e.g. to
/// [`collective::Shared`] or [`config::Refused`]).
pub type Error = Box<dyn std::error::Error>;


pub mod analytic;
pub mod assembly;
pub mod batch;
pub mod checkpoint;
pub mod cli;
pub mod collective;
pub mod condensation;
pub mod config;
pub mod dofs;
pub mod driver;
pub mod fe;
pub mod mesh;
pub mod options;
pub mod output;
#[allow(unsafe_code)]
pub mod petsc;
pub mod physics;
pub mod postprocess;
pub mod scene;
pub mod solver;
pub mod study;
pub mod sweep;
pub mod transfer;
pub mod verification;

//! Assembly: the one loop over this rank's elements that builds the residual,
//! the Jacobian (as COO values) and the reaction forces, and the system that
//! TS solves.
//!
//! Each element's local values are gathered from the global vectors through a
//! scatter of the unknowns the rank's elements touch (owned or not); results
//! go back with global indices (PETSc communicates entries owned by other
//! ranks). Eliminated unknowns have index -1 and are dropped by PETSc.
//!
//! One concern per file:
//! - `discretization`: the tables the scene and the partition fix
//!   (element dofs, the gather list, the contact nodes);
//! - `layout`: where the Jacobian's COO entries and the residual's
//!   entries go, in the order the assembly fills them;
//! - `element_loop`: the loop over the elements;
//! - `contact_rows`: the contact nodes' rows (force, complementarity,
//!   force control, a sealed contact's drainage);
//! - `loads`: the traction sides' nodal forces;
//! - `fixed_stress`: the pressure Schur complement's preconditioning matrix;
//! - `petsc_adapter`: the system TS and SNES solve;
//! - `bdf2`: the second-order rate on backward Euler's step.

mod bdf2;
mod contact_rows;
mod discretization;
mod element_loop;
mod fixed_stress;
pub mod layout;
mod loads;
mod petsc_adapter;

pub use bdf2::Bdf2;
pub use contact_rows::ContactState;
pub use discretization::{ContactNode, Discretization, Frame, SurfaceWeights};
pub use element_loop::Targets;
pub use layout::CooLayout;
pub use petsc_adapter::Simulation;

/// Sum of internal forces at eliminated displacement dofs, per side and
/// component (this rank's elements only; sum over ranks for the total).
pub type Reactions = [[f64; 3]; 6];

//! What a run leaves in its output folder: `run.json`, `history.csv`,
//! `fields.pvd` with `fields/step_NNNNN.vtu|pvtu`.

pub mod atomic;
pub mod fields;
pub mod history;
pub mod svg;
pub mod vtk;

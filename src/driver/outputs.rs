//! The outputs of a run: history.csv, the contact profiles, the fields
//! (fields.pvd), the checkpoint and run.json.
//!
//! [`Outputs::record`] writes one converged state (a history row, its
//! contact profile and fields): the time loop calls it after every accepted
//! step, and a steady solve would call it once, with step 1.

use std::path::{Path, PathBuf};

use super::measures::{Measures, StepInfo};
use super::run_json::RunJson;
use super::setup::RunContext;
use super::steady::Steady;
use super::{outcome, Error};
use crate::checkpoint;
use crate::collective::Shared;
use crate::output::fields::FieldWriter;
use crate::output::history::History;
use crate::output::atomic::write_atomically;
use crate::petsc::{self, Scatter, Vector};
use crate::verification::Reference;

/// Where a run is in its schedule, as the checkpoint stores it (besides the
/// solution): see [`checkpoint::State`] for each field.
pub struct Position<'v> {
    pub stage: usize,
    pub stage_steps: usize,
    pub targets: Vec<f64>,
    pub previous_time: Option<f64>,
    pub last_dt: Option<f64>,
    /// The solution before the last one, where the resume needs it.
    pub previous: Option<&'v Vector>,
}

pub struct Outputs<'a> {
    out: PathBuf,
    rank: usize,
    history: History,
    fields: FieldWriter,
    pub run_json: RunJson<'a>,
    reference: Option<Reference>,
    /// Rank 0 gathers the whole solution, in node order, for the checkpoint.
    checkpoint_gather: Scatter,
}

impl<'a> Outputs<'a> {
    /// Make the output folders (rank 0) and the writers; a resumed run
    /// continues its history (refused, exit code 2, if the folder does not
    /// hold this scene's history of the checkpoint's steps).
    pub fn new(ctx: &RunContext<'a>, petsc_version: &str, resumed: Option<&checkpoint::State>) -> Result<Outputs<'a>, Error> {
        let (scene, out, rank) = (ctx.scene, ctx.out, ctx.rank);
        // only now: a bad scene never gets this far
        ctx.agreement.check(if rank == 0 { make_folders(out, scene.indenter.is_some()) } else { Ok(()) }, 0)?;
        let mut fields = FieldWriter::new(out, &ctx.sim.borrow())?;
        let columns = Measures::columns(scene);
        let history_path = out.join("history.csv");
        let history = match (resumed, rank) {
            (Some(state), 0) => History::resume(history_path, &columns, state.step).map_err(|e| Shared::error(2, e)),
            _ => Ok(History::new(history_path, &columns)),
        };
        ctx.agreement.check(outcome(&history), 0)?;
        let Ok(history) = history else { unreachable!("the ranks agreed that none failed") };
        if let Some(state) = resumed {
            fields.resume(state.outputs.clone());
        }
        Ok(Outputs {
            out: out.to_path_buf(),
            rank,
            history,
            fields,
            run_json: RunJson {
                path: out.join("run.json"),
                scene,
                counts: ctx.counts.clone(),
                petsc_version: petsc_version.to_string(),
                ranks: ctx.size,
                options: ctx.applied.clone(),
            },
            reference: Reference::from_scene(scene),
            checkpoint_gather: Scatter::new(&ctx.u, if rank == 0 { &ctx.node_order } else { &[] })?,
        })
    }

    /// The first outputs: the header-only history (or the kept rows of a
    /// resumed run), run.json saying "running", and on a fresh run the
    /// fields of the initial state.
    pub fn start(&mut self, ctx: &mut RunContext, resumed_at: Option<usize>) -> Result<(), Error> {
        self.announce(ctx, resumed_at)?;
        if resumed_at.is_none() {
            let pieces = self.fields.write_pieces(0, 0.0, &mut ctx.sim.borrow_mut(), &ctx.u);
            ctx.agreement.check(pieces, 0)?;
            ctx.agreement.check(self.fields.write_index(&self.out).map_err(Error::from), 0)?;
        }
        Ok(())
    }

    /// The header-only history (or a resumed run's kept rows) and run.json
    /// saying "running": the start of every run (a steady solve writes no
    /// initial state: its one state is the solution).
    pub fn announce(&mut self, ctx: &mut RunContext, resumed_at: Option<usize>) -> Result<(), Error> {
        let first = if self.rank == 0 {
            let (status, step) = match resumed_at {
                Some(step) => (format!("running (resumed at step {step})"), step),
                None => ("running".into(), 0),
            };
            self.history.flush().map_err(Error::from).and_then(|_| self.run_json.write(&status, step, ctx.start.elapsed().as_secs_f64()))
        } else {
            Ok(())
        };
        ctx.agreement.check(first, 0).map(|_| ())
    }

    /// Measure the converged state in `ctx.u` (collective).
    pub fn measure(&self, ctx: &mut RunContext, step: StepInfo) -> Result<Measures, Error> {
        Measures::measure(&mut ctx.sim.borrow_mut(), &ctx.u, step, self.reference.as_ref(), ctx.world)
    }

    /// Write a measured state: its history row, and with `with_fields` its
    /// contact profile and fields. `io` is this rank's outcome so far
    /// (a failure skips this rank's remaining writes, so that nothing gets
    /// ahead of the history). Every rank's writes are on disk, or a rank
    /// says why not, before rank 0 indexes the fields; returns the outcome
    /// of the index, for the caller to agree on (with the checkpoint's, in
    /// the time loop).
    pub fn write(&mut self, ctx: &mut RunContext, measures: &Measures, with_fields: bool, mut io: Result<(), Error>) -> Result<Result<(), Error>, Error> {
        let step = measures.step.step;
        if self.rank == 0 && io.is_ok() {
            if let (Some(contact), true) = (&measures.contact, with_fields) {
                io = write_atomically(&self.out.join(format!("contact/step_{step:05}.csv")), contact.profile.as_bytes())
                    .map_err(|e| format!("cannot write the contact profile: {e}").into());
            }
        }
        if self.rank == 0 && io.is_ok() {
            let mut row = self.history.row();
            measures.record(&mut row);
            io = self.history.push(&row).map_err(|e| format!("cannot write the history: {e}").into());
        }
        if with_fields {
            // TS updates `u` (the vector given to TSSetSolution) in place
            io = io.and(self.fields.write_pieces(step, measures.step.time, &mut ctx.sim.borrow_mut(), &ctx.u));
        }
        ctx.agreement.check(io, 0)?;
        Ok(if with_fields { self.fields.write_index(&self.out).map_err(Error::from) } else { Ok(()) })
    }

    /// Measure and write one converged state, and agree that it is written:
    /// for a solve that records a single state (a steady solve: step 1).
    pub fn record(&mut self, ctx: &mut RunContext, step: StepInfo, with_fields: bool) -> Result<Measures, Error> {
        let measures = self.measure(ctx, step)?;
        let index = self.write(ctx, &measures, with_fields, Ok(()))?;
        ctx.agreement.check(index, 0)?;
        Ok(measures)
    }

    /// Write the checkpoint of the state just recorded (rank 0, unless `io`
    /// already failed), then agree on `io` and on stop requests: returns the
    /// signal number to stop by (0: none).
    pub fn checkpoint(&mut self, ctx: &mut RunContext, step: &StepInfo, position: Position, steady: &Steady, mut io: Result<(), Error>) -> Result<i32, Error> {
        let mut values = self.checkpoint_gather.gather(&ctx.u)?.to_vec();
        if let Some(previous) = position.previous {
            values.extend_from_slice(&self.checkpoint_gather.gather(previous)?);
        }
        if self.rank == 0 && io.is_ok() {
            let state = checkpoint::State {
                scene_hash: checkpoint::scene_hash(ctx.scene),
                ranks: ctx.size,
                step: step.step,
                time: step.time,
                stage: position.stage,
                stage_steps: position.stage_steps,
                targets: position.targets,
                time_step: ctx.ts.time_step()?,
                steady_samples: steady.samples(),
                steady_state: steady.state.clone(),
                outputs: self.fields.entries().to_vec(),
                wall_seconds: ctx.start.elapsed().as_secs_f64(),
                previous_time: position.previous_time,
                last_dt: position.last_dt,
                n_values: values.len(),
            };
            io = checkpoint::write(&checkpoint::path(&self.out), &state, &values).map_err(|e| format!("cannot write the checkpoint: {e}").into());
        }
        drop(values);
        ctx.agreement.check(io, petsc::signals::pending())
    }
}

/// The output folders, made by rank 0.
fn make_folders(out: &Path, contact: bool) -> Result<(), Error> {
    let mut dirs = vec![out.to_path_buf(), out.join("fields"), out.join("checkpoint")];
    if contact {
        dirs.push(out.join("contact"));
    }
    for d in dirs {
        std::fs::create_dir_all(&d).map_err(|e| format!("cannot create the output folder {}: {e}", d.display()))?;
    }
    Ok(())
}

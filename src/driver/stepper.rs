//! The transient schedule: the scene's stages, each with scheduled steps
//! (a stack of target times; a step whose Newton solve fails is retried as
//! two halves, up to [`MAX_CUTS`] times in a row) or adaptive ones (TSAdapt
//! picks them, and retries a failed solve with a smaller step itself).
//!
//! Each step: [`Stepper::next_step`] says whether there is one (starting
//! the next stage when the last one is done); [`Stepper::solve`] predicts
//! Newton's start, takes the step, cuts and retries it if it fails, and
//! accepts it.

use super::hooks::Hooks;
use super::measures::StepInfo;
use super::outputs::Position;
use super::progress;
use super::setup::{load_node_ordered, Resume, RunContext};
use super::Error;
use crate::assembly::Bdf2;
use crate::petsc::{self, StepReport, Vector};

/// Consecutive halvings of a scheduled step before a run gives up.
pub const MAX_CUTS: usize = 10;

/// The largest step growth over the last step that keeps the last step's
/// trend (the predictor, BDF2's second past state): 2, with room for the
/// rounding of step times, so that a step scheduled at exactly twice the
/// last (after halves) is not taken as a larger one. The room covers
/// t/dt up to 1e9 (the ratio's rounding is about 2e-16 t/dt); BDF2 is
/// zero-stable up to 1 + √2.
const MAX_STEP_RATIO: f64 = 2.0 * (1.0 + 1e-6);

/// An accepted step.
pub struct Accepted {
    pub info: StepInfo,
    /// The last step of the last stage.
    pub last: bool,
}

pub struct Stepper {
    hooks: Hooks,
    /// The scene has an indenter (the predictor is for contact steps).
    contact: bool,
    /// Breakpoints of the loading programs, where the last step's trend
    /// says nothing about the next.
    kinks: Vec<f64>,
    n_stages: usize,
    /// The stage in progress, and whether its TS settings are made.
    stage: usize,
    stage_started: bool,
    /// The stage's step end times (None: an adaptive stage).
    planned: Option<Vec<f64>>,
    /// Scheduled stage: the step end times still to reach, last first.
    targets: Vec<f64>,
    /// Steps accepted in the stage, and halvings of the step in progress.
    stage_steps: usize,
    cuts: usize,
    /// Accepted steps so far, and the time of the last one.
    pub step: usize,
    pub t_prev: f64,
    /// TS's iteration counters after the last accepted step.
    iterations_before: (usize, usize),
    /// The size of the last scheduled step (the predictor's h).
    last_dt: Option<f64>,
    /// The solution before the step in progress.
    u_prev: Vector,
    /// BDF2's U_(n-1) for the step in progress (gathered), kept over cuts.
    bdf2_previous: Option<Vec<f64>>,
    /// The checkpoint a resumed run continues from, until its stage starts.
    resume: Option<Resume>,
}

impl Stepper {
    pub fn new(ctx: &RunContext, hooks: Hooks, resume: Option<Resume>) -> Result<Stepper, Error> {
        let scene = ctx.scene;
        // The predictor of contact steps: Newton starts from the last step's
        // trend, u_n + (dt/dt_(n-1)) (u_n - u_(n-1)), instead of u_n. With the
        // contact set moving steadily (sliding, relaxation) this halves the
        // Newton iterations and so the factorizations (BENCHMARKS.md). It is
        // skipped where the trend says nothing: in adaptive stages (TSAdapt
        // picks dt inside TS), after a kink of the loading programs, when the
        // step grows more than twice, and on a retry after a failed step.
        let kinks = scene.indenter.as_ref().map(|ind| ind.depth.breakpoints().chain(ind.shear.breakpoints()).collect()).unwrap_or_default();
        let state = resume.as_ref().map(|r| &r.state);
        Ok(Stepper {
            hooks,
            contact: scene.indenter.is_some(),
            kinks,
            n_stages: scene.stages.len(),
            stage: state.map_or(0, |s| s.stage),
            stage_started: false,
            planned: None,
            targets: Vec::new(),
            stage_steps: 0,
            cuts: 0,
            step: state.map_or(0, |s| s.step),
            t_prev: state.map_or(0.0, |s| s.time),
            iterations_before: (0, 0),
            last_dt: None,
            u_prev: ctx.u.duplicate()?,
            bdf2_previous: None,
            resume,
        })
    }

    /// Is there another step? Starts the next stage when the one in
    /// progress is done; false after the last stage. An adaptive stage that
    /// used up its steps before its end is a failure.
    pub fn next_step(&mut self, ctx: &mut RunContext) -> Result<bool, Error> {
        loop {
            if !self.stage_started {
                if self.stage >= self.n_stages {
                    return Ok(false);
                }
                self.begin_stage(ctx)?;
            }
            let i = self.stage;
            let stage = &ctx.scene.stages[i];
            let more = match &self.planned {
                Some(_) => !self.targets.is_empty(),
                None if self.t_prev >= stage.until * (1.0 - 1e-12) => false,
                None if self.stage_steps == stage.steps => {
                    return Err(format!(
                        "adaptive stage {i} stopped at t = {:.6e} s after its {} steps, before reaching {:.6e} s: raise time.stage[{i}].steps or the tolerance",
                        self.t_prev, stage.steps, stage.until
                    )
                    .into());
                }
                None => true,
            };
            if more {
                return Ok(true);
            }
            self.stage += 1;
            self.stage_started = false;
        }
    }

    /// TS's settings for the stage, its step schedule, and where a resumed
    /// run picks it up.
    fn begin_stage(&mut self, ctx: &mut RunContext) -> Result<(), Error> {
        let i = self.stage;
        let stage = &ctx.scene.stages[i];
        // only the first stage of a resumed run starts from the checkpoint
        let resuming = self.resume.take();
        self.planned = ctx.scene.stage_times(i);
        ctx.ts.set_max_time(stage.until)?;
        if let Some(c) = &ctx.sim.borrow().condensation {
            // condense where the bulk factor and its columns serve many
            // steps: a stage of equal steps; a geometric or adaptive stage
            // changes dt at every step, and there the columns would serve
            // one step (the Schur path, or the Jacobian's own factor)
            c.borrow_mut().set_stage(matches!(stage.spacing, crate::scene::Spacing::Uniform));
        }
        match &self.planned {
            Some(_) => {
                ctx.ts.set_adapt_type("none")?;
                ctx.ts.set_max_snes_failures(1)?;
            }
            None => {
                if !ctx.options.ts_adapt_type {
                    ctx.ts.set_adapt_type("basic")?;
                }
                // unknowns are displacements (m) and p/G: the absolute part of
                // the error weight is the tolerance times 1 µm
                let tol = stage.tolerance.unwrap_or(1e-3);
                ctx.ts.set_relative_tolerance(tol, tol * 1e-6)?;
                // a failed solve makes TSAdapt retry with a smaller step
                ctx.ts.set_max_snes_failures(MAX_CUTS as i32)?;
                match &resuming {
                    Some(r) if r.state.previous_time.is_some() => self.repeat_last_step(ctx, r)?,
                    Some(r) => ctx.ts.set_time_step(r.state.time_step)?,
                    None => ctx.ts.set_time_step(stage.first_step.unwrap_or(stage.until - self.t_prev))?,
                }
            }
        }
        if let Some(r) = &resuming {
            if r.state.last_dt.is_some() {
                load_node_ordered(&mut self.u_prev, &ctx.node_order, &r.previous)?;
                self.last_dt = r.state.last_dt;
            }
        }
        self.targets = match &resuming {
            Some(r) => r.state.targets.clone(),
            None => self.planned.iter().flatten().rev().copied().collect(),
        };
        self.cuts = 0;
        self.stage_steps = resuming.as_ref().map_or(0, |r| r.state.stage_steps);
        self.stage_started = true;
        Ok(())
    }

    /// TSAdapt's next step depends on the last two solutions, which only TS
    /// holds: take the last step again from the one before it (the same
    /// solve), then put the stored solution back.
    fn repeat_last_step(&mut self, ctx: &mut RunContext, r: &Resume) -> Result<(), Error> {
        let s = &r.state;
        let t0 = s.previous_time.expect("checked");
        ctx.load_solution(&r.previous)?;
        ctx.ts.set_time(t0)?;
        ctx.ts.set_time_step(s.time - t0)?;
        ctx.sim.borrow_mut().set_step_start(&ctx.u)?;
        let report = ctx.ts.step()?;
        if !report.converged {
            return Err(format!("resuming: the repeat of step {} failed: {}, {}", s.step, report.ts_reason, report.snes_reason).into());
        }
        ctx.load_solution(&r.last)?;
        ctx.ts.set_time(s.time)?;
        ctx.ts.set_time_step(s.time_step)?;
        self.iterations_before = ctx.ts.iteration_counts()?;
        Ok(())
    }

    /// Take the next step: predict Newton's start, solve, and if a
    /// scheduled step fails, go back and retry it as two halves.
    pub fn solve(&mut self, ctx: &mut RunContext) -> Result<Accepted, Error> {
        loop {
            if let Some(&target) = self.targets.last().filter(|_| self.planned.is_some()) {
                ctx.ts.set_time_step(target - self.t_prev)?;
            }
            self.fire_hooks(ctx);
            self.predict(ctx)?;
            let mut report = ctx.ts.step()?;
            ctx.sim.borrow_mut().inject_nan = false;
            if self.planned.is_some() && self.hooks.reject_step == Some(self.step + 1) && self.cuts == 0 && report.converged {
                report.converged = false;
                report.snes_reason = "rejected by POROCONTACT_REJECT_STEP (test hook)".into();
            }
            let t = match &self.planned {
                Some(_) => *self.targets.last().unwrap(),
                None => ctx.ts.time()?,
            };
            let dt = t - self.t_prev;
            if report.converged {
                return self.accept(ctx, t, dt);
            }
            let why = format!(
                "step {} (t = {t:.6e} s, dt = {dt:.3e} s) failed: {}, {}, {}{}",
                self.step + 1,
                report.ts_reason,
                report.snes_reason,
                report.ksp_reason,
                report.callback_error.as_ref().map(|e| format!(": {e}")).unwrap_or_default()
            );
            if !self.can_cut(&report) {
                return Err(why.into());
            }
            self.cut(ctx, dt, &why)?;
        }
    }

    /// The test hooks of the step about to be taken.
    fn fire_hooks(&self, ctx: &RunContext) {
        let (rank, next) = (ctx.rank, self.step + 1);
        if self.hooks.stop_in_step == Some(next) && rank == 0 && self.cuts == 0 {
            petsc::signals::raise(petsc::signals::SIGTERM);
        }
        if self.hooks.abort == Some((rank, next)) {
            eprintln!("porocontact: rank {rank}: POROCONTACT_INJECT_ABORT: this rank dies in step {next} (test hook)");
            std::process::abort();
        }
        ctx.sim.borrow_mut().inject_nan = self.hooks.nan == Some((rank, next));
    }

    /// Newton's start: the last step's trend where it says something (see
    /// `new`), else the last solution; and the step's start state.
    fn predict(&mut self, ctx: &mut RunContext) -> Result<(), Error> {
        let t_prev = self.t_prev;
        let kink = self.kinks.iter().any(|&k| (k - t_prev).abs() <= 1e-9 * k.abs().max(1e-3));
        // the last step's size, where a step of the stage follows one
        let trend = match (&self.planned, self.last_dt, self.targets.last()) {
            (Some(_), Some(h), Some(&target)) if !kink => Some((h, (target - t_prev) / h)),
            _ => None,
        };
        let guess = trend.filter(|&(_, ratio)| self.contact && self.cuts == 0 && ctx.options.predictor && ratio <= MAX_STEP_RATIO).map(|(_, ratio)| ratio);
        self.set_bdf2(ctx, trend)?;
        {
            let mut s = ctx.sim.borrow_mut();
            if guess.is_some() && s.guess_increment.is_none() {
                s.guess_increment = Some(ctx.u.duplicate()?);
            }
            if let Some(d) = s.guess_increment.as_mut() {
                match guess {
                    Some(ratio) => {
                        d.copy_from(&ctx.u)?;
                        d.axpy(-1.0, &self.u_prev)?;
                        d.scale(ratio)?;
                    }
                    None => d.set_all(0.0)?,
                }
            }
        }
        self.u_prev.copy_from(&ctx.u)?;
        ctx.sim.borrow_mut().set_step_start(&ctx.u)?;
        Ok(())
    }

    /// BDF2 for this attempt where the scene asks for it and the last step
    /// of the stage is a valid second past state: not after a kink of the
    /// loading programs (the rate jumps there; the step after it is
    /// backward Euler's, as at a start), and not for a step more than
    /// twice the last (variable-step BDF2 is zero-stable for ω < 1 + √2).
    /// A cut retry keeps U_(n-1) and dt_(n-1); ω is the cut step's.
    fn set_bdf2(&mut self, ctx: &mut RunContext, trend: Option<(f64, f64)>) -> Result<(), Error> {
        if ctx.options.time_order < 2 {
            return Ok(());
        }
        if self.cuts == 0 {
            // u_prev is still the last step's start, U_(n-1)
            self.bdf2_previous = match self.last_dt {
                Some(_) => Some(ctx.sim.borrow_mut().gather(&self.u_prev)?),
                None => None,
            };
        }
        let bdf2 = match (trend, &self.bdf2_previous) {
            (Some((h, ratio)), Some(previous)) if ratio <= MAX_STEP_RATIO => Some(Bdf2 { previous_dt: h, previous: previous.clone() }),
            _ => None,
        };
        ctx.sim.borrow_mut().bdf2 = bdf2;
        Ok(())
    }

    /// A scheduled step whose solve failed (not a callback: a NaN or a
    /// failed rank is not cured by a smaller step) is cut, MAX_CUTS times
    /// in a row at most.
    fn can_cut(&self, report: &StepReport) -> bool {
        self.planned.is_some() && report.callback_error.is_none() && self.cuts < MAX_CUTS
    }

    /// Back to the last accepted state, and try half the step.
    fn cut(&mut self, ctx: &mut RunContext, dt: f64, why: &str) -> Result<(), Error> {
        ctx.u.copy_from(&self.u_prev)?;
        ctx.ts.set_time(self.t_prev)?;
        ctx.ts.clear_failure()?;
        // the failed solve may have left a factor of a Jacobian far from the
        // retried step's
        ctx.ts.invalidate_factor();
        self.cuts += 1;
        self.targets.push(self.t_prev + 0.5 * dt);
        if ctx.rank == 0 {
            progress::message(&format!(
                "porocontact: {why}; retrying with dt = {:.3e} s (cut {} of at most {MAX_CUTS})",
                0.5 * dt,
                self.cuts
            ));
        }
        Ok(())
    }

    /// The step to time t is done: count it, and check its solution.
    fn accept(&mut self, ctx: &mut RunContext, t: f64, dt: f64) -> Result<Accepted, Error> {
        self.cuts = 0;
        self.targets.pop();
        self.step += 1;
        self.last_dt = self.planned.is_some().then_some(dt);
        // a NaN that got past the residual check (from the linear solver,
        // say) ends the run here, not in the outputs
        let norm = ctx.u.norm2()?;
        if !norm.is_finite() {
            return Err(format!("step {} (t = {t:.6e} s) gave a non-finite solution (2-norm {norm})", self.step).into());
        }
        let (newton, linear) = ctx.ts.iteration_counts()?;
        let info = StepInfo {
            step: self.step,
            time: t,
            dt,
            newton_iterations: newton - self.iterations_before.0,
            linear_iterations: linear - self.iterations_before.1,
            wall_seconds: ctx.start.elapsed().as_secs_f64(),
        };
        self.iterations_before = (newton, linear);
        self.stage_steps += 1;
        self.t_prev = t;
        let stage = &ctx.scene.stages[self.stage];
        let stage_done = match &self.planned {
            Some(_) => self.targets.is_empty(),
            None => t >= stage.until * (1.0 - 1e-12),
        };
        Ok(Accepted { info, last: self.stage + 1 == self.n_stages && stage_done })
    }

    /// POROCONTACT_INJECT_FAILURE: this rank's outputs of the step fail.
    pub fn injected_failure(&self, rank: usize) -> Result<(), Error> {
        match self.hooks.failure == Some((rank, self.step)) {
            true => Err(format!("POROCONTACT_INJECT_FAILURE: the outputs of step {} fail on this rank (test hook)", self.step).into()),
            false => Ok(()),
        }
    }

    /// Where the run is, for the checkpoint of the step just accepted (of
    /// size dt). An adaptive stage also keeps the solution before (see the
    /// resume), and so does a contact scene's scheduled stage (the predictor).
    pub fn position(&self, dt: f64) -> Position<'_> {
        let predictor_state = self.planned.is_some() && self.contact;
        Position {
            stage: self.stage,
            stage_steps: self.stage_steps,
            targets: self.targets.clone(),
            previous_time: self.planned.is_none().then_some(self.t_prev - dt),
            last_dt: self.last_dt.filter(|_| predictor_state),
            previous: (self.planned.is_none() || predictor_state).then_some(&self.u_prev),
        }
    }
}

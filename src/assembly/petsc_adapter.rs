//! The system as PETSc's solvers see it: `ImplicitSystem` for TS (the
//! transient run, F(t, U, U_t) and its Jacobian at TS's shift) and
//! `NonlinearSystem` for SNES (steady sliding in the indenter's frame).
//! It gathers the state, runs the assembly, hands the values to PETSc's
//! vectors and matrices, and the Jacobian to the contact condensation.

use std::cell::RefCell;
use std::rc::Rc;

use super::{Bdf2, Discretization, Frame, Reactions, Targets};
use crate::collective::Agreement;
use crate::condensation::ContactCondensation;
use crate::petsc::{self, CallbackError, ImplicitSystem, Mat, NonlinearSystem, Scatter, Vector};

/// The poroelastic (or elastic) system as TS sees it.
pub struct Simulation {
    pub disc: Discretization,
    scatter: Scatter,
    scatter_t: Scatter,
    /// (dt, shift) of the Jacobian now in the matrix: the operator is
    /// linear, so an unchanged pair means an unchanged matrix, and skipping
    /// the assembly lets PETSc keep the factorization.
    assembled: Option<(f64, f64)>,
    res_buf: Vec<f64>,
    jac_buf: Vec<f64>,
    res_indices: Vec<i32>,
    /// Gathered state at the start of the current step (friction).
    u_old: Vec<f64>,
    /// No contact: the operator is linear (the Jacobian depends on dt and
    /// the shift only).
    linear: bool,
    /// Number of Jacobian assemblies (for reports).
    pub jacobian_assemblies: usize,
    /// The fixed-stress preconditioning matrix of the pressure Schur
    /// complement (poroelastic scenes), refreshed with the Jacobian.
    pub schur_pre: Option<Mat>,
    /// Where the ranks agree on a failed evaluation (see `residual`).
    agreement: Rc<Agreement>,
    /// Test hook (POROCONTACT_INJECT_NAN): put a NaN into this rank's
    /// residual, as a bad value in one rank's assembly would.
    pub inject_nan: bool,
    /// The contact condensation that solves with this Jacobian, if the run
    /// uses one: it gets the bulk at a new dt and the contact blocks at
    /// every Jacobian evaluation.
    pub condensation: Option<Rc<RefCell<ContactCondensation>>>,
    /// The condensation holds the bulk of the element entries in `jac_buf`.
    condensed_bulk_current: bool,
    /// Nothing reads the Jacobian matrix itself while the condensation
    /// takes it in blocks (a `preonly` KSP on the condensation's shell PC,
    /// the `basic` line search of `newtonls`): its assembly is then skipped.
    pub matrix_unread_when_condensed: bool,
    /// The bulk's values at the contact entries (`CooLayout::contact_bulk_values`,
    /// fixed for the run).
    bulk_contact: Vec<f64>,
    /// The second past state of a BDF2 step (None: backward Euler).
    pub bdf2: Option<Bdf2>,
    /// Added to Newton's initial guess (the last solution) at the next step:
    /// the driver's predictor, u_n + (dt/dt_(n-1)) (u_n - u_(n-1)).
    pub guess_increment: Option<Vector>,
}

impl Simulation {
    pub fn new(disc: Discretization, template: &Vector, agreement: Rc<Agreement>) -> petsc::Result<Simulation> {
        let scatter = Scatter::new(template, &disc.gathered)?;
        let scatter_t = Scatter::new(template, &disc.gathered)?;
        let schur_pre = if disc.with_pressure {
            let (rows, cols) = disc.schur_pre_pattern();
            let mut m = Mat::new_aij_coo(petsc::comm_world(), disc.n_owned_pressure, &rows, &cols)?;
            m.set_name("fixed_stress_schur_pre")?;
            Some(m)
        } else {
            None
        };
        // a global property: the Jacobian assembly is collective
        let linear = disc.dofs.n_contact == 0;
        let res_indices = disc.layout.residual_indices(&disc);
        Ok(Simulation {
            agreement,
            inject_nan: false,
            condensation: None,
            condensed_bulk_current: false,
            matrix_unread_when_condensed: false,
            bulk_contact: disc.layout.contact_bulk_values(),
            bdf2: None,
            guess_increment: None,
            u_old: Vec::new(),
            schur_pre,
            linear,
            res_indices,
            disc,
            scatter,
            scatter_t,
            assembled: None,
            res_buf: Vec::new(),
            jac_buf: Vec::new(),
            jacobian_assemblies: 0,
        })
    }

    /// Remember the state a step starts from (the slip increment is
    /// measured from it).
    pub fn set_step_start(&mut self, u: &Vector) -> petsc::Result<()> {
        self.u_old = self.scatter.gather(u)?.to_vec();
        Ok(())
    }

    /// The gathered start-of-step state.
    pub fn step_start(&self) -> &[f64] {
        &self.u_old
    }

    /// Gathered local values of a global vector (for output and probes).
    pub fn gather(&mut self, v: &Vector) -> petsc::Result<Vec<f64>> {
        Ok(self.scatter.gather(v)?.to_vec())
    }

    /// Reactions of this rank's elements at state u (sum over ranks for the total).
    pub fn reactions(&mut self, u: &Vector) -> petsc::Result<Reactions> {
        let ug = self.scatter.gather(u)?.to_vec();
        let zeros = vec![0.0; ug.len()];
        let mut reac = [[0.0; 3]; 6];
        // u_t only enters the pressure rows, which carry no reactions
        self.disc.assemble(
            0.0,
            1.0,
            0.0,
            &ug,
            &zeros,
            &[],
            Targets {
                residual: None,
                jacobian: None,
                reactions: Some(&mut reac),
            },
        );
        Ok(reac)
    }
}

fn check_finite(values: &[f64], what: &str) -> Result<(), CallbackError> {
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(format!("{what} has a non-finite entry ({}) at local position {i}", values[i]).into());
    }
    Ok(())
}

impl ImplicitSystem for Simulation {
    fn initial_guess(&mut self, x: &mut Vector) -> Result<(), CallbackError> {
        if let Some(d) = &self.guess_increment {
            x.axpy(1.0, d)?;
        }
        self.disc.seed_depth(x)?;
        Ok(())
    }

    fn residual(&mut self, t: f64, dt: f64, u: &Vector, u_t: &Vector, f: &mut Vector) -> Result<(), CallbackError> {
        let ug = self.scatter.gather(u)?.to_vec();
        let mut utg = self.scatter_t.gather(u_t)?.to_vec();
        if let Some(b) = &self.bdf2 {
            b.rate(dt, &self.u_old, &mut utg);
        }
        self.residual_at(t, dt, &ug, &utg, f)
    }

    fn jacobian(
        &mut self,
        t: f64,
        dt: f64,
        u: &Vector,
        _u_t: &Vector,
        shift: f64,
        jac: &mut Mat,
    ) -> Result<(), CallbackError> {
        let shift = self.bdf2.as_ref().map_or(shift, |b| b.shift_factor(dt) * shift);
        self.jacobian_at(t, dt, shift, u, jac)
    }
}

/// The evaluations both solvers share: TS's F(t, U, U_t) and, in the
/// comoving frame, SNES's F(U) (the rate term is then a function of U).
impl Simulation {
    fn residual_at(&mut self, t: f64, dt: f64, ug: &[f64], utg: &[f64], f: &mut Vector) -> Result<(), CallbackError> {
        let mut res = std::mem::take(&mut self.res_buf);
        self.disc.assemble(
            t,
            dt,
            0.0,
            ug,
            utg,
            &self.u_old,
            Targets {
                residual: Some(&mut res),
                jacobian: None,
                reactions: None,
            },
        );
        if self.inject_nan {
            if let Some(r) = res.first_mut() {
                *r = f64::NAN;
            }
        }
        // A bad value on one rank fails the evaluation on every rank, with
        // that rank's message: the others would otherwise go on into the
        // vector assembly below and wait there for it.
        self.agreement.check(check_finite(&res, "the residual"), 0)?;
        f.set_all(0.0)?;
        f.set_values(&self.res_indices, &res, true)?;
        self.res_buf = res;
        // external loads: tractions, and the plate's force (added once, by rank 0)
        let loads = self.disc.traction_loads(t);
        let (idx, vals): (Vec<i32>, Vec<f64>) = loads.iter().map(|&(g, v)| (g, -v)).unzip();
        f.set_values(&idx, &vals, true)?;
        if let (Some((index, _)), Some((_, force))) = (self.disc.dofs.plate, self.disc.scene.boundary.plate()) {
            if self.disc.dofs.rank == 0 {
                f.set_values(&[index], &[-force.value(t)], true)?;
            }
        }
        // force control: R_d = F_n - F(t), the F_n part from the contact nodes
        if let (Some((index, _)), Some(force)) = (self.disc.depth_unknown, self.disc.scene.indenter.as_ref().and_then(|i| i.force.as_ref())) {
            if self.disc.dofs.rank == 0 {
                f.set_values(&[index], &[-force.value(t)], true)?;
            }
        }
        f.assemble()?;
        Ok(())
    }

    fn jacobian_at(&mut self, t: f64, dt: f64, shift: f64, u: &Vector, jac: &mut Mat) -> Result<(), CallbackError> {
        if self.linear && self.bulk_assembled_at(dt, shift) {
            return Ok(());
        }
        // the element part is linear; only the contact rows need the state
        let ug = if self.linear { Vec::new() } else { self.scatter.gather(u)?.to_vec() };
        let mut vals = std::mem::take(&mut self.jac_buf);
        let bulk_unchanged = self.bulk_assembled_at(dt, shift) && vals.len() >= self.disc.layout.element_len();
        if bulk_unchanged {
            // the same dt and shift: the element entries of the last
            // assembly stand, only the contact entries are new
            vals.truncate(self.disc.layout.element_len());
            self.disc.assemble_contact(t, dt, &ug, &self.u_old, None, Some(&mut vals));
        } else {
            self.disc.assemble(
                t,
                dt,
                shift,
                &ug,
                &[],
                &self.u_old,
                Targets {
                    residual: None,
                    jacobian: Some(&mut vals),
                    reactions: None,
                },
            );
        }
        // the element entries kept from the last assembly were checked then
        let fresh = if bulk_unchanged { self.disc.layout.element_len() } else { 0 };
        self.agreement.check(check_finite(&vals[fresh..], "the Jacobian"), 0)?;
        let in_blocks = self.condensation.as_ref().is_some_and(|c| c.borrow().takes_blocks());
        if !(in_blocks && self.matrix_unread_when_condensed) {
            jac.set_values_coo(&vals)?;
        }
        if let Some(c) = self.condensation.as_ref().filter(|_| in_blocks) {
            // a new dt, or the first condensed Jacobian after a stage that
            // solved directly: the bulk is new to the condensation
            let new_bulk = !bulk_unchanged || !self.condensed_bulk_current;
            self.condense(&mut c.borrow_mut(), &mut vals, new_bulk)?;
            self.condensed_bulk_current = true;
        } else {
            if let Some(c) = &self.condensation {
                c.borrow_mut().direct_jacobian(shift);
            }
            self.condensed_bulk_current = false;
        }
        if let Some(sp) = self.schur_pre.as_mut().filter(|_| !bulk_unchanged) {
            let mut pre = Vec::new();
            self.disc.schur_pre_values(dt, &mut pre);
            sp.set_values_coo(&pre)?;
        }
        self.jac_buf = vals;
        self.assembled = Some((dt, shift));
        self.jacobian_assemblies += 1;
        Ok(())
    }

    /// The element part was last assembled for this dt and shift. The
    /// scheduled steps of a stage differ in their last bits (dt is a
    /// difference of planned times), which is no change of the matrix.
    fn bulk_assembled_at(&self, dt: f64, shift: f64) -> bool {
        self.assembled.is_some_and(|(d, s)| crate::petsc::reuse::same_step(d, dt) && crate::petsc::reuse::same_step(s, shift))
    }

    /// Hand the condensation this Jacobian: the bulk (the element entries
    /// and A's part of each contact block) when it changed, and the
    /// contact entries (all of them to the Schur path, the nodes' own
    /// blocks to the condensation proper).
    fn condense(&self, c: &mut ContactCondensation, vals: &mut Vec<f64>, new_bulk: bool) -> petsc::Result<()> {
        let el = self.disc.layout.element_len();
        let bulk_contact = &self.bulk_contact;
        let contact: Vec<f64> = if vals.len() == el { bulk_contact.clone() } else { vals[el..].to_vec() };
        if new_bulk {
            // the bulk's values in place of the contact entries, in the
            // same buffer (no copy of the element entries)
            vals.truncate(el);
            vals.extend_from_slice(bulk_contact);
            let set = c.set_bulk(vals);
            vals.truncate(el);
            vals.extend_from_slice(&contact);
            set?;
        }
        if c.schur_active() {
            c.set_contact_entries(&contact)
        } else {
            c.set_contact_blocks(&self.disc.layout.node_blocks(&contact))
        }
    }

    /// The comoving frame's (time, reference time): loads at the end of
    /// their programs, and τ for the mass-balance rows.
    fn steady_times(&self) -> (f64, f64) {
        match self.disc.frame {
            Frame::Comoving { tau, time, .. } => (time, tau),
            Frame::Lab => panic!("a steady solve needs the comoving frame"),
        }
    }
}

/// Steady sliding as SNES sees it: F(U) = A U + C U with the transport
/// matrix C in the rate slot (`Frame::Comoving`).
impl NonlinearSystem for Simulation {
    fn residual(&mut self, u: &Vector, f: &mut Vector) -> Result<(), CallbackError> {
        let (t, tau) = self.steady_times();
        let ug = self.scatter.gather(u)?.to_vec();
        self.residual_at(t, tau, &ug, &ug, f)
    }

    fn jacobian(&mut self, u: &Vector, jac: &mut Mat) -> Result<(), CallbackError> {
        let (t, tau) = self.steady_times();
        self.jacobian_at(t, tau, 1.0, u, jac)
    }
}

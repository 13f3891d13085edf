//! When a contact step's LU factor is rebuilt, and when the last one is kept
//! as the preconditioner of a Krylov solve of the new Jacobian.
//!
//! Within a stage of constant dt the bulk (u, p) block of the Jacobian does
//! not change between Newton iterations: only the contact rows do (the
//! active set, the gap's normal, the multiplier's curvature terms). The old
//! factor times the new Jacobian is then the identity plus a change of low
//! rank, which GMRES resolves in a few iterations, each costing one solve
//! with the factor (in 2D about a tenth of a factorization at R/30, less at
//! finer meshes). So the factor is kept while the last Krylov solve with it
//! stayed cheap, and rebuilt when
//! - there is none yet,
//! - the shift (1/dt for backward Euler) changed, i.e. the bulk changed
//!   (unless `across_shift`, which keeps a factor over a change of dt too),
//! - the last solve with a kept factor failed or took more than
//!   `max_stale_iterations` Krylov iterations.
//!
//! The policy is pure bookkeeping; `ts.rs` asks it before every Jacobian
//! evaluation and tells the SNES (its preconditioner lag, which
//! SNESComputeJacobian turns into the KSP's reuse flag).

/// The decision rule and what it decided so far.
#[derive(Debug, Clone)]
pub struct FactorReuse {
    /// Rebuild after a kept factor's solve took more Krylov iterations.
    pub max_stale_iterations: i32,
    /// Keep a factor over a change of the shift (of dt).
    pub across_shift: bool,
    /// The shift the factor in use was built with (None: no factor yet).
    factored_shift: Option<f64>,
    /// The last solve used a kept (stale) factor.
    stale: bool,
    /// Factorizations and reuses decided so far.
    pub factorizations: usize,
    pub reuses: usize,
}

impl FactorReuse {
    pub fn new(max_stale_iterations: i32, across_shift: bool) -> FactorReuse {
        FactorReuse {
            max_stale_iterations,
            across_shift,
            factored_shift: None,
            stale: false,
            factorizations: 0,
            reuses: 0,
        }
    }

    /// Before a Jacobian evaluation at `shift`, given the last Krylov solve's
    /// iterations and converged reason (negative: failed): keep the factor
    /// (true) or rebuild it from the new Jacobian (false).
    pub fn keep_factor(&mut self, shift: f64, last_iterations: i32, last_reason: i32) -> bool {
        let shift_changed = self.factored_shift.map_or(true, |s| !same_step(s, shift));
        let last_stale_solve_poor = self.stale && (last_reason < 0 || last_iterations > self.max_stale_iterations);
        let rebuild = self.factored_shift.is_none() || (shift_changed && !self.across_shift) || last_stale_solve_poor;
        if rebuild {
            self.factored_shift = Some(shift);
            self.stale = false;
            self.factorizations += 1;
        } else {
            self.stale = true;
            self.reuses += 1;
        }
        !rebuild
    }

    /// Forget the factor (after a failed step: the next Jacobian is
    /// factored afresh, whatever its shift).
    pub fn invalidate(&mut self) {
        self.factored_shift = None;
        self.stale = false;
    }
}

/// Two step sizes (or shifts) that differ only by round-off: a stage's
/// scheduled dt is a difference of planned times, equal in all but the
/// last bits from step to step.
pub fn same_step(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_jacobian_and_a_new_dt_are_factored() {
        let mut r = FactorReuse::new(10, false);
        assert!(!r.keep_factor(2.0, 0, 0));
        assert!(r.keep_factor(2.0, 1, 2));
        assert!(r.keep_factor(2.0, 4, 2));
        assert!(!r.keep_factor(4.0, 3, 2), "a change of dt changes the bulk block");
        assert_eq!((r.factorizations, r.reuses), (2, 2));
    }

    #[test]
    fn a_poor_or_failed_solve_with_a_kept_factor_rebuilds_it() {
        let mut r = FactorReuse::new(10, false);
        assert!(!r.keep_factor(1.0, 0, 0));
        assert!(r.keep_factor(1.0, 1, 2));
        assert!(!r.keep_factor(1.0, 11, 2), "11 iterations with the kept factor > 10");
        // the solve with the fresh factor took many iterations: not the
        // factor's fault, keep it
        assert!(r.keep_factor(1.0, 30, 2));
        assert!(!r.keep_factor(1.0, 3, -3), "the kept factor's solve failed");
    }

    #[test]
    fn round_off_in_dt_is_no_new_step() {
        let dt = 43.157 / 60.0;
        assert!(same_step(dt, (0.3 + dt) - 0.3));
        assert!(!same_step(dt, dt * (1.0 + 1e-9)));
        let mut r = FactorReuse::new(10, false);
        assert!(!r.keep_factor(1.0 / dt, 0, 0));
        assert!(r.keep_factor(1.0 / ((0.3 + dt) - 0.3), 1, 2));
    }

    #[test]
    fn across_shift_keeps_the_factor_over_a_change_of_dt_and_invalidate_drops_it() {
        let mut r = FactorReuse::new(10, true);
        assert!(!r.keep_factor(1.0, 0, 0));
        assert!(r.keep_factor(1.3, 2, 2));
        r.invalidate();
        assert!(!r.keep_factor(1.3, 2, 2));
    }
}

//! What the consolidation problems share: the time dependence of one
//! eigenmode (exact, or after backward-Euler steps) and the summation of
//! modal series to double precision.

/// A mode whose decay envelope falls below this fraction of the leading mode's envelope is
/// negligible at double precision, so summation stops there.
const SERIES_REL_TOL: f64 = 1e-16;

/// Time dependence of one eigenmode of a linear consolidation problem.
///
/// After a step load at `t = 0+`, the problem continuous in space reads
/// `E dx/dt = -A x + f`, where `x` collects displacement and pressure, `E` extracts the
/// fluid content (for incompressible constituents: the volumetric strain) and `A` is the
/// symmetric elliptic operator. Writing `x(t) = x_inf + sum_n c_n phi_n exp(-lambda_n t)`
/// with generalized eigenmodes `A phi_n = lambda_n E phi_n`, the coefficients `c_n` are
/// fixed by the undrained state `x(0+)`, which has the same fluid content (zero volumetric
/// strain) as the unloaded state `x_0` the time stepper starts from.
///
/// Backward Euler, `E (x_k - x_{k-1}) / dt = -A x_k + f`, only sees `x_0` through `E x_0`.
/// Since `E x_0 = E x(0+)`, the ansatz `x_k = x_inf + sum_n c_n phi_n r_n^k` satisfies every
/// step when `r_n (1 + lambda_n dt) = 1`. Hence the time-discrete but space-exact solution
/// after `k` steps is the exact series with each factor `exp(-lambda_n t)` replaced by
/// `(1 + lambda_n dt)^(-k)`, and a finite element solution computed with backward Euler can
/// be compared with it to isolate the spatial discretization error.
///
/// `Exact { t: 0.0 }` and `BackwardEuler { steps: 0, .. }` give factor 1 for every mode,
/// i.e. the undrained state at `t = 0+` (not the unloaded state before the load step).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Decay {
    /// Continuous time after the load step.
    Exact {
        /// Time since the load step (s), `t >= 0`.
        t: f64,
    },
    /// Backward-Euler steps after the load step.
    BackwardEuler {
        /// Time step (s), `dt >= 0`.
        dt: f64,
        /// Number of steps taken since the load step.
        steps: usize,
    },
}

impl Decay {
    /// Amplitude of a mode with decay rate `rate` (1/s) relative to its value at `t = 0+`:
    /// `exp(-rate t)` or `(1 + rate dt)^(-steps)`.
    ///
    /// The backward-Euler factor is evaluated as `exp(-steps * ln_1p(rate dt))` so that it
    /// stays accurate for `rate dt << 1` and cannot overflow an integer power.
    pub fn factor(&self, rate: f64) -> f64 {
        match *self {
            Decay::Exact { t } => {
                debug_assert!(t >= 0.0, "time must be non-negative, got {t}");
                (-rate * t).exp()
            }
            Decay::BackwardEuler { dt, steps } => {
                debug_assert!(dt >= 0.0, "time step must be non-negative, got {dt}");
                (-(steps as f64) * (rate * dt).ln_1p()).exp()
            }
        }
    }

    /// True when every mode still has factor 1, i.e. the state is the undrained one at
    /// `t = 0+`. Series evaluated there converge slowly (or only conditionally), so the
    /// solutions return their closed-form undrained values instead.
    pub fn is_undrained(&self) -> bool {
        match *self {
            Decay::Exact { t } => t == 0.0,
            Decay::BackwardEuler { dt, steps } => steps == 0 || dt == 0.0,
        }
    }
}

/// Sums `K` modal series at once. `mode(n)` returns the `n`-th terms and an envelope that
/// bounds them (up to an `n`-independent factor) and does not grow with `n`; summation stops
/// when the envelope drops below [`SERIES_REL_TOL`] times the first envelope, or after
/// `count` modes.
pub(super) fn sum_modes<const K: usize>(
    count: usize,
    mut mode: impl FnMut(usize) -> ([f64; K], f64),
) -> [f64; K] {
    let mut sums = [0.0; K];
    let mut first_envelope = None;
    for n in 0..count {
        let (terms, envelope) = mode(n);
        for (sum, term) in sums.iter_mut().zip(terms) {
            *sum += term;
        }
        let reference = *first_envelope.get_or_insert(envelope);
        if envelope <= SERIES_REL_TOL * reference {
            break;
        }
    }
    sums
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analytic::test_util::assert_close;

    #[test]
    fn decay_factors() {
        // exp(-0.5 * 2) = e^-1.
        assert_close(Decay::Exact { t: 2.0 }.factor(0.5), (-1.0f64).exp(), 1e-16);
        // (1 + 2 * 0.1)^-3 = 1 / 1.728 = 0.578703703...
        assert_close(
            Decay::BackwardEuler { dt: 0.1, steps: 3 }.factor(2.0),
            1.0 / 1.728,
            1e-15,
        );
        // (1 + 1e-6)^(-1e6) = exp(-1 + 5e-7 - O(1e-13)): backward Euler tends to the exact
        // factor with a first-order error, computed without loss of precision.
        let be = Decay::BackwardEuler {
            dt: 1e-6,
            steps: 1_000_000,
        };
        assert_close(be.factor(1.0), (-1.0f64 + 5e-7 - 1e-12 / 3.0).exp(), 1e-15);
        assert!(Decay::Exact { t: 0.0 }.is_undrained());
        assert!(Decay::BackwardEuler { dt: 0.1, steps: 0 }.is_undrained());
        assert!(!Decay::BackwardEuler { dt: 0.1, steps: 1 }.is_undrained());
        // Infinite time is the drained state: every factor vanishes.
        assert_eq!(Decay::Exact { t: f64::INFINITY }.factor(1e-3), 0.0);
    }

}

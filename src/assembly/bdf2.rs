//! Variable-step BDF2 on top of backward Euler's TS step.

/// Variable-step BDF2 on backward Euler's step: TS solves F(t, U, U_t) = 0
/// with U_t = (U - U_n)/dt; BDF2 replaces that rate by
///
///   U_t = [(1 + 2ω)/(1 + ω) (U - U_n) - ω²/(1 + ω) (U_n - U_(n-1))] / dt,
///
/// ω = dt/dt_(n-1), and the Jacobian's shift 1/dt by (1 + 2ω)/(1 + ω)/dt.
/// The driver holds the past states (the step start U_n and this
/// U_(n-1)), so a cut step, a checkpoint and a resumed run keep them.
#[derive(Debug, Clone)]
pub struct Bdf2 {
    /// dt_(n-1), the previous accepted step.
    pub previous_dt: f64,
    /// U_(n-1), gathered like the state.
    pub previous: Vec<f64>,
}

impl Bdf2 {
    fn omega(&self, dt: f64) -> f64 {
        dt / self.previous_dt
    }

    /// (1 + 2ω)/(1 + ω): BDF2's shift over backward Euler's.
    pub fn shift_factor(&self, dt: f64) -> f64 {
        let w = self.omega(dt);
        (1.0 + 2.0 * w) / (1.0 + w)
    }

    /// Turn backward Euler's rate `u_t` into BDF2's, given U_n (`start`).
    pub fn rate(&self, dt: f64, start: &[f64], u_t: &mut [f64]) {
        let w = self.omega(dt);
        let (a, c) = (self.shift_factor(dt), w * w / ((1.0 + w) * dt));
        for ((r, &un), &um) in u_t.iter_mut().zip(start).zip(&self.previous) {
            *r = a * *r - c * (un - um);
        }
    }
}

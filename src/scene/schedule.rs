//! The time steps of the stages: uniform, geometric (growing from a first
//! step), or adaptive (chosen by TSAdapt during the run).

use super::{Scene, Spacing};

impl Scene {
    /// The times of the steps of stage `i` (excluding its start), or None
    /// for an adaptive stage, whose steps TSAdapt chooses during the run.
    pub fn stage_times(&self, i: usize) -> Option<Vec<f64>> {
        let stage = &self.stages[i];
        let t0 = if i == 0 { 0.0 } else { self.stages[i - 1].until };
        let span = stage.until - t0;
        let mut times = Vec::with_capacity(stage.steps);
        match stage.spacing {
            Spacing::Adaptive => return None,
            Spacing::Uniform => {
                for k in 1..=stage.steps {
                    times.push(if k == stage.steps { stage.until } else { t0 + span * k as f64 / stage.steps as f64 });
                }
            }
            Spacing::Geometric => {
                let first = stage.first_step.unwrap_or(span / stage.steps as f64);
                let ratio = geometric_ratio(span, first, stage.steps);
                let mut t = t0;
                let mut dt = first;
                for k in 1..=stage.steps {
                    t = if k == stage.steps { stage.until } else { t + dt };
                    times.push(t);
                    dt *= ratio;
                }
            }
        }
        Some(times)
    }

    /// The time of every step of the scheduled (non-adaptive) stages.
    pub fn step_times(&self) -> Vec<f64> {
        (0..self.stages.len()).filter_map(|i| self.stage_times(i)).flatten().collect()
    }

    pub fn end_time(&self) -> f64 {
        self.stages.last().map(|s| s.until).unwrap_or(0.0)
    }
}

/// The ratio r with first*(1 + r + ... + r^(n-1)) = span (r >= 1 assumed
/// when first*n <= span, else r < 1), by bisection on a monotone function.
pub fn geometric_ratio(span: f64, first: f64, n: usize) -> f64 {
    if n <= 1 {
        return 1.0;
    }
    let total = |r: f64| -> f64 {
        if (r - 1.0).abs() < 1e-14 {
            first * n as f64
        } else {
            first * (r.powi(n as i32) - 1.0) / (r - 1.0)
        }
    };
    let (mut lo, mut hi) = if total(1.0) <= span {
        (1.0, 2.0)
    } else {
        (1e-6, 1.0)
    };
    while total(hi) < span {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if total(mid) < span {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

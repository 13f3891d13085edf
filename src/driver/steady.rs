//! Steady sliding: detected from the history of F_s, reported in run.json
//! and kept in the checkpoint.

use super::measures::ContactMeasures;
use crate::checkpoint;
use crate::scene::Scene;

/// Detects steady sliding: the mean of F_s over the last `distance` of
/// sliding agrees with the mean over the `distance` before it (means, not
/// extremes, because the discrete contact set makes F_s ripple as nodes
/// enter and leave the contact).
struct SteadyDetector {
    distance: f64,
    tolerance: f64,
    samples: Vec<(f64, f64, f64)>, // (u_s, F_s, F_n)
}

impl SteadyDetector {
    /// Add a sample; returns (mean F_s, mean F_n) once steady.
    fn push(&mut self, u_s: f64, f_s: f64, f_n: f64) -> Option<(f64, f64)> {
        self.samples.push((u_s, f_s, f_n));
        let now = u_s;
        if now < 2.0 * self.distance {
            return None;
        }
        let mean = |lo: f64, hi: f64| -> Option<(f64, f64)> {
            let w: Vec<_> = self.samples.iter().filter(|s| s.0 > lo && s.0 <= hi).collect();
            if w.len() < 3 {
                return None;
            }
            let n = w.len() as f64;
            Some((w.iter().map(|s| s.1).sum::<f64>() / n, w.iter().map(|s| s.2).sum::<f64>() / n))
        };
        let last = mean(now - self.distance, now)?;
        let before = mean(now - 2.0 * self.distance, now - self.distance)?;
        ((last.0 - before.0).abs() <= self.tolerance * last.0.abs()).then_some(last)
    }
}

/// The detector of a scene that asks for one, and what it found.
pub struct Steady {
    detector: Option<SteadyDetector>,
    /// The steady state once found: F_s, F_n, where and when (run.json).
    pub state: Option<serde_json::Value>,
}

impl Steady {
    pub fn new(scene: &Scene, resumed: Option<&checkpoint::State>) -> Steady {
        let mut detector = scene.indenter.as_ref().and_then(|ind| {
            ind.steady_distance.map(|d| SteadyDetector { distance: d, tolerance: ind.steady_tolerance, samples: Vec::new() })
        });
        let mut state = None;
        if let Some(r) = resumed {
            if let Some(det) = detector.as_mut() {
                det.samples = r.steady_samples.clone();
            }
            state = r.steady_state.clone();
        }
        Steady { detector, state }
    }

    /// Take the contact forces of an accepted step; true when this step is
    /// the one steady sliding was first detected at (rank 0 says so).
    pub fn observe(&mut self, contact: &ContactMeasures, time: f64, step: usize, rank: usize) -> bool {
        let (Some(det), None) = (self.detector.as_mut(), &self.state) else { return false };
        let u_s = contact.shear_displacement;
        let Some((fs, fn_)) = det.push(u_s, contact.shear_force, contact.normal_force) else { return false };
        self.state = Some(serde_json::json!({
            "F_s": fs, "F_n": fn_, "u_s": u_s, "time": time, "step": step,
            "window": det.distance, "tolerance": det.tolerance,
        }));
        if rank == 0 {
            super::progress::message(&format!("porocontact: steady sliding at u_s = {u_s:.4e} m (t = {time:.4e} s): F_s = {fs:.6e} N/m, F_n = {fn_:.6e} N/m"));
        }
        true
    }

    /// The detector's samples, for the checkpoint.
    pub fn samples(&self) -> Vec<(f64, f64, f64)> {
        self.detector.as_ref().map(|d| d.samples.clone()).unwrap_or_default()
    }
}

//! Steady sliding: detected from the history of F_s, reported in run.json
//! and kept in the checkpoint.

use super::measures::ContactMeasures;
use crate::checkpoint;
use crate::scene::Scene;

/// Detects steady sliding from the means of F_s over the last three windows
/// of `distance` of sliding (means, not extremes, because the discrete
/// contact set makes F_s ripple as nodes enter and leave the contact).
///
/// Two windows that agree are not enough: F_s approaches its steady value
/// slowly (VERIFICATION.md: still +0.05 % per 5 mm after 80 mm at
/// 0.7 mm/s), so a drift smaller than the tolerance per window can add up to
/// several times the tolerance. With the changes d1, d2 of the last three
/// means, F_s is steady when |d2| is within the tolerance and so is the
/// change still to come, d2 q / (1 - q) with q = d2/d1 (a geometric
/// approach); a change that does not shrink (q ≥ 1) is not steady unless
/// both are within a tenth of the tolerance. The estimate of the steady
/// value, the last mean plus the change to come, is reported too.
struct SteadyDetector {
    distance: f64,
    tolerance: f64,
    samples: Vec<(f64, f64, f64)>, // (u_s, F_s, F_n)
}

/// What the detector found: the last window's means, and F_s extrapolated.
struct Detected {
    f_s: f64,
    f_n: f64,
    f_s_extrapolated: f64,
}

impl SteadyDetector {
    /// Add a sample; returns the means once steady.
    fn push(&mut self, u_s: f64, f_s: f64, f_n: f64) -> Option<Detected> {
        self.samples.push((u_s, f_s, f_n));
        let now = u_s;
        if now < 3.0 * self.distance {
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
        let d = self.distance;
        let last = mean(now - d, now)?;
        let (m1, m0) = (mean(now - 2.0 * d, now - d)?.0, mean(now - 3.0 * d, now - 2.0 * d)?.0);
        let (d1, d2) = (m1 - m0, last.0 - m1);
        let tol = self.tolerance * last.0.abs();
        let q = d2 / d1;
        let to_come = if d1 != 0.0 && (0.0..1.0).contains(&q) { d2 * q / (1.0 - q) } else { 0.0 };
        let converging = if d1 == 0.0 || q < 0.0 { true } else if q < 1.0 { to_come.abs() <= tol } else { d1.abs().max(d2.abs()) <= 0.1 * tol };
        (d2.abs() <= tol && converging).then_some(Detected { f_s: last.0, f_n: last.1, f_s_extrapolated: last.0 + to_come })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn detector(f: impl Fn(f64) -> f64) -> Option<(f64, f64)> {
        let mut d = SteadyDetector { distance: 4e-3, tolerance: 0.02, samples: Vec::new() };
        (1..=400).map(|k| k as f64 * 2.5e-4).find_map(|u| d.push(u, f(u), 80.0).map(|s| (u, s.f_s_extrapolated)))
    }

    #[test]
    fn a_slow_drift_within_the_tolerance_per_window_is_not_steady_yet() {
        // F_s = 1.1 (1 - e^(-u/L)), L = 15 mm: the window means change by
        // less than 2 % per 4 mm from u = 45 mm on, where F_s is still 5 %
        // below its end (two agreeing windows called that steady); the
        // change still to come is within 2 % from about 60 mm
        let f = |u: f64| 1.1 * (1.0 - (-u / 0.015).exp());
        let (u, extrapolated) = detector(f).expect("steady within 100 mm");
        assert!(u > 0.055 && f(u) > 1.1 * 0.975, "called steady at u = {u} with F_s = {}", f(u));
        assert!((extrapolated / 1.1 - 1.0).abs() < 0.01, "extrapolated {extrapolated}");
    }

    #[test]
    fn a_steady_ripple_is_steady() {
        // the contact-set ripple: ±1 % about a constant
        let (u, extrapolated) = detector(|u: f64| 1.0 + 0.01 * (u / 5e-4).sin()).expect("steady");
        assert!(u <= 3.0 * 4e-3 + 1e-3, "steady at u = {u}");
        assert!((extrapolated - 1.0).abs() < 0.01);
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
        let Some(found) = det.push(u_s, contact.shear_force, contact.normal_force) else { return false };
        let (fs, fn_) = (found.f_s, found.f_n);
        self.state = Some(serde_json::json!({
            "F_s": fs, "F_n": fn_, "u_s": u_s, "time": time, "step": step,
            "window": det.distance, "tolerance": det.tolerance,
            "F_s_extrapolated": found.f_s_extrapolated,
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

//! The steady pore pressure under a vertical line load that translates at a
//! constant velocity over a poroelastic half-space with a drained surface:
//! A.H.-D. Cheng, *Poroelasticity* (2016), §7.16, as the reference paper
//! writes it (its eqs. 11–13), in the load's frame with x ahead of the load
//! (along its motion) and y the depth:
//!
//! ```text
//! p(x, y) = (1/π) ∫_0^∞ Im{ i p̃(l, y) e^{i l x} } dl
//! p̃(l, y) = i F (1-ν) Ṽ / [ (1-2ν)(√(1-iṼ) - 1) + i (1-ν) Ṽ ] · ( e^{-l y} - e^{-l y √(1-iṼ)} )
//! Ṽ = V / (D l)
//! ```
//!
//! with F the force (N/m, downward), V the speed, D the consolidation
//! coefficient and ν the drained Poisson ratio; the square root is the
//! principal one, so that the second exponential decays. Its limits are the
//! paper's eqs. 15 and 18: p = F y / (π r²) for V → ∞ (the undrained
//! Flamant pressure) and p = F (1-ν) V x y / (π D r²) for V → 0.
//!
//! Several loads (the nodal forces of a computed contact) superpose: with
//! F̂(l) = Σ_k F_k e^{-i l x_k}, p(x, y) = (1/π) ∫ Re{ p̃(l, y)/F · F̂(l) e^{i l x} } dl.

use nalgebra::Complex;

/// Loads on a line, translating together.
#[derive(Debug, Clone)]
pub struct MovingLineLoads {
    /// (x_k, F_k): position along the motion (m) and downward force (N/m).
    pub loads: Vec<(f64, f64)>,
    /// V, m/s (> 0).
    pub velocity: f64,
    /// D, m²/s.
    pub diffusivity: f64,
    /// Drained ν.
    pub poisson_ratio: f64,
}

impl MovingLineLoads {
    /// p̃(l, y) per unit force.
    fn transfer(&self, l: f64, y: f64) -> Complex<f64> {
        let nu = self.poisson_ratio;
        let v = self.velocity / (self.diffusivity * l);
        let i = Complex::new(0.0, 1.0);
        let root = (Complex::new(1.0, 0.0) - i * v).sqrt();
        let denominator = (root - 1.0) * (1.0 - 2.0 * nu) + i * (1.0 - nu) * v;
        let profile = Complex::new((-l * y).exp(), 0.0) - (-(root * l * y)).exp();
        i * (1.0 - nu) * v / denominator * profile
    }

    /// The pore pressure (Pa) at (x, y), y > 0. The integrand changes over
    /// two scales, V/D (where Ṽ = 1) and 1/y (its decay), and oscillates
    /// with e^{i l (x - x_k)}: Simpson's rule on panels that double in width
    /// from min(V/D, 1/y)/64 up to 60/y, each with at least 32 points per
    /// period of the fastest oscillation.
    pub fn pressure(&self, x: f64, y: f64) -> f64 {
        assert!(y > 0.0, "below the surface: y > 0");
        let l_max = 60.0 / y;
        let reach = self.loads.iter().map(|&(xk, _)| (x - xk).abs()).fold(0.0, f64::max);
        let integrand = |l: f64| -> f64 {
            // at l = 0 the transfer is its V -> infinity form, e^0 - 0 = 1
            let t = if l == 0.0 { Complex::new(1.0, 0.0) } else { self.transfer(l, y) };
            let phase: Complex<f64> = self.loads.iter().map(|&(xk, f)| Complex::from_polar(f, l * (x - xk))).sum();
            (t * phase).re
        };
        let mut edges = vec![0.0, (self.velocity / self.diffusivity).min(1.0 / y) / 64.0];
        while *edges.last().unwrap() < l_max {
            edges.push(2.0 * edges.last().unwrap());
        }
        let mut total = 0.0;
        for w in edges.windows(2) {
            let (a, b) = (w[0], w[1]);
            let periods = (b - a) * reach / (2.0 * std::f64::consts::PI);
            let n = (((32.0 * periods).max(16.0) as usize) / 2 + 1) * 2;
            let h = (b - a) / n as f64;
            let mut sum = integrand(a) + integrand(b);
            for k in 1..n {
                sum += if k % 2 == 1 { 4.0 } else { 2.0 } * integrand(a + k as f64 * h);
            }
            total += sum * h / 3.0;
        }
        total / std::f64::consts::PI
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(velocity: f64) -> MovingLineLoads {
        MovingLineLoads { loads: vec![(0.0, 80.0)], velocity, diffusivity: 9.0e-7, poisson_ratio: 0.28 }
    }

    #[test]
    fn fast_load_is_the_undrained_flamant_pressure() {
        // eq. 15: V y / D = 1e5 at the points below, far in the fast limit
        let s = one(10.0);
        for (x, y) in [(0.0, 0.01), (0.01, 0.01), (-0.02, 0.005)] {
            let exact = 80.0 * y / (std::f64::consts::PI * (x * x + y * y));
            let p = s.pressure(x, y);
            assert!((p / exact - 1.0).abs() < 5e-3, "({x}, {y}): {p} vs {exact}");
        }
    }

    #[test]
    fn slow_load_is_antisymmetric_and_linear_in_the_velocity() {
        // eq. 18: V r / D = 2e-4 at these points
        let s = one(1.0e-8);
        for (x, y) in [(0.01, 0.01), (-0.01, 0.02), (0.005, 0.001)] {
            let exact = 80.0 * (1.0 - 0.28) * 1.0e-8 * x * y / (std::f64::consts::PI * 9.0e-7 * (x * x + y * y));
            let p = s.pressure(x, y);
            assert!((p / exact - 1.0).abs() < 5e-3, "({x}, {y}): {p} vs {exact}");
        }
    }

    #[test]
    fn loads_superpose() {
        let (a, b) = (MovingLineLoads { loads: vec![(0.002, 30.0)], ..one(7e-4) }, MovingLineLoads { loads: vec![(-0.003, 50.0)], ..one(7e-4) });
        let both = MovingLineLoads { loads: vec![(0.002, 30.0), (-0.003, 50.0)], ..one(7e-4) };
        let (x, y) = (0.004, 0.006);
        let sum = a.pressure(x, y) + b.pressure(x, y);
        assert!((both.pressure(x, y) - sum).abs() < 1e-6 * sum.abs());
    }
}

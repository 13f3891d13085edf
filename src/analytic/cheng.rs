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
//! A horizontal load T (N/m, along the motion) on the same surface has the
//! transfer -i p̃/F per unit force. Derivation (not in the paper): per
//! wavenumber l > 0 the decaying solutions are a diffusive mode (u = ∇ψ,
//! ψ ∝ e^{-m y}, m = l √(1-iṼ), p = M ε with M = 2G(1-ν)/(1-2ν)), a
//! divergence-free mode with harmonic p ∝ e^{-l y}, and a divergence-free
//! mode without p. The drained surface and the two tractions fix their
//! amplitudes; the normal load's pressure is eq. 12, and the tangential
//! load's comes out as the same denominator times -i. Its limits are
//! Flamant's tangential line load, p = T x/(π r²) for V → ∞ (compression
//! ahead), and p = -T (1-ν) V y²/(π D r²) for V → 0.
//!
//! Several loads (the nodal forces of a computed contact) superpose: with
//! F̂(l) = Σ_k (F_k - i T_k) e^{-i l x_k}, p(x, y) = (1/π) ∫ Re{ p̃(l, y)/F · F̂(l) e^{i l x} } dl.

use nalgebra::Complex;

/// One line load on the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineLoad {
    /// Position along the motion, m.
    pub x: f64,
    /// Downward force, N/m.
    pub down: f64,
    /// Horizontal force on the surface along the motion, N/m.
    pub along: f64,
}

/// Loads on a line, translating together.
#[derive(Debug, Clone)]
pub struct MovingLineLoads {
    pub loads: Vec<LineLoad>,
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
        let reach = self.loads.iter().map(|load| (x - load.x).abs()).fold(0.0, f64::max);
        let integrand = |l: f64| -> f64 {
            // at l = 0 the transfer is its V -> infinity form, e^0 - 0 = 1
            let t = if l == 0.0 { Complex::new(1.0, 0.0) } else { self.transfer(l, y) };
            let phase: Complex<f64> = self
                .loads
                .iter()
                .map(|load| Complex::new(load.down, -load.along) * Complex::from_polar(1.0, l * (x - load.x)))
                .sum();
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

    fn down(x: f64, f: f64) -> LineLoad {
        LineLoad { x, down: f, along: 0.0 }
    }

    fn one(velocity: f64) -> MovingLineLoads {
        MovingLineLoads { loads: vec![down(0.0, 80.0)], velocity, diffusivity: 9.0e-7, poisson_ratio: 0.28 }
    }

    fn pushing(velocity: f64) -> MovingLineLoads {
        MovingLineLoads { loads: vec![LineLoad { x: 0.0, down: 0.0, along: 8.0 }], ..one(velocity) }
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
    fn fast_horizontal_load_is_flamants_tangential_pressure() {
        // Flamant's tangential line load (Johnson 1985, §2.2): sigma_r =
        // -(2T/pi) cos(theta)/r, sigma_theta = 0; incompressible plane
        // strain, p = -(sigma_r + sigma_theta)/2 = T x/(pi r^2). The drained
        // correction is O(sqrt(D/(V y))) and out of phase with it, which
        // near the axis (x << y) is large against T x/(pi r^2): V y/D = 2e7
        let s = pushing(1.0e3);
        for (x, y) in [(0.01, 0.01), (-0.02, 0.005), (0.003, 0.02)] {
            let exact = 8.0 * x / (std::f64::consts::PI * (x * x + y * y));
            let p = s.pressure(x, y);
            assert!((p / exact - 1.0).abs() < 5e-3, "({x}, {y}): {p} vs {exact}");
        }
    }

    #[test]
    fn slow_horizontal_load_is_linear_in_the_velocity() {
        // the V -> 0 expansion of the tangential transfer, -i * eq. 17:
        // p = -T (1 - nu) V y^2 / (pi D r^2)
        let s = pushing(1.0e-8);
        for (x, y) in [(0.01, 0.01), (-0.01, 0.02), (0.005, 0.001)] {
            let exact = -8.0 * (1.0 - 0.28) * 1.0e-8 * y * y / (std::f64::consts::PI * 9.0e-7 * (x * x + y * y));
            let p = s.pressure(x, y);
            assert!((p / exact - 1.0).abs() < 5e-3, "({x}, {y}): {p} vs {exact}");
        }
    }

    #[test]
    fn loads_superpose() {
        let (a, b) = (MovingLineLoads { loads: vec![down(0.002, 30.0)], ..one(7e-4) }, MovingLineLoads { loads: vec![LineLoad { x: -0.003, down: 50.0, along: -4.0 }], ..one(7e-4) });
        let both = MovingLineLoads { loads: vec![down(0.002, 30.0), LineLoad { x: -0.003, down: 50.0, along: -4.0 }], ..one(7e-4) };
        let (x, y) = (0.004, 0.006);
        let sum = a.pressure(x, y) + b.pressure(x, y);
        assert!((both.pressure(x, y) - sum).abs() < 1e-6 * sum.abs());
    }
}
